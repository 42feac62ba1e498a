// The ranges of the engine's parameters, written once: each key's rule (what it allows), the
// check of a whole parameter struct against them, and the typed error that names what is wrong.
// The scene file's reader (app/scene_file.cpp) checks each value with the same rules as it
// reads it, and turns a ModelError into its "FILE: [section] key = value ..." message.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace gs {

struct PrecursorParams;

// A parameter out of its range: the section and key as a scene file spells them, and the
// rest of the sentence (`detail`, e.g. "= -1 is out of range: must be > 0"). what() is
// "[section] key detail".
class ModelError : public std::invalid_argument {
public:
    ModelError(std::string section, std::string key, std::string detail);
    const std::string& section() const { return section_; }
    const std::string& key() const { return key_; }
    const std::string& detail() const { return detail_; }

private:
    std::string section_, key_, detail_;
};

// What `section.key` allows: "" when v is allowed, else the allowed range as the messages
// show it ("> 0", "in (0, 1): a fraction of the maximum of M_s"). Throws std::logic_error
// for a key that has no rule here.
std::string allowedValue(std::string_view section, std::string_view key, double v);

// Throws ModelError for `section.key = v` out of range (the detail "= v is out of range:
// must be ...", v shown as the scene reader shows it).
void checkValue(std::string_view section, std::string_view key, double v);

// The precursor rule's parameters ([events] threshold, recovery, window).
void validate(const PrecursorParams& p);

} // namespace gs
