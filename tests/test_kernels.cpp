// The step's kernels (engine/kernels.h) against the one-pair contact law, single against
// double precision, reordering, the periodic box, the checks and the frictionless and ahead
// paths (the threads: test_threads.cpp).
#include "helpers.h"

#include "engine/contact_law.h"
#include "engine/kernels.h"
#include "engine/neighbor.h"
#include "engine/observables.h"
#include "engine/parallel.h"
#include "scene/scene_file.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>

namespace gs {

// The step's private sums, for the tests below.
struct SimulationProbe {
    static Real checkedEnergyThreaded(Simulation& s) { return s.checkedEnergyThreaded(); }
};

namespace {

// A dense random gas with overlaps everywhere (up to 5 % of a radius), random velocities,
// spins, springs and statuses: every branch of the contact law is taken somewhere.
struct Packed {
    Particles p;
    PairList c;
    Box box;
};

Packed packed(int n, bool periodic, unsigned long long seed, Real big = 0) {
    Random rng(seed);
    Packed s;
    const Real r = 0.01, side = std::sqrt(n * kPi * r * r * 0.95 / 0.9);
    s.p.resize(n);
    for (int k = 0; k < n; ++k) {
        s.p.x[k] = rng.uniform(0, side);
        s.p.y[k] = rng.uniform(0, side);
        s.p.r[k] = r * rng.uniform(0.7, 1.0);
        s.p.vx[k] = rng.uniform(-0.1, 0.1);
        s.p.vy[k] = rng.uniform(-0.1, 0.1);
        s.p.omega[k] = rng.uniform(-10, 10);
        s.p.mass[k] = kPi * s.p.r[k] * s.p.r[k];
        s.p.inertia[k] = 0.5 * s.p.mass[k] * s.p.r[k] * s.p.r[k];
        s.p.id[k] = k;
    }
    if (big > 0) { // one disk of radius `big` in the middle: more list entries than a block
        s.p.x[0] = s.p.y[0] = 0.5 * side;
        s.p.r[0] = big;
        s.p.mass[0] = kPi * big * big;
        s.p.inertia[0] = 0.5 * s.p.mass[0] * big * big;
    }
    if (periodic) s.box = Box{true, 0, 0, side, side};
    rebuildPairs(s.p, s.c, 0.3 * r, /*reorder=*/true, &s.box);
    for (Index k = 0; k < s.c.size(); ++k) {
        s.c.spring[k] = rng.uniform(-2e-4, 2e-4);
        s.c.status[k] = static_cast<ContactStatus>(static_cast<int>(rng.uniform() * 3));
    }
    return s;
}

// The reference: the one-pair law of contact_law.h, pair by pair. records: the pass reads the
// disks from kernel::packRecords (the AVX-512 path of the double pass: eight pairs a block).
void expectKernelMatchesLaw(bool friction, bool periodic, int disks = 600, Real big = 0, bool records = false) {
    Packed s = packed(disks, periodic, 11, big);
    kernel::Records storage;
    const Real* rec = nullptr;
    if (records) {
        Real* r = storage.reserve(s.p.size());
        kernel::packRecords(s.p, 0, s.p.size(), r);
        rec = r;
    }
    if (!friction) { // the frictionless kernel's springs and ft: 0, and left so (Simulation::prepareModes)
        std::fill(s.c.spring.begin(), s.c.spring.end(), 0);
        std::fill(s.c.ft.begin(), s.c.ft.end(), 0);
    }
    ContactParams cp;
    const Real mu = friction ? 0.25 : 0, dt = 1e-5, max_ov = 0.04;
    PairList ref = s.c;
    kernel::PairStats st;
    kernel::Geometry g;
    if (periodic) g = {s.box.lx, s.box.ly, 1 / s.box.lx, 1 / s.box.ly};
    const Index n = s.p.size();
    kernel::PairScratch rows;
    kernel::buildRows(s.c, s.p, rows);
    kernel::PairForces out;
    out.resize(s.c.size());
    const Index* row = rows.row.data();
    if (friction && periodic) kernel::pairPass<double, true, true>(s.p, s.c, row, cp, mu, dt, max_ov, g, 0, n, out, st, rec);
    if (friction && !periodic) kernel::pairPass<double, true, false>(s.p, s.c, row, cp, mu, dt, max_ov, g, 0, n, out, st, rec);
    if (!friction && periodic) kernel::pairPass<double, false, true>(s.p, s.c, row, cp, mu, dt, max_ov, g, 0, n, out, st, rec);
    if (!friction && !periodic) kernel::pairPass<double, false, false>(s.p, s.c, row, cp, mu, dt, max_ov, g, 0, n, out, st, rec);
    if (friction) kernel::sumPairs<true>(s.p, rows, out);
    else kernel::sumPairs<false>(s.p, rows, out);
    // The serial scatter of the one-pair law, in list order.
    std::vector<Real> fx(n, 0), fy(n, 0), tq(n, 0);
    std::int64_t touching = 0, sliding = 0, over = 0, transitions[kTransitionCount] = {};
    Real reset = 0;
    for (Index k = 0; k < ref.size(); ++k) {
        const Index a = ref.i[k], b = ref.j[k];
        Real dx = s.p.x[a] - s.p.x[b], dy = s.p.y[a] - s.p.y[b];
        if (periodic) {
            dx -= s.box.lx * std::nearbyint(dx / s.box.lx);
            dy -= s.box.ly * std::nearbyint(dy / s.box.ly);
        }
        const Real d = std::sqrt(dx * dx + dy * dy), rs = s.p.r[a] + s.p.r[b];
        ContactStatus want = ContactStatus::Open;
        Real fn = 0, ft = 0, spring = 0;
        if (d < rs) {
            ++touching;
            PairKinematics kin{dx / d, dy / d, d, rs - d, s.p.vx[a] - s.p.vx[b], s.p.vy[a] - s.p.vy[b],
                               s.p.omega[a], s.p.omega[b], s.p.r[a], s.p.r[b]};
            const PairForce f = computePairForce(cp, mu, kin, ref.spring[k], dt);
            want = f.status;
            fn = f.fn;
            ft = f.ft;
            spring = f.spring;
            if (f.status == ContactStatus::Sliding) ++sliding;
            reset += f.reset_energy;
            if (kin.delta - max_ov * std::min(s.p.r[a], s.p.r[b]) > 0) ++over;
            const Real px = f.fn * kin.nx - f.ft * kin.ny, py = f.fn * kin.ny + f.ft * kin.nx;
            fx[a] += px;
            fy[a] += py;
            fx[b] -= px;
            fy[b] -= py;
            const Real la = leverArm(s.p.r[a], s.p.r[b], d);
            tq[a] -= la * f.ft;
            tq[b] -= (d - la) * f.ft;
        }
        const auto before = ref.status[k];
        if (before != want) {
            using S = ContactStatus;
            const int t = before == S::Closed ? (want == S::Sliding ? kCS : kCO)
                          : before == S::Sliding ? (want == S::Closed ? kSC : kSO)
                                                 : (want == S::Sliding ? kOS : kOC);
            ++transitions[t];
        }
        ASSERT_EQ(s.c.status[k], want) << k;
        ASSERT_EQ(s.c.fn[k], fn) << k;
        ASSERT_EQ(s.c.ft[k], ft) << k;
        ASSERT_EQ(s.c.spring[k], spring) << k;
    }
    for (Index a = 0; a < n; ++a) {
        ASSERT_EQ(s.p.fx[a], fx[a]) << a;
        ASSERT_EQ(s.p.fy[a], fy[a]) << a;
        ASSERT_EQ(s.p.torque[a], tq[a]) << a;
    }
    EXPECT_GT(touching, 300) << "the test packing should be dense";
    // Both ways of summing were taken: disks in groups of kernel::kLanes, and disks alone.
    const auto groups = std::count(rows.lanes.begin(), rows.lanes.end(), std::uint8_t(1));
    EXPECT_GT(groups * kernel::kLanes, n / 4) << "a good part of the disks should be summed in groups";
    EXPECT_LT(groups * kernel::kLanes, n) << "some disks should be summed alone";
    if (friction) {
        EXPECT_GT(sliding, 10) << "some contacts should slide";
    }
    EXPECT_GT(over, 0);
    EXPECT_EQ(st.over, over);
    for (int t = 0; t < kTransitionCount; ++t) EXPECT_EQ(st.count[t], transitions[t]) << t;
    // The cap's energy, summed in another order (lanes of blocks): equal to round-off.
    if (friction) {
        EXPECT_LT(reset, 0);
        EXPECT_NEAR(st.reset_energy, reset, 1e-12 * std::abs(reset));
    } else {
        EXPECT_EQ(st.reset_energy, 0);
    }
}

TEST(Kernels, FrictionalPairPassEqualsTheContactLawBitForBit) { expectKernelMatchesLaw(true, false); }
TEST(Kernels, FrictionlessPairPassEqualsTheContactLawBitForBit) { expectKernelMatchesLaw(false, false); }
TEST(Kernels, PeriodicPairPassEqualsTheContactLawWithMinimumImage) { expectKernelMatchesLaw(true, true); }
TEST(Kernels, PeriodicFrictionlessPairPassEqualsTheContactLaw) { expectKernelMatchesLaw(false, true); }

// The double pass on AVX-512 registers (kernel::contactBlocks, the disks from their records):
// the one-pair law's results bit for bit, with every branch of it taken in some lane.
void expectRecordKernelMatchesLaw(bool friction, bool periodic) {
#if GS_RECORD_KERNEL
    expectKernelMatchesLaw(friction, periodic, 600, 0, /*records=*/true);
#else
    (void)friction;
    (void)periodic;
    GTEST_SKIP() << "built without AVX-512: the double pass has no record path (GRAINSCOPE_ARCH)";
#endif
}
TEST(Kernels, RecordPathFrictionalEqualsTheContactLawBitForBit) { expectRecordKernelMatchesLaw(true, false); }
TEST(Kernels, RecordPathFrictionlessEqualsTheContactLawBitForBit) { expectRecordKernelMatchesLaw(false, false); }
TEST(Kernels, RecordPathPeriodicEqualsTheContactLawWithMinimumImage) { expectRecordKernelMatchesLaw(true, true); }
TEST(Kernels, RecordPathPeriodicFrictionlessEqualsTheContactLaw) { expectRecordKernelMatchesLaw(false, true); }

TEST(Kernels, RecordsHoldEachDisksPositionVelocitySpinAndRadius) {
    Packed s = packed(37, false, 5); // 37: blocks of eight and a rest
    kernel::Records storage;
    Real* rec = storage.reserve(s.p.size());
    ASSERT_EQ(reinterpret_cast<std::uintptr_t>(rec) % 64, 0u) << "the pass loads whole records aligned";
    kernel::packRecords(s.p, 0, s.p.size(), rec);
    for (Index a = 0; a < s.p.size(); ++a) {
        const Real* q = rec + kernel::kRecord * a;
        EXPECT_EQ(q[0], s.p.x[a]);
        EXPECT_EQ(q[1], s.p.y[a]);
        EXPECT_EQ(q[2], s.p.vx[a]);
        EXPECT_EQ(q[3], s.p.vy[a]);
        EXPECT_EQ(q[4], s.p.omega[a]);
        EXPECT_EQ(q[5], s.p.r[a]);
    }
}

TEST(Kernels, ADiskWithMorePairsThanABlockIsDoneInPiecesInOrder) {
    Packed s = packed(2000, false, 11, 0.3);
    kernel::PairScratch rows;
    kernel::buildRows(s.c, s.p, rows);
    Index most = 0;
    for (Index a = 0; a < s.p.size(); ++a) most = std::max(most, rows.row[a + 1] - rows.row[a]);
    ASSERT_GT(most, kernel::kBlock) << "the big disk should have more pairs than a block";
    expectKernelMatchesLaw(true, false, 2000, 0.3);
}

// Two ranges: the pair pass of each half writes only its own pairs, and the per-disk sums
// gather them in one fixed order: the halves give the forces of one range bit for bit.
TEST(Kernels, TwoRangesGiveTheForcesOfOneRangeBitForBit) {
    Packed one = packed(600, false, 5), two = one;
    kernel::PairScratch rows;
    kernel::buildRows(two.c, two.p, rows);
    kernel::PairStats st;
    kernel::PairForces f1, f2;
    f1.resize(one.c.size());
    f2.resize(two.c.size());
    const Index n = one.p.size(), h = n / 2;
    const Index* row = rows.row.data();
    Index across = 0; // pairs of the first half whose j is in the second
    for (Index k = row[0]; k < row[h]; ++k) across += two.c.j[k] >= h;
    EXPECT_GT(across, 0) << "pairs of the first half should reach into the second";
    kernel::pairPass<double, true, false>(one.p, one.c, row, ContactParams{}, 0.25, 1e-5, 1, {}, 0, n, f1, st);
    kernel::sumPairs<true>(one.p, rows, f1);
    // The second half first: the order of the ranges does not matter.
    kernel::pairPass<double, true, false>(two.p, two.c, row, ContactParams{}, 0.25, 1e-5, 1, {}, h, n, f2, st);
    kernel::pairPass<double, true, false>(two.p, two.c, row, ContactParams{}, 0.25, 1e-5, 1, {}, 0, h, f2, st);
    kernel::sumPairs<true>(two.p, rows, f2);
    for (Index a = 0; a < n; ++a) {
        ASSERT_EQ(two.p.fx[a], one.p.fx[a]) << a;
        ASSERT_EQ(two.p.fy[a], one.p.fy[a]) << a;
        ASSERT_EQ(two.p.torque[a], one.p.torque[a]) << a;
    }
}

// The reset energy summed in the pieces found once per list equals the sum that finds its
// blocks of whole disks as it goes (the order since the kernels were first vectorised) bit for
// bit, whatever the disks' numbers of pairs (none, more than a block) and the sliding pattern.
TEST(Kernels, ResetEnergyInPiecesFoundOncePerListIsTheBlockSumBitForBit) {
    Random rng(17);
    const Index n = 300;
    std::vector<Index> row(n + 1, 0);
    for (Index a = 0; a < n; ++a) {
        const double u = rng.uniform();
        const Index pairs = u < 0.1 ? 0 : u < 0.97 ? static_cast<Index>(rng.uniform(1, 9)) : static_cast<Index>(rng.uniform(129, 400));
        row[a + 1] = row[a] + pairs;
    }
    const Index m = row[n];
    // The reference: the blocks found disk by disk, each summed in eight lanes.
    auto dense = [&](const std::vector<Real>& R, Index a0, Index a1) {
        Real reset = 0;
        Index d0 = a0;
        while (d0 < a1) {
            Index d1 = d0 + 1;
            while (d1 < a1 && row[d1 + 1] - row[d0] <= kernel::kBlock) ++d1;
            for (Index q0 = row[d0]; q0 < row[d1]; q0 += kernel::kBlock) {
                const Index len = std::min(kernel::kBlock, row[d1] - q0);
                Real lane[8] = {};
                for (Index q = 0; q < len; ++q) lane[q % 8] += R[q0 + q];
                for (Real l : lane) reset += l;
            }
            d0 = d1;
        }
        return reset;
    };
    for (double fraction : {0.0, 0.02, 0.3, 1.0}) {
        kernel::PairForces out;
        out.resize(m);
        for (const auto& [a0, a1] : {std::pair<Index, Index>{0, n}, {64, 192}, {192, n}, {5, 5}}) {
            std::fill(out.reset.begin(), out.reset.end(), Real(0));
            for (Index q = row[a0]; q < row[a1]; ++q) {
                if (rng.uniform() < fraction) // the sliding pairs' shares, over 13 decades: the order shows
                    out.reset[q] = -std::exp(rng.uniform(-30, 0));
            }
            std::vector<Index> bounds;
            kernel::resetPieces(row.data(), a0, a1, bounds);
            const Real pieces = kernel::resetEnergy(bounds, out);
            EXPECT_EQ(pieces, dense(out.reset, a0, a1)) << fraction << " " << a0 << " " << a1;
            if (fraction > 0 && a1 > a0) {
                EXPECT_LT(pieces, 0);
            }
        }
    }
}

// Single precision keeps the digits of small overlaps: the centre differences are taken in
// double. Forces agree with double to float's precision over the overlaps of the packing
// (delta/r down to ~1e-3: the error of d = |x_i - x_j| in float is ~1e-7 d).
TEST(Kernels, FloatAgreesWithDoubleToFloatPrecision) {
    Packed s = packed(600, false, 3);
    Packed f = s;
    kernel::PairStats st;
    const Index n = s.p.size();
    kernel::PairScratch rows;
    kernel::buildRows(s.c, s.p, rows);
    kernel::PairForces sp;
    sp.resize(s.c.size());
    kernel::pairPass<double, true, false>(s.p, s.c, rows.row.data(), ContactParams{}, 0.25, 1e-5, 1, {}, 0, n, sp, st);
    kernel::pairPass<float, true, false>(f.p, f.c, rows.row.data(), ContactParams{}, 0.25, 1e-5, 1, {}, 0, n, sp, st);
    int compared = 0;
    for (Index k = 0; k < s.c.size(); ++k) {
        if (s.c.status[k] == ContactStatus::Open || f.c.status[k] == ContactStatus::Open) continue;
        const Index a = s.c.i[k], b = s.c.j[k];
        const Real delta = s.p.r[a] + s.p.r[b] - std::hypot(s.p.x[a] - s.p.x[b], s.p.y[a] - s.p.y[b]);
        if (delta < 1e-3 * s.p.r[a]) continue;
        ++compared;
        const Real fn_scale = ContactParams{}.kn * delta;
        EXPECT_NEAR(f.c.fn[k], s.c.fn[k], 2e-4 * fn_scale) << k << " delta/r = " << delta / s.p.r[a];
        if (s.c.status[k] == f.c.status[k]) {
            EXPECT_NEAR(f.c.ft[k], s.c.ft[k], 2e-4 * fn_scale) << k;
        }
    }
    EXPECT_GT(compared, 200);
}


// A permutation of the storage slots changes the order of the sums only: after a few
// hundred steps the states agree to round-off, not bit for bit.
TEST(Reorder, APermutationChangesOnlyTheRoundOff) {
    // A square lattice squeezed by 4 %: every disk presses on four neighbours, so its sums
    // have enough terms to reassociate.
    Random lat(8);
    std::vector<test::Disk> disks;
    for (int iy = 0; iy < 45; ++iy)
        for (int ix = 0; ix < 45; ++ix)
            disks.push_back({ix * 0.0192, iy * 0.0192, 0.01 * lat.uniform(0.99, 1.0), lat.uniform(-0.05, 0.05),
                             lat.uniform(-0.05, 0.05), 0});
    SceneParams p = test::freeScene(disks);
    p.contact.mu = 0.25;
    p.integrator.threads = 1;
    p.checks.max_overlap = 1;
    p.checks.interval = 0;
    Simulation a(p, makeInitialState(p)), b(p, makeInitialState(p));
    std::vector<Index> perm(b.state().particles.size());
    std::iota(perm.begin(), perm.end(), 0);
    Random rng(4);
    for (std::size_t k = perm.size() - 1; k > 0; --k) std::swap(perm[k], perm[static_cast<std::size_t>(rng.uniform() * (k + 1))]);
    b.permuteParticles(perm);
    b.rebuildNeighbors(/*reorder=*/false); // a list in the permuted order
    for (int k = 0; k < 100; ++k) {
        a.step();
        b.step();
    }
    std::vector<Real> xa(perm.size()), xb(perm.size());
    for (Index k = 0; k < a.state().particles.size(); ++k) xa[a.state().particles.id[k]] = a.state().particles.vx[k];
    for (Index k = 0; k < b.state().particles.size(); ++k) xb[b.state().particles.id[k]] = b.state().particles.vx[k];
    Real worst = 0, scale = 0;
    int differ = 0;
    for (std::size_t k = 0; k < xa.size(); ++k) {
        worst = std::max(worst, std::abs(xa[k] - xb[k]));
        scale = std::max(scale, std::abs(xa[k]));
        differ += xa[k] != xb[k];
    }
    EXPECT_LT(worst, 1e-9 * scale);
    EXPECT_GT(differ, 0) << "a permuted list adds in another order: some round-off should differ";
}

// The periodic box: momentum is conserved to round-off (no walls), disks that leave on one
// side come back on the other, and a frictionless packing at rest stays at its pressure.
TEST(Periodic, ConservesMomentumAcrossTheSides) {
    SceneParams p = test::gasScene(1500, 0.48, 0.006, 1.0, 13);
    for (Real& x : p.particles.x) x += 0.01; // no overlap through the sides either
    for (Real& y : p.particles.y) y += 0.01;
    p.type = SceneType::Periodic;
    p.packing.r_min = 0.7 * 0.006;
    p.packing.density = 1;
    p.periodic.lx = p.periodic.ly = 0.5;
    p.contact.mu = 0.25;
    p.integrator.threads = 2;
    Simulation sim(p, makeInitialState(p));
    auto momentum = [&sim] {
        const auto& q = sim.state().particles;
        Real mx = 0, my = 0;
        for (Index k = 0; k < q.size(); ++k) {
            mx += q.mass[k] * q.vx[k];
            my += q.mass[k] * q.vy[k];
        }
        return std::pair<Real, Real>{mx, my};
    };
    const auto [mx0, my0] = momentum();
    Real scale = 0;
    for (Index k = 0; k < sim.state().particles.size(); ++k)
        scale += sim.state().particles.mass[k] * std::abs(sim.state().particles.vx[k]);
    for (int k = 0; k < 3000; ++k) sim.step();
    const auto [mx1, my1] = momentum();
    EXPECT_NEAR(mx1, mx0, 1e-12 * scale);
    EXPECT_NEAR(my1, my0, 1e-12 * scale);
    EXPECT_GT(sim.state().pairs.rebuilds, 3);
    const auto& q = sim.state().particles;
    for (Index k = 0; k < q.size(); ++k) { // wrapped at the last rebuild, at most the skin beyond
        EXPECT_GT(q.x[k], -0.01);
        EXPECT_LT(q.x[k], 0.51);
    }
    const Sample s = measure(sim);
    EXPECT_EQ(s.lx, 0.5);
    EXPECT_GT(s.pressure, 0);
}

// The contact pressure of a single overlapping pair: fn d / (2 A).
TEST(Periodic, PressureOfOnePairAcrossTheSideIsFnDOverTwiceTheArea) {
    SceneParams p = test::freeScene({{0.005, 0.25, 0.01}, {0.492, 0.25, 0.01}});
    p.type = SceneType::Periodic;
    p.packing.r_min = 0.01;
    p.packing.density = 1;
    p.periodic.lx = p.periodic.ly = 0.5;
    p.contact.gamma_n = 0;
    p.integrator.threads = 1;
    Simulation sim(p, makeInitialState(p));
    const Real d = 0.5 - (0.492 - 0.005), fn = p.contact.kn * (0.02 - d);
    ASSERT_EQ(sim.state().pairs.size(), 1);
    EXPECT_NEAR(sim.state().pairs.fn[0], fn, 1e-12);
    EXPECT_NEAR(measure(sim).pressure, fn * d / (2 * 0.25), 1e-12);
    const Index slot0 = sim.state().particles.id[0] == 0 ? 0 : 1;
    EXPECT_GT(sim.state().particles.fx[slot0], 0) << "disk 0 is pushed away from the image of disk 1 across x = 0";
}

// A deforming periodic box books its work: an elastic, frictionless square lattice of
// overlapping disks (disturbed; it collapses and rattles) compressed by 1 % in y gains the work
// of the box's remap. Booked every step (checks.interval = 1), E - E0 = W to the integration's
// error; booked every 100 steps (the default) from the sum at the check, within a few per cent
// of that, far inside the check's 10 % tolerance. W is of the size of the elastic energy it
// starts with (a fifth of E0 here), so a balance without it would fail the check.
// A k x k square lattice of disks of radius r in a periodic box of side `box`, each moved by
// up to `jitter`, the box's height shrinking at 5 % a time unit.
SceneParams shrinkingLattice(int k, Real box, Real r, Real jitter, unsigned long long seed) {
    const Real h = box / k;
    std::vector<test::Disk> disks;
    Random rng(seed);
    for (int a = 0; a < k; ++a)
        for (int b = 0; b < k; ++b)
            disks.push_back({(a + Real(0.5)) * h + rng.uniform(-jitter, jitter),
                             (b + Real(0.5)) * h + rng.uniform(-jitter, jitter), r});
    SceneParams p = test::freeScene(disks);
    p.type = SceneType::Periodic;
    p.packing.r_min = r;
    p.packing.density = 1;
    p.periodic.lx = p.periodic.ly = box;
    p.periodic.erate_y = -0.05;
    return p;
}

TEST(Periodic, ACompressedElasticPackingGainsTheWorkOfTheBox) {
    const Real box = 0.5; // 12 x 12 disks of r = 0.0212: overlap 2 r - h = 7.3e-4 = 3.5 % of r
    auto run = [&](int interval) {
        SceneParams p = shrinkingLattice(12, box, 0.0212, 3e-4, 5);
        p.contact.gamma_n = p.contact.gamma_t = 0;
        p.contact.mu = 0;
        p.checks.interval = interval;
        p.integrator.threads = 1;
        Simulation sim(p, makeInitialState(p));
        const int steps = 100 * static_cast<int>(std::ceil(0.2 / sim.dt() / 100)); // t = 0.2: strain 1 %
        for (int q = 0; q < steps; ++q) sim.step();
        EXPECT_NEAR(sim.state().box.ly, box * (1 - 0.05 * sim.state().time), 1e-12);
        EXPECT_NO_THROW(sim.checkState());
        return std::array<Real, 3>{sim.state().energy0, sim.checkedEnergy(), sim.state().work};
    };
    const auto [e0, e, w] = run(1);
    EXPECT_GT(w, 0.15 * e0) << "the compression's work is of the size of the elastic energy";
    EXPECT_NEAR(e - e0, w, 5e-3 * w) << "E - E0 = " << e - e0 << ", W = " << w;
    const auto [e0_100, e_100, w_100] = run(100);
    EXPECT_EQ(e0_100, e0);
    EXPECT_NEAR(w_100, w, 0.05 * w) << "booked every 100 steps";
}

// The checks of the step find the terms of their energy sums on the worker threads and add
// them in the serial order: the energy the step checks is checkedEnergy() bit for bit, walls
// included, for every thread count; and a deforming box's work is booked alike.
TEST(Checks, TheStepsThreadedEnergyIsTheSerialSumBitForBit) {
    for (int threads : {1, 2, 3}) {
        SceneParams p = loadScene(test::sourceDir() + "/scenes/biaxial_small.toml");
        p.contact.mu = 0.25; // the preparation is frictionless: springs too
        p.integrator.threads = threads;
        Simulation sim(p, makeInitialState(p));
        for (int k = 0; k < 400; ++k) sim.step();
        const auto& w = sim.state().walls;
        ASSERT_GT(w.f_left + w.f_right + w.f_bottom + w.f_top, 0) << "disks should press on the walls";
        const Real serial = sim.checkedEnergy();
        EXPECT_EQ(SimulationProbe::checkedEnergyThreaded(sim), serial) << threads << " threads";
        EXPECT_GT(serial, 0);
    }
    auto boxWork = [](int threads) {
        // 40 x 40 overlapping disks (3 % of r), jittered.
        SceneParams p = shrinkingLattice(40, 1.0, 0.0127, 2e-4, 6);
        p.contact.mu = 0.25;
        p.integrator.threads = threads;
        Simulation sim(p, makeInitialState(p));
        for (int q = 0; q < 500; ++q) sim.step();
        return sim.state().work;
    };
    const Real one = boxWork(1);
    EXPECT_GT(one, 0) << "the box's compression does work";
    EXPECT_EQ(boxWork(2), one);
    EXPECT_EQ(boxWork(3), one);
}

} // namespace

namespace {

// tinyBiaxial to t: the frictionless preparation (global, then grain damping, walls moving).
// spin: one disk turning from the start (the general path: Spin = true); smudge: springs and
// tangential forces left in the state (mutableState), which a frictionless step clears.
Simulation frictionlessPreparation(Real t, bool spin, bool smudge) {
    SceneParams p = test::tinyBiaxial();
    p.integrator.threads = 1;
    Simulation sim(p, makeInitialState(p));
    if (spin) {
        auto& d = sim.mutableState().particles;
        for (Index k = 0; k < d.size(); ++k)
            if (d.id[k] == 7) d.omega[k] = 3;
    }
    if (smudge) {
        auto& c = sim.mutableState().pairs;
        std::fill(c.spring.begin(), c.spring.end(), 1e-4);
        std::fill(c.ft.begin(), c.ft.end(), 0.5);
    }
    while (sim.state().time < t) sim.step();
    EXPECT_EQ(sim.state().protocol.phase, Phase::ParticleDamping);
    return sim;
}

} // namespace

// The frictionless preparation without rotation (Spin = false: no torques, no angular kick or
// drift) moves the disks exactly as the general path, which adds the exact zeros.
TEST(Kernels, AFrictionlessPreparationLeavesTheRotationOutAndMovesTheDisksAsTheGeneralPath) {
    const Simulation still = frictionlessPreparation(0.45, false, false);
    const Simulation turning = frictionlessPreparation(0.45, true, false);
    const auto& a = still.state().particles;
    const auto& b = turning.state().particles;
    ASSERT_EQ(a.size(), b.size());
    ASSERT_GT(still.state().pairs.size(), 100);
    for (Index k = 0; k < a.size(); ++k) {
        ASSERT_EQ(a.id[k], b.id[k]);
        ASSERT_EQ(a.x[k], b.x[k]) << k;
        ASSERT_EQ(a.y[k], b.y[k]) << k;
        ASSERT_EQ(a.vx[k], b.vx[k]) << k;
        ASSERT_EQ(a.vy[k], b.vy[k]) << k;
        ASSERT_EQ(a.omega[k], 0) << k;
        ASSERT_EQ(a.theta[k], 0) << k;
        ASSERT_EQ(a.torque[k], 0) << k;
    }
    // The turning disk: grain damping slows it (rate c), nothing else acts on it.
    Index spun = -1;
    for (Index k = 0; k < b.size(); ++k)
        if (b.id[k] == 7) spun = k;
    ASSERT_GE(spun, 0);
    EXPECT_GT(b.omega[spun], 0);
    EXPECT_LT(b.omega[spun], 3);
    EXPECT_GT(b.theta[spun], 0.3 * 3 * 0.9); // about 3 rad/s for the 0.3 of global damping
}

// A frictionless step sets the springs and tangential forces to 0 (its kernel no longer
// writes them: they are cleared once when the phase begins or the state was changed).
TEST(Kernels, AFrictionlessStepClearsSpringsAndTangentialForcesLeftInTheState) {
    const Simulation clean = frictionlessPreparation(0.35, false, false);
    const Simulation smudged = frictionlessPreparation(0.35, false, true);
    const auto& c = smudged.state().pairs;
    for (Index k = 0; k < c.size(); ++k) {
        ASSERT_EQ(c.spring[k], 0) << k;
        ASSERT_EQ(c.ft[k], 0) << k;
    }
    for (Index k = 0; k < c.size(); ++k) ASSERT_EQ(c.fn[k], clean.state().pairs.fn[k]) << k;
}
} // namespace gs

