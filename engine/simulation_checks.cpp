// The energies and the O(N) checks of Simulation (NaN, the energy balance with the work of the
// walls or of a deforming box), and the numerical-failure message (docs/stability.md).
#include "simulation.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

namespace gs {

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
    const Real inv_lx = 1 / b.lx, inv_ly = 1 / b.ly;
    for (Index k = 0; k < c.size(); ++k) {
        const Index a = c.i[k], bb = c.j[k];
        Real dx = p.x[a] - p.x[bb], dy = p.y[a] - p.y[bb];
        dx -= b.lx * std::nearbyint(dx * inv_lx); // the image the force kernel takes
        dy -= b.ly * std::nearbyint(dy * inv_ly);
        const Real d = std::sqrt(dx * dx + dy * dy), delta = p.r[a] + p.r[bb] - d;
        if (delta > 0 && d > 0) v += params_.contact.kn * delta * dy * dy / d;
    }
    state_.work -= std::log(b.ly / ly_then) * v;
}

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
    const Real inv_lx = box.periodic ? 1 / box.lx : 0, inv_ly = box.periodic ? 1 / box.ly : 0;
    for (Index k = 0; k < c.size(); ++k) {
        const Index a = c.i[k], b = c.j[k];
        Real dx = p.x[a] - p.x[b], dy = p.y[a] - p.y[b];
        if (box.periodic) {
            dx -= box.lx * std::nearbyint(dx * inv_lx);
            dy -= box.ly * std::nearbyint(dy * inv_ly);
        }
        // The distance as the force kernel takes it (std::hypot would differ in the last bit
        // now and then, at ten times the cost: the checks took 3.6 % of the LAMMPS workload).
        const Real d = std::sqrt(dx * dx + dy * dy);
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
