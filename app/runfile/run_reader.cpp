#include "run_reader.h"

#include "recorder.h"
#include "run_file.h"
#include "engine/observables.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <limits>

namespace gs {

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string seriesPath(const std::string& name) { return layout::join(layout::kSeries, name); }

// Column order of the tables grainscope writes (others: name order).
const std::vector<std::string>& preferredOrder(const std::string& table) {
    static const std::vector<std::string> none;
    return table == layout::kSeries                ? sampleNames()
           : table == layout::event::kPrecursors ? precursorColumns()
                                                   : none;
}

std::vector<std::string> ordered(std::vector<std::string> names, const std::vector<std::string>& first) {
    std::vector<std::string> out;
    for (const std::string& n : first)
        if (std::find(names.begin(), names.end(), n) != names.end()) out.push_back(n);
    for (const std::string& n : names) // children() lists them in name order
        if (std::find(first.begin(), first.end(), n) == first.end()) out.push_back(n);
    return out;
}

bool isDataset(hid_t group, const std::string& name) {
    H5O_info_t info;
    if (H5Oget_info_by_name(group, name.c_str(), &info, H5P_DEFAULT) < 0)
        throw h5::H5Error(fmt::format("{} cannot be read ({})", name, h5::errorCause()));
    return info.type == H5O_TYPE_DATASET;
}

// A one-dimensional float or integer dataset, as doubles. `where` names it for messages.
std::vector<double> readColumn(hid_t group, const std::string& name, const std::string& where) {
    h5::Handle set(H5Dopen2(group, name.c_str(), H5P_DEFAULT));
    if (!set.valid()) throw h5::H5Error(fmt::format("{} cannot be opened ({})", where, h5::errorCause()));
    h5::Handle type(H5Dget_type(set)), space(H5Dget_space(set));
    if (!type.valid() || !space.valid())
        throw h5::H5Error(fmt::format("{} cannot be read ({})", where, h5::errorCause()));
    const H5T_class_t cls = H5Tget_class(type);
    if (cls != H5T_FLOAT && cls != H5T_INTEGER)
        throw h5::H5Error(fmt::format("{} is not numeric", where));
    if (H5Sget_simple_extent_ndims(space) != 1)
        throw h5::H5Error(fmt::format("{} is not one-dimensional", where));
    const hssize_t n = H5Sget_simple_extent_npoints(space);
    if (n < 0) throw h5::H5Error(fmt::format("{} has an unreadable size", where));
    std::vector<double> out(static_cast<std::size_t>(n));
    if (n > 0 && H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
        throw h5::H5Error(fmt::format("{} cannot be read ({})", where, h5::errorCause()));
    return out;
}

bool isTenDigits(const std::string& name) {
    return name.size() == layout::snapshot::kNameDigits && name.find_first_not_of("0123456789") == std::string::npos;
}

} // namespace

const std::vector<double>* Table::find(const std::string& name) const {
    for (std::size_t k = 0; k < names.size(); ++k)
        if (names[k] == name) return &columns[k];
    return nullptr;
}

// ---- RunEvent ----

bool RunEvent::has(const char* attr) const { return h5::hasAttr(g_, attr); }
double RunEvent::number(const char* attr) const { return h5::getAttrDouble(g_, attr); }
double RunEvent::numberOr(const char* attr, double absent) const {
    return h5::hasAttr(g_, attr) ? h5::getAttrDouble(g_, attr) : absent;
}
std::int64_t RunEvent::integer(const char* attr) const { return h5::getAttrInt(g_, attr); }

// ---- RunFileReader ----

RunFileReader::RunFileReader(const std::string& path) : owned_(openRunFile(path)), file_(owned_.get()), path_(path) {}

RunFileReader::RunFileReader(hid_t file, std::string path) : file_(file), path_(std::move(path)) {}

std::string RunFileReader::sceneText() const { return readSceneText(file_, path_); }

bool RunFileReader::hasRootAttr(const char* name) const { return h5::hasAttr(file_, name); }

std::optional<double> RunFileReader::rootDouble(const char* name) const {
    if (!h5::hasAttr(file_, name)) return std::nullopt;
    return h5::getAttrDouble(file_, name);
}

std::optional<std::int64_t> RunFileReader::rootInt(const char* name) const {
    if (!h5::hasAttr(file_, name)) return std::nullopt;
    return h5::getAttrInt(file_, name);
}

std::optional<std::string> RunFileReader::rootString(const char* name) const {
    if (!h5::hasAttr(file_, name)) return std::nullopt;
    return h5::getAttrString(file_, name);
}

bool RunFileReader::hasColumn(const std::string& name) const { return h5::exists(file_, seriesPath(name)); }

std::optional<std::vector<double>> RunFileReader::column(const std::string& name) const {
    const std::string full = seriesPath(name);
    if (!h5::exists(file_, full)) return std::nullopt;
    try {
        return h5::readDoubles(file_, full);
    } catch (const h5::H5Error& e) {
        throw h5::H5Error(fmt::format("/{} cannot be read: {}", full, e.what()));
    }
}

std::vector<double> RunFileReader::columnOrEmpty(const std::string& name) const {
    const std::string full = seriesPath(name);
    return h5::exists(file_, full) ? h5::readDoubles(file_, full) : std::vector<double>{};
}

std::vector<double> RunFileReader::requiredColumn(const std::string& name) const {
    return h5::readDoubles(file_, seriesPath(name));
}

Table RunFileReader::seriesTable() const {
    h5::Handle g = h5::openGroup(file_, layout::kSeries);
    Table t;
    std::vector<std::string> names;
    for (const std::string& n : h5::children(g))
        if (isDataset(g, n)) names.push_back(n);
    std::size_t rows = std::numeric_limits<std::size_t>::max();
    for (const std::string& n : ordered(names, preferredOrder(layout::kSeries))) {
        t.names.push_back(n);
        t.columns.push_back(readColumn(g, n, fmt::format("{}: /{}", path_, seriesPath(n))));
        rows = std::min(rows, t.columns.back().size());
    }
    for (auto& c : t.columns) c.resize(rows);
    return t;
}

std::optional<RunEvent> RunFileReader::event(const char* name) const {
    const std::string full = layout::join(layout::kEvents, name);
    if (!h5::exists(file_, full)) return std::nullopt;
    return RunEvent(h5::openGroup(file_, full));
}

bool RunFileReader::hasEvent(const char* name) const {
    return h5::exists(file_, layout::join(layout::kEvents, name));
}

double RunFileReader::eventNumber(const char* name, const char* attr) const {
    const auto e = event(name);
    return e ? e->numberOr(attr, kNaN) : kNaN;
}

std::vector<std::string> RunFileReader::eventNames() const {
    if (!h5::exists(file_, layout::kEvents)) return {};
    return h5::children(h5::openGroup(file_, layout::kEvents));
}

std::optional<Table> RunFileReader::eventTable(const std::string& name) const {
    const std::string full = layout::join(layout::kEvents, name);
    if (!h5::exists(file_, full)) return std::nullopt;
    H5O_info_t info;
    if (H5Oget_info_by_name(file_, full.c_str(), &info, H5P_DEFAULT) < 0 || info.type != H5O_TYPE_GROUP)
        return std::nullopt;
    h5::Handle g = h5::openGroup(file_, full);
    std::vector<std::string> names;
    for (const std::string& n : h5::children(g))
        if (isDataset(g, n)) names.push_back(n);
    if (names.empty()) return std::nullopt;
    Table t;
    std::size_t rows = std::numeric_limits<std::size_t>::max();
    for (const std::string& n : ordered(names, preferredOrder(name))) {
        t.names.push_back(n);
        t.columns.push_back(readColumn(g, n, fmt::format("{}: /{}/{}", path_, full, n)));
        rows = std::min(rows, t.columns.back().size());
    }
    // Rows are appended column by column: a running grainscope may have flushed one column
    // a row ahead. More than that is not a table.
    for (std::size_t k = 0; k < t.columns.size(); ++k)
        if (t.columns[k].size() > rows + 1)
            throw h5::H5Error(fmt::format("{}: /{} is not a table: /{}/{} has {} rows, another of its columns {}",
                                          path_, full, full, t.names[k], t.columns[k].size(), rows));
    for (auto& c : t.columns) c.resize(rows);
    return t;
}

std::optional<std::vector<Precursor>> RunFileReader::precursors() const { return readPrecursorTable(file_); }

std::optional<std::vector<PrecursorRow>> RunFileReader::cells() const {
    const auto table = eventTable(layout::event::kCells);
    if (!table) return std::nullopt;
    const std::string full = layout::join(layout::kEvents, layout::event::kCells);
    std::vector<const std::vector<double>*> cols;
    for (const std::string& name : cellColumns()) {
        const std::vector<double>* c = table->find(name);
        if (!c) throw h5::H5Error(fmt::format("/{} has no column {}: the table is damaged", full, name));
        cols.push_back(c);
    }
    std::vector<PrecursorRow> out;
    std::size_t rows = std::numeric_limits<std::size_t>::max();
    for (const auto* c : cols) rows = std::min(rows, c->size()); // a writer may be a row ahead in one column
    for (std::size_t k = 0; k < rows; ++k) {
        std::vector<double> v;
        for (const auto* c : cols) v.push_back((*c)[k]);
        out.push_back(cellFromRow(v));
    }
    return out;
}

std::optional<std::vector<Precursor>> readPrecursorTable(hid_t file) {
    const std::string full = layout::join(layout::kEvents, layout::event::kPrecursors);
    if (!h5::exists(file, full)) return std::nullopt;
    h5::Handle g = h5::openGroup(file, full);
    const auto& names = precursorColumns();
    std::vector<std::vector<double>> cols(names.size());
    std::size_t rows = std::numeric_limits<std::size_t>::max();
    bool any = false;
    for (std::size_t c = 0; c < names.size(); ++c) {
        if (!h5::exists(g, names[c])) continue;
        try {
            cols[c] = h5::readDoubles(g, names[c]);
        } catch (const h5::H5Error& e) {
            throw h5::H5Error(fmt::format("/{}/{} cannot be read: {}", full, names[c], e.what()));
        }
        rows = std::min(rows, cols[c].size()); // a writer may have flushed one column a row ahead
        any = true;
    }
    std::vector<Precursor> out;
    if (!any) return out;
    for (std::size_t k = 0; k < rows; ++k) {
        std::vector<double> v(names.size(), kNaN);
        for (std::size_t c = 0; c < names.size(); ++c)
            if (!cols[c].empty()) v[c] = cols[c][k];
        if (cols.back().empty()) v.back() = 1; // no `complete` column: every event closed
        out.push_back(precursorFromRow(v));
    }
    return out;
}

const std::vector<SnapshotInfo>& RunFileReader::snapshots(bool with_force) const {
    if (snapshots_ && (!with_force || snapshots_with_force_)) return *snapshots_;
    std::vector<SnapshotInfo> out;
    if (h5::exists(file_, layout::kSnapshots)) {
        namespace a = layout::snapshot;
        h5::Handle g = h5::openGroup(file_, layout::kSnapshots);
        for (const std::string& name : h5::children(g)) {
            if (!isTenDigits(name)) continue;
            h5::Handle s = h5::openGroup(g, name);
            SnapshotInfo i;
            i.name = name;
            i.step = h5::getAttrInt(s, a::kStep);
            i.t = h5::getAttrDouble(s, a::kT);
            if (with_force) i.f_y = h5::getAttrDouble(s, a::kFY);
            i.phase = static_cast<int>(h5::getAttrInt(s, a::kPhase));
            i.dense = h5::hasAttr(s, a::kDense) && h5::getAttrInt(s, a::kDense) != 0;
            i.stop = h5::hasAttr(s, a::kStop) && h5::getAttrInt(s, a::kStop) != 0;
            out.push_back(i);
        }
    }
    std::sort(out.begin(), out.end(), [](const SnapshotInfo& a, const SnapshotInfo& b) { return a.step < b.step; });
    snapshots_ = std::move(out);
    snapshots_with_force_ = with_force;
    return *snapshots_;
}

std::vector<std::string> RunFileReader::snapshotNames() const {
    if (!h5::exists(file_, layout::kSnapshots)) return {};
    return h5::children(h5::openGroup(file_, layout::kSnapshots));
}

bool RunFileReader::hasSnapshot(std::int64_t step) const {
    return h5::exists(file_, layout::join(layout::kSnapshots, snapshotName(step)));
}

SnapshotData RunFileReader::snapshot(std::int64_t step) const {
    return readSnapshotData(h5::openGroup(file_, layout::join(layout::kSnapshots, snapshotName(step))));
}

SnapshotData RunFileReader::snapshot(const SnapshotInfo& s) const { return snapshotByName(s.name); }

SnapshotData RunFileReader::snapshotByName(const std::string& name) const {
    return readSnapshotData(h5::openGroup(file_, layout::join(layout::kSnapshots, name)));
}

std::vector<CaughtStates> RunFileReader::eventStates() const {
    namespace es = layout::event_states;
    std::vector<CaughtStates> out;
    if (!h5::exists(file_, layout::kEventStates)) return out;
    h5::Handle all = h5::openGroup(file_, layout::kEventStates);
    for (const std::string& name : h5::children(all)) {
        h5::Handle g = h5::openGroup(all, name);
        CaughtStates c;
        c.row = h5::getAttrInt(g, es::kRow);
        c.t_start = h5::getAttrDouble(g, es::kTStart);
        c.t_end = h5::getAttrDouble(g, es::kTEnd);
        if (h5::exists(g, es::kOnset)) c.onset = readSnapshotData(h5::openGroup(g, es::kOnset));
        if (h5::exists(g, es::kPeak)) c.peak = readSnapshotData(h5::openGroup(g, es::kPeak));
        if (c.onset) c.onset->has_contacts = false; // caught states are stored without contacts
        if (c.peak) c.peak->has_contacts = false;
        out.push_back(std::move(c));
    }
    std::stable_sort(out.begin(), out.end(), [](const CaughtStates& a, const CaughtStates& b) { return a.row < b.row; });
    return out;
}

std::optional<SnapshotMode> RunFileReader::snapshotMode(const SnapshotInfo& s) const {
    h5::Handle g = h5::openGroup(file_, layout::join(layout::kSnapshots, s.name));
    if (!h5::exists(g, layout::snapshot::kModeVector)) return std::nullopt;
    SnapshotMode m;
    m.vector = h5::readDoubles(g, layout::snapshot::kModeVector);
    m.eigenvalues = h5::readDoubles(g, layout::snapshot::kModeEigenvalues);
    return m;
}

FileSizes RunFileReader::sizes() const {
    FileSizes z;
    std::error_code ec;
    const auto length = std::filesystem::file_size(path_, ec);
    if (!ec) {
        z.file = length;
    } else {
        hsize_t n = 0;
        if (H5Fget_filesize(file_, &n) >= 0) z.file = n;
    }
    auto measure = [&](const std::string& where) {
        try {
            return h5::storageSize(file_, where);
        } catch (const h5::H5Error& e) {
            throw h5::H5Error(fmt::format("{} is damaged: the size of /{} cannot be read ({})", path_, where, e.what()));
        }
    };
    for (const std::string& name : h5::children(file_)) {
        if (name == layout::kSnapshots) continue; // per snapshot, below
        const h5::StorageSize part = measure(name);
        if (name == layout::kSeries) z.series = part;
        else if (name == layout::kEventStates) z.event_states = part;
        else if (name == layout::kEvents) z.events = part;
        else if (name == layout::kCheckpoint) z.checkpoint = part;
        else z.other += part;
        if (name == layout::kEventStates) z.event_state_count = h5::children(h5::openGroup(file_, name)).size();
    }
    for (const SnapshotInfo& s : snapshots()) {
        const h5::StorageSize one = measure(layout::join(layout::kSnapshots, s.name));
        z.snapshots += one;
        ++z.snapshot_count;
        if (s.dense) {
            z.dense_snapshots += one;
            ++z.dense_snapshot_count;
        }
    }
    return z;
}

bool RunFileReader::hasCheckpoint() const { return hasCompleteCheckpoint(file_); }

CheckpointSummary RunFileReader::checkpointSummary() const { return readCheckpointSummary(file_); }

State RunFileReader::checkpoint(CheckpointInfo* info) const { return readCheckpoint(file_, info); }

} // namespace gs
