// /checkpoint: the complete state, enough to continue bit-identically, in two slots
// (/checkpoint/a, /checkpoint/b) written in turn. A slot is marked incomplete before it is
// overwritten and complete once all of it has reached the file, so a kill at any moment
// leaves at least one complete checkpoint: the newest complete slot is the checkpoint.
#pragma once

#include "h5.h"
#include "engine/state.h"

#include <cstdint>
#include <functional>
#include <limits>
#include <string>

namespace gs {

// What ties a checkpoint to the rest of the run file: everything written after it
// (series rows beyond series_rows, snapshots and events of later steps) is cut off by resume.
struct CheckpointInfo {
    std::int64_t series_rows = 0;  // rows of /series at the moment of the checkpoint
    std::int64_t steps_run = 0;    // time steps of all segments up to it
    double wall_seconds = 0;       // wall time of all segments up to it
    std::int64_t sequence = 0;     // 1, 2, 3, ... in the order written
};

// Writes the state into the slot not holding the newest complete checkpoint, flushing the
// file so that the slot is complete on disk when this returns. Returns the sequence number.
// `extra` writes more into the slot group (the recorder's trigger state) before it is
// marked complete.
std::int64_t writeCheckpoint(hid_t file, const State& s, CheckpointInfo info = {},
                             const std::function<void(hid_t slot)>& extra = {});

// "checkpoint/a" or "checkpoint/b": the newest complete slot; throws h5::H5Error (naming
// what is wrong) when there is none.
std::string newestCheckpoint(hid_t file);
// Whether there is one (false before the first is whole); throws when a slot is damaged.
bool hasCompleteCheckpoint(hid_t file);

// What `info` shows of the newest complete checkpoint: its time and, for periodic scenes,
// the box (NaN when the slot holds no periodic box). Throws like newestCheckpoint.
struct CheckpointSummary {
    double time = 0;
    double box_lx = std::numeric_limits<double>::quiet_NaN(), box_ly = std::numeric_limits<double>::quiet_NaN();
};
CheckpointSummary readCheckpointSummary(hid_t file);

// Reads the newest complete checkpoint (throws h5::H5Error when there is none or it is damaged).
// `extra` reads what writeCheckpoint's extra wrote (given the slot group).
State readCheckpoint(hid_t file, CheckpointInfo* info = nullptr, const std::function<void(hid_t slot)>& extra = {});

} // namespace gs
