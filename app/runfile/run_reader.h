// The one reader of a run file (layout: layout.h, docs/run-file.md). Every command, the
// console, film and the studies read a run file through a RunFileReader: the scene text,
// the root attributes, /series (one column or the whole table), /events (the events'
// attributes, the precursor table, any table), /snapshots (listed once per reader, one by
// step or by its list entry, the mode `grainscope modes` stored) and the checkpoint.
// Errors are h5::H5Error with the messages the readers have always given (run_file.h).
#pragma once

#include "checkpoint.h"
#include "h5.h"
#include "layout.h"
#include "snapshot.h"
#include "engine/precursors.h"
#include "engine/state.h"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace gs {

// Equal-length numeric columns, in a fixed order.
struct Table {
    std::vector<std::string> names;
    std::vector<std::vector<double>> columns; // columns[k] holds names[k]
    std::size_t rows() const { return columns.empty() ? 0 : columns.front().size(); }
    const std::vector<double>* find(const std::string& name) const; // nullptr when absent
};

// One entry of /snapshots: a group with a 10-digit name, and its attributes.
struct SnapshotInfo {
    std::string name;
    std::int64_t step = 0;
    double t = 0;
    double f_y = 0; // read only for biaxial scenes (snapshots(scene_is_biaxial)); 0 otherwise
    int phase = 0;
    bool dense = false;
    bool stop = false; // written where a segment stopped (--until, an interrupt, the end)
};

// The lowest mode of K that `grainscope modes` stored with a snapshot.
struct SnapshotMode {
    std::vector<double> vector;      // N x 3: ux, uy, R̄ ω per disk in id order
    std::vector<double> eigenvalues; // the k lowest, ascending
};

// The attributes of one group under /events (particle_damping_start, loading_start, failure).
class RunEvent {
public:
    explicit RunEvent(h5::Handle group) : g_(std::move(group)) {}
    bool has(const char* attr) const;
    double number(const char* attr) const;          // throws when absent
    double numberOr(const char* attr, double absent) const;
    std::int64_t integer(const char* attr) const;   // throws when absent

private:
    h5::Handle g_;
};

// One event's caught states (/event_states/<row>): the entry of its onset cell and its E_kin
// peak (engine/event_states.h), as snapshots without contacts; keyed by the event's t_start.
struct CaughtStates {
    std::int64_t row = 0;
    double t_start = 0, t_end = 0;
    std::optional<SnapshotData> onset, peak;
};

// What each part of a run file takes (`info`'s sizes): the bytes of its datasets, as stored
// (compressed where they are) and raw (h5::storageSize).
struct FileSizes {
    std::uint64_t file = 0; // the file's length
    h5::StorageSize series, snapshots, dense_snapshots /* of snapshots */, event_states, events, checkpoint;
    h5::StorageSize other; // datasets elsewhere (/scene)
    std::size_t snapshot_count = 0, dense_snapshot_count = 0, event_state_count = 0;
    std::uint64_t parts() const { // the stored bytes of every dataset
        return series.stored + snapshots.stored + event_states.stored + events.stored + checkpoint.stored +
               other.stored;
    }
    // The rest of the file: HDF5's metadata (object headers, chunk indexes, heaps), free
    // space, the 512-byte user block.
    std::uint64_t rest() const { return file > parts() ? file - parts() : 0; }
};

class RunFileReader {
public:
    // Opens a run file read-only (openRunFile: no lock; the file is checked to be one).
    explicit RunFileReader(const std::string& path);
    // A run file already open (the console's recording): not closed by the reader.
    RunFileReader(hid_t file, std::string path);

    hid_t file() const { return file_; }
    const std::string& path() const { return path_; }

    // /scene as text, checked against its checksum (readSceneText).
    std::string sceneText() const;

    // Root attributes (layout.h: kWallSeconds, kLastStop, ...): nullopt when absent.
    bool hasRootAttr(const char* name) const;
    std::optional<double> rootDouble(const char* name) const;
    std::optional<std::int64_t> rootInt(const char* name) const;
    std::optional<std::string> rootString(const char* name) const;

    // ---- /series ----
    bool hasColumn(const std::string& name) const;
    // nullopt when not recorded; throws "/series/<name> cannot be read: <cause>".
    std::optional<std::vector<double>> column(const std::string& name) const;
    // Empty when not recorded; errors are the HDF5 layer's own.
    std::vector<double> columnOrEmpty(const std::string& name) const;
    // The column, which must be there; errors (absent included) are the HDF5 layer's own.
    std::vector<double> requiredColumn(const std::string& name) const;
    // Every column: the recorder's in their documented order, then any others in name order,
    // cut to the rows every column has (a running grainscope may have flushed one column a
    // row ahead). Throws naming the file and the column.
    Table seriesTable() const;

    // ---- /events ----
    std::optional<RunEvent> event(const char* name) const; // nullopt when it did not happen
    bool hasEvent(const char* name) const;
    // The attribute of an event; NaN when the event or the attribute is absent.
    double eventNumber(const char* name, const char* attr) const;
    std::vector<std::string> eventNames() const; // the groups under /events, in name order
    // A table under /events (a group of equal-length one-dimensional numeric datasets, such
    // as /events/precursors); nullopt when /events/<name> does not exist or holds no dataset
    // (an event with attributes only, such as /events/failure). Throws when the group holds
    // datasets that do not form a table.
    std::optional<Table> eventTable(const std::string& name) const;
    // /events/precursors as records: nullopt when the file has no such table. Columns a
    // table lacks read as NaN (`complete` as 1); throws when one cannot be read.
    std::optional<std::vector<Precursor>> precursors() const;
    // /events/cells (the averaged rule's cells, PrecursorRow): nullopt when the file has none
    // (recorded before the averaged rule, or by the paper rule); throws when damaged.
    std::optional<std::vector<PrecursorRow>> cells() const;

    // ---- /snapshots ----
    // The snapshots (10-digit groups), sorted by step; listed once per reader. f_y is read
    // only when `with_force` (biaxial scenes).
    const std::vector<SnapshotInfo>& snapshots(bool with_force = false) const;
    // The names of every group under /snapshots, in name order (empty without the group).
    std::vector<std::string> snapshotNames() const;
    bool hasSnapshot(std::int64_t step) const;
    SnapshotData snapshot(std::int64_t step) const;
    SnapshotData snapshot(const SnapshotInfo& s) const;
    SnapshotData snapshotByName(const std::string& name) const; // a group of /snapshots
    // The stored mode of a snapshot; nullopt when `grainscope modes` stored none.
    std::optional<SnapshotMode> snapshotMode(const SnapshotInfo& s) const;

    // ---- /event_states ----
    // The states the precursor watch caught (layout::event_states), in row order; empty
    // without the group (a file recorded before them, or by the paper rule).
    std::vector<CaughtStates> eventStates() const;

    // ---- the whole file ----
    // Throws naming the first dataset whose size cannot be read (a damaged header).
    FileSizes sizes() const;

    // ---- /checkpoint ----
    bool hasCheckpoint() const; // a complete one (throws when a slot is damaged)
    CheckpointSummary checkpointSummary() const;
    State checkpoint(CheckpointInfo* info = nullptr) const;

private:
    h5::Handle owned_;
    hid_t file_ = -1;
    std::string path_;
    mutable std::optional<std::vector<SnapshotInfo>> snapshots_;
    mutable bool snapshots_with_force_ = false;
};

// /events/precursors of an open file (RunFileReader::precursors).
std::optional<std::vector<Precursor>> readPrecursorTable(hid_t file);

} // namespace gs
