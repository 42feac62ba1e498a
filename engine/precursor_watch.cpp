#include "precursor_watch.h"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace gs {

namespace {
// save(): this marker, the open cell's three values, then the detector's state (which
// begins with its version, 1 or 2).
constexpr double kWatchMarker = 1000;
} // namespace

PrecursorWatch::PrecursorWatch(const PrecursorParams& params)
    : detector_(params), cells_(params.cell), last_row_t_(std::numeric_limits<double>::quiet_NaN()) {}

void PrecursorWatch::subscribe(PrecursorSubscriber& s) {
    if (std::find(subscribers_.begin(), subscribers_.end(), &s) == subscribers_.end()) subscribers_.push_back(&s);
}

void PrecursorWatch::unsubscribe(PrecursorSubscriber& s) {
    subscribers_.erase(std::remove(subscribers_.begin(), subscribers_.end(), &s), subscribers_.end());
}

Needs PrecursorWatch::needs() const { return averaged() ? kQState : kQState | kQContacts | kQEkin; }

void PrecursorWatch::onSample(const Simulation& sim, const Sample& s) {
    observe(s, sim.state().protocol.phase, sim.state().protocol.failed);
}

std::int64_t PrecursorWatch::stepEvery(const Simulation&) const { return averaged() ? 1 : 0; }

void PrecursorWatch::onEvery(const Simulation& sim) {
    const State& st = sim.state();
    if (!averaged() || st.protocol.phase != Phase::Loading) return;
    if (st.protocol.failed) {
        failureSeen();
        return;
    }
    const double t = st.time;
    if (states_) states_->step(sim);
    if (cells_.closes(t)) {
        const Sample m = measure(sim, kQState | kQContacts | kQEkin);
        feed(cells_.close(m.f_over_f0, m.ekin, m.contacts));
    }
    cells_.add(t, static_cast<double>(sim.slidingPairs()));
}

void PrecursorWatch::observeCell(const PrecursorRow& cell) { feed(cell); }

void PrecursorWatch::feed(const PrecursorRow& row) {
    if (averaged())
        for (PrecursorSubscriber* sub : subscribers_) sub->onPrecursorCell(row);
    const PrecursorEvent e = detector_.feed(row);
    if (e.kind == PrecursorEvent::Kind::Started) {
        if (states_) states_->started(e.record);
        for (PrecursorSubscriber* sub : subscribers_) sub->onPrecursorStart(e.record);
    } else if (e.kind == PrecursorEvent::Kind::Ended)
        endEvent(e.record, PrecursorClose::Recovered);
}

void PrecursorWatch::failureSeen() {
    cells_.clear();
    if (auto open = detector_.finish()) endEvent(*open, PrecursorClose::Failure);
}

void PrecursorWatch::observe(const Sample& s, Phase phase, bool failed) {
    if (!s.regular) return;
    last_row_t_ = s.t;
    if (averaged()) return; // the cells feed the detector (onEvery, observeCell)
    if (failed) { // no more rows for the detector: an open event ends here
        failureSeen();
        return;
    }
    if (phase != Phase::Loading) return;
    feed({s.t, s.f_over_f0, s.sliding, s.ekin, s.stiffness, s.ttest, s.contacts});
}

void PrecursorWatch::close() {
    if (auto open = detector_.finish()) endEvent(*open, PrecursorClose::End);
}

void PrecursorWatch::reset() {
    detector_ = PrecursorDetector(detector_.params());
    cells_.clear();
    last_row_t_ = std::numeric_limits<double>::quiet_NaN();
    if (states_) states_->clear();
}

void PrecursorWatch::endEvent(const Precursor& record, PrecursorClose how) {
    EventState onset, peak;
    if (states_) states_->ended(record, onset, peak);
    for (PrecursorSubscriber* sub : subscribers_) sub->onPrecursorEnd(record, how);
    if (!peak.empty())
        for (PrecursorSubscriber* sub : subscribers_) sub->onPrecursorStates(record, onset, peak);
}

void PrecursorWatch::captureStates(bool on) {
    if (!on) states_.reset();
    else if (averaged() && !states_) states_ = std::make_unique<EventStates>(detector_.params().cell);
}

std::vector<double> PrecursorWatch::saveStates() const { return states_ ? states_->save() : std::vector<double>{}; }

void PrecursorWatch::restoreStates(const std::vector<double>& state) {
    if (!states_) return;
    if (state.empty())
        states_->clear();
    else
        states_->restore(state);
}

std::vector<double> PrecursorWatch::save() const {
    std::vector<double> s{kWatchMarker};
    const std::vector<double> c = cells_.save();
    s.insert(s.end(), c.begin(), c.end());
    const std::vector<double> d = detector_.save();
    s.insert(s.end(), d.begin(), d.end());
    return s;
}

void PrecursorWatch::restore(const std::vector<double>& state) {
    // The marker and the open cell (cell, sum, count) first; a detector state alone (a
    // checkpoint from before the cells, beginning with its version) has no open cell.
    if (!state.empty() && state[0] == kWatchMarker) {
        if (state.size() < 4) throw std::invalid_argument("precursor watch state: too short");
        detector_.restore(std::vector<double>(state.begin() + 4, state.end()));
        cells_.restore(state.data() + 1);
    } else {
        detector_.restore(state);
        cells_.clear();
    }
}

} // namespace gs
