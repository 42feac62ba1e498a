// One precursor watch per run (the trigger, kept apart from its writers): an observer that
// feeds the detector (precursors.h) the rows it is meant to see, and tells its subscribers
// (the recorder, the renderer, the console) when a precursor starts and when it ends. The
// rule lives in PrecursorDetector; which rows reach it, and when an open event is closed,
// live here, once:
//   averaged  every step of the loading phase before failure adds its M_s
//             (Simulation::slidingPairs) to the cell of its time (PrecursorCells, width
//             events.cell); the first step past a cell closes it, with f/f0, E_kin and M of
//             that step (one measure() a cell), tells the subscribers (onPrecursorCell: the
//             recorder writes /events/cells) and feeds the detector. No series row is fed:
//             the list does not depend on output.sample_interval or the dense rows.
//   paper     the regular rows (not the dense ones) of the loading phase, before failure.
//   failure   (averaged) the first step after failure, (paper) the first regular row after
//             failure, closes an open event (complete = false), as `grainscope events`
//             closes it at the last cell or row before failure; an open cell is dropped.
//   close()   the run reached its stop condition: an open event is closed (complete = false).
// The watch must hear of a row before its subscribers do: it goes first among the run's
// observers (a subscriber that handles the row itself then sees the event of that row).
// It knows Samples, the phase and the failure, never files or pixels; its whole state is
// the detector's and the open cell's (save/restore), and, when it catches states
// (captureStates: the recorder asks for them), each event's onset and peak state
// (event_states.h; saveStates/restoreStates), given out by onPrecursorStates.
#pragma once

#include "event_states.h"
#include "precursors.h"
#include "runner.h"

#include <memory>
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
    // A cell closed (averaged rule), before the detector reads it.
    virtual void onPrecursorCell(const PrecursorRow&) {}
    // The whole record (complete only when how == Recovered).
    virtual void onPrecursorEnd(const Precursor& record, PrecursorClose how) = 0;
    // Just after onPrecursorEnd, when the watch catches states (captureStates) and caught
    // them: the packing just before the onset and at the E_kin peak (event_states.h).
    virtual void onPrecursorStates(const Precursor&, const EventState& /*onset*/, const EventState& /*peak*/) {}
};

class PrecursorWatch : public Observer {
public:
    // Throws ModelError (params_check.h) for parameters out of range.
    explicit PrecursorWatch(const PrecursorParams& params);

    // Subscribers are told in the order they subscribed; each must outlive its subscription.
    void subscribe(PrecursorSubscriber& s);
    void unsubscribe(PrecursorSubscriber& s);

    // Paper rule: M_s and E_kin of the rows (the stiffness and the t-test only when someone
    // else measures them). Averaged: the rows' times only, the cells measure for themselves.
    Needs needs() const override;
    void onSample(const Simulation& sim, const Sample& s) override;
    // Averaged rule: every step (the cells).
    std::int64_t stepEvery(const Simulation&) const override;
    void onEvery(const Simulation& sim) override;
    // The same for a row that does not come from a running simulation (a replay of recorded
    // rows: the paper rule's input; for the averaged rule only its time is noted).
    void observe(const Sample& s, Phase phase, bool failed);
    // A replay of a recorded cell (averaged rule): as if it had just closed.
    void observeCell(const PrecursorRow& cell);
    // The run reached its stop condition: an open event ends (PrecursorClose::End).
    void close();
    // Back to a fresh detector, as at the start of a run.
    void reset();

    bool averaged() const { return detector_.params().rule == PrecursorRule::Averaged; }
    bool active() const { return detector_.active(); }
    const Precursor& current() const { return detector_.current(); } // the open event (when active())
    const PrecursorParams& params() const { return detector_.params(); }
    // The time of the last regular row observed (NaN before the first): a subscriber can check
    // that the watch heard of a row before it did.
    double lastRowTime() const { return last_row_t_; }

    // The detector's state and the open cell's (PrecursorDetector::save/restore: a detector
    // state alone is one saved before the cells; std::invalid_argument for a bad one).
    std::vector<double> save() const;
    void restore(const std::vector<double>& state);

    // Averaged rule, on a running simulation: catch each event's onset and peak states
    // (event_states.h) and give them to the subscribers. Their state is saved apart (it is
    // large: a few copies of the packing): saveStates/restoreStates, empty when not caught.
    void captureStates(bool on = true); // off: the states caught so far are dropped
    bool capturesStates() const { return states_ != nullptr; }
    std::vector<double> saveStates() const;
    void restoreStates(const std::vector<double>& state);

private:
    void endEvent(const Precursor& record, PrecursorClose how);
    void feed(const PrecursorRow& row);
    void failureSeen();

    PrecursorDetector detector_;
    PrecursorCells cells_;
    std::vector<PrecursorSubscriber*> subscribers_;
    double last_row_t_;
    std::unique_ptr<EventStates> states_; // null: no states caught
};

} // namespace gs
