#include "simulation.h"

#include "contact_law.h"
#include "neighbor.h"
#include "parallel.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <sstream>
#include <type_traits>

namespace gs {

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

} // namespace

Real lightestPairContactTime(const SceneParams& p) { return chooseTimeStep(p).t_c; }

Real timeStep(const SceneParams& p) { return chooseTimeStep(p).dt; }

Simulation::Simulation(const SceneParams& params, State state, bool forces_valid, int reserved_threads)
    : params_(params), state_(std::move(state)) {
    step_choice_ = chooseTimeStep(params_);
    dt_ = step_choice_.dt;
    t_c_ = step_choice_.t_c;
    Real rmax = 0;
    for (Real r : state_.particles.r) rmax = std::max(rmax, r);
    skin_ = params_.neighbor.skin * rmax;
    threads_ = params_.integrator.threads > 0 ? params_.integrator.threads
                                              : defaultThreads(state_.particles.size(), reserved_threads);
    pool_ = WorkerPool::shared(threads_);
    pair_stats_.resize(threads_);
    spills_.resize(threads_);
    touches_.resize(threads_);
    range_max_.resize(threads_);
    updateDrive(state_.time);
    if (!forces_valid) {
        rebuildPairs(state_.particles, state_.pairs, skin_, /*reorder=*/true, &state_.box);
        computeForces(/*spring_dt=*/0, /*kick=*/false); // initial forces: springs of touching pairs start at 0
        state_.energy0 = checkedEnergy();
    }
    initSchemeState();
}

// Gear's derivatives start from the forces of now (higher ones 0) when the scheme needs them
// and the state has none (a new run, or a run continued under another scheme); the other
// schemes keep no such state. Called by the constructor and setParams.
void Simulation::initSchemeState() {
    auto& p = state_.particles;
    auto& w = state_.walls;
    const Index n = p.size();
    if (params_.integrator.scheme != Scheme::Gear) {
        p.gear.clear();
        w.gear_right = {};
        w.gear_top = {};
        return;
    }
    if (static_cast<int>(p.gear.size()) == kGearArrays && p.gear[0].size() == static_cast<std::size_t>(n)) return;
    p.gear.assign(kGearArrays, std::vector<Real>(static_cast<std::size_t>(n), Real(0)));
    for (Index k = 0; k < n; ++k) {
        p.gear[gearIndex(2, 0)][k] = p.fx[k] / p.mass[k];
        p.gear[gearIndex(2, 1)][k] = p.fy[k] / p.mass[k];
        p.gear[gearIndex(2, 2)][k] = p.torque[k] / p.inertia[k];
    }
    w.gear_right = {};
    w.gear_top = {};
    if (w.present) {
        w.gear_right[0] = (w.f_right - w.f_applied_x) / params_.walls.mass;
        w.gear_top[0] = (w.f_top - w.f_applied_y) / params_.walls.mass;
    }
}

// ---------------------------------------------------------------------------
// The step
// ---------------------------------------------------------------------------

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
        checkState();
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

template <class F>
void Simulation::forEachRange(std::int64_t n, F&& fn) {
    const int parts = threads_;
    pool_->run([&](int t) {
        std::int64_t b, e;
        splitRange(n, parts, t, b, e);
        fn(t, static_cast<Index>(b), static_cast<Index>(e));
    });
}

