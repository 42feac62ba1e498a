// The Verlet list against brute force, and contact history across rebuilds and reorderings.
#include "helpers.h"
#include "engine/neighbor.h"
#include "engine/parallel.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <numeric>
#include <stdexcept>
#include <string>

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
    Model p = test::gasScene(300, 0.5, 0.01, 1.0, 5);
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
                      bruteForcePairs(sim.state().particles, sim.listSkin()));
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
    EXPECT_EQ(listedPairs(sim.state().particles, sim.state().pairs), bruteForcePairs(sim.state().particles, sim.listSkin()));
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

// neighbor.adaptive: every list after the first is built for min(neighbor.skin, max(0.005 r_max,
// sqrt(8 u / r_max) r_max)), u the largest displacement since the last rebuild over the steps it
// took (Simulation::nextSkin), computed here from the disks' own positions; a slow gas gets a
// thin skin (also early, at the review 64 steps into a list), a fast one keeps more; and with
// adaptive = false every list is built for neighbor.skin.
TEST(Neighbor, AdaptiveSkinIsChosenFromTheMotionSinceTheLastRebuild) {
    Real thinnest[2] = {};
    for (int fast = 0; fast < 2; ++fast)
        for (bool adaptive : {true, false}) {
            Model p = test::gasScene(300, 0.5, 0.01, fast ? 1.0 : 1e-3, 5);
            p.neighbor.adaptive = adaptive;
            Simulation sim(p, makeInitialState(p));
            Real rmax = 0;
            for (Real r : sim.state().particles.r) rmax = std::max(rmax, r);
            const Real largest = p.neighbor.skin * rmax;
            EXPECT_EQ(sim.listSkin(), largest) << "the first list: nothing is known of the motion yet";
            Real thin = largest;
            int lists = 0;
            for (int k = 0; k < (fast ? 3000 : 20000); ++k) {
                const PairList before = sim.state().pairs;
                std::map<Id, std::pair<Real, Real>> ref; // each disk's position at the last rebuild
                for (Index a = 0; a < sim.state().particles.size(); ++a)
                    ref[sim.state().particles.id[a]] = {before.x_ref[a], before.y_ref[a]};
                sim.step();
                if (sim.state().pairs.rebuilds == before.rebuilds) continue;
                ++lists;
                const Particles& q = sim.state().particles;
                Real d2 = 0;
                for (Index a = 0; a < q.size(); ++a) {
                    const auto [x0, y0] = ref.at(q.id[a]);
                    d2 = std::max(d2, (q.x[a] - x0) * (q.x[a] - x0) + (q.y[a] - y0) * (q.y[a] - y0));
                }
                const Real u = std::sqrt(d2) / static_cast<Real>(sim.state().step - 1 - before.built_step) / rmax;
                const Real want = adaptive ? std::min(largest, std::max(0.005 * rmax, std::sqrt(8 * u) * rmax)) : largest;
                ASSERT_NEAR(sim.listSkin(), want, 1e-12 * largest) << "list " << lists << ", fast " << fast;
                EXPECT_EQ(sim.state().pairs.built_step, sim.state().step - 1);
                EXPECT_EQ(listedPairs(q, sim.state().pairs), bruteForcePairs(q, sim.listSkin()));
                thin = std::min(thin, sim.listSkin());
            }
            if (adaptive || fast) {
                EXPECT_GT(lists, 0) << "fast " << fast << ", adaptive " << adaptive;
            }
            if (adaptive) {
                thinnest[fast] = thin;
            } else {
                EXPECT_EQ(thin, largest);
            }
        }
    EXPECT_LT(thinnest[0], 0.5 * thinnest[1]) << "the slow gas's lists are the thinner";
    EXPECT_LT(thinnest[0], 0.2 * 0.3 * 0.01) << "a slow gas's list is far thinner than neighbor.skin";
}

