// The HDF5 run file (layout in docs/run-file.md): root attributes, /scene,
// /series, /snapshots, /events and /checkpoint. The recorder is an observer: it
// reads the simulation and never changes it.
//
// Crash consistency: a checkpoint is taken only between steps, after every row, snapshot
// and event of the step has been written, and records how many series rows exist. Resume
// cuts the file back to its newest complete checkpoint (rows, snapshots and events written
// after it are removed), so a run killed at any moment and resumed equals a run that never
// stopped. The file is locked (FileLock) while a recorder writes it.
#pragma once

#include "checkpoint.h"
#include "file_lock.h"
#include "h5.h"
#include "snapshot.h"
#include "engine/params.h"
#include "engine/runner.h"

#include "engine/precursors.h"
#include "scene/scene_params.h"
#include "engine/precursor_watch.h"

#include <chrono>
#include <deque>
#include <memory>
#include <limits>
#include <string>

namespace gs {

// Where a recorder stands in its file, with its trigger's whole state: what `grainscope
// step`'s `mark` keeps in memory and `rewind` returns to (Recorder::rewind cuts the file back).
struct RecorderMark {
    std::int64_t step = 0;
    double t = 0;
    std::int64_t series_rows = 0, precursor_rows = 0, cell_rows = 0;
    SceneParams scene;
    std::vector<double> detector; // PrecursorWatch::save (empty without the trigger)
    std::vector<double> states;   // PrecursorWatch::saveStates
    std::deque<Sample> held_rows;
    std::deque<SnapshotData> held_snaps;
    double keep_from = 0, keep_until = 0, last_written_t = 0;
    TransitionCounts written_totals{};
    std::int64_t direct_snapshot_step = -1;
};

// Whether a run of this scene watches for precursors (events.precursors on a biaxial scene):
// then it has one PrecursorWatch, and its recorder keeps the trigger (the held rows and
// snapshots, /events/precursors). makePrecursorWatch gives that watch, or null.
bool watchesPrecursors(const SceneParams& scene);
std::unique_ptr<PrecursorWatch> makePrecursorWatch(const SceneParams& scene);

class Recorder : public Observer, private PrecursorSubscriber {
public:
    // A new run file; fails at once (before any simulation) when it cannot be written or
    // another process is writing it (LockError, h5::H5Error).
    static std::unique_ptr<Recorder> create(const std::string& path, const SceneParams& scene);
    // An existing run file, locked and opened for writing; nothing is changed until
    // rollBack(). Throws LockError or h5::H5Error.
    static std::unique_ptr<Recorder> open(const std::string& path);
    // The same with the lock already held (resume checks the file read-only under it first).
    static std::unique_ptr<Recorder> open(const std::string& path, FileLock&& lock);
    // Removes what was written after the checkpoint `info` (of the state at `step`, time `t`): series
    // rows beyond info.series_rows, snapshots and events of later steps; the root totals
    // steps_run and wall_seconds go back to the checkpoint's. Then appending may start.
    void rollBack(const CheckpointInfo& info, std::int64_t step, double t);
    // The scene of an opened file (create() sets it itself): which columns, the trigger.
    void setScene(const SceneParams& scene);
    // The run's precursor watch, whose events the recorder writes and whose state its
    // checkpoints and marks hold; needed (before restoreTrigger or the first row) when the
    // scene watches for precursors. The recorder subscribes; the watch must outlive it, and
    // must hear of each row before the recorder does (std::logic_error otherwise). With
    // events.states (the scene set before) the watch catches each event's states, written
    // to /event_states.
    void setWatch(PrecursorWatch& watch);
    // Reads the trigger's state from the file's newest complete checkpoint, the watch's
    // detector included.
    void restoreTriggerFromCheckpoint();
    // Parameters changed mid-run (param_changes.h): the output cadences and windows change
    // from now on, /scene is rewritten (with its checksum); the columns and the detector stay
    // (events.states turns the catching of event states on or off).
    void updateScene(const SceneParams& scene);
    const SceneParams& scene() const { return scene_; }

    // The recorder's state between two steps of `sim` (after every notification of the step).
    RecorderMark mark(const Simulation& sim) const;
    // The rows held for the trigger, not yet written (oldest first).
    const std::deque<Sample>& heldRows() const { return held_rows_; }
    // Back to a mark of this file: rows, precursor rows, snapshots and events written after
    // it are removed, the trigger's state and /scene are the mark's.
    void rewind(const RecorderMark& m);

    Needs needs() const override { return needs_; }
    bool mayWantDense() const override { return trigger_; }
    // During the loading, until the last event's window after failure has passed.
    bool wantsDense(const Simulation& sim) const override;
    void onSample(const Simulation& sim, const Sample& s) override;
    void onSnapshot(const Simulation& sim) override;
    void onPhase(const Simulation& sim, Phase phase) override;
    void onFailure(const Simulation& sim) override;
    // Between steps, after all other notifications: the periodic checkpoint.
    void onTick(const Simulation& sim) override;
    ~Recorder() override;