// predict: v += h f/m, x += dt v for disks and movable walls, with h = dt/2 (velocity
// Verlet's first half kick) or h = dt (symplectic Euler's kick). Reads f; writes v, x, work;
// finds the fastest disk and the largest displacement since the last rebuild.
void Simulation::predict() {
    auto& p = state_.particles;
    const Real h = params_.integrator.scheme == Scheme::Euler ? dt_ : Real(0.5) * dt_, dt = dt_;
    const Index n = p.size();
    forEachRange(n, [&](int t, Index k0, Index k1) {
        Real* __restrict x = p.x.data();
        Real* __restrict y = p.y.data();
        Real* __restrict vx = p.vx.data();
        Real* __restrict vy = p.vy.data();
        Real* __restrict th = p.theta.data();
        Real* __restrict w = p.omega.data();
        const Real* __restrict fx = p.fx.data();
        const Real* __restrict fy = p.fy.data();
        const Real* __restrict tq = p.torque.data();
        const Real* __restrict m = p.mass.data();
        const Real* __restrict in = p.inertia.data();
        const Real* __restrict xr = state_.pairs.x_ref.data();
        const Real* __restrict yr = state_.pairs.y_ref.data();
        // Maxima as integers: the bits of a double >= 0 order as the number does (and NaN
        // above infinity), and integer maxima vectorise.
        std::int64_t m2 = 0, ref2 = 0;
        for (Index k = k0; k < k1; ++k) {
            const Real im = 1 / m[k];
            vx[k] += h * fx[k] * im;
            vy[k] += h * fy[k] * im;
            w[k] += h * tq[k] / in[k];
            x[k] += dt * vx[k];
            y[k] += dt * vy[k];
            th[k] += dt * w[k];
            const Real v2 = vx[k] * vx[k] + vy[k] * vy[k];
            const Real ex = x[k] - xr[k], ey = y[k] - yr[k];
            const Real e2 = ex * ex + ey * ey;
            const std::int64_t bv = std::bit_cast<std::int64_t>(v2), be = std::bit_cast<std::int64_t>(e2);
            m2 = bv > m2 ? bv : m2;
            ref2 = be > ref2 ? be : ref2;
        }
        range_max_[t] = {std::bit_cast<Real>(m2), std::bit_cast<Real>(ref2)};
    });
    Real m2 = 0, ref2 = 0;
    for (int t = 0; t < threads_; ++t) {
        const RangeMax& r = range_max_[t];
        m2 = std::max(m2, r.v2);
        ref2 = std::max(ref2, r.ref2);
    }
    max_step_disp2_ = m2 * dt * dt;
    max_ref_disp2_ = ref2;
    fastest_ = -1;
    if (max_step_disp2_ > skin_ * skin_ || !(m2 == m2)) { // on the way to a failure: which disk
        for (Index k = 0; k < n; ++k) {
            const Real v2 = p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k];
            if (v2 == m2 || !(v2 == v2)) {
                fastest_ = p.id[k];
                break;
            }
        }
    }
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

// Gear's sixth-value predictor-corrector for second-order equations (Allen & Tildesley App. E;
// Poeschel & Schwager Sec. 2.3): the coordinate q, its velocity and its derivatives 2..5 are
// advanced by their Taylor series (predictor), the forces are computed once at the predicted
// positions and velocities, and the difference of the acceleration they give from the
// predicted one corrects every derivative. Derivatives are stored unscaled (a change of dt
// keeps them valid). Coefficients c0..c5 for forces that depend on velocity (c0 = 3/16, not
// the 3/20 of position-only forces).
namespace {
constexpr Real kGearFloor = 1e-200;
constexpr Real kGearC[6] = {Real(3) / 16, Real(251) / 360, Real(1), Real(11) / 18, Real(1) / 6, Real(1) / 60};

// One coordinate q of the disks [k0, k1), its velocity v and its derivatives a (2nd), b, c,
// e (5th), by their Taylor series over dt (the predictor). Separate restrict-qualified
// arrays, one coordinate at a time, so that the loop vectorises.
struct GearTaylor {
    Real h1, h2, h3, h4, h5; // dt^k / k!
    explicit GearTaylor(Real dt)
        : h1(dt), h2(dt * dt / 2), h3(dt * dt * dt / 6), h4(dt * dt * dt * dt / 24), h5(dt * dt * dt * dt * dt / 120) {}
};
void gearPredictRange(Real* __restrict q, Real* __restrict v, Real* __restrict a, Real* __restrict b,
                      Real* __restrict c, Real* __restrict e, Index k0, Index k1, const GearTaylor& t) {
    for (Index k = k0; k < k1; ++k) {
        q[k] += t.h1 * v[k] + t.h2 * a[k] + t.h3 * b[k] + t.h4 * c[k] + t.h5 * e[k];
        v[k] += t.h1 * a[k] + t.h2 * b[k] + t.h3 * c[k] + t.h4 * e[k];
        a[k] += t.h1 * b[k] + t.h2 * c[k] + t.h3 * e[k];
        b[k] += t.h1 * c[k] + t.h2 * e[k];
        c[k] += t.h1 * e[k];
    }
}
inline void gearPredictOne(Real& q, Real& v, Real& a, Real& b, Real& c, Real& e, const GearTaylor& t) {
    gearPredictRange(&q, &v, &a, &b, &c, &e, 0, 1, t);
}

// The corrector: the forces at the predicted state give the acceleration f / m.
struct GearGains {
    Real g0, g1, g3, g4, g5;
    explicit GearGains(Real dt)
        : g0(kGearC[0] * dt * dt / 2), g1(kGearC[1] * dt / 2), g3(kGearC[3] * 3 / dt), g4(kGearC[4] * 12 / (dt * dt)),
          g5(kGearC[5] * 60 / (dt * dt * dt)) {}
};
void gearCorrectRange(Real* __restrict q, Real* __restrict v, Real* __restrict a, Real* __restrict b,
                      Real* __restrict c, Real* __restrict e, const Real* __restrict f, const Real* __restrict m,
                      Index k0, Index k1, const GearGains& g) {
    for (Index k = k0; k < k1; ++k) {
        const Real acc = f[k] / m[k];
        const Real d = acc - a[k];
        q[k] += g.g0 * d;
        v[k] += g.g1 * d;
        a[k] = acc; // c2 = 1
        // The higher derivatives of a disk without force decay geometrically under the
        // corrector; below kGearFloor they are set to 0 before they reach the subnormal
        // numbers, whose arithmetic is far slower (measured on biaxial_tiny's loading: the
        // predictor took 60 % of the step, 13 % with the floor). Their share of a position
        // is below dt^3 kGearFloor.
        const Real b1 = b[k] + g.g3 * d, c1 = c[k] + g.g4 * d, e1 = e[k] + g.g5 * d;
        b[k] = std::abs(b1) < kGearFloor ? Real(0) : b1;
        c[k] = std::abs(c1) < kGearFloor ? Real(0) : c1;
        e[k] = std::abs(e1) < kGearFloor ? Real(0) : e1;
    }
}
inline void gearCorrectOne(Real& q, Real& v, Real& a, Real& b, Real& c, Real& e, Real f, Real m, const GearGains& g) {
    gearCorrectRange(&q, &v, &a, &b, &c, &e, &f, &m, 0, 1, g);
}
} // namespace

