#include "simulation.h"

#include "params_check.h"

#include "contact_law.h"
#include "neighbor.h"
#include "parallel.h"
#include "simulation_ranges.h"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace gs {

Real lightestPairContactTime(const Model& p) { return chooseTimeStep(p).t_c; }

Real timeStep(const Model& p) { return chooseTimeStep(p).dt; }

Simulation::Simulation(const Model& params, State state, bool forces_valid, int reserved_threads)
    : params_(params), state_(std::move(state)) {
    validate(params_); // a model built in C++ is checked as a scene file is (ModelError)
    // Valid forces come with the list they were computed from: its reference positions (a
    // checkpoint carries them), from which the next rebuild is decided.
    const auto n = static_cast<std::size_t>(state_.particles.size());
    if (forces_valid && (state_.pairs.x_ref.size() != n || state_.pairs.y_ref.size() != n)) {
        std::ostringstream msg;
        msg << "Simulation: the state is said to hold valid forces, but its pair list has "
            << state_.pairs.x_ref.size() << " reference positions for " << n
            << " disks (a state that a Simulation or a checkpoint made has one a disk; pass "
               "forces_valid = false to compute the forces anew)";
        throw std::invalid_argument(msg.str());
    }
    step_choice_ = chooseTimeStep(params_);
    dt_ = step_choice_.dt;
    t_c_ = step_choice_.t_c;
    Real rmax = 0;
    for (Real r : state_.particles.r) rmax = std::max(rmax, r);
    skin_ = params_.neighbor.skin * rmax;
    rmax_ = rmax;
    // A list from a checkpoint keeps the skin it was built for (an older file's was neighbor.skin;
    // one larger than today's neighbor.skin is taken as today's: it holds more pairs than that
    // needs). A thinner one stays thinner, adaptive or not, until its next rebuild: labelled
    // thicker it would miss pairs. A list of unknown age (an older file) counts from now, for
    // the reviews of updateNeighbors.
    auto& list = state_.pairs;
    if (list.skin <= 0) list.built_step = state_.step;
    if (list.skin <= 0 || list.skin > skin_) list.skin = skin_;
    list.built_step = std::min(list.built_step, state_.step);
    threads_ = params_.integrator.threads > 0 ? params_.integrator.threads
                                              : defaultThreads(state_.particles.size(), reserved_threads);
    pool_ = WorkerPool::shared(threads_);
    pair_stats_.resize(threads_);
    touches_.resize(threads_);
    range_max_.resize(threads_);
    updateDrive(state_.time);
    if (!forces_valid) {
        rebuildList(skin_, /*reorder=*/true);
        computeForces(/*spring_dt=*/0, /*kick=*/false); // initial forces: springs of touching pairs start at 0
        state_.energy0 = checkedEnergy();
    }
    initSchemeState();
}

void Simulation::step() {
    const Scheme scheme = params_.integrator.scheme;
    auto t0 = Clock::now();
    if (scheme == Scheme::Gear) predictGear();
    else predict();                // uses the applied forces of time t
    updateDrive(state_.time + dt_); // forces below are those of t + dt
    profile_.predict += secondsSince(t0);

    t0 = Clock::now();
    updateNeighbors();
    profile_.neighbors += secondsSince(t0);

    t0 = Clock::now();
    computeForces(dt_, /*kick=*/scheme == Scheme::Verlet); // velocity Verlet's second half kick
    profile_.forces += secondsSince(t0);

    t0 = Clock::now();
    if (scheme == Scheme::Gear) correctGear();
    else integrate();
    if (state_.protocol.phase == Phase::Fire) relax();
    deform();
    advanceProtocol();
    profile_.integrate += secondsSince(t0);

    t0 = Clock::now();
    if (max_step_disp2_ > skin_ * skin_) {
        const Real moved = std::sqrt(max_step_disp2_);
        std::ostringstream m, o;
        m << "disk " << fastest_ << " moved " << moved << " in one step (speed " << moved / dt_
          << "), more than the neighbour skin " << skin_ << " (neighbor.skin = " << params_.neighbor.skin
          << " of r_max): it could pass through a disk unseen";
        o << "a disk this fast (from the scene's initial velocities, or energy gained on the way) needs dt < skin / "
             "speed = "
          << skin_ * dt_ / moved << ": lower integrator.dt or raise neighbor.skin";
        fail(m.str(), o.str());
    }
    if (max_overlap_excess_ > 0) {
        const Index a = state_.pairs.i[worst_pair_], b = state_.pairs.j[worst_pair_];
        const auto& p = state_.particles;
        const Real d = std::hypot(p.x[a] - p.x[b], p.y[a] - p.y[b]);
        std::ostringstream m, o;
        m << "overlap of disks " << p.id[a] << " and " << p.id[b] << " (contact " << worst_pair_ << ") is "
          << (p.r[a] + p.r[b] - d) / std::min(p.r[a], p.r[b])
          << " of the smaller radius, beyond checks.max_overlap = " << params_.checks.max_overlap;
        o << "the contact is too soft for the force pressing it (fn = " << state_.pairs.fn[worst_pair_]
          << ", contact.kn = " << params_.contact.kn << "): raise contact.kn or checks.max_overlap";
        if (params_.type == SceneType::Biaxial) o << ", or lower walls.f0 or load.alpha";
        fail(m.str(), o.str());
    }
    if (params_.checks.interval > 0 && state_.step % params_.checks.interval == 0) {
        accountBoxWork();
        checkStateThreaded();
    }
    profile_.checks += secondsSince(t0);
    ++profile_.steps;
}

