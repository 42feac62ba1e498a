// Free scenes: conservation laws.
#include "helpers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace gs {
namespace {

struct Totals {
    Real px = 0, py = 0, l = 0;
};

Totals totals(const Particles& p) {
    Totals t;
    for (Index k = 0; k < p.size(); ++k) {
        t.px += p.mass[k] * p.vx[k];
        t.py += p.mass[k] * p.vy[k];
        t.l += p.mass[k] * (p.x[k] * p.vy[k] - p.y[k] * p.vx[k]) + p.inertia[k] * p.omega[k];
    }
    return t;
}

TEST(Free, MomentumAndAngularMomentumAreConservedToRoundOff) {
    Model p = test::gasScene(300, 0.4, 0.01, 1.0, 11);
    p.duration = 0.3;
    Simulation sim(p, makeInitialState(p));
    const Totals t0 = totals(sim.state().particles);
    Real pscale = 0;
    for (Index k = 0; k < sim.state().particles.size(); ++k)
        pscale += sim.state().particles.mass[k] * std::hypot(sim.state().particles.vx[k], sim.state().particles.vy[k]);
    std::int64_t collisions = 0;
    while (!sim.done()) {
        sim.step();
        collisions = sim.state().transitions[kOC] + sim.state().transitions[kOS];
    }
    ASSERT_GT(collisions, 100);
    const Totals t1 = totals(sim.state().particles);
    EXPECT_NEAR(t1.px, t0.px, 1e-13 * pscale);
    EXPECT_NEAR(t1.py, t0.py, 1e-13 * pscale);
    EXPECT_NEAR(t1.l, t0.l, 1e-13 * pscale);
    // Dissipation is on: the kinetic energy must have dropped.
    EXPECT_LT(sim.kineticEnergy(), sim.state().energy0);
}

// gamma = 0, mu = 0: the energy error is bounded and shrinks as dt^2.
Real maxEnergyError(Real steps_per_contact) { return test::elasticGasEnergyError(steps_per_contact); }

TEST(Free, EnergyErrorIsBoundedAndShrinksWithDt) {
    const Real e25 = maxEnergyError(25), e50 = maxEnergyError(50), e100 = maxEnergyError(100);
    EXPECT_LT(e25, 0.05);
    EXPECT_GT(e25, 0.0);
    EXPECT_GT(e25 / e50, 2.5) << e25 << " " << e50;
    EXPECT_GT(e50 / e100, 2.5) << e50 << " " << e100;
}

TEST(Free, TooLargeTimeStepIsDetectedAndNamed) {
    Model p = test::gasScene(100, 0.25, 0.01, 1.0, 4);
    p.integrator.steps_per_contact = 1.2; // beyond Verlet's stability limit t_c/1.6
    p.duration = 1.0;
    Simulation sim(p, makeInitialState(p));
    try {
        while (!sim.done()) sim.step();
        FAIL() << "no numerical failure detected";
    } catch (const NumericalError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("numerical failure at step"), std::string::npos) << m;
        EXPECT_NE(m.find("time step"), std::string::npos) << m;
        EXPECT_NE(m.find("steps_per_contact"), std::string::npos) << m;
    }
}

std::string failureOf(Simulation& sim, int max_steps = 100000) {
    try {
        for (int k = 0; k < max_steps && !sim.done(); ++k) sim.step();
    } catch (const NumericalError& e) {
        return e.what();
    }
    return "";
}

TEST(Free, NonFiniteStateIsDetected) {
    Model p = test::gasScene(50, 0.25, 0.01, 0.5, 4);
    p.checks.interval = 10;
    Simulation sim(p, makeInitialState(p));
    sim.mutableState().particles.vx[7] = std::numeric_limits<Real>::quiet_NaN();
    const std::string m = failureOf(sim);
    EXPECT_NE(m.find("non-finite position or velocity of disk"), std::string::npos) << m;
}

TEST(Free, EnergyCreatedFromNothingIsDetected) {
    Model p = test::gasScene(50, 0.25, 0.01, 0.5, 4);
    p.checks.interval = 10;
    Simulation sim(p, makeInitialState(p));
    sim.mutableState().particles.omega[3] *= 100; // energy appears without any work done
    const std::string m = failureOf(sim);
    EXPECT_NE(m.find("mechanical energy"), std::string::npos) << m;
    EXPECT_NE(m.find("exceeds the initial energy plus the work"), std::string::npos) << m;
}

TEST(Free, DeepOverlapIsDetected) {
    // Head-on at a speed that drives the overlap past 20 % of the radius.
    Model p = test::freeScene({{-0.0101, 0, 0.01, 30, 0}, {0.0101, 0, 0.01, -30, 0}}, 0.01);
    p.integrator.steps_per_contact = 200;
    Simulation sim(p, makeInitialState(p));
    const std::string m = failureOf(sim);
    EXPECT_NE(m.find("overlap of disks 0 and 1"), std::string::npos) << m;
    EXPECT_NE(m.find("checks.max_overlap"), std::string::npos) << m;
}

TEST(Free, CrossingTheSkinInOneStepIsDetected) {
    Model p = test::freeScene({{0, 0, 0.01, 0, 0}, {0.5, 0, 0.01, 0, 0}}, 0.01);
    Simulation sim(p, makeInitialState(p));
    sim.mutableState().particles.vx[0] = 10 * sim.skin() / sim.dt();
    const std::string m = failureOf(sim);
    EXPECT_NE(m.find("more than the neighbour skin"), std::string::npos) << m;
}

} // namespace
} // namespace gs
