#include "recorder.h"

#include "checkpoint.h"
#include "fault.h"
#include "layout.h"
#include "event_catalogue.h"
#include "run_edits.h"
#include "run_reader.h"
#include "engine/observables.h"
#include "scene/scene_file.h"
#include "version.h"

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <cmath>
#include <ctime>
#include <filesystem>

#ifndef GRAINSCOPE_VERSION
#define GRAINSCOPE_VERSION "unknown"
#endif

namespace gs {

namespace ck = layout::checkpoint;

std::string utcNow() {
    std::time_t t = std::time(nullptr);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
    return buf;
}

std::uint64_t fnv1a(const std::string& text) {
    std::uint64_t h = 1469598103934665603ull;
    for (unsigned char c : text) {
        h ^= c;
        h *= 1099511628211ull;
    }
    return h;
}

Recorder::Recorder(std::string path, FileLock lock, h5::Handle file)
    : path_(std::move(path)), lock_(std::move(lock)), file_(std::move(file)),
      last_checkpoint_(std::chrono::steady_clock::now()), segment_start_(last_checkpoint_) {}

namespace {
// The columns of /events/precursors and the fields they hold, in one table (`complete`, a
// bool, is the last column: 1 or 0).
struct PrecursorColumn {
    const char* name;
    double Precursor::*field;
};
const PrecursorColumn kPrecursorColumns[] = {
    {layout::event::precursor::kTStart, &Precursor::t_start},
    {layout::event::precursor::kTMin, &Precursor::t_min},
    {layout::event::precursor::kTEnd, &Precursor::t_end},
    {layout::event::precursor::kFOverF0, &Precursor::f_over_f0},
    {layout::event::precursor::kSlidingBefore, &Precursor::sliding_before},
    {layout::event::precursor::kSlidingMin, &Precursor::sliding_min},
    {layout::event::precursor::kSlidingMaxBefore, &Precursor::sliding_max_before},
    {layout::event::precursor::kDropFraction, &Precursor::drop_fraction},
    {layout::event::precursor::kEkinPeak, &Precursor::ekin_peak},
    {layout::event::precursor::kTEkinPeak, &Precursor::t_ekin_peak},
    {layout::event::precursor::kStiffnessMin, &Precursor::stiffness_min},
    {layout::event::precursor::kTtestMax, &Precursor::ttest_max},
    {layout::event::precursor::kNoise, &Precursor::noise},
    {layout::event::precursor::kNeed, &Precursor::need},
};
} // namespace

const std::vector<std::string>& precursorColumns() {
    static const std::vector<std::string> names = [] {
        std::vector<std::string> v;
        for (const auto& c : kPrecursorColumns) v.emplace_back(c.name);
        v.emplace_back(layout::event::precursor::kComplete);
        return v;
    }();
    return names;
}

std::vector<double> precursorRow(const Precursor& p) {
    std::vector<double> v;
    for (const auto& c : kPrecursorColumns) v.push_back(p.*(c.field));
    v.push_back(p.complete ? 1.0 : 0.0);
    return v;
}

Precursor precursorFromRow(const std::vector<double>& v) {
    Precursor p;
    std::size_t k = 0;
    for (const auto& c : kPrecursorColumns) p.*(c.field) = v.at(k++);
    p.complete = v.at(k) != 0;
    return p;
}

const std::vector<std::string>& cellColumns() {
    namespace c = layout::event::cell;
    static const std::vector<std::string> names{c::kT, c::kSliding, c::kFOverF0, c::kEkin, c::kContacts};
    return names;
}

std::vector<double> cellRow(const PrecursorRow& r) { return {r.t, r.sliding, r.f_over_f0, r.ekin, r.contacts}; }

PrecursorRow cellFromRow(const std::vector<double>& v) {
    PrecursorRow r;
    r.t = v.at(0);
    r.sliding = v.at(1);
    r.f_over_f0 = v.at(2);
    r.ekin = v.at(3);
    r.contacts = v.at(4);
    r.stiffness = r.ttest = std::numeric_limits<double>::quiet_NaN();
    return r;
}

void Recorder::setScene(const SceneParams& scene) {
    scene_ = scene;
    const auto& o = scene.output;
    if (!o.series.empty()) {
        // t, step and dense are always there: they say when a row is and whether it is an extra one.
        for (const char* must : {layout::series::kT, layout::series::kStep, layout::series::kDense})
            if (std::find(o.series.begin(), o.series.end(), must) == o.series.end()) columns_.push_back(must);
        columns_.insert(columns_.end(), o.series.begin(), o.series.end());
    } else if (h5::exists(file_, layout::join(layout::kSeries, layout::series::kT))) {
        // A file recorded before this version's columns existed keeps the columns it has.
        for (const std::string& n : sampleNames())
            if (h5::exists(file_, layout::join(layout::kSeries, n))) columns_.push_back(n);
    } else {
        columns_ = sampleNames();
    }
    column_index_ = columnIndex(columns_);
    needs_ = needsOfColumns(columns_) | kQState;
    has_transitions_ = (needs_ & kQTransitions) != 0;
    trigger_ = watchesPrecursors(scene);
    if (trigger_) needs_ |= kQContacts | kQEkin; // M_s and E_kin; k and t only when recorded
}

bool watchesPrecursors(const SceneParams& scene) {
    return scene.events.precursors && scene.type == SceneType::Biaxial;
}

std::unique_ptr<PrecursorWatch> makePrecursorWatch(const SceneParams& scene) {
    if (!watchesPrecursors(scene)) return nullptr;
    return std::make_unique<PrecursorWatch>(scene.events);
}

Recorder::~Recorder() {
    if (watch_) watch_->unsubscribe(*this);
}

void Recorder::setWatch(PrecursorWatch& w) {
    if (watch_) watch_->unsubscribe(*this);
    watch_ = &w;
    w.subscribe(*this);
    w.captureStates(scene_.events.states); // each event's onset and peak (averaged rule): /event_states
}

PrecursorWatch& Recorder::watch() const {
    if (!watch_)
        throw std::logic_error("the recorder of a scene that watches for precursors needs the run's PrecursorWatch "
                               "(Recorder::setWatch)");
    return *watch_;
}

void Recorder::openSeries(std::size_t cut_to) {
    series_group_ = h5::openOrCreateGroup(file_, layout::kSeries);
    series_ = std::make_unique<h5::Series>(series_group_, columns_, cut_to);
    h5::openOrCreateGroup(file_, layout::kSnapshots);
    h5::openOrCreateGroup(file_, layout::kEvents);
}

void Recorder::openPrecursors(std::size_t cut_to) {
    if (!trigger_) return;
    h5::Handle ev = h5::openOrCreateGroup(file_, layout::kEvents);
    precursor_group_ = h5::openOrCreateGroup(ev, layout::event::kPrecursors);
    // While a segment runs the table holds the detector's columns only: the catalogue's
    // columns of the last segment's end go, and come back at this one's (writeCatalogue).
    const auto& keep = precursorColumns();
    for (const std::string& name : h5::children(precursor_group_))
        if (std::find(keep.begin(), keep.end(), name) == keep.end()) h5::remove(precursor_group_, name);
    precursors_ = std::make_unique<h5::Series>(precursor_group_, precursorColumns(), cut_to);
}

void Recorder::openCells(std::size_t cut_to) {
    if (!trigger_ || scene_.events.rule != PrecursorRule::Averaged) return;
    h5::Handle ev = h5::openOrCreateGroup(file_, layout::kEvents);
    cell_group_ = h5::openOrCreateGroup(ev, layout::event::kCells);
    cells_ = std::make_unique<h5::Series>(cell_group_, cellColumns(), cut_to);
}

void Recorder::onPrecursorCell(const PrecursorRow& cell) {
    if (cells_) cells_->append(cellRow(cell)); // committed with the next regular row
}

void Recorder::onPrecursorStates(const Precursor& record, const EventState& onset, const EventState& peak) {
    namespace es = layout::event_states;
    if (!precursors_ || precursors_->rows() == 0) return;
    const auto row = static_cast<std::int64_t>(precursors_->rows()) - 1; // onPrecursorEnd appended it
    h5::Handle all = h5::openOrCreateGroup(file_, layout::kEventStates);
    const std::string name = fmt::format("{:0{}d}", row, es::kNameDigits);
    h5::remove(all, name);
    h5::Handle g = h5::openOrCreateGroup(all, name);
    h5::setAttr(g, es::kRow, row);
    h5::setAttr(g, es::kTStart, record.t_start);
    h5::setAttr(g, es::kTEnd, record.t_end);
    for (const auto& [what, state] : {std::pair{es::kOnset, &onset}, std::pair{es::kPeak, &peak}}) {
        if (state->empty()) continue;
        writeSnapshotData(g, snapshotOfState(*state), what);
        h5::setAttr(h5::openGroup(g, what), es::kEkin, state->ekin);
    }
}

void Recorder::appendPrecursor(const Precursor& p) {
    if (!precursors_) throw std::logic_error("Recorder: an event after writeCatalogue (the segment has ended)");
    precursors_->append(precursorRow(p));
}

std::unique_ptr<Recorder> Recorder::create(const std::string& path, const SceneParams& scene) {
    const bool existed = std::filesystem::exists(path);
    FileLock lock = FileLock::acquire(path, /*create=*/true);
    try {
        h5::Handle f = h5::createFile(path);
        h5::setAttr(f, layout::kVersion, std::string(GRAINSCOPE_VERSION));
        h5::setAttr(f, layout::kGitCommit, std::string(gitCommit()));
        h5::setAttr(f, layout::kCreatedUtc, utcNow());
        h5::setAttr(f, layout::kWallSeconds, 0.0);
        h5::setAttr(f, layout::kStepsRun, std::int64_t(0));
        const std::string text = sceneToToml(scene);
        h5::writeString(f, layout::kScene, text);
        h5::setAttr(f, layout::kSceneChecksum, static_cast<std::int64_t>(fnv1a(text)));
        auto r = std::unique_ptr<Recorder>(new Recorder(path, std::move(lock), std::move(f)));
        r->setScene(scene);
        r->openSeries(h5::Series::kKeepRows);
        r->openPrecursors(h5::Series::kKeepRows);
        r->openCells(h5::Series::kKeepRows);
        r->flush();
        return r;
    } catch (...) {
        if (!existed) std::filesystem::remove(path);
        throw;
    }
}

std::unique_ptr<Recorder> Recorder::open(const std::string& path) {
    return open(path, FileLock::acquire(path, /*create=*/false));
}

std::unique_ptr<Recorder> Recorder::open(const std::string& path, FileLock&& lock) {
    h5::Handle f = h5::openFile(path, /*writable=*/true);
    return std::unique_ptr<Recorder>(new Recorder(path, std::move(lock), std::move(f)));
}

void Recorder::rollBack(const CheckpointInfo& info, std::int64_t step, double t) {
    openSeries(static_cast<std::size_t>(info.series_rows));
    openPrecursors(static_cast<std::size_t>(precursor_rows_at_checkpoint_));
    openCells(static_cast<std::size_t>(cell_rows_at_checkpoint_));
    // Snapshots and events of later steps were written after the checkpoint.
    cutSnapshotsAndEvents(step, held_snaps_.empty() ? step + 1 : held_snaps_.front().step);
    h5::setAttr(file_, layout::kStepsRun, info.steps_run);
    h5::setAttr(file_, layout::kWallSeconds, info.wall_seconds);
    last_checkpoint_time_ = t;
    flush(); // the cut reaches the file before anything new is written
}

void Recorder::cutSnapshotsAndEvents(std::int64_t step, std::int64_t held_from) {
    h5::Handle snaps = h5::openGroup(file_, layout::kSnapshots);
    // Dense snapshots still held by the trigger at the checkpoint were written after it (a
    // stop by --until drains them): they are written again when their turn comes.
    for (const std::string& name : h5::children(snaps)) {
        const bool ours = name.size() == layout::snapshot::kNameDigits && name.find_first_not_of("0123456789") == std::string::npos;
        if (!ours) continue;
        const std::int64_t at = std::stoll(name);
        if (at > step) {
            h5::remove(snaps, name);
        } else if (at >= held_from) {
            h5::Handle g = h5::openGroup(snaps, name);
            const bool dense = h5::hasAttr(g, layout::snapshot::kDense) && h5::getAttrInt(g, layout::snapshot::kDense) != 0;
            g.reset();
            if (dense) h5::remove(snaps, name);
        }
    }
    h5::Handle events = h5::openGroup(file_, layout::kEvents);
    for (const std::string& name : h5::children(events))
        if (name != layout::event::kPrecursors && name != layout::event::kCells && h5::getAttrInt(h5::openGroup(events, name), layout::event::kStep) > step) h5::remove(events, name);
    // The states of events whose rows were cut (written with them, after the checkpoint).
    if (h5::exists(file_, layout::kEventStates)) {
        const std::int64_t kept = precursors_ ? static_cast<std::int64_t>(precursors_->rows()) : 0;
        h5::Handle states = h5::openGroup(file_, layout::kEventStates);
        for (const std::string& name : h5::children(states))
            if (h5::getAttrInt(h5::openGroup(states, name), layout::event_states::kRow) >= kept) h5::remove(states, name);
    }
}

void Recorder::writeSceneText(const SceneParams& scene) {
    const std::string text = sceneToToml(scene);
    h5::writeString(file_, layout::kScene, text);
    h5::setAttr(file_, layout::kSceneChecksum, static_cast<std::int64_t>(fnv1a(text)));
}

void Recorder::updateScene(const SceneParams& scene) {
    scene_ = scene;
    if (watch_) watch_->captureStates(scene.events.states); // an event open now keeps no states if turned off
    writeSceneText(scene);
    flush();
}

RecorderMark Recorder::mark(const Simulation& sim) const {
    RecorderMark m;
    m.step = sim.state().step;
    m.t = sim.state().time;
    m.series_rows = static_cast<std::int64_t>(series_->rows());
    m.precursor_rows = precursors_ ? static_cast<std::int64_t>(precursors_->rows()) : 0;
    m.cell_rows = cells_ ? static_cast<std::int64_t>(cells_->rows()) : 0;
    m.scene = scene_;
    if (trigger_) m.detector = watch().save();
    if (trigger_) m.states = watch().saveStates();
    m.held_rows = held_rows_;
    m.held_snaps = held_snaps_;
    m.keep_from = keep_from_;
    m.keep_until = keep_until_;
    m.last_written_t = last_written_t_;
    m.written_totals = written_totals_;
    m.direct_snapshot_step = direct_snapshot_step_;
    return m;
}

void Recorder::rewind(const RecorderMark& m) {
    openSeries(static_cast<std::size_t>(m.series_rows));
    openPrecursors(static_cast<std::size_t>(m.precursor_rows));
    openCells(static_cast<std::size_t>(m.cell_rows));
    cutSnapshotsAndEvents(m.step, m.held_snaps.empty() ? m.step + 1 : m.held_snaps.front().step);
    if (trigger_) watch().restore(m.detector);
    if (trigger_) watch().restoreStates(m.states);
    held_rows_ = m.held_rows;
    held_snaps_ = m.held_snaps;
    keep_from_ = m.keep_from;
    keep_until_ = m.keep_until;
    last_written_t_ = m.last_written_t;
    written_totals_ = m.written_totals;
    direct_snapshot_step_ = m.direct_snapshot_step;
    scene_ = m.scene;
    writeSceneText(m.scene);
    flush();
}

void Recorder::beginSegment(const Simulation& sim, double until) {
    snap_every_ = snapshotEvery(sim);
    const Real ds = scene_.output.dense_snapshot_interval;
    // A whole number of dense rows (a held snapshot is taken at a row).
    const std::int64_t rows = denseEvery(sim);
    dense_snap_every_ = trigger_ && ds > 0 ? rows * std::max<std::int64_t>(1, std::llround(ds / (rows * sim.dt()))) : 0;
    segment_start_ = last_checkpoint_ = std::chrono::steady_clock::now();
    segment_step0_ = sim.state().step;
    steps_base_ = h5::getAttrInt(file_, layout::kStepsRun);
    wall_base_ = h5::getAttrDouble(file_, layout::kWallSeconds);
    h5::removeAttr(file_, layout::kLastStop); // absent while running (and after a kill)
    if (std::isfinite(until)) h5::setAttr(file_, layout::kSegmentUntil, until);
    else h5::removeAttr(file_, layout::kSegmentUntil);
    // The time step of this segment and what set it (stability.h); files before these
    // attributes have none, and `info` derives both from /scene.
    h5::setAttr(file_, layout::kDt, sim.dt());
    h5::setAttr(file_, layout::kDtSetBy, sim.timeStepChoice().set_by);
    // Who ran each segment, from which step: a resume by another build shows in `info`.
    const std::string log = h5::hasAttr(file_, layout::kSegments) ? h5::getAttrString(file_, layout::kSegments) : std::string();
    h5::setAttr(file_, layout::kSegments, log + fmt::format("{} {} {}\n", utcNow(), gitCommit(), sim.state().step));
    flush();
}

double Recorder::segmentSeconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - segment_start_).count();
}