// drive: applied wall forces, damping and friction at time t (the end of this step).
void Simulation::updateDrive(Real t) {
    auto& w = state_.walls;
    auto& pr = state_.protocol;
    drive_ = Drive{};
    if (params_.type != SceneType::Biaxial) {
        drive_.mu = params_.contact.mu;
        return;
    }
    w.f_applied_x = params_.walls.f0;
    switch (pr.phase) {
    case Phase::Fire:
        w.f_applied_y = params_.walls.f0;
        break;
    case Phase::GlobalDamping:
        drive_.global_damping = params_.prepare.global_damping;
        w.f_applied_y = params_.walls.f0;
        break;
    case Phase::ParticleDamping:
        drive_.particle_damping = params_.prepare.particle_damping;
        w.f_applied_y = params_.walls.f0;
        break;
    case Phase::Loading:
    case Phase::Free:
        drive_.mu = params_.contact.mu;
        w.f_applied_y = loadForce(t - pr.t_load_start);
        break;
    }
}

namespace {

// predict's loop over the disks [k0, k1): the kick and the drift, and the largest speed and
// displacement since the rebuild (squared, as integers: trackLargestMove). A function of its
// own, never inlined: inlined into the one-thread path (WorkerPool::run calls fn(0) there) GCC
// left the loop scalar ("latch block not empty"), 4.9 ns a disk against 1.0 at two threads.
// Spin = false (no friction, no disk turning: Simulation::prepareModes) leaves the angular
// velocities and the angles alone (their kick and drift would add exact zeros).
template <bool Spin>
[[gnu::noinline]] void predictRange(Real* __restrict x, Real* __restrict y, Real* __restrict vx, Real* __restrict vy,
                                    Real* __restrict th, Real* __restrict w, const Real* __restrict fx,
                                    const Real* __restrict fy, const Real* __restrict tq,
                                    const Real* __restrict inv_m, const Real* __restrict in,
                                    const Real* __restrict xr, const Real* __restrict yr, Real h, Real dt, Index k0,
                                    Index k1, std::int64_t& m2_out, std::int64_t& ref2_out) {
    std::int64_t m2 = 0, ref2 = 0;
    GS_IVDEP // each disk writes only its own elements
    for (Index k = k0; k < k1; ++k) {
        const Real im = inv_m[k]; // 1 / m[k]
        vx[k] += h * fx[k] * im;
        vy[k] += h * fy[k] * im;
        if constexpr (Spin) w[k] += h * tq[k] / in[k];
        x[k] += dt * vx[k];
        y[k] += dt * vy[k];
        if constexpr (Spin) th[k] += dt * w[k];
        trackLargestMove(vx[k], vy[k], x[k] - xr[k], y[k] - yr[k], m2, ref2);
    }
    m2_out = m2;
    ref2_out = ref2;
}

// FIRE's mix of the disks [k0, k1), v <- (1 - a) v + s F: out of line for the reason of
// predictRange (inlined into the one-thread path, the loop stayed scalar).
[[gnu::noinline]] void fireMixRange(Real* __restrict vx, Real* __restrict vy, const Real* __restrict fx,
                                    const Real* __restrict fy, Real a, Real s, Index k0, Index k1) {
    GS_IVDEP // each disk writes only its own elements
    for (Index k = k0; k < k1; ++k) {
        vx[k] = (1 - a) * vx[k] + s * fx[k];
        vy[k] = (1 - a) * vy[k] + s * fy[k];
    }
}

} // namespace

