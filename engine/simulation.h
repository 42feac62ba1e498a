// One simulation: read-only parameters, mutable state, and the time step.
//
// The step reads as its stages (see step()):
//   predict   half kick and drift of disks and walls          (reads f, writes v, x)
//             (integrator.scheme: "verlet" half kick and drift, "euler" full kick and
//             drift, "gear" the Taylor predictor of x, v and the higher derivatives)
//   drive     protocol sets applied wall forces, damping and friction for t + dt
//   neighbours rebuild the Verlet list past half its skin       (reads x, writes pairs)
//   forces    pairs, walls, damping, and the disks' second half kick
//                                                             (reads x, v, writes f, v, pairs)
//   integrate verlet: the walls' second half kick; gear: the corrector of disks and walls;
//             the periodic box's deformation
//   protocol  strain, failure and stop conditions             (reads walls)
//
// The loops run on integrator.threads worker threads; a given thread count gives
// bit-identical results (see parallel.h), and so far every thread count gives the
// same results as one thread.
#pragma once

#include "kernels.h"
#include "parallel.h"
#include "params.h"
#include "stability.h"
#include "state.h"

#include <array>
#include <chrono>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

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
    double pairs = 0; // the force pass: pairs and, chunk by chunk, the disks' sums, walls, damping, kick
                      // (part of forces; the rest: the chunks left to a second stage, the wall totals)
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
    // at once unless `forces_valid` (a restored checkpoint) says they already are; such a
    // state must carry its list's reference positions (std::invalid_argument otherwise).
    // `reserved_threads`: cores that something else beside the engine keeps busy (the
    // renderer's thread while filming); the default thread count leaves them free.
    Simulation(const Model& params, State state, bool forces_valid = false, int reserved_threads = 0);

    void step();

    const Model& params() const { return params_; }
    const State& state() const { return state_; }
    // Between steps, on the thread that steps: a() on this thread and b() on one of the step's
    // workers at the same time (one after the other with one thread). For reads of the state
    // (measure's series rows); the pool is the step's, so never while another thread steps.
    template <class A, class B>
    void alongside(A&& a, B&& b) const {
        if (threads_ < 2) {
            a();
            b();
            return;
        }
        pool_->run([&](int t) {
            if (t == 0) a();
            else if (t == 1) b();
        });
    }
    // The status changes counted since the last series row start again (the runner, after a row).
    void resetSampleTransitions() { state_.transitions_sample.fill(0); }
    // Tests and setup only; what the step derived from the state (prepareModes) is derived anew.
    State& mutableState() {
        frictionless_ready_ = false;
        spin_ = true;
        ahead_ready_ = false;
        return state_;
    }
    Real dt() const { return dt_; }
    // How dt was chosen: the stability limits of the scene and the one that set it.
    const TimeStepChoice& timeStepChoice() const { return step_choice_; }
    Real skin() const { return skin_; }            // neighbor.skin as a length: the largest list skin
    Real listSkin() const { return state_.pairs.skin; } // the skin of the list now (neighbor.adaptive)
    const StepProfile& profile() const { return profile_; }
    int threads() const { return threads_; }
    const Drive& drive() const { return drive_; }
    // M_s after the last force pass: the disk pairs sliding at the end of the last step (the
    // count the pass makes anyway; measure()'s `sliding` of the same state). The precursor
    // watch averages it over every step (precursor_watch.h).
    std::int64_t slidingPairs() const { return last_sliding_; }

    // Applied vertical force of the biaxial load at loading time tl.
    Real loadForce(Real tl) const;
    Real strain() const;
    bool done() const { return state_.protocol.done; }

    // Mechanical energies.
    Real kineticEnergy() const;      // disks: translation + rotation
    Real wallKineticEnergy() const;
    Real elasticEnergy() const;      // springs of disk and wall contacts
    // What the energy check bounds: kinetic + elastic energy minus State::reset_energy (the
    // springs' energy that the Coulomb rescaling made or removed). For the exact law it can
    // only fall, but by the walls' work: d/dt = P_walls - gamma_n vn^2 - gamma_t rate^2.
    Real checkedEnergy() const;

    // Rebuilds the neighbour list now (tests: reorder checks).
    void rebuildNeighbors(bool reorder);
    // Moves disks to other storage slots (new slot k takes old slot perm[k]).
    void permuteParticles(const std::vector<Index>& perm);

    // Changes the parameters between two steps (grainscope step's `set`, resume --set):
    // the time step is derived again, and a change of load.alpha keeps the applied load
    // continuous (the rate changes from now on; ProtocolState::load_offset), a stop
    // condition that no longer holds lets a finished run go on, and a new neighbor.skin or
    // neighbor.adaptive applies from the list's next rebuild (a thinner skin at once). The
    // caller allows only what may change mid-run (app/scene/param_changes.h): not N, radii, masses,
    // stiffnesses or the scene type. Implemented in simulation_params.cpp.
    void setParams(const Model& params);

    // The O(N) checks (NaN, energy balance); throws NumericalError.
    void checkState() const;

