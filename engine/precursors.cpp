#include "precursors.h"

#include "params_check.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace gs {

namespace {

// State vectors: version 2 (this one) and 1 (paper rule only, before the averaged rule).
constexpr double kStateVersion = 2;
constexpr std::size_t kHeader = 13;  // version, rule, 7 parameters, M_max, last t, active, kappa
constexpr std::size_t kRecord = 15;  // fields of Precursor
constexpr std::size_t kRow = 7;      // fields of PrecursorRow
constexpr std::size_t kHeader1 = 7, kRecord1 = 13, kRow1 = 6; // version 1
constexpr std::size_t kMinResiduals = 10;
constexpr std::size_t kNoiseLag = 5; // cells (docs/analyses.md)
// The least kappa: the change of the per-step-averaged M_s over 5 cells on biaxial_small's
// plateau before the maximum of M_s, 0.107 sqrt(M_s) (docs/analyses.md).
constexpr double kKappaFloor = 0.1;

const double kNaN = std::numeric_limits<double>::quiet_NaN();

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

double ruleCode(PrecursorRule r) { return r == PrecursorRule::Paper ? 1 : 0; }

void putRecord(std::vector<double>& s, const Precursor& r) {
    for (double v : {r.t_start, r.t_min, r.t_end, r.f_over_f0, r.sliding_before, r.sliding_min, r.sliding_max_before,
                     r.drop_fraction, r.ekin_peak, r.t_ekin_peak, r.stiffness_min, r.ttest_max, r.noise, r.need})
        s.push_back(v);
    s.push_back(r.complete ? 1 : 0);
}

// `wide`: version 2 (noise and need before complete).
Precursor getRecord(const double* s, bool wide) {
    Precursor r;
    r.t_start = s[0];
    r.t_min = s[1];
    r.t_end = s[2];
    r.f_over_f0 = s[3];
    r.sliding_before = s[4];
    r.sliding_min = s[5];
    r.sliding_max_before = s[6];
    r.drop_fraction = s[7];
    r.ekin_peak = s[8];
    r.t_ekin_peak = s[9];
    r.stiffness_min = s[10];
    r.ttest_max = s[11];
    r.noise = wide ? s[12] : kNaN;
    r.need = wide ? s[13] : kNaN;
    r.complete = s[wide ? 14 : 12] != 0;
    return r;
}

} // namespace

PrecursorCells::PrecursorCells(double width) : width_(width) {
    if (!(width > 0) || !std::isfinite(width))
        throw std::invalid_argument("precursor cells: the width must be > 0 and finite");
}

PrecursorRow PrecursorCells::close(double f_over_f0, double ekin, double contacts) {
    PrecursorRow r;
    r.t = (static_cast<double>(cell_) + 0.5) * width_;
    r.f_over_f0 = f_over_f0;
    r.sliding = n_ > 0 ? sum_ / static_cast<double>(n_) : kNaN;
    r.ekin = ekin;
    r.stiffness = r.ttest = kNaN;
    r.contacts = contacts;
    n_ = 0;
    sum_ = 0;
    return r;
}

void PrecursorCells::add(double t, double sliding) {
    if (n_ == 0) cell_ = cellOf(t);
    sum_ += sliding;
    ++n_;
}

std::vector<PrecursorRow> cellsOfRows(const std::vector<PrecursorRow>& rows, double width) {
    PrecursorCells cells(width);
    std::vector<PrecursorRow> out;
    for (const PrecursorRow& r : rows) {
        if (!std::isfinite(r.t) || !std::isfinite(r.sliding)) continue;
        if (cells.closes(r.t)) out.push_back(cells.close(r.f_over_f0, r.ekin, r.contacts));
        cells.add(r.t, r.sliding);
    }
    return out; // the last cell is still open: it is not a whole cell
}

PrecursorDetector::PrecursorDetector(const PrecursorParams& params)
    : params_(params), max_so_far_(-std::numeric_limits<double>::infinity()), last_t_(kNaN), kappa_(kNaN) {
    validate(params); // the ranges of params_check.cpp, the scene file's too
}

// The event's extremes with one more row.
void PrecursorDetector::include(const PrecursorRow& row) {
    Precursor& r = record_;
    if (row.sliding < r.sliding_min) {
        r.sliding_min = row.sliding;
        r.t_min = row.t;
    }
    r.drop_fraction = (r.sliding_before - r.sliding_min) / r.sliding_max_before;
    if (std::isfinite(row.ekin) && (std::isnan(r.ekin_peak) || row.ekin > r.ekin_peak)) {
        r.ekin_peak = row.ekin;
        r.t_ekin_peak = row.t;
    }
    if (!std::isnan(row.stiffness) && (std::isnan(r.stiffness_min) || row.stiffness < r.stiffness_min))
        r.stiffness_min = row.stiffness;
    if (!std::isnan(row.ttest) && (std::isnan(r.ttest_max) || row.ttest > r.ttest_max)) r.ttest_max = row.ttest;
    r.t_end = row.t;
}

