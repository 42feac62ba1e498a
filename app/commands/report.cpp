// `grainscope report`: the paper's figures, pictures and films of one biaxial run, and the
// paper's findings beside this run's, in one self-contained folder. Every figure is drawn by the
// command a user would run (`plot`, `render`, `movie`), so the report shows nothing those do not.
#include "report.h"

#include "commands.h"
#include "output_rule.h"
#include "plot.h"
#include "render_commands.h"

#include "film/frames.h"
#include "render/png.h"
#include "render/renderer.h"
#include "render/views.h"
#include "runfile/layout.h"
#include "runfile/run_reader.h"
#include "runfile/version.h"
#include "scene/scene_file.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>
#include <stdexcept>

namespace gs {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

struct ReportError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// ---- The paper's findings (Welker & McNamara, "Aspects of weakening in granular assemblies")

// The one table of the paper's values. The order is the report's.
const std::vector<PaperClaim> kClaims = {
    {"failure_load", "Sec. 3.5, Fig. 10", "failure (the strain crossing 5 %) at f/f0", "2.18",
     "3 standard deviations of the failure load over seeds at this N: sd = 0.104 (N/1024)^-0.385 "
     "(docs/ensembles: 0.10 at N = 1024, 0.06 at 4096); one seed of the paper against one here"},
    {"ekin_global_damping", "Sec. 2.5", "E_kin at the end of the global damping", "2.6e-11",
     "within a factor 10: it depends on the random initial packing and on when the damping stops"},
    {"ekin_grain_damping", "Sec. 2.5", "E_kin at the end of the grain damping", "4.6e-21",
     "within a factor 10, as above (it is 10 orders of magnitude under the global damping's)"},
    {"mean_overlap", "Sec. 2.4", "mean overlap D_n/R", "0.3 %",
     "within a factor 3: the paper does not say at which load, and the overlap grows with the pressure, which "
     "doubles in the loading (measured here at the end of the preparation)"},
    {"sliding_max_volume_min", "Sec. 3.3", "the maximum of M_s coincides with the minimum of the volume",
     "the same f/f0", "|difference of their f/f0| <= 0.1: both are broad extrema of noisy curves"},
    {"regimes_split", "Sec. 3.6, Table 1", "the two regimes meet (M_s maximum) at f/f0", "1.8 (Table 1; 1.7 in Sec. 3.3)",
     "within 0.15 of 1.75, the middle of the paper's two values"},
    {"volume_dilation", "Sec. 3.2, Table 1", "the volume decreases, then increases until failure", "decrease, then increase",
     "the signs of the volume's trend in the two regimes"},
    {"volume_drop", "Sec. 3.2", "the largest decrease of the volume, Delta V_max / V_0", "-0.05 %",
     "the same sign and within a factor 3 (a property of stiff disks: kn = 1600)"},
    {"contacts_decrease", "Sec. 3.2", "the contacts M decrease during the loading", "decrease",
     "M just before failure below M at the loading's start"},
    {"dominant_before", "Sec. 3.3.1, Table 1", "the dominant status change before the M_s maximum", "C->S",
     "the most frequent change (raw counts)"},
    {"dominant_after", "Sec. 3.3.1, Table 1", "the dominant status change after the M_s maximum", "S->O",
     "the largest NET change: C->S and S->C cancel (the paper: 'their difference fluctuates around zero'), so "
     "S->O must exceed |C->S - S->C|; the raw counts are given too"},
    {"sliding_trend", "Table 1", "M_s rises, then falls", "rises, then falls", "the signs of M_s's trend in the two regimes"},
    {"ttest_signs", "Sec. 3.4, Table 1", "the t-test of the sliding contacts", "< 0 (uniform), then > 0 (clustered)",
     "the sign of its mean in each regime"},
    {"fn_sliding", "Table 1", "<Fn>_sliding rises, then stays", "rises, then flat",
     "the trend in each regime (flat: the fitted change over the regime within its noise)"},
    {"precursors_before_failure", "Sec. 4.1", "precursors (M_s plunging by >= 10 % of its maximum) before failure",
     "several (two marked in Figs. 2-8)", "at least 2"},
    {"precursors_where", "Sec. 3.6", "precursors appear from the start of the second regime and become more frequent",
     "after the M_s maximum, more often near failure",
     "the first precursor no more than 0.1 in f/f0 before the M_s maximum (the paper's own first, at 1.71, is 0.09 "
     "before its Table 1 boundary at 1.8), and more of them in the second half of the load range from the first to "
     "failure than in the first half"},
    {"first_precursor_load", "Sec. 4.2", "the first precursor's load f/f0", "1.71",
     "within 0.15: about the spread of the failure load at N = 1024 (its precursors move with it)"},
    {"ekin_precursor_small", "Sec. 4.2", "E_kin's peak at a precursor is much smaller than at failure",
     "much smaller", "every precursor's peak at least 10 times under the largest E_kin at or after failure"},
    {"k_negative", "Sec. 4.2, Fig. 12", "k = v.K.v / v.v < 0 while E_kin rises at the precursor", "k < 0",
     "the first precursor's lowest k (catalogue k_min) below 0"},
    {"hot_disks_peak", "Sec. 4.3, Fig. 13", "near the E_kin peak, the disks above the mean E_kin and their share",
     "0.63 % of the disks carry 85 %",
     "of the non-affine kinetic energy (the box's affine motion taken off, which is most of E_kin near the moving "
     "walls): at most 5 % of the disks carry at least half, at the snapshot nearest the peak (the paper's is at the "
     "peak itself); all of E_kin is shown beside"},
    {"hot_disks_after", "Sec. 4.3, Fig. 14", "shortly after, the energy spreads", "16 % of the disks carry 64 %",
     "of the non-affine energy: more disks above its mean than at the peak, their share between 30 and 95 %, at "
     "the next snapshot"},
};

// ---- Small helpers

double num(const json& j, const char* key) {
    if (!j.contains(key) || !j[key].is_number()) return NAN;
    return j[key].get<double>();
}

std::string str(const json& j, const char* key) {
    return j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : std::string();
}

std::string g(double v, int digits = 4) { return std::isfinite(v) ? fmt::format("{:.{}g}", v, digits) : "n/a"; }

std::string pct(double v, int digits = 3) { return std::isfinite(v) ? fmt::format("{:.{}g} %", 100 * v, digits) : "n/a"; }

std::string html(const std::string& s) {
    std::string o;
    for (char c : s) {
        if (c == '<') o += "&lt;";
        else if (c == '>') o += "&gt;";
        else if (c == '&') o += "&amp;";
        else if (c == '"') o += "&quot;";
        else o += c;
    }
    return o;
}

// One figure, still or film of the report.
struct Item {
    std::string id;      // file stem
    std::string label;   // "Fig. 2" (the paper's number), "Film 1"
    std::string title;   // what it is
    std::string caption; // what it shows in this run
    std::string file;    // PNG or MP4 in DIR ("" when not drawn)
    std::string svg;     // the same as SVG, for gnuplot's figures
    std::string reason;  // why it was not drawn
    json numbers = json::object();
    bool film = false;
    std::string section; // "loading" (the paper's Sec. 3), "precursor" (Sec. 4), "films"
};

// The hot disks of a snapshot's energies (frames.h): NaN where there is no energy.
std::pair<double, double> hotOf(const std::vector<float>& e) {
    const HotDisks h = hotDisks(e);
    return h.any ? std::pair<double, double>{h.fraction, h.share} : std::pair<double, double>{NAN, NAN};
}

class Report {
public:
    Report(const ReportOptions& o) : o_(o), reader_(o.file) {}

