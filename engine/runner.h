// Runs a simulation to its stop condition and tells observers what happened.
// Observers read; they never change the simulation (the recorder, the precursor
// watch, the progress line, the render observer and the console plug in here without
// the engine knowing about files or pixels; docs/architecture.md).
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
    // The quantities this observer reads from a row (observables.h); a row computes the
    // union of what its observers need, nothing more.
    virtual Needs needs() const { return 0; }
    // Whether it may want the extra rows of the dense interval (output.dense_interval)
    // between the regular ones during this run, and whether it wants the one due now (a
    // dense row nobody wants is not measured); those reach onSample with Sample::regular ==
    // false. The answer must depend on the state and the observer's own state only, so that
    // a resumed run measures the same rows.
    virtual bool mayWantDense() const { return false; }
    virtual bool wantsDense(const Simulation&) const { return false; }
    // A series row (every output.sample_interval, and every dense interval for those who want it).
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
    // Every stepEvery() steps (0 = never), after the row and snapshot of the step and before
    // onTick: a renderer's frames.
    virtual std::int64_t stepEvery(const Simulation&) const { return 0; }
    virtual void onEvery(const Simulation&) {}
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
// Steps between the dense rows of the trigger (output.dense_interval), at least 1.
std::int64_t denseEvery(const Simulation& sim);

// Runs until the scene's stop condition, `until` or an interrupt. Samples at step 0
// of a fresh run are the caller's business (see sampleNow). A NumericalError
// propagates to the caller.
StopReason run(Simulation& sim, const std::vector<Observer*>& observers, const RunControl& control);

// Emits a series row now (regular unless told) and resets the per-row transition counters.
void sampleNow(Simulation& sim, const std::vector<Observer*>& observers, bool regular = true);

} // namespace gs
