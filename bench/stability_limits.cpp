// The largest stable time step of each integrator, measured: for each scheme named on the
// command line and each case below, the smallest steps_per_contact at which the case runs
// without a numerical failure (bisection between 1 and 50; the energy check and the others
// run every step). dt = tau / steps_per_contact with tau the time scale that sets dt for the
// scene (engine/stability.h; the contact time t_c for every case here but the overdamped
// pair and the light wall), so the figures compare with the isolated-mode limits printed
// beside them (the steps_per_contact at which dt reaches h of the stiffest mode).
//
//   grainscope_bench_stability [--scheme NAME]... [--span K]
//
// --span K: how long each packing case runs, in units of tau (default 1000; pairs: 3).
// Schemes go through the scene reader by name (integrator.scheme = NAME): a scheme it accepts
// joins the table; bench/stability_limits.sh passes every scheme the reader accepts.
// The scene reader itself refuses steps_per_contact beyond the isolated limit; this program
// sets it on the parameters directly to go beyond.
#include "scene/scene_file.h"
#include "engine/setup.h"
#include "engine/simulation.h"
#include "engine/stability.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <optional>
#include <string>
#include <vector>

using namespace gs;

namespace {

std::string pairScene(const std::string& name, double angle_deg, double gamma, double mu) {
    const double a = angle_deg * kPi / 180, v = 0.1, r = 0.005;
    char buf[1024];
    std::snprintf(buf, sizeof buf,
                  "[scene]\ntype = \"free\"\nname = \"%s\"\n[particles]\nx = [%.17g, %.17g]\ny = [0.0, 0.0]\n"
                  "r = [%g, %g]\nvx = [%.17g, 0.0]\nvy = [%.17g, 0.0]\n[contact]\nkn = 1600.0\ngamma_n = %g\nmu = %g\n"
                  "[run]\nduration = 1.0\n",
                  name.c_str(), -r * 1.0001, r * 1.0001, r, r, v * std::cos(a), v * std::sin(a), gamma, mu);
    return buf;
}

struct Case {
    std::string name;
    std::function<SceneParams(const std::string& scheme)> scene; // at a safe steps_per_contact
    std::optional<State> start;                                   // prepared state (packings)
    double span_tc = 3;                                           // run time in units of tau
};

// Runs the case at `spc`: true if no numerical failure.
bool stable(const Case& c, SceneParams p, const State* start, double spc, double span_tc) {
    p.integrator.steps_per_contact = spc;
    p.integrator.dt = 0;
    p.integrator.threads = 1;
    p.checks.interval = 1;
    const TimeStepChoice ch = chooseTimeStep(p);
    const double tau = ch.dt * spc;
    try {
        Simulation sim(p, start ? *start : makeInitialState(p), /*forces_valid=*/start != nullptr);
        const double t_end = sim.state().time + span_tc * tau;
        const std::int64_t max_steps = static_cast<std::int64_t>(std::ceil(span_tc * spc)) + 10;
        for (std::int64_t k = 0; k < max_steps && sim.state().time < t_end && !sim.done(); ++k) sim.step();
        sim.checkState();
    } catch (const NumericalError&) {
        return false;
    }
    (void)c;
    return true;
}

} // namespace

