// The energies and the O(N) checks of Simulation (NaN, the energy balance with the work of the
// walls or of a deforming box), and the numerical-failure message (docs/stability.md).
#include "simulation.h"

#include "simulation_ranges.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

namespace gs {

namespace {

// The terms of the energy sums, one function each, shared by the public energies (plain
// serial sums) and the checks (the terms found on the worker threads, then added in the same
// order): both give the same bits. A term that the loops of before skipped is an exact zero
// here: every sum is of terms >= 0, so x + 0 is x.
struct EnergyTerms {
    const Particles& p;
    const PairList& c;
    const Box& box;
    const Walls& w;
    ContactParams cp;
    Real inv_lx, inv_ly;

    EnergyTerms(const State& s, const ContactParams& contact)
        : p(s.particles), c(s.pairs), box(s.box), w(s.walls), cp(contact),
          inv_lx(s.box.periodic ? 1 / s.box.lx : 0), inv_ly(s.box.periodic ? 1 / s.box.ly : 0) {}

    // m v^2 + I w^2 of disk k.
    Real kinetic(Index k) const {
        return p.mass[k] * (p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k]) + p.inertia[k] * p.omega[k] * p.omega[k];
    }
    // The centre difference of pair k as the force kernel takes it (the minimum image in a
    // periodic box; std::hypot would differ in the last bit now and then, at ten times the
    // cost: the checks took 3.6 % of the LAMMPS workload).
    void separation(Index k, Real& dx, Real& dy, Real& d, Real& delta) const {
        const Index a = c.i[k], b = c.j[k];
        dx = p.x[a] - p.x[b];
        dy = p.y[a] - p.y[b];
        if (box.periodic) {
            dx -= box.lx * std::nearbyint(dx * inv_lx);
            dy -= box.ly * std::nearbyint(dy * inv_ly);
        }
        d = std::sqrt(dx * dx + dy * dy);
        delta = p.r[a] + p.r[b] - d;
    }
    // kn delta^2 + kt D^2 of pair k, 0 apart.
    Real pairElastic(Index k) const {
        Real dx, dy, d, delta;
        separation(k, dx, dy, d, delta);
        return delta <= 0 ? Real(0) : cp.kn * delta * delta + cp.kt * c.spring[k] * c.spring[k];
    }
    // kn delta^2 of disk k / 4 against wall k % 4 (left, right, bottom, top), 0 apart.
    Real wallElastic(Index q) const {
        const Index k = q / 4;
        const Real r = p.r[k];
        Real d = 0;
        switch (q % 4) {
        case 0: d = r - (p.x[k] - w.x_left); break;
        case 1: d = r - (w.x_right - p.x[k]); break;
        case 2: d = r - (p.y[k] - w.y_bottom); break;
        default: d = r - (w.y_top - p.y[k]); break;
        }
        return d > 0 ? cp.kn * d * d : Real(0);
    }
    // kn delta dy^2 / d of pair k (a deforming box's work), 0 apart.
    Real boxWork(Index k) const {
        Real dx, dy, d, delta;
        separation(k, dx, dy, d, delta);
        return delta > 0 && d > 0 ? cp.kn * delta * dy * dy / d : Real(0);
    }
};

// The sum of disk k's position and velocities: not finite if any of them is not.
Real motion(const Particles& p, Index k) { return p.x[k] + p.y[k] + p.vx[k] + p.vy[k] + p.omega[k]; }

template <class Term>
Real serialSum(Index n, Real sum, Term term) {
    for (Index k = 0; k < n; ++k) sum += term(k);
    return sum;
}

} // namespace

// sum + term(0) + term(1) + ... + term(n - 1), added in that order; the terms found first on
// the worker threads (into terms_).
template <class Term>
Real Simulation::orderedSum(Index n, Real sum, Term term) {
    terms_.resize(static_cast<std::size_t>(n));
    forEachRange(n, [&](int, Index k0, Index k1) {
        Real* __restrict out = terms_.data();
        for (Index k = k0; k < k1; ++k) out[k] = term(k);
    });
    const Real* __restrict in = terms_.data();
    for (Index k = 0; k < n; ++k) sum += in[k];
    return sum;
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
    const EnergyTerms e(state_, params_.contact);
    const Real v = orderedSum(state_.pairs.size(), 0, [&e](Index k) { return e.boxWork(k); });
    state_.work -= std::log(b.ly / ly_then) * v;
}

