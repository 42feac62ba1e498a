// Box counting and the t-test (paper Eq. 11), wall power and hot grains (engine/analysis.h).
#include "engine/analysis.h"
#include "helpers.h"

#include <gtest/gtest.h>

#include <cmath>

namespace gs {
namespace {

TEST(TTest, TilingRoundsTheNumberOfBoxesAndCoversTheRectangle) {
    const BoxCount b = countInBoxes({}, {}, 1.0, 2.0, 10.3, 1.5, 4.0);
    EXPECT_EQ(b.nx, 3); // round(2.575)
    EXPECT_EQ(b.ny, 1); // round(0.375) = 0 -> at least one
    EXPECT_DOUBLE_EQ(b.wx, 10.3 / 3);
    EXPECT_DOUBLE_EQ(b.wy, 1.5);
    EXPECT_EQ(b.counts.size(), 3u);
    const TTest t = tTest(b);
    EXPECT_EQ(t.boxes, 3);
    EXPECT_EQ(t.mean, 0);
    EXPECT_EQ(t.var, 0);
    const TTest one = tTest(countInBoxes({0.5}, {0.5}, 0, 0, 1, 1, 1));
    EXPECT_EQ(one.boxes, 1);
    EXPECT_TRUE(std::isnan(one.t) && std::isnan(one.mean) && std::isnan(one.var));
}

TEST(TTest, SmallCaseByHand) {
    // 2 x 2 boxes of side 1 on [0, 2]^2. Counts (row-major from the bottom):
    // (0,0): 0, (1,0): 1, (0,1): 2, (1,1): 5. Boundary points: x = 1 exactly belongs to the box
    // to its right, x = 2 and y = 2.5 (on / beyond the outer edge) clamp into the edge box,
    // x = -0.1 into the first one.
    const std::vector<double> x = {1.5, -0.1, 0.5, 1.0, 2.0, 1.2, 1.9, 1.99};
    const std::vector<double> y = {0.5, 1.5, 1.9, 1.5, 2.0, 2.5, 1.0, 1.01};
    const BoxCount b = countInBoxes(x, y, 0, 0, 2, 2, 1);
    ASSERT_EQ(b.nx, 2);
    ASSERT_EQ(b.ny, 2);
    EXPECT_EQ(b.counts, (std::vector<int>{0, 1, 2, 5}));
    const TTest t = tTest(b);
    EXPECT_EQ(t.boxes, 4);
    EXPECT_DOUBLE_EQ(t.mean, 2.0);
    EXPECT_DOUBLE_EQ(t.var, 14.0 / 3); // (4 + 1 + 0 + 9) / (4 - 1)
    EXPECT_DOUBLE_EQ(t.t, (14.0 / 3 - 2.0) / std::sqrt(2.0 / 3));
}

TEST(TTest, RegularLatticeIsMoreEvenThanPoisson) {
    std::vector<double> x, y;
    for (int i = 0; i < 20; ++i)
        for (int j = 0; j < 20; ++j) {
            x.push_back(i + 0.5);
            y.push_back(j + 0.5);
        }
    const TTest t = tTest(countInBoxes(x, y, 0, 0, 20, 20, 2));
    EXPECT_EQ(t.mean, 4);
    EXPECT_EQ(t.var, 0);
    EXPECT_DOUBLE_EQ(t.t, -4 / std::sqrt(2.0 / 99));
    EXPECT_LT(t.t, 0);
}

TEST(TTest, PoissonPointsGiveZeroOnAverage) {
    // A Poisson process of intensity 3 per unit box on [0, 10]^2: the number of points is
    // Poisson(300) (exponential gaps in [0, 300)), the points uniform.
    Random rng(2026);
    const int seeds = 400;
    double sum = 0, sum2 = 0;
    for (int s = 0; s < seeds; ++s) {
        std::vector<double> x, y;
        for (double a = -std::log(1 - rng.uniform()); a < 300; a -= std::log(1 - rng.uniform())) {
            x.push_back(rng.uniform(0, 10));
            y.push_back(rng.uniform(0, 10));
        }
        const double t = tTest(countInBoxes(x, y, 0, 0, 10, 10, 1)).t;
        sum += t;
        sum2 += t * t;
    }
    const double mean = sum / seeds, sd = std::sqrt(sum2 / seeds - mean * mean);
    EXPECT_GT(sd, 1.0); // about lambda = 3
    EXPECT_LT(std::abs(mean), 4 * sd / std::sqrt(double(seeds))) << "mean " << mean << " sd " << sd;
}

TEST(TTest, ClusteredPointsGiveLargePositiveT) {
    Random rng(7);
    std::vector<double> x, y;
    for (int c = 0; c < 5; ++c) {
        const double cx = rng.uniform(1, 19), cy = rng.uniform(1, 19);
        for (int k = 0; k < 60; ++k) {
            x.push_back(cx + rng.uniform(-0.3, 0.3));
            y.push_back(cy + rng.uniform(-0.3, 0.3));
        }
    }
    EXPECT_GT(tTest(countInBoxes(x, y, 0, 0, 20, 20, 1)).t, 100);
}

TEST(TTest, SlidingContactsAreCountedAtTheMiddleOfTheOverlap) {
    // Two pressed pairs, one of them sliding, and a far disk that sets the bounding box.
    const auto scene = test::freeScene({{0, 0, 0.5}, {0.9, 0, 0.45}, {3, 3, 0.5}, {3, 3.9, 0.5}, {10, 10, 0.5}});
    Simulation sim(scene, makeInitialState(scene));
    auto& c = sim.mutableState().pairs;
    const auto& p = sim.state().particles;
    int marked = 0;
    for (Index k = 0; k < c.size(); ++k)
        if (c.status[k] != ContactStatus::Open && std::abs(p.y[c.i[k]]) < 1e-12 && std::abs(p.y[c.j[k]]) < 1e-12) {
            c.status[k] = ContactStatus::Sliding;
            ++marked;
        }
    ASSERT_EQ(marked, 1);
    std::vector<double> px, py;
    slidingContactPoints(sim, px, py);
    ASSERT_EQ(px.size(), 1u);
    // delta = 0.05: r - delta/2 from either centre, 0.475 from x = 0.
    EXPECT_NEAR(px[0], 0.475, 1e-12);
    EXPECT_NEAR(py[0], 0, 1e-12);
    // Boxes of 4 mean diameters (4 * 2 * 0.49 = 3.92) on the bounding box [-0.5, 10.5]^2.
    const BoxCount b = slidingBoxes(sim);
    EXPECT_DOUBLE_EQ(b.x0, -0.5);
    EXPECT_DOUBLE_EQ(b.y0, -0.5);
    EXPECT_EQ(b.nx, 3); // round(11 / 3.92)
    EXPECT_EQ(b.ny, 3);
    EXPECT_EQ(b.counts[0], 1);
    const TTest t = slidingTTest(sim);
    EXPECT_EQ(t.boxes, 9);
    EXPECT_DOUBLE_EQ(t.mean, 1.0 / 9);
}

Model smallBiaxial() {
    Model p;
    p.type = SceneType::Biaxial;
    p.packing.n = 64;
    deriveRadii(p.packing);
    return p;
}

TEST(Analysis, WallPowerIsTheRateOfTheWork) {
    Model p = smallBiaxial();
    Simulation sim(p, makeInitialState(p));
    EXPECT_EQ(wallPower(sim), 0); // walls at rest
    // The walls start to move in under f0: positive power, the work grows at its rate.
    for (int k = 0; k < 50; ++k) sim.step();
    const double w0 = sim.state().work;
    double integral = 0, prev = wallPower(sim);
    EXPECT_GT(prev, 0);
    for (int k = 0; k < 100; ++k) {
        sim.step();
        const double now = wallPower(sim);
        integral += 0.5 * (prev + now) * sim.dt();
        prev = now;
    }
    const double dw = sim.state().work - w0;
    EXPECT_GT(dw, 0);
    EXPECT_NEAR(integral, dw, 1e-3 * dw);
    // Walls pushed outward against the applied forces: negative power, the work falls.
    auto& w = sim.mutableState().walls;
    w.v_right = w.v_top = 0.5;
    EXPECT_LT(wallPower(sim), 0);
    const double before = sim.state().work;
    sim.step();
    EXPECT_LT(sim.state().work, before);
    // No walls: no power.
    const auto scene = test::freeScene({{0, 0, 0.5, 1}});
    EXPECT_EQ(wallPower(Simulation(scene, makeInitialState(scene))), 0);
}

TEST(Analysis, HotGrainsByHand) {
    // Equal disks r = 0.5 far apart: m = pi/4, I = m/8. Energies: 2m (vx = 2), m/2 (vx = 1),
    // 4m (omega = 8), 0. Mean 1.625 m: the first and the third are hot, with 6 of 6.5.
    const auto scene = test::freeScene({{0, 0, 0.5, 2}, {5, 0, 0.5, 1}, {0, 5, 0.5, 0, 0, 8}, {5, 5, 0.5}});
    Simulation sim(scene, makeInitialState(scene));
    const HotGrains h = hotGrains(sim);
    EXPECT_DOUBLE_EQ(h.fraction, 0.5);
    EXPECT_DOUBLE_EQ(h.share, 6.0 / 6.5);
    const auto rest = test::freeScene({{0, 0, 0.5}, {5, 0, 0.5}});
    const HotGrains none = hotGrains(Simulation(rest, makeInitialState(rest)));
    EXPECT_EQ(none.fraction, 0);
    EXPECT_EQ(none.share, 0);
}

} // namespace
} // namespace gs