// predict: v += h f/m, x += dt v for disks and movable walls, with h = dt/2 (velocity
// Verlet's first half kick) or h = dt (symplectic Euler's kick). Reads f; writes v, x, work;
// finds the fastest disk and the largest displacement since the last rebuild. The disks' part
// was done by the step before's per-disk pass where it could (takeAhead), else here.
void Simulation::predict() {
    refreshScratch(); // its inverse masses
    const Real h = params_.integrator.scheme == Scheme::Euler ? dt_ : Real(0.5) * dt_, dt = dt_;
    if (ahead_ready_) takeAhead();
    else predictDisks(h, dt);
    collectRangeMax(dt);
    auto& w = state_.walls;
    if (w.present) {
        const Real im = 1 / params_.walls.mass;
        w.v_right += h * (w.f_right - w.f_applied_x) * im;
        w.v_top += h * (w.f_top - w.f_applied_y) * im;
        w.x_right += dt * w.v_right;
        w.y_top += dt * w.v_top;
        state_.work -= dt * (w.f_applied_x * w.v_right + w.f_applied_y * w.v_top);
    }
}

// predict's pass over the disks: the kick and the drift, by thread range (and, where the force
// pass reads records, the records of the disks moved, packed in blocks while in the cache).
void Simulation::predictDisks(Real h, Real dt) {
    auto& p = state_.particles;
    auto range = spin_ ? &predictRange<true> : &predictRange<false>;
    const bool pack = usesRecords();
    if (pack) reserveRecords();
    forEachRange(p.size(), [&](int t, Index k0, Index k1) {
        std::int64_t m2 = 0, ref2 = 0;
        const Index block = pack ? 512 : k1 - k0;
        for (Index b0 = k0; b0 < k1; b0 += block) {
            const Index b1 = std::min(b0 + block, k1);
            std::int64_t bm2, bref2;
            range(p.x.data(), p.y.data(), p.vx.data(), p.vy.data(), p.theta.data(), p.omega.data(), p.fx.data(),
                  p.fy.data(), p.torque.data(), scratch_.inv_mass.data(), p.inertia.data(), state_.pairs.x_ref.data(),
                  state_.pairs.y_ref.data(), h, dt, b0, b1, bm2, bref2);
            m2 = std::max(m2, bm2);
            ref2 = std::max(ref2, bref2);
            if (pack) kernel::packRecords(p, b0, b1, records_); // for the force pass of this step
        }
        range_max_[t] = {std::bit_cast<Real>(m2), std::bit_cast<Real>(ref2)};
    });
    records_fresh_ = pack;
}

// predict when the step before did this step's kick and drift (its per-disk pass:
// AccumulateInput::ahead): the buffers swapped in, the chunks' largest moves merged.
void Simulation::takeAhead() {
    auto& p = state_.particles;
    std::swap(p.x, ahead_[0]);
    std::swap(p.y, ahead_[1]);
    std::swap(p.vx, ahead_[2]);
    std::swap(p.vy, ahead_[3]);
    if (spin_) {
        std::swap(p.theta, ahead_[4]);
        std::swap(p.omega, ahead_[5]);
    }
    std::int64_t m2 = 0, ref2 = 0;
    for (std::size_t c = 0; c + 1 < ahead_moves_.size(); c += 2) {
        m2 = std::max(m2, ahead_moves_[c]);
        ref2 = std::max(ref2, ahead_moves_[c + 1]);
    }
    std::fill(range_max_.begin(), range_max_.end(), RangeMax{});
    range_max_[0] = {std::bit_cast<Real>(m2), std::bit_cast<Real>(ref2)};
    records_fresh_ = usesRecords(); // packed with the drift
    ahead_ready_ = false;
}

