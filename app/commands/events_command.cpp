// `grainscope events`: the precursor table rebuilt offline (events_command.h).
#include "events_command.h"

#include "commands.h"
#include "runfile/file_lock.h"
#include "runfile/recorder.h" // precursorColumns
#include "runfile/run_edits.h"
#include "runfile/run_file.h"
#include "runfile/run_reader.h"
#include "scene/scene_file.h"
#include "engine/params_check.h"

#include "json_text.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace gs {

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();


// A number for the text list: "n/a" where there is none (no stiffness or t-test recorded).
std::string cell(double v, const char* spec) {
    return std::isfinite(v) ? fmt::format(fmt::runtime(spec), v) : "n/a";
}

bool sameValue(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b)); }

void printError(const std::string& msg) { std::fprintf(stderr, "grainscope: %s\n", msg.c_str()); }

std::string aboutFile(const std::string& file, const std::string& msg) {
    return msg.find(file) != std::string::npos ? msg : file + ": " + msg;
}

// What the rebuild reads from the file.
struct Rebuild {
    PrecursorParams params;
    std::vector<PrecursorRow> rows;  // the regular loading rows before failure
    std::vector<PrecursorRow> cells; // the averaged rule's input
    bool cells_recorded = false;     // from /events/cells (else made of the rows)
    std::optional<std::vector<Precursor>> online;
    bool failure = false;
    std::string last_stop; // "" while running or after a kill
    std::vector<std::string> notes;
};

std::vector<double> column(const RunFileReader& f, const char* name, bool required, const std::string& why) {
    auto c = f.column(name);
    if (!c && required)
        throw h5::H5Error(fmt::format("/{} is not recorded: {}", layout::join(layout::kSeries, name), why));
    return c ? std::move(*c) : std::vector<double>{};
}

Rebuild readRebuild(const std::string& path, const std::vector<Override>& overrides) {
    Rebuild r;
    const RunFileReader f(path);
    const SceneParams scene = parseStoredScene(f.sceneText(), path + ":/scene", overrides);
    const SceneParams stored = parseStoredScene(f.sceneText(), path + ":/scene", {});
    if (scene.type != SceneType::Biaxial)
        throw h5::H5Error("a free scene has no loading: precursors are events of the loading of biaxial scenes");
    r.params = scene.events;
    validate(r.params); // ModelError (a std::invalid_argument) for parameters out of range

    const char* why = "the rebuild needs the loading rows' t, phase and M_s";
    namespace c = layout::series;
    auto t = column(f, c::kT, true, why), phase = column(f, c::kPhase, true, why), ms = column(f, c::kSliding, true, why);
    auto fo = column(f, c::kFOverF0, false, ""), ekin = column(f, c::kEkin, false, "");
    auto stiff = column(f, c::kStiffness, false, ""), tt = column(f, c::kTtest, false, "");
    auto dense = column(f, c::kDense, false, "");
    auto contacts = column(f, c::kContacts, false, "");
    if (fo.empty()) r.notes.push_back("/series/f_over_f0 is not recorded: f/f0 of the events is n/a");
    if (ekin.empty()) r.notes.push_back("/series/ekin is not recorded: ekin_peak is n/a (the online detector had it)");
    // A running grainscope may have flushed one column a row ahead of another.
    std::size_t n = std::min({t.size(), phase.size(), ms.size()});
    for (const auto* v : {&fo, &ekin, &stiff, &tt, &dense, &contacts})
        if (!v->empty()) n = std::min(n, v->size());
    auto at = [&](const std::vector<double>& v, std::size_t k) { return v.empty() ? kNaN : v[k]; };

    double t_fail = kNaN;
    if (const auto failure = f.event(layout::event::kFailure)) {
        t_fail = failure->numberOr(layout::event::kT, t_fail);
        r.failure = true;
    }
    // The rows the online detector was fed: regular rows of the loading before failure.
    for (std::size_t k = 0; k < n; ++k) {
        if (phase[k] != 2 || (!dense.empty() && dense[k] != 0)) continue;
        if (std::isfinite(t_fail) && !(t[k] < t_fail)) continue;
        r.rows.push_back({t[k], at(fo, k), ms[k], at(ekin, k), at(stiff, k), at(tt, k), at(contacts, k)});
    }
    if (r.params.rule == PrecursorRule::Averaged) {
        // The cells the run recorded, when they are cells of this width (every step counted);
        // else cells made of the regular rows (each row one sample: a file recorded before
        // /events/cells, by the paper rule, or a rebuild with another events.cell).
        auto recorded = f.cells();
        const bool same = recorded && stored.events.rule == PrecursorRule::Averaged &&
                          std::memcmp(&stored.events.cell, &r.params.cell, sizeof(double)) == 0;
        if (same) {
            for (const PrecursorRow& c : *recorded)
                if (!std::isfinite(t_fail) || c.t < t_fail) r.cells.push_back(c);
            r.cells_recorded = true;
        } else {
            r.cells = cellsOfRows(r.rows, r.params.cell);
            r.notes.push_back(fmt::format(
                "{}: the cells of {:g} are made of the regular rows (the mean of the rows in each cell, not of every "
                "step; docs/analyses.md)",
                recorded ? "/events/cells holds cells of another width or rule" : "the file has no /events/cells",
                r.params.cell));
        }
    }
    r.online = f.precursors();
    r.last_stop = f.rootString(layout::kLastStop).value_or("");
    return r;
}

} // namespace

