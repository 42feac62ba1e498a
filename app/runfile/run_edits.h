// What the offline commands write into a finished run file (docs/run-file.md): the lowest
// mode of K that `grainscope modes` adds to a snapshot, the precursor table that `grainscope
// events` rebuilds. The caller holds the file's lock (FileLock); each edit is one commit.
#pragma once

#include "event_catalogue.h"

#include "engine/precursors.h"

#include <cstdint>
#include <string>
#include <vector>

namespace gs {

// The lowest mode of the symmetric part of K at a snapshot (`grainscope modes`).
struct ModeRecord {
    std::vector<double> vector;      // N x 3 in disk id order: ux, uy, R̄ ω
    std::vector<double> eigenvalues; // the k lowest, ascending
    double rotation_scale = 0;       // R̄
    bool has_walls = false;          // biaxial scenes: the movable walls' components
    double wall_right = 0, wall_top = 0;
};

// Stores (or replaces) the mode in /snapshots/<step> of the run file at `path`.
void writeSnapshotMode(const std::string& path, std::int64_t step, const ModeRecord& m);

// Replaces /events/precursors by `events` and their catalogue (`measures`: one each, or none:
// the detector's columns only), with the parameters that made it as attributes (/scene keeps
// those of the run) and, by path, the attribute saying it was rebuilt offline.
void writePrecursorTable(const std::string& path, const std::vector<Precursor>& events, const PrecursorParams& p,
                         const std::vector<EventMeasures>& measures);
void writePrecursorTable(hid_t file, const std::vector<Precursor>& events, const PrecursorParams& p,
                         const std::vector<EventMeasures>& measures, bool rebuilt_offline);

} // namespace gs
