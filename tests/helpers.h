// Shared helpers of the test suite.
#pragma once

#include "params.h"
#include "setup.h"
#include "simulation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <sys/wait.h>
#include <vector>

namespace gs::test {

struct Disk {
    Real x, y, r, vx = 0, vy = 0, omega = 0;
};

// A free scene (no walls) with explicit disks.
inline SceneParams freeScene(const std::vector<Disk>& disks, Real duration = 1.0) {
    SceneParams p;
    p.type = SceneType::Free;
    p.name = "test";
    for (const Disk& d : disks) {
        p.particles.x.push_back(d.x);
        p.particles.y.push_back(d.y);
        p.particles.r.push_back(d.r);
        p.particles.vx.push_back(d.vx);
        p.particles.vy.push_back(d.vy);
        p.particles.omega.push_back(d.omega);
    }
    p.duration = duration;
    return p;
}

// A random gas of n disks in a square of side `box`, without overlaps.
inline SceneParams gasScene(int n, Real box, Real r, Real speed, unsigned long long seed) {
    Random rng(seed);
    std::vector<Disk> disks;
    int tries = 0;
    while (static_cast<int>(disks.size()) < n && tries++ < 1000000) {
        Disk d{rng.uniform(0, box), rng.uniform(0, box), r * rng.uniform(0.7, 1.0), rng.uniform(-speed, speed),
               rng.uniform(-speed, speed), rng.uniform(-speed, speed) / r};
        bool ok = true;
        for (const Disk& e : disks)
            if (std::hypot(d.x - e.x, d.y - e.y) < d.r + e.r) {
                ok = false;
                break;
            }
        if (ok) disks.push_back(d);
    }
    return freeScene(disks);
}

// The elastic frictionless gas (200 disks, gamma = mu = 0, 0.2 time units): the largest
// relative error of the total energy over the run, for a scheme and a time step. checks = false
// turns the run's own numerical checks off (the trajectory is the same either way).
inline Real elasticGasEnergyError(Real steps_per_contact, Scheme scheme = Scheme::Verlet, bool checks = true) {
    SceneParams p = gasScene(200, 0.3, 0.01, 1.0, 21);
    p.contact.gamma_n = p.contact.gamma_t = 0;
    p.contact.mu = 0;
    p.duration = 0.2;
    p.integrator.scheme = scheme;
    p.integrator.steps_per_contact = steps_per_contact;
    if (!checks) p.checks.interval = 0;
    Simulation sim(p, makeInitialState(p));
    const Real e0 = sim.state().energy0;
    Real err = 0;
    while (!sim.done()) {
        sim.step();
        err = std::max(err, std::abs(sim.kineticEnergy() + sim.elasticEnergy() - e0) / e0);
    }
    return err;
}

// Exact clamped linear spring-dashpot head-on collision (the force ends when kn d + g d'
// reaches 0), of reduced mass m_eff: returns {restitution, duration of the force}.
inline std::pair<Real, Real> exactCollision(Real kn, Real gamma, Real m_eff) {
    const Real w0 = std::sqrt(kn / m_eff), beta = gamma / (2 * m_eff);
    const Real w = std::sqrt(w0 * w0 - beta * beta);
    // F = 0 where tan(w t) = -2 beta w / (w0^2 - 2 beta^2), w t in (pi/2, pi].
    const Real wt = kPi - std::atan2(2 * beta * w, w0 * w0 - 2 * beta * beta);
    const Real t = wt / w;
    const Real e = -std::exp(-beta * t) * (std::cos(wt) - beta / w * std::sin(wt));
    return {e, t};
}

struct CommandResult {
    int code;
    std::string output; // stdout and stderr together
};

// Runs a shell command line and captures its output and exit code.
inline CommandResult runCommand(const std::string& cmd) {
    CommandResult r{-1, {}};
    FILE* p = popen((cmd + " 2>&1").c_str(), "r");
    if (!p) return r;
    char buf[4096];
    while (std::fgets(buf, sizeof buf, p)) r.output += buf;
    const int status = pclose(p);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

inline std::string grainscope() { return GRAINSCOPE_BIN; }
inline std::string sourceDir() { return GRAINSCOPE_SOURCE_DIR; }

// A fresh scratch directory for one test, under the system's temporary directory and named
// by NAME and the process: removed at the end of the test process when all its tests passed,
// kept (and its path printed) when one failed or GS_KEEP_SCRATCH=1.
std::string scratchDir(const std::string& name);

// `grainscope run ARGS -o FILE --quiet`, recorded once for all the test processes of this
// build (ctest runs every test in a process of its own, and a recording is what makes the
// end-to-end tests slow under the sanitizers): cached by ARGS and the binary's size and
// time, under a lock, in the system's temporary directory. Read the file (and the movies
// beside it) only; copy it to change it. Fails the calling test when the run fails.
std::string sharedRun(const std::string& args);

} // namespace gs::test
