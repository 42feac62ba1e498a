#include "params_check.h"

#include "params.h"
#include "precursors.h"
#include "setup.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>

namespace gs {

ModelError::ModelError(std::string section, std::string key, std::string detail)
    : std::invalid_argument("[" + section + "] " + key + " " + detail), section_(std::move(section)),
      key_(std::move(key)), detail_(std::move(detail)) {}

std::string showNumber(double v) {
    if (std::isnan(v)) return "nan";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    char buf[64];
    // Shortest round trip; fixed for exponents in [-4, 16), else d.ddde±XX (as fmt's "{}").
    auto sci = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::scientific);
    const std::string s(buf, sci.ptr);
    const int exp = std::atoi(s.c_str() + s.find('e') + 1);
    if (exp < -4 || exp >= 16) return s;
    auto fix = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed);
    return std::string(buf, fix.ptr);
}

namespace {

using Rule = std::string (*)(double);

std::string positive(double v) { return v > 0 ? std::string() : std::string("> 0"); }
std::string nonNegative(double v) { return v >= 0 ? std::string() : std::string(">= 0"); }
std::string openUnit(double v) { return v > 0 && v < 1 ? std::string() : std::string("in (0, 1)"); }

// One row per key: its section and name as a scene file spells them, and its rule.
struct KeyRule {
    std::string_view section, key;
    Rule rule;
};

const KeyRule kRules[] = {
    {"packing", "n", [](double v) { return v > 0 && v <= 50'000'000 ? std::string() : std::string("in 1 .. 5e7"); }},
    {"packing", "r_min", positive},
    {"packing", "r_max", positive},
    {"packing", "density", positive},
    {"packing", "v_init", nonNegative},
    {"packing", "box", positive},
    {"packing", "lx", positive},
    {"packing", "ly", positive},
    {"particles", "r", positive},
    {"particles", "density", positive},
    {"walls", "mass", positive},
    {"walls", "f0", positive},
    {"prepare", "fire_time", positive},
    {"prepare", "fire_ekin", positive},
    {"prepare", "fire_alpha", openUnit},
    {"prepare", "fire_f_alpha", openUnit},
    {"prepare", "fire_n_min", [](double v) { return v >= 0 && v <= 1000000 ? std::string() : std::string("in 0 .. 1e6"); }},
    {"prepare", "global_damping_time", nonNegative},
    {"prepare", "particle_damping_time", nonNegative},
    {"prepare", "global_damping", nonNegative},
    {"prepare", "particle_damping", nonNegative},
    {"load", "alpha", nonNegative},
    {"load", "ramp_time", nonNegative},
    {"load", "stop_strain", positive},
    {"load", "failure_strain", positive},
    {"load", "max_time", positive},
    {"contact", "kn", positive},
    {"contact", "kt", positive},
    {"contact", "gamma_n", nonNegative},
    {"contact", "gamma_t", nonNegative},
    {"contact", "mu", nonNegative},
    {"integrator", "steps_per_contact", [](double v) { return v >= 1 ? std::string() : std::string(">= 1"); }},
    {"integrator", "dt", positive}, // when given: 0 in a model means derived from the lightest pair
    {"integrator", "threads",
     [](double v) {
         return v >= 0 && v <= 256 ? std::string()
                                   : std::string("in 0 .. 256 (0 = OMP_NUM_THREADS when it is set, else all cores)");
     }},
    {"neighbor", "skin", positive},
    {"checks", "max_overlap", positive},
    {"checks", "energy_tolerance", positive},
    {"checks", "interval",
     [](double v) {
         return v >= 0 && v <= std::numeric_limits<int>::max() ? std::string() : std::string("in 0 .. 2147483647 (0 = off)");
     }},
    {"output", "sample_interval", positive},
    {"output", "snapshot_interval", nonNegative},
    {"run", "duration", positive},
    // Precursors: threshold in (0, 1), the scene file's range (docs/analyses.md): a drop of the
    // whole M_max (threshold 1) would need M_s to fall from its maximum to exactly 0.
    {"events", "threshold",
     [](double v) { return v > 0 && v < 1 ? std::string() : std::string("in (0, 1): a fraction of the maximum of M_s"); }},
    {"events", "recovery",
     [](double v) { return v > 0 && v <= 1 ? std::string() : std::string("in (0, 1]: a fraction of the drop"); }},
    {"events", "window", positive},
    {"events", "cell",
     [](double v) { return v > 0 && std::isfinite(v) ? std::string() : std::string("> 0 and finite (a time)"); }},
    {"events", "significance", nonNegative},
    {"events", "noise_cells",
     [](double v) {
         return v >= 10 && v <= 1e6 && v == std::floor(v) ? std::string() : std::string("a whole number of cells in 10 .. 1000000");
     }},
    {"events", "min_sliding",
     [](double v) { return v >= 0 && v < 1 ? std::string() : std::string("in [0, 1): a fraction of the contacts"); }},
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
    throw ModelError(std::string(section), std::string(key), "= " + showNumber(v) + " is out of range: must be " + why);
}

std::string allowedDenseInterval(double v, double sample_interval) {
    if (v >= 0 && v <= sample_interval) return "";
    return "in [0, output.sample_interval = " + showNumber(sample_interval) + "] (0 = a tenth of it)";
}

void checkRadii(const PackingParams& p) {
    if (p.r_min > p.r_max)
        throw ModelError("packing", "r_min",
                         "= " + showNumber(p.r_min) + " is out of range: must be <= r_max = " + showNumber(p.r_max));
}

void checkSchemeFriction(const IntegratorParams& i, const ContactParams& c) {
    if (i.scheme == Scheme::Gear && c.mu > 0)
        throw ModelError("integrator", "scheme",
                         "= \"gear\" cannot be used with friction (contact.mu = " + showNumber(c.mu) +
                             "): its corrector makes contacts chatter between sticking and sliding (98 % sliding for "
                             "the paper's disks at t_c/50, docs/stability.md); use \"verlet\" or \"euler\", or "
                             "contact.mu = 0");
}

namespace {
void finite(std::string_view section, std::string_view key, double v) {
    if (!std::isfinite(v))
        throw ModelError(std::string(section), std::string(key), "= " + showNumber(v) + " is not a finite number");
}
void check(std::string_view section, std::string_view key, double v) {
    finite(section, key, v);
    checkValue(section, key, v);
}
} // namespace

void validate(const Model& m) {
    if (m.type == SceneType::Biaxial) {
        PackingParams k = m.packing;
        deriveRadii(k); // 0 = derived
        check("packing", "n", k.n);
        check("packing", "r_min", k.r_min);
        check("packing", "r_max", k.r_max);
        checkRadii(k);
        check("packing", "density", k.density);
        check("packing", "v_init", k.v_init);
        check("packing", "box", k.box);
        check("walls", "mass", m.walls.mass);
        check("walls", "f0", m.walls.f0);
        const PrepareParams& p = m.prepare;
        check("prepare", "fire_time", p.fire_time);
        check("prepare", "fire_ekin", p.fire_ekin);
        check("prepare", "fire_alpha", p.fire_alpha);
        check("prepare", "fire_f_alpha", p.fire_f_alpha);
        check("prepare", "fire_n_min", p.fire_n_min);
        check("prepare", "global_damping_time", p.global_damping_time);
        check("prepare", "particle_damping_time", p.particle_damping_time);
        check("prepare", "global_damping", p.global_damping);
        check("prepare", "particle_damping", p.particle_damping);
        const LoadParams& l = m.load;
        check("load", "alpha", l.alpha);
        check("load", "ramp_time", l.ramp_time);
        check("load", "stop_strain", l.stop_strain);
        check("load", "failure_strain", l.failure_strain);
        check("load", "max_time", l.max_time);
    } else {
        if (m.type == SceneType::Periodic) {
            check("packing", "lx", m.periodic.lx);
            check("packing", "ly", m.periodic.ly);
            finite("packing", "x_lo", m.periodic.x_lo);
            finite("packing", "y_lo", m.periodic.y_lo);
            finite("deform", "erate_y", m.periodic.erate_y);
        }
        for (Real r : m.particles.r) check("particles", "r", r);
        check("particles", "density", m.particles.density);
        check("run", "duration", m.duration);
    }
    const ContactParams& c = m.contact;
    check("contact", "kn", c.kn);
    check("contact", "kt", c.kt);
    check("contact", "gamma_n", c.gamma_n);
    check("contact", "gamma_t", c.gamma_t);
    check("contact", "mu", c.mu);
    check("integrator", "steps_per_contact", m.integrator.steps_per_contact);
    finite("integrator", "dt", m.integrator.dt);
    if (m.integrator.dt != 0) check("integrator", "dt", m.integrator.dt);
    check("integrator", "threads", m.integrator.threads);
    check("neighbor", "skin", m.neighbor.skin);
    check("checks", "max_overlap", m.checks.max_overlap);
    check("checks", "energy_tolerance", m.checks.energy_tolerance);
    check("checks", "interval", m.checks.interval);
    check("output", "sample_interval", m.output.sample_interval);
    check("output", "snapshot_interval", m.output.snapshot_interval);
    finite("output", "dense_interval", m.output.dense_interval);
    if (const std::string why = allowedDenseInterval(m.output.dense_interval, m.output.sample_interval); !why.empty())
        throw ModelError("output", "dense_interval",
                         "= " + showNumber(m.output.dense_interval) + " is out of range: must be " + why);
}

void validate(const PrecursorParams& p) {
    checkValue("events", "threshold", p.threshold);
    checkValue("events", "recovery", p.recovery);
    checkValue("events", "window", p.window);
    finite("events", "cell", p.cell);
    checkValue("events", "cell", p.cell);
    checkValue("events", "significance", p.significance);
    checkValue("events", "noise_cells", p.noise_cells);
    checkValue("events", "min_sliding", p.min_sliding);
}

} // namespace gs
