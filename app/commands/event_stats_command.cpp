// `grainscope events ... --stats`: the statistics of precursor events (event_stats_command.h).
#include "event_stats_command.h"

#include "commands.h"
#include "runfile/run_reader.h"
#include "scene/scene_file.h"

#include "json_text.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace gs {

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();


std::string aboutFile(const std::string& file, const std::string& msg) {
    return msg.find(file) != std::string::npos ? msg : file + ": " + msg;
}

const char* sceneTypeName(SceneType t) {
    return t == SceneType::Free ? "free" : t == SceneType::Periodic ? "periodic" : "biaxial";
}

RunEvents readOne(const std::string& path) {
    RunEvents r;
    r.path = path;
    try {
        const RunFileReader f(path);
        const SceneParams scene = parseStoredScene(f.sceneText(), path + ":/scene");
        if (scene.type != SceneType::Biaxial)
            throw EventFileError(fmt::format("{}: a {} scene has no loading: precursor events are events of the "
                                             "loading of biaxial scenes",
                                             path, sceneTypeName(scene.type)));
        r.n = scene.packing.n;
        auto table = f.precursors();
        if (!table)
            throw EventFileError(fmt::format(
                "{}: no precursor table (/events/precursors): the run had precursor detection off, or was recorded "
                "before it; build the table with `grainscope events {}` (without --stats)",
                path, path));
        r.events = std::move(*table);

        // The loads the detector saw: loading rows (phase 2) before failure.
        namespace c = layout::series;
        const auto t = f.column(c::kT), phase = f.column(c::kPhase), fo = f.column(c::kFOverF0);
        if (t && phase && fo) {
            double t_fail = kNaN;
            if (const auto failure = f.event(layout::event::kFailure))
                t_fail = failure->numberOr(layout::event::kT, t_fail);
            const std::size_t rows = std::min({t->size(), phase->size(), fo->size()});
            double lo = INFINITY, hi = -INFINITY;
            for (std::size_t k = 0; k < rows; ++k) {
                if ((*phase)[k] != 2 || !std::isfinite((*fo)[k])) continue;
                if (std::isfinite(t_fail) && !((*t)[k] < t_fail)) continue;
                lo = std::min(lo, (*fo)[k]), hi = std::max(hi, (*fo)[k]);
            }
            if (hi >= lo) r.load = {lo, hi}, r.load_known = true;
        }
    } catch (const EventFileError&) {
        throw;
    } catch (const h5::H5Error& e) {
        throw EventFileError(aboutFile(path, e.what()));
    } catch (const SceneError& e) {
        throw EventFileError(aboutFile(path, e.what()));
    } catch (const std::exception& e) {
        throw EventFileError(fmt::format("{}: the file is damaged ({})", path, e.what()));
    }
    return r;
}

// The fit's lines of the text output, after `indent`.
std::string fitText(const PowerLawFit& f, const std::string& indent) {
    if (!f.fitted) return fmt::format("{}power law: not fitted: {}\n", indent, f.why);
    std::string o = fmt::format("{}power law: alpha = {:.3f} ± {:.3f} above x_min = {:.4g} (n_tail = {} of {}), "
                                "KS = {:.3f}\n",
                                indent, f.alpha, f.alpha_err, f.x_min, f.n_tail, f.n, f.ks);
    if (!f.note.empty()) o += fmt::format("{}  caution: {}\n", indent, f.note);
    return o;
}

std::string fitJson(const PowerLawFit& f) {
    return fmt::format("{{\"fitted\": {}, \"why\": {}, \"note\": {}, \"n\": {}, \"left_out\": {}, \"n_tail\": {}, "
                       "\"x_min\": {}, \"alpha\": {}, \"alpha_err\": {}, \"ks\": {}}}",
                       f.fitted ? "true" : "false", f.fitted ? "null" : jsonString(f.why),
                       f.note.empty() ? "null" : jsonString(f.note), f.n, f.dropped, f.n_tail, jsonNum(f.x_min),
                       jsonNum(f.alpha), jsonNum(f.alpha_err), jsonNum(f.ks));
}

} // namespace

