// Precursors (paper Sec. 4): events during the loading where the number of sliding contacts
// M_s plunges by at least a fraction of the largest M_s reached before, then recovers.
// Two rules (PrecursorRule, [events] rule; docs/analyses.md, "The precursor rule"):
//   averaged (the default) the detector is fed M_s averaged over fixed cells of the run's
//              time, [k cell, (k+1) cell), every step of the cell counted once
//              (PrecursorCells; the precursor watch feeds it every step's count), so the
//              list does not depend on how often the series is sampled. A drop must also
//              exceed `significance` times the noise of the cell means (below), and no event
//              starts before friction has taken hold (M_max >= min_sliding * M).
//   paper      the detector is fed the regular series rows (instantaneous M_s every
//              output.sample_interval), no noise floor, no start-up rule: the counts of the
//              paper and of grainscope before the averaged rule.
// The drop logic is the same for both, on the rows it is fed (cells or series rows):
//   M_max      the largest M_s of all rows fed so far.
//   qualifying while no event is open, on each row (M_s now): the latest earlier row q among
//              the rows of the last `window` time (t_q >= t - window) that came after the end
//              of the previous event (the row that ended it included) with
//              M_s(q) - M_s now > 0 and M_s(q) - M_s now >= need, where
//              need = threshold * M_max (paper), max(threshold * M_max, significance * sigma)
//              (averaged) with sigma the noise below; (every row after q is then lower).
//   noise      (averaged) sigma = max(kappa, 0.1) * sqrt(L), L the median M_s of the window's
//              rows before this one (the level it would fall from). kappa: 1.4826 * the
//              median absolute deviation of d = (m_k - m_{k-5}) / sqrt(L) over the last
//              `noise_cells` rows seen while no event was open, since friction took hold
//              (the change of M_s over 5 cells, about an event's fall, scaled as counting
//              noise so that it follows M_s through the loading's rise; the deviation from
//              the median takes the trend out). 0.1: on biaxial_small's plateau before the
//              maximum of M_s kappa is 0.107; a window where M_s barely moved says little.
//              No event before the first whole window.
//   start-up   (averaged) no event is confirmed while M_max < min_sliding * M (M, the contacts
//              of the row; NaN: not checked).
//   onset      (paper) from q back over the rows of strictly rising M_s that lead to it
//              (within the same rows); (averaged) the latest row before this one, not before
//              q, whose M_s is at least L - sigma (within the noise of the level M_s fell
//              from: on a noisy plateau the first high that qualifies can lie far before the
//              plunge). The top of the plunge: row r, P = M_s(r).
//   confirmed  the first row for which a qualifying row exists: the event starts (reported
//              then, with t_start = t_r, in the past).
//   minimum    the lowest M_s from the onset on (the first row reaching it): t_min.
//   ended      on the first row after confirmation with M_s >= M_min + recovery (P - M_min):
//              M_s has regained the fraction `recovery` of the drop. t_end = that row's time.
//              A drop that resumes before this happens deepens the same event.
//   finish()   closes an open event at the last row's time with complete = false (call it at
//              failure or at the end of the series).
// A cell's time is its centre. Extremes of ekin, stiffness and ttest are taken over the rows
// from t_start to t_end (inclusive), skipping NaN (stiffness and ttest may be absent: NaN when
// no row had one); a cell's ekin is the instantaneous value just after the cell.
#pragma once

#include <cmath>
#include <cstdint>
#include <deque>
#include <limits>
#include <optional>
#include <vector>

namespace gs {

enum class PrecursorRule { Averaged, Paper };

// Checked by validate(const PrecursorParams&) (params_check.h), the one place of their ranges.
struct PrecursorParams {
    PrecursorRule rule = PrecursorRule::Averaged;
    double threshold = 0.10; // smallest drop P - M_s, as a fraction of M_max, in (0, 1)
    double recovery = 0.5;   // fraction of the drop P - M_min to regain that ends the event, in (0, 1]
    double window = 1.0;     // [time] how far back the onset is looked for (> 0; infinity: no limit)
    // The averaged rule only (docs/analyses.md, "The precursor rule", for their calibration):
    double cell = 0.01;         // [time] the cells over which M_s is averaged (> 0)
    double significance = 8;    // the drop must exceed this many sigma (>= 0; 0: no noise floor)
    double noise_cells = 200;   // cells of the trailing window that sigma is measured on (>= 10, whole)
    double min_sliding = 0.01;  // no event while M_max < min_sliding * M, in [0, 1)
};

// One row as the detector reads it: a series row (paper) or a cell (averaged). NaN allowed
// for ekin, stiffness, ttest and contacts.
struct PrecursorRow {
    double t = 0, f_over_f0 = 0, sliding = 0, ekin = 0, stiffness = 0, ttest = 0;
    double contacts = std::numeric_limits<double>::quiet_NaN(); // M (the start-up rule)
};

// The cell [k width, (k+1) width) that holds time t: k.
inline std::int64_t cellIndex(double t, double width) { return static_cast<std::int64_t>(std::floor(t / width)); }

// M_s averaged over the fixed cells [k width, (k+1) width) of the run's time: samples (each
// step's count online, or series rows offline for files recorded before the cells) are added
// in time order; a sample past the open cell closes it first. The cell's row takes the state
// values given at its closing (those of its first sample after the cell).
class PrecursorCells {
public:
    explicit PrecursorCells(double width);
    bool closes(double t) const { return n_ > 0 && cellOf(t) != cell_; }
    PrecursorRow close(double f_over_f0, double ekin, double contacts);
    void add(double t, double sliding);
    void clear() { n_ = 0, sum_ = 0; }
    bool open() const { return n_ > 0; }
    double width() const { return width_; }
    std::vector<double> save() const { return {static_cast<double>(cell_), sum_, static_cast<double>(n_)}; }
    void restore(const double* s) { cell_ = static_cast<std::int64_t>(s[0]), sum_ = s[1], n_ = static_cast<std::int64_t>(s[2]); }

private:
    std::int64_t cellOf(double t) const { return cellIndex(t, width_); }
    double width_;
    std::int64_t cell_ = 0;
    double sum_ = 0;
    std::int64_t n_ = 0;
};

// The cells of a series of (t, sliding) samples with their state values (offline, files
// without /events/cells): each row's M_s is one sample.
std::vector<PrecursorRow> cellsOfRows(const std::vector<PrecursorRow>& rows, double width);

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
    double noise = 0;         // sigma when confirmed (averaged rule; NaN for the paper rule)
    double need = 0;          // the drop it had to exceed (threshold * M_max, or the noise floor)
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
    double sigma() const; // kappa of the averaged rule (NaN before 10 residuals)

    PrecursorParams params_;
    double max_so_far_;               // M_max
    double last_t_;                   // NaN before the first row
    bool active_ = false;
    Precursor record_;
    std::deque<PrecursorRow> recent_; // rows that may hold the onset (idle only)
    std::deque<double> residuals_;    // the last noise_cells residuals (averaged rule, idle rows)
    double kappa_;                    // the smallest kappa of a whole window so far (NaN: none yet)
};

// The detector fed all rows, then finish(): the Ended records and the open one, if any.
std::vector<Precursor> detectPrecursors(const std::vector<PrecursorRow>& rows, const PrecursorParams& params = {});

} // namespace gs
