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

std::int64_t denseEvery(const Simulation& sim) {
    return std::max<std::int64_t>(1, std::llround(denseInterval(sim.params().output) / sim.dt()));
}

void sampleNow(Simulation& sim, const std::vector<Observer*>& observers, bool regular) {
    Needs needs = 0;
    bool wanted = regular;
    std::vector<char> told(observers.size(), regular ? 1 : 0);
    for (std::size_t k = 0; k < observers.size(); ++k) {
        if (!regular && observers[k]->wantsDense(sim)) told[k] = 1;
        if (told[k]) needs |= observers[k]->needs();
        wanted = wanted || told[k];
    }
    if (!wanted) return; // a dense row nobody wants: not measured, the row counters go on
    Sample s = measure(sim, needs, /*workers=*/true);
    s.regular = regular;
    s.dense = regular ? 0 : 1;
    for (std::size_t k = 0; k < observers.size(); ++k)
        if (told[k]) observers[k]->onSample(sim, s);
    sim.resetSampleTransitions();
}

StopReason run(Simulation& sim, const std::vector<Observer*>& observers, const RunControl& control) {
    const std::int64_t every = sampleEvery(sim);
    const std::int64_t snap = snapshotEvery(sim);
    bool dense_wanted = false;
    for (Observer* o : observers) dense_wanted = dense_wanted || o->mayWantDense();
    const std::int64_t dense = dense_wanted ? denseEvery(sim) : 0;
    std::vector<std::pair<Observer*, std::int64_t>> periodic;
    for (Observer* o : observers)
        if (const std::int64_t e = o->stepEvery(sim); e > 0) periodic.emplace_back(o, e);
    while (!sim.done()) {
        if (sim.state().time >= control.until - Real(0.5) * sim.dt()) return StopReason::Until;
        if (control.interrupt && control.interrupt->load(std::memory_order_relaxed))
            return StopReason::Interrupted;
        const Phase before = sim.state().protocol.phase;
        const bool failed_before = sim.state().protocol.failed;
        sim.step();
        const State& st = sim.state();
        // Every phase entered, also those a zero-length stage skipped within one step.
        if (st.protocol.phase != before && before == Phase::Fire) // FIRE goes straight to loading
            for (Observer* o : observers) o->onPhase(sim, st.protocol.phase);
        else if (st.protocol.phase != before && before != Phase::Free)
            for (int ph = static_cast<int>(before) + 1; ph <= static_cast<int>(st.protocol.phase); ++ph)
                for (Observer* o : observers) o->onPhase(sim, static_cast<Phase>(ph));
        if (st.protocol.failed && !failed_before)
            for (Observer* o : observers) o->onFailure(sim);
        if (st.step % every == 0 || sim.done()) sampleNow(sim, observers);
        else if (dense > 0 && st.step % dense == 0) sampleNow(sim, observers, /*regular=*/false);
        if (snap > 0 && st.step % snap == 0 && !sim.done())
            for (Observer* o : observers) o->onSnapshot(sim);
        for (const auto& [o, e] : periodic)
            if (st.step % e == 0) o->onEvery(sim);
        // Last: everything of this step has been told, so a checkpoint taken here is whole.
        if (st.step % kTickSteps == 0)
            for (Observer* o : observers) o->onTick(sim);
    }
    return StopReason::Done;
}

} // namespace gs