// The threads' largest speed and displacement since the last rebuild (range_max_, filled by
// predict or predictGear) merged: the step's largest move, the largest since the rebuild, and,
// on the way to a failure (a move past the skin, or NaN), the disk that made it.
void Simulation::collectRangeMax(Real dt) {
    Real m2 = 0, ref2 = 0;
    for (int t = 0; t < threads_; ++t) {
        m2 = std::max(m2, range_max_[t].v2);
        ref2 = std::max(ref2, range_max_[t].ref2);
    }
    max_step_disp2_ = m2 * dt * dt;
    max_ref_disp2_ = ref2;
    fastest_ = -1;
    if (max_step_disp2_ > skin_ * skin_ || !(m2 == m2)) {
        const auto& p = state_.particles;
        for (Index k = 0; k < p.size(); ++k) {
            const Real v2 = p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k];
            if (v2 == m2 || !(v2 == v2)) {
                fastest_ = p.id[k];
                break;
            }
        }
    }
}

// neighbours: rebuild (and reorder) past half the list's skin. With neighbor.adaptive also
// when, 64, 128, 256, ... steps into a list, the disks move so slowly that a list of less
// than half its skin would do (the first list of a run, built for neighbor.skin before
// anything is known of the motion; a compression's list when the loading begins). Reads x;
// writes pairs.
void Simulation::updateNeighbors() {
    const Real half = Real(0.5) * state_.pairs.skin;
    if (max_ref_disp2_ > half * half) {
        rebuildList(nextSkin(), /*reorder=*/true);
        return;
    }
    if (!params_.neighbor.adaptive) return;
    const std::int64_t n = state_.step - state_.pairs.built_step;
    if (n >= 64 && (n & (n - 1)) == 0) {
        const Real s = nextSkin();
        if (s < half) rebuildList(s, /*reorder=*/true);
    }
}

// The skin of the next list (neighbor.adaptive): the one that minimises the cost a step of
// the pairs it adds and of the rebuilds it spares, if the disks go on moving as fast as since
// the last rebuild. A list of skin s holds about n0 + b s pairs, and is rebuilt about every
// (s / 2) / u steps, u the largest displacement a step; a rebuild costs as much as R pairs'
// worth of steps. So the cost a step is b s + 2 R u / s: least at s = sqrt(2 (R / b) u).
// Measured on the LAMMPS workload (docs/performance.md, "Adaptive skin"): a rebuild costs
// about 200 ns a disk, and a skin of one r_max more about 50 ns a disk a step (the pair and
// the per-disk pass): 2 R / b = 8 r_max. Taken between kMinSkin r_max and neighbor.skin.
// Deterministic: from the steps and the displacements only, never from clocks; the list's
// skin and step go to the checkpoint, so a resumed run chooses alike.
Real Simulation::nextSkin() const {
    if (!params_.neighbor.adaptive) return skin_;
    constexpr Real kTwoRebuildOverPair = 8; // 2 R / b, in r_max
    constexpr Real kMinSkin = Real(0.005);
    const std::int64_t steps = std::max<std::int64_t>(1, state_.step - state_.pairs.built_step);
    const Real u = std::sqrt(max_ref_disp2_) / static_cast<Real>(steps) / rmax_;
    const Real s = std::sqrt(kTwoRebuildOverPair * u) * rmax_;
    const Real lo = std::min(kMinSkin * rmax_, skin_);
    if (!(s >= lo)) return s == s ? lo : skin_; // NaN: the step's checks stop the run
    return std::min(s, skin_);
}

// Builds the list for `skin`, as of this step.
void Simulation::rebuildList(Real skin, bool reorder) {
    rebuildPairs(state_.particles, state_.pairs, skin, reorder, &state_.box, pool_.get());
    state_.pairs.skin = skin;
    state_.pairs.built_step = state_.step;
    max_ref_disp2_ = 0;
    records_fresh_ = false; // the disks renumbered
    ahead_ready_ = false;
}

