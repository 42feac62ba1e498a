#include "params_check.h"

#include "precursors.h"

#include <charconv>

namespace gs {

ModelError::ModelError(std::string section, std::string key, std::string detail)
    : std::invalid_argument("[" + section + "] " + key + " " + detail), section_(std::move(section)),
      key_(std::move(key)), detail_(std::move(detail)) {}

namespace {

using Rule = std::string (*)(double);

std::string positive(double v) { return v > 0 ? std::string() : std::string("> 0"); }

// One row per key: its section, its name, its rule.
struct KeyRule {
    std::string_view section, key;
    Rule rule;
};

// Precursors: threshold in (0, 1), the scene file's range (see docs/analyses.md): a drop of
// the whole M_max (threshold 1) would need M_s to fall from its maximum to exactly 0.
const KeyRule kRules[] = {
    {"events", "threshold",
     [](double v) { return v > 0 && v < 1 ? std::string() : std::string("in (0, 1): a fraction of the maximum of M_s"); }},
    {"events", "recovery",
     [](double v) { return v > 0 && v <= 1 ? std::string() : std::string("in (0, 1]: a fraction of the drop"); }},
    {"events", "window", positive},
};

} // namespace

std::string allowedValue(std::string_view section, std::string_view key, double v) {
    for (const KeyRule& r : kRules)
        if (r.section == section && r.key == key) return r.rule(v);
    throw std::logic_error("no rule for [" + std::string(section) + "] " + std::string(key));
}

void checkValue(std::string_view section, std::string_view key, double v) {
    const std::string why = allowedValue(section, key, v);
    if (why.empty()) return;
    char buf[32];
    const auto end = std::to_chars(buf, buf + sizeof buf, v).ptr; // shortest round trip, as the scene reader shows it
    throw ModelError(std::string(section), std::string(key),
                     "= " + std::string(buf, end) + " is out of range: must be " + why);
}

void validate(const PrecursorParams& p) {
    checkValue("events", "threshold", p.threshold);
    checkValue("events", "recovery", p.recovery);
    checkValue("events", "window", p.window);
}

} // namespace gs
