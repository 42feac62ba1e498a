// The film of one precursor event: its window of snapshots, its zoom and its HUD lines.
#include "event_film.h"

#include "runfile/layout.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

namespace gs {

namespace {

// Which snapshot times there are (s is not empty), around the window [from, to] that holds none.
std::string timesAround(const std::vector<SnapshotInfo>& s, double from, double to) {
    const SnapshotInfo* before = nullptr;
    const SnapshotInfo* after = nullptr;
    for (const SnapshotInfo& i : s) {
        if (i.t < from && (!before || i.t > before->t)) before = &i;
        if (i.t > to && (!after || i.t < after->t)) after = &i;
    }
    std::size_t dense = 0;
    for (const SnapshotInfo& i : s) dense += i.dense;
    std::string near;
    if (before) near += fmt::format("t = {:.6g}{} before it", before->t, before->dense ? " (dense)" : "");
    if (before && after) near += " and ";
    if (after) near += fmt::format("t = {:.6g}{} after it", after->t, after->dense ? " (dense)" : "");
    return fmt::format("its {} snapshots ({} of them dense) go from t = {:.6g} to t = {:.6g}; the nearest are {}", s.size(),
                       dense, s.front().t, s.back().t, near);
}

} // namespace

EventFilm planEventFilm(const RunFileReader& file, const SceneParams& scene, const EventFilmRequest& request) {
    const std::string& path = file.path();
    const auto table = file.precursors();
    if (!table)
        throw EventFilmError(fmt::format(
            "{} has no precursor events (/events/precursors is missing): nothing to film with --event (a biaxial run "
            "detects them while it loads, with events.precursors on; `grainscope events {}` detects them from its series)",
            path, path));
    const std::size_t n = table->size();
    if (n == 0) throw EventFilmError(fmt::format("{} has no precursor events (/events/precursors is empty)", path));
    if (request.event < 0 || static_cast<std::size_t>(request.event) >= n)
        throw EventFilmError(fmt::format("{}: --event {} is out of range: the file has {} precursor event{} (--event 0 to {})",
                                         path, request.event, n, n == 1 ? "" : "s", n - 1));
    for (const auto& [name, v] : {std::pair{"--before", request.before}, std::pair{"--after", request.after}})
        if (!std::isnan(v) && !(v >= 0 && std::isfinite(v)))
            throw EventFilmError(fmt::format("{} {}: a time >= 0 (how long the film runs {} the event)", name, v,
                                             std::string(name) == "--before" ? "before the start of" : "after the end of"));
    EventFilm film;
    film.event = request.event;
    film.events = n;
    film.record = (*table)[static_cast<std::size_t>(request.event)];
    Precursor& p = film.record;
    if (!std::isfinite(p.t_end)) p.t_end = std::isfinite(p.t_min) ? p.t_min : p.t_start;
    film.before = std::isnan(request.before) ? scene.output.pretrigger : request.before;
    film.after = std::isnan(request.after) ? scene.output.dense_window : request.after;
    film.from = p.t_start - film.before;
    film.to = p.t_end + film.after;

    if (request.zoom) {
        namespace m = layout::event::measure;
        const auto columns = file.eventTable(layout::event::kPrecursors);
        const auto k = static_cast<std::size_t>(request.event);
        std::vector<std::string> missing;
        auto value = [&](const char* name) {
            const std::vector<double>* c = columns ? columns->find(name) : nullptr;
            if (!c || c->size() <= k) {
                missing.emplace_back(name);
                return std::numeric_limits<double>::quiet_NaN();
            }
            return (*c)[k];
        };
        film.x_epicentre = value(m::kXEpicentre);
        film.y_epicentre = value(m::kYEpicentre);
        film.radius = value(m::kRadius);
        const std::string columns_named = fmt::format("{}, {} and {}", m::kXEpicentre, m::kYEpicentre, m::kRadius);
        if (!missing.empty())
            throw EventFilmError(fmt::format(
                "{}: --zoom event needs the epicentre of event {}, but /events/precursors lacks the column{} {} (the "
                "catalogue was built before it measured where events happen): rebuild the catalogue with "
                "`grainscope events {}`",
                path, request.event, missing.size() == 1 ? "" : "s", fmt::join(missing, ", "), path));
        if (!std::isfinite(film.x_epicentre) || !std::isfinite(film.y_epicentre) || !(film.radius >= 0) ||
            !std::isfinite(film.radius))
            throw EventFilmError(fmt::format(
                "{}: --zoom event needs the epicentre of event {}, but its {} in /events/precursors are not all finite "
                "(x = {}, y = {}, radius = {}: NaN where the catalogue could not measure it, such as without a snapshot "
                "near its E_kin peak): rebuild the catalogue with `grainscope events {}`",
                path, request.event, columns_named, film.x_epicentre, film.y_epicentre, film.radius, path));
    }

    const std::vector<SnapshotInfo>& all = file.snapshots(/*with_force=*/scene.type == SceneType::Biaxial);
    if (all.empty())
        throw EventFilmError(fmt::format("{} has no snapshots to film (set output.snapshot_interval when running)", path));
    for (const SnapshotInfo& s : all)
        if (s.t >= film.from && s.t <= film.to) film.frames.push_back(s);
    std::stable_sort(film.frames.begin(), film.frames.end(),
                     [](const SnapshotInfo& a, const SnapshotInfo& b) { return a.t < b.t; });
    if (film.frames.empty())
        throw EventFilmError(fmt::format(
            "{}: no snapshot in the window of event {} (t = {:.6g} - {:.6g} to {:.6g} + {:.6g}, i.e. [{:.6g}, {:.6g}]); "
            "{} (widen it with --before/--after; a run keeps dense snapshots around an event every "
            "output.dense_snapshot_interval)",
            path, request.event, p.t_start, film.before, p.t_end, film.after, film.from, film.to,
            timesAround(all, film.from, film.to)));
    return film;
}

double eventZoomHalfWidth(const EventFilm& film, const std::vector<double>& r) {
    double mean_d = 0;
    for (double x : r) mean_d += 2 * x;
    if (!r.empty()) mean_d /= static_cast<double>(r.size());
    return std::max(3 * film.radius, kZoomMinDiameters * mean_d);
}

render::RenderSettings eventZoom(const EventFilm& film, const render::RenderSettings& s, const render::Frame& frame,
                                 const std::vector<double>& r) {
    return render::zoomedOn(s, frame, film.x_epicentre, film.y_epicentre, eventZoomHalfWidth(film, r));
}

std::vector<std::string> eventHudLines(const EventFilm& film, double t) {
    const Precursor& p = film.record;
    std::vector<std::string> lines;
    lines.push_back(fmt::format("event {} of {}{}   t - t_start = {:+.3f}", film.event, film.events,
                                p.complete ? "" : " (open)", t - p.t_start));
    lines.push_back(fmt::format("f/f0 = {:.4f} at its start", p.f_over_f0));
    lines.push_back(fmt::format("M_s {:.4g} -> {:.4g} (drop {:.3g}%)", p.sliding_before, p.sliding_min,
                                100 * p.drop_fraction));
    lines.push_back(fmt::format("E_kin peak {:.3e} at t - t_start = {:+.3f}", p.ekin_peak, p.t_ekin_peak - p.t_start));
    return lines;
}

} // namespace gs
