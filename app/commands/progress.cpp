#include "progress.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace gs {

const char* phaseName(Phase p) {
    switch (p) {
    case Phase::GlobalDamping: return "prepare:global-damping";
    case Phase::ParticleDamping: return "prepare:grain-damping";
    case Phase::Loading: return "loading";
    case Phase::Free: return "free";
    case Phase::Fire: return "prepare:fire";
    }
    return "?";
}

namespace {
std::string duration(double s) {
    if (!std::isfinite(s) || s < 0) return "?";
    const long v = std::lround(s);
    if (v >= 3600) return fmt::format("{}h{:02d}m", v / 3600, (v % 3600) / 60);
    if (v >= 60) return fmt::format("{}m{:02d}s", v / 60, v % 60);
    return fmt::format("{}s", v);
}
} // namespace

Progress::Progress(std::FILE* out, bool terminal, double log_every_seconds)
    : out_(out), terminal_(terminal), every_(terminal ? 0.5 : log_every_seconds) {
    start_ = last_ = std::chrono::steady_clock::now();
}

void Progress::onTick(const Simulation& sim) {
    if (start_step_ < 0) last_step_ = start_step_ = sim.state().step - kTickSteps;
    const auto now = std::chrono::steady_clock::now();
    const double el = std::chrono::duration<double>(now - last_).count();
    if (el < every_) return;
    rate_ = (sim.state().step - last_step_) / el;
    last_step_ = sim.state().step;
    last_ = now;
    print(sim);
}

void Progress::onSample(const Simulation&, const Sample& s) { last_sliding_ = s.sliding; }

void Progress::print(const Simulation& sim) {
    const State& st = sim.state();
    const Model& p = sim.params();
    const double sps = rate_; // the current rate: the cost per step changes as the packing forms
    // Time left to the scene's time limit (the run may end earlier, at stop_strain).
    Real t_end;
    bool upper = false;
    const bool walls = p.type == SceneType::Biaxial;
    if (!walls) {
        t_end = p.duration;
    } else {
        t_end = p.prepare.global_damping_time + p.prepare.particle_damping_time + p.load.max_time;
        upper = true;
    }
    const double eta = sps > 0 ? (t_end - st.time) / sim.dt() / sps : NAN;
    std::string line;
    if (!walls) { // free and periodic scenes: no walls, no load
        const char* phase = p.type == SceneType::Periodic ? "periodic" : phaseName(st.protocol.phase);
        line = fmt::format("{} t={:.4g}/{:.4g} step={} steps/s={:.0f} particle-steps/s={:.3g} ETA {}", phase, st.time,
                           t_end, st.step, sps, sps * st.particles.size(), duration(eta));
    } else {
        line = fmt::format("{} t={:.4g} f/f0={:.4f} strain={:.5f} M_s={:.0f} steps/s={:.0f} particle-steps/s={:.3g} ETA {}{}",
                           phaseName(st.protocol.phase), st.time, st.walls.f_applied_y / p.walls.f0, sim.strain(),
                           last_sliding_, sps, sps * st.particles.size(), upper ? "<=" : "", duration(eta));
    }
    if (terminal_) {
        std::fprintf(out_, "\r\033[K%s", line.c_str());
        dirty_ = true;
    } else {
        std::fprintf(out_, "%s\n", line.c_str());
    }
    std::fflush(out_);
}

void Progress::onPhase(const Simulation& sim, Phase phase) {
    finish();
    std::fprintf(out_, "t=%.6g: entering %s (ekin=%.3g)\n", sim.state().time, phaseName(phase), sim.kineticEnergy());
    std::fflush(out_);
}

void Progress::onFailure(const Simulation& sim) {
    finish();
    const auto& pr = sim.state().protocol;
    std::fprintf(out_, "t=%.6g: failure (strain crossed %g) at f/f0=%.5f\n", pr.t_failure,
                 sim.params().load.failure_strain, pr.f_over_f0_failure);
    std::fflush(out_);
}

void Progress::finish() {
    if (terminal_ && dirty_) {
        std::fprintf(out_, "\n");
        dirty_ = false;
    }
}

} // namespace gs