double PrecursorDetector::sigma() const {
    if (residuals_.size() < kMinResiduals) return kNaN;
    std::vector<double> d(residuals_.begin(), residuals_.end());
    auto median = [](std::vector<double>& v) {
        const std::size_t h = v.size() / 2;
        std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h), v.end());
        double m = v[h];
        if (v.size() % 2 == 0) m = (m + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h))) / 2;
        return m;
    };
    const double mid = median(d);
    for (double& x : d) x = std::fabs(x - mid);
    return 1.482602218505602 * median(d);
}

PrecursorEvent PrecursorDetector::feed(const PrecursorRow& row) {
    PrecursorEvent ev;
    if (!std::isfinite(row.t) || !std::isfinite(row.sliding)) return ev;
    last_t_ = row.t;
    if (row.sliding > max_so_far_) max_so_far_ = row.sliding;
    const bool averaged = params_.rule == PrecursorRule::Averaged;
    if (active_) {
        include(row);
        const Precursor& r = record_;
        if (row.sliding >= r.sliding_min + params_.recovery * (r.sliding_before - r.sliding_min)) {
            record_.complete = true;
            active_ = false;
            recent_.assign(1, row); // the onset search restarts at the row that ended the event
            ev.kind = PrecursorEvent::Kind::Ended;
            ev.record = record_;
        }
        return ev;
    }

    recent_.push_back(row);
    while (recent_.front().t < row.t - params_.window) recent_.pop_front(); // keeps the current row
    // The latest row from which M_s has fallen by the threshold (every row after it is lower),
    // then back up the rise that led to it: the onset is the top of the plunge.
    double need = params_.threshold * max_so_far_;
    double noise = kNaN;
    double level = kNaN; // the median M_s of the window's rows before this one
    if (averaged) {
        if (recent_.size() < 2) return ev;
        std::vector<double> earlier;
        for (std::size_t k = 0; k + 1 < recent_.size(); ++k) earlier.push_back(recent_[k].sliding);
        const std::size_t h = earlier.size() / 2;
        std::nth_element(earlier.begin(), earlier.begin() + static_cast<std::ptrdiff_t>(h), earlier.end());
        level = earlier[h];
        // Not before friction has taken hold (neither an event nor the noise), nor before the
        // noise is known.
        if (std::isfinite(row.contacts) && max_so_far_ < params_.min_sliding * row.contacts) return ev;
        // The noise: the change of M_s over kNoiseLag cells (about an event's fall), scaled as
        // counting noise (sqrt(M_s)); the median absolute deviation takes the trend out.
        const double scale = std::sqrt(std::max(1.0, level));
        if (recent_.size() > kNoiseLag) {
            residuals_.push_back((row.sliding - recent_[recent_.size() - 1 - kNoiseLag].sliding) / scale);
            while (residuals_.size() > static_cast<std::size_t>(params_.noise_cells)) residuals_.pop_front();
        }
        // Measured on a whole window of residuals since friction took hold.
        if (residuals_.size() >= static_cast<std::size_t>(params_.noise_cells)) kappa_ = sigma();
        // Never below kKappaFloor: a window where M_s barely moved (early in the loading) says
        // little about how far it can stray.
        noise = std::max(kappa_, kKappaFloor) * scale;
        if (std::isnan(noise)) return ev;
        need = std::max(need, params_.significance * noise);
    }
    std::size_t peak = recent_.size();
    for (std::size_t k = recent_.size() - 1; k-- > 0;) {
        const double drop = recent_[k].sliding - row.sliding;
        if (drop > 0 && drop >= need) {
            peak = k;
            break;
        }
    }
    if (peak == recent_.size()) return ev;
    if (averaged) {
        // The top of the plunge on a noisy plateau: the latest row before this one within the
        // noise of the level M_s fell from (the median of the rows up to q), not the first
        // noisy high that qualified.
        std::vector<double> upto;
        for (std::size_t k = 0; k <= peak; ++k) upto.push_back(recent_[k].sliding);
        const std::size_t h = upto.size() / 2;
        std::nth_element(upto.begin(), upto.begin() + static_cast<std::ptrdiff_t>(h), upto.end());
        const double from = upto[h];
        for (std::size_t k = recent_.size() - 1; k-- > 0;)
            if (recent_[k].sliding >= from - noise) {
                peak = std::max(peak, k);
                break;
            }
    } else {
        while (peak > 0 && recent_[peak - 1].sliding > recent_[peak].sliding) --peak;
    }
    const double p = recent_[peak].sliding;

    Precursor& r = record_;
    r = Precursor{};
    r.t_start = r.t_min = recent_[peak].t;
    r.f_over_f0 = recent_[peak].f_over_f0;
    r.sliding_before = r.sliding_min = p;
    r.sliding_max_before = max_so_far_;
    r.ekin_peak = r.t_ekin_peak = r.stiffness_min = r.ttest_max = kNaN;
    r.noise = noise;
    r.need = need;
    r.complete = false;
    for (std::size_t k = peak; k < recent_.size(); ++k) include(recent_[k]);
    recent_.clear();
    active_ = true;
    ev.kind = PrecursorEvent::Kind::Started;
    ev.record = record_;
    return ev;
}

