#include "precursors.h"

#include "params_check.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace gs {

namespace {

constexpr double kStateVersion = 1;
constexpr std::size_t kHeader = 7;  // version, threshold, recovery, window, M_max, last t, active
constexpr std::size_t kRecord = 13; // fields of Precursor
constexpr std::size_t kRow = 6;     // fields of PrecursorRow

const double kNaN = std::numeric_limits<double>::quiet_NaN();

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void putRecord(std::vector<double>& s, const Precursor& r) {
    for (double v : {r.t_start, r.t_min, r.t_end, r.f_over_f0, r.sliding_before, r.sliding_min, r.sliding_max_before,
                     r.drop_fraction, r.ekin_peak, r.t_ekin_peak, r.stiffness_min, r.ttest_max})
        s.push_back(v);
    s.push_back(r.complete ? 1 : 0);
}

Precursor getRecord(const double* s) {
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
    r.complete = s[12] != 0;
    return r;
}

} // namespace

PrecursorDetector::PrecursorDetector(const PrecursorParams& params)
    : params_(params), max_so_far_(-std::numeric_limits<double>::infinity()), last_t_(kNaN) {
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

PrecursorEvent PrecursorDetector::feed(const PrecursorRow& row) {
    PrecursorEvent ev;
    if (!std::isfinite(row.t) || !std::isfinite(row.sliding)) return ev;
    last_t_ = row.t;
    if (row.sliding > max_so_far_) max_so_far_ = row.sliding;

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
    const double need = params_.threshold * max_so_far_;
    std::size_t peak = recent_.size();
    for (std::size_t k = recent_.size() - 1; k-- > 0;) {
        const double drop = recent_[k].sliding - row.sliding;
        if (drop > 0 && drop >= need) {
            peak = k;
            break;
        }
    }
    if (peak == recent_.size()) return ev;
    while (peak > 0 && recent_[peak - 1].sliding > recent_[peak].sliding) --peak;
    const double p = recent_[peak].sliding;

    Precursor& r = record_;
    r = Precursor{};
    r.t_start = r.t_min = recent_[peak].t;
    r.f_over_f0 = recent_[peak].f_over_f0;
    r.sliding_before = r.sliding_min = p;
    r.sliding_max_before = max_so_far_;
    r.ekin_peak = r.t_ekin_peak = r.stiffness_min = r.ttest_max = kNaN;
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
    std::vector<double> s{kStateVersion, params_.threshold, params_.recovery, params_.window,
                          max_so_far_,   last_t_,           active_ ? 1.0 : 0.0};
    putRecord(s, record_);
    s.push_back(static_cast<double>(recent_.size()));
    for (const PrecursorRow& r : recent_)
        for (double v : {r.t, r.f_over_f0, r.sliding, r.ekin, r.stiffness, r.ttest}) s.push_back(v);
    return s;
}

void PrecursorDetector::restore(const std::vector<double>& s) {
    auto bad = [](const std::string& why) {
        throw std::invalid_argument("precursor detector state: " + why);
    };
    if (s.size() < kHeader + kRecord + 1) bad("too short (" + std::to_string(s.size()) + " values)");
    if (s[0] != kStateVersion) bad("unknown version " + std::to_string(s[0]));
    if (!sameBits(s[1], params_.threshold) || !sameBits(s[2], params_.recovery) || !sameBits(s[3], params_.window)) {
        std::ostringstream m;
        m << "saved with threshold " << s[1] << ", recovery " << s[2] << ", window " << s[3]
          << "; this detector has " << params_.threshold << ", " << params_.recovery << ", " << params_.window;
        bad(m.str());
    }
    const double rows = s[kHeader + kRecord];
    if (!(rows >= 0) || rows != std::floor(rows) || s.size() != kHeader + kRecord + 1 + kRow * rows)
        bad("row count " + std::to_string(rows) + " does not match the size " + std::to_string(s.size()));
    max_so_far_ = s[4];
    last_t_ = s[5];
    active_ = s[6] != 0;
    record_ = getRecord(s.data() + kHeader);
    recent_.clear();
    for (const double* q = s.data() + kHeader + kRecord + 1; q != s.data() + s.size(); q += kRow)
        recent_.push_back({q[0], q[1], q[2], q[3], q[4], q[5]});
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
