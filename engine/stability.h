// The time step of a scene and the stability limits it respects (docs/stability.md).
//
// Velocity Verlet with this contact law applies the dashpots to the half-step velocity
// v(t + dt/2), so one damped mode x'' = -w^2 x - c x' advances as
//   u' = (1 - c dt) u - w^2 dt x,   x' = x + dt u'      (u = v(t - dt/2))
// whose matrix has determinant 1 - c dt and trace 2 - w^2 dt^2 - c dt. Both eigenvalues
// lie in the unit circle exactly when c dt < 2 and w^2 dt^2 + 2 c dt < 4, that is
//   dt < h(w, c) = (sqrt(c^2 + 4 w^2) - c) / w^2 = 2 / (w (zeta + sqrt(1 + zeta^2))),
// zeta = c / (2 w): h = 2/w undamped, h -> 2/c (gamma dt / m_eff < 2) strongly overdamped.
//
// Each limit of a scene is one such mode, taken for its stiffest instance: the normal and the
// tangential contact of the lightest pair, a movable wall pressed by every disk that fits
// along it, the preparation's damping. The time step is
//   dt = min(t_c, K h_1, K h_2, ...) / steps_per_contact,   K = 12.5,
// t_c the paper's contact time of the lightest pair: at the default 50 steps per contact
// every mode runs at most at a quarter of its own limit, and a limit other than the contact
// time sets dt only where it is more than K / (pi / 2) ~ 8 times as stiff as the contact.
// The paper's scenes keep dt = t_c / 50 (their stiffest other mode, the tangential contact
// of the smallest pair, sits at 0.16 of its limit for N = 16384 and 0.08 for N = 1024).
#pragma once

#include "params.h"

#include <string>
#include <vector>

namespace gs {

// Largest stable step of velocity Verlet for the mode x'' = -omega2 x - c x' (see above);
// infinite for a mode with neither stiffness nor damping.
Real verletStableStep(Real omega2, Real c);
// Largest step at which that mode does not alternate in sign (both eigenvalues >= 0):
// min(1/c, (sqrt(c^2 + 8 w^2) - c) / (2 w^2)).
Real verletMonotoneStep(Real omega2, Real c);

struct StabilityLimit {
    std::string name;    // "contact", "tangential", "wall", "damping"
    std::string what;    // the mode, in words, with its values
    std::string setting; // the setting most likely to blame when this mode goes unstable
    Real omega2 = 0;     // squared frequency [1/time^2]
    Real c = 0;          // damping rate gamma / m_eff [1/time]
    Real h = 0;          // largest stable step of velocity Verlet [time]
    // The largest step the scene reader accepts: h, but for the tangential contact
    // kChatterMargin times the largest step at which its mode does not alternate in sign
    // from step to step (no eigenvalue of the step with a negative real part: c dt < 1 and
    // w^2 dt^2 + c dt < 2). Past it the tangential dashpot's force flips every step and the
    // Coulomb cap turns the flips into sliding: a packing survives, but up to 90 % of its
    // contacts slide. Packings start to chatter at 0.87 of that step (measured,
    // docs/stability.md), hence the margin.
    Real h_accept = 0;
};

struct TimeStepChoice {
    Real dt = 0;
    Real t_c = 0;          // contact time of the lightest pair (the paper's)
    bool given = false;    // integrator.dt was given
    std::string set_by;    // "integrator.dt", "contact time" or a limit's name
    std::vector<StabilityLimit> limits;
    // The limit closest to instability at dt (largest dt / h), and that ratio.
    int closest = -1;
    Real closest_ratio = 0;
};

// Margin of the limits against steps_per_contact (see above).
constexpr Real kLimitScale = 12.5;
// Share of the tangential mode's non-alternating step that the scene reader accepts.
constexpr Real kChatterMargin = 0.75;

TimeStepChoice chooseTimeStep(const Model& p);

// The limit whose accepted step dt crosses farthest (dt >= h_accept), or -1: the scene
// reader refuses such a time step with exit 2.
int violatedLimit(const TimeStepChoice& c);

// Advice for a numerical failure: the limit closest to instability and what to change.
std::string likelyCause(const TimeStepChoice& c, const Model& p);

} // namespace gs