void Recorder::flush() { h5::flush(file_); }

void Recorder::writeRow(const Sample& in) {
    if (in.t <= last_written_t_) return; // never twice, never out of order
    Sample s = in;
    if (has_transitions_) {
        // Since the previous row of the file: rows held and dropped in between are counted.
        Real* fields[kTransitionCount] = {&s.cs, &s.sc, &s.so, &s.co, &s.os, &s.oc};
        for (int k = 0; k < kTransitionCount; ++k)
            *fields[k] = static_cast<Real>(s.transitions_total[k] - written_totals_[k]);
    }
    written_totals_ = s.transitions_total;
    last_written_t_ = s.t;
    series_->append(sampleValues(s, column_index_));
}

bool Recorder::release(double before) {
    bool regular = false;
    h5::Handle snaps;
    while (!held_snaps_.empty() && held_snaps_.front().t < before) {
        SnapshotData& d = held_snaps_.front();
        if (kept(d.t)) {
            if (!snaps.valid()) snaps = h5::openOrCreateGroup(file_, layout::kSnapshots);
            d.dense = true;
            writeSnapshotData(snaps, d);
        }
        held_snaps_.pop_front();
    }
    while (!held_rows_.empty() && held_rows_.front().t < before) {
        const Sample& r = held_rows_.front();
        if (r.regular || kept(r.t)) writeRow(r);
        regular = regular || r.regular;
        held_rows_.pop_front();
    }
    return regular;
}

