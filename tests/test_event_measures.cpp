// The measures of one precursor event on plain arrays (engine/event_measures.h): the linear
// field of the box's motion, the paper's localisation measure, the epicentre on the
// non-affine kinetic energy, the contact changes.
#include "engine/event_measures.h"
#include "helpers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace gs {
namespace {

// Disks of a random packing (random sequential addition, about a third of the box filled).
struct Packing {
    std::vector<double> x, r;
    double diameter = 0; // mean
    std::size_t size() const { return r.size(); }
};

Packing randomPacking(int n, double box, double r_max, unsigned long long seed) {
    const Model m = test::gasScene(n, box, r_max, 0.0, seed);
    Packing p;
    for (std::size_t k = 0; k < m.particles.r.size(); ++k) {
        p.x.push_back(m.particles.x[k]);
        p.x.push_back(m.particles.y[k]);
        p.r.push_back(m.particles.r[k]);
        p.diameter += 2 * m.particles.r[k];
    }
    p.diameter /= static_cast<double>(p.r.size());
    return p;
}

double sum(const std::vector<double>& v) {
    double s = 0;
    for (double e : v) s += e;
    return s;
}

TEST(EventMeasures, TheLinearFieldOfAPureAffineMotionIsRecoveredExactly) {
    const Packing p = randomPacking(300, 0.6, 0.01, 3);
    const std::size_t n = p.size();
    LinearField known;
    known.a[0][0] = 0.3, known.a[0][1] = -1.7, known.a[1][0] = 0.9, known.a[1][1] = -2.2;
    known.b[0] = 0.05, known.b[1] = -0.4;
    std::vector<double> v(2 * n), omega(n, known.spin());
    for (std::size_t k = 0; k < n; ++k) {
        v[2 * k] = known.vx(p.x[2 * k], p.x[2 * k + 1]);
        v[2 * k + 1] = known.vy(p.x[2 * k], p.x[2 * k + 1]);
    }
    const LinearField f = fitLinearField(p.x, v, diskMasses(p.r, 1.7));
    for (int i = 0; i < 2; ++i) {
        for (int j = 0; j < 2; ++j) EXPECT_NEAR(f.a[i][j], known.a[i][j], 1e-12) << i << j;
        EXPECT_NEAR(f.b[i], known.b[i], 1e-12) << i;
    }
    // Nothing is left once it is taken out: the non-affine energy (the spin of each disk is
    // the field's: a rigid rotation part) is zero to rounding.
    const std::vector<double> u = nonAffineVelocities(p.x, v, f);
    for (double c : u) EXPECT_NEAR(c, 0, 1e-13);
    const DiskMotion d{p.x, v, p.r, omega, 1.7};
    const SnapshotMeasures s = measureEventSnapshot(d);
    EXPECT_GT(s.ekin, 0);
    EXPECT_LT(s.ekin_non_affine, 1e-24 * s.ekin + 1e-30);

    // Degenerate sets: no disk (the zero field), one disk (its velocity), collinear disks (the
    // least-norm A, which still reproduces the velocities along the line).
    const LinearField none = fitLinearField({}, {}, {});
    EXPECT_EQ(none.b[0], 0);
    EXPECT_EQ(none.a[1][1], 0);
    const std::vector<double> x1 = {0.2, 0.3}, v1 = {1.5, -2.5}, m1 = {2.0};
    const LinearField one = fitLinearField(x1, v1, m1);
    EXPECT_NEAR(one.b[0], 1.5, 1e-15);
    EXPECT_NEAR(one.b[1], -2.5, 1e-15);
    EXPECT_EQ(one.a[0][0], 0);
    const std::vector<double> xl = {0, 0, 1, 1, 2, 2, 3, 3}, ml = {1, 1, 1, 1};
    std::vector<double> vl;
    for (int k = 0; k < 4; ++k) vl.push_back(2.0 * k), vl.push_back(-1.0 * k);
    const LinearField line = fitLinearField(xl, vl, ml);
    for (int k = 0; k < 4; ++k) {
        EXPECT_NEAR(line.vx(k, k), 2.0 * k, 1e-12);
        EXPECT_NEAR(line.vy(k, k), -1.0 * k, 1e-12);
    }
    EXPECT_THROW(fitLinearField(x1, vl, m1), std::invalid_argument);
}

TEST(EventMeasures, TheHotFractionAndShareOfAHandMadeList) {
    // Sum 100, mean 10: only the 91 is above it.
    const std::vector<double> e = {1, 1, 1, 1, 1, 1, 1, 1, 1, 91};
    const HotShare h = hotShare(e);
    EXPECT_EQ(h.hot, 1u);
    EXPECT_DOUBLE_EQ(h.fraction, 0.1);
    EXPECT_DOUBLE_EQ(h.share, 0.91);
    // A disk exactly at the mean is not above it: sum 12, mean 3.
    const std::vector<double> f = {3, 0, 9, 0};
    EXPECT_DOUBLE_EQ(hotShare(f).fraction, 0.25);
    EXPECT_DOUBLE_EQ(hotShare(f).share, 0.75);
    // The paper's first precursor: 0.63 % of the disks carry 85 %: 103 of 16384 disks hold 85
    // of 100 parts, the 16281 others the 15 left.
    std::vector<double> paper(16384, 15.0 / 16281);
    for (int k = 0; k < 103; ++k) paper[k * 150] = 85.0 / 103;
    const HotShare ph = hotShare(paper);
    EXPECT_EQ(ph.hot, 103u);
    EXPECT_NEAR(ph.fraction, 0.0063, 0.0001);
    EXPECT_NEAR(ph.share, 0.85, 1e-12);
    // At rest: {0, 0}, as the series' ke_hot_fraction; no disks: NaN.
    const std::vector<double> rest(5, 0.0);
    EXPECT_EQ(hotShare(rest).fraction, 0);
    EXPECT_EQ(hotShare(rest).share, 0);
    EXPECT_TRUE(std::isnan(hotShare({}).fraction));
    EXPECT_TRUE(std::isnan(hotShare({}).share));
}

// The test: a burst of a few disks within 3 diameters of a centre on top of a uniaxial
// strain rate that holds a hundred times its energy. The non-affine energy finds the burst;
// the raw energy points at the moving wall. (Over 40 seeds of the packing and the burst's
// directions the miss was at most 0.33 d, the non-affine hot share at least 0.99.)
TEST(EventMeasures, TheEpicentreOfABurstOnAnAffineFieldIsFoundAndTheRawEnergyMissesIt) {
    const double box = 0.8;
    const Packing p = randomPacking(1000, box, 0.01, 11);
    const std::size_t n = p.size();
    ASSERT_GT(n, 900u);
    const double d = p.diameter;
    const double edot = 0.5; // v_y = -edot y: the top wall moves down, the bottom one is fixed
    const double cx = 0.33, cy = 0.47, burst = 3 * d;
    Random rng(4);
    std::vector<double> v(2 * n, 0.0), vb(2 * n, 0.0), omega(n, 0.0);
    const std::vector<double> m = diskMasses(p.r);
    double e_affine = 0, e_burst = 0;
    int in_burst = 0;
    for (std::size_t k = 0; k < n; ++k) {
        v[2 * k + 1] = -edot * p.x[2 * k + 1];
        e_affine += 0.5 * m[k] * v[2 * k + 1] * v[2 * k + 1];
        const double dist = std::hypot(p.x[2 * k] - cx, p.x[2 * k + 1] - cy);
        if (dist > burst) continue;
        ++in_burst;
        const double a = rng.uniform(0, 2 * kPi), s = std::exp(-dist * dist / (2 * 1.5 * d * 1.5 * d));
        vb[2 * k] = s * std::cos(a);
        vb[2 * k + 1] = s * std::sin(a);
        e_burst += 0.5 * m[k] * s * s;
    }
    ASSERT_GE(in_burst, 6); // 10 to 15 for most seeds
    const double u = std::sqrt(e_affine / 100 / e_burst); // the burst holds 1 % of the affine energy
    for (std::size_t k = 0; k < 2 * n; ++k) v[k] += u * vb[k];

    const DiskMotion disks{p.x, v, p.r, omega, 1.0};
    const SnapshotMeasures s = measureEventSnapshot(disks);
    const double miss = std::hypot(s.epicentre.x - cx, s.epicentre.y - cy);
    EXPECT_LT(miss, d) << "epicentre (" << s.epicentre.x << ", " << s.epicentre.y << "), d = " << d;
    EXPECT_GT(s.epicentre.radius, 0.3 * d);
    EXPECT_LT(s.epicentre.radius, burst);
    // Localised on the non-affine energy, as the paper's first precursor; spread over the
    // box on the raw energy (v_y^2 > <v_y^2> for y > box / sqrt 3: some 42 % of the disks).
    EXPECT_LT(s.non_affine.fraction, 0.03);
    EXPECT_GT(s.non_affine.share, 0.8);
    EXPECT_GT(s.raw.fraction, 0.35);
    EXPECT_NEAR(s.field.a[1][1], -edot, 0.05 * edot);

    // The same estimator on the raw energy: at the top, far from the burst.
    const std::vector<double> raw = diskKineticEnergies(v, p.r, omega);
    const Epicentre wrong = findEpicentre(p.x, raw, 5 * d);
    EXPECT_GT(std::hypot(wrong.x - cx, wrong.y - cy), 10 * d);
    EXPECT_GT(wrong.y, 0.8 * box);
    // And so is the plain energy-weighted centroid of the raw hot disks.
    const double mean = sum(raw) / static_cast<double>(n);
    double sx = 0, sy = 0, se = 0;
    for (std::size_t k = 0; k < n; ++k)
        if (raw[k] > mean) sx += raw[k] * p.x[2 * k], sy += raw[k] * p.x[2 * k + 1], se += raw[k];
    EXPECT_GT(std::hypot(sx / se - cx, sy / se - cy), 10 * d);
}

TEST(EventMeasures, TheEpicentreIgnoresAFarHotOutlierAndItsRadiusHoldsHalfTheExcess) {
    // 10 disks of energy 1 around (0, 0), one of energy 5 at (10, 10), 100 at rest further
    // away. All 11 are hot (mean 15 / 111); the cluster's windowed weight 10 (1 - mean) beats
    // the outlier's 5 - mean, and the window (1) keeps the outlier out of the refinement. A
    // plain centroid would sit at about (3.6, 3.6).
    std::vector<double> x, e;
    for (int k = 0; k < 10; ++k) {
        const double a = 2 * kPi * k / 10;
        x.push_back(0.1 * std::cos(a)), x.push_back(0.1 * std::sin(a)), e.push_back(1);
    }
    x.push_back(10), x.push_back(10), e.push_back(5);
    for (int k = 0; k < 100; ++k) x.push_back(-20 - k), x.push_back(0), e.push_back(0);
    const Epicentre c = findEpicentre(x, e, 1.0);
    EXPECT_EQ(c.hot, 11u);
    EXPECT_NEAR(c.x, 0, 1e-12);
    EXPECT_NEAR(c.y, 0, 1e-12);
    // The excess weights: cluster 10 (1 - 15/111) = 8.65, outlier 4.86 of 13.51: half is
    // reached within the cluster, at its ring's radius.
    EXPECT_NEAR(c.radius, 0.1, 1e-12);

    // A uniform disk of radius R on a fine lattice (rest cold): the half-weight radius is
    // R / sqrt 2 to within the lattice spacing.
    std::vector<double> lx, le;
    const double h = 0.02, R = 1.0;
    for (int i = -100; i <= 100; ++i)
        for (int j = -100; j <= 100; ++j) {
            lx.push_back(i * h + 0.3), lx.push_back(j * h - 0.2);
            le.push_back(std::hypot(i * h, j * h) <= R ? 1.0 : 0.0);
        }
    const Epicentre u = findEpicentre(lx, le, 2.0);
    EXPECT_NEAR(u.x, 0.3, 1e-9);
    EXPECT_NEAR(u.y, -0.2, 1e-9);
    EXPECT_NEAR(u.radius, R / std::sqrt(2.0), h);

    // No disk above the mean: NaN; bad windows are refused.
    const std::vector<double> flat(3, 1.0), x3 = {0, 0, 1, 0, 2, 0};
    EXPECT_TRUE(std::isnan(findEpicentre(x3, flat, 1.0).x));
    EXPECT_EQ(findEpicentre(x3, flat, 1.0).hot, 0u);
    EXPECT_THROW(findEpicentre(x3, flat, 0.0), std::invalid_argument);
    EXPECT_THROW(findEpicentre(x3, e, 1.0), std::invalid_argument);
}

TEST(EventMeasures, ContactsLostAndGainedAndThoseForGoodOnAHandMadeTriple) {
    // before: 0-1 1-2 2-3 3-4; after: 0-1 2-3 (written 3-2) 4-5 1-5; later: 0-1 1-2 4-5.
    // Lost 1-2 and 3-4; 1-2 came back later, 3-4 did not. Gained 4-5 and 1-5; 4-5 stayed.
    const std::vector<std::int64_t> before = {0, 1, 1, 2, 2, 3, 3, 4};
    const std::vector<std::int64_t> after = {0, 1, 3, 2, 4, 5, 1, 5, 0, 1};
    const std::vector<std::int64_t> later = {1, 2, 0, 1, 4, 5};
    const ContactChanges c = contactChanges(before, after, later);
    EXPECT_EQ(c.lost, 2);
    EXPECT_EQ(c.gained, 2);
    EXPECT_EQ(c.lost_permanently, 1);
    EXPECT_EQ(c.gained_permanently, 1);
    const ContactChanges two = contactChanges(before, after);
    EXPECT_EQ(two.lost, 2);
    EXPECT_EQ(two.gained, 2);
    EXPECT_TRUE(std::isnan(two.lost_permanently));
    EXPECT_TRUE(std::isnan(two.gained_permanently));
    // Nothing changed.
    const ContactChanges same = contactChanges(before, before, before);
    EXPECT_EQ(same.lost + same.gained + same.lost_permanently + same.gained_permanently, 0);
    const std::vector<std::int64_t> odd = {0, 1, 2};
    EXPECT_THROW(contactChanges(odd, before), std::invalid_argument);
}

} // namespace
} // namespace gs
