// Precursors (paper Sec. 4): events during the loading where the number of sliding contacts
// M_s plunges by at least a fraction of the largest M_s reached before, then recovers.
// Detected online from the series rows (PrecursorDetector) or offline from a whole series
// (detectPrecursors, the same detector fed every row). Only rows of the loading phase are
// meant to be fed: the caller filters them (preparation rows have no friction, M_s = 0).
//
// The rule, exactly (docs/analyses.md):
//   M_max      the largest M_s of all rows fed so far.
//   qualifying while no event is open, on each row (M_s now): the latest earlier row q among
//              the rows of the last `window` time (t_q >= t - window) that came after the end
//              of the previous event (the row that ended it included) with
//              M_s(q) - M_s now > 0 and M_s(q) - M_s now >= threshold * M_max
//              (every row after q is then lower than M_s(q)).
//   onset      from q back over the rows of strictly rising M_s that lead to it (within the
//              same rows): the top of the plunge, row r, P = M_s(r).
//   confirmed  the first row for which a qualifying row exists: the event starts (reported
//              then, with t_start = t_r, in the past).
//   minimum    the lowest M_s from the onset on (the first row reaching it): t_min.
//   ended      on the first row after confirmation with M_s >= M_min + recovery (P - M_min):
//              M_s has regained the fraction `recovery` of the drop. t_end = that row's time.
//              A drop that resumes before this happens deepens the same event.
//   finish()   closes an open event at the last row's time with complete = false (call it at
//              failure or at the end of the series).
// Extremes of ekin, stiffness and ttest are taken over the rows from t_start to t_end
// (inclusive), skipping NaN (stiffness and ttest may be absent: NaN when no row had one).
#pragma once

#include <deque>
#include <optional>
#include <vector>

namespace gs {

// Checked by validate(const PrecursorParams&) (params_check.h), the one place of their ranges.
struct PrecursorParams {
    double threshold = 0.10; // smallest drop P - M_s, as a fraction of M_max, in (0, 1)
    double recovery = 0.5;   // fraction of the drop P - M_min to regain that ends the event, in (0, 1]
    double window = 1.0;     // [time] how far back the onset is looked for (> 0; infinity: no limit)
};

// One series row as the detector reads it (NaN allowed for stiffness and ttest).
struct PrecursorRow {
    double t = 0, f_over_f0 = 0, sliding = 0, ekin = 0, stiffness = 0, ttest = 0;
};

struct Precursor {
    double t_start = 0, t_min = 0, t_end = 0;
    double f_over_f0 = 0;          // at t_start
    double sliding_before = 0;     // M_s at t_start (P)
    double sliding_min = 0;        // M_min, at t_min
    double sliding_max_before = 0; // M_max when the event was confirmed (the threshold's reference)
    double drop_fraction = 0;      // (sliding_before - sliding_min) / sliding_max_before
    double ekin_peak = 0, t_ekin_peak = 0;
    double stiffness_min = 0; // NaN when no row in the event had a stiffness
    double ttest_max = 0;     // NaN when no row in the event had a t-test
    bool complete = false;    // false: closed by finish() before M_s recovered
};

struct PrecursorEvent {
    enum class Kind { None, Started, Ended };
    Kind kind = Kind::None;
    Precursor record; // Started: the record so far (t_end = this row); Ended: the full record
};

class PrecursorDetector {
public:
    // Throws ModelError (a std::invalid_argument, params_check.h) for parameters out of range.
    explicit PrecursorDetector(const PrecursorParams& params = {});

    // Rows in time order. Rows with a non-finite t or sliding are ignored. At most one event
    // per row: an event never starts and ends on the same row.
    PrecursorEvent feed(const PrecursorRow& row);

    // Closes an open event (complete = false, t_end = the last row's time) and returns it;
    // the onset search then restarts with the next row.
    std::optional<Precursor> finish();

    bool active() const { return active_; }
    const Precursor& current() const { return record_; } // the open event (when active())
    const PrecursorParams& params() const { return params_; }

    // The whole state as a small vector (for checkpoints): restoring it into a detector made
    // with the same parameters continues bit-identically. restore() throws
    // std::invalid_argument for a malformed vector or other parameters.
    std::vector<double> save() const;
    void restore(const std::vector<double>& state);

private:
    void include(const PrecursorRow& row);

    PrecursorParams params_;
    double max_so_far_;               // M_max
    double last_t_;                   // NaN before the first row
    bool active_ = false;
    Precursor record_;
    std::deque<PrecursorRow> recent_; // rows that may hold the onset (idle only)
};

// The detector fed all rows, then finish(): the Ended records and the open one, if any.
std::vector<Precursor> detectPrecursors(const std::vector<PrecursorRow>& rows, const PrecursorParams& params = {});

} // namespace gs