private:
    friend struct SimulationProbe; // tests/test_kernels.cpp: the step's own sums against the public ones
    void updateDrive(Real t);
    void predict();
    void predictDisks(Real h, Real dt); // predict's own pass over the disks
    void takeAhead();                   // predict from the step before's ahead buffers
    void predictGear();
    void correctGear();
    void initSchemeState(); // Gear's derivatives from the forces of now (or none for the others)
    void collectRangeMax(Real dt); // after predict/predictGear: the largest moves, and the disk past the skin
    void updateNeighbors();
    Real nextSkin() const;                    // neighbor.adaptive: the skin of the next list
    void rebuildList(Real skin, bool reorder); // the list for `skin` as of this step
    void accountBoxWork(); // a deforming periodic box's work since the last check (before checkState)
    void checkStateThreaded();    // checkState with the sums' terms on the worker threads (the step's)
    Real checkedEnergyThreaded(); // checkedEnergy, the terms on the worker threads (the same bits)
    void checkFinite(Real sum) const;
    void checkEnergy(Real e) const;
    template <class Term>
    Real orderedSum(Index n, Real sum, Term term);
    void computeForces(Real spring_dt, bool kick);
    void prepareModes(); // a frictionless phase's zeros, and whether any disk turns (spin_)
    template <class T>
    void forcePass(Real spring_dt, kernel::ChunkFinish finish, kernel::PairStats& total);
    void refreshScratch();
    kernel::ChunkFinish prepareFinish(bool kick);
    void finishDeferred(kernel::ChunkFinish finish, bool sliding);
    void sumWallTouches(const std::vector<std::vector<kernel::WallTouch>>& lists);
    void integrate();
    void relax();
    void deform();
    void advanceProtocol();
    void findWorstPair();
    template <class F>
    void forEachRange(std::int64_t n, F&& fn); // fn(t, begin, end) on the worker threads

    // Throws NumericalError: the step, `what` went wrong, and the likely cause (the
    // stability limit closest to dt; `otherwise` where dt sits well inside every limit).
    [[noreturn]] void fail(const std::string& what, const std::string& otherwise = {}) const;

    Model params_;
    State state_;
    Drive drive_;
    Real dt_ = 0;
    Real skin_ = 0; // neighbor.skin r_max
    Real rmax_ = 0;
    Real t_c_ = 0;
    TimeStepChoice step_choice_;
    Real max_step_disp2_ = 0; // largest squared displacement in the last drift
    Id fastest_ = -1;         // the disk that made it
    Real max_overlap_excess_ = 0;
    std::int64_t last_sliding_ = 0;
    Index worst_pair_ = -1;
    Real max_ref_disp2_ = 0;  // largest squared displacement since the last rebuild
    Real fire_ekin_ = std::numeric_limits<Real>::infinity(); // kinetic energy at the last FIRE step
    struct WallsBefore { Real x_right = 0, y_top = 0, fax = 0, fay = 0; } walls_before_; // Gear: the step's start
    StepProfile profile_;
    // Derived data and per-thread buffers (not state).
    int threads_ = 1;
    std::shared_ptr<WorkerPool> pool_;
    kernel::PairScratch scratch_;
    std::vector<kernel::PairStats> pair_stats_;
    kernel::PairForces pair_forces_; // the pair pass's results, for the per-disk pass
    // prepareModes: whether the disks turn (false: predict and the per-disk pass leave the
    // rotation out), and whether the frictionless zeros of the springs, tangential forces and
    // (spin_ false) torques are in place. Derived from the state, never stored.
    bool spin_ = true;
    bool frictionless_ready_ = false;
    kernel::AccumulateInput accumulate_in_; // the per-disk pass's input of this step
    // kernel::packRecords of the disks for the force pass (double on AVX-512: usesRecords()),
    // at records_ in records_buf_; fresh when predict packed them after its drift and no
    // rebuild has renumbered the disks since (otherwise the force pass packs them itself).
    kernel::Records records_buf_;
    Real* records_ = nullptr;
    bool records_fresh_ = false;
    // Velocity Verlet's next half kick and drift, done by the per-disk pass of the step before
    // (kernel::AccumulateInput::ahead): x, y, vx, vy, theta, omega of the next step, swapped in
    // by predict; each chunk's largest speed and displacement since the rebuild. Ready from the
    // end of that step's force pass to the next predict, unless anything changed the state,
    // the parameters or the order of the disks in between (mutableState, setParams,
    // permuteParticles, a rebuild of the list).
    std::array<std::vector<Real>, 6> ahead_;
    std::vector<std::int64_t> ahead_moves_;
    bool ahead_ready_ = false;
    bool aheadPossible() const; // this step's per-disk pass may do the next half kick and drift
    bool usesRecords() const;
    void reserveRecords() { records_ = records_buf_.reserve(state_.particles.size()); }
    std::vector<std::vector<Index>> reset_bounds_; // per thread: kernel::resetPieces of its disks
    std::vector<char> deferred_;     // per chunk: finished in the second stage (refreshScratch)
    bool deferred_any_ = false, deferred_all_ = false;
    std::vector<std::vector<kernel::WallTouch>> touches_;      // per thread (chunks by range)
    std::vector<std::vector<kernel::WallTouch>> touches_item_; // per item (chunks taken in turn)
    ItemQueue items_; // the force pass's items, when the threads take them in turn (itemised())
    bool itemised() const { return deferred_all_ && threads_ > 1; }
    struct RangeMax { Real v2 = 0, ref2 = 0; }; // largest speed and displacement, squared
    std::vector<RangeMax> range_max_;
    std::vector<Real> partial_; // chunk sums of fixed-size reductions
    std::vector<Real> terms_;   // the terms of an ordered sum (orderedSum)
};

// Time step of a scene: integrator.dt, or the smallest of the contact time t_c of the
// lightest pair and K times each stability limit, over steps_per_contact (stability.h).
Real timeStep(const Model& p);
Real lightestPairContactTime(const Model& p);

} // namespace gs