std::string precursorListText(const std::vector<Precursor>& events, bool failure_reached, const std::string& indent) {
    std::string o = fmt::format("{}{:>3}  {:>10} {:>10} {:>10}  {:>8}  {:>15}  {:>6}  {:>10}  {:>10}  {:>9}\n", indent, "K",
                                "t_start", "t_min", "t_end", "f/f0", "M_s before→min", "drop", "ekin_peak",
                                "stiff_min", "ttest_max");
    for (std::size_t k = 0; k < events.size(); ++k) {
        const Precursor& p = events[k];
        const std::string ms = cell(p.sliding_before, "{:g}") + " → " + cell(p.sliding_min, "{:g}");
        o += fmt::format("{}{:>3}  {:>10} {:>10} {:>10}  {:>8}  {:>15}  {:>5}%  {:>10}  {:>10}  {:>9}{}\n", indent, k,
                         cell(p.t_start, "{:.6g}"), cell(p.t_min, "{:.6g}"), cell(p.t_end, "{:.6g}"),
                         cell(p.f_over_f0, "{:.5f}"), ms, cell(100 * p.drop_fraction, "{:.1f}"),
                         cell(p.ekin_peak, "{:.3g}"), cell(p.stiffness_min, "{:.3g}"), cell(p.ttest_max, "{:.3g}"),
                         p.complete ? "" : failure_reached ? "  (into failure)" : "  (open)");
    }
    return o;
}

std::string catalogueListText(const std::vector<EventMeasures>& measures, const std::string& indent) {
    std::string o = fmt::format("{}{:>3}  {:>19}  {:>9}  {:>13}  {:>13}  {:>9}  {:>10}  {:>10}  {:>13}  {:>5}  {:>9}\n",
                                indent, "K", "epicentre (x, y)", "radius", "hot raw", "hot non-aff.", "dM_s/N",
                                "E_released", "stress_dip", "lost/gained", "dM", "lead");
    auto pct = [](double f, double sh) {
        return std::isfinite(f) ? fmt::format("{:.2g}%:{:.0f}%", 100 * f, 100 * sh) : std::string("n/a");
    };
    for (std::size_t k = 0; k < measures.size(); ++k) {
        const EventMeasures& m = measures[k];
        const std::string where = std::isfinite(m.x_epicentre) ? fmt::format("({:.4g}, {:.4g})", m.x_epicentre, m.y_epicentre)
                                                               : std::string("n/a");
        const std::string lg = std::isfinite(m.contacts_lost)
                                   ? fmt::format("{:g}/{:g} ({}/{})", m.contacts_lost, m.contacts_gained,
                                                 cell(m.lost_permanently, "{:g}"), cell(m.gained_permanently, "{:g}"))
                                   : std::string("n/a");
        o += fmt::format("{}{:>3}  {:>19}  {:>9}  {:>13}  {:>13}  {:>9}  {:>10}  {:>10}  {:>13}  {:>5}  {:>9}\n", indent, k,
                         where, cell(m.radius, "{:.3g}"), pct(m.hot_fraction, m.hot_share),
                         pct(m.hot_fraction_na, m.hot_share_na), cell(m.drop_per_disk, "{:.3g}"),
                         cell(m.energy_released, "{:.3g}"), cell(m.stress_drop, "{:.3g}"), lg,
                         cell(m.contacts_change, "{:g}"), cell(m.lead_time, "{:.3g}"));
    }
    return o;
}

