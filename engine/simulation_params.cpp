// Simulation::setParams: parameters changed between two steps (kept apart from the step's
// own file, simulation.cpp).
#include "simulation.h"

#include "params_check.h"

#include <algorithm>

namespace gs {

void Simulation::setParams(const Model& params) {
    validate(params); // ModelError, before anything changes
    ProtocolState& pr = state_.protocol;
    // The applied load of now, under the old law; the new law is shifted to start from it.
    const bool loading = params_.type == SceneType::Biaxial && pr.phase == Phase::Loading;
    const Real tl = state_.time - pr.t_load_start;
    const Real before = loading ? loadForce(tl) : 0;
    params_ = params;
    frictionless_ready_ = false; // prepareModes derives them anew (a change of scheme)
    spin_ = true;
    ahead_ready_ = false; // the next drift anew (a new dt or scheme)
    if (loading && tl > 0) pr.load_offset += before - loadForce(tl);
    step_choice_ = chooseTimeStep(params_);
    dt_ = step_choice_.dt;
    t_c_ = step_choice_.t_c;
    // A stop condition that no longer holds (a larger load.stop_strain or load.max_time, a
    // longer run.duration) lets a finished run go on.
    if (pr.done) {
        const Real t = state_.time, half = Real(0.5) * dt_;
        if (params_.type != SceneType::Biaxial) pr.done = t >= params_.duration - half;
        else if (pr.phase == Phase::Loading)
            pr.done = strain() >= params_.load.stop_strain || tl >= params_.load.max_time - half;
    }
    // neighbor.skin: the list of now holds every pair within its own skin, so labelled with a
    // thinner one it is whole; a thicker skin (or neighbor.adaptive) takes effect at its rebuild.
    skin_ = params_.neighbor.skin * rmax_;
    state_.pairs.skin = std::min(state_.pairs.skin, skin_);
    initSchemeState(); // a change of integrator.scheme: Gear's derivatives from the forces of now
    // The drive of the next step is set by step() itself (updateDrive of t + dt); the forces
    // of now were computed under the old parameters, as a Verlet step expects.
}

} // namespace gs
