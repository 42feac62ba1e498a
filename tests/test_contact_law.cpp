// The contact law of one pair with prescribed kinematics: objectivity and Coulomb.
#include "engine/contact_law.h"

#include <gtest/gtest.h>

#include <cmath>

namespace gs {
namespace {

ContactParams params(Real gamma) {
    ContactParams c;
    c.gamma_n = c.gamma_t = gamma;
    return c;
}

TEST(ContactLaw, RigidRotationLeavesTangentialForceUnchanged) {
    const ContactParams c = params(0.19);
    const Real r = 0.01, delta = 2e-5, d = 2 * r - delta, omega = 3.0, dt = 1e-5;
    Real spring = 2e-6; // kt * spring = 0.0032 < mu * Fn = 0.008
    Real phi = 0.3;
    PairForce first{};
    for (int step = 0; step < 2000; ++step) {
        const Real nx = std::cos(phi), ny = std::sin(phi);
        // x_i - x_j = d n; v_i - v_j = omega z x (d n); both spin at omega.
        PairKinematics k{nx, ny, d, delta, -omega * d * ny, omega * d * nx, omega, omega, r, r};
        const PairForce f = computePairForce(c, 0.25, k, spring, dt);
        if (step == 0) first = f;
        EXPECT_EQ(f.status, ContactStatus::Closed);
        EXPECT_NEAR(f.ft, first.ft, 1e-12 * std::abs(first.ft)) << "step " << step;
        EXPECT_NEAR(f.fn, first.fn, 1e-12 * first.fn);
        spring = f.spring;
        phi += omega * dt;
    }
    EXPECT_NEAR(first.ft, -c.kt * 2e-6, 1e-15);
}

TEST(ContactLaw, WithoutOverlapFactorRotationWouldChargeTheSpring) {
    // Guard for the test above: the same motion with the plain lever r_i + r_j
    // misses the factor (r_i + r_j)/d and gives a non-zero rate.
    const Real r = 0.01, delta = 2e-5, d = 2 * r - delta, omega = 3.0;
    const Real rate_plain = -2 * r * omega + omega * d;
    EXPECT_GT(std::abs(rate_plain), 0.5 * omega * delta);
}

TEST(ContactLaw, CoulombSwitchesExactlyAtMuFnAndBackOnReversal) {
    const ContactParams c = params(0.0);
    const Real mu = 0.25, r = 0.01, delta = 1e-5, d = 2 * r - delta, u = 0.01, dt = 1e-5;
    const Real fn = c.kn * delta;
    const Real rate = (2 * r / d) * u;
    // First step at which kt * k * rate * dt exceeds mu fn.
    const int k_slip = static_cast<int>(std::floor(mu * fn / (c.kt * rate * dt))) + 1;
    Real spring = 0;
    int first_slip = -1;
    for (int k = 1; k <= k_slip + 20; ++k) {
        PairKinematics kin{1, 0, d, delta, 0, u, 0, 0, r, r};
        const PairForce f = computePairForce(c, mu, kin, spring, dt);
        EXPECT_DOUBLE_EQ(f.fn, fn);
        if (f.status == ContactStatus::Sliding) {
            if (first_slip < 0) first_slip = k;
            EXPECT_EQ(std::abs(f.ft), mu * fn);
        } else {
            EXPECT_LT(std::abs(f.ft), mu * fn);
            EXPECT_NEAR(f.ft, -c.kt * k * rate * dt, 1e-12);
        }
        spring = f.spring;
    }
    EXPECT_EQ(first_slip, k_slip);
    // Reverse the tangential motion: S -> C at the first reversed step.
    PairKinematics back{1, 0, d, delta, 0, -u, 0, 0, r, r};
    const PairForce f = computePairForce(c, mu, back, spring, dt);
    EXPECT_EQ(f.status, ContactStatus::Closed);
    EXPECT_NEAR(std::abs(f.ft), mu * fn - c.kt * rate * dt, 1e-12);
}

TEST(ContactLaw, SlidingSpringPlusDashpotGiveExactlyMuFn) {
    const ContactParams c = params(0.19);
    const Real mu = 0.25, r = 0.01, delta = 1e-5, d = 2 * r - delta;
    PairKinematics kin{0.6, 0.8, d, delta, 0.3, -0.2, 5.0, -2.0, r, 0.8 * r};
    const PairForce f = computePairForce(c, mu, kin, 0.0, 1e-5);
    ASSERT_EQ(f.status, ContactStatus::Sliding);
    const Real tx = -kin.ny, ty = kin.nx;
    const Real vn = kin.dvx * kin.nx + kin.dvy * kin.ny, vt = kin.dvx * tx + kin.dvy * ty;
    const Real rate = -kin.ri * kin.wi - kin.rj * kin.wj + (kin.ri + kin.rj) / d * vt;
    EXPECT_NEAR(f.fn, c.kn * delta - c.gamma_n * vn, 1e-15);
    EXPECT_NEAR(std::abs(f.ft), mu * f.fn, 1e-15);
    EXPECT_NEAR(-c.kt * f.spring - c.gamma_t * rate, f.ft, 1e-14);
}

TEST(ContactLaw, NormalForceIsRepulsiveOnly) {
    const ContactParams c = params(0.19);
    // Separating fast: the dashpot would pull; the force is clamped at 0.
    PairKinematics kin{1, 0, 0.02 - 1e-7, 1e-7, 1.0, 0, 0, 0, 0.01, 0.01};
    const PairForce f = computePairForce(c, 0.25, kin, 0.0, 1e-5);
    EXPECT_EQ(f.fn, 0.0);
    EXPECT_EQ(f.ft, 0.0);
    EXPECT_EQ(wallNormalForce(c, 1e-7, -1.0), 0.0);
    EXPECT_DOUBLE_EQ(wallNormalForce(c, 1e-5, 0.01), 1600 * 1e-5 + 0.19 * 0.01);
}

TEST(ContactLaw, FrictionlessContactHasNoTangentialForce) {
    const ContactParams c = params(0.19);
    PairKinematics kin{1, 0, 0.02 - 1e-5, 1e-5, 0, 0.5, 3, 3, 0.01, 0.01};
    const PairForce f = computePairForce(c, 0.0, kin, 0.0, 1e-5);
    EXPECT_EQ(f.ft, 0.0);
    EXPECT_EQ(f.spring, 0.0);
    EXPECT_EQ(f.status, ContactStatus::Closed);
}

} // namespace
} // namespace gs