bool Recorder::wantsDense(const Simulation& sim) const {
    if (!trigger_) return false;
    const State& st = sim.state();
    if (st.protocol.phase != Phase::Loading) return false;
    // After failure no event starts; dense rows matter only inside a window still open.
    return !st.protocol.failed || st.time <= keep_until_;
}

void Recorder::onSample(const Simulation& sim, const Sample& s) {
    if (!trigger_) {
        writeRow(s);
        flush();
        return;
    }
    // The watch heard of this row first (precursor_watch.h): an event it confirmed or ended
    // on it is in keep_from_ and keep_until_ already.
    if (s.regular && !(watch().lastRowTime() == s.t))
        throw std::logic_error("the precursor watch must be told of a row before the recorder (put it first among "
                               "the run's observers)");
    const State& st = sim.state();
    held_rows_.push_back(s);
    if (dense_snap_every_ > 0 && st.protocol.phase == Phase::Loading && st.step % dense_snap_every_ == 0 &&
        !(snap_every_ > 0 && st.step % snap_every_ == 0) && st.step != direct_snapshot_step_)
        held_snaps_.push_back(collectSnapshot(sim));
    // One commit per regular row that reached the file (as without the trigger); kept dense
    // rows go with the next one.
    if (release(s.t - scene_.output.pretrigger)) flush();
}

