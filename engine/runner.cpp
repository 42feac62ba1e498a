#include "runner.h"

#include <algorithm>
#include <cmath>

namespace gs {

std::int64_t sampleEvery(const Simulation& sim) {
    return std::max<std::int64_t>(1, std::llround(sim.params().output.sample_interval / sim.dt()));
}

// A whole number of sample intervals, so that every snapshot has its series row.
std::int64_t snapshotEvery(const Simulation& sim) {
    const Real s = sim.params().output.snapshot_interval;
    if (s <= 0) return 0;
    const std::int64_t every = sampleEvery(sim);
    return every * std::max<std::int64_t>(1, std::llround(s / (every * sim.dt())));
}

void sampleNow(Simulation& sim, const std::vector<Observer*>& observers) {
    const Sample s = measure(sim);
    for (Observer* o : observers) o->onSample(sim, s);
    sim.mutableState().transitions_sample.fill(0);
}

StopReason run(Simulation& sim, const std::vector<Observer*>& observers, const RunControl& control) {
    const std::int64_t every = sampleEvery(sim);
    const std::int64_t snap = snapshotEvery(sim);
    while (!sim.done()) {
        if (sim.state().time >= control.until - Real(0.5) * sim.dt()) return StopReason::Until;
        if (control.interrupt && control.interrupt->load(std::memory_order_relaxed))
            return StopReason::Interrupted;
        const Phase before = sim.state().protocol.phase;
        const bool failed_before = sim.state().protocol.failed;
        sim.step();
        const State& st = sim.state();
        // Every phase entered, also those a zero-length stage skipped within one step.
        if (st.protocol.phase != before && before != Phase::Free)
            for (int ph = static_cast<int>(before) + 1; ph <= static_cast<int>(st.protocol.phase); ++ph)
                for (Observer* o : observers) o->onPhase(sim, static_cast<Phase>(ph));
        if (st.protocol.failed && !failed_before)
            for (Observer* o : observers) o->onFailure(sim);
        if (st.step % every == 0 || sim.done()) sampleNow(sim, observers);
        if (snap > 0 && st.step % snap == 0 && !sim.done())
            for (Observer* o : observers) o->onSnapshot(sim);
        // Last: everything of this step has been told, so a checkpoint taken here is whole.
        if (st.step % kTickSteps == 0)
            for (Observer* o : observers) o->onTick(sim);
    }
    return StopReason::Done;
}

} // namespace gs
