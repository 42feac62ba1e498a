// Mutable simulation state, as flat arrays grouped by the stage that writes them.
// Nothing here knows about files or pixels; a checkpoint is a copy of these arrays.
#pragma once

#include "types.h"

#include <array>
#include <cstdint>
#include <vector>

namespace gs {

// Disks, structure of arrays. Storage slot k may change when particles are reordered;
// id[k] is the stable identity.
struct Particles {
    // integrated (predict / integrate)
    std::vector<Real> x, y;     // centre [length]
    std::vector<Real> vx, vy;   // velocity [length/time]
    std::vector<Real> theta;    // orientation [rad]
    std::vector<Real> omega;    // angular velocity [1/time]
    // forces (computeForces)
    std::vector<Real> fx, fy;   // force [force]
    std::vector<Real> torque;   // torque [force*length]
    // constant per disk
    std::vector<Real> r;        // radius
    std::vector<Real> mass;     // rho pi r^2
    std::vector<Real> inertia;  // m r^2 / 2
    std::vector<Id> id;
    // Gear predictor-corrector only (integrator.scheme = "gear"; empty otherwise): the 2nd to
    // 5th time derivatives of x, y and theta, kGearArrays arrays of one value per disk, in the
    // order of gearIndex(order, coordinate). Permuted with the disks.
    std::vector<std::vector<Real>> gear;

    Index size() const { return static_cast<Index>(x.size()); }
    void resize(Index n);
    // Applies a permutation: new slot k takes old slot perm[k].
    void permute(const std::vector<Index>& perm);
};

// Gear's higher derivatives: orders 2..5 of x, y, theta -> gear[gearIndex(order, coord)].
constexpr int kGearOrders = 4; // derivatives 2, 3, 4, 5
constexpr int kGearArrays = 3 * kGearOrders;
constexpr int gearIndex(int order, int coord) { return 3 * (order - 2) + coord; } // coord 0 x, 1 y, 2 theta

// Four frictionless walls: left (x = x_left) and bottom (y = y_bottom) fixed,
// right and top movable along their normals.
struct Walls {
    bool present = false;
    Real x_left = 0, x_right = 1, y_bottom = 0, y_top = 1; // positions [length]
    Real v_right = 0, v_top = 0;                           // velocities
    // Force exerted by the disks on each wall, along its outward normal (>= 0).
    Real f_left = 0, f_right = 0, f_bottom = 0, f_top = 0;
    // Applied forces pushing the movable walls inward (set by the protocol).
    Real f_applied_x = 0, f_applied_y = 0;
    // Gear predictor-corrector only: the 2nd..5th time derivatives of x_right and y_top.
    std::array<Real, 4> gear_right{}, gear_top{};

    Real lx() const { return x_right - x_left; }
    Real ly() const { return y_top - y_bottom; }
};

// The periodic box of periodic scenes (absent otherwise): [x_lo, x_lo + lx) x [y_lo, y_lo + ly).
struct Box {
    bool periodic = false;
    Real x_lo = 0, y_lo = 0, lx = 1, ly = 1;
};

enum class ContactStatus : std::uint8_t { Closed = 0, Sliding = 1, Open = 2 };

// Transition counters; index with transitionIndex().
enum Transition { kCS = 0, kSC, kSO, kCO, kOS, kOC, kTransitionCount };
using TransitionCounts = std::array<std::int64_t, kTransitionCount>;

// Verlet list of candidate pairs with the per-contact history stored alongside.
// Pair k joins slots i[k] < j[k], the list is sorted by (i, j); the tangential spring is a scalar along
// t = (-n_y, n_x), n = (x_i - x_j)/|x_i - x_j|, and it is symmetric under i <-> j.
struct PairList {
    std::vector<Index> i, j;
    std::vector<Real> spring;                 // tangential spring D_t [length]
    std::vector<ContactStatus> status;        // C, S or O after the last force computation
    std::vector<Real> fn, ft;                 // last normal (>= 0) and tangential force
    std::vector<Real> x_ref, y_ref;           // particle positions at the last rebuild (per slot)
    Real skin = 0;                            // the list's skin (a length; 0: not yet known)
    std::int64_t built_step = 0;              // State::step at the last rebuild
    std::int64_t rebuilds = 0;
    std::uint64_t version = 0;                // changes with every change of (i, j): rebuilds, permutations

    Index size() const { return static_cast<Index>(i.size()); }
    void clear();
};

// The loading protocol's own state (biaxial scenes).
enum class Phase : int { GlobalDamping = 0, ParticleDamping = 1, Loading = 2, Free = 3, Fire = 4 };

struct ProtocolState {
    Phase phase = Phase::GlobalDamping;
    Real t_load_start = 0;     // time at which loading began
    Real lx0 = 0, ly0 = 0;     // box size at the start of loading
    bool failed = false;       // failure strain crossed
    Real t_failure = 0, f_over_f0_failure = 0;
    std::int64_t step_failure = 0;
    bool done = false;         // stop condition reached
    // FIRE preparation (Phase::Fire): the mixing and the steps since the last uphill step.
    Real fire_alpha = 0;
    std::int64_t fire_positive = 0;
    // Added to the load law f_y(t) so that it stays continuous when load.alpha changes
    // mid-run (Simulation::setParams); 0 for a run that never changed it.
    Real load_offset = 0;
};

struct State {
    Particles particles;
    Walls walls;
    Box box;
    PairList pairs;
    ProtocolState protocol;
    Real time = 0;
    std::int64_t step = 0;
    TransitionCounts transitions{};       // cumulative since the start
    TransitionCounts transitions_sample{}; // since the last series row
    Real work = 0;                         // work done by the applied wall forces (or a deforming periodic box)
    Real energy0 = 0;                      // checked energy at the start (Simulation::checkedEnergy)
    // Sum of the changes of the tangential springs' energy 1/2 kt D_t^2 made by the Coulomb
    // rescaling (contact_law.h): not work of the disks, so the energy check takes it out.
    // Summed per thread range: its last bits depend on the thread count (nothing else does).
    Real reset_energy = 0;
};

} // namespace gs
