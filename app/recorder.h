// The HDF5 run file (layout in docs/run-file.md): root attributes, /scene,
// /series, /snapshots, /events and /checkpoint. The recorder is an observer: it
// reads the simulation and never changes it.
#pragma once

#include "h5.h"
#include "params.h"
#include "runner.h"

#include <chrono>
#include <memory>
#include <string>

namespace gs {

class Recorder : public Observer {
public:
    // A new run file; fails at once (before any simulation) when it cannot be written.
    static std::unique_ptr<Recorder> create(const std::string& path, const SceneParams& scene);
    // An existing run file, to append to (resume).
    static std::unique_ptr<Recorder> append(const std::string& path);

    void onSample(const Simulation& sim, const Sample& s) override;
    void onSnapshot(const Simulation& sim) override;
    void onPhase(const Simulation& sim, Phase phase) override;
    void onFailure(const Simulation& sim) override;

    void writeSnapshot(const Simulation& sim);
    void writeCheckpoint(const Simulation& sim);
    // Adds this segment's wall time and steps to the root attributes and flushes.
    void finishSegment(double wall_seconds, std::int64_t steps, const std::string& stop);
    void flush();

    hid_t file() const { return file_.get(); }
    const std::string& path() const { return path_; }
    // Wall-clock seconds between checkpoints written during a run.
    double checkpoint_every = 60.0;

private:
    Recorder(std::string path, h5::Handle file);

    std::string path_;
    h5::Handle file_;
    h5::Handle series_group_;
    std::unique_ptr<h5::Series> series_;
    std::chrono::steady_clock::time_point last_checkpoint_;
};

// Snapshot group name: the step, zero-padded to 10 digits.
std::string snapshotName(std::int64_t step);

} // namespace gs