// The same through a biaxial preparation and loading (walls, friction, the slow creep where
// the adaptive skin is thinnest): at every step every touching pair is in the list.
TEST(Neighbor, TouchingPairsAreAlwaysListedThroughABiaxialRunWithTheAdaptiveSkin) {
    Model p = test::tinyBiaxial();
    ASSERT_TRUE(p.neighbor.adaptive);
    Simulation sim(p, makeInitialState(p));
    Real thinnest = sim.listSkin();
    for (int k = 0; k < 40000 && !sim.done(); ++k) {
        sim.step();
        const auto listed = listedPairs(sim.state().particles, sim.state().pairs);
        for (const auto& pr : bruteForcePairs(sim.state().particles, 0.0))
            ASSERT_TRUE(std::binary_search(listed.begin(), listed.end(), pr)) << "step " << k;
        thinnest = std::min(thinnest, sim.listSkin());
    }
    EXPECT_EQ(sim.state().protocol.phase, Phase::Loading);
    EXPECT_LT(thinnest, 0.1 * sim.skin()) << "the loading's lists should be thin";
}

// The largest distance between the positions of a disk (matched by id) in two states.
Real largestParting(const State& a, const State& b) {
    std::map<Id, std::pair<Real, Real>> at;
    for (Index k = 0; k < a.particles.size(); ++k) at[a.particles.id[k]] = {a.particles.x[k], a.particles.y[k]};
    Real worst = 0;
    for (Index k = 0; k < b.particles.size(); ++k) {
        const auto [x, y] = at.at(b.particles.id[k]);
        worst = std::max(worst, std::hypot(b.particles.x[k] - x, b.particles.y[k] - y));
    }
    return worst;
}

// From one state, `steps` steps with the fixed skin and with the adaptive one; and, as the
// yardstick of round-off, the fixed skin from the same state with one disk moved by one ulp.
// Returns both partings in r_max and the adaptive list's skin at the end as a fraction of the
// fixed one; checks that the adaptive run did rebuild more often.
struct Parting {
    Real skins, yardstick, list_skin;
};
Parting partingOfTheSkins(const Model& fixed_params, const State& from, int steps) {
    Model q = fixed_params;
    q.neighbor.adaptive = true;
    State nudged = from;
    nudged.particles.x[0] = std::nextafter(nudged.particles.x[0], Real(1e9));
    Simulation fixed(fixed_params, from, /*forces_valid=*/true), adaptive(q, from, /*forces_valid=*/true),
        ulp(fixed_params, nudged, /*forces_valid=*/true);
    for (int k = 0; k < steps; ++k) {
        fixed.step();
        adaptive.step();
        ulp.step();
    }
    EXPECT_GT(adaptive.state().pairs.rebuilds, fixed.state().pairs.rebuilds);
    Real rmax = 0;
    for (Real r : from.particles.r) rmax = std::max(rmax, r);
    const Real skins = largestParting(fixed.state(), adaptive.state()) / rmax;
    const Real yardstick = largestParting(fixed.state(), ulp.state()) / rmax;
    std::printf("after %d steps the skins part by %.3g r_max, a one-ulp nudge by %.3g\n", steps, skins, yardstick);
    return {skins, yardstick, adaptive.listSkin() / adaptive.skin()};
}

// The skin changes only the round-off: from one loading state, the fixed and the adaptive
// skin give the same disks to within round-off's growth over a few thousand steps.
TEST(Neighbor, AdaptiveAndFixedSkinsAgreeToRoundOffFromOneLoadingState) {
    Model p = test::tinyBiaxial();
    p.neighbor.adaptive = false;
    Simulation prep(p, makeInitialState(p));
    while (prep.state().protocol.phase != Phase::Loading) prep.step();
    for (int k = 0; k < 2000; ++k) prep.step();
    const auto [skins, yardstick, list_skin] = partingOfTheSkins(p, prep.state(), 4000);
    EXPECT_LT(skins, 1e-9) << "the two runs part by more than round-off";
    EXPECT_GT(yardstick, 0);
    EXPECT_LT(list_skin, 0.5) << "the adaptive lists should be thinner";
}

