#include "simulation.h"

#include "contact_law.h"
#include "neighbor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace gs {

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

Real smallestRadius(const SceneParams& p) {
    if (p.type == SceneType::Free) {
        Real r = std::numeric_limits<Real>::infinity();
        for (Real v : p.particles.r) r = std::min(r, v);
        return r;
    }
    return p.packing.r_min;
}

Real sceneDensity(const SceneParams& p) {
    return p.type == SceneType::Free ? p.particles.density : p.packing.density;
}

int transitionIndex(ContactStatus from, ContactStatus to) {
    using S = ContactStatus;
    if (from == S::Closed && to == S::Sliding) return kCS;
    if (from == S::Sliding && to == S::Closed) return kSC;
    if (from == S::Sliding && to == S::Open) return kSO;
    if (from == S::Closed && to == S::Open) return kCO;
    if (from == S::Open && to == S::Sliding) return kOS;
    if (from == S::Open && to == S::Closed) return kOC;
    return -1;
}

} // namespace

Real lightestPairContactTime(const SceneParams& p) {
    const Real r = smallestRadius(p);
    const Real m = sceneDensity(p) * kPi * r * r;
    Real m_eff = m / 2; // two of the smallest disks
    if (p.type == SceneType::Biaxial) m_eff = std::min(m_eff, m * p.walls.mass / (m + p.walls.mass)); // disk on a wall
    return contactTime(p.contact.kn, m_eff);
}

Real timeStep(const SceneParams& p) {
    if (p.integrator.dt > 0) return p.integrator.dt;
    return lightestPairContactTime(p) / p.integrator.steps_per_contact;
}

Simulation::Simulation(const SceneParams& params, State state, bool forces_valid)
    : params_(params), state_(std::move(state)) {
    dt_ = timeStep(params_);
    t_c_ = lightestPairContactTime(params_);
    Real rmax = 0;
    for (Real r : state_.particles.r) rmax = std::max(rmax, r);
    skin_ = params_.neighbor.skin * rmax;
    updateDrive(state_.time);
    if (!forces_valid) {
        rebuildPairs(state_.particles, state_.pairs, skin_, /*reorder=*/true);
        computeForces(/*spring_dt=*/0); // initial forces: springs of touching pairs start at 0
        state_.energy0 = kineticEnergy() + wallKineticEnergy() + elasticEnergy();
    }
}

// ---------------------------------------------------------------------------
// The step
// ---------------------------------------------------------------------------

void Simulation::step() {
    auto t0 = Clock::now();
    predict();                     // uses the applied forces of time t
    updateDrive(state_.time + dt_); // forces below are those of t + dt
    profile_.predict += secondsSince(t0);

    t0 = Clock::now();
    updateNeighbors();
    profile_.neighbors += secondsSince(t0);

    t0 = Clock::now();
    computeForces(dt_);
    profile_.forces += secondsSince(t0);

    t0 = Clock::now();
    integrate();
    advanceProtocol();
    profile_.integrate += secondsSince(t0);

    t0 = Clock::now();
    if (max_step_disp2_ > skin_ * skin_)
        fail("disk " + std::to_string(fastest_) + " moved " + std::to_string(std::sqrt(max_step_disp2_)) +
             " in one step, more than the neighbour skin " + std::to_string(skin_));
    if (max_overlap_excess_ > 0) {
        const Index a = state_.pairs.i[worst_pair_], b = state_.pairs.j[worst_pair_];
        const auto& p = state_.particles;
        const Real d = std::hypot(p.x[a] - p.x[b], p.y[a] - p.y[b]);
        std::ostringstream m;
        m << "overlap of disks " << p.id[a] << " and " << p.id[b] << " is "
          << (p.r[a] + p.r[b] - d) / std::min(p.r[a], p.r[b])
          << " of the smaller radius, beyond checks.max_overlap = " << params_.checks.max_overlap;
        fail(m.str());
    }
    if (params_.checks.interval > 0 && state_.step % params_.checks.interval == 0) checkState();
    profile_.checks += secondsSince(t0);
    ++profile_.steps;
}