namespace gs {

// Velocity Verlet's next half kick and drift done by the per-disk pass of the step before
// (Simulation's ahead buffers, swapped in by predict, with the records of the force pass)
// against predict's own pass: a run whose state is touched between every two steps
// (mutableState: predict does the kick and drift itself) steps exactly as one left alone.
void expectAheadStepsAsPredict(int threads) {
#if !GS_RECORD_KERNEL
    GTEST_SKIP() << "built without AVX-512: no records, predict does every kick and drift";
#endif
    SceneParams p = test::tinyBiaxial();
    p.integrator.threads = threads;
    Simulation left(p, makeInitialState(p));
    while (left.state().protocol.phase != Phase::Loading) left.step();
    Simulation touched = left;
    for (int k = 0; k < 3000; ++k) {
        left.step();
        touched.mutableState(); // the state may have changed: what the step derived is derived anew
        touched.step();
    }
    EXPECT_GT(left.state().pairs.rebuilds, 0);
    const auto& a = left.state().particles;
    const auto& b = touched.state().particles;
    ASSERT_EQ(a.size(), b.size());
    for (Index k = 0; k < a.size(); ++k) {
        ASSERT_EQ(a.id[k], b.id[k]) << k;
        ASSERT_EQ(a.x[k], b.x[k]) << k;
        ASSERT_EQ(a.y[k], b.y[k]) << k;
        ASSERT_EQ(a.vx[k], b.vx[k]) << k;
        ASSERT_EQ(a.vy[k], b.vy[k]) << k;
        ASSERT_EQ(a.theta[k], b.theta[k]) << k;
        ASSERT_EQ(a.omega[k], b.omega[k]) << k;
        ASSERT_EQ(a.fx[k], b.fx[k]) << k;
        ASSERT_EQ(a.torque[k], b.torque[k]) << k;
    }
    const auto& c = left.state().pairs;
    ASSERT_EQ(c.size(), touched.state().pairs.size());
    for (Index k = 0; k < c.size(); ++k) ASSERT_EQ(c.spring[k], touched.state().pairs.spring[k]) << k;
    EXPECT_EQ(left.state().walls.y_top, touched.state().walls.y_top);
    EXPECT_EQ(left.state().transitions, touched.state().transitions);
}

// (Two threads: the records and the next drift in the per-disk pass serve more than one
// thread only, Simulation::usesRecords.)
TEST(Kernels, TheNextKickAndDriftInThePerDiskPassStepAsPredict) { expectAheadStepsAsPredict(2); }

} // namespace gs