std::string precursorListJson(const std::vector<Precursor>& events, bool failure_reached, const std::string& indent,
                              const std::vector<EventMeasures>* measures) {
    if (events.empty()) return "[]";
    std::string o = "[";
    for (std::size_t k = 0; k < events.size(); ++k) {
        const Precursor& p = events[k];
        o += fmt::format(
            "{}\n{}  {{\"k\": {}, \"t_start\": {}, \"t_min\": {}, \"t_end\": {}, \"f_over_f0\": {}, "
            "\"sliding_before\": {}, \"sliding_min\": {}, \"sliding_max_before\": {}, \"drop_fraction\": {}, "
            "\"ekin_peak\": {}, \"t_ekin_peak\": {}, \"stiffness_min\": {}, \"ttest_max\": {}, \"noise\": {}, "
            "\"need\": {}, \"complete\": {}, \"into_failure\": {}}}",
            k ? "," : "", indent, k, jsonNum(p.t_start), jsonNum(p.t_min), jsonNum(p.t_end), jsonNum(p.f_over_f0),
            jsonNum(p.sliding_before), jsonNum(p.sliding_min), jsonNum(p.sliding_max_before), jsonNum(p.drop_fraction),
            jsonNum(p.ekin_peak), jsonNum(p.t_ekin_peak), jsonNum(p.stiffness_min), jsonNum(p.ttest_max),
            jsonNum(p.noise), jsonNum(p.need),
            p.complete ? "true" : "false", !p.complete && failure_reached ? "true" : "false");
        if (measures && k < measures->size()) {
            o.pop_back(); // the closing brace
            const std::vector<double> v = eventMeasureValues((*measures)[k]);
            const auto& names = eventMeasureNames();
            for (std::size_t c = 0; c < names.size(); ++c) o += fmt::format(", \"{}\": {}", names[c], jsonNum(v[c]));
            o += "}";
        }
    }
    return o + "\n" + indent + "]";
}