void Recorder::onPrecursorStart(const Precursor& so_far) {
    // Keep everything still held (output.pretrigger before now), and all that follows. The
    // watch tells before this row reaches onSample: the row itself (at so_far.t_end) and a
    // snapshot held at it count as held.
    double from = so_far.t_end;
    if (!held_rows_.empty()) from = std::min(from, held_rows_.front().t);
    if (!held_snaps_.empty()) from = std::min(from, held_snaps_.front().t);
    keep_from_ = from;
    keep_until_ = std::numeric_limits<double>::infinity();
}

void Recorder::onPrecursorEnd(const Precursor& record, PrecursorClose how) {
    // Recovered, or closed at failure (the detector is fed no more rows, as `grainscope
    // events` closes it at the last row before failure): dense rows until dense_window after
    // its end. Closed at the run's end: nothing comes after it anyway.
    const double until = record.t_end + scene_.output.dense_window;
    keep_until_ = how == PrecursorClose::End ? std::max(keep_until_, until) : until;
    appendPrecursor(record);
}

void Recorder::drain() {
    if (!trigger_) return;
    release(std::numeric_limits<double>::infinity());
    flush();
}

void Recorder::saveTrigger(hid_t slot) const {
    if (!trigger_) return;
    h5::remove(slot, ck::kTrigger);
    h5::Handle g = h5::openOrCreateGroup(slot, ck::kTrigger);
    h5::writeDoubles(g, ck::kDetector, watch().save());
    if (const std::vector<double> states = watch().saveStates(); !states.empty())
        h5::writeDoubles(g, ck::kEventStates, states);
    h5::setAttr(g, ck::kKeepFrom, keep_from_);
    h5::setAttr(g, ck::kKeepUntil, keep_until_);
    h5::setAttr(g, ck::kLastWrittenT, last_written_t_);
    h5::setAttr(g, ck::kPrecursorRows, static_cast<std::int64_t>(precursors_->rows()));
    if (cells_) h5::setAttr(g, ck::kCellRows, static_cast<std::int64_t>(cells_->rows()));
    std::vector<std::int64_t> totals(written_totals_.begin(), written_totals_.end());
    h5::writeInts(g, ck::kWrittenTotals, totals);
    // Held rows: every column of the sample, plus what is not a column.
    const std::size_t width = sampleNames().size();
    std::vector<double> rows;
    std::vector<std::int64_t> extra;
    for (const Sample& r : held_rows_) {
        const auto v = sampleValues(r);
        rows.insert(rows.end(), v.begin(), v.end());
        extra.push_back(r.measured);
        extra.push_back(r.regular ? 1 : 0);
        extra.insert(extra.end(), r.transitions_total.begin(), r.transitions_total.end());
    }
    h5::writeDoubles(g, ck::kHeldRows, rows, width);
    h5::writeInts(g, ck::kHeldRowsExtra, extra, 2 + kTransitionCount);
    h5::Handle snaps = h5::openOrCreateGroup(g, ck::kHeldSnapshots);
    for (const SnapshotData& d : held_snaps_) writeSnapshotData(snaps, d);
}

