// Precursor detection (engine/precursors.h) on synthetic M_s series with planted drops.
#include "engine/precursors.h"
#include "engine/setup.h"
#include "engine/params_check.h"
#include "engine/precursor_watch.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

namespace gs {
namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDt = 0.01; // time between rows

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
        const auto events = detectPrecursors(series(planted, 50, seed));
        ASSERT_EQ(events.size(), 4u);
        expectPlanted(events[0], planted[0]);
        expectPlanted(events[1], planted[2]);
        expectPlanted(events[2], planted[3]);
        expectPlanted(events[3], planted[5]);
    }
}

TEST(Precursor, NoiseAndSlowChangesAloneGiveNoEvent) {
    for (unsigned long long seed = 1; seed <= 10; ++seed) EXPECT_TRUE(detectPrecursors(series({}, 50, seed)).empty());
}

TEST(Precursor, TwoDropsCloseTogetherAreTwoEvents) {
    // The first has regained half its drop ~0.15 after it began; the second begins at 0.4.
    const std::vector<Drop> planted = {{30.0, 0.15}, {30.4, 0.15}};
    for (unsigned long long seed = 1; seed <= 10; ++seed) {
        SCOPED_TRACE(seed);
        const auto events = detectPrecursors(series(planted, 35, seed));
        ASSERT_EQ(events.size(), 2u);
        expectPlanted(events[0], planted[0]);
        expectPlanted(events[1], planted[1]);
        EXPECT_GE(events[1].t_start, events[0].t_end);
    }
}

TEST(Precursor, ADropRightAtTheStart) {
    // The series begins at the peak: the onset is the first row.
    const std::vector<Drop> planted = {{10.0, 0.2}};
    const auto events = detectPrecursors(series(planted, 12, 3, 10.0));
    ASSERT_EQ(events.size(), 1u);
    expectPlanted(events[0], planted[0]);
    EXPECT_EQ(events[0].t_start, 10.0);
}

TEST(Precursor, AnEventOpenAtTheEndIsReportedIncomplete) {
    const std::vector<Drop> planted = {{10.0, 0.2, 0}};
    const auto rows = series(planted, 11, 4, 5.0);
    const auto events = detectPrecursors(rows);
    ASSERT_EQ(events.size(), 1u);
    expectPlanted(events[0], planted[0]);
    EXPECT_EQ(events[0].t_end, rows.back().t);
}

TEST(Precursor, OnlineReportsTheStartWhenTheDropIsConfirmedAndTheEndOnce) {
    const std::vector<Drop> planted = {{20.0, 0.3}};
    const auto rows = series(planted, 22, 5, 15.0);
    PrecursorDetector d;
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
    const auto events = detectPrecursors(rows, {0.10, 0.5, 10.0});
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
    const auto windowed = detectPrecursors(rows);
    ASSERT_EQ(windowed.size(), 1u);
    EXPECT_EQ(windowed[0].t_start, 7);
}

TEST(Precursor, SaveAndRestoreMidSeriesContinueIdentically) {
    const std::vector<Drop> planted = {{8.0, 0.125}, {20.0, 0.30}, {30.0, 0.15}, {30.4, 0.15}, {44.0, 0.20, 0}};
    const auto rows = series(planted, 46, 11);
    const auto straight = detectPrecursors(rows);
    ASSERT_EQ(straight.size(), 5u);
    // Cuts near and inside every event, and a few elsewhere.
    std::vector<std::size_t> cuts = {0, 1, 500, 2500, rows.size() - 1, rows.size()};
    for (const Drop& d : planted)
        for (int k = -20; k <= 40; k += 3) cuts.push_back(static_cast<std::size_t>(std::lround(d.t / kDt) + k));
    for (std::size_t cut : cuts) {
        PrecursorDetector a;
        std::vector<Precursor> events;
        for (std::size_t k = 0; k < cut; ++k)
            if (auto e = a.feed(rows[k]); e.kind == PrecursorEvent::Kind::Ended) events.push_back(e.record);
        const std::vector<double> state = a.save();
        PrecursorDetector b; // a fresh detector, as after a resume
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
    EXPECT_THROW(PrecursorDetector({0.0, 0.5, 1.0}), std::invalid_argument);
    EXPECT_THROW(PrecursorDetector({0.1, 1.5, 1.0}), std::invalid_argument);
    EXPECT_THROW(PrecursorDetector({0.1, 0.5, 0.0}), std::invalid_argument);
    EXPECT_NO_THROW(PrecursorDetector({0.1, 0.5, std::numeric_limits<double>::infinity()}));
    PrecursorDetector a;
    a.feed({0, 1, 10, 0, 0, 0});
    auto s = a.save();
    PrecursorDetector other({0.2, 0.5, 1.0});
    EXPECT_THROW(other.restore(s), std::invalid_argument);
    s.pop_back();
    EXPECT_THROW(PrecursorDetector().restore(s), std::invalid_argument);
    EXPECT_THROW(PrecursorDetector().restore({}), std::invalid_argument);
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
    PrecursorWatch watch(PrecursorParams{});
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
    const auto want = detectPrecursors(fed);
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
    PrecursorWatch w2(PrecursorParams{});
    Heard c;
    w2.subscribe(c);
    for (const PrecursorRow& r : rows) w2.observe(sampleOf(r), Phase::Loading, false);
    ASSERT_TRUE(w2.active());
    w2.close();
    const auto all = detectPrecursors(rows);
    ASSERT_EQ(c.ended.size(), all.size());
    for (std::size_t k = 0; k < all.size(); ++k) expectSame(c.ended[k], all[k]);
    EXPECT_EQ(c.how.back(), PrecursorClose::End);
}

// One range per parameter, in params_check.cpp: the detector, the watch and the scene file
// refuse the same values, with an error that names the key.
TEST(PrecursorWatch, ParametersAreCheckedInOnePlace) {
    try {
        PrecursorWatch w(PrecursorParams{1.0, 0.5, 1.0});
        FAIL() << "threshold = 1 accepted";
    } catch (const ModelError& e) {
        EXPECT_EQ(e.section(), "events");
        EXPECT_EQ(e.key(), "threshold");
        EXPECT_NE(std::string(e.what()).find("in (0, 1)"), std::string::npos) << e.what();
    }
    EXPECT_THROW(PrecursorDetector({1.0, 0.5, 1.0}), ModelError);
    EXPECT_THROW(PrecursorDetector({0.5, 0.5, kNaN}), ModelError);
    EXPECT_EQ(allowedValue("events", "recovery", 1.0), "");
    EXPECT_NE(allowedValue("events", "recovery", 0.0), "");
}

} // namespace
} // namespace gs