int eventsCommand(const EventsOptions& o) {
    h5::silenceErrors();
    const std::string& path = o.file;
    try {
        std::vector<Override> overrides;
        for (const std::string& s : o.sets) {
            Override ov = parseOverride(s);
            static const std::vector<std::string> keys{"rule",         "threshold",   "recovery",   "window", "cell",
                                                       "significance", "noise_cells", "min_sliding"};
            if (ov.section != "events" || std::find(keys.begin(), keys.end(), ov.key) == keys.end())
                throw SceneError(fmt::format("--set {}: events rebuilds the table with other [events] parameters only "
                                             "(events.rule, events.threshold, events.recovery, events.window, "
                                             "events.cell, events.significance, events.noise_cells, events.min_sliding)",
                                             s));
            overrides.push_back(std::move(ov));
        }
        // A writer holds the lock from before it reads to after it has written: no run or
        // resume can append rows or events in between.
        FileLock lock;
        if (o.write) {
            checkRunFilePath(path);
            lock = FileLock::acquire(path, /*create=*/false);
        }
        Rebuild r = readRebuild(path, overrides);
        if (o.write && r.last_stop != "done")
            throw h5::H5Error(fmt::format(
                "the run has not reached its end (last stop: {}): resume would continue the online table; finish it "
                "with grainscope resume {}, or look without writing (--dry-run)",
                r.last_stop.empty() ? "none: running, or killed" : r.last_stop, path));
        const bool averaged = r.params.rule == PrecursorRule::Averaged;
        const std::vector<Precursor> events = detectPrecursors(averaged ? r.cells : r.rows, r.params);
        const std::vector<EventMeasures> measures = measureEvents(RunFileReader(path), events);

        // The comparison, row by row and bit for bit (NaN equals NaN).
        std::vector<std::string> diffs;
        bool identical = false;
        if (r.online) {
            const auto& on = *r.online;
            const auto& names = precursorColumns();
            for (std::size_t k = 0; k < std::min(on.size(), events.size()); ++k) {
                const auto a = precursorRow(on[k]), b = precursorRow(events[k]);
                for (std::size_t c = 0; c < names.size(); ++c)
                    if (!sameValue(a[c], b[c]))
                        diffs.push_back(fmt::format("event {}: {} online {:.17g}, rebuilt {:.17g}", k, names[c], a[c], b[c]));
            }
            for (std::size_t k = events.size(); k < on.size(); ++k)
                diffs.push_back(fmt::format("event {} (t_start = {:.6g}) is only in the online table", k, on[k].t_start));
            for (std::size_t k = on.size(); k < events.size(); ++k)
                diffs.push_back(fmt::format("event {} (t_start = {:.6g}) is only in the rebuilt table{}", k,
                                            events[k].t_start,
                                            !events[k].complete && r.last_stop != "done"
                                                ? " (still open at the last row: the run has not reached its end)"
                                                : ""));
            identical = diffs.empty();
        }
        bool written = false;
        if (o.write) {
            writePrecursorTable(path, events, r.params, measures);
            written = true;
        }

        std::ostringstream out;
        const std::string online_n = r.online ? std::to_string(r.online->size()) : "null";
        if (o.json) {
            out << "{\n  \"file\": " << jsonString(path) << ",\n  \"rule\": \"" << (averaged ? "averaged" : "paper")
                << "\",\n  \"threshold\": " << jsonNum(r.params.threshold)
                << ",\n  \"recovery\": " << jsonNum(r.params.recovery) << ",\n  \"window\": " << jsonNum(r.params.window);
            if (averaged)
                out << ",\n  \"cell\": " << jsonNum(r.params.cell) << ",\n  \"significance\": "
                    << jsonNum(r.params.significance) << ",\n  \"noise_cells\": " << jsonNum(r.params.noise_cells)
                    << ",\n  \"min_sliding\": " << jsonNum(r.params.min_sliding) << ",\n  \"cells\": " << r.cells.size()
                    << ",\n  \"cells_recorded\": " << (r.cells_recorded ? "true" : "false");
            out << ",\n  \"rows\": " << r.rows.size() << ",\n  \"events\": " << events.size()
                << ",\n  \"precursors\": " << precursorListJson(events, r.failure, "  ", &measures)
                << ",\n  \"online_events\": " << online_n << ",\n  \"identical\": " << (identical ? "true" : "false")
                << ",\n  \"differences\": [";
            for (std::size_t k = 0; k < diffs.size(); ++k) out << (k ? ", " : "") << jsonString(diffs[k]);
            out << "],\n  \"notes\": [";
            for (std::size_t k = 0; k < r.notes.size(); ++k) out << (k ? ", " : "") << jsonString(r.notes[k]);
            out << "],\n  \"written\": " << (written ? "true" : "false") << "\n}\n";
        } else {
            if (averaged)
                out << fmt::format("{}: {} precursor{} from {} cells of {:g}{}{} (rule averaged: threshold = {:g}, "
                                   "significance = {:g} sigma over {:g} cells, min_sliding = {:g}, recovery = {:g}, "
                                   "window = {:g})\n",
                                   path, events.size(), events.size() == 1 ? "" : "s", r.cells.size(), r.params.cell,
                                   r.cells_recorded ? "" : " made of the regular rows", r.failure ? " before failure" : "",
                                   r.params.threshold, r.params.significance, r.params.noise_cells, r.params.min_sliding,
                                   r.params.recovery, r.params.window);
            else
                out << fmt::format("{}: {} precursor{} from {} regular loading rows{} (rule paper: threshold = {:g}, "
                                   "recovery = {:g}, window = {:g})\n",
                                   path, events.size(), events.size() == 1 ? "" : "s", r.rows.size(),
                                   r.failure ? " before failure" : "", r.params.threshold, r.params.recovery,
                                   r.params.window);
            for (const std::string& n : r.notes) out << "  note: " << n << "\n";
            if (!events.empty()) {
                out << precursorListText(events, r.failure, "  ");
                out << "  the catalogue (docs/analyses.md, \"The precursor catalogue\"; hot = disks above the mean "
                       "E_kin : their share of it):\n"
                    << catalogueListText(measures, "  ");
            }
            if (!r.online)
                out << "  the file has no online table (/events/precursors): nothing to compare with\n";
            else if (identical)
                out << fmt::format("  identical to the online table ({} events)\n", events.size());
            else {
                out << fmt::format("  differs from the online table ({} events online, {} rebuilt):\n", r.online->size(),
                                   events.size());
                const std::size_t shown = std::min<std::size_t>(diffs.size(), 20);
                for (std::size_t k = 0; k < shown; ++k) out << "    " << diffs[k] << "\n";
                if (diffs.size() > shown) out << fmt::format("    ... and {} more differences\n", diffs.size() - shown);
            }
            out << (written ? fmt::format("  written to {}:/events/precursors\n", path)
                            : fmt::format("  dry run: {} is unchanged\n", path));
        }
        std::fputs(out.str().c_str(), stdout);
        std::fflush(stdout);
    } catch (const LockError& e) {
        printError(aboutFile(path, fmt::format("{}; events writes the file only when no run or resume is writing it "
                                               "(--dry-run reads it anyway)",
                                               e.what())));
        return kExitUsage;
    } catch (const h5::H5Error& e) {
        printError(aboutFile(path, e.what()));
        return kExitUsage;
    } catch (const SceneError& e) {
        printError(aboutFile(path, e.what()));
        return kExitUsage;
    } catch (const std::invalid_argument& e) { // parameters out of the detector's range
        printError(aboutFile(path, e.what()));
        return kExitUsage;
    } catch (const std::exception& e) {
        printError(fmt::format("{}: the file is damaged ({})", path, e.what()));
        return kExitUsage;
    }
    return kExitOk;
}

} // namespace gs