int main(int argc, char** argv) {
    std::vector<std::string> schemes;
    double packing_span = 1000;
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        if (a == "--scheme" && k + 1 < argc) schemes.push_back(argv[++k]);
        else if (a == "--span" && k + 1 < argc) packing_span = std::atof(argv[++k]);
        else {
            std::fprintf(stderr, "usage: %s [--scheme NAME]... [--span K]\n", argv[0]);
            return 2;
        }
    }
    if (schemes.empty()) schemes.push_back("verlet");
    std::printf("| scheme | case | isolated limit: steps_per_contact > | accepted: steps_per_contact > | measured: fails below | stiffest mode (set by) |\n");
    std::printf("|---|---|---|---|---|---|\n");
    for (const std::string& scheme : schemes) {
        const std::vector<Override> ov{parseOverride("integrator.scheme=" + scheme)};
        SceneParams probe;
        try {
            probe = parseScene(pairScene("probe", 0, 0, 0), "bench", ov);
        } catch (const std::exception& e) {
            std::fprintf(stderr, "scheme %s: %s\n", scheme.c_str(), e.what());
            return 2;
        }
        std::vector<Case> cases;
        auto pair = [&](std::string name, double angle, double gamma, double mu) {
            cases.push_back({name, [=](const std::string&) { return parseScene(pairScene(name, angle, gamma, mu), "bench", ov); },
                             std::nullopt, 3});
        };
        pair("undamped pair, head-on", 0, 0, 0);
        pair("damped pair, head-on (gamma = 0.19)", 0, 0.19, 0);
        pair("overdamped pair, head-on (gamma = 100)", 0, 100, 0);
        pair("pair with friction, 30 deg (gamma = 0.19, mu = 0.25)", 30, 0.19, 0.25);
        // The jammed packing: biaxial_tiny prepared at its own step, then loaded (friction on).
        auto packing = [&](std::string name, std::vector<Override> extra) {
            std::vector<Override> o = ov;
            o.insert(o.end(), extra.begin(), extra.end());
            o.push_back(parseOverride("render.views=[]"));
            SceneParams p = loadScene(GRAINSCOPE_SOURCE_DIR "/scenes/biaxial_tiny.toml", o);
            p.integrator.threads = 1;
            Simulation sim(p, makeInitialState(p));
            while (sim.state().protocol.phase != Phase::Loading) sim.step();
            for (int k = 0; k < 2000; ++k) sim.step(); // into the loading, contacts sticking and sliding
            Case c{name, [=](const std::string&) { return p; }, sim.state(), packing_span};
            cases.push_back(std::move(c));
        };
        packing("jammed packing (biaxial_tiny, N = 256, loading)", {});
        packing("jammed packing, light walls (walls.mass = 1e-4)", {parseOverride("walls.mass=1e-4")});
        // The paper's disk size (N = 16384: r_max = 3.5e-3), where the dashpots weigh most.
        packing("jammed packing, the paper's disks (r_max = 3.5e-3, box 0.125, f0 = 0.1)",
                {parseOverride("packing.r_max=3.5e-3"), parseOverride("packing.box=0.125"), parseOverride("walls.f0=0.1")});
        for (const Case& c : cases) {
            const SceneParams p = c.scene(scheme);
            const State* start = c.start ? &*c.start : nullptr;
            // Isolated limit: the steps_per_contact at which dt reaches h of the stiffest mode.
            SceneParams q = p;
            q.integrator.steps_per_contact = 1;
            const TimeStepChoice ch = chooseTimeStep(q);
            double iso = 0, accepted = 0;
            std::string mode;
            for (const StabilityLimit& l : ch.limits) {
                if (ch.dt / l.h > iso) {
                    iso = ch.dt / l.h;
                    mode = l.name;
                }
                accepted = std::max(accepted, ch.dt / l.h_accept);
            }
            double lo = 1, hi = 50;
            if (!stable(c, p, start, hi, c.span_tc)) {
                std::printf("| %s | %s | %.3g | %.3g | fails at 50 | %s |\n", scheme.c_str(), c.name.c_str(), iso, accepted,
                            mode.c_str());
                continue;
            }
            if (stable(c, p, start, lo, c.span_tc)) hi = lo;
            while (hi - lo > 0.01 * hi) {
                const double mid = 0.5 * (lo + hi);
                (stable(c, p, start, mid, c.span_tc) ? hi : lo) = mid;
            }
            std::printf("| %s | %s | %.3g | %.3g | %.3g | %s (%s) |\n", scheme.c_str(), c.name.c_str(), iso, accepted, hi,
                        mode.c_str(), ch.set_by.c_str());
            std::fflush(stdout);
        }
        // Past the tangential limit the packings that survive chatter: the Coulomb cap bounds
        // the unstable tangential mode, and contacts flip between closed and sliding. Flips
        // (C->S and S->C) per contact and per unit of tau, and the share of sliding contacts.
        std::printf("\n| scheme | case | steps_per_contact | dt/h (tangential) | flips per contact per tau | sliding share |\n");
        std::printf("|---|---|---|---|---|---|\n");
        for (const Case& c : cases) {
            if (!c.start) continue;
            for (double spc : {50.0, 20.0, 10.0, 8.0, 6.0, 5.0, 4.0}) {
                SceneParams p = c.scene(scheme);
                p.integrator.steps_per_contact = spc;
                p.integrator.threads = 1;
                p.checks.interval = 100;
                const TimeStepChoice ch = chooseTimeStep(p);
                double ratio = 0;
                for (const StabilityLimit& l : ch.limits)
                    if (l.name == "tangential") ratio = ch.dt / l.h;
                const double tau = ch.dt * spc;
                try {
                    Simulation sim(p, *c.start, true);
                    const auto before = sim.state().transitions;
                    const double t_end = sim.state().time + 200 * tau;
                    double sliding = 0, touching = 0;
                    while (sim.state().time < t_end && !sim.done()) {
                        sim.step();
                        for (ContactStatus st : sim.state().pairs.status) {
                            sliding += st == ContactStatus::Sliding;
                            touching += st != ContactStatus::Open;
                        }
                    }
                    const auto& after = sim.state().transitions;
                    const double flips = double(after[kCS] - before[kCS] + after[kSC] - before[kSC]);
                    const double steps = 200 * spc;
                    std::printf("| %s | %s | %g | %.3g | %.3g | %.3g |\n", scheme.c_str(), c.name.c_str(), spc, ratio,
                                flips / (touching / steps) / 200, sliding / touching);
                } catch (const NumericalError&) {
                    std::printf("| %s | %s | %g | %.3g | failed | |\n", scheme.c_str(), c.name.c_str(), spc, ratio);
                }
                std::fflush(stdout);
            }
        }
    }
    return 0;
}
