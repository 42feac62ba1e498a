// Determinism and bit-identical resume.
#include "runfile/checkpoint.h"
#include "runfile/h5.h"
#include "helpers.h"
#include "engine/runner.h"

#include <gtest/gtest.h>


namespace gs {
namespace {

using test::expectSameState;

TEST(Determinism, SameSceneAndSeedGiveIdenticalBits) {
    const Model p = test::tinyBiaxial();
    Simulation a(p, makeInitialState(p)), b(p, makeInitialState(p));
    for (int k = 0; k < 20000; ++k) {
        a.step();
        b.step();
    }
    expectSameState(a.state(), b.state());
    Model q = p;
    q.seed = 6;
    Simulation c(q, makeInitialState(q));
    for (int k = 0; k < 10; ++k) c.step();
    EXPECT_NE(c.state().particles.x, a.state().particles.x);
}

TEST(Resume, HalfThenCheckpointThenHalfIsBitIdentical) {
    h5::silenceErrors();
    const Model p = test::tinyBiaxial();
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
    expectSameState(straight.state(), second.state());
    EXPECT_GT(straight.state().pairs.rebuilds, 2);
}

} // namespace
} // namespace gs
