#include "stability.h"

#include "contact_law.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace gs {

namespace {

constexpr Real kInf = std::numeric_limits<Real>::infinity();

// Free scenes list their disks; biaxial and periodic scenes give the packing's radii.
Real smallestRadius(const Model& p) {
    if (p.type == SceneType::Free) {
        Real r = kInf;
        for (Real v : p.particles.r) r = std::min(r, v);
        return r;
    }
    return p.packing.r_min;
}

Real sceneDensity(const Model& p) {
    return p.type == SceneType::Free ? p.particles.density : p.packing.density;
}

std::string num(Real v) {
    std::ostringstream o;
    o.precision(4);
    o << v;
    return o.str();
}

StabilityLimit mode(std::string name, std::string what, std::string setting, Real omega2, Real c) {
    const Real h = verletStableStep(omega2, c);
    StabilityLimit l{name, std::move(what), std::move(setting), omega2, c, h,
                     name == "tangential" ? kChatterMargin * verletMonotoneStep(omega2, c) : h};
    const Real w = std::sqrt(omega2);
    if (w > 0 && std::isfinite(w)) l.what += ", zeta = " + num(c / (2 * w));
    return l;
}

} // namespace

Real verletStableStep(Real omega2, Real c) {
    if (!(omega2 > 0)) return c > 0 ? 2 / c : kInf;
    // (sqrt(c^2 + 4 w^2) - c) / w^2 without the cancellation of a strongly damped mode.
    return 4 / (std::sqrt(c * c + 4 * omega2) + c);
}

Real verletMonotoneStep(Real omega2, Real c) {
    const Real by_det = c > 0 ? 1 / c : kInf;
    if (!(omega2 > 0)) return by_det;
    // (sqrt(c^2 + 8 w^2) - c) / (2 w^2), written without the cancellation.
    return std::min(by_det, 4 / (std::sqrt(c * c + 8 * omega2) + c));
}

TimeStepChoice chooseTimeStep(const Model& p) {
    TimeStepChoice out;
    const ContactParams& cp = p.contact;
    const Real r = smallestRadius(p);
    const Real m = sceneDensity(p) * kPi * r * r;
    const bool biaxial = p.type == SceneType::Biaxial;
    // The contact time of the paper: the lightest pair, two of the smallest disks or one on
    // a movable wall.
    Real m_eff = m / 2;
    if (biaxial) m_eff = std::min(m_eff, m * p.walls.mass / (m + p.walls.mass));
    out.t_c = contactTime(cp.kn, m_eff);
    if (std::isfinite(m_eff) && m_eff > 0) {
        out.limits.push_back(mode("contact", "normal contact of the lightest pair (m_eff = " + num(m_eff) +
                                                 ", kn = " + num(cp.kn) + ", gamma_n = " + num(cp.gamma_n) + ")",
                                  cp.gamma_n > 0 ? "contact.gamma_n" : "integrator.steps_per_contact",
                                  cp.kn / m_eff, cp.gamma_n / m_eff));
        // Tangential: translation and rotation of both disks (I = m r^2 / 2, lever arm r):
        // 1 / m_t = 2 (1/m + r^2 / I) = 6 / m for two of the smallest disks.
        if (cp.mu > 0) {
            const Real m_t = m / 6;
            out.limits.push_back(mode("tangential",
                                      "tangential contact of the lightest pair (m_t = " + num(m_t) + ", kt = " +
                                          num(cp.kt) + ", gamma_t = " + num(cp.gamma_t) + ")",
                                      cp.gamma_t > 0 ? "contact.gamma_t" : "contact.kt", cp.kt / m_t, cp.gamma_t / m_t));
        }
    }
    // A movable wall pressed by every disk that fits along it (the box only shrinks from
    // packing.box under the confining force): n springs and dashpots in parallel, against
    // the wall's mass and the layer of the smallest disks behind them.
    if (biaxial && std::isfinite(m) && m > 0) {
        const Real along = std::ceil(p.packing.box / (2 * r));
        const Real n = std::max<Real>(1, std::min<Real>(static_cast<Real>(p.packing.n), along));
        const Real inv = n / p.walls.mass + 1 / m;
        out.limits.push_back(mode("wall",
                                  "movable wall of mass " + num(p.walls.mass) + " pressed by " + num(n) +
                                      " disks (all that fit along it)",
                                  "walls.mass", cp.kn * inv, cp.gamma_n * inv));
        if (p.prepare.method == PrepareMethod::Dynamic) {
            const Real c = std::max(p.prepare.global_damping, p.prepare.particle_damping);
            if (c > 0)
                out.limits.push_back(mode("damping", "preparation damping (rate " + num(c) + ")",
                                          p.prepare.global_damping >= p.prepare.particle_damping
                                              ? "prepare.global_damping"
                                              : "prepare.particle_damping",
                                          0, c));
        }
    }
    Real tau = out.t_c;
    out.set_by = "contact time";
    for (const StabilityLimit& l : out.limits)
        if (kLimitScale * l.h < tau) {
            tau = kLimitScale * l.h;
            out.set_by = l.name;
        }
    if (p.integrator.dt > 0) {
        out.dt = p.integrator.dt;
        out.given = true;
        out.set_by = "integrator.dt";
    } else {
        out.dt = tau / p.integrator.steps_per_contact;
    }
    for (std::size_t k = 0; k < out.limits.size(); ++k) {
        const Real ratio = out.dt / out.limits[k].h;
        if (ratio > out.closest_ratio) {
            out.closest_ratio = ratio;
            out.closest = static_cast<int>(k);
        }
    }
    return out;
}

int violatedLimit(const TimeStepChoice& c) {
    int worst = -1;
    Real ratio = 0;
    for (std::size_t k = 0; k < c.limits.size(); ++k) {
        const Real r = c.dt / c.limits[k].h_accept;
        if (!(r < 1) && !(r <= ratio)) {
            ratio = r;
            worst = static_cast<int>(k);
        }
    }
    return worst;
}

std::string likelyCause(const TimeStepChoice& c, const Model& p) {
    std::ostringstream m;
    m.precision(4);
    m << "the time step dt = " << c.dt;
    if (c.given) m << " (integrator.dt)";
    else m << " (set by the " << c.set_by << ", steps_per_contact = " << p.integrator.steps_per_contact << ")";
    if (c.closest < 0) {
        m << " meets no stability limit of this scene";
        return m.str();
    }
    const StabilityLimit& l = c.limits[static_cast<std::size_t>(c.closest)];
    m << " is " << c.closest_ratio << " of the stability limit h = " << l.h << " of the " << l.what;
    if (c.closest_ratio >= 0.5) {
        m << "; lower integrator.dt";
        if (!c.given) m << " or raise integrator.steps_per_contact";
        if (l.setting != "integrator.steps_per_contact") m << ", or change " << l.setting;
    } else {
        m << ": well inside it, so the step itself is unlikely to blame";
    }
    return m.str();
}

} // namespace gs
