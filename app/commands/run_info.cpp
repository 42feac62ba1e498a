// `grainscope info`: the summary of a run file.
#include "runfile/checkpoint.h"
#include "commands.h"
#include "events_command.h"
#include "runfile/run_file.h"
#include "runfile/run_reader.h"
#include "scene/scene_file.h"
#include "engine/stability.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <vector>

namespace gs {

namespace {

struct Field {
    std::string key, text; // JSON key, human-readable line
    double value;
    bool is_int = false;
    bool always = false; // print the text even when the value does not exist
};

std::string jsonNumber(double v, bool is_int) {
    if (!std::isfinite(v)) return "null";
    if (is_int) return fmt::format("{}", static_cast<long long>(v));
    return fmt::format("{:.17g}", v);
}

// ---- The paper's Table 1: two regimes, before and after the maximum of M_s ----

const char* kNotRecorded = "n/a (not recorded)";

// The sign of the least-squares slope of y against x over the rows `idx` (NaN pairs skipped).
// The tolerance: "flat" unless the fitted line's change over the regime, |slope| (x_max -
// x_min), exceeds the residual standard deviation of the rows about the line, and the slope
// is at least 2 standard errors from 0. The first compares the trend with the scatter in
// the quantity's own units (so a 0.05% change of the volume counts if it is smooth, and a
// plateau with noise is flat however many rows it has: for evenly spread x it means the line
// explains more than 1/13 of the variance, R^2 > 0.077); the second keeps a few noisy rows
// from looking like a trend.
struct Trend {
    std::string word;
    double slope = NAN;
};

Trend trendOf(const std::vector<double>& x, const std::vector<double>& y, const std::vector<std::size_t>& idx) {
    if (y.empty()) return {kNotRecorded};
    double n = 0, sx = 0, sy = 0;
    double xlo = INFINITY, xhi = -INFINITY;
    for (std::size_t k : idx)
        if (std::isfinite(x[k]) && std::isfinite(y[k])) {
            ++n;
            sx += x[k];
            sy += y[k];
            xlo = std::min(xlo, x[k]);
            xhi = std::max(xhi, x[k]);
        }
    if (n < 3) return {"n/a (fewer than 3 rows)"};
    const double mx = sx / n, my = sy / n;
    double sxx = 0, sxy = 0;
    for (std::size_t k : idx)
        if (std::isfinite(x[k]) && std::isfinite(y[k])) {
            sxx += (x[k] - mx) * (x[k] - mx);
            sxy += (x[k] - mx) * (y[k] - my);
        }
    if (!(sxx > 0)) return {"n/a (f/f0 constant)"};
    const double b = sxy / sxx;
    double ss = 0;
    for (std::size_t k : idx)
        if (std::isfinite(x[k]) && std::isfinite(y[k])) {
            const double r = y[k] - (my + b * (x[k] - mx));
            ss += r * r;
        }
    const double sigma = std::sqrt(ss / (n - 2));
    const double se = sigma / std::sqrt(sxx);
    const bool trend = std::abs(b) * (xhi - xlo) > sigma && std::abs(b) > 2 * se;
    return {trend ? (b > 0 ? "increases" : "decreases") : "flat", b};
}

struct Regime {
    std::size_t rows = 0; // regular rows
    double f_from = NAN, f_to = NAN, t_from = NAN, t_to = NAN;
    bool transitions = false; // any of cs..oc recorded
    double changes[6] = {NAN, NAN, NAN, NAN, NAN, NAN};
    std::string dominant; // "cs".. or a reason for n/a
    Trend sliding, fn_sliding, volume;
    std::string ttest;
    double ttest_mean = NAN;
};

const char* const kChanges[6] = {"cs", "sc", "so", "co", "os", "oc"};
const char* const kChangeArrows[6] = {"C→S", "S→C", "S→O", "C→O", "O→S", "O→C"};

// regular: the regime's regular rows (for the trends and the mean of the t-test); all: every
// row of its time span, dense ones included, for the sums of the transitions (each row counts
// the transitions since the previous row in the file, dense rows included: leaving those out
// would lose the transitions they hold, most of them at the precursors).
Regime regimeOf(const std::map<std::string, std::vector<double>>& s, const std::vector<std::size_t>& regular,
                const std::vector<std::size_t>& all) {
    static const std::vector<double> none;
    auto col = [&](const char* name) -> const std::vector<double>& {
        const auto it = s.find(name);
        return it == s.end() ? none : it->second;
    };
    Regime g;
    g.rows = regular.size();
    const auto& t = col("t");
    const auto& fo = col("f_over_f0");
    if (!regular.empty()) {
        g.t_from = t[regular.front()];
        g.t_to = t[regular.back()];
        g.f_from = fo[regular.front()];
        g.f_to = fo[regular.back()];
    }
    int best = -1;
    for (int c = 0; c < 6; ++c) {
        const auto& v = col(kChanges[c]);
        if (v.empty()) continue;
        g.transitions = true;
        double sum = 0;
        for (std::size_t k : all)
            if (std::isfinite(v[k])) sum += v[k];
        g.changes[c] = sum;
        if (sum > 0 && (best < 0 || sum > g.changes[best])) best = c;
    }
    g.dominant = !g.transitions ? kNotRecorded : best >= 0 ? kChanges[best] : "none (no status change)";
    g.sliding = trendOf(fo, col("sliding"), regular);
    g.fn_sliding = trendOf(fo, col("fn_sliding_mean"), regular);
    g.volume = trendOf(fo, col("volume"), regular);
    const auto& tt = col("ttest");
    if (tt.empty()) {
        g.ttest = kNotRecorded;
    } else {
        double sum = 0, n = 0;
        for (std::size_t k : regular)
            if (std::isfinite(tt[k])) sum += tt[k], ++n;
        g.ttest_mean = n > 0 ? sum / n : NAN;
        g.ttest = n == 0 ? "n/a (no t-test value)"
                  : g.ttest_mean > 0 ? "> 0 (clustered)"
                  : g.ttest_mean < 0 ? "< 0 (uniform)"
                                     : "= 0";
    }
    return g;
}

std::string regimeDominantText(const Regime& g) {
    for (int c = 0; c < 6; ++c)
        if (g.dominant == kChanges[c]) return fmt::format("{} ({} = {})", kChangeArrows[c], kChanges[c], g.changes[c]);
    return g.dominant;
}

std::string jsonString(const std::string& v) {
    std::string o = "\"";
    for (char c : v) {
        if (c == '"' || c == '\\') o += '\\';
        o += c;
    }
    return o + "\"";
}

std::string regimeJson(const Regime& g) {
    std::string o = fmt::format("{{\"rows\": {}, \"t_from\": {}, \"t_to\": {}, \"f_over_f0_from\": {}, \"f_over_f0_to\": {}, "
                                "\"dominant_change\": {}, \"changes\": ",
                                g.rows, jsonNumber(g.t_from, false), jsonNumber(g.t_to, false),
                                jsonNumber(g.f_from, false), jsonNumber(g.f_to, false), jsonString(g.dominant));
    if (!g.transitions) {
        o += "null";
    } else {
        o += "{";
        bool first = true;
        for (int c = 0; c < 6; ++c) {
            if (std::isnan(g.changes[c])) continue;
            o += fmt::format("{}\"{}\": {}", first ? "" : ", ", kChanges[c], jsonNumber(g.changes[c], true));
            first = false;
        }
        o += "}";
    }
    o += fmt::format(", \"sliding\": {}, \"sliding_slope\": {}, \"ttest\": {}, \"ttest_mean\": {}, "
                     "\"fn_sliding_mean\": {}, \"fn_sliding_mean_slope\": {}, \"volume\": {}, \"volume_slope\": {}}}",
                     jsonString(g.sliding.word), jsonNumber(g.sliding.slope, false), jsonString(g.ttest),
                     jsonNumber(g.ttest_mean, false), jsonString(g.fn_sliding.word),
                     jsonNumber(g.fn_sliding.slope, false), jsonString(g.volume.word),
                     jsonNumber(g.volume.slope, false));
    return o;
}

std::string regimesText(const Regime& a, const Regime& b, bool to_failure) {
    std::string o = fmt::format("  two regimes (paper Table 1), regular loading rows {}:\n",
                                to_failure ? "before failure" : "(no failure: to the last row)");
    auto line = [&](const char* what, const std::string& x, const std::string& y) {
        o += fmt::format("    {:<24}{:<30}{}\n", what, x, y);
    };
    auto span = [](const Regime& g) {
        return g.rows == 0 ? std::string("no rows") : fmt::format("{:.4f} .. {:.4f}", g.f_from, g.f_to);
    };
    line("", "before the max of M_s", "from the max of M_s");
    line("f/f0", span(a), span(b));
    line("rows", std::to_string(a.rows), std::to_string(b.rows));
    line("dominant status change", regimeDominantText(a), regimeDominantText(b));
    line("M_s", a.sliding.word, b.sliding.word);
    line("t-test (M_s)", a.ttest, b.ttest);
    line("<Fn>_sliding", a.fn_sliding.word, b.fn_sliding.word);
    line("V", a.volume.word, b.volume.word);
    return o;
}

// ---- What each part of the file takes ----

std::string bytesText(std::uint64_t b) {
    if (b >= 1000000000) return fmt::format("{:.2f} GB", b / 1e9);
    if (b >= 1000000) return fmt::format("{:.2f} MB", b / 1e6);
    return fmt::format("{:.1f} kB", b / 1e3);
}

// raw / stored, the factor the compression gained (NaN without data).
double ratioOf(const h5::StorageSize& z) { return z.stored > 0 ? double(z.raw) / double(z.stored) : NAN; }

std::string sizesText(const FileSizes& z, std::size_t rows, std::size_t dense_rows) {
    std::string o = "  sizes (the datasets' bytes as stored in the file; raw: uncompressed):\n";
    auto line = [&](const char* what, std::uint64_t b, const std::string& note) {
        o += fmt::format("    {:<13}{:>10}{}{}\n", what, bytesText(b), note.empty() ? "" : "   ", note);
    };
    line("series", z.series.stored, fmt::format("{} rows ({} dense)", rows, dense_rows));
    std::string snaps = fmt::format("{} snapshots", z.snapshot_count);
    if (z.dense_snapshot_count > 0)
        snaps += fmt::format(" ({} dense: {})", z.dense_snapshot_count, bytesText(z.dense_snapshots.stored));
    if (z.snapshots.stored > 0)
        snaps += fmt::format(", {} raw, {:.2f} : 1", bytesText(z.snapshots.raw), ratioOf(z.snapshots));
    line("snapshots", z.snapshots.stored, snaps);
    if (z.event_state_count > 0 || z.event_states.datasets > 0)
        line("event_states", z.event_states.stored,
             fmt::format("{} events, {} raw", z.event_state_count, bytesText(z.event_states.raw)));
    line("events", z.events.stored, "");
    line("checkpoint", z.checkpoint.stored, "");
    line("the rest", z.rest() + z.other.stored, "HDF5's metadata, /scene, free space");
    line("file", z.file, "");
    return o;
}

std::string sizeJson(const h5::StorageSize& z) {
    return fmt::format("\"stored_bytes\": {}, \"raw_bytes\": {}", z.stored, z.raw);
}

std::string sizesJson(const FileSizes& z, std::size_t rows, std::size_t dense_rows) {
    return fmt::format(
        "{{\"file_bytes\": {}, \"series\": {{\"rows\": {}, \"dense_rows\": {}, {}}}, "
        "\"snapshots\": {{\"count\": {}, \"dense\": {}, {}, \"ratio\": {}, \"dense_stored_bytes\": {}}}, "
        "\"event_states\": {{\"events\": {}, {}}}, \"events\": {{{}}}, \"checkpoint\": {{{}}}, "
        "\"rest_bytes\": {}}}",
        z.file, rows, dense_rows, sizeJson(z.series), z.snapshot_count, z.dense_snapshot_count, sizeJson(z.snapshots),
        jsonNumber(ratioOf(z.snapshots), false), z.dense_snapshots.stored, z.event_state_count,
        sizeJson(z.event_states), sizeJson(z.events), sizeJson(z.checkpoint), z.rest() + z.other.stored);
}

} // namespace

std::string runSummary(const std::string& path, bool json, const std::optional<FileDamage>* verified) {
    namespace ev = layout::event;
    const RunFileReader f(path);
    const SceneParams scene = parseStoredScene(f.sceneText(), path + ":/scene");
    std::vector<Field> fields;
    std::optional<std::vector<Precursor>> precursors;
    std::optional<std::vector<EventMeasures>> catalogue; // its columns of /events/precursors
    std::optional<std::pair<Regime, Regime>> regimes;
    bool failure_reached = false;
    auto add = [&](std::string key, std::string text, double v, bool is_int = false) {
        fields.push_back({std::move(key), std::move(text), v, is_int});
    };
    const bool biaxial = scene.type == SceneType::Biaxial;
    const bool periodic = scene.type == SceneType::Periodic;
    const char* type = biaxial ? "biaxial" : periodic ? "periodic" : "free";
    const double n = scene.type == SceneType::Free ? static_cast<double>(scene.particles.x.size()) : scene.packing.n;

    // A running grainscope may have flushed one column a row ahead of another: read the
    // rows all columns have.
    std::map<std::string, std::vector<double>> s;
    std::size_t rows = std::numeric_limits<std::size_t>::max();
    for (const char* name : {"t", "phase", "f_over_f0", "sliding", "strain", "contacts", "ekin"}) {
        auto c = f.column(name);
        if (!c)
            throw h5::H5Error(
                fmt::format("not a grainscope run file: /{} missing", layout::join(layout::kSeries, name)));
        s[name] = std::move(*c);
        rows = std::min(rows, s[name].size());
    }
    // Columns a scene may leave out (output.series): absent ones stay out of the map.
    for (const char* name :
         {"dense", "volume", "fn_sliding_mean", "ttest", "cs", "sc", "so", "co", "os", "oc", "pressure"}) {
        auto c = f.column(name);
        if (!c) continue;
        s[name] = std::move(*c);
        rows = std::min(rows, s[name].size());
    }
    for (auto& [name, v] : s) v.resize(rows);
    double t_checkpoint = NAN, box_lx = NAN, box_ly = NAN;
    if (f.hasCheckpoint()) { // throws when a slot is damaged
        const CheckpointSummary c = f.checkpointSummary();
        t_checkpoint = c.time;
        box_lx = c.box_lx;
        box_ly = c.box_ly;
    }
    const auto& t = s["t"];
    const double t_end = t.empty() ? 0 : t.back();
    const double wall = f.rootDouble(layout::kWallSeconds).value_or(NAN);
    const auto steps_run = f.rootInt(layout::kStepsRun);
    const double steps = steps_run ? static_cast<double>(*steps_run) : NAN;
    auto rootText = [&f](const char* key, const char* absent) { return f.rootString(key).value_or(absent); };
    const std::string last_stop = rootText(layout::kLastStop, "running or killed");
    const auto segment_until = f.rootDouble(layout::kSegmentUntil); // the target of a segment that did not get there
    // Who made the file (its first segment; resumes do not change these).
    const std::string version = rootText(layout::kVersion, "unknown"), commit = rootText(layout::kGitCommit, "unknown"),
                      created = rootText(layout::kCreatedUtc, "unknown");
    // The segments' log (recorder.cpp: "<utc> <commit> <first step>" a line); older files have none.
    struct Segment {
        std::string utc, commit;
        long long step = 0;
    };
    std::vector<Segment> segments;
    {
        std::istringstream log(rootText(layout::kSegments, ""));
        Segment sg;
        while (log >> sg.utc >> sg.commit >> sg.step) segments.push_back(sg);
    }

    add("n", fmt::format("N = {}", n), n, true);
    // The time step: as recorded by the last segment, else (older files) derived from /scene.
    const TimeStepChoice choice = chooseTimeStep(scene);
    const auto dt_file = f.rootDouble(layout::kDt);
    const bool dt_recorded = dt_file.has_value();
    const double dt = dt_file.value_or(choice.dt);
    const std::string dt_set_by = f.rootString(layout::kDtSetBy).value_or(choice.set_by);
    add("dt", fmt::format("time step dt = {:.6g} (t_c/{:.4g}, t_c = {:.4g}), set by the {}{}", dt, choice.t_c / dt,
                          choice.t_c, dt_set_by == "integrator.dt" ? "scene's integrator.dt" : dt_set_by,
                          dt_recorded ? "" : " (derived from /scene: the file does not record it)"),
        dt);
    std::string limits_text = "stability limits of velocity Verlet (largest stable step h, dt/h):";
    for (const StabilityLimit& l : choice.limits)
        limits_text += fmt::format("\n    {}: h = {:.4g}, dt/h = {:.3g} ({})", l.name, l.h, dt / l.h, l.what);
    add("dt_limits", limits_text, choice.limits.empty() ? NAN : 0.0);
    if (biaxial) {
        const bool prepared = f.hasEvent(layout::event::kLoadingStart);
        add("preparation_finished", prepared ? "" : "preparation not finished: no loading yet", prepared ? 1 : 0, true);
    }
    add("rows", fmt::format("series rows = {}", t.size()), static_cast<double>(t.size()), true);
    add("t_end", fmt::format("t at the last row = {:.6g}", t_end), t_end);
    add("t_checkpoint",
        std::isfinite(t_checkpoint) ? fmt::format("checkpoint at t = {:.6g}", t_checkpoint) : "no complete checkpoint",
        t_checkpoint);
    if (periodic) {
        add("box_lx", fmt::format("periodic box at the checkpoint = {:.8g} x {:.8g} (at the start {:.8g} x {:.8g}, "
                                  "erate_y = {:g})",
                                  box_lx, box_ly, scene.periodic.lx, scene.periodic.ly, scene.periodic.erate_y),
            box_lx);
        add("box_ly", "", box_ly);
    }
    if (const auto pr = s.find("pressure"); pr != s.end() && !pr->second.empty()) {
        const double p_end = pr->second.back();
        add("pressure_end", fmt::format("pressure at the last row = {:.8g}", p_end), p_end);
    }
    if (biaxial) {
        const double t1 = f.eventNumber(ev::kParticleDampingStart, ev::kT);
        const double t2 = f.eventNumber(ev::kLoadingStart, ev::kT);
        const double d0 = std::isfinite(t1) ? t1 : t_end;
        const double d1 = std::isfinite(t2) ? t2 - t1 : (std::isfinite(t1) ? t_end - t1 : 0);
        const double d2 = std::isfinite(t2) ? t_end - t2 : 0;
        const double e1 = f.eventNumber(ev::kParticleDampingStart, ev::kEkin);
        const double e2 = f.eventNumber(ev::kLoadingStart, ev::kEkin);
        if (scene.prepare.method == PrepareMethod::Fire) {
            const double df = std::isfinite(t2) ? t2 : t_end;
            add("duration_fire", fmt::format("phase 4 (FIRE preparation): {:.6g}", df), df);
            add("duration_loading", fmt::format("phase 2 (loading):          {:.6g}", d2), d2);
            add("ekin_after_fire", fmt::format("ekin after FIRE = {:.3g}", e2), e2);
        } else {
            add("duration_global_damping", fmt::format("phase 0 (global damping): {:.6g}", d0), d0);
            add("duration_grain_damping", fmt::format("phase 1 (grain damping):  {:.6g}", d1), d1);
            add("duration_loading", fmt::format("phase 2 (loading):        {:.6g}", d2), d2);
            add("ekin_after_global_damping", fmt::format("ekin after global damping = {:.3g}", e1), e1);
            add("ekin_after_grain_damping", fmt::format("ekin after grain damping = {:.3g}", e2), e2);
        }
        const double ov = f.eventNumber(ev::kLoadingStart, ev::kMeanOverlapRatio);
        add("mean_overlap_ratio_prepared", fmt::format("mean overlap / r at the end of preparation = {:.4g}", ov), ov);
        const double m0 = f.eventNumber(ev::kLoadingStart, ev::kContacts);
        add("contacts_prepared", fmt::format("contacts at the end of preparation = {}", m0), m0, true);
        const double lx = f.eventNumber(ev::kLoadingStart, ev::kLx), ly = f.eventNumber(ev::kLoadingStart, ev::kLy);
        add("lx0", fmt::format("box at the end of preparation = {:.6g} x {:.6g}", lx, ly), lx);
        add("ly0", "", ly);
        const double ff = f.eventNumber(ev::kFailure, ev::kFOverF0);
        const double tf = f.eventNumber(ev::kFailure, ev::kTLoad);
        if (std::isfinite(ff))
            add("failure_f_over_f0", fmt::format("failure at f/f0 = {:.5f}, loading time {:.6g}", ff, tf), ff);
        else
            add("failure_f_over_f0", "failure: not reached", NAN);
        add("failure_t_load", "", tf);
        // Wall time of the run's segments to the end of the preparation and to failure (files
        // of 2026-12-22 on; a run taken in segments counts each segment's time, not the pauses).
        const double w_prep = f.eventNumber(ev::kLoadingStart, ev::kWallSeconds);
        const double w_fail = f.eventNumber(ev::kFailure, ev::kWallSeconds);
        add("prepared_wall_seconds", fmt::format("wall time of the preparation = {:.1f} s", w_prep), w_prep);
        add("failure_wall_seconds",
            fmt::format("wall time from the start to failure = {:.1f} s ({:.1f} min)", w_fail, w_fail / 60), w_fail);
        // The loading rows before failure: all of them (the sums of the transitions) and the
        // regular ones (dense == 0: extremes, trends and means, which the extra rows of the
        // trigger around events must not weight).
        const auto& ph = s["phase"];
        const auto& ms = s["sliding"];
        const auto& fo = s["f_over_f0"];
        const auto dense_it = s.find("dense");
        const double t_fail = f.eventNumber(ev::kFailure, ev::kT);
        std::vector<std::size_t> loading, regular;
        for (std::size_t k = 0; k < t.size(); ++k) {
            if (ph[k] != 2 || (std::isfinite(t_fail) && !(t[k] < t_fail))) continue;
            loading.push_back(k);
            if (dense_it == s.end() || dense_it->second[k] == 0) regular.push_back(k);
        }
        // The paper's maximum of M_s comes before failure (the first row reaching it).
        double ms_max = NAN, ms_f = NAN, ms_t = NAN;
        std::size_t k_max = 0;
        for (std::size_t k : regular)
            if (!(ms[k] <= ms_max)) {
                ms_max = ms[k];
                ms_f = fo[k];
                ms_t = t[k];
                k_max = k;
            }
        add("sliding_max",
            fmt::format("maximum M_s before failure = {} at f/f0 = {:.5f}, t = {:.6g}", ms_max, ms_f, ms_t), ms_max,
            true);
        add("sliding_max_f_over_f0", "", ms_f);
        add("sliding_max_t", "", ms_t);
        // The minimum of the volume during loading (paper Sec. 3.4: it coincides with the maximum of M_s).
        double v_min = NAN, v_f = NAN, v_t = NAN;
        const auto vol = s.find("volume");
        if (vol != s.end())
            for (std::size_t k : regular)
                if (!(vol->second[k] >= v_min)) {
                    v_min = vol->second[k];
                    v_f = fo[k];
                    v_t = t[k];
                }
        add("volume_min",
            vol == s.end() ? "minimum volume before failure: n/a (not recorded)"
                           : fmt::format("minimum volume before failure = {:.8g} at f/f0 = {:.5f}, t = {:.6g}", v_min,
                                         v_f, v_t),
            v_min);
        fields.back().always = vol == s.end();
        add("volume_min_f_over_f0", "", v_f);
        add("volume_min_t", "", v_t);
        // The precursors (/events/precursors) and the first complete one.
        precursors = f.precursors();
        catalogue = readEventMeasures(f);
        double p_f = NAN, p_t = NAN;
        long p_k = -1;
        if (precursors)
            for (std::size_t k = 0; k < precursors->size(); ++k)
                if ((*precursors)[k].complete) {
                    p_f = (*precursors)[k].f_over_f0;
                    p_t = (*precursors)[k].t_start;
                    p_k = static_cast<long>(k);
                    break;
                }
        add("first_precursor_f_over_f0",
            !precursors ? "first precursor: n/a (no /events/precursors)"
            : p_k < 0   ? "first precursor: none"
                        : fmt::format("first precursor at f/f0 = {:.5f}, t = {:.6g} (event {})", p_f, p_t, p_k),
            p_f);
        fields.back().always = true;
        add("first_precursor_t", "", p_t);
        failure_reached = std::isfinite(t_fail);
        // Table 1: before the maximum (its row included), and from it to failure. The sums of
        // transitions split the rows' intervals at the maximum's row: (.., t_max] before, after it after.
        std::vector<std::size_t> reg_a, reg_b, all_a, all_b;
        if (std::isfinite(ms_max)) {
            for (std::size_t k : regular) {
                if (t[k] <= t[k_max]) reg_a.push_back(k);
                if (t[k] >= t[k_max]) reg_b.push_back(k);
            }
            for (std::size_t k : loading) (t[k] <= t[k_max] ? all_a : all_b).push_back(k);
        }
        regimes = std::make_pair(regimeOf(s, reg_a, all_a), regimeOf(s, reg_b, all_b));
        const double e_end = s["strain"].empty() ? NAN : s["strain"].back();
        add("strain_end", fmt::format("strain at the last row = {:.5f}", e_end), e_end);
    }
    const double sps = steps / wall;
    add("steps", fmt::format("steps run = {}", steps), steps, true);
    add("wall_seconds", fmt::format("wall time = {:.1f} s", wall), wall);
    add("steps_per_second", fmt::format("steps/s = {:.1f}, particle-steps/s = {:.3g}", sps, sps * n), sps);
    add("particle_steps_per_second", "", sps * n);

    const FileSizes sizes = f.sizes();
    std::size_t dense_rows = 0;
    if (const auto d = s.find("dense"); d != s.end())
        dense_rows = static_cast<std::size_t>(std::count(d->second.begin(), d->second.end(), 1.0));

    std::ostringstream o;
    if (json) {
        o << "{\n  \"file\": " << jsonString(path);
        if (verified) // what info --verify found comes first
            o << ",\n  \"verify\": "
              << (*verified ? fmt::format("{{\"damaged\": true, \"object\": {}, \"what\": {}}}",
                                          jsonString((*verified)->object), jsonString((*verified)->what))
                            : std::string("{\"damaged\": false}"));
        o << ",\n  \"scene\": " << jsonString(scene.name)
          << ",\n  \"type\": \"" << type << "\",\n  \"last_stop\": " << jsonString(last_stop)
          << ",\n  \"segment_until\": " << (segment_until ? jsonNumber(*segment_until, false) : std::string("null"))
          << ",\n  \"created_by\": {\"grainscope_version\": " << jsonString(version)
          << ", \"git_commit\": " << jsonString(commit) << ", \"created_utc\": " << jsonString(created) << "}";
        o << ",\n  \"segments\": [";
        for (std::size_t k = 0; k < segments.size(); ++k)
            o << (k ? ", " : "") << "{\"started_utc\": " << jsonString(segments[k].utc)
              << ", \"git_commit\": " << jsonString(segments[k].commit) << ", \"from_step\": " << segments[k].step << "}";
        o << "]";
        o << ",\n  \"dt_set_by\": \"" << dt_set_by << "\",\n  \"limits\": {";
        for (std::size_t k = 0; k < choice.limits.size(); ++k)
            o << (k ? ", " : "") << "\"" << choice.limits[k].name << "\": {\"h\": " << jsonNumber(choice.limits[k].h, false)
              << ", \"dt_over_h\": " << jsonNumber(dt / choice.limits[k].h, false) << "}";
        o << "}";
        for (const auto& fl : fields) if (fl.key != "dt_limits") o << ",\n  \"" << fl.key << "\": " << jsonNumber(fl.value, fl.is_int);
        o << ",\n  \"sizes\": " << sizesJson(sizes, t.size(), dense_rows);
        if (biaxial) {
            o << ",\n  \"precursors\": "
              << (precursors ? precursorListJson(*precursors, failure_reached, "  ", catalogue ? &*catalogue : nullptr)
                             : std::string("null"));
            o << ",\n  \"regimes\": {\n    \"to_failure\": " << (failure_reached ? "true" : "false")
              << ",\n    \"before_max\": " << regimeJson(regimes->first)
              << ",\n    \"after_max\": " << regimeJson(regimes->second) << "\n  }";
        }
        o << "\n}\n";
    } else {
        o << path << " (" << scene.name << ", " << type << ", last stop: " << last_stop << ")\n";
        o << "  created by grainscope " << version << " (commit " << commit << ") at " << created << "\n";
        if (segment_until)
            o << "  the last segment was going to --until " << fmt::format("{:.10g}", *segment_until)
              << " and stopped short: `grainscope resume` goes on to it (--until to go elsewhere)\n";
        if (segments.size() > 1) {
            o << "  resumed " << segments.size() - 1 << (segments.size() == 2 ? " time:" : " times:");
            for (std::size_t k = 1; k < segments.size(); ++k)
                o << (k > 1 ? "," : "") << " at step " << segments[k].step << " by commit " << segments[k].commit
                  << (segments[k].commit != commit ? " (not the creator's)" : "") << " at " << segments[k].utc;
            o << "\n";
        }
        for (const auto& fl : fields) // values that do not exist (yet) are left out of the text
            if (!fl.text.empty() &&
                (std::isfinite(fl.value) || fl.always || fl.key == "failure_f_over_f0" || fl.key == "t_checkpoint"))
                o << "  " << fl.text << "\n";
        if (biaxial) {
            if (!precursors)
                o << "  precursors: not recorded (no /events/precursors)\n";
            else if (precursors->empty())
                o << "  precursors: none\n";
            else
            {
                o << fmt::format("  precursors ({}):\n", precursors->size())
                  << precursorListText(*precursors, failure_reached, "    ");
                if (catalogue)
                    o << "  the catalogue (hot = disks above the mean E_kin : their share of it):\n"
                      << catalogueListText(*catalogue, "    ");
                else
                    o << "  the catalogue: not in the file (rebuild it with grainscope events " << path << ")\n";
            }
            o << regimesText(regimes->first, regimes->second, failure_reached);
        }
        o << sizesText(sizes, t.size(), dense_rows);
    }
    return o.str();
}

} // namespace gs