// predict (gear): reads x, v, theta, omega and the derivatives; writes them (predicted) and
// finds the fastest disk and the largest displacement since the last rebuild, as predict().
void Simulation::predictGear() {
    auto& p = state_.particles;
    const Real dt = dt_;
    const Index n = p.size();
    auto& G = p.gear;
    const GearTaylor taylor(dt);
    forEachRange(n, [&](int t, Index k0, Index k1) {
        Real* q[3] = {p.x.data(), p.y.data(), p.theta.data()};
        Real* v[3] = {p.vx.data(), p.vy.data(), p.omega.data()};
        for (int d = 0; d < 3; ++d)
            gearPredictRange(q[d], v[d], G[gearIndex(2, d)].data(), G[gearIndex(3, d)].data(), G[gearIndex(4, d)].data(),
                             G[gearIndex(5, d)].data(), k0, k1, taylor);
        const Real* __restrict x = p.x.data();
        const Real* __restrict y = p.y.data();
        const Real* __restrict vx = p.vx.data();
        const Real* __restrict vy = p.vy.data();
        const Real* __restrict xr = state_.pairs.x_ref.data();
        const Real* __restrict yr = state_.pairs.y_ref.data();
        std::int64_t m2 = 0, ref2 = 0;
        for (Index k = k0; k < k1; ++k) {
            const Real v2 = vx[k] * vx[k] + vy[k] * vy[k];
            const Real ex = x[k] - xr[k], ey = y[k] - yr[k];
            const Real e2 = ex * ex + ey * ey;
            const std::int64_t bv = std::bit_cast<std::int64_t>(v2), be = std::bit_cast<std::int64_t>(e2);
            m2 = bv > m2 ? bv : m2;
            ref2 = be > ref2 ? be : ref2;
        }
        range_max_[t] = {std::bit_cast<Real>(m2), std::bit_cast<Real>(ref2)};
    });
    Real m2 = 0, ref2 = 0;
    for (int t = 0; t < threads_; ++t) {
        m2 = std::max(m2, range_max_[t].v2);
        ref2 = std::max(ref2, range_max_[t].ref2);
    }
    max_step_disp2_ = m2 * dt * dt;
    max_ref_disp2_ = ref2;
    fastest_ = -1;
    if (max_step_disp2_ > skin_ * skin_ || !(m2 == m2)) {
        for (Index k = 0; k < n; ++k) {
            const Real v2 = p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k];
            if (v2 == m2 || !(v2 == v2)) {
                fastest_ = p.id[k];
                break;
            }
        }
    }
    auto& w = state_.walls;
    if (w.present) {
        walls_before_ = {w.x_right, w.y_top, w.f_applied_x, w.f_applied_y};
        auto& gr = w.gear_right;
        auto& gt = w.gear_top;
        gearPredictOne(w.x_right, w.v_right, gr[0], gr[1], gr[2], gr[3], taylor);
        gearPredictOne(w.y_top, w.v_top, gt[0], gt[1], gt[2], gt[3], taylor);
    }
}

