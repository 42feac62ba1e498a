#include "run_edits.h"

#include "h5.h"
#include "layout.h"
#include "recorder.h"
#include "snapshot.h"

#include <stdexcept>

namespace gs {

void writeSnapshotMode(const std::string& path, std::int64_t step, const ModeRecord& m) {
    namespace a = layout::snapshot;
    h5::Handle f = h5::openFile(path, /*writable=*/true);
    h5::Handle g = h5::openGroup(f, layout::join(layout::kSnapshots, snapshotName(step)));
    // Compressed as the rest of the snapshot (docs/run-file.md, "Storage").
    h5::writeDoubles(g, a::kModeVector, m.vector, 3, h5::Storage::Compressed);
    h5::writeDoubles(g, a::kModeEigenvalues, m.eigenvalues, 0, h5::Storage::Compressed);
    h5::setAttr(g, a::kModeRotationScale, m.rotation_scale);
    if (m.has_walls) {
        h5::setAttr(g, a::kModeWallRight, m.wall_right);
        h5::setAttr(g, a::kModeWallTop, m.wall_top);
    }
    h5::flush(f);
}

void writePrecursorTable(const std::string& path, const std::vector<Precursor>& events, const PrecursorParams& p,
                         const std::vector<EventMeasures>& measures) {
    h5::Handle f = h5::openFile(path, /*writable=*/true);
    writePrecursorTable(f, events, p, measures, /*rebuilt_offline=*/true);
}

void writePrecursorTable(hid_t f, const std::vector<Precursor>& events, const PrecursorParams& p,
                         const std::vector<EventMeasures>& measures, bool rebuilt_offline) {
    namespace e = layout::event;
    if (!measures.empty() && measures.size() != events.size())
        throw std::logic_error("writePrecursorTable: one EventMeasures per event, or none");
    h5::Handle ev = h5::openOrCreateGroup(f, layout::kEvents);
    if (h5::exists(ev, e::kPrecursors)) h5::remove(ev, e::kPrecursors);
    h5::Handle g = h5::openOrCreateGroup(ev, e::kPrecursors);
    {
        std::vector<std::string> names = precursorColumns();
        if (!measures.empty()) names.insert(names.end(), eventMeasureNames().begin(), eventMeasureNames().end());
        h5::Series table(g, names);
        for (std::size_t k = 0; k < events.size(); ++k) {
            std::vector<double> row = precursorRow(events[k]);
            if (!measures.empty()) {
                const std::vector<double> m = eventMeasureValues(measures[k]);
                row.insert(row.end(), m.begin(), m.end());
            }
            table.append(row);
        }
    }
    // Which parameters made a rebuilt table (/scene keeps those of the run).
    if (!rebuilt_offline) {
        h5::flush(f);
        return;
    }
    h5::setAttr(g, e::kRebuiltOffline, std::int64_t(1));
    h5::setAttr(g, e::kThreshold, p.threshold);
    h5::setAttr(g, e::kRecovery, p.recovery);
    h5::setAttr(g, e::kWindow, p.window);
    h5::setAttr(g, e::kRule, std::string(p.rule == PrecursorRule::Paper ? "paper" : "averaged"));
    if (p.rule == PrecursorRule::Averaged) {
        h5::setAttr(g, e::kCell, p.cell);
        h5::setAttr(g, e::kSignificance, p.significance);
        h5::setAttr(g, e::kNoiseCells, p.noise_cells);
        h5::setAttr(g, e::kMinSliding, p.min_sliding);
    }
    h5::flush(f);
}

} // namespace gs
