// Walls: a disk pressed by the force-controlled walls settles where kn delta = f0.
#include "helpers.h"
#include "engine/observables.h"

#include <gtest/gtest.h>

namespace gs {
namespace {

TEST(Walls, PressedDiskSettlesWhereSpringForceEqualsAppliedForce) {
    Model p;
    p.type = SceneType::Biaxial;
    p.packing.n = 1;
    p.packing.r_min = p.packing.r_max = 0.4;
    p.packing.v_init = 0;
    p.prepare.global_damping_time = 0;
    p.prepare.particle_damping_time = 20;
    p.prepare.particle_damping = 5;
    p.walls.f0 = 0.8;
    Simulation sim(p, makeInitialState(p));
    while (sim.state().protocol.phase != Phase::Loading) sim.step();
    const auto& w = sim.state().walls;
    const Real r = 0.4, delta = p.walls.f0 / p.contact.kn;
    EXPECT_NEAR(w.lx(), 2 * r - 2 * delta, 1e-12);
    EXPECT_NEAR(w.ly(), 2 * r - 2 * delta, 1e-12);
    for (Real f : {w.f_left, w.f_right, w.f_bottom, w.f_top}) EXPECT_NEAR(f, p.walls.f0, 1e-9);
    const Sample s = measure(sim);
    EXPECT_NEAR(s.stress, p.walls.f0 / w.lx() - p.walls.f0 / w.ly(), 1e-15);
    EXPECT_EQ(s.contacts, 0); // wall contacts are not disk-disk contacts
}

TEST(Walls, LoadForceIsContinuouslyDifferentiable) {
    Model p;
    p.type = SceneType::Biaxial;
    p.packing.n = 4;
    p.packing.r_min = p.packing.r_max = 0.1;
    p.load.alpha = 0.5;
    p.load.ramp_time = 2.0;
    Simulation sim(p, makeInitialState(p));
    const Real f0 = p.walls.f0, a = p.load.alpha, T = p.load.ramp_time, h = 1e-6;
    EXPECT_DOUBLE_EQ(sim.loadForce(0), f0);
    EXPECT_NEAR(sim.loadForce(T), f0 + a * T / 2, 1e-15);
    const Real left = (sim.loadForce(T) - sim.loadForce(T - h)) / h;
    const Real right = (sim.loadForce(T + h) - sim.loadForce(T)) / h;
    EXPECT_NEAR(left, a, 1e-5);
    EXPECT_NEAR(right, a, 1e-9);
    EXPECT_NEAR((sim.loadForce(h) - sim.loadForce(0)) / h, 0, 1e-5);
    EXPECT_NEAR(sim.loadForce(10), f0 + a * (10 - T / 2), 1e-14);
}

} // namespace
} // namespace gs
