// The Verlet list against brute force, and contact history across rebuilds and reorderings.
#include "helpers.h"
#include "neighbor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <numeric>

namespace gs {
namespace {

TEST(Neighbor, ListEqualsBruteForceOnRandomConfigurations) {
    for (unsigned long long seed : {1ULL, 2ULL, 3ULL}) {
        Random rng(seed);
        Particles p;
        p.resize(800);
        for (Index k = 0; k < p.size(); ++k) {
            p.x[k] = rng.uniform(-0.3, 0.5); // overlaps allowed: this is geometry only
            p.y[k] = rng.uniform(0.1, 0.4);
            p.r[k] = rng.uniform(0.002, 0.01);
        }
        PairList pairs;
        for (bool reorder : {false, true}) {
            rebuildPairs(p, pairs, 0.003, reorder);
            EXPECT_EQ(listedPairs(p, pairs), bruteForcePairs(p, 0.003)) << "seed " << seed;
            for (Index k = 0; k < pairs.size(); ++k) EXPECT_LT(pairs.i[k], pairs.j[k]);
        }
    }
}

// Every touching pair must be in the list at every step, however the disks move.
TEST(Neighbor, TouchingPairsAreAlwaysListedWhileAGasEvolves) {
    SceneParams p = test::gasScene(300, 0.5, 0.01, 1.0, 5);
    p.duration = 0.2;
    Simulation sim(p, makeInitialState(p));
    const std::int64_t rebuilds0 = sim.state().pairs.rebuilds;
    int steps = 0, compared = 0;
    std::int64_t rebuilds = sim.state().pairs.rebuilds;
    while (!sim.done()) {
        sim.step();
        ++steps;
        if (sim.state().pairs.rebuilds != rebuilds) { // an automatic rebuild (with reordering) just happened
            rebuilds = sim.state().pairs.rebuilds;
            EXPECT_EQ(listedPairs(sim.state().particles, sim.state().pairs),
                      bruteForcePairs(sim.state().particles, sim.skin()));
            ++compared;
        }
        const auto listed = listedPairs(sim.state().particles, sim.state().pairs);
        for (const auto& pr : bruteForcePairs(sim.state().particles, 0.0))
            ASSERT_TRUE(std::binary_search(listed.begin(), listed.end(), pr)) << "step " << steps;
    }
    EXPECT_GT(sim.state().pairs.rebuilds - rebuilds0, 5) << "the test should cross several rebuilds";
    EXPECT_EQ(compared, sim.state().pairs.rebuilds - rebuilds0);
    // Right after a forced rebuild the list is exactly the brute-force one.
    sim.rebuildNeighbors(true);
    EXPECT_EQ(listedPairs(sim.state().particles, sim.state().pairs), bruteForcePairs(sim.state().particles, sim.skin()));
}

std::map<std::pair<Id, Id>, std::pair<Real, ContactStatus>> history(const State& s) {
    std::map<std::pair<Id, Id>, std::pair<Real, ContactStatus>> h;
    const auto& c = s.pairs;
    for (Index k = 0; k < c.size(); ++k) {
        if (c.status[k] == ContactStatus::Open) continue;
        Id a = s.particles.id[c.i[k]], b = s.particles.id[c.j[k]];
        h[{std::min(a, b), std::max(a, b)}] = {c.spring[k], c.status[k]};
    }
    return h;
}

TEST(Neighbor, ContactHistorySurvivesRebuildsAndReorderings) {
    // A converging gas forms a cluster full of loaded tangential springs.
    SceneParams p = test::gasScene(400, 0.4, 0.01, 0.1, 9);
    for (std::size_t k = 0; k < p.particles.x.size(); ++k) {
        p.particles.vx[k] -= 2.0 * (p.particles.x[k] - 0.2);
        p.particles.vy[k] -= 2.0 * (p.particles.y[k] - 0.2);
    }
    p.duration = 1.0;
    Simulation a(p, makeInitialState(p));
    while (a.state().time < 0.15) a.step();
    const auto before = history(a.state());
    ASSERT_GT(before.size(), 20u);
    bool some_spring = false;
    for (const auto& [key, v] : before) some_spring |= v.first != 0;
    ASSERT_TRUE(some_spring);

    Simulation b = a; // same state
    // A random permutation of the storage, then a rebuild with and without the cell sort.
    std::vector<Index> perm(b.state().particles.size());
    std::iota(perm.begin(), perm.end(), 0);
    Random rng(3);
    for (std::size_t k = perm.size() - 1; k > 0; --k) std::swap(perm[k], perm[static_cast<std::size_t>(rng.uniform() * (k + 1))]);
    b.permuteParticles(perm);
    EXPECT_EQ(history(b.state()), before);
    b.rebuildNeighbors(false);
    EXPECT_EQ(history(b.state()), before);
    b.rebuildNeighbors(true);
    EXPECT_EQ(history(b.state()), before);

    // Both go on; the sums run in another order, so compare to round-off.
    for (int k = 0; k < 500; ++k) {
        a.step();
        b.step();
    }
    const auto& pa = a.state().particles;
    const auto& pb = b.state().particles;
    std::vector<Index> slot_b(pb.size());
    for (Index k = 0; k < pb.size(); ++k) slot_b[pb.id[k]] = k;
    for (Index k = 0; k < pa.size(); ++k) {
        const Index j = slot_b[pa.id[k]];
        EXPECT_NEAR(pa.x[k], pb.x[j], 1e-10);
        EXPECT_NEAR(pa.vx[k], pb.vx[j], 1e-8);
        EXPECT_NEAR(pa.omega[k], pb.omega[j], 1e-6);
    }
}

} // namespace
} // namespace gs