    int run();

private:
    const ReportOptions& o_;
    RunFileReader reader_;
    SceneParams scene_;
    json info_;
    std::vector<Item> items_;
    json claims_ = json::array();
    json table1_ = json::object();
    std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
    int step_ = 0, steps_ = 0;
    std::string section_ = "loading"; // of the items made now

    void progress(const std::string& what) {
        ++step_;
        if (o_.quiet) return;
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
        std::fprintf(stderr, "grainscope report: [%d/%d] %s (%.0f s so far)\n", step_, steps_, what.c_str(), s);
    }
    std::string path(const std::string& name) const { return (fs::path(o_.out) / name).string(); }

    void plot(const std::string& label, const std::string& id, const std::string& figure, const std::string& title,
              const std::string& caption, int event = -1);
    void still(const std::string& label, const std::string& id, const std::string& view, const std::string& title,
               const std::string& caption, double t, json numbers = json::object());
    void film(const std::string& label, const std::string& id, MovieOptions m, const std::string& title,
              const std::string& caption);
    void missing(const std::string& label, const std::string& id, const std::string& title, const std::string& why,
                 bool is_film = false);
    void gnuplotFigure(const std::string& label, const std::string& id, const std::string& title,
                       const std::string& caption, const std::string& body);

    // The snapshot nearest t (loading ones only); nullopt without any.
    std::optional<SnapshotInfo> nearestSnapshot(double t) const;
    render::Frame frameOf(const SnapshotData& d, render::View v) const;
    // A still of a state the file holds (a snapshot or a caught state) drawn here: `render`
    // draws snapshots only.
    void drawn(const std::string& label, const std::string& id, const std::string& view, const std::string& title,
               const std::string& caption, const SnapshotData& d, json numbers);