std::optional<Precursor> PrecursorDetector::finish() {
    if (!active_) return std::nullopt;
    active_ = false;
    record_.t_end = last_t_;
    record_.complete = false;
    recent_.clear();
    return record_;
}

std::vector<double> PrecursorDetector::save() const {
    std::vector<double> s{kStateVersion,       ruleCode(params_.rule), params_.threshold,    params_.recovery,
                          params_.window,      params_.cell,           params_.significance, params_.noise_cells,
                          params_.min_sliding, max_so_far_,            last_t_,              active_ ? 1.0 : 0.0,
                          kappa_};
    putRecord(s, record_);
    s.push_back(static_cast<double>(recent_.size()));
    for (const PrecursorRow& r : recent_)
        for (double v : {r.t, r.f_over_f0, r.sliding, r.ekin, r.stiffness, r.ttest, r.contacts}) s.push_back(v);
    s.push_back(static_cast<double>(residuals_.size()));
    s.insert(s.end(), residuals_.begin(), residuals_.end());
    return s;
}

void PrecursorDetector::restore(const std::vector<double>& s) {
    auto bad = [](const std::string& why) {
        throw std::invalid_argument("precursor detector state: " + why);
    };
    if (s.empty()) bad("empty");
    const bool v1 = s[0] == 1;
    if (!v1 && s[0] != kStateVersion) bad("unknown version " + std::to_string(s[0]));
    const std::size_t header = v1 ? kHeader1 : kHeader, record = v1 ? kRecord1 : kRecord, width = v1 ? kRow1 : kRow;
    if (s.size() < header + record + 1) bad("too short (" + std::to_string(s.size()) + " values)");
    // The parameters it was saved with: version 1 is the paper rule with threshold, recovery, window.
    const double rule = v1 ? ruleCode(PrecursorRule::Paper) : s[1];
    const double* p = s.data() + (v1 ? 1 : 2);
    bool same = sameBits(rule, ruleCode(params_.rule)) && sameBits(p[0], params_.threshold) &&
                sameBits(p[1], params_.recovery) && sameBits(p[2], params_.window);
    if (!v1)
        same = same && sameBits(p[3], params_.cell) && sameBits(p[4], params_.significance) &&
               sameBits(p[5], params_.noise_cells) && sameBits(p[6], params_.min_sliding);
    if (!same) {
        std::ostringstream m;
        m << "saved with rule " << (rule == 1 ? "paper" : "averaged") << ", threshold " << p[0] << ", recovery " << p[1]
          << ", window " << p[2];
        if (!v1) m << ", cell " << p[3] << ", significance " << p[4] << ", noise_cells " << p[5] << ", min_sliding " << p[6];
        m << "; this detector has rule " << (params_.rule == PrecursorRule::Paper ? "paper" : "averaged") << ", threshold "
          << params_.threshold << ", recovery " << params_.recovery << ", window " << params_.window;
        if (!v1) m << ", cell " << params_.cell << ", significance " << params_.significance << ", noise_cells "
                   << params_.noise_cells << ", min_sliding " << params_.min_sliding;
        if (v1) m << " (a file recorded before events.rule existed used the paper rule)";
        bad(m.str());
    }
    const std::size_t at_rows = header + record;
    const double rows = s[at_rows];
    const std::size_t after_rows = at_rows + 1 + static_cast<std::size_t>(rows >= 0 ? rows : 0) * width;
    const bool rows_ok = rows >= 0 && rows == std::floor(rows) && s.size() >= after_rows;
    const std::size_t diffs = v1 || !rows_ok || s.size() <= after_rows ? 0 : static_cast<std::size_t>(s[after_rows]);
    const std::size_t expected = v1 ? after_rows : after_rows + 1 + diffs;
    if (!rows_ok || s.size() != expected)
        bad("row count " + std::to_string(rows) + " does not match the size " + std::to_string(s.size()));
    const double* h = s.data() + (v1 ? 4 : 9);
    max_so_far_ = h[0];
    last_t_ = h[1];
    active_ = h[2] != 0;
    kappa_ = v1 ? kNaN : h[3];
    record_ = getRecord(s.data() + header, !v1);
    recent_.clear();
    for (const double* q = s.data() + at_rows + 1; q != s.data() + after_rows; q += width)
        recent_.push_back({q[0], q[1], q[2], q[3], q[4], q[5], v1 ? kNaN : q[6]});
    residuals_.assign(s.begin() + static_cast<std::ptrdiff_t>(expected - diffs), s.end());
}

std::vector<Precursor> detectPrecursors(const std::vector<PrecursorRow>& rows, const PrecursorParams& params) {
    PrecursorDetector d(params);
    std::vector<Precursor> out;
    for (const PrecursorRow& r : rows)
        if (PrecursorEvent e = d.feed(r); e.kind == PrecursorEvent::Kind::Ended) out.push_back(e.record);
    if (auto open = d.finish()) out.push_back(*open);
    return out;
}

} // namespace gs
