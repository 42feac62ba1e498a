// Precursor detection (engine/precursors.h) on synthetic M_s series with planted drops.
#include "engine/precursors.h"
#include "engine/setup.h"
#include "engine/params_check.h"
#include "engine/precursor_watch.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>

namespace gs {
namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDt = 0.01; // time between rows

// The paper's rule (the drop logic on the rows as they come): the tests of this first part.
PrecursorParams paper(double threshold = 0.10, double recovery = 0.5, double window = 1.0) {
    PrecursorParams p;
    p.rule = PrecursorRule::Paper;
    p.threshold = threshold;
    p.recovery = recovery;
    p.window = window;
    return p;
}

// A planted drop: M_s falls by depth * (largest clean M_s so far) over 3 rows, stays at the
// bottom for 2 rows, then recovers linearly to the baseline over `recover` rows (never when
// 0: the series ends before it recovers).
struct Drop {
    double t, depth;
    int recover = 20;
};

// Baseline: 100 -> 1000 linearly over t in [0, 25], then slowly down to 800 at t = 50 (0.8 %
// of the maximum per unit time: never a precursor), rounded, with uniform noise of +-3.
double baseline(double t) { return t < 25 ? 100 + 36 * t : 1000 - 8 * (t - 25); }

std::vector<PrecursorRow> series(const std::vector<Drop>& drops, double t_end, unsigned long long seed,
                                 double t_begin = 0) {
    Random rng(seed);
    std::vector<PrecursorRow> rows;
    const int n = static_cast<int>(std::lround((t_end - t_begin) / kDt));
    double max_clean = 0;
    for (int k = 0; k <= n; ++k) {
        const double t = t_begin + k * kDt;
        double m = baseline(t);
        max_clean = std::max(max_clean, m);
        double ekin = 1e-8, stiffness = 500, ttest = -2;
        for (const Drop& d : drops) {
            const long j = std::lround((t - d.t) / kDt); // rows since the drop began
            const double depth = d.depth * std::max(max_clean, baseline(d.t));
            double f = 0; // fraction of the depth
            if (j >= 1 && j <= 3) f = j / 3.0;
            else if (j >= 4 && j <= 5) f = 1;
            else if (j > 5 && d.recover == 0) f = 1;
            else if (j > 5 && j <= 5 + d.recover) f = 1 - double(j - 5) / d.recover;
            m -= f * depth;
            if (j == 2) ekin = 1e-4;
            if (j == 2 || j == 3) stiffness = -50;
            if (j == 5) ttest = 30;
        }
        // The stiffness is recorded on every other row only (NaN between).
        rows.push_back({t, 1 + 0.016 * t, std::round(m + rng.uniform(-3, 3)), ekin, k % 2 ? kNaN : stiffness, ttest});
    }
    return rows;
}

bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expectSame(const Precursor& a, const Precursor& b) {
    const double x[] = {a.t_start, a.t_min, a.t_end, a.f_over_f0, a.sliding_before, a.sliding_min, a.sliding_max_before,
                        a.drop_fraction, a.ekin_peak, a.t_ekin_peak, a.stiffness_min, a.ttest_max};
    const double y[] = {b.t_start, b.t_min, b.t_end, b.f_over_f0, b.sliding_before, b.sliding_min, b.sliding_max_before,
                        b.drop_fraction, b.ekin_peak, b.t_ekin_peak, b.stiffness_min, b.ttest_max};
    for (int k = 0; k < 12; ++k) EXPECT_TRUE(same(x[k], y[k])) << "field " << k << ": " << x[k] << " vs " << y[k];
    EXPECT_EQ(a.complete, b.complete);
}

// The event of a planted drop: its onset within the window before the drop (the peak of the
// noisy baseline), its minimum on the bottom, its end during the recovery, the extremes of
// the other columns at their planted rows.
void expectPlanted(const Precursor& e, const Drop& d) {
    SCOPED_TRACE("drop at t = " + std::to_string(d.t));
    EXPECT_LE(e.t_start, d.t + 1e-9);
    EXPECT_GE(e.t_start, d.t - 0.3); // a declining baseline: an earlier noisy high may qualify
    EXPECT_GE(e.t_min, d.t + 3 * kDt - 1e-9);
    EXPECT_LE(e.t_min, d.t + 6 * kDt + 1e-9);
    EXPECT_NEAR(e.drop_fraction, d.depth, 0.025);
    EXPECT_NEAR(e.t_ekin_peak, d.t + 2 * kDt, 1e-9);
    EXPECT_EQ(e.ekin_peak, 1e-4);
    EXPECT_EQ(e.stiffness_min, -50);
    if (d.recover > 0) {
        EXPECT_TRUE(e.complete);
        EXPECT_EQ(e.ttest_max, 30);
        // Half of the drop regained: about half-way through the linear recovery.
        EXPECT_GE(e.t_end, d.t + (5 + 0.3 * d.recover) * kDt - 1e-9);
        EXPECT_LE(e.t_end, d.t + (5 + 0.7 * d.recover) * kDt + 1e-9);
    } else {
        EXPECT_FALSE(e.complete);
    }
    EXPECT_NEAR(e.f_over_f0, 1 + 0.016 * e.t_start, 1e-12);
    EXPECT_GE(e.sliding_before, e.sliding_min);
}

TEST(Precursor, PlantedDropsAboveTheThresholdAreFoundAndThoseBelowAreNot) {
    // Depths 0.125 / 0.075 of the maximum: just above / below the threshold 0.1, beyond the noise.
    const std::vector<Drop> planted = {{8.0, 0.125}, {14.0, 0.075}, {20.0, 0.30}, {31.0, 0.125}, {37.0, 0.075},
                                       {44.0, 0.20, 40}};
    for (unsigned long long seed = 1; seed <= 10; ++seed) {
        SCOPED_TRACE(seed);
        const auto events = detectPrecursors(series(planted, 50, seed), paper());
        ASSERT_EQ(events.size(), 4u);
        expectPlanted(events[0], planted[0]);
        expectPlanted(events[1], planted[2]);
        expectPlanted(events[2], planted[3]);
        expectPlanted(events[3], planted[5]);
    }
}

TEST(Precursor, NoiseAndSlowChangesAloneGiveNoEvent) {
    for (unsigned long long seed = 1; seed <= 10; ++seed) EXPECT_TRUE(detectPrecursors(series({}, 50, seed), paper()).empty());
}

TEST(Precursor, TwoDropsCloseTogetherAreTwoEvents) {
    // The first has regained half its drop ~0.15 after it began; the second begins at 0.4.
    const std::vector<Drop> planted = {{30.0, 0.15}, {30.4, 0.15}};
    for (unsigned long long seed = 1; seed <= 10; ++seed) {
        SCOPED_TRACE(seed);
        const auto events = detectPrecursors(series(planted, 35, seed), paper());
        ASSERT_EQ(events.size(), 2u);
        expectPlanted(events[0], planted[0]);
        expectPlanted(events[1], planted[1]);
        EXPECT_GE(events[1].t_start, events[0].t_end);
    }
}

TEST(Precursor, ADropRightAtTheStart) {
    // The series begins at the peak: the onset is the first row.
    const std::vector<Drop> planted = {{10.0, 0.2}};
    const auto events = detectPrecursors(series(planted, 12, 3, 10.0), paper());
    ASSERT_EQ(events.size(), 1u);
    expectPlanted(events[0], planted[0]);
    EXPECT_EQ(events[0].t_start, 10.0);
}

TEST(Precursor, AnEventOpenAtTheEndIsReportedIncomplete) {
    const std::vector<Drop> planted = {{10.0, 0.2, 0}};
    const auto rows = series(planted, 11, 4, 5.0);
    const auto events = detectPrecursors(rows, paper());
    ASSERT_EQ(events.size(), 1u);
    expectPlanted(events[0], planted[0]);
    EXPECT_EQ(events[0].t_end, rows.back().t);
}

TEST(Precursor, OnlineReportsTheStartWhenTheDropIsConfirmedAndTheEndOnce) {
    const std::vector<Drop> planted = {{20.0, 0.3}};
    const auto rows = series(planted, 22, 5, 15.0);
    PrecursorDetector d(paper());
    int started = 0, ended = 0;
    double t_started = 0;
    for (const auto& r : rows) {
        const PrecursorEvent e = d.feed(r);
        if (e.kind == PrecursorEvent::Kind::Started) {
            ++started;
            t_started = r.t;
            EXPECT_TRUE(d.active());
            EXPECT_LE(e.record.t_start, r.t);
            EXPECT_EQ(e.record.t_end, r.t);
            EXPECT_FALSE(e.record.complete);
            // Confirmed on the first row where the drop reaches 10 % of the maximum.
            EXPECT_LE(r.sliding, e.record.sliding_before - 0.1 * e.record.sliding_max_before);
        }
        if (e.kind == PrecursorEvent::Kind::Ended) {
            ++ended;
            EXPECT_GT(r.t, t_started);
            EXPECT_TRUE(e.record.complete);
            EXPECT_FALSE(d.active());
        }
    }
    EXPECT_EQ(started, 1);
    EXPECT_EQ(ended, 1);
    EXPECT_FALSE(d.finish().has_value());
}

TEST(Precursor, HandMadeSeriesGivesTheExactRecords) {
    // Rows at t = 0..8, window 10. M_max = 100 from t = 1. The fall 100 -> 89 (11 >= 10)
    // confirms at t = 3 with the onset at t = 1; the minimum 85 at t = 4; the end at the first
    // row >= 85 + 0.5 (100 - 85) = 92.5, t = 6. Then 96 (t = 7) -> 80 (t = 8): 16 >= 10, open
    // at the end.
    const double m[] = {50, 100, 95, 89, 85, 90, 93, 96, 80};
    std::vector<PrecursorRow> rows;
    for (int k = 0; k < 9; ++k) rows.push_back({double(k), 1.0 + k, m[k], k == 3 ? 2.0 : 1.0, kNaN, k == 5 ? 7.0 : kNaN});
    const auto events = detectPrecursors(rows, paper(0.10, 0.5, 10.0));
    ASSERT_EQ(events.size(), 2u);
    const Precursor& a = events[0];
    EXPECT_EQ(a.t_start, 1);
    EXPECT_EQ(a.t_min, 4);
    EXPECT_EQ(a.t_end, 6);
    EXPECT_EQ(a.f_over_f0, 2);
    EXPECT_EQ(a.sliding_before, 100);
    EXPECT_EQ(a.sliding_min, 85);
    EXPECT_EQ(a.sliding_max_before, 100);
    EXPECT_DOUBLE_EQ(a.drop_fraction, 0.15);
    EXPECT_EQ(a.ekin_peak, 2);
    EXPECT_EQ(a.t_ekin_peak, 3);
    EXPECT_TRUE(std::isnan(a.stiffness_min));
    EXPECT_EQ(a.ttest_max, 7);
    EXPECT_TRUE(a.complete);
    const Precursor& b = events[1];
    EXPECT_EQ(b.t_start, 7);
    EXPECT_EQ(b.t_min, 8);
    EXPECT_EQ(b.t_end, 8);
    EXPECT_EQ(b.sliding_before, 96);
    EXPECT_DOUBLE_EQ(b.drop_fraction, 0.16);
    EXPECT_TRUE(std::isnan(b.ttest_max));
    EXPECT_FALSE(b.complete);
    // With the default window of 1 (one row back here) no fall within one row reaches 10
    // until 96 -> 80: the slow fall 100 -> 85 over three rows is no precursor.
    const auto windowed = detectPrecursors(rows, paper());
    ASSERT_EQ(windowed.size(), 1u);
    EXPECT_EQ(windowed[0].t_start, 7);
}

TEST(Precursor, SaveAndRestoreMidSeriesContinueIdentically) {
    const std::vector<Drop> planted = {{8.0, 0.125}, {20.0, 0.30}, {30.0, 0.15}, {30.4, 0.15}, {44.0, 0.20, 0}};
    const auto rows = series(planted, 46, 11);
    const auto straight = detectPrecursors(rows, paper());
    ASSERT_EQ(straight.size(), 5u);
    // Cuts near and inside every event, and a few elsewhere.
    std::vector<std::size_t> cuts = {0, 1, 500, 2500, rows.size() - 1, rows.size()};
    for (const Drop& d : planted)
        for (int k = -20; k <= 40; k += 3) cuts.push_back(static_cast<std::size_t>(std::lround(d.t / kDt) + k));
    for (std::size_t cut : cuts) {
        PrecursorDetector a(paper());
        std::vector<Precursor> events;
        for (std::size_t k = 0; k < cut; ++k)
            if (auto e = a.feed(rows[k]); e.kind == PrecursorEvent::Kind::Ended) events.push_back(e.record);
        const std::vector<double> state = a.save();
        PrecursorDetector b(paper()); // a fresh detector, as after a resume
        b.restore(state);
        EXPECT_EQ(b.save().size(), state.size());
        for (std::size_t k = cut; k < rows.size(); ++k)
            if (auto e = b.feed(rows[k]); e.kind == PrecursorEvent::Kind::Ended) events.push_back(e.record);
        if (auto e = b.finish()) events.push_back(*e);
        ASSERT_EQ(events.size(), straight.size()) << "cut " << cut;
        for (std::size_t k = 0; k < events.size(); ++k) expectSame(events[k], straight[k]);
    }
}

TEST(Precursor, BadParametersAndStatesAreRejected) {
    EXPECT_THROW(PrecursorDetector(paper(0.0, 0.5, 1.0)), std::invalid_argument);
    EXPECT_THROW(PrecursorDetector(paper(0.1, 1.5, 1.0)), std::invalid_argument);
    EXPECT_THROW(PrecursorDetector(paper(0.1, 0.5, 0.0)), std::invalid_argument);
    EXPECT_NO_THROW(PrecursorDetector(paper(0.1, 0.5, std::numeric_limits<double>::infinity())));
    PrecursorDetector a(paper());
    a.feed({0, 1, 10, 0, 0, 0});
    auto s = a.save();
    PrecursorDetector other(paper(0.2, 0.5, 1.0));
    EXPECT_THROW(other.restore(s), std::invalid_argument);
    s.pop_back();
    EXPECT_THROW(PrecursorDetector(paper()).restore(s), std::invalid_argument);
    EXPECT_THROW(PrecursorDetector(paper()).restore({}), std::invalid_argument);
}


// What a subscriber of a PrecursorWatch heard, in order.
struct Heard : PrecursorSubscriber {
    std::vector<Precursor> started, ended;
    std::vector<PrecursorClose> how;
    void onPrecursorStart(const Precursor& p) override { started.push_back(p); }
    void onPrecursorEnd(const Precursor& p, PrecursorClose c) override {
        ended.push_back(p);
        how.push_back(c);
    }
};

Sample sampleOf(const PrecursorRow& r, bool regular = true) {
    Sample s;
    s.t = r.t;
    s.f_over_f0 = r.f_over_f0;
    s.sliding = r.sliding;
    s.ekin = r.ekin;
    s.stiffness = r.stiffness;
    s.ttest = r.ttest;
    s.regular = regular;
    return s;
}

// The watch fed the regular loading rows before failure reports the events detectPrecursors
// finds in those rows: the same records, bit for bit, closed at failure as it closes them
// at the end. Preparation rows, dense rows and the rows after the failure's are not fed.
TEST(PrecursorWatch, ItsEventsAreDetectPrecursorsOverTheRowsItWasFed) {
    const std::vector<Drop> planted = {{8.0, 0.125}, {20.0, 0.30}, {30.0, 0.15}, {30.4, 0.15}, {44.0, 0.20, 0}};
    const auto rows = series(planted, 46, 11);
    PrecursorWatch watch(paper());
    Heard a, b;
    watch.subscribe(a);
    watch.subscribe(b);
    std::vector<PrecursorRow> fed;
    const double t_fail = 44.5; // inside the last (open) drop
    Sample prep = sampleOf({0, 1, 5000, 1, 1, 1});
    watch.observe(prep, Phase::ParticleDamping, false); // preparation: not fed
    for (const PrecursorRow& r : rows) {
        const bool failed = r.t >= t_fail;
        Sample dense = sampleOf({r.t - kDt / 2, r.f_over_f0, 0, 0, 0, 0}, /*regular=*/false);
        watch.observe(dense, Phase::Loading, failed); // dense rows: not fed
        watch.observe(sampleOf(r), Phase::Loading, failed);
        if (!failed) fed.push_back(r);
    }
    watch.close(); // nothing open any more
    const auto want = detectPrecursors(fed, paper());
    ASSERT_EQ(want.size(), 5u);
    ASSERT_EQ(a.ended.size(), want.size());
    for (std::size_t k = 0; k < want.size(); ++k) expectSame(a.ended[k], want[k]);
    EXPECT_EQ(a.how.back(), PrecursorClose::Failure);
    EXPECT_FALSE(a.ended.back().complete);
    EXPECT_EQ(a.started.size(), want.size());
    for (std::size_t k = 0; k < want.size(); ++k) EXPECT_TRUE(same(a.started[k].t_start, want[k].t_start)) << k;
    // Every subscriber hears the same.
    ASSERT_EQ(b.ended.size(), a.ended.size());
    for (std::size_t k = 0; k < a.ended.size(); ++k) expectSame(b.ended[k], a.ended[k]);

    // Without failure, close() ends the open one (as detectPrecursors' finish()).
    PrecursorWatch w2(paper());
    Heard c;
    w2.subscribe(c);
    for (const PrecursorRow& r : rows) w2.observe(sampleOf(r), Phase::Loading, false);
    ASSERT_TRUE(w2.active());
    w2.close();
    const auto all = detectPrecursors(rows, paper());
    ASSERT_EQ(c.ended.size(), all.size());
    for (std::size_t k = 0; k < all.size(); ++k) expectSame(c.ended[k], all[k]);
    EXPECT_EQ(c.how.back(), PrecursorClose::End);
}

// One range per parameter, in params_check.cpp: the detector, the watch and the scene file
// refuse the same values, with an error that names the key.
TEST(PrecursorWatch, ParametersAreCheckedInOnePlace) {
    try {
        PrecursorWatch w(paper(1.0, 0.5, 1.0));
        FAIL() << "threshold = 1 accepted";
    } catch (const ModelError& e) {
        EXPECT_EQ(e.section(), "events");
        EXPECT_EQ(e.key(), "threshold");
        EXPECT_NE(std::string(e.what()).find("in (0, 1)"), std::string::npos) << e.what();
    }
    EXPECT_THROW(PrecursorDetector(paper(1.0, 0.5, 1.0)), ModelError);
    EXPECT_THROW(PrecursorDetector(paper(0.5, 0.5, kNaN)), ModelError);
    EXPECT_EQ(allowedValue("events", "recovery", 1.0), "");
    EXPECT_NE(allowedValue("events", "recovery", 0.0), "");
}

// ---------------------------------------------------------------------------
// The averaged rule: cells of fixed time, a noise floor, no start-up events.
// ---------------------------------------------------------------------------

constexpr double kCell = 0.01;

// A loading-like M_s: rising from 0 to 400 over t in [0, 10], then a plateau; M = 2000
// contacts. Planted drops (depth as a fraction of 400) fall over 0.03, hold 0.02, recover
// over 0.2. Each sample is a Poisson draw around that mean: independent counting noise of
// amplitude sqrt(M_s) per sample, the noise the cells average.
struct Planted {
    double t, depth;
};

double meanSliding(double t, const std::vector<Planted>& drops) {
    double m = 400 * std::min(1.0, t / 10);
    for (const Planted& d : drops) {
        const double u = t - d.t;
        double f = 0;
        if (u >= 0 && u < 0.03) f = u / 0.03;
        else if (u >= 0.03 && u < 0.05) f = 1;
        else if (u >= 0.05 && u < 0.25) f = 1 - (u - 0.05) / 0.2; // recovered at u = 0.25
        m -= f * d.depth * 400;
    }
    return std::max(m, 0.0);
}

// Samples every `every` (the cadence), t in (0, t_end].
std::vector<PrecursorRow> poissonSamples(const std::vector<Planted>& drops, double every, double t_end,
                                         unsigned long long seed) {
    std::mt19937_64 rng(seed);
    std::vector<PrecursorRow> rows;
    const auto n = static_cast<long>(std::lround(t_end / every));
    for (long k = 1; k <= n; ++k) {
        const double t = static_cast<double>(k) * every;
        const double mean = meanSliding(t, drops);
        const double ms = mean > 0 ? static_cast<double>(std::poisson_distribution<long>(mean)(rng)) : 0.0;
        rows.push_back({t, 1 + 0.02 * t, ms, 1e-9, kNaN, kNaN, 2000});
    }
    return rows;
}

std::vector<Precursor> averagedEvents(const std::vector<PrecursorRow>& samples, PrecursorParams p = {}) {
    return detectPrecursors(cellsOfRows(samples, p.cell), p);
}

TEST(PrecursorAveraged, CellsAreTheMeansOfTheirSamplesOnTheFixedGrid) {
    // Samples at 0.004: cells [0, 0.01) hold t = 0.004, 0.008; [0.01, 0.02) 0.012, 0.016; ...
    std::vector<PrecursorRow> rows;
    for (int k = 1; k <= 10; ++k) rows.push_back({0.004 * k, 1.0 + k, static_cast<double>(k), 10.0 * k, kNaN, kNaN, 100.0 + k});
    const auto cells = cellsOfRows(rows, kCell);
    ASSERT_EQ(cells.size(), 4u); // the cell of t = 0.04 is still open
    EXPECT_DOUBLE_EQ(cells[0].t, 0.005);
    EXPECT_DOUBLE_EQ(cells[0].sliding, 1.5);  // samples 1, 2
    EXPECT_DOUBLE_EQ(cells[1].sliding, 3.5);  // 3 (0.012), 4 (0.016)
    EXPECT_DOUBLE_EQ(cells[2].sliding, 6.0);  // 5 (0.020), 6 (0.024), 7 (0.028)
    EXPECT_DOUBLE_EQ(cells[3].sliding, 8.5);  // 8 (0.032), 9 (0.036)
    EXPECT_DOUBLE_EQ(cells[0].f_over_f0, 4.0); // the state of the first sample after the cell
    EXPECT_DOUBLE_EQ(cells[3].contacts, 110.0);
}

TEST(PrecursorAveraged, PlantedDropsAreFoundAndNoiseAloneFiresNoneAtThreeCadences) {
    const std::vector<Planted> planted = {{12.0, 0.30}, {15.0, 0.40}, {18.5, 0.25}};
    for (unsigned long long seed = 1; seed <= 4; ++seed) {
        SCOPED_TRACE(seed);
        std::vector<std::vector<Precursor>> lists;
        for (double every : {kCell / 10, kCell / 25, kCell / 100}) {
            SCOPED_TRACE(every);
            for (const auto& e : averagedEvents(poissonSamples({}, every, 20, seed)))
                ADD_FAILURE() << "noise alone fired: t_start " << e.t_start << ", M_s " << e.sliding_before << " -> "
                              << e.sliding_min << ", need " << e.need << ", sigma " << e.noise;
            const auto events = averagedEvents(poissonSamples(planted, every, 20, seed + 100));
            ASSERT_EQ(events.size(), planted.size());
            for (std::size_t k = 0; k < planted.size(); ++k) {
                EXPECT_GE(events[k].t_start, planted[k].t - 5 * kCell);
                EXPECT_LE(events[k].t_start, planted[k].t + 2 * kCell);
                EXPECT_NEAR(events[k].t_min, planted[k].t + 0.04, 0.045); // the bottom, or noise on the first cells of the recovery
                EXPECT_GT(events[k].need, 0.10 * 400 - 1e-9);
                EXPECT_GT(events[k].noise, 0);
            }
            lists.push_back(events);
        }
        // The same list at every cadence, the times within four cells (the onset on a fall of
        // three, the minimum on a bottom two cells long, the end on a slow recovery): each
        // cadence draws noise of its own here, where a run's cells do not depend on the
        // cadence at all (the run-file tests).
        for (const auto& l : lists)
            for (std::size_t k = 0; k < planted.size(); ++k) {
                EXPECT_LE(std::fabs(l[k].t_start - lists[0][k].t_start), 4 * kCell + 1e-9);
                EXPECT_LE(std::fabs(l[k].t_min - lists[0][k].t_min), 4 * kCell + 1e-9);
                EXPECT_LE(std::fabs(l[k].t_end - lists[0][k].t_end), 4 * kCell + 1e-9);
            }
    }
}

TEST(PrecursorAveraged, ThePaperRuleCountsTheSameNoiseAndItsCountDependsOnTheCadence) {
    // What the averaged rule is for: on instantaneous rows the paper's 10 % of 400 is 2 sigma
    // of the counting noise, and denser rows find more of its excursions.
    const auto every_cell = detectPrecursors(poissonSamples({}, kCell, 20, 7), paper());
    const auto dense = detectPrecursors(poissonSamples({}, kCell / 10, 20, 7), paper());
    EXPECT_GT(every_cell.size(), 0u);
    EXPECT_GT(dense.size(), every_cell.size());
}

TEST(PrecursorAveraged, TheFloorFollowsTheMeasuredNoise) {
    // The same drop, 15 % of the maximum: found over quiet cells, not over cells seven times
    // as noisy (8 sigma = 226 there, beyond the drop of 60 plus the noise on its two ends).
    auto cells = [](double amplitude) {
        std::mt19937_64 rng(3);
        std::normal_distribution<double> noise(0, amplitude);
        std::vector<PrecursorRow> out;
        for (int k = 0; k < 2000; ++k) {
            const double t = (k + 0.5) * kCell;
            out.push_back({t, 1.0, meanSliding(10 + t, {{14.0, 0.15}}) + noise(rng), kNaN, kNaN, kNaN, 2000});
        }
        return out;
    };
    const auto quiet = detectPrecursors(cells(3.0), PrecursorParams{});
    ASSERT_EQ(quiet.size(), 1u);
    EXPECT_NEAR(quiet[0].noise, 3.0 * std::sqrt(2.0), 0.6); // a difference of two cells 5 apart
    EXPECT_DOUBLE_EQ(quiet[0].need, 0.10 * quiet[0].sliding_max_before);
    EXPECT_TRUE(detectPrecursors(cells(20.0), PrecursorParams{}).empty());
    // A series that barely moves: sigma is never taken below 0.1 sqrt(M_s).
    const auto still = detectPrecursors(cells(0.01), PrecursorParams{});
    ASSERT_EQ(still.size(), 1u);
    EXPECT_NEAR(still[0].noise, 0.1 * std::sqrt(400.0), 0.05);
}

TEST(PrecursorAveraged, NoEventBeforeFrictionHasTakenHold) {
    // A plunge of half of M_s while it is a handful of contacts (6 of M = 2000): the start-up.
    std::vector<PrecursorRow> cells;
    for (int k = 0; k < 400; ++k) {
        const double t = (k + 0.5) * kCell;
        double m = k < 300 ? 6 : 3;
        if (k % 2) m += 0.2; // a little noise so that sigma is known
        cells.push_back({t, 1.0, m, kNaN, kNaN, kNaN, 2000});
    }
    EXPECT_TRUE(detectPrecursors(cells, PrecursorParams{}).empty());
    PrecursorParams off;
    off.min_sliding = 0;
    EXPECT_EQ(detectPrecursors(cells, off).size(), 1u);
}

TEST(PrecursorAveraged, SaveAndRestoreContinueIdenticallyAndOldStatesSayWhy) {
    const auto cells = cellsOfRows(poissonSamples({{12.0, 0.25}, {15.0, 0.35}}, kCell / 10, 20, 5), kCell);
    const PrecursorParams p;
    const auto straight = detectPrecursors(cells, p);
    ASSERT_EQ(straight.size(), 2u);
    for (std::size_t cut : {std::size_t{5}, std::size_t{1199}, std::size_t{1201}, std::size_t{1203}, std::size_t{1510}}) {
        PrecursorDetector a(p);
        std::vector<Precursor> events;
        for (std::size_t k = 0; k < cut; ++k)
            if (auto e = a.feed(cells[k]); e.kind == PrecursorEvent::Kind::Ended) events.push_back(e.record);
        PrecursorDetector b(p);
        b.restore(a.save());
        for (std::size_t k = cut; k < cells.size(); ++k)
            if (auto e = b.feed(cells[k]); e.kind == PrecursorEvent::Kind::Ended) events.push_back(e.record);
        if (auto e = b.finish()) events.push_back(*e);
        ASSERT_EQ(events.size(), straight.size()) << "cut " << cut;
        for (std::size_t k = 0; k < events.size(); ++k) {
            expectSame(events[k], straight[k]);
            EXPECT_TRUE(same(events[k].noise, straight[k].noise));
        }
    }
    // A version-1 state (the paper rule, before the averaged one): a paper detector takes it,
    // an averaged one says that it was the paper rule.
    const std::vector<double> v1 = {1, 0.1, 0.5, 1.0, 50, 3.0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
    PrecursorDetector old(paper());
    EXPECT_NO_THROW(old.restore(v1));
    try {
        PrecursorDetector(p).restore(v1);
        FAIL() << "a paper-rule state restored into the averaged rule";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("rule paper"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("before events.rule existed"), std::string::npos) << e.what();
    }
}

TEST(PrecursorAveraged, ParametersAreCheckedInOnePlace) {
    PrecursorParams p;
    p.cell = 0;
    EXPECT_THROW(PrecursorDetector{p}, ModelError);
    p = {};
    p.noise_cells = 9;
    EXPECT_THROW(PrecursorDetector{p}, ModelError);
    p = {};
    p.min_sliding = 1;
    EXPECT_THROW(PrecursorDetector{p}, ModelError);
    p = {};
    p.significance = -1;
    EXPECT_THROW(PrecursorDetector{p}, ModelError);
    EXPECT_NE(allowedValue("events", "cell", std::numeric_limits<double>::infinity()), "");
}

} // namespace
} // namespace gs