void Recorder::restoreTriggerFromCheckpoint() { restoreTrigger(h5::openGroup(file_, newestCheckpoint(file_))); }

void Recorder::restoreTrigger(hid_t slot) {
    if (!trigger_) return;
    if (!h5::exists(slot, ck::kTrigger))
        throw h5::H5Error("its checkpoint has no trigger state (recorded by a grainscope without precursor detection); "
                          "resume it with the grainscope that recorded it, or rerun with events.precursors = false");
    h5::Handle g = h5::openGroup(slot, ck::kTrigger);
    try {
        watch().restore(h5::readDoubles(g, ck::kDetector));
    } catch (const std::invalid_argument& e) {
        throw h5::H5Error(fmt::format("its checkpoint's precursor detector cannot be restored: {}", e.what()));
    }
    try { // a checkpoint without caught states (none yet, or before them): an empty catch
        watch().restoreStates(h5::exists(g, ck::kEventStates) ? h5::readDoubles(g, ck::kEventStates) : std::vector<double>{});
    } catch (const std::invalid_argument& e) {
        throw h5::H5Error(fmt::format("its checkpoint's event states cannot be restored: {}", e.what()));
    }
    keep_from_ = h5::getAttrDouble(g, ck::kKeepFrom);
    keep_until_ = h5::getAttrDouble(g, ck::kKeepUntil);
    last_written_t_ = h5::getAttrDouble(g, ck::kLastWrittenT);
    precursor_rows_at_checkpoint_ = h5::getAttrInt(g, ck::kPrecursorRows);
    cell_rows_at_checkpoint_ = h5::hasAttr(g, ck::kCellRows) ? h5::getAttrInt(g, ck::kCellRows) : 0;
    const auto totals = h5::readInts(g, ck::kWrittenTotals);
    if (totals.size() != written_totals_.size()) throw h5::H5Error("its checkpoint's trigger state is damaged");
    std::copy(totals.begin(), totals.end(), written_totals_.begin());
    const auto rows = h5::readDoubles(g, ck::kHeldRows);
    const auto extra = h5::readInts(g, ck::kHeldRowsExtra);
    const std::size_t n = extra.size() / (2 + kTransitionCount);
    // A row holds every column of its grainscope version; later versions append columns
    // (an older checkpoint's rows are shorter: the new columns are NaN).
    const std::size_t width = n > 0 ? rows.size() / n : sampleNames().size();
    if (extra.size() != n * (2 + kTransitionCount) || rows.size() != n * width || width > sampleNames().size() ||
        width + 1 < sampleNames().size())
        throw h5::H5Error("its checkpoint's held rows are damaged");
    held_rows_.clear();
    for (std::size_t k = 0; k < n; ++k) {
        Sample s;
        std::vector<double> v(rows.begin() + k * width, rows.begin() + (k + 1) * width);
        v.resize(sampleNames().size(), std::numeric_limits<double>::quiet_NaN());
        setSampleValues(s, v);
        const std::int64_t* e = &extra[k * (2 + kTransitionCount)];
        s.measured = static_cast<Needs>(e[0]);
        s.regular = e[1] != 0;
        for (int q = 0; q < kTransitionCount; ++q) s.transitions_total[q] = e[2 + q];
        held_rows_.push_back(s);
    }
    held_snaps_.clear();
    h5::Handle snaps = h5::openGroup(g, ck::kHeldSnapshots);
    for (const std::string& name : h5::children(snaps)) held_snaps_.push_back(readSnapshotData(h5::openGroup(snaps, name)));
}