    // A run segment (run or resume) begins: its wall time and steps are counted from here.
    // until: the segment's --until (infinity: the scene's end), kept as the root attribute
    // segment_until while the segment runs (layout.h).
    void beginSegment(const Simulation& sim, double until = std::numeric_limits<double>::infinity());
    void writeSnapshot(const Simulation& sim);
    // The snapshot of a segment's stop, marked so (layout::snapshot::kStop): a run stopped and
    // resumed has it where the straight run has none, and the catalogue does not use it.
    void writeStopSnapshot(const Simulation& sim);
    void writeCheckpoint(const Simulation& sim);
    // Adds this segment's wall time and steps to the root attributes and flushes.
    void finishSegment(const Simulation& sim, const std::string& stop);
    // Measures every event of /events/precursors on the file's rows and snapshots and writes
    // the table again with the catalogue's columns (event_catalogue.h), as `grainscope
    // events` would: at the end of a segment, after drain(). No more rows may be appended to
    // the table in this segment (the next one starts from the detector's columns again).
    void writeCatalogue();
    // Rows and snapshots still held for the trigger are written (those it keeps). A run that
    // reached its stop condition closes its watch first (PrecursorWatch::close: an event
    // still open ends). A stop by --until, an interrupt or a numerical failure drains after
    // its checkpoint, which holds them too: resume cuts them off and continues exactly as a
    // straight run.
    void drain();
    void flush();

    bool hasCheckpoint() const { return last_checkpoint_time_ >= 0; }
    double lastCheckpointTime() const { return last_checkpoint_time_; } // of this segment's newest
    hid_t file() const { return file_.get(); }
    const std::string& path() const { return path_; }
    // Wall-clock seconds between checkpoints written during a run.
    double checkpoint_every = 60.0;

private:
    Recorder(std::string path, FileLock lock, h5::Handle file);
    void openSeries(std::size_t cut_to);
    void openPrecursors(std::size_t cut_to);
    void openCells(std::size_t cut_to); // /events/cells (the averaged rule)
    // Removes the snapshots of steps after `step`, the dense ones from `held_from` on (held
    // at that moment: written again when their turn comes), and the events after `step`.
    void cutSnapshotsAndEvents(std::int64_t step, std::int64_t held_from);
    void writeSceneText(const SceneParams& scene);
    double segmentSeconds() const;
    void writeRow(const Sample& s);
    // Writes or drops the held rows and snapshots older than `before`; true when a regular row
    // was among them.
    bool release(double before);
    bool kept(double t) const { return t >= keep_from_ && t <= keep_until_; }
    void appendPrecursor(const Precursor& p);
    void saveTrigger(hid_t slot) const;
    void restoreTrigger(hid_t slot); // the inverse, from a checkpoint slot
    PrecursorWatch& watch() const; // the watch (std::logic_error when the trigger has none)
    void onPrecursorStart(const Precursor& so_far) override;
    void onPrecursorEnd(const Precursor& record, PrecursorClose how) override;
    void onPrecursorCell(const PrecursorRow& cell) override;
    void onPrecursorStates(const Precursor& record, const EventState& onset, const EventState& peak) override;

    std::string path_;
    FileLock lock_; // released after file_ is closed (members are destroyed in reverse order)
    h5::Handle file_;
    h5::Handle series_group_;
    std::unique_ptr<h5::Series> series_;
    std::chrono::steady_clock::time_point last_checkpoint_, segment_start_;
    std::int64_t segment_step0_ = 0;
    std::int64_t steps_base_ = 0;  // steps_run of the segments before this one
    double wall_base_ = 0;         // wall_seconds of the segments before this one
    double last_checkpoint_time_ = -1; // simulated time of the newest checkpoint (-1: none)

    // What a row holds.
    SceneParams scene_;
    std::vector<std::string> columns_;
    std::vector<int> column_index_;
    Needs needs_ = kAllNeeds;
    bool has_transitions_ = true;
    TransitionCounts written_totals_{}; // cumulative transitions at the last written row
    double last_written_t_ = -std::numeric_limits<double>::infinity();
    // The trigger (precursors): rows and dense snapshots are held for output.pretrigger, then
    // written (regular rows, and dense ones inside [keep_from_, keep_until_]) or dropped.
    bool trigger_ = false;
    PrecursorWatch* watch_ = nullptr;
    std::deque<Sample> held_rows_;
    std::deque<SnapshotData> held_snaps_;
    double keep_from_ = std::numeric_limits<double>::infinity();
    double keep_until_ = -std::numeric_limits<double>::infinity();
    std::int64_t dense_snap_every_ = 0, snap_every_ = 0;
    std::int64_t direct_snapshot_step_ = -1; // a snapshot written outside the trigger at this step
    std::int64_t precursor_rows_at_checkpoint_ = 0, cell_rows_at_checkpoint_ = 0;
    h5::Handle precursor_group_;
    std::unique_ptr<h5::Series> precursors_;
    h5::Handle cell_group_;
    std::unique_ptr<h5::Series> cells_;
};

// Columns of /events/precursors, in order.
const std::vector<std::string>& precursorColumns();
std::vector<double> precursorRow(const Precursor& p);
Precursor precursorFromRow(const std::vector<double>& row); // the inverse
// Columns of /events/cells, in order, and a cell as a row of it (and back).
const std::vector<std::string>& cellColumns();
std::vector<double> cellRow(const PrecursorRow& cell);
PrecursorRow cellFromRow(const std::vector<double>& row);

// 64-bit FNV-1a of a text: the checksum of /scene (attribute scene_fnv1a).
std::uint64_t fnv1a(const std::string& text);

} // namespace gs