// drive: applied wall forces, damping and friction at time t (the end of this step).
void Simulation::updateDrive(Real t) {
    auto& w = state_.walls;
    auto& pr = state_.protocol;
    drive_ = Drive{};
    if (params_.type == SceneType::Free) {
        drive_.mu = params_.contact.mu;
        return;
    }
    w.f_applied_x = params_.walls.f0;
    switch (pr.phase) {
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

// predict: v += dt/2 f/m, x += dt v for disks and movable walls. Reads f; writes v, x, work.
void Simulation::predict() {
    auto& p = state_.particles;
    const Real h = Real(0.5) * dt_, dt = dt_;
    const Index n = p.size();
    Real m2 = 0;
    Index fastest = 0;
    for (Index k = 0; k < n; ++k) {
        const Real im = 1 / p.mass[k];
        p.vx[k] += h * p.fx[k] * im;
        p.vy[k] += h * p.fy[k] * im;
        p.omega[k] += h * p.torque[k] / p.inertia[k];
        p.x[k] += dt * p.vx[k];
        p.y[k] += dt * p.vy[k];
        p.theta[k] += dt * p.omega[k];
        const Real v2 = p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k];
        if (v2 > m2) {
            m2 = v2;
            fastest = k;
        }
    }
    max_step_disp2_ = m2 * dt * dt;
    fastest_ = n > 0 ? p.id[fastest] : -1;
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

// neighbours: rebuild (and reorder) only past half the skin. Reads x; writes pairs.
void Simulation::updateNeighbors() {
    const Real half = Real(0.5) * skin_;
    if (maxDisplacementSquared(state_.particles, state_.pairs) > half * half)
        rebuildPairs(state_.particles, state_.pairs, skin_, /*reorder=*/true);
}

void Simulation::permuteParticles(const std::vector<Index>& perm) {
    gs::permuteParticles(state_.particles, state_.pairs, perm);
}

void Simulation::rebuildNeighbors(bool reorder) {
    rebuildPairs(state_.particles, state_.pairs, skin_, reorder);
}

// forces: pair contacts, wall contacts, preparation damping. Reads x, v; writes f, pairs.
void Simulation::computeForces(Real spring_dt) {
    auto& p = state_.particles;
    std::fill(p.fx.begin(), p.fx.end(), Real(0));
    std::fill(p.fy.begin(), p.fy.end(), Real(0));
    std::fill(p.torque.begin(), p.torque.end(), Real(0));
    computePairForces(spring_dt);
    computeWallForces();
    applyDamping();
}

void Simulation::computePairForces(Real spring_dt) {
    auto& p = state_.particles;
    auto& c = state_.pairs;
    const ContactParams& cp = params_.contact;
    const Real mu = drive_.mu, dt = spring_dt, max_ov = params_.checks.max_overlap;
    max_overlap_excess_ = 0;
    const Index m = c.size();
    for (Index k = 0; k < m; ++k) {
        const Index a = c.i[k], b = c.j[k];
        const Real dx = p.x[a] - p.x[b], dy = p.y[a] - p.y[b];
        const Real rs = p.r[a] + p.r[b];
        const Real d2 = dx * dx + dy * dy;
        const ContactStatus before = c.status[k];
        if (d2 >= rs * rs) {
            if (before != ContactStatus::Open) {
                ++state_.transitions[transitionIndex(before, ContactStatus::Open)];
                ++state_.transitions_sample[transitionIndex(before, ContactStatus::Open)];
                c.status[k] = ContactStatus::Open;
                c.spring[k] = c.fn[k] = c.ft[k] = 0;
            }
            continue;
        }
        const Real d = std::sqrt(d2);
        PairKinematics kin{dx / d, dy / d, d, rs - d, p.vx[a] - p.vx[b], p.vy[a] - p.vy[b],
                           p.omega[a], p.omega[b], p.r[a], p.r[b]};
        const Real excess = kin.delta - max_ov * std::min(p.r[a], p.r[b]);
        if (excess > max_overlap_excess_) {
            max_overlap_excess_ = excess;
            worst_pair_ = k;
        }
        const PairForce f = computePairForce(cp, mu, kin, c.spring[k], dt);
        if (f.status != before) {
            const int t = transitionIndex(before, f.status);
            ++state_.transitions[t];
            ++state_.transitions_sample[t];
        }
        c.status[k] = f.status;
        c.spring[k] = f.spring;
        c.fn[k] = f.fn;
        c.ft[k] = f.ft;
        // force on a: fn n + ft t, t = (-ny, nx); on b the opposite.
        const Real fx = f.fn * kin.nx - f.ft * kin.ny;
        const Real fy = f.fn * kin.ny + f.ft * kin.nx;
        p.fx[a] += fx;
        p.fy[a] += fy;
        p.fx[b] -= fx;
        p.fy[b] -= fy;
        const Real la = leverArm(p.r[a], p.r[b], d);
        p.torque[a] -= la * f.ft;
        p.torque[b] -= (d - la) * f.ft;
    }
}

void Simulation::computeWallForces() {
    auto& w = state_.walls;
    if (!w.present) return;
    auto& p = state_.particles;
    const ContactParams& cp = params_.contact;
    // Force of one wall on a disk from the overlap and its rate of growth (0 without overlap).
    auto press = [&cp](Real delta, Real rate) { return delta > 0 ? wallNormalForce(cp, delta, rate) : Real(0); };
    Real fl = 0, fr = 0, fb = 0, ft = 0;
    const Index n = p.size();
    for (Index k = 0; k < n; ++k) {
        const Real r = p.r[k];
        const Real left = press(r - (p.x[k] - w.x_left), -p.vx[k]);
        const Real right = press(r - (w.x_right - p.x[k]), p.vx[k] - w.v_right);
        const Real bottom = press(r - (p.y[k] - w.y_bottom), -p.vy[k]);
        const Real top = press(r - (w.y_top - p.y[k]), p.vy[k] - w.v_top);
        p.fx[k] += left - right;
        p.fy[k] += bottom - top;
        fl += left;
        fr += right;
        fb += bottom;
        ft += top;
    }
    w.f_left = fl;
    w.f_right = fr;
    w.f_bottom = fb;
    w.f_top = ft;
}

void Simulation::applyDamping() {
    auto& p = state_.particles;
    const Index n = p.size();
    if (drive_.global_damping > 0) {
        Real mx = 0, my = 0, mt = 0;
        for (Index k = 0; k < n; ++k) {
            mx += p.mass[k] * p.vx[k];
            my += p.mass[k] * p.vy[k];
            mt += p.mass[k];
        }
        const Real cx = drive_.global_damping * mx / mt, cy = drive_.global_damping * my / mt;
        for (Index k = 0; k < n; ++k) {
            p.fx[k] -= cx * p.mass[k];
            p.fy[k] -= cy * p.mass[k];
        }
    }
    if (drive_.particle_damping > 0) {
        const Real c = drive_.particle_damping;
        for (Index k = 0; k < n; ++k) {
            p.fx[k] -= c * p.mass[k] * p.vx[k];
            p.fy[k] -= c * p.mass[k] * p.vy[k];
            p.torque[k] -= c * p.inertia[k] * p.omega[k];
        }
    }
}

// integrate: second half kick. Reads f; writes v.
void Simulation::integrate() {
    auto& p = state_.particles;
    const Real h = Real(0.5) * dt_;
    const Index n = p.size();
    for (Index k = 0; k < n; ++k) {
        const Real im = 1 / p.mass[k];
        p.vx[k] += h * p.fx[k] * im;
        p.vy[k] += h * p.fy[k] * im;
        p.omega[k] += h * p.torque[k] / p.inertia[k];
    }
    auto& w = state_.walls;
    if (w.present) {
        const Real im = 1 / params_.walls.mass;
        w.v_right += h * (w.f_right - w.f_applied_x) * im;
        w.v_top += h * (w.f_top - w.f_applied_y) * im;
    }
}

// protocol: time, phases, strain, failure and stop conditions.
void Simulation::advanceProtocol() {
    state_.time += dt_;
    ++state_.step;
    auto& pr = state_.protocol;
    const Real t = state_.time;
    if (params_.type == SceneType::Free) {
        pr.phase = Phase::Free;
        if (t >= params_.duration - Real(0.5) * dt_) pr.done = true;
        return;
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
    if (tl < l.ramp_time) return f0 + l.alpha * tl * tl / (2 * l.ramp_time);
    return f0 + l.alpha * (tl - Real(0.5) * l.ramp_time);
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
    for (Index k = 0; k < c.size(); ++k) {
        const Index a = c.i[k], b = c.j[k];
        const Real d = std::hypot(p.x[a] - p.x[b], p.y[a] - p.y[b]);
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
    const Real e = kineticEnergy() + wallKineticEnergy() + elasticEnergy();
    const Real allowed = state_.energy0 + state_.work;
    const Real scale = std::abs(state_.energy0) + std::abs(state_.work);
    if (e > allowed + params_.checks.energy_tolerance * scale) {
        std::ostringstream m;
        m << "mechanical energy " << e << " exceeds the initial energy plus the work of the walls ("
          << allowed << ") by more than checks.energy_tolerance = " << params_.checks.energy_tolerance
          << ": the integration is creating energy";
        fail(m.str());
    }
}

void Simulation::fail(const std::string& what) const {
    std::ostringstream m;
    m << "numerical failure at step " << state_.step << " (t = " << state_.time << "): " << what
      << ". Likely cause: the time step dt = " << dt_ << " is too large for kn = " << params_.contact.kn
      << " and the lightest pair (contact time t_c = " << t_c_ << ", dt = t_c/" << t_c_ / dt_
      << "); use integrator.steps_per_contact >= 20 or a smaller integrator.dt";
    throw NumericalError(m.str());
}

} // namespace gs