void Recorder::onTick(const Simulation& sim) {
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last_checkpoint_).count() >= checkpoint_every) writeCheckpoint(sim);
}

void Recorder::onSnapshot(const Simulation& sim) {
    writeSnapshot(sim);
    flush();
    faultPoint("snapshot-end");
}

void Recorder::writeSnapshot(const Simulation& sim) {
    faultPoint("snapshot-begin");
    h5::Handle snaps = h5::openOrCreateGroup(file_, layout::kSnapshots);
    writeSnapshotData(snaps, collectSnapshot(sim));
}

void Recorder::writeStopSnapshot(const Simulation& sim) {
    const std::string name = layout::join(layout::kSnapshots, snapshotName(sim.state().step));
    // A snapshot of the cadence at this very step is not marked; one an earlier segment's stop
    // wrote here (a segment that stopped after its last checkpoint) keeps its mark.
    bool mark = !h5::exists(file_, name);
    if (!mark) {
        h5::Handle g = h5::openGroup(file_, name);
        mark = h5::hasAttr(g, layout::snapshot::kStop) && h5::getAttrInt(g, layout::snapshot::kStop) != 0;
    }
    writeSnapshot(sim);
    if (mark) h5::setAttr(h5::openGroup(file_, name), layout::snapshot::kStop, std::int64_t(1));
}

