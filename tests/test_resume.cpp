// Determinism and bit-identical resume.
#include "checkpoint.h"
#include "h5.h"
#include "helpers.h"
#include "runner.h"

#include <gtest/gtest.h>

#include <cstring>

namespace gs {
namespace {

template <class T>
bool sameBits(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

void expectIdentical(const State& a, const State& b) {
    EXPECT_TRUE(sameBits(a.particles.x, b.particles.x));
    EXPECT_TRUE(sameBits(a.particles.y, b.particles.y));
    EXPECT_TRUE(sameBits(a.particles.vx, b.particles.vx));
    EXPECT_TRUE(sameBits(a.particles.vy, b.particles.vy));
    EXPECT_TRUE(sameBits(a.particles.omega, b.particles.omega));
    EXPECT_TRUE(sameBits(a.particles.theta, b.particles.theta));
    EXPECT_TRUE(sameBits(a.pairs.spring, b.pairs.spring));
    EXPECT_EQ(a.pairs.status, b.pairs.status);
    EXPECT_EQ(a.walls.x_right, b.walls.x_right);
    EXPECT_EQ(a.walls.y_top, b.walls.y_top);
    EXPECT_EQ(a.walls.v_top, b.walls.v_top);
    EXPECT_EQ(a.time, b.time);
    EXPECT_EQ(a.step, b.step);
    EXPECT_EQ(a.transitions, b.transitions);
    EXPECT_EQ(a.work, b.work);
}

TEST(Determinism, SameSceneAndSeedGiveIdenticalBits) {
    const SceneParams p = test::tinyBiaxial();
    Simulation a(p, makeInitialState(p)), b(p, makeInitialState(p));
    for (int k = 0; k < 20000; ++k) {
        a.step();
        b.step();
    }
    expectIdentical(a.state(), b.state());
    SceneParams q = p;
    q.seed = 6;
    Simulation c(q, makeInitialState(q));
    for (int k = 0; k < 10; ++k) c.step();
    EXPECT_NE(c.state().particles.x, a.state().particles.x);
}

TEST(Resume, HalfThenCheckpointThenHalfIsBitIdentical) {
    h5::silenceErrors();
    const SceneParams p = test::tinyBiaxial();
    const int n = 30000; // crosses both preparation stages into loading
    Simulation straight(p, makeInitialState(p));
    for (int k = 0; k < n; ++k) straight.step();
    ASSERT_EQ(straight.state().protocol.phase, Phase::Loading);

    const std::string path = test::scratchDir("resume") + "/r.h5";
    {
        Simulation first(p, makeInitialState(p));
        for (int k = 0; k < n / 2; ++k) first.step();
        h5::Handle f = h5::createFile(path);
        writeCheckpoint(f, first.state());
    }
    h5::Handle f = h5::openFile(path, false);
    Simulation second(p, readCheckpoint(f), /*forces_valid=*/true);
    for (int k = 0; k < n / 2; ++k) second.step();
    expectIdentical(straight.state(), second.state());
    EXPECT_GT(straight.state().pairs.rebuilds, 2);
}

} // namespace
} // namespace gs
