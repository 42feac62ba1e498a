// One simulation: read-only parameters, mutable state, and the time step.
//
// The step reads as its stages (see step()):
//   predict   half kick and drift of disks and walls          (reads f, writes v, x)
//   drive     protocol sets applied wall forces, damping and friction for t + dt
//   neighbours rebuild the Verlet list past half the skin      (reads x, writes pairs)
//   forces    pairs, walls, damping                           (reads x, v, writes f, pairs)
//   integrate second half kick                                (reads f, writes v)
//   protocol  strain, failure and stop conditions             (reads walls)
#pragma once

#include "params.h"
#include "state.h"

#include <chrono>
#include <stdexcept>
#include <string>

namespace gs {

// Raised when the integration goes wrong; the message names the quantity, the step
// and the likely cause. The state is then unusable: keep the last good checkpoint.
class NumericalError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Wall-clock seconds spent in each stage.
struct StepProfile {
    double predict = 0, neighbors = 0, forces = 0, integrate = 0, checks = 0;
    std::int64_t steps = 0;
};

// What the protocol asks of the force computation during one step.
struct Drive {
    Real mu = 0;                // friction between disks
    Real global_damping = 0;    // c_g (damps the centre-of-mass velocity)
    Real particle_damping = 0;  // c_p (damps each disk's velocity and spin)
};

class Simulation {
public:
    // `state` must hold the disks (and walls for biaxial scenes); forces are computed
    // at once unless `forces_valid` (a restored checkpoint) says they already are.
    Simulation(const SceneParams& params, State state, bool forces_valid = false);

    void step();

    const SceneParams& params() const { return params_; }
    const State& state() const { return state_; }
    State& mutableState() { return state_; } // tests and setup only
    Real dt() const { return dt_; }
    Real skin() const { return skin_; }
    const StepProfile& profile() const { return profile_; }
    const Drive& drive() const { return drive_; }

    // Applied vertical force of the biaxial load at loading time tl.
    Real loadForce(Real tl) const;
    Real strain() const;
    bool done() const { return state_.protocol.done; }

    // Mechanical energies.
    Real kineticEnergy() const;      // disks: translation + rotation
    Real wallKineticEnergy() const;
    Real elasticEnergy() const;      // springs of disk and wall contacts

    // Rebuilds the neighbour list now (tests: reorder checks).
    void rebuildNeighbors(bool reorder);
    // Moves disks to other storage slots (new slot k takes old slot perm[k]).
    void permuteParticles(const std::vector<Index>& perm);

    // The O(N) checks (NaN, energy balance); throws NumericalError.
    void checkState() const;

private:
    void updateDrive(Real t);
    void predict();
    void updateNeighbors();
    void computeForces(Real spring_dt);
    void computePairForces(Real spring_dt);
    void computeWallForces();
    void applyDamping();
    void integrate();
    void advanceProtocol();

    [[noreturn]] void fail(const std::string& what) const;

    SceneParams params_;
    State state_;
    Drive drive_;
    Real dt_ = 0;
    Real skin_ = 0;
    Real t_c_ = 0;
    Real max_step_disp2_ = 0; // largest squared displacement in the last drift
    Id fastest_ = -1;         // the disk that made it
    Real max_overlap_excess_ = 0;
    Index worst_pair_ = -1;
    StepProfile profile_;
};

// Time step of a scene: integrator.dt, or t_c / steps_per_contact with t_c the
// contact time of the lightest possible pair.
Real timeStep(const SceneParams& p);
Real lightestPairContactTime(const SceneParams& p);

} // namespace gs
