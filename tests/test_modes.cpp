// Lowest eigenmodes of the stiffness matrix (app/commands/modes.h) against a dense eigensolver.
#include "helpers.h"
#include "commands/modes.h"
#include "engine/stiffness.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>

namespace gs {
namespace {

// A jittered hexagonal packing of nx x ny disks with overlaps, in walls that cut into the
// outer disks, during the loading (friction on); some contacts sliding.
Simulation packing(unsigned long long seed, int nx, int ny, double sliding) {
    Random rng(seed);
    Model p;
    p.type = SceneType::Biaxial;
    p.packing.n = nx * ny;
    p.packing.r_min = 0.45;
    p.packing.r_max = 0.55;
    State s;
    Particles& q = s.particles;
    q.resize(p.packing.n);
    double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
    for (int k = 0; k < p.packing.n; ++k) {
        const int ix = k % nx, iy = k / nx;
        q.x[k] = ix + 0.5 * (iy % 2) + rng.uniform(-0.03, 0.03);
        q.y[k] = iy * std::sqrt(0.75) + rng.uniform(-0.03, 0.03);
        q.r[k] = 0.5 * rng.uniform(0.97, 1.08);
        q.mass[k] = kPi * q.r[k] * q.r[k];
        q.inertia[k] = 0.5 * q.mass[k] * q.r[k] * q.r[k];
        q.id[k] = k;
        xmin = std::min(xmin, q.x[k] - q.r[k]);
        xmax = std::max(xmax, q.x[k] + q.r[k]);
        ymin = std::min(ymin, q.y[k] - q.r[k]);
        ymax = std::max(ymax, q.y[k] + q.r[k]);
    }
    s.walls.present = true;
    s.walls.x_left = xmin + 0.04;
    s.walls.x_right = xmax - 0.04;
    s.walls.y_bottom = ymin + 0.04;
    s.walls.y_top = ymax - 0.04;
    s.protocol.phase = Phase::Loading;
    Simulation sim(p, std::move(s));
    auto& c = sim.mutableState().pairs;
    const auto& pp = sim.state().particles;
    const double mu = p.contact.mu;
    for (Index k = 0; k < c.size(); ++k) {
        if (c.status[k] == ContactStatus::Open) continue;
        const double fn =
            p.contact.kn * (pp.r[c.i[k]] + pp.r[c.j[k]] - std::hypot(pp.x[c.i[k]] - pp.x[c.j[k]], pp.y[c.i[k]] - pp.y[c.j[k]]));
        const double sgn = rng.uniform() < 0.5 ? -1 : 1;
        if (rng.uniform() < sliding) {
            c.status[k] = ContactStatus::Sliding;
            c.ft[k] = sgn * mu * fn;
        } else {
            c.spring[k] = -sgn * rng.uniform(0, 0.5) * mu * fn / p.contact.kt;
            c.ft[k] = -p.contact.kt * c.spring[k];
        }
    }
    return sim;
}

Modes compareWithDense(const Simulation& sim, int k) {
    const auto K = assembleStiffness(sim);
    const Eigen::MatrixXd dense = Eigen::MatrixXd(K);
    const Eigen::MatrixXd sym = 0.5 * (dense + dense.transpose());
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(sym);
    const Modes m = lowestModes(K, k);
    EXPECT_EQ(static_cast<int>(m.eigenvalues.size()), k);
    if (static_cast<int>(m.eigenvalues.size()) != k) return m;
    const double norm = es.eigenvalues().cwiseAbs().maxCoeff();
    for (int q = 0; q < k; ++q)
        EXPECT_NEAR(m.eigenvalues[q], es.eigenvalues()[q], 1e-8 * std::max(std::abs(es.eigenvalues()[q]), 1e-3 * norm))
            << "eigenvalue " << q << " of " << K.rows();
    // The eigenvector: unit, and K_sym v = lambda v.
    const Eigen::Map<const Eigen::VectorXd> v(m.lowest_vector.data(), K.rows());
    EXPECT_NEAR(v.norm(), 1, 1e-10);
    EXPECT_LT((sym * v - m.eigenvalues[0] * v).norm(), 1e-7 * norm);
    return m;
}

TEST(Modes, LowestEigenvaluesAgreeWithADenseSolver) {
    for (unsigned long long seed = 1; seed <= 4; ++seed) {
        SCOPED_TRACE(seed);
        compareWithDense(packing(seed, 6, 6, 0.0), 6);
        compareWithDense(packing(seed + 10, 7, 8, 0.3), 8);
    }
}

TEST(Modes, FindsANegativeEigenvalueOfASoftenedPacking) {
    // Every contact sliding: no tangential springs, the geometric terms (-Fn/d for a motion
    // across the normal) make some modes soft.
    Simulation sim = packing(21, 6, 6, 1.0);
    const Modes m = compareWithDense(sim, 4);
    EXPECT_LT(m.eigenvalues[0], 0);
    EXPECT_LT(m.shift, m.eigenvalues[0]);
}

TEST(Modes, EmptyRowsAreExactZeroModes) {
    // Two touching disks and one far away (a rattler: three empty rows), no walls.
    const auto scene = test::freeScene({{0, 0, 0.5}, {0.98, 0, 0.5}, {5, 5, 0.5}});
    Simulation sim(scene, makeInitialState(scene));
    const auto K = assembleStiffness(sim);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (Eigen::MatrixXd(K) + Eigen::MatrixXd(K).transpose()));
    const Modes m = stiffnessModes(sim, 7);
    ASSERT_EQ(m.eigenvalues.size(), 7u);
    for (int q = 0; q < 7; ++q) EXPECT_NEAR(m.eigenvalues[q], es.eigenvalues()[q], 1e-9) << q;
}

} // namespace
} // namespace gs
