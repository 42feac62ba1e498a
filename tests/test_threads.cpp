// The threads: every thread count gives the serial result bit for bit (the chunks split by
// range, taken in turn, finished in the force pass), resume with threads, the default count,
// and the waiting threads' spin.
#include "helpers.h"

#include "engine/parallel.h"
#include "engine/setup.h"
#include "scene/scene_file.h"
#include "engine/simulation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace gs {
namespace {

using test::expectSameState;

// A short frictional run of a dense gas: the state after `steps` steps.
Simulation denseRun(int threads, int n = 3000, int steps = 200) {
    SceneParams p = test::gasScene(n, std::sqrt(n * kPi * 1e-4 / 0.5), 0.01, 0.5, 21);
    p.integrator.threads = threads;
    p.contact.mu = 0.25;
    Simulation sim(p, makeInitialState(p));
    for (int k = 0; k < steps; ++k) sim.step();
    return sim;
}

TEST(Threads, EveryThreadCountGivesTheSerialResultBitForBit) {
    const Simulation one = denseRun(1), one_again = denseRun(1), two = denseRun(2), two_again = denseRun(2),
                     three = denseRun(3), three_again = denseRun(3);
    expectSameState(three.state(), three_again.state());
    EXPECT_EQ(two.threads(), 2);
    EXPECT_EQ(three.threads(), 3);
    expectSameState(one.state(), one_again.state());
    expectSameState(two.state(), two_again.state());
    // Every count adds each disk's pairs in the serial loop's order: the same state bit for bit.
    expectSameState(one.state(), two.state());
    expectSameState(one.state(), three.state());
    EXPECT_GT(one.state().pairs.rebuilds, 1) << "the run should rebuild its list on the way";
}

// Below 65536 disks, with more than one thread, the threads take the force pass's chunks in
// turn (runs of four: each thread its own range's, then what the others left). On a walled
// frictional scene with sliding pairs, 2 and 3 threads (3 on a 2-core machine: the OS
// interleaves them, so which thread takes which run differs from run to run) give the serial
// state bit for bit, the wall forces included, and each count reproduces its own reset energy
// (summed by thread range).
TEST(Threads, ChunksTakenInTurnGiveTheSerialResultBitForBit) {
    auto run = [](int threads) {
        SceneParams p = loadScene(test::sourceDir() + "/scenes/biaxial_small.toml");
        p.prepare.global_damping_time = p.prepare.particle_damping_time = 0; // loading (friction) at once
        p.packing.box = 0.92; // fast disks in a tight box: the walls pressed, pairs sliding
        p.packing.v_init = 3;
        p.integrator.threads = threads;
        Simulation sim(p, makeInitialState(p));
        for (int k = 0; k < 1000; ++k) sim.step();
        return sim;
    };
    const Simulation one = run(1), two = run(2), two_again = run(2), three = run(3), three_again = run(3);
    ASSERT_EQ(three.threads(), 3);
    const auto& w = one.state().walls;
    ASSERT_GT(w.f_left + w.f_right + w.f_bottom + w.f_top, 0) << "disks should press on the walls";
    ASSERT_NE(one.state().reset_energy, 0) << "some pairs should have slid";
    for (const Simulation* s : {&two, &two_again, &three, &three_again}) {
        expectSameState(one.state(), s->state());
        const auto& v = s->state().walls;
        EXPECT_EQ(v.f_left, w.f_left);
        EXPECT_EQ(v.f_right, w.f_right);
        EXPECT_EQ(v.f_bottom, w.f_bottom);
        EXPECT_EQ(v.f_top, w.f_top);
        EXPECT_EQ(v.x_right, w.x_right);
        EXPECT_EQ(v.y_top, w.y_top);
    }
    EXPECT_EQ(two.state().reset_energy, two_again.state().reset_energy);
    EXPECT_EQ(three.state().reset_energy, three_again.state().reset_energy);
}

// From 65536 disks on, the force pass finishes each chunk as soon as its pairs are done and
// leaves to the second stage only the chunks that other threads' pairs read: still the
// serial result, bit for bit.
TEST(Threads, ChunksFinishedInTheForcePassGiveTheSerialResultBitForBit) {
    // A square lattice of 265 x 265 disks squeezed by 4 % with random velocities and spins.
    auto run = [](int threads) {
        Random lat(8);
        std::vector<test::Disk> disks;
        for (int iy = 0; iy < 265; ++iy)
            for (int ix = 0; ix < 265; ++ix)
                disks.push_back({ix * 0.0192, iy * 0.0192, 0.01 * lat.uniform(0.99, 1.0), lat.uniform(-0.05, 0.05),
                                 lat.uniform(-0.05, 0.05), lat.uniform(-5, 5)});
        SceneParams p = test::freeScene(disks);
        p.contact.mu = 0.25;
        p.integrator.threads = threads;
        p.checks.max_overlap = 1;
        Simulation sim(p, makeInitialState(p));
        for (int k = 0; k < 20; ++k) sim.step();
        return sim;
    };
    const Simulation one = run(1), two = run(2), three = run(3);
    ASSERT_GE(one.state().particles.size(), 65536);
    expectSameState(one.state(), two.state());
    expectSameState(one.state(), three.state());
}

TEST(Threads, ResumeFromACopiedStateContinuesBitIdenticallyWithTwoThreads) {
    Simulation whole = denseRun(2, 3000, 100);
    Simulation first = denseRun(2, 3000, 50);
    Simulation resumed(first.params(), first.state(), /*forces_valid=*/true);
    for (int k = 0; k < 50; ++k) resumed.step();
    expectSameState(whole.state(), resumed.state());
}

TEST(Threads, DefaultGivesEachThreadAtLeast2048DisksAndAnExplicitCountIsKept) {
    SceneParams p = test::gasScene(300, 0.5, 0.01, 0.1, 2);
    p.integrator.threads = 0;
    EXPECT_EQ(Simulation(p, makeInitialState(p)).threads(), 1);
    p.integrator.threads = 2;
    EXPECT_EQ(Simulation(p, makeInitialState(p)).threads(), 2);
    EXPECT_EQ(resolveThreads(5), 5);
}

// A waiting thread's spin: halved by every wait that outlasts it, down to its floor (a run
// sharing its cores with another stops burning them), doubled back by every wait that ends
// in it, up to its ceiling (a run alone hands over as fast as before).
TEST(Threads, ASpinBudgetHalvesOnEachLongWaitAndDoublesBackWithinItsBounds) {
    SpinBudget b;
    EXPECT_EQ(b.spins, SpinBudget::kMax);
    b.endedInSpin();
    EXPECT_EQ(b.spins, SpinBudget::kMax);
    b.endedBeyond();
    EXPECT_EQ(b.spins, SpinBudget::kMax / 2);
    for (int k = 0; k < 7; ++k) b.endedBeyond();
    EXPECT_EQ(b.spins, SpinBudget::kMin);
    b.endedBeyond();
    EXPECT_EQ(b.spins, SpinBudget::kMin);
    b.endedInSpin();
    EXPECT_EQ(b.spins, 2 * SpinBudget::kMin);
    for (int k = 0; k < 20; ++k) b.endedInSpin();
    EXPECT_EQ(b.spins, SpinBudget::kMax);
}

} // namespace
} // namespace gs
