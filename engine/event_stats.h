// Statistics of events (docs/analyses.md, "Event statistics"): pure functions of samples of
// numbers, with no knowledge of files or pictures. `grainscope events --stats` and the plot
// figures event-sizes, waiting-times and event-rate apply them to the precursor tables of one
// or several run files.
//
// Power law (continuous, Clauset, Shalizi & Newman, SIAM Review 51, 661 (2009)): the samples
// x_i >= x_min of a sample x > 0 are taken as drawn from p(x) = (alpha-1)/x_min (x/x_min)^-alpha.
//   alpha      the maximum-likelihood exponent, alpha = 1 + n_tail / sum ln(x_i / x_min) over
//              the tail x_i >= x_min; standard error (alpha - 1) / sqrt(n_tail).
//   ks         the Kolmogorov-Smirnov distance between the tail's empirical CDF S and the
//              fitted one F(x) = 1 - (x/x_min)^(1-alpha): sup |S - F|, taken on both sides of
//              every step of S (ties, as in counts, are one step).
//   x_min      given, or chosen among the distinct sample values as the one whose fit has the
//              smallest ks, among those that leave at least `min_tail` samples in the tail
//              (ties of ks: the smaller x_min, the larger tail).
//   refused    (fitted = false, `why` says it plainly) when fewer than `min_tail` samples are
//              at or above x_min, or the tail holds a single distinct value (no spread).
//   caution    (fitted, `note` says so) a tail of fewer than kPowerLawFewTail samples: the
//              exponent then means little (Clauset et al., Sec. 3).
// Samples that are not finite or not > 0 take no part; `dropped` counts them.
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace gs {

inline constexpr std::size_t kPowerLawMinTail = 10; // the smallest tail fitted
inline constexpr std::size_t kPowerLawFewTail = 50; // below this a fit carries a caution

struct PowerLawFit {
    bool fitted = false;
    std::string why;          // not fitted: why, in plain words
    std::string note;         // fitted: a caution ("" when none)
    std::size_t n = 0;        // the samples used (finite and > 0)
    std::size_t dropped = 0;  // the samples left out (not finite, or <= 0)
    std::size_t n_tail = 0;   // the samples >= x_min (fitted)
    double x_min = std::numeric_limits<double>::quiet_NaN();
    double alpha = std::numeric_limits<double>::quiet_NaN();
    double alpha_err = std::numeric_limits<double>::quiet_NaN(); // (alpha - 1) / sqrt(n_tail)
    double ks = std::numeric_limits<double>::quiet_NaN();
};

// x_min chosen by the Kolmogorov-Smirnov distance. min_tail >= 2.
PowerLawFit fitPowerLaw(const std::vector<double>& x, std::size_t min_tail = kPowerLawMinTail);
// x_min given (> 0 and finite; else refused with the reason).
PowerLawFit fitPowerLawAbove(const std::vector<double>& x, double x_min, std::size_t min_tail = kPowerLawMinTail);

// The complementary CDF of a sample: its distinct values x ascending and p = P(X >= x), the
// fraction of the sample at or above each. Non-finite values take no part.
struct Ccdf {
    std::vector<double> x, p;
};
Ccdf complementaryCdf(const std::vector<double>& x);

// The waiting times of one run: its event times sorted, and the differences of successive
// ones (n - 1 of them; zero where two events start together). Non-finite times take no part.
std::vector<double> waitingTimes(std::vector<double> starts);

// The mean and the median of the finite values of a sample (NaN for none).
struct SampleSummary {
    std::size_t n = 0;
    double mean = std::numeric_limits<double>::quiet_NaN();
    double median = std::numeric_limits<double>::quiet_NaN();
};
SampleSummary summarize(const std::vector<double>& x);

// The event rate against the load. Each run covered the loads [from, to] (f/f0); the events
// happened at loads `at`. The loads of all runs, [min from, max to], are cut into `bins`
// equal bins; in each, events = the events at loads in it (the last bin includes its upper
// edge), exposure = the sum over runs of the length of the bin they covered, and
// rate = events / exposure: events per unit f/f0 per run (NaN where no run covered the bin).
// Events at a non-finite load, or outside [min from, max to], take no part; so do spans
// that are not finite or have to < from. No span (or bins = 0): no bins.
struct LoadSpan {
    double from = 0, to = 0;
};
struct RateBin {
    double from = 0, to = 0;
    std::size_t events = 0;
    double exposure = 0; // [f/f0 x runs]
    double rate = 0;     // events per unit f/f0 per run
};
std::vector<RateBin> eventRate(const std::vector<double>& at, const std::vector<LoadSpan>& spans, std::size_t bins);

} // namespace gs
