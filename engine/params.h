// The model: what the physics and the runner's cadence need, plain, read-only during a run,
// checked by validate(const Model&) (params_check.h; Simulation's constructor calls it). The
// app's settings (output files, events, render, the packing file's path) are not here: they
// live beside the model in the app's SceneParams (app/scene/scene_params.h).
// Units are the paper's (density rho = length L = pressure p = 1; time L*sqrt(rho/p)).
#pragma once

#include "types.h"

#include <string>
#include <vector>

namespace gs {

// Linear spring-dashpot contact with a Coulomb-capped tangential spring (paper Sec. 2.1).
struct ContactParams {
    Real kn = 1600.0;     // normal stiffness [force/length]
    Real kt = 1600.0;     // tangential stiffness [force/length]
    Real gamma_n = 0.19;  // normal damping [force/velocity], absolute (not per unit mass)
    Real gamma_t = 0.19;  // tangential damping [force/velocity]
    Real mu = 0.25;       // Coulomb friction coefficient between disks (walls are frictionless)
};

// Light, frictionless, force-controlled walls (paper Sec. 2.3).
struct WallParams {
    Real mass = 0.01; // mass of each movable wall (right, top)
    Real f0 = 0.8;    // confining force on both movable walls [force]
};

// Random dense packing: radii uniform in [r_min, r_max], velocities uniform in [-v_init, v_init].
struct PackingParams {
    int n = 1024;
    Real r_min = 0.0; // 0 = derived: 0.7 r_max
    Real r_max = 0.0; // 0 = derived: 3.5e-3 sqrt(16384 / n), the paper's mass and size
    Real density = 1.0;
    Real v_init = 0.5;
    Real box = 1.0; // side of the initial square box
};

enum class PrepareMethod { Dynamic, Fire };

// Frictionless preparation (paper Sec. 2.4): compression under f0 with a damping of the
// centre-of-mass motion, then a damping of every grain's own motion, then friction on.
struct PrepareParams {
    PrepareMethod method = PrepareMethod::Dynamic;
    Real global_damping_time = 10.0;   // duration of stage 0 [time]
    Real particle_damping_time = 40.0; // duration of stage 1 [time]
    Real global_damping = 1.0;         // stage 0 rate c_g: F_i = -c_g m_i V_cm [1/time]
    Real particle_damping = 1.0;       // stage 1 rate c_p: F_i = -c_p m_i v_i, T_i = -c_p I_i w_i [1/time]
    // method = Fire: one frictionless FIRE minimisation (Bitzek et al. 2006) under f0 instead
    // of both stages, at the run's time step, until the kinetic energy of disks and walls
    // falls below fire_ekin (or fire_time has passed); then loading starts.
    Real fire_time = 50.0;   // longest minimisation [time]
    Real fire_ekin = 1e-12;  // converged: total kinetic energy below this
    Real fire_alpha = 0.1;   // initial mixing
    Real fire_f_alpha = 0.99;
    int fire_n_min = 5;      // steps of uphill-free motion before the mixing shrinks
};

// Loading (paper Sec. 2.5): f_y(t) = f0 + alpha t after a parabolic start over ramp_time.
struct LoadParams {
    Real alpha = 1.28e-2;       // load rate [force/time]
    Real ramp_time = 1.0;       // parabolic matching: f_y continuously differentiable
    Real stop_strain = 0.25;    // stop when the deviatoric strain reaches this
    Real failure_strain = 0.05; // failure: the first time the strain crosses this
    Real max_time = 150.0;      // stop after this much loading time
};

// The time integrator of disks (translation and rotation) and walls (engine/simulation.cpp; Gear in engine/simulation_gear.cpp):
//   Verlet  velocity Verlet (kick-drift-kick), second order, symplectic
//   Euler   symplectic Euler (kick-drift: v += dt F/m, then x += dt v), first order, symplectic
//   Gear    Gear's sixth-value predictor-corrector (fifth-order Taylor predictor, one force
//           evaluation, corrector coefficients for velocity-dependent forces), as in Poeschel &
//           Schwager's "Computational Granular Dynamics"; keeps the 2nd..5th time derivatives
//           of every coordinate as state (State::particles.gear, Walls::gear_*)
enum class Scheme { Verlet, Euler, Gear };
enum class Precision { Double, Float };

struct IntegratorParams {
    Scheme scheme = Scheme::Verlet;
    Real steps_per_contact = 50.0; // dt = t_c / steps_per_contact when dt is not given
    Real dt = 0.0;                 // explicit time step; 0 = derived from the lightest pair
    int threads = 0;               // engine worker threads; 0 = OMP_NUM_THREADS if set, else all cores
    Precision precision = Precision::Double; // of the pair kernel (the state stays double)
};

struct NeighborParams {
    Real skin = 0.3;      // Verlet skin as a fraction of r_max (the largest, when adaptive)
    bool adaptive = true; // at each rebuild, the skin for the next list from the last one's rate of motion
};

// Numerical-trouble detection (each is a named failure with a likely cause).
struct CheckParams {
    Real max_overlap = 0.2;      // overlap / smaller radius beyond which the run stops
    Real energy_tolerance = 0.1; // allowed excess of E over E0 + work input, relative
    int interval = 100;          // steps between the O(N) checks (NaN, energy balance)
};

enum class SceneType { Biaxial, Free, Periodic };

// Periodic box without walls (the LAMMPS peer workload): the disks come in `particles`
// (read from a packing file by the scene loader), the box is [x_lo, x_lo + lx) x
// [y_lo, y_lo + ly), and its height changes at a constant engineering strain rate
// (LAMMPS `fix deform 1 y erate R remap x`): ly(t) = ly(0) (1 + erate_y t), the disks'
// positions remapped affinely about the box centre every step, velocities untouched.
struct PeriodicParams {
    Real x_lo = 0, y_lo = 0, lx = 1, ly = 1;
    Real erate_y = 0; // [1/time]; < 0 compresses
};

// Explicit disks for verification scenes (no walls).
struct ParticleSpec {
    std::vector<Real> x, y, r, vx, vy, omega;
    Real density = 1.0;
};

struct OutputParams {
    Real sample_interval = 0.01;  // time between series rows
    Real snapshot_interval = 0.0; // time between snapshots; 0 = only the final state
    std::vector<std::string> series; // the /series columns to record; empty = all
    // The oscilloscope trigger (precursors, see EventParams): rows every dense_interval are
    // kept in a ring buffer covering `pretrigger` of time; when a precursor starts they are
    // written, then dense rows (and snapshots every dense_snapshot_interval) until
    // dense_window after the event's end. 0 = derived (see sceneToToml for the values).
    Real dense_interval = 0;          // default sample_interval / 10 (denseInterval)
    Real dense_snapshot_interval = 0; // default 5 sample_interval
    Real pretrigger = 0;              // default 50 sample intervals
    Real dense_window = 0;            // default 50 sample intervals
};

// Everything the engine runs: the physics, the protocol and the runner's cadence. The
// output block is the runner's sampling (sample, snapshot and dense intervals) with the
// trigger's windows beside it; the engine reads the intervals only.
struct Model {
    SceneType type = SceneType::Biaxial;
    std::string name = "biaxial";
    unsigned long long seed = 1;
    PackingParams packing;
    ParticleSpec particles;
    PeriodicParams periodic;
    ContactParams contact;
    WallParams walls;
    PrepareParams prepare;
    LoadParams load;
    IntegratorParams integrator;
    NeighborParams neighbor;
    CheckParams checks;
    OutputParams output;
    Real duration = 1.0; // free and periodic scenes: simulated time
};

// The dense rows' interval (output.dense_interval, 0 = derived: a tenth of sample_interval):
// the one owner of that default.
inline Real denseInterval(const OutputParams& o) { return o.dense_interval > 0 ? o.dense_interval : o.sample_interval / 10; }

} // namespace gs