// The same through the preparation, where the failure load of a run is decided (two runs of
// biaxial_small from one prepared packing, one with each skin, failed at f/f0 = 2.22401 and
// 2.21903, and 2.00806 and 2.00559 from another): from the initial gas, through the
// global damping and into the grain damping.
TEST(Neighbor, AdaptiveAndFixedSkinsAgreeToRoundOffThroughThePreparation) {
    Model p = test::tinyBiaxial();
    p.neighbor.adaptive = false;
    const Simulation start(p, makeInitialState(p)); // its list and forces at step 0
    Simulation probe = start;
    int global_damping_steps = 0;
    for (; probe.state().protocol.phase == Phase::GlobalDamping; ++global_damping_steps) probe.step();
    ASSERT_LT(global_damping_steps, 3500) << "4500 steps should reach into the grain damping";
    const auto [skins, yardstick, list_skin] = partingOfTheSkins(p, start.state(), 4500);
    // The colliding gas magnifies round-off fast (here the nudge grows eight orders in 4500
    // steps): the skins must part no more than such a nudge does.
    EXPECT_LT(skins, 10 * yardstick) << "the two runs part by more than round-off";
    EXPECT_LT(skins, 1e-6);
    EXPECT_GT(yardstick, 0);
    EXPECT_LT(list_skin, 1) << "the adaptive lists should be thinner";
}

// neighbor.skin and neighbor.adaptive changed mid-run (resume --set, the console's set): a
// thinner skin labels the list of now at once (it holds every pair within its old skin), a
// thicker one or another rule applies from the next rebuild; the list stays whole throughout.
TEST(Neighbor, ASkinChangedMidRunAppliesFromTheNextRebuildAndTheListStaysWhole) {
    Model p = test::tinyBiaxial();
    ASSERT_TRUE(p.neighbor.adaptive);
    Simulation sim(p, makeInitialState(p));
    while (sim.state().protocol.phase != Phase::Loading) sim.step();
    for (int k = 0; k < 1000; ++k) sim.step();
    const Real rmax = sim.skin() / p.neighbor.skin;
    auto stepToTheNextRebuild = [&sim] {
        const std::int64_t rebuilds = sim.state().pairs.rebuilds;
        for (int k = 0; k < 200000 && sim.state().pairs.rebuilds == rebuilds; ++k) {
            sim.step();
            const auto listed = listedPairs(sim.state().particles, sim.state().pairs);
            for (const auto& pr : bruteForcePairs(sim.state().particles, 0.0))
                ASSERT_TRUE(std::binary_search(listed.begin(), listed.end(), pr)) << "step " << sim.state().step;
        }
        ASSERT_GT(sim.state().pairs.rebuilds, rebuilds) << "no rebuild";
    };
    const Real adaptive_skin = sim.listSkin();
    ASSERT_LT(adaptive_skin, 0.1 * rmax) << "the loading's adaptive list should be thin";

    // Fixed, and thinner than neighbor.skin of before, yet thicker than the adaptive list of now.
    Model fixed = p;
    fixed.neighbor.adaptive = false;
    fixed.neighbor.skin = 0.1;
    sim.setParams(fixed);
    EXPECT_EQ(sim.skin(), 0.1 * rmax);
    EXPECT_EQ(sim.listSkin(), adaptive_skin) << "the thinner list keeps its skin";
    stepToTheNextRebuild();
    EXPECT_EQ(sim.listSkin(), 0.1 * rmax);

    // Thinner than the list of now: labelled so at once, and built so from then on.
    fixed.neighbor.skin = 0.05;
    sim.setParams(fixed);
    EXPECT_EQ(sim.listSkin(), 0.05 * rmax);
    stepToTheNextRebuild();
    EXPECT_EQ(sim.listSkin(), 0.05 * rmax);

    // Adaptive again, neighbor.skin 0.3: the next list's skin chosen by the rule again (from the
    // motion: its value is AdaptiveSkinIsChosenFromTheMotionSinceTheLastRebuild's matter).
    sim.setParams(p);
    EXPECT_EQ(sim.skin(), 0.3 * rmax);
    EXPECT_EQ(sim.listSkin(), 0.05 * rmax);
    stepToTheNextRebuild();
    EXPECT_NE(sim.listSkin(), 0.05 * rmax);
    EXPECT_LT(sim.listSkin(), 0.3 * rmax);
}

