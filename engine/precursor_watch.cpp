#include "precursor_watch.h"

#include <algorithm>
#include <limits>

namespace gs {

PrecursorWatch::PrecursorWatch(const PrecursorParams& params)
    : detector_(params), last_row_t_(std::numeric_limits<double>::quiet_NaN()) {}

void PrecursorWatch::subscribe(PrecursorSubscriber& s) {
    if (std::find(subscribers_.begin(), subscribers_.end(), &s) == subscribers_.end()) subscribers_.push_back(&s);
}

void PrecursorWatch::unsubscribe(PrecursorSubscriber& s) {
    subscribers_.erase(std::remove(subscribers_.begin(), subscribers_.end(), &s), subscribers_.end());
}

void PrecursorWatch::onSample(const Simulation& sim, const Sample& s) {
    observe(s, sim.state().protocol.phase, sim.state().protocol.failed);
}

void PrecursorWatch::observe(const Sample& s, Phase phase, bool failed) {
    if (!s.regular) return;
    last_row_t_ = s.t;
    if (failed) { // no more rows for the detector: an open event ends here
        if (auto open = detector_.finish()) endEvent(*open, PrecursorClose::Failure);
        return;
    }
    if (phase != Phase::Loading) return;
    const PrecursorEvent e = detector_.feed({s.t, s.f_over_f0, s.sliding, s.ekin, s.stiffness, s.ttest});
    if (e.kind == PrecursorEvent::Kind::Started)
        for (PrecursorSubscriber* sub : subscribers_) sub->onPrecursorStart(e.record);
    else if (e.kind == PrecursorEvent::Kind::Ended)
        endEvent(e.record, PrecursorClose::Recovered);
}

void PrecursorWatch::close() {
    if (auto open = detector_.finish()) endEvent(*open, PrecursorClose::End);
}

void PrecursorWatch::reset() {
    detector_ = PrecursorDetector(detector_.params());
    last_row_t_ = std::numeric_limits<double>::quiet_NaN();
}

void PrecursorWatch::endEvent(const Precursor& record, PrecursorClose how) {
    for (PrecursorSubscriber* sub : subscribers_) sub->onPrecursorEnd(record, how);
}

} // namespace gs