// integrate (gear): the corrector of disks and walls from the forces at the predicted state.
// Reads f; writes x, v, theta, omega, the derivatives and the work of the applied forces
// (their mean over the step times the walls' displacement).
void Simulation::correctGear() {
    auto& p = state_.particles;
    const GearGains g(dt_);
    auto& G = p.gear;
    forEachRange(p.size(), [&](int, Index k0, Index k1) {
        Real* q[3] = {p.x.data(), p.y.data(), p.theta.data()};
        Real* v[3] = {p.vx.data(), p.vy.data(), p.omega.data()};
        const Real* f[3] = {p.fx.data(), p.fy.data(), p.torque.data()};
        const Real* m[3] = {p.mass.data(), p.mass.data(), p.inertia.data()};
        for (int d = 0; d < 3; ++d)
            gearCorrectRange(q[d], v[d], G[gearIndex(2, d)].data(), G[gearIndex(3, d)].data(), G[gearIndex(4, d)].data(),
                             G[gearIndex(5, d)].data(), f[d], m[d], k0, k1, g);
    });
    auto& w = state_.walls;
    if (w.present) {
        auto& gr = w.gear_right;
        auto& gt = w.gear_top;
        gearCorrectOne(w.x_right, w.v_right, gr[0], gr[1], gr[2], gr[3], w.f_right - w.f_applied_x, params_.walls.mass, g);
        gearCorrectOne(w.y_top, w.v_top, gt[0], gt[1], gt[2], gt[3], w.f_top - w.f_applied_y, params_.walls.mass, g);
        const WallsBefore& b = walls_before_;
        state_.work -= Real(0.5) * (b.fax + w.f_applied_x) * (w.x_right - b.x_right) +
                       Real(0.5) * (b.fay + w.f_applied_y) * (w.y_top - b.y_top);
    }
}

// neighbours: rebuild (and reorder) only past half the skin. Reads x; writes pairs.
void Simulation::updateNeighbors() {
    const Real half = Real(0.5) * skin_;
    if (max_ref_disp2_ > half * half) {
        rebuildPairs(state_.particles, state_.pairs, skin_, /*reorder=*/true, &state_.box);
        max_ref_disp2_ = 0;
    }
}

void Simulation::permuteParticles(const std::vector<Index>& perm) {
    gs::permuteParticles(state_.particles, state_.pairs, perm);
}

void Simulation::rebuildNeighbors(bool reorder) {
    rebuildPairs(state_.particles, state_.pairs, skin_, reorder, &state_.box);
    max_ref_disp2_ = 0;
}

// forces: pair contacts, wall contacts, preparation damping, and (kick) the disks' second
// half kick. Reads x, v; writes f, v, pairs.
void Simulation::computeForces(Real spring_dt, bool kick) {
    auto& c = state_.pairs;
    if (scratch_.version != c.version || scratch_.size != c.size())
        kernel::buildRows(c, state_.particles.size(), scratch_);
    kernel::PairStats total;
    const auto t0 = Clock::now();
    if (params_.integrator.precision == Precision::Float)
        pairPass<float>(spring_dt, total);
    else
        pairPass<double>(spring_dt, total);
    profile_.pairs += secondsSince(t0);
    state_.reset_energy += total.reset_energy;
    for (int t = 0; t < kTransitionCount; ++t) {
        state_.transitions[t] += total.count[t];
        state_.transitions_sample[t] += total.count[t];
    }
    max_overlap_excess_ = 0;
    if (total.over > 0) findWorstPair(); // sets max_overlap_excess_ > 0
    accumulatePass(kick);
}

