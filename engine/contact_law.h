// The contact law of one disk pair (paper Sec. 2.1), free of any storage layout: the
// reference definition. The step does not call computePairForce: its force kernels
// (kernels.h, and the records' AVX-512 loop in kernel_records.h) are specialised copies of
// it, and tests/test_kernels.cpp holds every kernel to this law pair by pair; a change of the
// law is made here and in both kernels. wallNormalForce, leverArm and contactTime are shared.
#pragma once

#include "params.h"
#include "state.h"

#include <cmath>

namespace gs {

// Input: n = (x_i - x_j)/d, the overlap delta = r_i + r_j - d > 0, the relative
// velocity v_i - v_j, the spins, and the spring D_t before this step.
struct PairKinematics {
    Real nx, ny;     // unit normal from j to i
    Real d;          // centre distance
    Real delta;      // overlap (> 0)
    Real dvx, dvy;   // v_i - v_j
    Real wi, wj;     // angular velocities
    Real ri, rj;     // radii
};

struct PairForce {
    Real fn;              // normal force on i along n (>= 0)
    Real ft;              // tangential force on i along t = (-n_y, n_x)
    Real spring;          // D_t after this step
    ContactStatus status; // Closed or Sliding
    // On the cap: 1/2 kt (spring^2 - D*^2), the change of the spring's energy that the
    // rescaling makes (D* = spring_old + rate dt, the spring before it); 0 while sticking.
    Real reset_energy = 0;
};

// Advances the tangential spring by dt and returns the forces. With mu == 0 the
// contact is frictionless: no tangential force, the spring stays 0, status C.
inline PairForce computePairForce(const ContactParams& c, Real mu, const PairKinematics& k,
                                  Real spring_old, Real dt) {
    const Real tx = -k.ny, ty = k.nx;
    const Real vn = k.dvx * k.nx + k.dvy * k.ny;   // separation rate: d' = vn
    const Real vt = k.dvx * tx + k.dvy * ty;
    Real fn = c.kn * k.delta - c.gamma_n * vn;      // delta' = -vn
    if (fn < 0) fn = 0;
    PairForce out{fn, 0, 0, ContactStatus::Closed};
    if (mu <= 0) return out;
    // Eq. 4 with the overlap factor: a rigid rotation of the pair leaves D_t unchanged.
    const Real rate = -k.ri * k.wi - k.rj * k.wj + (k.ri + k.rj) / k.d * vt;
    Real spring = spring_old + rate * dt;
    Real ft = -c.kt * spring - c.gamma_t * rate;
    const Real limit = mu * fn;
    if (std::abs(ft) > limit) {
        ft = std::copysign(limit, ft);
        // Spring + dashpot give exactly +-mu Fn. The rescaling is no work of the disks: in a
        // fast slide (gamma_t |rate| > mu Fn + kt |D*|) it sets a spring longer than D*, whose
        // 1/2 kt D_t^2 the disks never paid for; otherwise it shortens the spring (the
        // slider dissipates). Its energy change is booked apart (State::reset_energy), so
        // that the disks' energy plus the springs' minus that sum can only fall by the
        // dashpots' dissipation gamma_n vn^2 + gamma_t rate^2 (and rise by the walls' work).
        const Real trial = spring;
        spring = -(ft + c.gamma_t * rate) / c.kt;
        out.reset_energy = Real(0.5) * c.kt * (spring * spring - trial * trial);
        out.status = ContactStatus::Sliding;
    }
    out.ft = ft;
    out.spring = spring;
    return out;
}

// Lever arms that sum to d, so that the tangential forces and the torques
// conserve angular momentum exactly.
inline Real leverArm(Real ri, Real rj, Real d) { return d * ri / (ri + rj); }

// Normal force of a frictionless wall on a disk: overlap delta > 0, approach rate delta'.
inline Real wallNormalForce(const ContactParams& c, Real delta, Real delta_rate) {
    const Real fn = c.kn * delta + c.gamma_n * delta_rate;
    return fn > 0 ? fn : 0;
}

// Binary contact duration of the undamped pair of effective mass m_eff.
inline Real contactTime(Real kn, Real m_eff) { return kPi / std::sqrt(kn / m_eff); }

} // namespace gs
