#include "event_stats.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

namespace gs {

namespace {

std::string num(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

std::string values(std::size_t n) { return std::to_string(n) + (n == 1 ? " value" : " values"); }

// The usable samples (finite, > 0), sorted ascending; `dropped` counts the others.
std::vector<double> usable(const std::vector<double>& x, std::size_t& dropped) {
    std::vector<double> v;
    v.reserve(x.size());
    for (double e : x)
        if (std::isfinite(e) && e > 0) v.push_back(e);
    dropped = x.size() - v.size();
    std::sort(v.begin(), v.end());
    return v;
}

std::string leftOut(std::size_t dropped) {
    return dropped ? "; " + std::to_string(dropped) + " left out (not finite, or <= 0)" : "";
}

// The fit of the tail sorted[first..] (every value >= x_min): alpha and the KS distance.
// False when the tail has no spread (every value equal to x_min: the sum of logs is zero).
bool fitTail(const std::vector<double>& sorted, std::size_t first, double x_min, double& alpha, double& ks) {
    const std::size_t m = sorted.size() - first;
    double logs = 0;
    for (std::size_t k = first; k < sorted.size(); ++k) logs += std::log(sorted[k] / x_min);
    if (!(logs > 0)) return false;
    alpha = 1 + static_cast<double>(m) / logs;
    ks = 0;
    // Each distinct value v, samples [i, j): S(v-) = i/m, S(v) = j/m.
    for (std::size_t i = first; i < sorted.size();) {
        std::size_t j = i;
        while (j < sorted.size() && sorted[j] == sorted[i]) ++j;
        const double f = 1 - std::pow(sorted[i] / x_min, 1 - alpha);
        const double below = static_cast<double>(i - first) / m, at = static_cast<double>(j - first) / m;
        ks = std::max({ks, std::fabs(f - below), std::fabs(f - at)});
        i = j;
    }
    return true;
}

void finish(PowerLawFit& r, std::size_t m, double x_min, double alpha, double ks) {
    r.fitted = true;
    r.n_tail = m;
    r.x_min = x_min;
    r.alpha = alpha;
    r.alpha_err = (alpha - 1) / std::sqrt(static_cast<double>(m));
    r.ks = ks;
    if (m < kPowerLawFewTail)
        r.note = "a tail of " + values(m) + " (fewer than " + std::to_string(kPowerLawFewTail) +
                 "): the exponent means little (Clauset et al. 2009)";
}

} // namespace

PowerLawFit fitPowerLaw(const std::vector<double>& x, std::size_t min_tail) {
    min_tail = std::max<std::size_t>(min_tail, 2);
    PowerLawFit r;
    const std::vector<double> v = usable(x, r.dropped);
    r.n = v.size();
    if (v.size() < min_tail) {
        r.why = "only " + values(v.size()) + leftOut(r.dropped) + ": a fit needs at least " +
                std::to_string(min_tail) + " in its tail";
        return r;
    }
    double best_ks = INFINITY, best_alpha = 0;
    std::size_t best = v.size();
    for (std::size_t i = 0; i + min_tail <= v.size(); ++i) {
        if (i > 0 && v[i] == v[i - 1]) continue; // one candidate per distinct value
        double alpha = 0, ks = 0;
        if (!fitTail(v, i, v[i], alpha, ks)) continue;
        if (ks < best_ks) best_ks = ks, best_alpha = alpha, best = i;
    }
    if (best == v.size()) {
        r.why = "every tail of at least " + values(min_tail) + " holds a single value (" + num(v.back()) +
                "): no spread to fit";
        return r;
    }
    finish(r, v.size() - best, v[best], best_alpha, best_ks);
    return r;
}

PowerLawFit fitPowerLawAbove(const std::vector<double>& x, double x_min, std::size_t min_tail) {
    min_tail = std::max<std::size_t>(min_tail, 2);
    PowerLawFit r;
    const std::vector<double> v = usable(x, r.dropped);
    r.n = v.size();
    if (!(std::isfinite(x_min) && x_min > 0)) {
        r.why = "x_min = " + num(x_min) + " is not a finite number > 0";
        return r;
    }
    const std::size_t first = static_cast<std::size_t>(std::lower_bound(v.begin(), v.end(), x_min) - v.begin());
    const std::size_t m = v.size() - first;
    if (m < min_tail) {
        r.why = "only " + values(m) + " at or above x_min = " + num(x_min) + leftOut(r.dropped) +
                ": a fit needs at least " + std::to_string(min_tail);
        return r;
    }
    double alpha = 0, ks = 0;
    if (!fitTail(v, first, x_min, alpha, ks)) {
        r.why = "the " + values(m) + " at or above x_min = " + num(x_min) + " all equal it: no spread to fit";
        return r;
    }
    finish(r, m, x_min, alpha, ks);
    return r;
}

Ccdf complementaryCdf(const std::vector<double>& x) {
    std::vector<double> v;
    for (double e : x)
        if (std::isfinite(e)) v.push_back(e);
    std::sort(v.begin(), v.end());
    Ccdf c;
    const double n = static_cast<double>(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
        if (i > 0 && v[i] == v[i - 1]) continue;
        c.x.push_back(v[i]);
        c.p.push_back(static_cast<double>(v.size() - i) / n);
    }
    return c;
}

std::vector<double> waitingTimes(std::vector<double> starts) {
    starts.erase(std::remove_if(starts.begin(), starts.end(), [](double t) { return !std::isfinite(t); }),
                 starts.end());
    std::sort(starts.begin(), starts.end());
    std::vector<double> w;
    for (std::size_t k = 1; k < starts.size(); ++k) w.push_back(starts[k] - starts[k - 1]);
    return w;
}

SampleSummary summarize(const std::vector<double>& x) {
    std::vector<double> v;
    for (double e : x)
        if (std::isfinite(e)) v.push_back(e);
    SampleSummary s;
    s.n = v.size();
    if (v.empty()) return s;
    std::sort(v.begin(), v.end());
    s.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
    const std::size_t h = v.size() / 2;
    s.median = v.size() % 2 ? v[h] : (v[h - 1] + v[h]) / 2;
    return s;
}

std::vector<RateBin> eventRate(const std::vector<double>& at, const std::vector<LoadSpan>& spans, std::size_t bins) {
    double lo = INFINITY, hi = -INFINITY;
    for (const LoadSpan& s : spans)
        if (std::isfinite(s.from) && std::isfinite(s.to) && s.to >= s.from) lo = std::min(lo, s.from), hi = std::max(hi, s.to);
    if (!(hi >= lo) || bins == 0) return {};
    const double width = (hi - lo) / static_cast<double>(bins);
    std::vector<RateBin> out(bins);
    for (std::size_t b = 0; b < bins; ++b) {
        out[b].from = lo + width * static_cast<double>(b);
        out[b].to = b + 1 == bins ? hi : lo + width * static_cast<double>(b + 1);
        for (const LoadSpan& s : spans)
            if (std::isfinite(s.from) && std::isfinite(s.to) && s.to >= s.from)
                out[b].exposure += std::max(0.0, std::min(s.to, out[b].to) - std::max(s.from, out[b].from));
    }
    for (double f : at) {
        if (!(f >= lo && f <= hi)) continue;
        std::size_t b = width > 0 ? static_cast<std::size_t>((f - lo) / width) : 0;
        b = std::min(b, bins - 1);
        // Round-off at an edge: the bin whose [from, to) holds f.
        while (b > 0 && f < out[b].from) --b;
        while (b + 1 < bins && f >= out[b + 1].from) ++b;
        ++out[b].events;
    }
    for (RateBin& r : out)
        r.rate = r.exposure > 0 ? static_cast<double>(r.events) / r.exposure
                                : std::numeric_limits<double>::quiet_NaN();
    return out;
}

} // namespace gs
