#include "param_changes.h"

#include "scene_file.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <set>

namespace gs {

namespace {

// section -> keys that may change mid-run ("*": every key of the section).
const std::map<std::string, std::set<std::string>>& changeable() {
    static const std::map<std::string, std::set<std::string>> table = {
        {"load", {"alpha", "stop_strain", "failure_strain", "max_time"}},
        {"integrator", {"dt", "steps_per_contact", "scheme", "precision"}},
        {"prepare", {"global_damping", "particle_damping"}},
        {"contact", {"gamma_n", "gamma_t", "mu"}},
        {"checks", {"max_overlap", "energy_tolerance", "interval"}},
        {"neighbor", {"skin", "adaptive"}},
        {"output", {"sample_interval", "snapshot_interval", "dense_interval", "dense_snapshot_interval", "pretrigger",
                    "dense_window"}},
        {"render", {"*"}},
        {"run", {"duration"}},
        {"events", {"states"}}, // what is caught, not the rule
    };
    return table;
}

} // namespace

std::string whyNotChangeable(const std::string& section, const std::string& key) {
    const auto& t = changeable();
    if (auto it = t.find(section); it != t.end() && (it->second.count("*") || it->second.count(key))) return {};

    if (section == "scene")
        return "the scene's type, name and seed make another run: start it with `grainscope run`";
    if (section == "packing" || section == "particles" || section == "periodic")
        return "N, the radii, the density and the initial packing are fixed once the disks exist";
    if (section == "walls") return "the walls' mass and f0 are fixed for a run (f0 is the load's reference f/f0)";
    if (section == "contact")
        return "kn and kt set the contact time and the springs' history; only gamma_n, gamma_t and mu may change";
    if (section == "prepare")
        return "the preparation's stages and their durations are fixed; only their damping rates may change";
    if (section == "load") return "the ramp shapes the load history; alpha, the stop and failure strains and max_time may change";
    if (section == "integrator") return "only dt, steps_per_contact, scheme and precision may change";
    if (section == "output" && key == "series") return "the /series columns are fixed for a run file";
    if (section == "events")
        return "the precursor rule is fixed for a run; `grainscope events FILE --set events.KEY=VALUE` rebuilds the "
               "table offline with other parameters";
    return "it is not a changeable parameter";
}

std::vector<std::string> changeableKeys() {
    std::vector<std::string> out;
    for (const auto& [section, keys] : changeable())
        for (const std::string& k : keys) out.push_back(section + "." + (k == "*" ? std::string("*") : k));
    return out;
}

SceneParams changedScene(const SceneParams& current, const std::vector<Override>& overrides,
                         const std::string& origin) {
    for (const Override& o : overrides) {
        if (!isSceneKey(o.section, o.key)) {
            std::string list;
            for (const std::string& k : changeableKeys()) list += (list.empty() ? "" : ", ") + k;
            throw SceneError(fmt::format("{} {}.{}: there is no such scene key; those that may change in the middle of "
                                         "a run are {}",
                                         origin, o.section, o.key, list));
        }
        if (const std::string why = whyNotChangeable(o.section, o.key); !why.empty())
            throw SceneError(fmt::format("{} {}.{}: may not change in the middle of a run: {}", origin, o.section, o.key,
                                         why));
    }
    // The resolved scene with the overrides, through the scene loader's own checks.
    SceneParams next = parseScene(sceneToToml(current), origin, overrides);
    // An explicit dt stays unless changed; steps_per_contact alone derives dt again.
    for (const Override& o : overrides)
        if (o.section == "integrator" && o.key == "steps_per_contact" &&
            std::none_of(overrides.begin(), overrides.end(),
                         [](const Override& q) { return q.section == "integrator" && q.key == "dt"; }))
            next.integrator.dt = 0;
    return next;
}

} // namespace gs