std::vector<RunEvents> readRunEvents(const std::vector<std::string>& files) {
    h5::silenceErrors();
    if (files.empty()) throw EventFileError("no run file given");
    std::vector<RunEvents> runs;
    for (const std::string& path : files) runs.push_back(readOne(path));
    return runs;
}

EventSamples poolEvents(std::vector<RunEvents> runs) {
    EventSamples s;
    for (const RunEvents& r : runs) {
        std::vector<double> starts;
        for (const Precursor& p : r.events) {
            ++s.events;
            starts.push_back(p.t_start);
            s.loads.push_back(p.f_over_f0);
            if (!p.complete) {
                ++s.open;
                continue;
            }
            s.sizes.push_back(r.n > 0 ? (p.sliding_before - p.sliding_min) / r.n : kNaN);
            s.ekin_peaks.push_back(p.ekin_peak);
        }
        const std::vector<double> w = waitingTimes(starts); // within the run only
        s.waits.insert(s.waits.end(), w.begin(), w.end());
        if (r.load_known) s.spans.push_back(r.load);
    }
    s.runs = std::move(runs);
    return s;
}

std::size_t rateBins(std::size_t events) {
    return std::clamp<std::size_t>(static_cast<std::size_t>(std::lround(std::sqrt(static_cast<double>(events)))), 4, 20);
}

