#include "recorder.h"

#include "checkpoint.h"
#include "fault.h"
#include "observables.h"
#include "scene_file.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <filesystem>

#ifndef GRAINSCOPE_VERSION
#define GRAINSCOPE_VERSION "unknown"
#endif
#ifndef GRAINSCOPE_GIT_COMMIT
#define GRAINSCOPE_GIT_COMMIT "unknown"
#endif

namespace gs {

namespace {
std::string utcNow() {
    std::time_t t = std::time(nullptr);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
    return buf;
}
} // namespace

std::string snapshotName(std::int64_t step) { return fmt::format("{:010d}", step); }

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

void Recorder::openSeries(std::size_t cut_to) {
    series_group_ = h5::openOrCreateGroup(file_, "series");
    series_ = std::make_unique<h5::Series>(series_group_, sampleNames(), cut_to);
    h5::openOrCreateGroup(file_, "snapshots");
    h5::openOrCreateGroup(file_, "events");
}

std::unique_ptr<Recorder> Recorder::create(const std::string& path, const SceneParams& scene) {
    const bool existed = std::filesystem::exists(path);
    FileLock lock = FileLock::acquire(path, /*create=*/true);
    try {
        h5::Handle f = h5::createFile(path);
        h5::setAttr(f, "grainscope_version", std::string(GRAINSCOPE_VERSION));
        h5::setAttr(f, "git_commit", std::string(GRAINSCOPE_GIT_COMMIT));
        h5::setAttr(f, "created_utc", utcNow());
        h5::setAttr(f, "wall_seconds", 0.0);
        h5::setAttr(f, "steps_run", std::int64_t(0));
        const std::string text = sceneToToml(scene);
        h5::writeString(f, "scene", text);
        h5::setAttr(f, "scene_fnv1a", static_cast<std::int64_t>(fnv1a(text)));
        auto r = std::unique_ptr<Recorder>(new Recorder(path, std::move(lock), std::move(f)));
        r->openSeries(h5::Series::kKeepRows);
        r->flush();
        return r;
    } catch (...) {
        if (!existed) std::filesystem::remove(path);
        throw;
    }
}

std::unique_ptr<Recorder> Recorder::open(const std::string& path) {
    FileLock lock = FileLock::acquire(path, /*create=*/false);
    h5::Handle f = h5::openFile(path, /*writable=*/true);
    return std::unique_ptr<Recorder>(new Recorder(path, std::move(lock), std::move(f)));
}

void Recorder::rollBack(const CheckpointInfo& info, std::int64_t step, double t) {
    openSeries(static_cast<std::size_t>(info.series_rows));
    // Snapshots and events of later steps were written after the checkpoint.
    h5::Handle snaps = h5::openGroup(file_, "snapshots");
    for (const std::string& name : h5::children(snaps)) {
        const bool ours = name.size() == 10 && name.find_first_not_of("0123456789") == std::string::npos;
        if (ours && std::stoll(name) > step) h5::remove(snaps, name);
    }
    h5::Handle events = h5::openGroup(file_, "events");
    for (const std::string& name : h5::children(events))
        if (h5::getAttrInt(h5::openGroup(events, name), "step") > step) h5::remove(events, name);
    h5::setAttr(file_, "steps_run", info.steps_run);
    h5::setAttr(file_, "wall_seconds", info.wall_seconds);
    last_checkpoint_time_ = t;
    flush(); // the cut reaches the file before anything new is written
}

void Recorder::beginSegment(const Simulation& sim) {
    segment_start_ = last_checkpoint_ = std::chrono::steady_clock::now();
    segment_step0_ = sim.state().step;
    steps_base_ = h5::getAttrInt(file_, "steps_run");
    wall_base_ = h5::getAttrDouble(file_, "wall_seconds");
    h5::removeAttr(file_, "last_stop"); // absent while running (and after a kill)
    flush();
}

double Recorder::segmentSeconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - segment_start_).count();
}

void Recorder::flush() { h5::flush(file_); }