// A rebuild on a pool's threads (the search and the history split by slots and pairs) gives
// the list of one thread, entry for entry, history included; so does the renumbering.
TEST(Neighbor, ARebuildOnThreadsGivesTheListOfOneThread) {
    Model p = test::gasScene(400, 0.4, 0.01, 0.1, 9);
    for (std::size_t k = 0; k < p.particles.x.size(); ++k) { // converging: loaded springs
        p.particles.vx[k] -= 2.0 * (p.particles.x[k] - 0.2);
        p.particles.vy[k] -= 2.0 * (p.particles.y[k] - 0.2);
    }
    p.duration = 1.0;
    p.integrator.threads = 1;
    Simulation a(p, makeInitialState(p));
    while (a.state().time < 0.15) a.step();
    for (bool reorder : {true, false}) {
        State one = a.state();
        rebuildPairs(one.particles, one.pairs, 0.002, reorder, &one.box);
        ASSERT_GT(one.pairs.size(), 100);
        for (int threads : {2, 3}) {
            State many = a.state();
            rebuildPairs(many.particles, many.pairs, 0.002, reorder, &many.box, WorkerPool::shared(threads).get());
            EXPECT_EQ(many.particles.id, one.particles.id) << threads << " threads";
            EXPECT_EQ(many.pairs.i, one.pairs.i) << threads << " threads";
            EXPECT_EQ(many.pairs.j, one.pairs.j);
            EXPECT_EQ(many.pairs.spring, one.pairs.spring);
            EXPECT_EQ(many.pairs.status, one.pairs.status);
            EXPECT_EQ(many.pairs.fn, one.pairs.fn);
            EXPECT_EQ(many.pairs.ft, one.pairs.ft);
        }
        int loaded = 0;
        for (Index k = 0; k < one.pairs.size(); ++k) loaded += one.pairs.spring[k] != 0;
        EXPECT_GT(loaded, 10) << "the list should carry history";
    }
}

TEST(Neighbor, ContactHistorySurvivesRebuildsAndReorderings) {
    // A converging gas forms a cluster full of loaded tangential springs.
    Model p = test::gasScene(400, 0.4, 0.01, 0.1, 9);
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

// Valid forces come with their list's reference positions: a state that no Simulation made
// (none) is refused with a message saying what is missing, instead of being read past its end.
TEST(Neighbor, AStateSaidToHoldValidForcesMustCarryItsListsReferencePositions) {
    const Model p = test::tinyBiaxial();
    const State bare = makeInitialState(p);
    ASSERT_TRUE(bare.pairs.x_ref.empty());
    try {
        Simulation sim(p, bare, /*forces_valid=*/true);
        ADD_FAILURE() << "a state without reference positions was taken as holding valid forces";
    } catch (const std::invalid_argument& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("0 reference positions for " + std::to_string(bare.particles.size()) + " disks"),
                  std::string::npos)
            << what;
        EXPECT_NE(what.find("forces_valid = false"), std::string::npos) << what;
    }
    const Simulation made(p, bare);
    EXPECT_NO_THROW(Simulation(p, made.state(), /*forces_valid=*/true));
}

} // namespace
} // namespace gs