template <class T>
void Simulation::pairPass(Real spring_dt, kernel::PairStats& total) {
    auto& p = state_.particles;
    auto& c = state_.pairs;
    const ContactParams& cp = params_.contact;
    const Real mu = drive_.mu, max_ov = params_.checks.max_overlap;
    kernel::Geometry g;
    const bool periodic = state_.box.periodic;
    if (periodic) {
        g.lx = state_.box.lx;
        g.ly = state_.box.ly;
        g.inv_lx = 1 / g.lx;
        g.inv_ly = 1 / g.ly;
    }
    forEachRange(p.size(), [&](int t, Index a0, Index a1) {
        kernel::PairStats& st = pair_stats_[t];
        st = {};
        kernel::Spill& sp = spills_[t];
        const Index* row = scratch_.row.data();
        if (mu > 0) {
            if (periodic) kernel::pairPass<T, true, true>(p, c, row, cp, mu, spring_dt, max_ov, g, a0, a1, sp, st);
            else kernel::pairPass<T, true, false>(p, c, row, cp, mu, spring_dt, max_ov, g, a0, a1, sp, st);
        } else {
            if (periodic) kernel::pairPass<T, false, true>(p, c, row, cp, mu, spring_dt, max_ov, g, a0, a1, sp, st);
            else kernel::pairPass<T, false, false>(p, c, row, cp, mu, spring_dt, max_ov, g, a0, a1, sp, st);
        }
    });
    for (int t = 0; t < threads_; ++t) {
        for (int q = 0; q < kTransitionCount; ++q) total.count[q] += pair_stats_[t].count[q];
        total.over += pair_stats_[t].over;
        total.reset_energy += pair_stats_[t].reset_energy;
    }
}

// The first pair with the largest overlap beyond checks.max_overlap (only on the way to a failure).
void Simulation::findWorstPair() {
    const auto& p = state_.particles;
    const auto& c = state_.pairs;
    Real worst = 0;
    worst_pair_ = 0;
    for (Index k = 0; k < c.size(); ++k) {
        if (c.status[k] == ContactStatus::Open) continue;
        const Index a = c.i[k], b = c.j[k];
        const Real rs = p.r[a] + p.r[b];
        const Real excess = c.fn[k] >= 0 ? rs - std::sqrt(std::pow(p.x[a] - p.x[b], 2) + std::pow(p.y[a] - p.y[b], 2)) -
                                               params_.checks.max_overlap * std::min(p.r[a], p.r[b])
                                         : 0;
        if (excess > worst) {
            worst = excess;
            worst_pair_ = k;
        }
    }
    max_overlap_excess_ = worst;
}

// Sums over all disks (momentum, FIRE's power) are taken in fixed chunks of 8192 added in
// order: the same for every thread count, and a plain serial sum when n <= 8192.
namespace {
constexpr std::int64_t kReduceChunk = 8192;
}