void Recorder::writeCheckpoint(const Simulation& sim) {
    sim.checkState(); // throws NumericalError: a checkpoint only ever holds a good state
    CheckpointInfo info;
    info.series_rows = static_cast<std::int64_t>(series_->rows());
    info.steps_run = steps_base_ + (sim.state().step - segment_step0_);
    info.wall_seconds = wall_base_ + segmentSeconds();
    gs::writeCheckpoint(file_, sim.state(), info, [this](hid_t slot) { saveTrigger(slot); }); // flushes
    last_checkpoint_ = std::chrono::steady_clock::now();
    last_checkpoint_time_ = sim.state().time;
}

void Recorder::onPhase(const Simulation& sim, Phase phase) {
    h5::Handle ev = h5::openOrCreateGroup(file_, layout::kEvents);
    const State& st = sim.state();
    std::string name;
    if (phase == Phase::ParticleDamping) name = layout::event::kParticleDampingStart;
    else if (phase == Phase::Loading) name = layout::event::kLoadingStart;
    else return;
    h5::Handle g = h5::openOrCreateGroup(ev, name);
    h5::setAttr(g, layout::event::kT, st.time);
    h5::setAttr(g, layout::event::kStep, st.step);
    h5::setAttr(g, layout::event::kEkin, sim.kineticEnergy());
    h5::setAttr(g, layout::event::kEkinWalls, sim.wallKineticEnergy());
    h5::setAttr(g, layout::event::kMeanOverlapRatio, meanOverlapRatio(sim));
    h5::setAttr(g, layout::event::kLx, st.walls.lx());
    h5::setAttr(g, layout::event::kLy, st.walls.ly());
    h5::setAttr(g, layout::event::kWallSeconds, wall_base_ + segmentSeconds()); // of the run's segments, to this event
    const Sample s = measure(sim, kQContacts);
    h5::setAttr(g, layout::event::kContacts, s.contacts);
    // The packing at the end of the preparation: the reference of the rotation and
    // displacement views, and the first picture of the loading.
    if (phase == Phase::Loading) {
        writeSnapshot(sim);
        direct_snapshot_step_ = st.step; // not held again for the trigger
    }
    flush();
}

