// Gear's sixth-value predictor-corrector (integrator.scheme = "gear", docs/tradeoff.md): the
// derivatives' start, the predictor and the corrector of Simulation::step.
#include "simulation.h"
#include "simulation_ranges.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

namespace gs {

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
            trackLargestMove(vx[k], vy[k], x[k] - xr[k], y[k] - yr[k], m2, ref2);
        }
        range_max_[t] = {std::bit_cast<Real>(m2), std::bit_cast<Real>(ref2)};
    });
    collectRangeMax(dt);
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

} // namespace gs