Real Simulation::kineticEnergy() const {
    const EnergyTerms e(state_, params_.contact);
    return Real(0.5) * serialSum(state_.particles.size(), 0, [&e](Index k) { return e.kinetic(k); });
}

Real Simulation::wallKineticEnergy() const {
    const auto& w = state_.walls;
    if (!w.present) return 0;
    return Real(0.5) * params_.walls.mass * (w.v_right * w.v_right + w.v_top * w.v_top);
}

Real Simulation::elasticEnergy() const {
    const EnergyTerms e(state_, params_.contact);
    Real sum = serialSum(state_.pairs.size(), 0, [&e](Index k) { return e.pairElastic(k); });
    if (state_.walls.present) sum = serialSum(4 * state_.particles.size(), sum, [&e](Index q) { return e.wallElastic(q); });
    return Real(0.5) * sum;
}

Real Simulation::checkedEnergy() const {
    return kineticEnergy() + wallKineticEnergy() + elasticEnergy() - state_.reset_energy;
}

// checkedEnergy with the terms found on the worker threads: the same bits.
Real Simulation::checkedEnergyThreaded() {
    const EnergyTerms e(state_, params_.contact);
    const Index n = state_.particles.size();
    const Real kinetic = Real(0.5) * orderedSum(n, 0, [&e](Index k) { return e.kinetic(k); });
    Real sum = orderedSum(state_.pairs.size(), 0, [&e](Index k) { return e.pairElastic(k); });
    if (state_.walls.present) sum = orderedSum(4 * n, sum, [&e](Index q) { return e.wallElastic(q); });
    return kinetic + wallKineticEnergy() + Real(0.5) * sum - state_.reset_energy;
}

void Simulation::checkState() const {
    const auto& p = state_.particles;
    Real sum = 0;
    for (Index k = 0; k < p.size(); ++k) sum += motion(p, k);
    checkFinite(sum);
    checkEnergy(checkedEnergy());
}

// checkState as the step runs it: the sums' terms on the worker threads.
void Simulation::checkStateThreaded() {
    const auto& p = state_.particles;
    // The sum of everything in fixed chunks, so that every thread count decides alike.
    const Index n = p.size();
    constexpr Index kChunk = 8192;
    const Index chunks = (n + kChunk - 1) / kChunk;
    partial_.assign(static_cast<std::size_t>(chunks), 0);
    forEachRange(chunks, [&](int, Index c0, Index c1) {
        for (Index q = c0; q < c1; ++q) {
            Real s = 0;
            for (Index k = q * kChunk; k < std::min(n, (q + 1) * kChunk); ++k) s += motion(p, k);
            partial_[static_cast<std::size_t>(q)] = s;
        }
    });
    Real sum = 0;
    for (Real s : partial_) sum += s;
    checkFinite(sum);
    checkEnergy(checkedEnergyThreaded());
}

// sum: of the disks' positions and velocities; not finite, the disk (or wall) to blame.
void Simulation::checkFinite(Real sum) const {
    const auto& p = state_.particles;
    const auto& w = state_.walls;
    sum += w.x_right + w.y_top + w.v_right + w.v_top;
    if (std::isfinite(sum)) return;
    for (Index k = 0; k < p.size(); ++k)
        if (!std::isfinite(motion(p, k)))
            fail("non-finite position or velocity of disk " + std::to_string(p.id[k]));
    fail("non-finite wall position or velocity");
}

// e: the mechanical energy (checkedEnergy); beyond the energy balance, a failure.
void Simulation::checkEnergy(Real e) const {
    const auto& p = state_.particles;
    const auto& w = state_.walls;
    const Real allowed = state_.energy0 + state_.work;
    const Real scale = std::abs(state_.energy0) + std::abs(state_.work);
    if (!(e > allowed + params_.checks.energy_tolerance * scale)) return;
    // Where the energy sits: the disk with the most kinetic energy.
    const EnergyTerms terms(state_, params_.contact);
    Index hot = 0;
    Real hot_e = -1;
    for (Index k = 0; k < p.size(); ++k) {
        const Real ek = terms.kinetic(k);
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

void Simulation::fail(const std::string& what, const std::string& otherwise) const {
    std::ostringstream m;
    m << "numerical failure at step " << state_.step << " (t = " << state_.time << "): " << what
      << ". Likely cause: " << likelyCause(step_choice_, params_);
    if (!otherwise.empty() && step_choice_.closest_ratio < 0.5) m << "; more likely " << otherwise;
    throw NumericalError(m.str());
}

} // namespace gs
