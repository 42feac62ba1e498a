// Binary collisions through the whole engine against exact solutions.
#include "helpers.h"

#include <gtest/gtest.h>

#include <cmath>

namespace gs {
namespace {

struct Measured {
    Real e, duration, dt;
};

Measured headOn(Real gamma, Precision precision = Precision::Double, Real steps_per_contact = 2000) {
    const Real r = 0.01, v = 0.1;
    Model p = test::freeScene({{-r - 1e-4, 0, r, v, 0}, {r + 1e-4, 0, r, -v, 0}}, 0.01);
    p.contact.gamma_n = p.contact.gamma_t = gamma;
    p.contact.mu = 0.25;
    p.integrator.steps_per_contact = steps_per_contact;
    p.integrator.precision = precision;
    Simulation sim(p, makeInitialState(p));
    int force_steps = 0;
    while (!sim.done()) {
        sim.step();
        const auto& c = sim.state().pairs;
        for (Index k = 0; k < c.size(); ++k)
            if (c.fn[k] > 0) ++force_steps;
    }
    const auto& q = sim.state().particles;
    const Index a = q.id[0] == 0 ? 0 : 1, b = 1 - a;
    return {(q.vx[b] - q.vx[a]) / (2 * v), force_steps * sim.dt(), sim.dt()};
}

class HeadOn : public ::testing::TestWithParam<Real> {};

TEST_P(HeadOn, RestitutionAndDurationMatchTheExactSolution) {
    const Real gamma = GetParam();
    const Real m = kPi * 0.01 * 0.01;
    const auto [e_exact, t_exact] = test::exactCollision(1600, gamma, m / 2);
    const Measured got = headOn(gamma);
    EXPECT_NEAR(got.e, e_exact, 2e-3 * e_exact) << "gamma " << gamma;
    EXPECT_NEAR(got.duration, t_exact, 2 * got.dt) << "gamma " << gamma;
    if (gamma == 0) {
        EXPECT_NEAR(got.e, 1.0, 1e-4);
        EXPECT_NEAR(got.duration, kPi / std::sqrt(1600 / (m / 2)), 2 * got.dt);
    }
}

INSTANTIATE_TEST_SUITE_P(Damping, HeadOn, ::testing::Values(0.0, 0.02, 0.05, 0.19, 0.4));

// Single precision: the restitution of the paper's pair at the run's time step (t_c/50) and
// at a fine one moves by far less than the time step itself moves it.
TEST(HeadOnFloat, RestitutionInFloatAgreesWithDoubleToFloatPrecision) {
    const Real m = kPi * 0.01 * 0.01;
    const Real e_exact = test::exactCollision(1600, 0.19, m / 2).first;
    for (Real spc : {50.0, 2000.0}) {
        const Measured d = headOn(0.19, Precision::Double, spc), f = headOn(0.19, Precision::Float, spc);
        std::printf("steps_per_contact %g: e exact %.7f, double %.7f (error %.2e), float %.7f (error %.2e)\n", spc,
                    e_exact, d.e, d.e - e_exact, f.e, f.e - e_exact);
        EXPECT_NEAR(f.e, d.e, 1e-5) << spc;
        EXPECT_EQ(f.duration, d.duration) << spc;
    }
}

TEST(Collision, ObliqueGrossSlidingGivesMuImpulseRatioAndSpin) {
    const Real r = 0.01, vn = 0.05, vt = 0.15, mu = 0.25; // vt > 3 mu (1 + e) vn <= 0.075
    Model p = test::freeScene({{-r - 1e-6, 0, r, vn, vt}, {r + 1e-6, 0, r, 0, 0}}, 0.004);
    p.contact.mu = mu;
    p.integrator.steps_per_contact = 2000;
    Simulation sim(p, makeInitialState(p));
    bool always_sliding = true;
    while (!sim.done()) {
        sim.step();
        const auto& c = sim.state().pairs;
        for (Index k = 0; k < c.size(); ++k)
            if (c.status[k] == ContactStatus::Closed) always_sliding = false;
    }
    EXPECT_TRUE(always_sliding);
    const auto& q = sim.state().particles;
    const Index a = q.id[0] == 0 ? 0 : 1, b = 1 - a;
    const Real m = q.mass[b];
    const Real jn = m * q.vx[b], jt = m * q.vy[b]; // impulse on the disk at rest
    EXPECT_NEAR(jt / jn, mu, 0.02 * mu);
    const Real e = (q.vx[b] - q.vx[a]) / vn;
    EXPECT_GT(e, 0.5);
    for (Index k : {a, b}) EXPECT_NEAR(std::abs(q.omega[k]) * r, mu * (1 + e) * vn, 0.02 * mu * (1 + e) * vn);
    // Spins have the same sense (both surfaces are dragged the same way).
    EXPECT_GT(q.omega[a] * q.omega[b], 0);
}

} // namespace
} // namespace gs
