// The ranges of the engine's parameters, written once: each key's rule (what it allows), the
// check of a whole model against them, and the typed error that names what is wrong. The
// scene file's reader (app/scene/scene_file.cpp) checks each value with the same rules as it reads
// it and turns a ModelError into its "FILE: [section] key = value ..." message; Simulation's
// constructor calls validate(), so a model built in C++ is refused the same way.
// Not here: what only a scene file can get wrong (types, unknown keys, array lengths, free
// disks that overlap) and the stability limits of the time step (scene_file.cpp refuses a
// dt at or past one; a Simulation built past one runs and its checks stop it).
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace gs {

struct Model;
struct PackingParams;
struct IntegratorParams;
struct ContactParams;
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
// show it ("> 0", "in (0, 1): a fraction of the maximum of M_s"). Integer keys (packing.n,
// checks.interval, ...) take their value as a double. Throws std::logic_error for a key
// that has no rule here.
std::string allowedValue(std::string_view section, std::string_view key, double v);
// output.dense_interval's rule, which depends on output.sample_interval.
std::string allowedDenseInterval(double v, double sample_interval);

// Throws ModelError for `section.key = v` out of range ("= v is out of range: must be ...").
void checkValue(std::string_view section, std::string_view key, double v);
// The rules between keys: packing.r_min <= packing.r_max (part of validate); and the scene
// file's policy that integrator.scheme = gear goes only without friction (contact.mu = 0),
// measured on packings (docs/stability.md), which validate() leaves out: a model built in
// C++ may run Gear with friction where no contact slides (the scheme tests do).
void checkRadii(const PackingParams& p);
void checkSchemeFriction(const IntegratorParams& i, const ContactParams& c);

// Every range of the model that applies to its scene type (a finite number first, then its
// rule; packing radii of 0 are derived first, integrator.dt = 0 means derived): throws
// ModelError for the first key out of range.
void validate(const Model& m);
// The precursor rule's parameters ([events] threshold, recovery, window).
void validate(const PrecursorParams& p);

// A number as the messages show it (the shortest text that reads back the same; fmt's "{}").
std::string showNumber(double v);

} // namespace gs