void Recorder::onSample(const Simulation&, const Sample& s) {
    series_->append(sampleValues(s));
    flush();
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
    const State& st = sim.state();
    const Particles& p = st.particles;
    faultPoint("snapshot-begin");
    h5::Handle snaps = h5::openOrCreateGroup(file_, "snapshots");
    const std::string name = snapshotName(st.step);
    h5::remove(snaps, name);
    h5::Handle g = h5::openOrCreateGroup(snaps, name);
    h5::setAttr(g, "t", st.time);
    h5::setAttr(g, "step", st.step);
    h5::setAttr(g, "f_y", st.walls.f_applied_y);
    h5::setAttr(g, "f_x", st.walls.f_applied_x);
    h5::setAttr(g, "phase", std::int64_t(static_cast<int>(st.protocol.phase)));

    // Disks in id order, so that row k is disk k in every snapshot.
    const Index n = p.size();
    std::vector<Index> slot(n);
    for (Index k = 0; k < n; ++k) slot[p.id[k]] = k;
    std::vector<double> x(2 * n), v(2 * n), theta(n), omega(n), r(n);
    for (Index id = 0; id < n; ++id) {
        const Index k = slot[id];
        x[2 * id] = p.x[k];
        x[2 * id + 1] = p.y[k];
        v[2 * id] = p.vx[k];
        v[2 * id + 1] = p.vy[k];
        theta[id] = p.theta[k];
        omega[id] = p.omega[k];
        r[id] = p.r[k];
    }
    h5::writeDoubles(g, "x", x, 2);
    h5::writeDoubles(g, "v", v, 2);
    h5::writeDoubles(g, "theta", theta);
    h5::writeDoubles(g, "omega", omega);
    h5::writeDoubles(g, "r", r);
    const auto& w = st.walls;
    h5::writeDoubles(g, "walls", {w.x_left, w.x_right, w.y_bottom, w.y_top});

    // Touching pairs: ij (ids, i < j), status 0 = C / 1 = S, forces, contact point and
    // the normal from i to j. The force on j is fn n + ft t with t = (-n_y, n_x).
    const PairList& c = st.pairs;
    std::vector<std::int64_t> ij, status;
    std::vector<double> fn, ft, point, normal;
    for (Index k = 0; k < c.size(); ++k) {
        if (c.status[k] == ContactStatus::Open) continue;
        Index a = c.i[k], b = c.j[k];
        if (p.id[a] > p.id[b]) std::swap(a, b);
        const Real dx = p.x[b] - p.x[a], dy = p.y[b] - p.y[a];
        const Real d = std::hypot(dx, dy);
        const Real nx = dx / d, ny = dy / d;
        // The engine stores ft as the force on slot i along perp((x_i - x_j)/d). Reversing
        // both the normal and the disk flips the sign twice, so with n from the smaller id
        // to the larger, ft is the force on the larger-id disk along perp(n) in either order.
        const Real along = p.r[a] - Real(0.5) * (p.r[a] + p.r[b] - d);
        ij.push_back(p.id[a]);
        ij.push_back(p.id[b]);
        status.push_back(c.status[k] == ContactStatus::Sliding ? 1 : 0);
        fn.push_back(c.fn[k]);
        ft.push_back(c.ft[k]);
        point.push_back(p.x[a] + along * nx);
        point.push_back(p.y[a] + along * ny);
        normal.push_back(nx);
        normal.push_back(ny);
    }
    h5::writeInts(g, "contact_ij", ij, 2);
    h5::writeInts(g, "contact_status", status);
    h5::writeDoubles(g, "contact_fn", fn);
    h5::writeDoubles(g, "contact_ft", ft);
    h5::writeDoubles(g, "contact_point", point, 2);
    h5::writeDoubles(g, "contact_normal", normal, 2);
}

void Recorder::writeCheckpoint(const Simulation& sim) {
    sim.checkState(); // throws NumericalError: a checkpoint only ever holds a good state
    CheckpointInfo info;
    info.series_rows = static_cast<std::int64_t>(series_->rows());
    info.steps_run = steps_base_ + (sim.state().step - segment_step0_);
    info.wall_seconds = wall_base_ + segmentSeconds();
    gs::writeCheckpoint(file_, sim.state(), info); // flushes
    last_checkpoint_ = std::chrono::steady_clock::now();
    last_checkpoint_time_ = sim.state().time;
}

void Recorder::onPhase(const Simulation& sim, Phase phase) {
    h5::Handle ev = h5::openOrCreateGroup(file_, "events");
    const State& st = sim.state();
    std::string name;
    if (phase == Phase::ParticleDamping) name = "particle_damping_start";
    else if (phase == Phase::Loading) name = "loading_start";
    else return;
    h5::Handle g = h5::openOrCreateGroup(ev, name);
    h5::setAttr(g, "t", st.time);
    h5::setAttr(g, "step", st.step);
    h5::setAttr(g, "ekin", sim.kineticEnergy());
    h5::setAttr(g, "ekin_walls", sim.wallKineticEnergy());
    h5::setAttr(g, "mean_overlap_ratio", meanOverlapRatio(sim));
    h5::setAttr(g, "lx", st.walls.lx());
    h5::setAttr(g, "ly", st.walls.ly());
    const Sample s = measure(sim);
    h5::setAttr(g, "contacts", s.contacts);
    flush();
}

void Recorder::onFailure(const Simulation& sim) {
    h5::Handle ev = h5::openOrCreateGroup(file_, "events");
    h5::Handle g = h5::openOrCreateGroup(ev, "failure");
    const ProtocolState& pr = sim.state().protocol;
    h5::setAttr(g, "t", pr.t_failure);
    h5::setAttr(g, "t_load", pr.t_failure - pr.t_load_start);
    h5::setAttr(g, "f_over_f0", pr.f_over_f0_failure);
    h5::setAttr(g, "step", pr.step_failure);
    flush();
}

void Recorder::finishSegment(const Simulation& sim, const std::string& stop) {
    h5::setAttr(file_, "wall_seconds", wall_base_ + segmentSeconds());
    h5::setAttr(file_, "steps_run", steps_base_ + (sim.state().step - segment_step0_));
    h5::setAttr(file_, "last_stop", stop);
    flush();
}

} // namespace gs
