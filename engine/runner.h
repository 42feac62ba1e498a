// Runs a simulation to its stop condition and tells observers what happened.
// Observers read; they never change the simulation (the recorder, the progress
// line and later the renderer plug in here without the engine knowing about
// files or pixels).
#pragma once

#include "observables.h"
#include "simulation.h"

#include <atomic>
#include <limits>
#include <vector>

namespace gs {

class Observer {
public:
    virtual ~Observer() = default;
    // A series row (every output.sample_interval).
    virtual void onSample(const Simulation&, const Sample&) {}
    // A snapshot moment (every output.snapshot_interval, and at the end).
    virtual void onSnapshot(const Simulation&) {}
    // The protocol entered a new phase (state already in the new phase).
    virtual void onPhase(const Simulation&, Phase) {}
    // The failure strain was crossed.
    virtual void onFailure(const Simulation&) {}
    // Every kTickSteps steps, after every other notification of that step (its row, snapshot
    // and events): cheap bookkeeping such as a progress line, or a periodic checkpoint, which
    // taken here holds the state between two steps with all output of the first written.
    virtual void onTick(const Simulation&) {}
};

constexpr std::int64_t kTickSteps = 128;

enum class StopReason { Done, Until, Interrupted };

struct RunControl {
    Real until = std::numeric_limits<Real>::infinity(); // stop once time >= until
    const std::atomic<bool>* interrupt = nullptr;        // polled between steps
};

// Steps between series rows and between snapshots (0 = none until the end).
std::int64_t sampleEvery(const Simulation& sim);
std::int64_t snapshotEvery(const Simulation& sim);

// Runs until the scene's stop condition, `until` or an interrupt. Samples at step 0
// of a fresh run are the caller's business (see sampleNow). A NumericalError
// propagates to the caller.
StopReason run(Simulation& sim, const std::vector<Observer*>& observers, const RunControl& control);

// Emits a series row now and resets the per-row transition counters.
void sampleNow(Simulation& sim, const std::vector<Observer*>& observers);

} // namespace gs