int eventStatsCommand(const EventStatsOptions& o) {
    try {
        const EventSamples s = poolEvents(readRunEvents(o.files));
        const PowerLawFit sizes = fitPowerLaw(s.sizes), ekin = fitPowerLaw(s.ekin_peaks), waits = fitPowerLaw(s.waits);
        const SampleSummary wsum = summarize(s.waits);
        const std::vector<RateBin> rate = eventRate(s.loads, s.spans, rateBins(s.events));
        // ΔM_s is a count: the continuous fit is a fair approximation of the discrete one only
        // from a few contacts on (Clauset et al. 2009: x_min of about 6 and more).
        double n_min = INFINITY;
        for (const RunEvents& r : s.runs) n_min = std::min(n_min, r.n);
        std::string count_note;
        if (sizes.fitted && sizes.x_min * n_min < 6)
            count_note = fmt::format("x_min is a drop of {:.3g} sliding contacts (N = {:g}): ΔM_s is a count, and the "
                                     "continuous fit of a count is biased below about 6",
                                     sizes.x_min * n_min, n_min);
        std::size_t ekin_missing = 0;
        for (double e : s.ekin_peaks) ekin_missing += !std::isfinite(e);

        std::ostringstream out;
        if (o.json) {
            out << "{\n  \"files\": [";
            for (std::size_t k = 0; k < s.runs.size(); ++k) {
                const RunEvents& r = s.runs[k];
                std::size_t open = 0;
                for (const Precursor& p : r.events) open += !p.complete;
                out << (k ? "," : "")
                    << fmt::format("\n    {{\"file\": {}, \"n\": {:g}, \"events\": {}, \"open\": {}, "
                                   "\"f_over_f0_from\": {}, \"f_over_f0_to\": {}}}",
                                   jsonString(r.path), r.n, r.events.size(), open,
                                   jsonNum(r.load_known ? r.load.from : kNaN), jsonNum(r.load_known ? r.load.to : kNaN));
            }
            out << "\n  ],\n  \"events\": " << s.events << ",\n  \"open\": " << s.open;
            out << ",\n  \"sizes\": {\"quantity\": \"drop_per_disk\", \"n\": " << s.sizes.size()
                << ", \"fit\": " << fitJson(sizes) << ", \"count_note\": "
                << (count_note.empty() ? "null" : jsonString(count_note)) << "}";
            out << ",\n  \"ekin_peak\": {\"quantity\": \"ekin_peak\", \"n\": " << s.ekin_peaks.size()
                << ", \"not_recorded\": " << ekin_missing << ", \"fit\": " << fitJson(ekin) << "}";
            out << ",\n  \"waiting_times\": {\"n\": " << wsum.n << ", \"mean\": " << jsonNum(wsum.mean)
                << ", \"median\": " << jsonNum(wsum.median) << ", \"fit\": " << fitJson(waits) << "}";
            out << ",\n  \"rate\": [";
            for (std::size_t k = 0; k < rate.size(); ++k)
                out << (k ? "," : "")
                    << fmt::format("\n    {{\"f_over_f0_from\": {}, \"f_over_f0_to\": {}, \"events\": {}, "
                                   "\"exposure\": {}, \"rate\": {}}}",
                                   jsonNum(rate[k].from), jsonNum(rate[k].to), rate[k].events,
                                   jsonNum(rate[k].exposure), jsonNum(rate[k].rate));
            out << (rate.empty() ? "]" : "\n  ]") << "\n}\n";
        } else {
            out << fmt::format("event statistics of {} run file{}{}: {} event{}", s.runs.size(),
                               s.runs.size() == 1 ? "" : "s", s.runs.size() > 1 ? ", pooled" : "", s.events,
                               s.events == 1 ? "" : "s");
            if (s.open) out << fmt::format(" ({} left open at failure or at the end: no size)", s.open);
            out << "\n";
            for (const RunEvents& r : s.runs)
                out << fmt::format("  {}: N = {:g}, {} event{}, {}\n", r.path, r.n, r.events.size(),
                                   r.events.size() == 1 ? "" : "s",
                                   r.load_known ? fmt::format("loading f/f0 {:.5f} to {:.5f}", r.load.from, r.load.to)
                                                : std::string("f/f0 not recorded (not in the rate)"));
            out << fmt::format("sizes ΔM_s/N = (sliding_before - sliding_min) / N, {} complete event{}\n",
                               s.sizes.size(), s.sizes.size() == 1 ? "" : "s");
            out << fitText(sizes, "  ");
            if (!count_note.empty()) out << "    caution: " << count_note << "\n";
            out << fmt::format("E_kin peak (ekin_peak), {} complete event{}{}\n", s.ekin_peaks.size(),
                               s.ekin_peaks.size() == 1 ? "" : "s",
                               ekin_missing ? fmt::format(", {} without a value (not recorded)", ekin_missing) : "");
            out << fitText(ekin, "  ");
            out << fmt::format("waiting times between successive onsets (t_start) of a run, {} from {} run{}",
                               wsum.n, s.runs.size(), s.runs.size() == 1 ? "" : "s");
            if (wsum.n) out << fmt::format(": mean = {:.4g}, median = {:.4g}", wsum.mean, wsum.median);
            out << "\n" << fitText(waits, "  ");
            if (rate.empty())
                out << "rate: n/a (no run with f/f0 recorded on its loading rows)\n";
            else {
                out << fmt::format("rate: events per unit f/f0 per run, {} bins over the loads the runs covered\n",
                                   rate.size());
                out << fmt::format("  {:>9} {:>9}  {:>6}  {:>12}  {:>9}\n", "f/f0 from", "to", "events",
                                   "runs × Δf/f0", "rate");
                for (const RateBin& b : rate)
                    out << fmt::format("  {:>9.5f} {:>9.5f}  {:>6}  {:>12.5f}  {:>9}\n", b.from, b.to, b.events,
                                       b.exposure, std::isfinite(b.rate) ? fmt::format("{:.4g}", b.rate) : "n/a");
            }
        }
        std::fputs(out.str().c_str(), stdout);
        std::fflush(stdout);
    } catch (const EventFileError& e) {
        std::fprintf(stderr, "grainscope: %s\n", e.what());
        return kExitUsage;
    }
    return kExitOk;
}

} // namespace gs