void Simulation::permuteParticles(const std::vector<Index>& perm) {
    gs::permuteParticles(state_.particles, state_.pairs, perm);
    records_fresh_ = false;
    ahead_ready_ = false;
}

void Simulation::rebuildNeighbors(bool reorder) { rebuildList(state_.pairs.skin, reorder); }

// integrate: velocity Verlet's second half kick of the walls (the disks' is in the
// accumulate pass); symplectic Euler has none (its whole kick is in predict).
void Simulation::integrate() {
    const Real h = Real(0.5) * dt_;
    auto& w = state_.walls;
    if (w.present && params_.integrator.scheme == Scheme::Verlet) {
        const Real im = 1 / params_.walls.mass;
        w.v_right += h * (w.f_right - w.f_applied_x) * im;
        w.v_top += h * (w.f_top - w.f_applied_y) * im;
    }
}

// relax: FIRE (Bitzek et al. 2006) at a fixed time step on the disks' and the movable
// walls' velocities: moving downhill (P = F.v > 0) the velocity is turned towards the
// force, v <- (1 - a) v + a |v| F/|F|, and after fire_n_min such steps the mixing a
// shrinks; uphill, everything stops and a starts again. Sums in fixed chunks (the same for
// every thread count).
void Simulation::relax() {
    auto& p = state_.particles;
    auto& w = state_.walls;
    auto& pr = state_.protocol;
    const Index n = p.size();
    const std::int64_t chunks = (n + kReduceChunk - 1) / kReduceChunk;
    partial_.assign(static_cast<std::size_t>(4 * chunks), 0);
    forEachRange(chunks, [&](int, Index c0, Index c1) {
        for (Index q = c0; q < c1; ++q) {
            Real pw = 0, v2 = 0, f2 = 0, ek = 0;
            const Index e = static_cast<Index>(std::min<std::int64_t>(n, (q + 1) * kReduceChunk));
            for (Index k = static_cast<Index>(q * kReduceChunk); k < e; ++k) {
                pw += p.fx[k] * p.vx[k] + p.fy[k] * p.vy[k];
                v2 += p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k];
                f2 += p.fx[k] * p.fx[k] + p.fy[k] * p.fy[k];
                ek += p.mass[k] * (p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k]) + p.inertia[k] * p.omega[k] * p.omega[k];
            }
            partial_[4 * q] = pw;
            partial_[4 * q + 1] = v2;
            partial_[4 * q + 2] = f2;
            partial_[4 * q + 3] = ek;
        }
    });
    Real pw = 0, v2 = 0, f2 = 0, ek = 0;
    for (std::int64_t q = 0; q < chunks; ++q) {
        pw += partial_[4 * q];
        v2 += partial_[4 * q + 1];
        f2 += partial_[4 * q + 2];
        ek += partial_[4 * q + 3];
    }
    Real fwx = 0, fwy = 0;
    if (w.present) {
        fwx = w.f_right - w.f_applied_x;
        fwy = w.f_top - w.f_applied_y;
        pw += fwx * w.v_right + fwy * w.v_top;
        v2 += w.v_right * w.v_right + w.v_top * w.v_top;
        f2 += fwx * fwx + fwy * fwy;
        ek += params_.walls.mass * (w.v_right * w.v_right + w.v_top * w.v_top);
    }
    fire_ekin_ = Real(0.5) * ek;
    const PrepareParams& q = params_.prepare;
    if (pw > 0) {
        const Real a = pr.fire_alpha;
        const Real s = f2 > 0 ? a * std::sqrt(v2 / f2) : 0;
        forEachRange(n, [&](int, Index k0, Index k1) {
            fireMixRange(p.vx.data(), p.vy.data(), p.fx.data(), p.fy.data(), a, s, k0, k1);
        });
        if (w.present) {
            w.v_right = (1 - a) * w.v_right + s * fwx;
            w.v_top = (1 - a) * w.v_top + s * fwy;
        }
        if (++pr.fire_positive > q.fire_n_min) pr.fire_alpha *= q.fire_f_alpha;
    } else {
        forEachRange(n, [&](int, Index k0, Index k1) {
            std::fill(p.vx.begin() + k0, p.vx.begin() + k1, Real(0));
            std::fill(p.vy.begin() + k0, p.vy.begin() + k1, Real(0));
            std::fill(p.omega.begin() + k0, p.omega.begin() + k1, Real(0));
        });
        w.v_right = w.v_top = 0;
        // Gear: the derivatives beyond the acceleration stop with the velocities.
        for (std::size_t a = gearIndex(3, 0); a < p.gear.size(); ++a) std::fill(p.gear[a].begin(), p.gear[a].end(), Real(0));
        for (int o = 1; o < 4; ++o) w.gear_right[o] = w.gear_top[o] = 0;
        pr.fire_alpha = q.fire_alpha;
        pr.fire_positive = 0;
    }
}

