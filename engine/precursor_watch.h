// One precursor watch per run (the trigger, kept apart from its writers): an observer that
// feeds the detector (precursors.h) the rows it is meant to see, and tells its subscribers
// (the recorder, the renderer, the console) when a precursor starts and when it ends. The
// rule lives in PrecursorDetector; which rows reach it, and when an open event is closed,
// live here, once:
//   fed       the regular rows (not the dense ones) of the loading phase, before failure.
//   failure   the first regular row after failure closes an open event (complete = false),
//             as `grainscope events` closes it at the last row before failure.
//   close()   the run reached its stop condition: an open event is closed (complete = false).
// The watch must hear of a row before its subscribers do: it goes first among the run's
// observers (a subscriber that handles the row itself then sees the event of that row).
// It knows Samples, the phase and the failure, never files or pixels; its whole state is
// the detector's (save/restore).
#pragma once

#include "precursors.h"
#include "runner.h"

#include <vector>

namespace gs {

// How an event ended.
enum class PrecursorClose {
    Recovered, // M_s regained the fraction `recovery` of the drop (complete = true)
    Failure,   // closed open at the first regular row after failure
    End,       // closed open when the run reached its stop condition (close())
};

class PrecursorSubscriber {
public:
    virtual ~PrecursorSubscriber() = default;
    // Confirmed on the row just fed: the record so far (t_end = that row's time).
    virtual void onPrecursorStart(const Precursor& so_far) = 0;
    // The whole record (complete only when how == Recovered).
    virtual void onPrecursorEnd(const Precursor& record, PrecursorClose how) = 0;
};

class PrecursorWatch : public Observer {
public:
    // Throws ModelError (params_check.h) for parameters out of range.
    explicit PrecursorWatch(const PrecursorParams& params);

    // Subscribers are told in the order they subscribed; each must outlive its subscription.
    void subscribe(PrecursorSubscriber& s);
    void unsubscribe(PrecursorSubscriber& s);

    // M_s and E_kin (the stiffness and the t-test only when someone else measures them).
    Needs needs() const override { return kQState | kQContacts | kQEkin; }
    void onSample(const Simulation& sim, const Sample& s) override;
    // The same for a row that does not come from a running simulation (a replay of recorded rows).
    void observe(const Sample& s, Phase phase, bool failed);
    // The run reached its stop condition: an open event ends (PrecursorClose::End).
    void close();
    // Back to a fresh detector, as at the start of a run.
    void reset();

    bool active() const { return detector_.active(); }
    const Precursor& current() const { return detector_.current(); } // the open event (when active())
    const PrecursorParams& params() const { return detector_.params(); }
    // The time of the last regular row observed (NaN before the first): a subscriber can check
    // that the watch heard of a row before it did.
    double lastRowTime() const { return last_row_t_; }

    // The detector's state (PrecursorDetector::save/restore; std::invalid_argument for a bad one).
    std::vector<double> save() const { return detector_.save(); }
    void restore(const std::vector<double>& state) { detector_.restore(state); }

private:
    void endEvent(const Precursor& record, PrecursorClose how);

    PrecursorDetector detector_;
    std::vector<PrecursorSubscriber*> subscribers_;
    double last_row_t_;
};

} // namespace gs
