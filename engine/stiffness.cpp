#include "stiffness.h"

#include "contact_law.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <tuple>

namespace gs {

namespace {

// One touching pair a = pairs.i, b = pairs.j in the engine's convention: n = (x_a - x_b)/d,
// t = (-n_y, n_x); the force on a is Fn n + Ft t, on b the opposite; torques
// tau_a = -l_a Ft, tau_b = -l_b Ft with l_a = d r_a/(r_a + r_b), l_b = d - l_a.
//
// Elastic forces: Fn = kn delta; Ft = -kt D (closed, D the stored spring), s mu Fn (sliding).
// Along a generalised velocity (u_a, w_a = R omega_a, u_b, w_b), with du = u_a - u_b,
// a = du.n (= d'), b = du.t:
//   Fn'  = -kn a
//   D'   = -r_a omega_a - r_b omega_b + (r_a + r_b)/d b         (contact_law.h, Eq. 4)
//   Ft'  = -kt D' (closed), s mu Fn' (sliding), 0 (no friction)
//   n' = (b/d) t, t' = -(b/d) n  =>  (force on a)' = Fn' n + Ft' t + (b/d)(Fn t - Ft n)
//   l_a' = a r_a/(r_a + r_b), l_b' = a r_b/(r_a + r_b)
//   tau_a' = -l_a' Ft - l_a Ft',  tau_b' = -l_b' Ft - l_b Ft'
// and K u = -(force on a, tau_a / R, force on b, tau_b / R)'.
enum class Tangential { None, Spring, Capped };

struct PairGeometry {
    Real nx, ny, d, ra, rb;
    Real fn, ft;  // elastic forces at the current configuration
    Tangential mode;
    Real kn, kt, smu; // smu = s mu for a capped contact
};

// out[0..5] = K_local u[0..5], local order (ax, ay, a_rot, bx, by, b_rot).
inline void pairProduct(const PairGeometry& g, Real rbar, const Real* u, Real* out) {
    const Real tx = -g.ny, ty = g.nx;
    const Real dux = u[0] - u[3], duy = u[1] - u[4];
    const Real a = dux * g.nx + duy * g.ny;
    const Real b = dux * tx + duy * ty;
    const Real wa = u[2] / rbar, wb = u[5] / rbar;
    const Real fn_dot = -g.kn * a;
    Real ft_dot = 0;
    switch (g.mode) {
    case Tangential::None: break;
    case Tangential::Spring: ft_dot = -g.kt * (-g.ra * wa - g.rb * wb + (g.ra + g.rb) / g.d * b); break;
    case Tangential::Capped: ft_dot = g.smu * fn_dot; break;
    }
    const Real turn = b / g.d; // rate at which n and t turn
    const Real fx_dot = fn_dot * g.nx + ft_dot * tx + turn * (g.fn * tx - g.ft * g.nx);
    const Real fy_dot = fn_dot * g.ny + ft_dot * ty + turn * (g.fn * ty - g.ft * g.ny);
    const Real rs = g.ra + g.rb;
    const Real la = g.d * g.ra / rs, lb = g.d - la;
    const Real tau_a_dot = -(a * g.ra / rs) * g.ft - la * ft_dot;
    const Real tau_b_dot = -(a * g.rb / rs) * g.ft - lb * ft_dot;
    out[0] = -fx_dot;
    out[1] = -fy_dot;
    out[2] = -tau_a_dot / rbar;
    out[3] = fx_dot;
    out[4] = fy_dot;
    out[5] = -tau_b_dot / rbar;
}

// The geometry of pair k, or false when it does not touch.
bool pairGeometry(const Simulation& sim, Index k, PairGeometry& g) {
    const auto& p = sim.state().particles;
    const auto& c = sim.state().pairs;
    if (c.status[k] == ContactStatus::Open) return false;
    const Index a = c.i[k], b = c.j[k];
    const Real dx = p.x[a] - p.x[b], dy = p.y[a] - p.y[b];
    const Real rs = p.r[a] + p.r[b];
    const Real d2 = dx * dx + dy * dy;
    if (d2 >= rs * rs || !(d2 > 0)) return false;
    const ContactParams& cp = sim.params().contact;
    const Real d = std::sqrt(d2);
    g.nx = dx / d;
    g.ny = dy / d;
    g.d = d;
    g.ra = p.r[a];
    g.rb = p.r[b];
    g.kn = cp.kn;
    g.kt = cp.kt;
    g.fn = cp.kn * (rs - d);
    g.smu = 0;
    const Real mu = sim.drive().mu;
    if (!(mu > 0)) {
        g.mode = Tangential::None;
        g.ft = 0;
    } else if (c.status[k] == ContactStatus::Sliding) {
        g.mode = Tangential::Capped;
        // The slip sign: that of the stored force (of the spring when the force is 0).
        const Real s = c.ft[k] != 0 ? std::copysign(Real(1), c.ft[k]) : std::copysign(Real(1), -c.spring[k]);
        g.smu = s * mu;
        g.ft = g.smu * g.fn;
    } else {
        g.mode = Tangential::Spring;
        g.ft = -cp.kt * c.spring[k];
    }
    return true;
}

// Wall overlaps of disk k: left, right, bottom, top (> 0 when touching).
struct WallOverlaps {
    Real left, right, bottom, top;
};
WallOverlaps wallOverlaps(const Simulation& sim, Index k) {
    const auto& p = sim.state().particles;
    const auto& w = sim.state().walls;
    const Real r = p.r[k];
    return {r - (p.x[k] - w.x_left), r - (w.x_right - p.x[k]), r - (p.y[k] - w.y_bottom), r - (w.y_top - p.y[k])};
}

} // namespace

double stiffnessRotationScale(const Simulation& sim) {
    const auto& p = sim.state().particles;
    if (p.size() == 0) return 1;
    double s = 0;
    for (Index k = 0; k < p.size(); ++k) s += p.r[k];
    return s / p.size();
}

std::size_t stiffnessDofs(const Simulation& sim) {
    return 3 * static_cast<std::size_t>(sim.state().particles.size()) + (sim.state().walls.present ? 2 : 0);
}

std::vector<double> generalisedVelocity(const Simulation& sim) {
    const auto& p = sim.state().particles;
    const Real rbar = stiffnessRotationScale(sim);
    std::vector<double> v(stiffnessDofs(sim));
    for (Index k = 0; k < p.size(); ++k) {
        v[3 * k] = p.vx[k];
        v[3 * k + 1] = p.vy[k];
        v[3 * k + 2] = rbar * p.omega[k];
    }
    const auto& w = sim.state().walls;
    if (w.present) {
        const std::size_t n3 = 3 * static_cast<std::size_t>(p.size());
        v[n3] = w.v_right;
        v[n3 + 1] = w.v_top;
    }
    return v;
}

std::vector<double> stiffnessProduct(const Simulation& sim, const std::vector<double>& u) {
    const std::size_t n = stiffnessDofs(sim);
    if (u.size() != n)
        throw std::invalid_argument("stiffnessProduct: vector of size " + std::to_string(u.size()) +
                                    ", the layout has " + std::to_string(n) + " components");
    std::vector<double> out(n, 0.0);
    const Real rbar = stiffnessRotationScale(sim);
    const auto& c = sim.state().pairs;
    PairGeometry g;
    for (Index k = 0; k < c.size(); ++k) {
        if (!pairGeometry(sim, k, g)) continue;
        const std::size_t a = 3 * static_cast<std::size_t>(c.i[k]), b = 3 * static_cast<std::size_t>(c.j[k]);
        const Real in[6] = {u[a], u[a + 1], u[a + 2], u[b], u[b + 1], u[b + 2]};
        Real o[6];
        pairProduct(g, rbar, in, o);
        out[a] += o[0];
        out[a + 1] += o[1];
        out[a + 2] += o[2];
        out[b] += o[3];
        out[b + 1] += o[4];
        out[b + 2] += o[5];
    }
    const auto& w = sim.state().walls;
    if (w.present) {
        const auto& p = sim.state().particles;
        const Real kn = sim.params().contact.kn;
        const std::size_t xr = 3 * static_cast<std::size_t>(p.size()), yt = xr + 1;
        for (Index k = 0; k < p.size(); ++k) {
            const WallOverlaps o = wallOverlaps(sim, k);
            const std::size_t x = 3 * static_cast<std::size_t>(k), y = x + 1;
            if (o.left > 0) out[x] += kn * u[x];
            if (o.bottom > 0) out[y] += kn * u[y];
            if (o.right > 0) {
                const Real s = kn * (u[x] - u[xr]);
                out[x] += s;
                out[xr] -= s;
            }
            if (o.top > 0) {
                const Real s = kn * (u[y] - u[yt]);
                out[y] += s;
                out[yt] -= s;
            }
        }
    }
    return out;
}

double stiffnessQuotient(const Simulation& sim) {
    const std::vector<double> v = generalisedVelocity(sim);
    double vv = 0;
    for (double x : v) vv += x * x;
    if (!(vv > 0)) return std::numeric_limits<double>::quiet_NaN();
    const std::vector<double> kv = stiffnessProduct(sim, v);
    double vkv = 0;
    for (std::size_t k = 0; k < v.size(); ++k) vkv += v[k] * kv[k];
    return vkv / vv;
}

Eigen::SparseMatrix<double> assembleStiffness(const Simulation& sim) {
    using Triplet = Eigen::Triplet<double, int>;
    const std::size_t n = stiffnessDofs(sim);
    const Real rbar = stiffnessRotationScale(sim);
    const auto& c = sim.state().pairs;
    std::vector<Triplet> t;
    t.reserve(36 * static_cast<std::size_t>(c.size()) / 2 + 8 * sim.state().particles.size());
    PairGeometry g;
    for (Index k = 0; k < c.size(); ++k) {
        if (!pairGeometry(sim, k, g)) continue;
        const int dof[6] = {3 * c.i[k], 3 * c.i[k] + 1, 3 * c.i[k] + 2, 3 * c.j[k], 3 * c.j[k] + 1, 3 * c.j[k] + 2};
        for (int col = 0; col < 6; ++col) {
            Real e[6] = {0, 0, 0, 0, 0, 0}, o[6];
            e[col] = 1;
            pairProduct(g, rbar, e, o);
            for (int row = 0; row < 6; ++row)
                if (o[row] != 0) t.emplace_back(dof[row], dof[col], o[row]);
        }
    }
    const auto& w = sim.state().walls;
    if (w.present) {
        const auto& p = sim.state().particles;
        const Real kn = sim.params().contact.kn;
        const int xr = 3 * p.size(), yt = xr + 1;
        for (Index k = 0; k < p.size(); ++k) {
            const WallOverlaps o = wallOverlaps(sim, k);
            const int x = 3 * k, y = x + 1;
            if (o.left > 0) t.emplace_back(x, x, kn);
            if (o.bottom > 0) t.emplace_back(y, y, kn);
            for (auto [q, wall, touching] : {std::tuple{x, xr, o.right > 0}, std::tuple{y, yt, o.top > 0}}) {
                if (!touching) continue;
                t.emplace_back(q, q, kn);
                t.emplace_back(q, wall, -kn);
                t.emplace_back(wall, q, -kn);
                t.emplace_back(wall, wall, kn);
            }
        }
    }
    Eigen::SparseMatrix<double> K(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
    K.setFromTriplets(t.begin(), t.end());
    return K;
}

} // namespace gs