void Simulation::accumulatePass(bool kick) {
    auto& p = state_.particles;
    const Index n = p.size();
    kernel::AccumulateInput in;
    in.walls = &state_.walls;
    in.contact = params_.contact;
    in.half_dt = Real(0.5) * dt_;
    kernel::Damping damping = kernel::Damping::None;
    if (drive_.global_damping > 0) {
        damping = kernel::Damping::Global;
        // Momentum and mass in fixed chunks, added in chunk order.
        const std::int64_t chunks = (n + kReduceChunk - 1) / kReduceChunk;
        partial_.assign(static_cast<std::size_t>(3 * chunks), 0);
        forEachRange(chunks, [&](int, Index c0, Index c1) {
            for (Index q = c0; q < c1; ++q) {
                Real mx = 0, my = 0, mt = 0;
                const Index e = static_cast<Index>(std::min<std::int64_t>(n, (q + 1) * kReduceChunk));
                for (Index k = static_cast<Index>(q * kReduceChunk); k < e; ++k) {
                    mx += p.mass[k] * p.vx[k];
                    my += p.mass[k] * p.vy[k];
                    mt += p.mass[k];
                }
                partial_[3 * q] = mx;
                partial_[3 * q + 1] = my;
                partial_[3 * q + 2] = mt;
            }
        });
        Real mx = 0, my = 0, mt = 0;
        for (std::int64_t q = 0; q < chunks; ++q) {
            mx += partial_[3 * q];
            my += partial_[3 * q + 1];
            mt += partial_[3 * q + 2];
        }
        in.cx = drive_.global_damping * mx / mt;
        in.cy = drive_.global_damping * my / mt;
    } else if (drive_.particle_damping > 0) {
        damping = kernel::Damping::Particle;
        in.c = drive_.particle_damping;
    }
    const bool friction = drive_.mu > 0, walls = state_.walls.present;
    forEachRange(n, [&](int t, Index a0, Index a1) {
        auto& touches = touches_[t];
        touches.clear();
        kernel::AccumulateInput mine = in;
        // Shares of the ranges before this one (their pairs reaching into it), in range order.
        for (int u = 0; u + 1 < t; ++u) kernel::accumulateSpill(p, spills_[u], a0, a1, friction);
        mine.spill = t > 0 ? &spills_[t - 1] : nullptr;
        // Compile-time variants: friction (torques), walls, damping kind, kick.
        auto run = [&](auto fr, auto wl, auto kk) {
            constexpr bool F = decltype(fr)::value, W = decltype(wl)::value, K = decltype(kk)::value;
            switch (damping) {
            case kernel::Damping::None: kernel::accumulate<F, W, kernel::Damping::None, K>(p, mine, a0, a1, touches); break;
            case kernel::Damping::Global: kernel::accumulate<F, W, kernel::Damping::Global, K>(p, mine, a0, a1, touches); break;
            case kernel::Damping::Particle: kernel::accumulate<F, W, kernel::Damping::Particle, K>(p, mine, a0, a1, touches); break;
            }
        };
        using Y = std::true_type;
        using N = std::false_type;
        if (friction) {
            if (walls) kick ? run(Y{}, Y{}, Y{}) : run(Y{}, Y{}, N{});
            else kick ? run(Y{}, N{}, Y{}) : run(Y{}, N{}, N{});
        } else {
            if (walls) kick ? run(N{}, Y{}, Y{}) : run(N{}, Y{}, N{});
            else kick ? run(N{}, N{}, Y{}) : run(N{}, N{}, N{});
        }
    });
    auto& w = state_.walls;
    if (!w.present) return;
    // Wall totals over the touching disks in slot order (the others add exact zeros).
    Real fl = 0, fr = 0, fb = 0, ft = 0;
    for (int t = 0; t < threads_; ++t)
        for (const auto& q : touches_[t]) {
            fl += q.left;
            fr += q.right;
            fb += q.bottom;
            ft += q.top;
        }
    w.f_left = fl;
    w.f_right = fr;
    w.f_bottom = fb;
    w.f_top = ft;
}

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
            for (Index k = k0; k < k1; ++k) {
                p.vx[k] = (1 - a) * p.vx[k] + s * p.fx[k];
                p.vy[k] = (1 - a) * p.vy[k] + s * p.fy[k];
            }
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

// The work of a deforming periodic box, booked at each check for the steps since the one
// before. The affine remap y -> yc + s (y - yc) changes no velocity and no tangential spring
// (those follow the relative velocities), only the normal overlaps: a touching pair's overlap
// grows by (1 - s) dy^2 / d, so the elastic energy by kn delta (1 - s) dy^2 / d to first order
// in (1 - s). Over the steps since the last check the factors s multiply to ly_now / ly_then,
// and the sum V = sum kn delta dy^2 / d is taken now: W += -ln(ly_now / ly_then) V. Booked
// every step (checks.interval = 1) this is exact to first order; from the sum at each 100th
// step it is off by the change of V over the interval (a few per cent of W in a rattling
// packing, tests/test_kernels.cpp), inside the check's tolerance.
void Simulation::accountBoxWork() {
    const auto& b = state_.box;
    if (!b.periodic || params_.periodic.erate_y == 0) return;
    const Real t_then = std::max<Real>(0, state_.time - params_.checks.interval * dt_);
    const Real ly_then = params_.periodic.ly * (1 + params_.periodic.erate_y * t_then);
    const auto& p = state_.particles;
    const auto& c = state_.pairs;
    Real v = 0;
    for (Index k = 0; k < c.size(); ++k) {
        const Index a = c.i[k], bb = c.j[k];
        Real dx = p.x[a] - p.x[bb], dy = p.y[a] - p.y[bb];
        dx -= b.lx * std::nearbyint(dx / b.lx);
        dy -= b.ly * std::nearbyint(dy / b.ly);
        const Real d = std::sqrt(dx * dx + dy * dy), delta = p.r[a] + p.r[bb] - d;
        if (delta > 0 && d > 0) v += params_.contact.kn * delta * dy * dy / d;
    }
    state_.work -= std::log(b.ly / ly_then) * v;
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

Real Simulation::kineticEnergy() const {
    const auto& p = state_.particles;
    Real e = 0;
    for (Index k = 0; k < p.size(); ++k)
        e += p.mass[k] * (p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k]) + p.inertia[k] * p.omega[k] * p.omega[k];
    return Real(0.5) * e;
}