void Recorder::onFailure(const Simulation& sim) {
    h5::Handle ev = h5::openOrCreateGroup(file_, layout::kEvents);
    h5::Handle g = h5::openOrCreateGroup(ev, layout::event::kFailure);
    const ProtocolState& pr = sim.state().protocol;
    h5::setAttr(g, layout::event::kT, pr.t_failure);
    h5::setAttr(g, layout::event::kTLoad, pr.t_failure - pr.t_load_start);
    h5::setAttr(g, layout::event::kFOverF0, pr.f_over_f0_failure);
    h5::setAttr(g, layout::event::kStep, pr.step_failure);
    h5::setAttr(g, layout::event::kWallSeconds, wall_base_ + segmentSeconds()); // from the run's start (its segments) to failure
    flush();
}

void Recorder::writeCatalogue() {
    if (!trigger_) return;
    flush();
    std::vector<Precursor> events;
    std::vector<EventMeasures> measures;
    {
        const RunFileReader f(file_, path_);
        events = f.precursors().value_or(std::vector<Precursor>{});
        if (events.empty()) return; // nothing to measure: the table stays as the segment left it
        measures = measureEvents(f, events);
    }
    precursors_.reset();
    precursor_group_.reset();
    writePrecursorTable(file_, events, scene_.events, measures, /*rebuilt_offline=*/false);
    precursor_group_ = h5::openGroup(file_, layout::join(layout::kEvents, layout::event::kPrecursors));
    precursors_.reset(); // reopened (detector's columns only) by the next segment's openPrecursors
    flush();
}

void Recorder::finishSegment(const Simulation& sim, const std::string& stop) {
    h5::setAttr(file_, layout::kWallSeconds, wall_base_ + segmentSeconds());
    h5::setAttr(file_, layout::kStepsRun, steps_base_ + (sim.state().step - segment_step0_));
    h5::setAttr(file_, layout::kLastStop, stop);
    // An interrupted segment keeps its target for resume; one that got there, or ended, does not.
    if (stop != "interrupted") h5::removeAttr(file_, layout::kSegmentUntil);
    flush();
}

} // namespace gs
