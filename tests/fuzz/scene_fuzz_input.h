// Shared by the fuzz targets and the regression test (tests/test_fuzz_corpus.cpp):
// how a fuzz input is split into a scene text and --set overrides, and the round-trip
// check. An input is TOML text, optionally followed by a line "#--set" (a TOML comment,
// so a corpus file stays a valid scene) and then one override "section.key=value" a line.
#pragma once

#include "engine/params.h"
#include "scene/scene_file.h"
#include "engine/setup.h"
#include "engine/simulation.h"

#include <cstring>
#include <string>
#include <string_view>
#include <vector>

namespace gs::fuzz {

inline constexpr std::string_view kSetSeparator = "\n#--set\n";

struct FuzzInput {
    std::string scene;
    std::vector<std::string> sets; // raw --set arguments
};

inline FuzzInput splitInput(std::string_view data) {
    FuzzInput in;
    const auto sep = data.find(kSetSeparator);
    if (sep == std::string_view::npos) {
        in.scene = std::string(data);
        return in;
    }
    in.scene = std::string(data.substr(0, sep + 1));
    std::string_view rest = data.substr(sep + kSetSeparator.size());
    while (!rest.empty()) {
        const auto nl = rest.find('\n');
        const std::string_view line = rest.substr(0, nl);
        if (!line.empty()) in.sets.emplace_back(line);
        if (nl == std::string_view::npos) break;
        rest.remove_prefix(nl + 1);
    }
    return in;
}

template <class T>
bool sameBits(const T& a, const T& b) {
    return std::memcmp(&a, &b, sizeof(T)) == 0;
}

inline bool sameBits(const std::vector<Real>& a, const std::vector<Real>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(Real)) == 0);
}

// Every field of the resolved scene, bit for bit (0.0 and -0.0 differ, as in a resumed run).
inline bool sameScene(const SceneParams& a, const SceneParams& b) {
    const auto& pa = a.particles;
    const auto& pb = b.particles;
    const auto& c = a.contact;
    const auto& d = b.contact;
    return a.type == b.type && a.name == b.name && a.seed == b.seed && a.packing.n == b.packing.n &&
           sameBits(a.packing.r_min, b.packing.r_min) && sameBits(a.packing.r_max, b.packing.r_max) &&
           sameBits(a.packing.density, b.packing.density) && sameBits(a.packing.v_init, b.packing.v_init) &&
           sameBits(a.packing.box, b.packing.box) && sameBits(pa.x, pb.x) && sameBits(pa.y, pb.y) &&
           sameBits(pa.r, pb.r) && sameBits(pa.vx, pb.vx) && sameBits(pa.vy, pb.vy) &&
           sameBits(pa.omega, pb.omega) && sameBits(pa.density, pb.density) && sameBits(c.kn, d.kn) &&
           sameBits(c.kt, d.kt) && sameBits(c.gamma_n, d.gamma_n) && sameBits(c.gamma_t, d.gamma_t) &&
           sameBits(c.mu, d.mu) && sameBits(a.walls.mass, b.walls.mass) && sameBits(a.walls.f0, b.walls.f0) &&
           a.prepare.method == b.prepare.method &&
           sameBits(a.prepare.global_damping_time, b.prepare.global_damping_time) &&
           sameBits(a.prepare.particle_damping_time, b.prepare.particle_damping_time) &&
           sameBits(a.prepare.global_damping, b.prepare.global_damping) &&
           sameBits(a.prepare.particle_damping, b.prepare.particle_damping) &&
           sameBits(a.load.alpha, b.load.alpha) && sameBits(a.load.ramp_time, b.load.ramp_time) &&
           sameBits(a.load.stop_strain, b.load.stop_strain) &&
           sameBits(a.load.failure_strain, b.load.failure_strain) && sameBits(a.load.max_time, b.load.max_time) &&
           a.integrator.scheme == b.integrator.scheme &&
           sameBits(a.integrator.steps_per_contact, b.integrator.steps_per_contact) &&
           sameBits(a.integrator.dt, b.integrator.dt) && sameBits(a.neighbor.skin, b.neighbor.skin) &&
           sameBits(a.checks.max_overlap, b.checks.max_overlap) &&
           sameBits(a.checks.energy_tolerance, b.checks.energy_tolerance) &&
           a.checks.interval == b.checks.interval &&
           sameBits(a.output.sample_interval, b.output.sample_interval) &&
           sameBits(a.output.snapshot_interval, b.output.snapshot_interval) && sameBits(a.duration, b.duration) &&
           a.integrator.threads == b.integrator.threads && a.integrator.precision == b.integrator.precision &&
           a.packing_file == b.packing_file && a.packing_format == b.packing_format &&
           sameBits(a.periodic.x_lo, b.periodic.x_lo) && sameBits(a.periodic.y_lo, b.periodic.y_lo) &&
           sameBits(a.periodic.lx, b.periodic.lx) && sameBits(a.periodic.ly, b.periodic.ly) &&
           sameBits(a.periodic.erate_y, b.periodic.erate_y);
}

// What `grainscope run` does with the input: the --set arguments parsed, then the scene
// with them applied. Throws SceneError for bad input, nothing else.
inline SceneParams parseInput(const FuzzInput& in) {
    std::vector<Override> overrides;
    for (const std::string& s : in.sets) overrides.push_back(parseOverride(s));
    return parseScene(in.scene, "fuzz.toml", overrides);
}

// The resolved scene survives sceneToToml -> parseScene unchanged: the same text and the
// same bits. Returns "" or what went wrong.
inline std::string checkRoundTrip(const SceneParams& p) {
    const std::string text = sceneToToml(p);
    SceneParams q;
    try {
        q = parseScene(text, "round trip");
    } catch (const SceneError& e) {
        return std::string("the resolved scene does not parse back: ") + e.what() + "\n" + text;
    }
    if (sceneToToml(q) != text) return "the resolved text changes in a round trip:\n" + text + "\n---\n" + sceneToToml(q);
    if (!sameScene(p, q)) return "the resolved scene changes in a round trip:\n" + text;
    return {};
}

// What fuzz_setup does with a scene that loads: set it up and take a few steps.
// SetupError and NumericalError are the documented outcomes of a bad scene and are
// swallowed; anything else escapes. Large scenes are skipped (memory and time).
inline void setUpAndStep(const SceneParams& p, int steps = 20) {
    if (p.type == SceneType::Biaxial && p.packing.n > 256) return;
    if (p.type == SceneType::Free && p.particles.x.size() > 64) return;
    // A periodic scene's disks come from its packing file, which parseScene does not read
    // (loadScene does): there is nothing to set up.
    if (p.type == SceneType::Periodic) return;
    try {
        Simulation sim(p, makeInitialState(p));
        for (int k = 0; k < steps && !sim.done(); ++k) sim.step();
    } catch (const SetupError&) {
    } catch (const NumericalError&) {
    }
}

} // namespace gs::fuzz