Real Simulation::wallKineticEnergy() const {
    const auto& w = state_.walls;
    if (!w.present) return 0;
    return Real(0.5) * params_.walls.mass * (w.v_right * w.v_right + w.v_top * w.v_top);
}

Real Simulation::elasticEnergy() const {
    const auto& p = state_.particles;
    const auto& c = state_.pairs;
    const ContactParams& cp = params_.contact;
    Real e = 0;
    const Box& box = state_.box;
    for (Index k = 0; k < c.size(); ++k) {
        const Index a = c.i[k], b = c.j[k];
        Real dx = p.x[a] - p.x[b], dy = p.y[a] - p.y[b];
        if (box.periodic) {
            dx -= box.lx * std::nearbyint(dx / box.lx);
            dy -= box.ly * std::nearbyint(dy / box.ly);
        }
        const Real d = std::hypot(dx, dy);
        const Real delta = p.r[a] + p.r[b] - d;
        if (delta <= 0) continue;
        e += cp.kn * delta * delta + cp.kt * c.spring[k] * c.spring[k];
    }
    const auto& w = state_.walls;
    if (w.present) {
        for (Index k = 0; k < p.size(); ++k) {
            const Real r = p.r[k];
            for (Real d : {r - (p.x[k] - w.x_left), r - (w.x_right - p.x[k]), r - (p.y[k] - w.y_bottom),
                           r - (w.y_top - p.y[k])})
                if (d > 0) e += cp.kn * d * d;
        }
    }
    return Real(0.5) * e;
}

Real Simulation::checkedEnergy() const {
    return kineticEnergy() + wallKineticEnergy() + elasticEnergy() - state_.reset_energy;
}

void Simulation::checkState() const {
    const auto& p = state_.particles;
    Real sum = 0;
    for (Index k = 0; k < p.size(); ++k) sum += p.x[k] + p.y[k] + p.vx[k] + p.vy[k] + p.omega[k];
    const auto& w = state_.walls;
    sum += w.x_right + w.y_top + w.v_right + w.v_top;
    if (!std::isfinite(sum)) {
        for (Index k = 0; k < p.size(); ++k)
            if (!std::isfinite(p.x[k] + p.y[k] + p.vx[k] + p.vy[k] + p.omega[k]))
                fail("non-finite position or velocity of disk " + std::to_string(p.id[k]));
        fail("non-finite wall position or velocity");
    }
    const Real e = checkedEnergy();
    const Real allowed = state_.energy0 + state_.work;
    const Real scale = std::abs(state_.energy0) + std::abs(state_.work);
    if (e > allowed + params_.checks.energy_tolerance * scale) {
        // Where the energy sits: the disk with the most kinetic energy.
        Index hot = 0;
        Real hot_e = -1;
        for (Index k = 0; k < p.size(); ++k) {
            const Real ek = p.mass[k] * (p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k]) + p.inertia[k] * p.omega[k] * p.omega[k];
            if (ek > hot_e) {
                hot_e = ek;
                hot = k;
            }
        }
        std::ostringstream m, o;
        m << "mechanical energy " << e << " exceeds the initial energy plus the work of the "
          << (state_.box.periodic ? "box" : "walls") << " (" << allowed
          << ") by more than checks.energy_tolerance = " << params_.checks.energy_tolerance
          << ": the integration is creating energy";
        if (p.size() > 0) m << " (the most energetic disk: " << p.id[hot] << ", kinetic energy " << Real(0.5) * hot_e << ")";
        if (w.present) m << "; walls' kinetic energy " << wallKineticEnergy();
        o << "the energy balance itself (checks.energy_tolerance = " << params_.checks.energy_tolerance
          << ") may be too tight for this scene";
        fail(m.str(), o.str());
    }
}

void Simulation::fail(const std::string& what, const std::string& otherwise) const {
    std::ostringstream m;
    m << "numerical failure at step " << state_.step << " (t = " << state_.time << "): " << what
      << ". Likely cause: " << likelyCause(step_choice_, params_);
    if (!otherwise.empty() && step_choice_.closest_ratio < 0.5) m << "; more likely " << otherwise;
    throw NumericalError(m.str());
}

} // namespace gs
