// The statistics of events (engine/event_stats.h): the power-law fit recovers the exponent of
// samples drawn from a known power law, with x_min given and chosen by the KS distance; it
// refuses too small or flat samples in words; the CCDF, the waiting times and the rate are
// checked on hand samples.
#include "engine/event_stats.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace gs {
namespace {

// Uniform in [0, 1) from the top 53 bits (the same numbers on every standard library).
double uniform01(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }

// n samples of p(x) = (alpha-1)/x_min (x/x_min)^-alpha by inverse transform: x = x_min (1-u)^(-1/(alpha-1)).
std::vector<double> powerLawSample(double alpha, double x_min, std::size_t n, std::uint64_t seed) {
    std::mt19937_64 g(seed);
    std::vector<double> x(n);
    for (double& v : x) v = x_min * std::pow(1 - uniform01(g), -1 / (alpha - 1));
    return x;
}

bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

TEST(EventStats, FitWithAGivenXminRecoversTheExponentWithinTwoStandardErrors) {
    for (const double alpha : {1.5, 2.5}) {
        const std::vector<double> x = powerLawSample(alpha, 1.0, 2000, 20260101);
        const PowerLawFit f = fitPowerLawAbove(x, 1.0);
        ASSERT_TRUE(f.fitted) << f.why;
        EXPECT_EQ(f.n, 2000u);
        EXPECT_EQ(f.n_tail, 2000u);
        EXPECT_EQ(f.x_min, 1.0);
        EXPECT_DOUBLE_EQ(f.alpha_err, (f.alpha - 1) / std::sqrt(2000.0));
        EXPECT_LT(std::fabs(f.alpha - alpha), 2 * f.alpha_err) << "alpha = " << alpha << ": fitted " << f.alpha
                                                               << " ± " << f.alpha_err;
        EXPECT_LT(f.ks, 0.05) << alpha; // a sample of the law itself: KS ~ 1/sqrt(n)
        EXPECT_TRUE(f.note.empty()) << f.note;
        std::printf("[ measured ] x_min known, alpha = %.1f: fitted %.4f ± %.4f, KS = %.4f, n_tail = %zu\n", alpha,
                    f.alpha, f.alpha_err, f.ks, f.n_tail);
    }
}

TEST(EventStats, FitChoosingXminRecoversTheExponentAndTheStartOfTheTail) {
    for (const double alpha : {1.5, 2.5}) {
        // The law alone, from x_min = 1: the chosen tail holds most of the sample.
        std::vector<double> x = powerLawSample(alpha, 1.0, 2000, 7);
        PowerLawFit f = fitPowerLaw(x);
        ASSERT_TRUE(f.fitted) << f.why;
        EXPECT_LT(std::fabs(f.alpha - alpha), 2 * f.alpha_err) << alpha << ": " << f.alpha << " ± " << f.alpha_err;
        EXPECT_GE(f.n_tail, 10u);
        std::printf("[ measured ] x_min unknown, alpha = %.1f, pure law: x_min = %.4g, alpha %.4f ± %.4f, KS = %.4f, "
                    "n_tail = %zu\n",
                    alpha, f.x_min, f.alpha, f.alpha_err, f.ks, f.n_tail);

        // Below x_min = 1 a body that is no power law: 300 values uniform in (0.1, 1), a density
        // of 333 per unit against the law's 2000 (alpha - 1) = 1000 or 3000 just above 1. A fit
        // from the smallest value is far off; the KS choice finds where the tail starts.
        std::mt19937_64 g(11);
        for (int k = 0; k < 300; ++k) x.push_back(0.1 + 0.9 * uniform01(g));
        const PowerLawFit all = fitPowerLawAbove(x, 0.05);
        ASSERT_TRUE(all.fitted);
        EXPECT_GT(std::fabs(all.alpha - alpha), 5 * all.alpha_err) << "the body should spoil a fit from its bottom";
        f = fitPowerLaw(x);
        ASSERT_TRUE(f.fitted) << f.why;
        EXPECT_GE(f.x_min, 0.9) << alpha;
        EXPECT_LE(f.x_min, 3.0) << alpha;
        EXPECT_LT(std::fabs(f.alpha - alpha), 2 * f.alpha_err) << alpha << ": " << f.alpha << " ± " << f.alpha_err;
        std::printf("[ measured ] x_min unknown, alpha = %.1f, with a body below 1: x_min = %.4g, alpha %.4f ± %.4f, "
                    "KS = %.4f, n_tail = %zu (from the bottom: %.4f)\n",
                    alpha, f.x_min, f.alpha, f.alpha_err, f.ks, f.n_tail, all.alpha);
    }
}

TEST(EventStats, AlphaAndKsOfAHandSampleAreTheClosedForms) {
    // x = {1, e}, x_min = 1: sum ln = 1, alpha = 1 + 2/1 = 3, F(e) = 1 - e^-2;
    // S steps 0 -> 1/2 at 1 and 1/2 -> 1 at e: KS = max(1/2, |F(e) - 1/2|, |F(e) - 1|) = 1/2.
    const PowerLawFit f = fitPowerLawAbove({1.0, std::exp(1.0)}, 1.0, /*min_tail=*/2);
    ASSERT_TRUE(f.fitted) << f.why;
    EXPECT_DOUBLE_EQ(f.alpha, 3.0);
    EXPECT_DOUBLE_EQ(f.alpha_err, 2 / std::sqrt(2.0));
    EXPECT_DOUBLE_EQ(f.ks, 0.5);
    EXPECT_FALSE(f.note.empty()); // two values: a caution
    // Ties are one step of S: {1, 1, 4, 4}: alpha = 1 + 4 / (2 ln 4); F(4) = 1 - 4^(1-alpha);
    // KS = max(1/2 at 1, |F(4) - 1/2|, |F(4) - 1|).
    const PowerLawFit t = fitPowerLawAbove({1, 1, 4, 4}, 1.0, 2);
    ASSERT_TRUE(t.fitted);
    const double a = 1 + 4 / (2 * std::log(4.0)), F4 = 1 - std::pow(4.0, 1 - a);
    EXPECT_DOUBLE_EQ(t.alpha, a);
    EXPECT_DOUBLE_EQ(t.ks, std::max({0.5, std::fabs(F4 - 0.5), std::fabs(F4 - 1)}));
}

TEST(EventStats, TooSmallOrFlatSamplesAreRefusedInWords) {
    const std::vector<double> nine = powerLawSample(2.0, 1.0, 9, 3);
    PowerLawFit f = fitPowerLaw(nine);
    EXPECT_FALSE(f.fitted);
    EXPECT_EQ(f.n, 9u);
    EXPECT_TRUE(contains(f.why, "only 9 values")) << f.why;
    EXPECT_TRUE(contains(f.why, "at least 10")) << f.why;
    EXPECT_TRUE(std::isnan(f.alpha));
    EXPECT_TRUE(fitPowerLaw(powerLawSample(2.0, 1.0, 10, 3)).fitted); // the minimum itself is fitted

    f = fitPowerLaw({});
    EXPECT_FALSE(f.fitted);
    EXPECT_TRUE(contains(f.why, "only 0 values")) << f.why;

    // NaN, infinite, zero and negative values take no part, and are counted.
    std::vector<double> x = powerLawSample(2.0, 1.0, 8, 3);
    for (double bad : {double(NAN), double(INFINITY), 0.0, -1.0}) x.push_back(bad);
    f = fitPowerLaw(x);
    EXPECT_FALSE(f.fitted);
    EXPECT_EQ(f.n, 8u);
    EXPECT_EQ(f.dropped, 4u);
    EXPECT_TRUE(contains(f.why, "4 left out")) << f.why;

    // x_min given: the tail above it counts.
    f = fitPowerLawAbove(powerLawSample(2.0, 1.0, 100, 3), 1e6);
    EXPECT_FALSE(f.fitted);
    EXPECT_TRUE(contains(f.why, "at or above x_min = 1e+06")) << f.why;
    EXPECT_FALSE(fitPowerLawAbove(nine, -1).fitted);

    // No spread: every value the same.
    f = fitPowerLaw(std::vector<double>(20, 3.0));
    EXPECT_FALSE(f.fitted);
    EXPECT_TRUE(contains(f.why, "no spread")) << f.why;

    // Fitted, but a tail of fewer than 50: said so.
    f = fitPowerLawAbove(powerLawSample(2.0, 1.0, 30, 3), 1.0);
    ASSERT_TRUE(f.fitted);
    EXPECT_TRUE(contains(f.note, "means little")) << f.note;
}

TEST(EventStats, ComplementaryCdfOfAHandSample) {
    const Ccdf c = complementaryCdf({3, 1, 2, 2, NAN});
    EXPECT_EQ(c.x, (std::vector<double>{1, 2, 3}));
    EXPECT_EQ(c.p, (std::vector<double>{1, 0.75, 0.25}));
    EXPECT_TRUE(complementaryCdf({}).x.empty());
}

TEST(EventStats, WaitingTimesAndTheirSummaryOfAHandList) {
    const std::vector<double> w = waitingTimes({5, 1, 3, 3, 10, NAN});
    EXPECT_EQ(w, (std::vector<double>{2, 0, 2, 5}));
    const SampleSummary s = summarize(w);
    EXPECT_EQ(s.n, 4u);
    EXPECT_DOUBLE_EQ(s.mean, 2.25);
    EXPECT_DOUBLE_EQ(s.median, 2.0);
    EXPECT_EQ(summarize({4, 1, 9}).median, 4);
    EXPECT_TRUE(waitingTimes({7}).empty());
    EXPECT_TRUE(std::isnan(summarize({}).mean));
}

TEST(EventStats, RateIsEventsPerUnitLoadOverTheRunsThatCoveredIt) {
    // Two runs: f/f0 1 to 2, and 1 to 1.5 (failed earlier). Bins [1, 1.5) and [1.5, 2].
    const std::vector<RateBin> r = eventRate({1.1, 1.2, 1.6, 2.0, 2.5, NAN}, {{1.0, 2.0}, {1.0, 1.5}}, 2);
    ASSERT_EQ(r.size(), 2u);
    EXPECT_DOUBLE_EQ(r[0].from, 1.0);
    EXPECT_DOUBLE_EQ(r[0].to, 1.5);
    EXPECT_EQ(r[0].events, 2u);
    EXPECT_DOUBLE_EQ(r[0].exposure, 1.0); // both runs, 0.5 each
    EXPECT_DOUBLE_EQ(r[0].rate, 2.0);
    EXPECT_EQ(r[1].events, 2u); // 1.6 and the upper edge 2.0; 2.5 is outside every run
    EXPECT_DOUBLE_EQ(r[1].exposure, 0.5);
    EXPECT_DOUBLE_EQ(r[1].rate, 4.0);
    EXPECT_TRUE(eventRate({1.0}, {}, 3).empty());
}

} // namespace
} // namespace gs