    // hot: the hot disks' fraction and share of E_kin, then of the non-affine energy.
    struct Hot {
        double fraction, share, na_fraction, na_share;
    };
    void claims(const json& first, Hot peak, Hot after, double contacts_start, double contacts_before_failure,
                double ekin_failure_max);
    void writeJson() const;
    void writeHtml() const;
};

std::optional<SnapshotInfo> Report::nearestSnapshot(double t) const {
    std::optional<SnapshotInfo> best;
    for (const SnapshotInfo& s : reader_.snapshots(true))
        if (s.phase == 2 && (!best || std::fabs(s.t - t) < std::fabs(best->t - t))) best = s;
    return best;
}


render::Frame Report::frameOf(const SnapshotData& d, render::View v) const {
    FrameContext ctx = contextFromFile(reader_, scene_, d.t);
    return buildFrame(d, scene_, render::needsOf(v), ctx);
}

void Report::drawn(const std::string& label, const std::string& id, const std::string& view, const std::string& title,
                   const std::string& caption, const SnapshotData& d, json numbers) {
    progress(label + " " + title);
    Item it;
    it.label = label, it.id = id, it.title = title, it.caption = caption, it.numbers = std::move(numbers);
    try {
        const render::View v = render::parseView(view);
        render::Frame f = frameOf(d, v);
        render::RenderSettings rs;
        rs.width = 1280, rs.height = 720;
        render::Renderer r(rs);
        render::writePng(path(id + ".png"), r.draw(f, v));
        it.file = id + ".png";
    } catch (const std::exception& e) {
        it.reason = std::string("drawing it failed: ") + e.what();
    }
    it.section = section_;
    items_.push_back(it);
}

void Report::missing(const std::string& label, const std::string& id, const std::string& title, const std::string& why,
                     bool is_film) {
    Item it;
    it.label = label, it.id = id, it.title = title, it.reason = why, it.film = is_film;
    it.section = it.film ? "films" : section_;
    items_.push_back(it);
}

void Report::plot(const std::string& label, const std::string& id, const std::string& figure, const std::string& title,
                  const std::string& caption, int event) {
    progress(label + " " + title);
    Item it;
    it.label = label, it.id = id, it.title = title, it.caption = caption;
    for (const char* ext : {"png", "svg"}) {
        PlotOptions p;
        p.file = o_.file;
        p.figure = figure;
        p.output = path(id + "." + ext);
        p.width = 900, p.height = 600;
        p.force = true, p.quiet = true;
        if (event >= 0) p.event = event, p.has_event = true;
        const int code = plotCommand(p);
        if (code != 0) {
            it.reason = fmt::format("grainscope plot --figure {} failed (exit {}; its message is above)", figure, code);
            break;
        }
        (std::string(ext) == "png" ? it.file : it.svg) = id + "." + ext;
    }
    if (!it.reason.empty()) it.file.clear(), it.svg.clear();
    it.section = it.film ? "films" : section_;
    items_.push_back(it);
}

void Report::still(const std::string& label, const std::string& id, const std::string& view, const std::string& title,
                   const std::string& caption, double t, json numbers) {
    progress(label + " " + title);
    Item it;
    it.label = label, it.id = id, it.title = title, it.caption = caption, it.numbers = std::move(numbers);
    RenderOptions r;
    r.file = o_.file;
    r.view = view;
    r.output = path(id + ".png");
    r.size = "1280x720";
    r.has_time = true, r.time = t;
    r.force = true, r.quiet = true;
    const int code = renderCommand(r);
    if (code == 0) it.file = id + ".png";
    else it.reason = fmt::format("grainscope render --view {} failed (exit {}; its message is above)", view, code);
    it.section = it.film ? "films" : section_;
    items_.push_back(it);
}

void Report::film(const std::string& label, const std::string& id, MovieOptions m, const std::string& title,
                  const std::string& caption) {
    progress(label + " " + title);
    Item it;
    it.label = label, it.id = id, it.title = title, it.caption = caption, it.film = true;
    m.file = o_.file;
    m.output = path(id + ".mp4");
    m.size = "640x360";
    m.fps = 12;
    m.force = true, m.quiet = true;
    const int code = movieCommand(m);
    if (code == 0) it.file = id + ".mp4";
    else it.reason = fmt::format("grainscope movie failed (exit {}; its message is above)", code);
    it.section = it.film ? "films" : section_;
    items_.push_back(it);
}

void Report::gnuplotFigure(const std::string& label, const std::string& id, const std::string& title,
                           const std::string& caption, const std::string& body) {
    progress(label + " " + title);
    Item it;
    it.label = label, it.id = id, it.title = title, it.caption = caption;
    for (const char* ext : {"png", "svg"}) {
        const std::string err = gnuplotDraw(path(id + "." + ext), 900, 600, body);
        if (!err.empty()) {
            it.reason = "gnuplot: " + err;
            break;
        }
        (std::string(ext) == "png" ? it.file : it.svg) = id + "." + ext;
    }
    if (!it.reason.empty()) it.file.clear(), it.svg.clear();
    it.section = it.film ? "films" : section_;
    items_.push_back(it);
}

// The rows of the series with lo <= t <= hi as an inline gnuplot data block of the columns.
std::string dataBlock(const RunFileReader& f, double lo, double hi, const std::vector<std::string>& cols, std::size_t& n) {
    const std::vector<double> t = f.columnOrEmpty("t");
    std::vector<std::vector<double>> c;
    for (const auto& name : cols) c.push_back(f.columnOrEmpty(name));
    std::string s = "$DATA << EOD\n";
    n = 0;
    for (std::size_t r = 0; r < t.size(); ++r) {
        if (t[r] < lo || t[r] > hi) continue;
        s += fmt::format("{:.10g}", t[r]);
        for (const auto& col : c) s += fmt::format(" {:.10g}", r < col.size() ? col[r] : NAN);
        s += "\n";
        ++n;
    }
    return s + "EOD\n";
}

int Report::run() {
    scene_ = parseStoredScene(reader_.sceneText(), o_.file + ":/scene");
    if (scene_.type != SceneType::Biaxial)
        throw ReportError(fmt::format("{} is a {} run (scene {}): the report re-makes the paper's figures of the "
                                      "biaxial test, which only a biaxial run has",
                                      o_.file, scene_.type == SceneType::Biaxial ? "biaxial" : "non-biaxial", scene_.name));
    info_ = json::parse(runSummary(o_.file, true));
    if (!(num(info_, "duration_loading") > 0) || !info_.contains("regimes"))
        throw ReportError(fmt::format("{} has no loading: it stopped at t = {} before the loading began; continue it "
                                      "with `grainscope resume {}`, then make its report",
                                      o_.file, g(num(info_, "t_end")), o_.file));
    if (fs::exists(o_.out) && !fs::is_directory(o_.out))
        throw OutputRefused(fmt::format("-o {}: that is a file; the report is a folder (created if absent)", o_.out));
    if (fs::exists(fs::path(o_.out) / "index.html") && !o_.force)
        throw OutputRefused(fmt::format("-o {}: holds a report already (index.html); pass --force to replace it, or "
                                        "choose another folder",
                                        o_.out));
    fs::create_directories(o_.out);

    const double ff = num(info_, "failure_f_over_f0");
    const bool failed = std::isfinite(ff);
    const double t_fail = reader_.eventNumber(layout::event::kFailure, layout::event::kT);
    const json& pre = info_.contains("precursors") && info_["precursors"].is_array() ? info_["precursors"] : json::array();
    // The first precursor: the first row that is not the failure itself.
    json first;
    int first_k = -1;
    for (std::size_t k = 0; k < pre.size(); ++k)
        if (!(pre[k].contains("into_failure") && pre[k]["into_failure"].is_boolean() && pre[k]["into_failure"].get<bool>())) {
            first = pre[k];
            first_k = static_cast<int>(k);
            break;
        }
    steps_ = 9 + 1 + (first_k >= 0 ? 8 : 0) + (o_.films ? 2 : 0); // the progress lines

    // ---- The loading (the paper's Sec. 3)
    const std::string upto = failed ? fmt::format(" up to failure at f/f0 = {:.4g} (marked)", ff) : " (the run did not fail)";
    plot("Fig. 2", "fig02-stress-strain", "stress-strain", "stress against strain",
         "Deviatoric stress against deviatoric strain in the loading" + upto + "; the arrows mark the precursors.");
    plot("Fig. 3", "fig03-kinetic-energy", "kinetic-energy", "kinetic energy",
         "E_kin against f/f0, log scale" + upto + ": the precursors are its spikes.");
    plot("Fig. 4", "fig04-volume-contacts", "volume-contacts", "volume and contacts",
         fmt::format("Relative change of the volume and of the contacts M against f/f0; the volume's minimum is at "
                     "f/f0 = {}.",
                     g(num(info_, "volume_min_f_over_f0"))));
    plot("Fig. 5", "fig05-power", "power", "power at the walls", "Power injected at the walls, and M, against f/f0.");
    plot("Fig. 6", "fig06-sliding", "sliding", "sliding contacts",
         fmt::format("M_s against f/f0: its maximum {} at f/f0 = {}, the plunges are the precursors.",
                     g(num(info_, "sliding_max")), g(num(info_, "sliding_max_f_over_f0"))));
    plot("Fig. 7", "fig07-normal-forces", "normal-forces", "normal forces",
         "Mean normal force over all contacts and over the sliding ones against f/f0.");
    plot("Fig. 8", "fig08-transitions", "transitions", "status changes",
         "Contact status changes per series row against f/f0.");
    plot("Fig. 9", "fig09-ttest", "ttest", "t-test", "The t-test of the sliding contacts' positions: < 0 uniform, > 0 clustered.");
    // Fig. 10: the sliding contacts just before failure, at the paper's distance from it (2.15 against 2.18).
    {
        const std::string title = "sliding contacts just before failure";
        if (!failed) {
            progress("Fig. 10 " + title);
            missing("Fig. 10", "fig10-sliding-map", title, "the run did not fail");
        } else {
            const double at = ff - (2.18 - 2.15);
            std::optional<SnapshotInfo> best;
            for (const SnapshotInfo& s : reader_.snapshots(true))
                if (s.phase == 2 && (!best || std::fabs(s.f_y / scene_.walls.f0 - at) < std::fabs(best->f_y / scene_.walls.f0 - at)))
                    best = s;
            if (!best) {
                progress("Fig. 10 " + title);
                missing("Fig. 10", "fig10-sliding-map", title, "the run has no snapshot in its loading");
            } else {
                const double got = best->f_y / scene_.walls.f0;
                still("Fig. 10", "fig10-sliding-map", "sliding", title,
                      fmt::format("The sliding contacts at f/f0 = {:.4g} (the snapshot nearest {:.4g}, 0.03 before this "
                                  "run's failure at {:.4g}, as the paper's 2.15 is before its 2.18).",
                                  got, at, ff),
                      best->t, {{"f_over_f0", got}, {"t", best->t}});
            }
        }
    }
    // Table 1: the two regimes.
    progress("Table 1 the two regimes");
    table1_ = info_["regimes"];

    // ---- The first precursor (the paper's Sec. 4)
    section_ = "precursor";
    double hot_peak_f = NAN, hot_peak_s = NAN, hot_after_f = NAN, hot_after_s = NAN;
    double na_peak_f = NAN, na_peak_s = NAN, na_after_f = NAN, na_after_s = NAN;
    if (first_k >= 0) {
        const double ts = num(first, "t_start"), te = num(first, "t_end"), tp = num(first, "t_ekin_peak");
        plot("Figs. 11, 12, 15", "fig11-precursor", "precursor", "the first precursor: M_s, E_kin, k and the t-test",
             fmt::format("Precursor {} (t = {} to {}, f/f0 = {}): M_s, E_kin, the stiffness k = v.K.v/v.v and the t-test "
                         "against t; dashed: its start and end, dotted: M_s's minimum.",
                         first_k, g(ts, 6), g(te, 6), g(num(first, "f_over_f0"))),
             first_k);
        // Figs. 13 and 14: the hot disks at the E_kin peak and shortly after. The peak is the
        // state the precursor watch caught there (/event_states, docs/analyses.md) when the file
        // has it, else the snapshot nearest t_ekin_peak; "after" is the next snapshot.
        std::optional<SnapshotData> peak;
        std::string peak_from;
        for (const CaughtStates& c : reader_.eventStates())
            if (std::fabs(c.t_start - ts) < 1e-9 && c.peak) peak = c.peak, peak_from = "the state caught at the peak";
        if (!peak) {
            const auto near = nearestSnapshot(tp);
            if (near && std::fabs(near->t - tp) <= std::max(0.1, te - ts))
                peak = reader_.snapshot(*near), peak_from = "the snapshot nearest the peak";
        }
        if (!peak) {
            const auto near = nearestSnapshot(tp);
            const std::string why = fmt::format("no caught state and no snapshot near the E_kin peak at t = {} (the "
                                                "nearest is {}): record dense snapshots (output.dense_snapshot_interval)",
                                                g(tp, 6), near ? g(near->t, 6) : std::string("none"));
            for (const char* f : {"Fig. 13", "Fig. 13b", "Fig. 14", "Fig. 14b"}) progress(std::string(f) + " hot disks");
            missing("Fig. 13", "fig13-hot-peak", "hot disks at the E_kin peak", why);
            missing("Fig. 14", "fig14-hot-after", "hot disks shortly after", why);
        } else {
            const render::Frame fp = frameOf(*peak, render::View::KeNonaffine);
            hot_peak_f = fp.ke_hot_fraction, hot_peak_s = fp.ke_hot_share;
            const auto [na_f, na_s] = hotOf(fp.ke_nonaffine);
            na_peak_f = na_f, na_peak_s = na_s;
            const json nums = {{"t", peak->t}, {"from", peak_from}, {"hot_fraction", hot_peak_f}, {"hot_share", hot_peak_s},
                               {"hot_fraction_na", na_f}, {"hot_share_na", na_s},
                               {"catalogue_hot_fraction_na", num(first, "hot_fraction_na")},
                               {"catalogue_hot_share_na", num(first, "hot_share_na")}};
            drawn("Fig. 13", "fig13-hot-peak", "ke-hot", "hot disks at the E_kin peak",
                  fmt::format("The disks above the mean kinetic energy (black) at t = {} ({}; E_kin's peak in the series "
                              "at {}): {} of the disks carry {} of E_kin (the paper: 0.63 % carry 85 %). Of the "
                              "non-affine energy (the box's affine field taken off, as in ke-nonaffine): {} carry {}; "
                              "with the catalogue's fitted linear field (docs/analyses.md): {} carry {}.",
                              g(peak->t, 7), peak_from, g(tp, 7), pct(hot_peak_f), pct(hot_peak_s), pct(na_f), pct(na_s),
                              pct(num(first, "hot_fraction_na")), pct(num(first, "hot_share_na"))),
                  *peak, nums);
            drawn("Fig. 13b", "fig13b-nonaffine-peak", "ke-nonaffine", "non-affine kinetic energy at the E_kin peak",
                  "The same moment in ke-nonaffine: each disk's energy with the box's affine velocity field taken off "
                  "(near the moving walls that field is most of E_kin while nothing happens).",
                  *peak, nums);
            std::optional<SnapshotInfo> after;
            for (const SnapshotInfo& x : reader_.snapshots(true))
                if (x.t > peak->t + 1e-12) {
                    after = x;
                    break;
                }
            if (!after) {
                progress("Fig. 14 hot disks shortly after");
                progress("Fig. 14b non-affine kinetic energy shortly after");
                missing("Fig. 14", "fig14-hot-after", "hot disks shortly after", "no snapshot after the peak");
            } else {
                const SnapshotData da = reader_.snapshot(*after);
                const render::Frame fa = frameOf(da, render::View::KeNonaffine);
                hot_after_f = fa.ke_hot_fraction, hot_after_s = fa.ke_hot_share;
                const auto [na2_f, na2_s] = hotOf(fa.ke_nonaffine);
                na_after_f = na2_f, na_after_s = na2_s;
                const json nums2 = {{"t", da.t}, {"hot_fraction", hot_after_f}, {"hot_share", hot_after_s},
                                    {"hot_fraction_na", na2_f}, {"hot_share_na", na2_s}};
                drawn("Fig. 14", "fig14-hot-after", "ke-hot", "hot disks shortly after",
                      fmt::format("The same at the next snapshot, t = {} ({} after): {} of the disks carry {} (the paper: "
                                  "16 % carry 64 %). Non-affine: {} carry {}.",
                                  g(da.t, 7), g(da.t - peak->t, 3), pct(hot_after_f), pct(hot_after_s), pct(na2_f),
                                  pct(na2_s)),
                      da, nums2);
                drawn("Fig. 14b", "fig14b-nonaffine-after", "ke-nonaffine", "non-affine kinetic energy shortly after",
                      "The next snapshot in ke-nonaffine.", da, nums2);
            }
        }
        // Fig. 16: the sliding contacts per box at the largest t-value of the event.
        {
            const std::vector<double> t = reader_.columnOrEmpty("t"), tt = reader_.columnOrEmpty("ttest");
            double t_max = NAN, v_max = -INFINITY;
            const double hi = te + (te - ts);
            for (std::size_t r = 0; r < std::min(t.size(), tt.size()); ++r)
                if (t[r] >= ts && t[r] <= hi && std::isfinite(tt[r]) && tt[r] > v_max) v_max = tt[r], t_max = t[r];
            const auto at = std::isfinite(t_max) ? nearestSnapshot(t_max) : std::nullopt;
            if (!at) {
                progress("Fig. 16 sliding contacts per box");
                missing("Fig. 16", "fig16-boxes", "sliding contacts per box at the largest t-value",
                        std::isfinite(t_max) ? "no loading snapshot" : "no t-test in the event's rows");
            } else {
                still("Fig. 16", "fig16-boxes", "boxes", "sliding contacts per box at the largest t-value",
                      fmt::format("Sliding contacts per box of the t-test at t = {} (the largest t-value, {}, came at "
                                  "t = {}).",
                                  g(at->t, 6), g(v_max), g(t_max, 6)),
                      at->t, {{"t", at->t}, {"ttest_max", v_max}, {"t_ttest_max", t_max}});
            }
        }
        // Figs. 17 and 18: M and M_s, and stress against strain, around the event.
        {
            const double pad = std::max(te - ts, 0.05);
            std::size_t n = 0;
            const std::string data = dataBlock(reader_, ts - 3 * pad, te + 3 * pad, {"contacts", "sliding", "strain", "stress"}, n);
            const std::string marks = fmt::format("set arrow from {0}, graph 0 to {0}, graph 1 nohead dt 2 lc rgb '#808080'\n"
                                                  "set arrow from {1}, graph 0 to {1}, graph 1 nohead dt 2 lc rgb '#808080'\n",
                                                  ts, te);
            if (n < 3) {
                progress("Fig. 17 M and M_s");
                progress("Fig. 18 stress-strain");
                missing("Fig. 17", "fig17-contacts", "M and M_s around the first precursor", "fewer than 3 rows around it");
                missing("Fig. 18", "fig18-stress-strain", "stress-strain during the first precursor", "fewer than 3 rows around it");
            } else {
                gnuplotFigure("Fig. 17", "fig17-contacts", "M and M_s around the first precursor",
                              "The contacts M (left axis) and the sliding contacts M_s (right) against t around the first "
                              "precursor (dashed: its start and end): a permanent loss of contacts shows as M not coming back.",
                              data + marks +
                                  "set xlabel 't'\nset ylabel 'M'\nset y2label 'M_s'\nset ytics nomirror\nset y2tics\n"
                                  "set key outside below center horizontal\n"
                                  "plot $DATA using 1:2 with linespoints pt 7 ps 0.4 lc rgb '#1f4e9c' title 'M', "
                                  "$DATA using 1:3 axes x1y2 with linespoints pt 7 ps 0.4 lc rgb '#c0392b' title 'M_s'\n");
                gnuplotFigure("Fig. 18", "fig18-stress-strain", "stress-strain during the first precursor",
                              "Deviatoric stress against strain in the same window: the precursor's small stress drop.",
                              data + "set xlabel 'strain'\nset ylabel 'stress'\nunset key\n"
                                     "plot $DATA using 4:5 with linespoints pt 7 ps 0.4 lc rgb '#1f4e9c'\n");
            }
        }
    }

    // ---- Films
    if (o_.films) {
        if (first_k >= 0) {
            MovieOptions m;
            m.view = "ke-nonaffine";
            m.has_event = true, m.event = first_k;
            m.range = "run"; // one colour scale over the film's snapshots
            film("Film 1", "film1-first-precursor", m, "the first precursor",
                 "The non-affine kinetic energy per disk through the first precursor (its dense snapshots), one colour "
                 "scale for the whole film.");
        } else {
            missing("Film 1", "film1-first-precursor", "the first precursor", "the run has no precursor", true);
            progress("Film 1 the first precursor");
        }
        if (failed && std::isfinite(t_fail)) {
            MovieOptions m;
            m.view = "displacement";
            m.from = t_fail - 3.0;
            m.to = t_fail + 3.0;
            m.range = "run";
            film("Film 2", "film2-failure", m, "the failure",
                 fmt::format("The non-affine displacement since the loading began, from t = {} to {} around the failure "
                             "at t = {}: the shear band forms.",
                             g(t_fail - 3.0, 6), g(t_fail + 3.0, 6), g(t_fail, 6)));
        } else {
            missing("Film 2", "film2-failure", "the failure", "the run did not fail", true);
            progress("Film 2 the failure");
        }
    }

    // ---- The claims
    double contacts_start = NAN, contacts_before = NAN, ekin_fail_max = NAN;
    {
        const std::vector<double> t = reader_.columnOrEmpty("t"), ph = reader_.columnOrEmpty("phase"),
                                  m = reader_.columnOrEmpty("contacts"), e = reader_.columnOrEmpty("ekin");
        for (std::size_t r = 0; r < std::min({t.size(), ph.size(), m.size(), e.size()}); ++r) {
            if (ph[r] != 2) continue;
            if (!std::isfinite(contacts_start)) contacts_start = m[r];
            if (!failed || t[r] < t_fail) contacts_before = m[r];
            if (failed && t[r] >= t_fail) ekin_fail_max = std::isfinite(ekin_fail_max) ? std::max(ekin_fail_max, e[r]) : e[r];
        }
    }
    claims(first, {hot_peak_f, hot_peak_s, na_peak_f, na_peak_s}, {hot_after_f, hot_after_s, na_after_f, na_after_s},
           contacts_start, contacts_before, ekin_fail_max);
    writeJson();
    writeHtml();
    if (!o_.quiet) {
        std::uintmax_t bytes = 0;
        int files = 0;
        for (const auto& e : fs::directory_iterator(o_.out))
            if (e.is_regular_file()) bytes += e.file_size(), ++files;
        int holds = 0, differs = 0;
        for (const auto& c : claims_) {
            if (c["verdict"] == "holds") ++holds;
            else if (c["verdict"] == "differs") ++differs;
        }
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
        std::fprintf(stderr,
                     "grainscope report: %s/index.html: %d files, %.1f MB, in %.0f s; the paper's findings: %d hold, "
                     "%d differ, %zu not measured\n",
                     o_.out.c_str(), files, static_cast<double>(bytes) / 1e6, s, holds, differs,
                     claims_.size() - static_cast<std::size_t>(holds + differs));
    }
    return kExitOk;
}

// Each claim of kClaims measured on this run: its value, and holds / differs / not measured.
void Report::claims(const json& first, Hot peak, Hot after_, double contacts_start, double contacts_before,
                    double ekin_failure_max) {
    const json& rg = info_["regimes"];
    const json before = rg.contains("before_max") ? rg["before_max"] : json::object();
    const json after = rg.contains("after_max") ? rg["after_max"] : json::object();
    const double n = num(info_, "n");
    const json& pre = info_.contains("precursors") ? info_["precursors"] : json::array();
    const double ff = num(info_, "failure_f_over_f0"), msmax_f = num(info_, "sliding_max_f_over_f0");
    for (const PaperClaim& c : kClaims) {
        const std::string id = c.id;
        std::string value;
        std::optional<bool> holds;
        std::string why_not;
        auto range = [&](double v, bool ok) {
            if (std::isfinite(v)) holds = ok;
            else why_not = "not recorded in this run";
        };
        if (id == "failure_load") {
            const double sd = 0.104 * std::pow(n / 1024.0, -0.385);
            value = std::isfinite(ff) ? fmt::format("{:.4g} (tolerance +-{:.2g} at N = {:.0f})", ff, 3 * sd, n) : "no failure";
            if (std::isfinite(ff)) holds = std::fabs(ff - 2.18) <= 3 * sd;
            else why_not = "the run did not fail";
        } else if (id == "ekin_global_damping" || id == "ekin_grain_damping") {
            const double v = num(info_, id == "ekin_global_damping" ? "ekin_after_global_damping" : "ekin_after_grain_damping");
            const double paper = id == "ekin_global_damping" ? 2.6e-11 : 4.6e-21;
            value = g(v, 3);
            range(v, v > 0 && std::fabs(std::log10(v / paper)) <= 1);
        } else if (id == "mean_overlap") {
            const double v = num(info_, "mean_overlap_ratio_prepared");
            value = pct(v);
            range(v, v > 0.001 && v < 0.009);
        } else if (id == "sliding_max_volume_min") {
            const double v = num(info_, "volume_min_f_over_f0");
            value = fmt::format("M_s max at {}, volume min at {}", g(msmax_f), g(v));
            range(v - msmax_f, std::fabs(v - msmax_f) <= 0.1);
        } else if (id == "regimes_split") {
            value = g(msmax_f);
            range(msmax_f, std::fabs(msmax_f - 1.75) <= 0.15);
        } else if (id == "volume_dilation") {
            value = str(before, "volume") + ", then " + str(after, "volume");
            holds = str(before, "volume") == "decreases" && str(after, "volume") == "increases";
        } else if (id == "volume_drop") {
            const double v0 = num(info_, "lx0") * num(info_, "ly0"), dv = (num(info_, "volume_min") - v0) / v0;
            value = pct(dv, 3);
            range(dv, dv < 0 && std::fabs(std::log10(-dv / 5e-4)) <= std::log10(3.0));
        } else if (id == "contacts_decrease") {
            value = fmt::format("{} at the loading's start, {} just before failure", g(contacts_start, 6), g(contacts_before, 6));
            range(contacts_before - contacts_start, contacts_before < contacts_start);
        } else if (id == "dominant_before") {
            value = str(before, "dominant_change");
            holds = value == "cs";
            value = value == "cs" ? "C->S" : value;
        } else if (id == "dominant_after") {
            const json ch = after.contains("changes") ? after["changes"] : json::object();
            const double cs = num(ch, "cs"), sc = num(ch, "sc"), so = num(ch, "so");
            value = fmt::format("net C->S - S->C = {:.0f}, S->O = {:.0f} (raw: C->S {:.0f}, S->C {:.0f})", cs - sc, so, cs, sc);
            range(so, so > std::fabs(cs - sc));
        } else if (id == "sliding_trend") {
            value = str(before, "sliding") + ", then " + str(after, "sliding");
            holds = str(before, "sliding") == "increases" && str(after, "sliding") == "decreases";
        } else if (id == "ttest_signs") {
            const double a = num(before, "ttest_mean"), b = num(after, "ttest_mean");
            value = fmt::format("mean {} before the M_s maximum, {} after", g(a, 3), g(b, 3));
            range(a + b, a < 0 && b > 0);
        } else if (id == "fn_sliding") {
            value = str(before, "fn_sliding_mean") + ", then " + str(after, "fn_sliding_mean");
            holds = str(before, "fn_sliding_mean") == "increases" && str(after, "fn_sliding_mean") == "flat";
        } else if (id == "precursors_before_failure" || id == "precursors_where") {
            std::vector<double> loads;
            for (const auto& p : pre)
                if (!(p.contains("into_failure") && p["into_failure"].is_boolean() && p["into_failure"].get<bool>()))
                    loads.push_back(num(p, "f_over_f0"));
            if (id == "precursors_before_failure") {
                value = fmt::format("{}", loads.size());
                holds = loads.size() >= 2;
            } else if (loads.empty() || !std::isfinite(ff)) {
                why_not = loads.empty() ? "no precursor" : "the run did not fail";
            } else {
                const double mid = 0.5 * (loads.front() + ff);
                const auto late = std::count_if(loads.begin(), loads.end(), [&](double x) { return x >= mid; });
                const auto early = static_cast<long>(loads.size()) - late;
                value = fmt::format("first at {} (M_s max at {}); {} in the first half up to failure, {} in the second",
                                    g(loads.front()), g(msmax_f), early, late);
                holds = loads.front() >= msmax_f - 0.1 && late > early;
            }
        } else if (id == "first_precursor_load") {
            const double v = first.is_object() ? num(first, "f_over_f0") : NAN;
            value = g(v);
            range(v, std::fabs(v - 1.71) <= 0.15);
        } else if (id == "ekin_precursor_small") {
            double top = 0;
            for (const auto& p : pre)
                if (!(p.contains("into_failure") && p["into_failure"].is_boolean() && p["into_failure"].get<bool>()))
                    top = std::max(top, num(p, "ekin_peak"));
            value = fmt::format("largest precursor peak {}, largest E_kin at or after failure {}", g(top, 3),
                                g(ekin_failure_max, 3));
            range(ekin_failure_max, top > 0 && top * 10 <= ekin_failure_max);
        } else if (id == "k_negative") {
            const double v = first.is_object() ? num(first, "k_min") : NAN;
            int negative = 0, measured = 0;
            for (const auto& p : pre)
                if (std::isfinite(num(p, "k_min"))) ++measured, negative += num(p, "k_min") < 0;
            value = fmt::format("first precursor's k_min = {}; k_min < 0 at {} of the {} precursors measured", g(v, 3),
                                negative, measured);
            if (std::isfinite(v)) holds = v < 0;
            else why_not = "k was not measured at the first precursor (no dense snapshots there)";
        } else if (id == "hot_disks_peak") {
            value = fmt::format("non-affine energy: {} carry {}; all of E_kin: {} carry {}", pct(peak.na_fraction),
                                pct(peak.na_share), pct(peak.fraction), pct(peak.share));
            range(peak.na_fraction, peak.na_fraction <= 0.05 && peak.na_share >= 0.5);
        } else if (id == "hot_disks_after") {
            value = fmt::format("non-affine energy: {} carry {}; all of E_kin: {} carry {}", pct(after_.na_fraction),
                                pct(after_.na_share), pct(after_.fraction), pct(after_.share));
            range(after_.na_fraction, after_.na_fraction > peak.na_fraction && after_.na_share >= 0.3 &&
                                          after_.na_share <= 0.95);
        }
        if (!holds && why_not.empty()) why_not = "not measured";
        claims_.push_back({{"id", c.id},
                           {"section", c.section},
                           {"finding", c.finding},
                           {"paper", c.paper},
                           {"this_run", value},
                           {"tolerance", c.tolerance},
                           {"verdict", holds ? (*holds ? "holds" : "differs") : "not measured"},
                           {"why_not", why_not}});
    }
}

void Report::writeJson() const {
    json figures = json::array(), films = json::array();
    for (const Item& it : items_) {
        json j = {{"id", it.id}, {"label", it.label}, {"title", it.title}, {"caption", it.caption},
                  {"file", it.file}, {"drawn", !it.file.empty()}, {"reason", it.reason}, {"numbers", it.numbers}};
        if (!it.svg.empty()) j["svg"] = it.svg;
        (it.film ? films : figures).push_back(j);
    }
    const json out = {{"report", 1},
                      {"file", o_.file},
                      {"made_by", fmt::format("grainscope {} (commit {})", grainscopeVersion(), gitCommit())},
                      {"made_utc", utcNow()},
                      {"run", info_},
                      {"claims", claims_},
                      {"table1", table1_},
                      {"figures", figures},
                      {"films", films}};
    const std::string tmp = path("report.json.tmp");
    std::ofstream(tmp) << out.dump(1) << "\n";
    fs::rename(tmp, path("report.json"));
}

std::string arrow(const std::string& trend) {
    if (trend == "increases") return "&#8599; rises";
    if (trend == "decreases") return "&#8600; falls";
    if (trend == "flat") return "= flat";
    return html(trend);
}

void Report::writeHtml() const {
    std::ostringstream h;
    const std::string name = str(info_, "scene");
    h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>grainscope report: " << html(name)
      << "</title>\n<style>body{font-family:sans-serif;max-width:1100px;margin:1em auto;padding:0 1em;color:#222}"
         "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 6px;vertical-align:top;"
         "font-size:14px}th{background:#eee}.holds{background:#dff0d8}.differs{background:#f8d7da}.nm{background:#eee}"
         "figure{margin:1.5em 0}img,video{max-width:100%;border:1px solid #ccc}figcaption{font-size:14px}"
         ".missing{color:#a00}</style>\n</head><body>\n";
    h << "<h1>" << html(name) << ": the paper at this run's scale</h1>\n";
    h << "<p>Welker &amp; McNamara, <i>Aspects of weakening in granular assemblies</i>, re-made from <code>"
      << html(fs::path(o_.file).filename().string()) << "</code> by grainscope " << grainscopeVersion() << " (commit "
      << gitCommit() << ") on " << utcNow() << ". N = " << g(num(info_, "n"), 6) << ", failure at f/f0 = "
      << g(num(info_, "failure_f_over_f0")) << ". Every number below is in <a href=\"report.json\">report.json</a>.</p>\n";
    h << "<nav><a href=\"#claims\">The paper's findings</a> | <a href=\"#loading\">The loading</a> | <a href=\"#table1\">"
         "Table 1</a> | <a href=\"#precursor\">The first precursor</a> | <a href=\"#films\">Films</a></nav>\n";
    // Claims
    h << "<h2 id=\"claims\">The paper's findings and this run</h2>\n<table><tr><th>finding</th><th>section</th><th>"
         "paper</th><th>this run</th><th>tolerance, and why</th><th>verdict</th></tr>\n";
    for (const auto& c : claims_) {
        const std::string v = c["verdict"].get<std::string>();
        const std::string cls = v == "holds" ? "holds" : v == "differs" ? "differs" : "nm";
        h << "<tr><td>" << html(c["finding"].get<std::string>()) << "</td><td>" << html(c["section"].get<std::string>())
          << "</td><td>" << html(c["paper"].get<std::string>()) << "</td><td>" << html(c["this_run"].get<std::string>())
          << "</td><td>" << html(c["tolerance"].get<std::string>()) << "</td><td class=\"" << cls << "\">" << html(v)
          << (c["why_not"].get<std::string>().empty() || v != "not measured" ? ""
                                                                             : ": " + html(c["why_not"].get<std::string>()))
          << "</td></tr>\n";
    }
    h << "</table>\n";
    auto figure = [&](const Item& it) {
        h << "<figure id=\"" << html(it.id) << "\">";
        if (it.file.empty()) {
            h << "<p class=\"missing\"><b>" << html(it.label) << " (" << html(it.title) << ")</b> is not drawn: "
              << html(it.reason) << ".</p>";
        } else if (it.film) {
            h << "<video controls preload=\"metadata\" width=\"640\" height=\"360\" src=\"" << html(it.file)
              << "\"></video>";
        } else {
            h << "<img src=\"" << html(it.file) << "\" alt=\"" << html(it.label + ": " + it.title) << "\">";
        }
        if (!it.file.empty()) {
            h << "<figcaption><b>" << html(it.label) << ".</b> " << html(it.caption);
            if (!it.svg.empty()) h << " (<a href=\"" << html(it.svg) << "\">SVG</a>)";
            h << "</figcaption>";
        }
        h << "</figure>\n";
    };
    h << "<h2 id=\"loading\">The loading (the paper's Sec. 3)</h2>\n";
    for (const Item& it : items_)
        if (it.section == "loading") figure(it);
    // Table 1
    h << "<h2 id=\"table1\">Table 1: the two regimes</h2>\n<table><tr><th></th><th>paper, f/f0 &lt; 1.8</th><th>this run, "
         "before the M_s maximum</th><th>paper, f/f0 &gt; 1.8</th><th>this run, after it</th></tr>\n";
    const json b = table1_.contains("before_max") ? table1_["before_max"] : json::object();
    const json a = table1_.contains("after_max") ? table1_["after_max"] : json::object();
    auto change = [](const json& r) {
        const std::string d = str(r, "dominant_change");
        return d == "cs" ? std::string("C&#8594;S") : d == "so" ? std::string("S&#8594;O") : html(d);
    };
    h << "<tr><td>f/f0</td><td></td><td>" << g(num(b, "f_over_f0_from")) << " to " << g(num(b, "f_over_f0_to"))
      << "</td><td></td><td>" << g(num(a, "f_over_f0_from")) << " to " << g(num(a, "f_over_f0_to")) << "</td></tr>\n";
    h << "<tr><td>dominant status change</td><td>C&#8594;S</td><td>" << change(b) << "</td><td>S&#8594;O</td><td>"
      << change(a) << " (raw); net C&#8594;S &#8722; S&#8592;C = "
      << g(num(a.value("changes", json::object()), "cs") - num(a.value("changes", json::object()), "sc"), 6)
      << ", S&#8594;O = " << g(num(a.value("changes", json::object()), "so"), 6) << "</td></tr>\n";
    h << "<tr><td>M_s</td><td>&#8599;</td><td>" << arrow(str(b, "sliding")) << "</td><td>&#8600;</td><td>"
      << arrow(str(a, "sliding")) << "</td></tr>\n";
    h << "<tr><td>t-test (M_s)</td><td>&lt; 0</td><td>" << html(str(b, "ttest")) << ", mean " << g(num(b, "ttest_mean"), 3)
      << "</td><td>&gt; 0</td><td>" << html(str(a, "ttest")) << ", mean " << g(num(a, "ttest_mean"), 3) << "</td></tr>\n";
    h << "<tr><td>&lt;Fn&gt;_sliding</td><td>&#8599;</td><td>" << arrow(str(b, "fn_sliding_mean")) << "</td><td>=</td><td>"
      << arrow(str(a, "fn_sliding_mean")) << "</td></tr>\n";
    h << "<tr><td>V</td><td>&#8600;</td><td>" << arrow(str(b, "volume")) << "</td><td>&#8599;</td><td>"
      << arrow(str(a, "volume")) << "</td></tr>\n</table>\n";
    h << "<h2 id=\"precursor\">The first precursor (the paper's Sec. 4)</h2>\n";
    bool any = false;
    for (const Item& it : items_)
        if (it.section == "precursor") figure(it), any = true;
    if (!any) h << "<p class=\"missing\">The run has no precursor: none of the paper's Figs. 11-18 can be drawn.</p>\n";
    h << "<h2 id=\"films\">Films</h2>\n";
    any = false;
    for (const Item& it : items_)
        if (it.section == "films") figure(it), any = true;
    if (!any) h << "<p>Made with --no-films.</p>\n";
    h << "</body></html>\n";
    const std::string tmp = path("index.html.tmp");
    std::ofstream(tmp) << h.str();
    fs::rename(tmp, path("index.html"));
}

} // namespace

const std::vector<PaperClaim>& paperClaims() { return kClaims; }

int reportCommand(const ReportOptions& o) {
    try {
        if (o.out.empty()) throw ReportError("-o DIR is required: the folder the report goes into");
        Report r(o);
        return r.run();
    } catch (const OutputRefused& e) {
        std::fprintf(stderr, "grainscope report: %s\n", e.what());
        return kExitUsage;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "grainscope report: %s\n", e.what());
        return kExitUsage;
    }
}

} // namespace gs
