// A snapshot of the state (/snapshots/<step>, docs/run-file.md): the data type, collected
// from a live simulation, written into and read from a run file. The recorder writes them,
// the readers (run_reader.h), film and the console read them.
#pragma once

#include "h5.h"
#include "engine/event_states.h"
#include "engine/simulation.h"

#include <cstdint>
#include <string>
#include <vector>

namespace gs {

// What a snapshot holds, collected from the state (disks in id order).
struct SnapshotData {
    double t = 0, f_x = 0, f_y = 0;
    std::int64_t step = 0, phase = 0;
    bool dense = false;
    std::vector<double> x, v, theta, omega, r, walls;
    std::vector<std::int64_t> contact_ij, contact_status;
    std::vector<double> contact_fn, contact_ft, contact_point, contact_normal;
    bool periodic = false;  // periodic scenes: the box (dataset `box`, absent otherwise)
    // The moving walls' velocities (v_right, v_top) where the snapshot was taken from a running
    // simulation (collectSnapshot); not stored in run files, so empty for a snapshot read back
    // (the non-affine views then take them from the series' box size, frames.h).
    std::vector<double> wall_v;
    // False for a caught state (snapshotOfState): it holds no contacts, which is not "none".
    bool has_contacts = true;
    double box[4] = {0, 0, 1, 1}; // x_lo, y_lo, lx, ly
};
SnapshotData collectSnapshot(const Simulation& sim);
// A caught state (engine/event_states.h) as a snapshot without contacts.
SnapshotData snapshotOfState(const EventState& s);
// Writes d as the group `name` (default: snapshotName(d.step)) of `parent`, replacing it; its
// datasets compressed (h5.h, Storage: what the recorder writes) unless told (the benchmark).
void writeSnapshotData(hid_t parent, const SnapshotData& d, const std::string& name = {},
                       h5::Storage storage = h5::Storage::Compressed);
SnapshotData readSnapshotData(hid_t group); // the inverse (a group of /snapshots)

// Snapshot group name: the step, zero-padded to 10 digits.
std::string snapshotName(std::int64_t step);

} // namespace gs
