// `grainscope render` and `grainscope movie`: pictures of a recorded run from its snapshots.
#include "render_commands.h"

#include "commands.h"
#include "event_film.h"
#include "film/frames.h"
#include "output_rule.h"
#include "render/movie.h"
#include "render/png.h"
#include "render/renderer.h"
#include "runfile/run_reader.h"
#include "runfile/snapshot.h"
#include "runfile/snapshot_state.h"
#include "engine/simulation.h"
#include "scene/scene_file.h"
#include "render/views.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <optional>
#include <stdexcept>
#include <unistd.h>

namespace gs {

namespace {

// A snapshot of the list with its load (f_y / f0; 0 for scenes without walls).
struct SnapInfo : SnapshotInfo {
    double f_over_f0 = 0;
};

std::vector<SnapInfo> listSnapshots(const RunFileReader& f, const SceneParams& scene) {
    const bool biaxial = scene.type == SceneType::Biaxial;
    std::vector<SnapInfo> out;
    for (const SnapshotInfo& s : f.snapshots(/*with_force=*/biaxial)) {
        SnapInfo i;
        static_cast<SnapshotInfo&>(i) = s;
        i.f_over_f0 = biaxial ? s.f_y / scene.walls.f0 : 0;
        out.push_back(i);
    }
    return out;
}

std::string describe(const std::vector<SnapInfo>& s) {
    if (s.empty()) return "it has no snapshots";
    std::string list;
    const std::size_t show = std::min<std::size_t>(s.size(), 12);
    for (std::size_t k = 0; k < show; ++k) {
        const SnapInfo& i = s[k * (s.size() - 1) / std::max<std::size_t>(1, show - 1)];
        list += fmt::format("\n  step {} (t = {:.6g}{}{})", i.step, i.t,
                            i.phase == 2 ? fmt::format(", f/f0 = {:.5g}", i.f_over_f0) : std::string(),
                            i.dense ? ", dense" : "");
    }
    return fmt::format("it has {} snapshots, from step {} (t = {:.6g}) to step {} (t = {:.6g}){}{}", s.size(),
                       s.front().step, s.front().t, s.back().step, s.back().t, s.size() > show ? ", among them:" : ":",
                       list);
}

class UsageError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// A fixed colour range the view can take: ke's scale is logarithmic (lo > 0).
void checkRangeFor(const render::RenderSettings& rs, render::View v, const std::string& name) {
    if (rs.range && (v == render::View::Ke || v == render::View::KeNonaffine) && !(rs.range->lo > 0))
        throw UsageError(fmt::format("--range {},{}: the {} view's scale is logarithmic: LO must be a kinetic energy > 0 "
                                     "(e.g. --range 1e-12,1e-6)",
                                     rs.range->lo, rs.range->hi, name));
}

// --size, --zoom and --no-hud as a [render] section would give them, then renderSettings.
render::RenderSettings settingsFrom(const PictureOptions& o) {
    RenderParams r;
    if (!o.size.empty()) {
        int w = 0, h = 0;
        char x = 0, rest = 0;
        if (std::sscanf(o.size.c_str(), "%d%c%d%c", &w, &x, &h, &rest) != 3 || x != 'x' || w < 16 || h < 16 ||
            w > 8192 || h > 8192 || w % 2 || h % 2)
            throw UsageError(fmt::format("--size {}: expected WIDTHxHEIGHT with even sizes in 16 .. 8192, e.g. 1280x720",
                                         o.size));
        r.width = w;
        r.height = h;
    }
    if (!o.zoom.empty()) {
        double z[4];
        char c1 = 0, c2 = 0, c3 = 0, rest = 0;
        if (std::sscanf(o.zoom.c_str(), "%lf%c%lf%c%lf%c%lf%c", &z[0], &c1, &z[1], &c2, &z[2], &c3, &z[3], &rest) != 7 ||
            c1 != ',' || c2 != ',' || c3 != ',' || !(z[2] > z[0]) || !(z[3] > z[1]))
            throw UsageError(fmt::format("--zoom {}: expected x0,y0,x1,y1 (the packing's coordinates, y up) with "
                                         "x1 > x0 and y1 > y0",
                                         o.zoom));
        r.zoom = {z[0], z[1], z[2], z[3]};
    }
    r.hud = !o.no_hud;
    r.legend = !o.no_legend;
    render::RenderSettings rs = renderSettings(r);
    if (!o.range.empty() && o.range != "run") {
        double lo = 0, hi = 0;
        char comma = 0, rest = 0;
        if (std::sscanf(o.range.c_str(), "%lf%c%lf%c", &lo, &comma, &hi, &rest) != 3 || comma != ',' ||
            !std::isfinite(lo) || !std::isfinite(hi) || !(hi > lo))
            throw UsageError(fmt::format("--range {}: expected LO,HI with HI > LO (the colour scale of every frame, in "
                                         "the view's units: ke a kinetic energy per disk, rotation radians, "
                                         "displacement a length){}",
                                         o.range, "; movie also takes --range run (the largest scale of its frames)"));
        rs.range = render::ColourRange{lo, hi, "--range"};
    }
    return rs;
}

void checkOutput(const std::string& out, const char* ext, bool force) {
    namespace fs = std::filesystem;
    if (out.empty()) throw UsageError(fmt::format("-o is required: the {} file to write", ext));
    if (!fs::is_directory(out) && fs::path(out).extension() != ext)
        throw UsageError(fmt::format("-o {}: the file must end in {}", out, ext));
    checkOutputFile(out, force, "-o");
}

// --zoom must show some of the packing: a rectangle beside it would draw a blank image.
void checkZoomHoldsDisks(const SnapshotData& d, const render::RenderSettings& rs, const std::string& zoom) {
    double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
    bool any = false;
    for (std::size_t k = 0; k < d.r.size(); ++k) {
        const double x = d.x[2 * k], y = d.x[2 * k + 1], r = d.r[k];
        x0 = std::min(x0, x - r), x1 = std::max(x1, x + r), y0 = std::min(y0, y - r), y1 = std::max(y1, y + r);
        any = any || (x + r > rs.zx0 && x - r < rs.zx1 && y + r > rs.zy0 && y - r < rs.zy1);
    }
    if (!any)
        throw UsageError(fmt::format("--zoom {}: the rectangle holds no disk of snapshot step {}; the packing spans "
                                     "x = {:.4g} .. {:.4g}, y = {:.4g} .. {:.4g}",
                                     zoom, d.step, x0, x1, y0, y1));
}

template <class F>
int guarded(const std::string& file, F&& body) {
    h5::silenceErrors();
    try {
        return body();
    } catch (const UsageError& e) {
        std::fprintf(stderr, "grainscope: %s\n", e.what());
        return kExitUsage;
    } catch (const h5::H5Error& e) {
        const std::string m = e.what();
        std::fprintf(stderr, "grainscope: %s\n", m.rfind(file, 0) == 0 ? m.c_str() : (file + ": " + m).c_str());
        return kExitUsage;
    } catch (const SceneError& e) {
        std::fprintf(stderr, "grainscope: %s\n", e.what());
        return kExitUsage;
    } catch (const std::invalid_argument& e) { // OutputRefused among them
        std::fprintf(stderr, "grainscope: %s\n", e.what());
        return kExitUsage;
    } catch (const std::runtime_error& e) { // PNG, movie or GL failures name their path
        std::fprintf(stderr, "grainscope: %s\n", e.what());
        return kExitUsage;
    }
}

} // namespace

namespace {

// One view of one snapshot into a PNG. Throws UsageError when the view has nothing to show
// there (rotation and displacement outside the loading, a mode not computed, an empty zoom).
void drawStill(const RunFileReader& f, const SceneParams& scene, const SnapInfo& snap, const std::string& view_name,
               const render::RenderSettings& rs, const std::string& zoom, const std::string& output) {
    const bool mode = view_name == "mode";
    const render::View view = mode ? render::View::Velocity : render::parseView(view_name);
    const SnapshotData d = f.snapshot(snap);
    FrameContext ctx = contextFromFile(f, scene, d.t);
    if ((view == render::View::Rotation || view == render::View::Displacement) && (!ctx.has_reference || snap.phase != 2))
        throw UsageError(fmt::format(
            "--view {}: snapshot step {} (t = {:.6g}) is {}: the {} view measures from the loading's start, so it "
            "has nothing to show there; pick a loading snapshot (--load, or --time after the loading's start{})",
            view_name, snap.step, snap.t, snap.phase != 2 ? "not in the loading" : "of a run without a loading start",
            view_name, ctx.loading_started ? fmt::format(" at t = {:.6g}", ctx.t_load_start) : std::string()));
    if (!zoom.empty()) checkZoomHoldsDisks(d, rs, zoom);
    if (render::needsOf(view).changed) seedPreviousStatus(ctx, f, scene, d.t); // changed since the snapshot before
    render::Frame frame = buildFrame(d, scene, render::needsOf(view), ctx);
    if (mode) {
        const std::string& file = f.path();
        const auto stored = f.snapshotMode(snap);
        if (!stored)
            throw UsageError(fmt::format("{}: snapshot step {} holds no mode: run `grainscope modes {} --step {}` first",
                                         file, snap.step, file, snap.step));
        const auto& u = stored->vector;
        const auto& lambda = stored->eigenvalues;
        if (u.size() != 3 * d.r.size())
            throw UsageError(fmt::format("{}: snapshot step {} has a mode_vector of the wrong size", file, snap.step));
        for (std::size_t k = 0; k < d.r.size(); ++k) {
            frame.vx[k] = static_cast<float>(u[3 * k]);
            frame.vy[k] = static_cast<float>(u[3 * k + 1]);
        }
        // The lowest eigenvector of K's symmetric part: along it v.K.v = lambda v.v (a negative
        // lambda is a direction of negative v.K.v, not by itself an instability: K is not
        // symmetric where contacts slide).
        frame.vector_label =
            fmt::format("lowest eigenvector of sym(K), lambda = {:.4g}", lambda.empty() ? 0.0 : lambda.front());
        frame.view_label = "mode";
    }
    render::Renderer r(rs);
    render::writePng(output, r.draw(frame, view));
    if (!r.layout().dropped.empty()) std::fprintf(stderr, "grainscope: %s\n", r.layout().dropped.c_str());
}

} // namespace

int renderCommand(const RenderOptions& o) {
    return guarded(o.file, [&] {
        const bool all_views = o.view == "all";
        const bool batch = all_views || o.each_snapshot;
        if (!all_views && o.view != "mode") render::parseView(o.view); // an unknown view before anything is read
        if (!batch) checkOutput(o.output, ".png", o.force);
        else if (o.output.empty()) throw UsageError("-o is required: the directory to write the PNGs into");
        else if (std::filesystem::path(o.output).extension() == ".png")
            throw UsageError(fmt::format("-o {}: {} writes several PNGs: give a directory", o.output,
                                         all_views ? "--view all" : "--each-snapshot"));
        if (all_views && o.each_snapshot)
            throw UsageError("--view all and --each-snapshot together would draw every view of every snapshot: pick one");
        const bool by_step = o.has_step || o.step >= 0;
        const bool has_time = o.has_time || std::isfinite(o.time), has_load = o.has_load || std::isfinite(o.load);
        const int given = by_step + has_time + has_load;
        if (o.each_snapshot) {
            if (given != 0)
                throw UsageError("--each-snapshot draws every snapshot in --from .. --to: --step, --time and --load "
                                 "are for one moment");
        } else {
            if (std::isfinite(o.from) || std::isfinite(o.to))
                throw UsageError("--from and --to are for --each-snapshot (one view of every snapshot in the range)");
            if (given != 1)
                throw UsageError(fmt::format("give exactly one of --step, --time and --load (the moment to draw; {} given)",
                                             given == 0 ? "none" : "several"));
        }
        if (has_time && !std::isfinite(o.time))
            throw UsageError(fmt::format("--time {}: expected a finite run time t, e.g. --time 60", o.time));
        if (has_load && !std::isfinite(o.load))
            throw UsageError(fmt::format("--load {}: expected a finite load f/f0, e.g. --load 1.7", o.load));
        if (by_step && o.step < 0) throw UsageError(fmt::format("--step {}: a step is >= 0", o.step));
        if (o.range == "run")
            throw UsageError("--range run is for movie (the largest scale of its frames); a still takes --range LO,HI");
        render::RenderSettings rs = settingsFrom(o);
        if (o.view == "all") checkRangeFor(rs, render::View::Ke, "ke");
        else if (o.view != "mode") checkRangeFor(rs, render::parseView(o.view), o.view);
        const RunFileReader f(o.file);
        const SceneParams scene = parseStoredScene(f.sceneText(), o.file + ":/scene");
        const auto snaps = listSnapshots(f, scene);
        if (snaps.empty())
            throw UsageError(fmt::format("{} has no snapshots to draw (set output.snapshot_interval when running)", o.file));
        namespace fs = std::filesystem;
        if (o.each_snapshot) {
            std::vector<const SnapInfo*> in;
            for (const SnapInfo& s : snaps)
                if (s.t >= o.from && s.t <= o.to) in.push_back(&s);
            if (in.empty())
                throw UsageError(fmt::format("{}: no snapshot in t = [{}, {}]; {}", o.file, o.from, o.to, describe(snaps)));
            std::vector<std::string> names;
            for (const SnapInfo* s : in) names.push_back(fmt::format("{}-{}.png", o.view, snapshotName(s->step)));
            checkOutputFiles(o.output, names, o.force, "-o");
            fs::create_directories(o.output);
            int skipped = 0;
            for (std::size_t k = 0; k < in.size(); ++k) {
                try {
                    drawStill(f, scene, *in[k], o.view, rs, o.zoom, (fs::path(o.output) / names[k]).string());
                } catch (const UsageError& e) {
                    if (o.view != "rotation" && o.view != "displacement") throw;
                    ++skipped; // outside the loading: nothing to draw there
                }
                if (!o.quiet && isatty(fileno(stderr))) std::fprintf(stderr, "\rgrainscope: %zu / %zu", k + 1, in.size());
            }
            std::fprintf(stderr, "%sgrainscope: %s: view %s of %zu snapshots (t = %.6g .. %.6g) -> %s/%s\n",
                         !o.quiet && isatty(fileno(stderr)) ? "\n" : "", o.file.c_str(), o.view.c_str(),
                         in.size() - skipped, in.front()->t, in.back()->t, o.output.c_str(),
                         skipped ? fmt::format(" ({} before the loading skipped: the view measures from its start)",
                                               skipped).c_str() : "");
            return static_cast<int>(kExitOk);
        }
        const SnapInfo* best = nullptr;
        auto key = [&](const SnapInfo& s) {
            return by_step ? static_cast<double>(s.step) : has_time ? s.t : s.f_over_f0;
        };
        const char* what = by_step ? "--step" : has_time ? "--time" : "--load";
        const double want = by_step ? static_cast<double>(o.step) : has_time ? o.time : o.load;
        std::vector<const SnapInfo*> pool;
        for (const SnapInfo& s : snaps)
            if (has_load ? s.phase == 2 : true) pool.push_back(&s);
        if (pool.empty())
            throw UsageError(fmt::format("--load {}: {} has no snapshot of the loading phase; {}", o.load, o.file,
                                         describe(snaps)));
        double lo = key(*pool.front()), hi = lo;
        for (const SnapInfo* s : pool) {
            lo = std::min(lo, key(*s));
            hi = std::max(hi, key(*s));
        }
        const double slack = pool.size() > 1 ? (hi - lo) / static_cast<double>(pool.size() - 1) : 0;
        if (want < lo - slack || want > hi + slack)
            throw UsageError(fmt::format("{} {} is outside the run's snapshots: {}", what, want, describe(snaps)));
        for (const SnapInfo* s : pool)
            if (!best || std::abs(key(*s) - want) < std::abs(key(*best) - want)) best = s;
        const std::string where = fmt::format("snapshot step {} (t = {:.6g}{})", best->step, best->t,
                                              best->phase == 2 ? fmt::format(", f/f0 = {:.5g}", best->f_over_f0) : "");
        if (all_views) {
            std::vector<std::string> views, names;
            for (render::View v : render::kAllViews) {
                views.emplace_back(render::viewName(v));
                names.push_back(views.back() + ".png");
            }
            checkOutputFiles(o.output, names, o.force, "-o");
            fs::create_directories(o.output);
            std::string skipped;
            for (std::size_t k = 0; k < views.size(); ++k) {
                try {
                    drawStill(f, scene, *best, views[k], rs, o.zoom, (fs::path(o.output) / names[k]).string());
                } catch (const UsageError& e) {
                    if (views[k] != "rotation" && views[k] != "displacement") throw;
                    skipped += (skipped.empty() ? "" : ", ") + views[k];
                }
            }
            std::fprintf(stderr, "grainscope: %s: every view of %s -> %s/VIEW.png%s\n", o.file.c_str(), where.c_str(),
                         o.output.c_str(),
                         skipped.empty() ? "" : fmt::format(" ({} skipped: not in the loading)", skipped).c_str());
            return static_cast<int>(kExitOk);
        }
        drawStill(f, scene, *best, o.view, rs, o.zoom, o.output);
        if (!o.quiet)
            std::fprintf(stderr, "grainscope: %s: view %s of %s -> %s\n", o.file.c_str(), o.view.c_str(), where.c_str(),
                         o.output.c_str());
        return static_cast<int>(kExitOk);
    });
}

int movieCommand(const MovieOptions& o) {
    return guarded(o.file, [&] {
        const render::View view = render::parseView(o.view);
        checkOutput(o.output, ".mp4", o.force);
        const bool zoom_event = o.zoom == "event";
        if (zoom_event && !o.has_event)
            throw UsageError("--zoom event zooms on a precursor event's epicentre: give --event K too");
        if (o.has_event && (std::isfinite(o.from) || std::isfinite(o.to)))
            throw UsageError(fmt::format("--event {} films the event's own window: give --before/--after (how long "
                                         "before its start and after its end) instead of --from/--to",
                                         o.event));
        if (!o.has_event && (!std::isnan(o.before) || !std::isnan(o.after)))
            throw UsageError("--before and --after are for --event K (the film of a precursor event)");
        PictureOptions picture = o;
        if (zoom_event) picture.zoom.clear();
        render::RenderSettings rs = settingsFrom(picture);
        checkRangeFor(rs, view, o.view);
        if (o.range == "run" && !render::hasColourScale(view))
            throw UsageError(fmt::format("--range run: the {} view has no colour scale to fix (ke, rotation and "
                                         "displacement have)",
                                         o.view));
        if (o.fps < 1 || o.fps > 240) throw UsageError(fmt::format("--fps {}: must be in 1 .. 240", o.fps));
        if (o.from > o.to) throw UsageError(fmt::format("--from {} is after --to {}", o.from, o.to));
        const RunFileReader f(o.file);
        const SceneParams scene = parseStoredScene(f.sceneText(), o.file + ":/scene");
        if ((o.has_every || !std::isnan(o.every)) && !(o.every > 0 && std::isfinite(o.every)))
            throw UsageError(fmt::format("--every {}: expected the run time between frames, > 0 (e.g. --every 0.1)", o.every));
        if (o.rebuild && std::isnan(o.every))
            throw UsageError("--rebuild steps the state between snapshots to a uniform grid: give --every DT too");
        if (o.has_event && !std::isnan(o.every))
            throw UsageError("--every is for films of a time range; --event K films the event's own snapshots");
        std::vector<SnapshotInfo> pick; // the snapshot each frame comes from
        std::vector<double> at;         // each frame's run time (the snapshot's, or the grid's)
        std::optional<EventFilm> film;
        std::size_t from_snapshots = 0; // how many distinct snapshots the frames come from
        if (o.has_event) {
            film = planEventFilm(f, scene, {o.event, o.before, o.after, zoom_event});
            pick = film->frames;
            for (const SnapshotInfo& p : pick) at.push_back(p.t);
            from_snapshots = pick.size();
        } else {
            const auto snaps = listSnapshots(f, scene);
            if (snaps.empty()) throw UsageError(fmt::format("{} has no snapshots to film", o.file));
            if (std::isnan(o.every)) {
                for (const SnapInfo& s : snaps)
                    if (s.t >= o.from && s.t <= o.to) pick.push_back(s), at.push_back(s.t);
                if (pick.empty())
                    throw UsageError(fmt::format("{}: no snapshot in t = [{}, {}]; {}", o.file, o.from, o.to, describe(snaps)));
                from_snapshots = pick.size();
            } else {
                std::vector<SnapInfo> sorted = snaps;
                std::stable_sort(sorted.begin(), sorted.end(), [](const SnapInfo& a, const SnapInfo& b) { return a.t < b.t; });
                const double t0 = std::max(o.from, sorted.front().t), t1 = std::min(o.to, sorted.back().t);
                if (!(t1 >= t0))
                    throw UsageError(fmt::format("{}: t = [{}, {}] is outside the snapshots; {}", o.file, o.from, o.to,
                                                 describe(snaps)));
                const auto frames = static_cast<std::size_t>(std::floor((t1 - t0) / o.every + 1e-9)) + 1;
                if (frames > 100000)
                    throw UsageError(fmt::format("--every {}: {} frames for t = {} .. {}; more than 100000 is surely a slip",
                                                 o.every, frames, t0, t1));
                std::int64_t last_step = -1;
                for (std::size_t k = 0; k < frames; ++k) {
                    const double t = t0 + static_cast<double>(k) * o.every;
                    const SnapInfo* src = nullptr;
                    if (o.rebuild) { // the latest snapshot at or before t
                        for (const SnapInfo& s : sorted)
                            if (s.t <= t + 1e-12) src = &s;
                    } else {
                        for (const SnapInfo& s : sorted)
                            if (!src || std::abs(s.t - t) < std::abs(src->t - t)) src = &s;
                    }
                    pick.push_back(*src);
                    at.push_back(o.rebuild ? t : src->t);
                    if (src->step != last_step) ++from_snapshots, last_step = src->step;
                }
            }
        }
        if (!o.quiet) {
            double spread = 0; // the largest gap between frames in run time: a film that slows down
            double smallest = INFINITY;
            for (std::size_t k = 1; k < at.size(); ++k) {
                spread = std::max(spread, at[k] - at[k - 1]);
                smallest = std::min(smallest, at[k] - at[k - 1]);
            }
            std::string grid;
            if (!std::isnan(o.every))
                grid = o.rebuild ? fmt::format(", every {} of run time, rebuilt and stepped from {} snapshots", o.every,
                                               from_snapshots)
                                 : fmt::format(", every {} of run time, each the nearest of {} snapshots", o.every,
                                               from_snapshots);
            else if (at.size() > 2 && spread > 1.5 * smallest)
                grid = fmt::format(", one a snapshot: {:.3g} to {:.3g} of run time apart, so the film's pace changes "
                                   "(the trigger's dense snapshots); --every DT for a uniform grid",
                                   smallest, spread);
            else
                grid = ", one a snapshot";
            std::fprintf(stderr, "grainscope: %s: %zu frames (t = %.6g .. %.6g%s) -> %.1f s at %d fps\n", o.file.c_str(),
                         at.size(), at.front(), at.back(), grid.c_str(), static_cast<double>(at.size()) / o.fps, o.fps);
        }
        rs.hold_layout = true; // one layout for the whole film
        FrameContext ctx = contextFromFile(f, scene, std::numeric_limits<double>::infinity());
        const auto full_history = ctx.history;
        if (o.range == "run") {
            // A first pass over the film's snapshots: the largest scale any of its frames takes
            // by itself, held for all (--rebuild: the snapshots the frames are stepped from).
            double top = 0;
            std::size_t read = 0;
            std::int64_t last = -1;
            FrameContext pass = ctx;
            for (const SnapshotInfo& p : pick) {
                if (p.step == last) continue;
                last = p.step;
                ++read;
                top = std::max(top, render::ownScaleTop(buildFrame(f.snapshot(p), scene, render::needsOf(view), pass), view));
            }
            if (!(top > 0))
                throw UsageError(fmt::format("--range run: no frame of the film has anything to scale in the {} view "
                                             "(before the loading, rotation and displacement are 0)",
                                             o.view));
            rs.range = render::rangeFromTop(view, top);
            rs.range->note = fmt::format("over {} snapshots", read);
            if (!o.quiet)
                std::fprintf(stderr, "grainscope: colour range %.4g .. %.4g, the largest scale of the film's %zu "
                                     "snapshots, for every frame\n",
                             rs.range->lo, rs.range->hi, read);
        }
        if (zoom_event) { // the box of the film's first snapshot (a copy of the context: frames are built afresh below)
            const SnapshotData first = f.snapshot(pick.front());
            FrameContext scratch = ctx;
            rs = eventZoom(*film, rs, buildFrame(first, scene, render::FrameNeeds{}, scratch), first.r);
        }
        render::Renderer r(rs);
        render::MovieSettings ms;
        ms.fps = o.fps;
        ms.crf = o.crf;
        ms.preset = o.preset;
        ms.threads = 1;
        render::MovieWriter movie(o.output, rs.width, rs.height, ms);
        const auto t_start = std::chrono::steady_clock::now();
        auto last_line = t_start;
        std::unique_ptr<Simulation> sim; // --rebuild: the state stepped between snapshots
        std::int64_t sim_source = -1;
        std::optional<SnapshotData> held; // the last snapshot read (a grid reads one several times)
        if (render::needsOf(view).changed) seedPreviousStatus(ctx, f, scene, at.front()); // the first frame's reference
        for (std::size_t k = 0; k < pick.size(); ++k) {
            SnapshotData d;
            if (o.rebuild) {
                if (!sim || sim_source != pick[k].step) {
                    sim = std::make_unique<Simulation>(simulationFromSnapshot(f.snapshot(pick[k]), scene, f.file()));
                    sim_source = pick[k].step;
                }
                while (sim->state().time + 0.5 * sim->dt() < at[k] && !sim->done()) sim->step();
                d = collectSnapshot(*sim);
            } else {
                if (!held || held->step != pick[k].step) held = f.snapshot(pick[k]);
                d = *held;
            }
            // The HUD's history up to this frame.
            const auto end = std::upper_bound(ctx.history_t.begin(), ctx.history_t.end(), d.t) - ctx.history_t.begin();
            ctx.history.assign(full_history.begin(), full_history.begin() + end);
            render::Frame frame = buildFrame(d, scene, render::needsOf(view), ctx);
            if (film) frame.notes = eventHudLines(*film, d.t);
            movie.add(r.draw(frame, view));
            if (k == 0 && !r.layout().dropped.empty()) std::fprintf(stderr, "grainscope: %s\n", r.layout().dropped.c_str());
            const auto now = std::chrono::steady_clock::now();
            const bool tty = isatty(fileno(stderr)) != 0;
            if (!o.quiet && (tty || now - last_line > std::chrono::seconds(10) || k + 1 == pick.size())) {
                const double spent = std::chrono::duration<double>(now - t_start).count();
                const double eta = spent / static_cast<double>(k + 1) * static_cast<double>(pick.size() - k - 1);
                std::fprintf(stderr, "%sgrainscope: frame %zu / %zu, %.0f s, ETA %.0f s%s", tty ? "\r" : "", k + 1,
                             pick.size(), spent, eta, tty ? "   " : "\n");
                last_line = now;
            }
        }
        movie.finish();
        if (!o.quiet) {
            std::string what;
            if (film) {
                what = fmt::format("event {} of {} (t_start = {:.6g}, t_end = {:.6g}; window [{:.6g}, {:.6g}]), ", film->event,
                                   film->events, film->record.t_start, film->record.t_end, film->from, film->to);
            }
            std::string zoom;
            if (zoom_event)
                zoom = fmt::format(", zoom [{:.6g}, {:.6g}] x [{:.6g}, {:.6g}] about the epicentre ({:.6g}, {:.6g}), "
                                   "radius {:.6g}",
                                   rs.zx0, rs.zx1, rs.zy0, rs.zy1, film->x_epicentre, film->y_epicentre, film->radius);
            std::fprintf(stderr, "%sgrainscope: %s: %s%zu frames (t = %.6g .. %.6g, view %s%s) -> %s\n",
                         isatty(fileno(stderr)) ? "\n" : "", o.file.c_str(), what.c_str(), pick.size(), at.front(),
                         at.back(), o.view.c_str(), zoom.c_str(), o.output.c_str());
        }
        return static_cast<int>(kExitOk);
    });
}

} // namespace gs