// deform: the periodic box's height follows ly(t) = ly(0) (1 + erate_y t); the disks'
// positions are remapped affinely about the box centre (LAMMPS `remap x`).
void Simulation::deform() {
    auto& b = state_.box;
    if (!b.periodic || params_.periodic.erate_y == 0) return;
    const Real t = state_.time + dt_;
    const Real ly = params_.periodic.ly * (1 + params_.periodic.erate_y * t);
    const Real yc = b.y_lo + Real(0.5) * b.ly;
    const Real scale = ly / b.ly;
    auto& p = state_.particles;
    forEachRange(p.size(), [&](int, Index k0, Index k1) {
        for (Index k = k0; k < k1; ++k) p.y[k] = yc + (p.y[k] - yc) * scale;
    });
    b.ly = ly;
    b.y_lo = yc - Real(0.5) * ly;
}

// protocol: time, phases, strain, failure and stop conditions.
void Simulation::advanceProtocol() {
    state_.time += dt_;
    ++state_.step;
    auto& pr = state_.protocol;
    const Real t = state_.time;
    if (params_.type != SceneType::Biaxial) {
        pr.phase = Phase::Free;
        if (t >= params_.duration - Real(0.5) * dt_) pr.done = true;
        return;
    }
    if (pr.phase == Phase::Fire &&
        ((fire_ekin_ < params_.prepare.fire_ekin && pr.fire_positive > params_.prepare.fire_n_min) ||
         t >= params_.prepare.fire_time - Real(0.5) * dt_)) {
        pr.phase = Phase::Loading;
        pr.t_load_start = t;
        pr.lx0 = state_.walls.lx();
        pr.ly0 = state_.walls.ly();
    }
    const Real t1 = params_.prepare.global_damping_time;
    const Real t2 = t1 + params_.prepare.particle_damping_time;
    if (pr.phase == Phase::GlobalDamping && t >= t1) pr.phase = Phase::ParticleDamping;
    if (pr.phase == Phase::ParticleDamping && t >= t2) {
        pr.phase = Phase::Loading;
        pr.t_load_start = t;
        pr.lx0 = state_.walls.lx();
        pr.ly0 = state_.walls.ly();
    }
    if (pr.phase != Phase::Loading) return;
    const Real e = strain();
    if (!pr.failed && e >= params_.load.failure_strain) {
        pr.failed = true;
        pr.t_failure = t;
        pr.f_over_f0_failure = state_.walls.f_applied_y / params_.walls.f0;
        pr.step_failure = state_.step;
    }
    if (e >= params_.load.stop_strain || t - pr.t_load_start >= params_.load.max_time - Real(0.5) * dt_)
        pr.done = true;
}

Real Simulation::loadForce(Real tl) const {
    const LoadParams& l = params_.load;
    const Real f0 = params_.walls.f0;
    if (tl <= 0) return f0;
    const Real offset = state_.protocol.load_offset; // a change of load.alpha (setParams)
    if (tl < l.ramp_time) return f0 + l.alpha * tl * tl / (2 * l.ramp_time) + offset;
    return f0 + l.alpha * (tl - Real(0.5) * l.ramp_time) + offset;
}

Real Simulation::strain() const {
    const auto& pr = state_.protocol;
    if (pr.phase != Phase::Loading || pr.lx0 <= 0) return 0;
    const auto& w = state_.walls;
    return (w.lx() - pr.lx0) / pr.lx0 - (w.ly() - pr.ly0) / pr.ly0;
}

// ---------------------------------------------------------------------------
// Energies and checks
// ---------------------------------------------------------------------------

} // namespace gs
