// `grainscope plot`: the paper's figures from a run file. Each figure is a function that picks
// its columns from /series (loading rows only on f/f0 axes) and writes a gnuplot script; the
// script carries the data inline ($DATA << EOD) and goes to gnuplot through a temporary file,
// so no path of the user's ever passes through a shell.
#include "plot.h"

#include "output_rule.h"

#include "commands.h"
#include "event_stats_command.h"
#include "export_csv.h"
#include "runfile/run_reader.h"

#include <fmt/format.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <stdexcept>

extern char** environ;

namespace gs {

namespace {

// An error for the user, with its exit code.
struct PlotError : std::runtime_error {
    PlotError(const std::string& what, int code = kExitUsage) : std::runtime_error(what), code(code) {}
    int code;
};

constexpr int kExitGnuplot = 1; // gnuplot itself failed (its messages are shown)

const std::vector<FigureInfo> kFigures = {
    {"stress-strain", "deviatoric stress vs deviatoric strain (loading)"},
    {"kinetic-energy", "kinetic energy E_kin vs f/f0, log scale"},
    {"volume-contacts", "relative change of volume (left) and of the contacts M (right) vs f/f0"},
    {"power", "power injected at the walls (left) and contacts M (right) vs f/f0"},
    {"sliding", "sliding contacts M_s vs f/f0"},
    {"normal-forces", "<Fn> over all contacts and over sliding contacts vs f/f0"},
    {"transitions", "contact status changes per series row (C->S, S->C, S->O, C->O, O->S, O->C) vs f/f0"},
    {"ttest", "t-test of the spatial distribution of sliding contacts vs f/f0"},
    {"precursor", "close-up of precursor --event K: M_s, E_kin, stiffness k, t-test vs t"},
    // The statistics of the precursor events (event_stats_command.h): of one or several run
    // files, their events pooled.
    {"event-sizes", "complementary CDFs of the event sizes ΔM_s/N and of the E_kin peaks, log-log, with the "
                    "power-law fits from x_min (several files: pooled)"},
    {"waiting-times", "complementary CDF of the waiting times between successive events of a run, log-log, with "
                      "the power-law fit (several files: pooled)"},
    {"event-rate", "events per unit f/f0 per run vs f/f0 (several files: pooled)"},
};

bool eventFigure(const std::string& name) {
    return name == "event-sizes" || name == "waiting-times" || name == "event-rate";
}

std::string figureList() {
    std::string s;
    for (const auto& f : kFigures) s += fmt::format("{}{}", s.empty() ? "" : ", ", f.name);
    return s;
}

// Why a column may be missing: the columns added after the first run files.
std::string missingColumnHint(const std::string& column) {
    const char* what = column == "ttest"       ? "the t-test"
                       : column == "power"     ? "the injected power"
                       : column == "stiffness" ? "the stiffness k = v.K.v/v.v"
                                               : nullptr;
    if (what)
        return fmt::format("it was recorded by a grainscope without {}; rerun its scene (stored in the file's "
                           "/scene) with this grainscope",
                           what);
    return "it is not a complete grainscope run file";
}

double minOfRows(const std::vector<double>& v, const std::vector<std::size_t>& rows) {
    double m = INFINITY;
    for (std::size_t k : rows) m = std::min(m, v[k]);
    return m;
}
double maxOfRows(const std::vector<double>& v, const std::vector<std::size_t>& rows) {
    double m = -INFINITY;
    for (std::size_t k : rows) m = std::max(m, v[k]);
    return m;
}

// The x range of a figure against the load (PlotOptions::xrange).
struct XRange {
    enum class Mode { ToFailure, All, Given } mode = Mode::ToFailure;
    double lo = 0, hi = 0; // Given
    std::string text;      // as given, for the messages
};

// The share of the loading's range of f/f0 shown beyond failure by default.
constexpr double kPastFailure = 0.05;

// What the figures read from the run file.
struct Run {
    std::string path;
    Table series;
    std::optional<Table> precursors;
    double failure_f = NAN; // /events/failure f_over_f0
    double failure_t = NAN;
    XRange range;             // the figures against the load
    std::string title;        // --title ("" none given)
    bool no_title = false;    // --no-title

    const std::vector<double>& col(const std::string& name) const {
        if (const auto* c = series.find(name)) return *c;
        throw PlotError(fmt::format("{} has no series column '{}': {}", path, name, missingColumnHint(name)));
    }
};

// Rows of the loading phase (phase == 2), the only ones with a meaningful f/f0, within the
// figure's x range: by default up to failure and kPastFailure of the loading's f/f0 range
// beyond it, so that the collapse after failure does not set the axes. `by_load`: a given range
// is one of f/f0 (false: the caller applies it to its own x, the strain).
std::vector<std::size_t> loadingRows(const Run& run, bool by_load = true) {
    const auto& phase = run.col("phase");
    std::vector<std::size_t> rows;
    for (std::size_t k = 0; k < phase.size(); ++k)
        if (phase[k] == 2) rows.push_back(k);
    if (rows.empty())
        throw PlotError(fmt::format("{} has no loading-phase rows (phase 2): the run stopped during its preparation "
                                    "or is not a biaxial test; there is nothing to plot against the load",
                                    run.path));
    if (run.range.mode == XRange::Mode::All) return rows;
    const auto& f = run.col("f_over_f0");
    double lo = -INFINITY, hi = INFINITY;
    if (run.range.mode == XRange::Mode::ToFailure) {
        if (!std::isfinite(run.failure_f)) return rows;
        hi = run.failure_f + kPastFailure * (run.failure_f - f[rows.front()]);
    } else if (by_load) {
        lo = run.range.lo, hi = run.range.hi;
    } else {
        return rows;
    }
    std::vector<std::size_t> kept;
    for (std::size_t k : rows)
        if (f[k] >= lo && f[k] <= hi) kept.push_back(k);
    if (kept.empty())
        throw PlotError(fmt::format("{}: --xrange {} holds no loading row: the loading spans f/f0 = {:.6g} to {:.6g}",
                                    run.path, run.range.text, minOfRows(f, rows), maxOfRows(f, rows)));
    return kept;
}

std::vector<double> pick(const std::vector<double>& v, const std::vector<std::size_t>& rows) {
    std::vector<double> out;
    out.reserve(rows.size());
    for (std::size_t k : rows) out.push_back(v[k]);
    return out;
}

// The values of a column at `rows`, refusing a column the run did not measure (NaN throughout).
std::vector<double> measured(const Run& run, const std::string& name, const std::vector<std::size_t>& rows,
                             const char* where = "its loading rows") {
    std::vector<double> v = pick(run.col(name), rows);
    if (std::all_of(v.begin(), v.end(), [](double x) { return std::isnan(x); }))
        throw PlotError(fmt::format("{}: series column '{}' holds no values in {} (NaN in every one): the run did not "
                                    "measure it; rerun its scene (stored in the file's /scene) with it recorded",
                                    run.path, name, where));
    return v;
}

// Rows of the regular sampling grid: not the extra rows recorded densely around an event.
bool regularRow(const Run& run, std::size_t k) {
    const auto* dense = run.series.find("dense");
    return !dense || (*dense)[k] != 1;
}

// The series' sampling interval: the median time between regular rows (0 when unknown).
double sampleInterval(const Run& run, const std::vector<std::size_t>& rows) {
    const auto& t = run.col("t");
    std::vector<double> dt;
    std::size_t prev = rows.size();
    for (std::size_t i = 0; i < rows.size(); ++i) {
        if (!regularRow(run, rows[i])) continue;
        if (prev < rows.size()) dt.push_back(t[rows[i]] - t[rows[prev]]);
        prev = i;
    }
    if (dt.empty()) return 0;
    std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
    return dt[dt.size() / 2];
}

std::string num(double v) { return std::isnan(v) ? "NaN" : fmt::format("{:.17g}", v); }

// A gnuplot single-quoted string: nothing is special inside but the quote, written twice.
std::string gpQuote(const std::string& s) {
    std::string out = "'";
    for (char c : s) {
        if (c == '\'') out += "''";
        else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) out += '?';
        else out += c;
    }
    return out + "'";
}

// The columns a figure plots, and the gnuplot commands that plot them from $DATA.
struct Figure {
    std::vector<std::string> names;
    std::vector<std::vector<double>> cols;
    std::string commands;
    std::string title;       // the figure's own title (figures against the load: what it shows)
    bool marks = false;      // precursor and failure arrows in the margin above the graph
    void add(std::string name, std::vector<double> v) {
        names.push_back(std::move(name));
        cols.push_back(std::move(v));
    }
    std::size_t rows() const { return cols.empty() ? 0 : cols.front().size(); }
};

const char* kColors[] = {"#1f4e9c", "#c0392b", "#2e8b57", "#8e44ad", "#d68910", "#5d6d7e"};

// Precursor arrows (slim) and the failure arrow (heavy), as in the paper, at positions x on
// the x axis (only those inside [lo, hi]): in the margin above the graph, pointing down onto
// it, each with a faint line through the graph; so they hide neither data nor key.
std::string eventMarks(const std::vector<double>& precursors, double failure, double lo, double hi) {
    std::string s;
    const auto inside = [&](double x) { return std::isfinite(x) && x >= lo && x <= hi; };
    for (double x : precursors) {
        if (!inside(x)) continue;
        s += fmt::format("set arrow from {0}, graph 0 to {0}, graph 1 nohead dt 3 lw 0.8 lc rgb '#9aa9c8' back\n",
                         num(x));
        s += fmt::format("set arrow from {0}, graph 1.07 to {0}, graph 1 head filled size graph 0.012,25 lw 1 "
                         "lc rgb '#3050a0' front\n",
                         num(x));
    }
    if (inside(failure)) {
        s += fmt::format("set arrow from {0}, graph 0 to {0}, graph 1 nohead dt 2 lw 1 lc rgb '#e0a0a0' back\n",
                         num(failure));
        s += fmt::format("set arrow from {0}, graph 1.1 to {0}, graph 1 head filled size graph 0.02,25 lw 4 "
                         "lc rgb '#b03030' front\n",
                         num(failure));
        // Left of its arrow: failure sits near the right end of the default range.
        s += fmt::format("set label 'failure' at {}, graph 1.1 right offset -0.8,0 textcolor rgb '#b03030' front\n",
                         num(failure));
    }
    return s;
}

// The legend's entries of the marks that eventMarks draws inside [lo, hi] (appended to a plot
// command): every mark of a figure is in its legend.
std::string markKeys(const std::vector<double>& precursors, double failure, double lo, double hi) {
    const auto inside = [&](double x) { return std::isfinite(x) && x >= lo && x <= hi; };
    std::string s;
    if (std::any_of(precursors.begin(), precursors.end(), inside))
        s += ", \\\n     keyentry with vectors head filled lw 1 lc rgb '#3050a0' title 'precursor (start)'";
    if (inside(failure)) s += ", \\\n     keyentry with vectors head filled lw 4 lc rgb '#b03030' title 'failure'";
    return s;
}

double minOf(const std::vector<double>& v) {
    double m = INFINITY;
    for (double x : v)
        if (x < m) m = x;
    return m;
}
double maxOf(const std::vector<double>& v) {
    double m = -INFINITY;
    for (double x : v)
        if (x > m) m = x;
    return m;
}

std::vector<double> precursorColumn(const Run& run, const std::string& name) {
    if (!run.precursors) return {};
    if (const auto* c = run.precursors->find(name)) return *c;
    return {};
}

// A figure against f/f0: its marks, labels and lines of `ys` (column k+2 of $DATA).
struct Line {
    std::string column, title;
    bool y2 = false;
    bool thin = false; // dashed and thin: the secondary lines of a figure
};

Figure againstLoad(const Run& run, const std::vector<std::size_t>& rows, const std::vector<Line>& lines,
                   const std::vector<std::vector<double>>& values, const std::string& ylabel,
                   const std::string& y2label = "") {
    Figure fig;
    const auto f = pick(run.col("f_over_f0"), rows);
    fig.add("f_over_f0", f);
    for (std::size_t k = 0; k < lines.size(); ++k) fig.add(lines[k].column, values[k]);
    std::string& s = fig.commands;
    s += "set xlabel 'f/f_0'\n";
    s += fmt::format("set ylabel {}\n", gpQuote(ylabel));
    if (!y2label.empty()) s += fmt::format("set y2label {}\nset ytics nomirror\nset y2tics\n", gpQuote(y2label));
    const auto pre = precursorColumn(run, "f_over_f0");
    s += eventMarks(pre, run.failure_f, minOf(f), maxOf(f));
    fig.marks = true;
    // The legend under the graph: it covers no curve.
    s += "set key outside below center horizontal maxcols 2 box lc rgb '#cccccc'\n";
    s += "plot ";
    for (std::size_t k = 0; k < lines.size(); ++k)
        s += fmt::format("{}$DATA using 1:{} with lines {} lc rgb '{}' axes x1{} title {}", k ? ", \\\n     " : "",
                         k + 2, lines[k].thin ? "lw 1.5 dt (6,3)" : "lw 1.5", kColors[k % 6], lines[k].y2 ? "y2" : "y1",
                         gpQuote(lines[k].title));
    s += markKeys(pre, run.failure_f, minOf(f), maxOf(f));
    s += "\n";
    return fig;
}

Figure simpleAgainstLoad(const Run& run, const std::vector<Line>& lines, const std::string& ylabel,
                         const std::string& y2label = "") {
    const auto rows = loadingRows(run);
    std::vector<std::vector<double>> values;
    for (const Line& l : lines) values.push_back(measured(run, l.column, rows));
    return againstLoad(run, rows, lines, values, ylabel, y2label);
}

// The loading row whose f/f0 is nearest to f (f/f0 grows during loading).
std::size_t rowAtLoad(const std::vector<double>& f, double target) {
    std::size_t best = 0;
    for (std::size_t k = 1; k < f.size(); ++k)
        if (std::fabs(f[k] - target) < std::fabs(f[best] - target)) best = k;
    return best;
}

Figure stressStrain(const Run& run) {
    std::vector<std::size_t> rows = loadingRows(run, /*by_load=*/false);
    if (run.range.mode == XRange::Mode::Given) { // a range of the strain
        const auto& e = run.col("strain");
        std::vector<std::size_t> kept;
        for (std::size_t k : rows)
            if (e[k] >= run.range.lo && e[k] <= run.range.hi) kept.push_back(k);
        if (kept.empty())
            throw PlotError(fmt::format("{}: --xrange {} holds no loading row: for stress-strain it is a range of the "
                                        "strain, which spans {:.6g} to {:.6g}",
                                        run.path, run.range.text, minOfRows(e, rows), maxOfRows(e, rows)));
        rows = std::move(kept);
    }
    Figure fig;
    const auto strain = measured(run, "strain", rows), stress = measured(run, "stress", rows);
    const auto f = pick(run.col("f_over_f0"), rows);
    fig.add("strain", strain);
    fig.add("stress", stress);
    // The events sit on the curve at the strain of the row nearest to their load.
    std::vector<double> at;
    for (double fp : precursorColumn(run, "f_over_f0")) at.push_back(strain[rowAtLoad(f, fp)]);
    const double fail = std::isfinite(run.failure_f) ? strain[rowAtLoad(f, run.failure_f)] : NAN;
    std::string& s = fig.commands;
    s += "set xlabel 'deviatoric strain ε'\nset ylabel 'deviatoric stress σ'\n";
    // The strain spans decades before failure (the precursors sit at its first percent): a log
    // axis, on which the rows of zero strain at the start are left out.
    {
        double lo = INFINITY, hi = 0;
        for (double e : strain)
            if (e > 0) lo = std::min(lo, e), hi = std::max(hi, e);
        // Three decades below the largest strain: the elastic rise and every event on it.
        if (hi > 0 && hi / lo >= 100)
            s += fmt::format("set logscale x\nset format x '10^{{%L}}'\nset xrange [{}:*]\nset bmargin 7.5\n",
                             num(std::max(lo, hi * 1e-3)));
    }
    s += "set key outside below center horizontal maxcols 2 box lc rgb '#cccccc'\n";
    s += eventMarks(at, fail, minOf(strain), maxOf(strain));
    fig.marks = true;
    s += fmt::format("plot $DATA using 1:2 with lines lw 1.5 lc rgb '{}' title 'σ(ε)'", kColors[0]);
    s += markKeys(at, fail, minOf(strain), maxOf(strain)) + "\n";
    return fig;
}

Figure kineticEnergy(const Run& run) {
    Figure fig = simpleAgainstLoad(run, {{"ekin", "E_{kin}"}}, "E_{kin}");
    fig.commands = "set logscale y\nset format y '10^{%L}'\n" + fig.commands;
    return fig;
}

Figure volumeContacts(const Run& run) {
    const auto rows = loadingRows(run);
    const auto v = measured(run, "volume", rows), m = measured(run, "contacts", rows);
    std::vector<double> dv, dm;
    for (std::size_t k = 0; k < rows.size(); ++k) {
        dv.push_back(v[0] != 0 ? (v[k] - v[0]) / v[0] : NAN);
        dm.push_back(m[0] != 0 ? (m[k] - m[0]) / m[0] : NAN);
    }
    return againstLoad(run, rows, {{"dV_over_V0", "ΔV/V_0 (left)"}, {"dM_over_M0", "ΔM/M_0 (right)", true}}, {dv, dm},
                       "ΔV/V_0", "ΔM/M_0");
}

Figure power(const Run& run) {
    return simpleAgainstLoad(run, {{"power", "power injected (left)"}, {"contacts", "M (right)", true}},
                             "power injected at the walls", "contacts M");
}

Figure sliding(const Run& run) { return simpleAgainstLoad(run, {{"sliding", "M_s"}}, "sliding contacts M_s"); }

Figure normalForces(const Run& run) {
    return simpleAgainstLoad(run, {{"fn_mean", "<F_n>"}, {"fn_sliding_mean", "<F_n>_{sliding}"}}, "mean normal force");
}

Figure transitions(const Run& run) {
    // Counts per row of the regular grid, as the paper's figure: its peaks are the precursors
    // (a cumulative count would hide them). Rows are evenly spaced in time, and so in load
    // once the ramp is over. The extra rows recorded densely around an event each count since
    // the row before: they are summed into the next regular row, so the figure does not
    // depend on the dense recording.
    const auto loading = loadingRows(run);
    const std::vector<Line> lines = {{"cs", "C→S"}, {"sc", "S→C"}, {"so", "S→O"},
                                     // The three involving sliding contacts (the paper's) bold.
                                     {"co", "C→O", false, true}, {"os", "O→S", false, true}, {"oc", "O→C", false, true}};
    std::vector<const std::vector<double>*> counts;
    for (const Line& l : lines) {
        measured(run, l.column, loading);
        counts.push_back(&run.col(l.column));
    }
    std::vector<std::size_t> rows;
    std::vector<std::vector<double>> values(lines.size());
    std::vector<double> sum(lines.size(), 0.0);
    for (std::size_t i = 0; i < loading.size(); ++i) {
        const std::size_t k = loading[i];
        for (std::size_t c = 0; c < lines.size(); ++c)
            if (!std::isnan((*counts[c])[k])) sum[c] += (*counts[c])[k];
        if (!regularRow(run, k) && i + 1 < loading.size()) continue;
        rows.push_back(k);
        for (std::size_t c = 0; c < lines.size(); ++c) values[c].push_back(sum[c]);
        std::fill(sum.begin(), sum.end(), 0.0);
    }
    const double dt = sampleInterval(run, loading);
    const std::string ylabel =
        dt > 0 ? fmt::format("status changes per row (Δt = {:.3g})", dt) : std::string("status changes per row");
    return againstLoad(run, rows, lines, values, ylabel);
}

Figure ttest(const Run& run) {
    Figure fig = simpleAgainstLoad(run, {{"ttest", "t"}}, "t-test value t  (t < 0 even, t > 0 clustered)");
    fig.commands.pop_back(); // the newline after the plot command
    fig.commands += ", \\\n     0 with lines dt 3 lc rgb 'black' notitle\n";
    return fig;
}

// The label and tics of a log y axis over the positive values v: gnuplot's powers of ten over
// two decades or more; below that it would label none, so evenly spaced round values, written
// as multiples of a power of ten that the label names ("E_kin [10^-6]" over 1.0, 2.0, 3.0):
// short tick labels leave the label room in a narrow left margin (a 640 px figure).
std::string logAxis(const std::string& label, const std::vector<double>& v) {
    double lo = INFINITY, hi = 0;
    for (double x : v)
        if (x > 0 && std::isfinite(x)) lo = std::min(lo, x), hi = std::max(hi, x);
    if (!(hi > 0) || hi / lo >= 100) return fmt::format("set ylabel {}\nset format y '10^{{%L}}'\n", gpQuote(label));
    const double raw = (hi - lo) / 4, mag = std::pow(10.0, std::floor(std::log10(raw)));
    const double step = mag * (raw / mag < 1.5 ? 1 : raw / mag < 3.5 ? 2 : raw / mag < 7.5 ? 5 : 10);
    const int decade = static_cast<int>(std::floor(std::log10(hi)));
    const double unit = std::pow(10.0, decade);
    const int decimals = std::max(0, -static_cast<int>(std::floor(std::log10(step / unit) + 1e-9)));
    std::string tics;
    for (double k = std::ceil(lo / step); k * step <= hi * (1 + 1e-9); ++k)
        if (k > 0) tics += fmt::format("{}\"{:.{}f}\" {}", tics.empty() ? "" : ", ", k * step / unit, decimals, num(k * step));
    if (tics.empty()) tics = fmt::format("\"{:.2f}\" {}", lo / unit, num(lo));
    const std::string scaled = decade == 0 ? label : fmt::format("{} [10^{{{}}}]", label, decade);
    return fmt::format("set ylabel {}\nset ytics ({})\n", gpQuote(scaled), tics);
}

Figure precursor(const Run& run, int event) {
    if (!run.precursors)
        throw PlotError(fmt::format("{} has no precursor events (/events/precursors is missing): it was recorded by a "
                                    "grainscope without precursor detection, or the run had none",
                                    run.path));
    const std::size_t n = run.precursors->rows();
    if (n == 0) throw PlotError(fmt::format("{} has no precursor events (/events/precursors is empty)", run.path));
    if (event < 0 || static_cast<std::size_t>(event) >= n)
        throw PlotError(fmt::format("{}: --event {} is out of range: the file has {} precursor event{} (--event 0 to {})",
                                    run.path, event, n, n == 1 ? "" : "s", n - 1));
    const auto need = [&](const char* name) {
        const auto* c = run.precursors->find(name);
        if (!c) throw PlotError(fmt::format("{}: /events/precursors has no column '{}'", run.path, name));
        return (*c)[static_cast<std::size_t>(event)];
    };
    const auto optional = [&](const char* name) {
        const auto* c = run.precursors->find(name);
        return c ? (*c)[static_cast<std::size_t>(event)] : NAN;
    };
    const double t_start = need("t_start"), t_min = optional("t_min");
    // An event still going on (complete = 0) has no end yet: up to its minimum, or its start.
    const bool complete = optional("complete") != 0;
    double t_end = need("t_end");
    if (!std::isfinite(t_end)) t_end = std::isfinite(t_min) ? t_min : t_start;
    const auto& t = run.col("t");
    for (const char* c : {"sliding", "ekin", "stiffness", "ttest"}) run.col(c); // named before the window
    // The window: the event and as much again on either side (at least 10 regular rows).
    std::vector<std::size_t> all(t.size());
    for (std::size_t r = 0; r < all.size(); ++r) all[r] = r;
    const double dt = sampleInterval(run, all);
    const double pad = std::max(t_end - t_start, 10 * dt);
    const double lo = t_start - pad, hi = t_end + pad;
    std::vector<std::size_t> rows;
    for (std::size_t r = 0; r < t.size(); ++r)
        if (t[r] >= lo && t[r] <= hi) rows.push_back(r);
    if (rows.size() < 2)
        throw PlotError(fmt::format("{}: precursor {} (t = {:.6g} to {:.6g}) has fewer than two series rows around it",
                                    run.path, event, t_start, t_end));
    Figure fig;
    fig.add("t", pick(t, rows));
    const char* where = "the rows around the event";
    fig.add("sliding", measured(run, "sliding", rows, where));
    fig.add("ekin", measured(run, "ekin", rows, where));
    fig.add("stiffness", measured(run, "stiffness", rows, where));
    fig.add("ttest", measured(run, "ttest", rows, where));
    std::string title = fmt::format("precursor {} of {}", event, n);
    if (const auto* f = run.precursors->find("f_over_f0"))
        title += fmt::format(" at f/f0 = {:.5g}", (*f)[static_cast<std::size_t>(event)]);
    if (const auto* d = run.precursors->find("drop_fraction"))
        title += fmt::format(", M_s drop {:.3g}%", 100 * (*d)[static_cast<std::size_t>(event)]);
    if (!complete) title += " (still going on)";
    if (!run.title.empty()) title = run.title;
    std::string& s = fig.commands;
    s += "unset label 1\n"; // the page title says it
    s += fmt::format("set multiplot layout 4,1 margins 0.17,0.96,0.12,0.92 spacing 0,0.012{}\n",
                     run.no_title ? std::string() : " title " + gpQuote(title) + " noenhanced");
    s += fmt::format("set xrange [{}:{}]\nunset key\nset format x ''\n", num(fig.cols[0].front()), num(fig.cols[0].back()));
    // Each panel's range hugs its data with a margin, so that no tick label sits on the edge it
    // shares with the next panel.
    s += "set autoscale yfix\nset offsets 0, 0, graph 0.1, graph 0.1\n";
    for (double x : {t_start, t_end})
        s += fmt::format("set arrow from {0}, graph 0 to {0}, graph 1 nohead dt 2 lc rgb '#808080' back\n", num(x));
    if (std::isfinite(t_min))
        s += fmt::format("set arrow from {0}, graph 0 to {0}, graph 1 nohead dt 3 lc rgb '#3050a0' back\n", num(t_min));
    s += fmt::format("set ylabel 'M_s'\nplot $DATA using 1:2 with linespoints pt 7 ps 0.4 lw 1.5 lc rgb '{}'\n",
                     kColors[0]);
    s += "set logscale y\n" + logAxis("E_{kin}", fig.cols[2]);
    s += fmt::format("plot $DATA using 1:3 with linespoints pt 7 ps 0.4 lw 1.5 lc rgb '{}'\n"
                     "unset logscale y\nset ytics autofreq\nset format y '%g'\n",
                     kColors[1]);
    s += fmt::format("set ylabel 'stiffness k'\nplot $DATA using 1:4 with linespoints pt 7 ps 0.4 lw 1.5 lc rgb '{}', "
                     "0 with lines dt 3 lc rgb 'black'\n",
                     kColors[2]);
    s += fmt::format("set ylabel 't-test'\nset xlabel 't'\nset format x '%g'\n"
                     "plot $DATA using 1:5 with linespoints pt 7 ps 0.4 lw 1.5 lc rgb '{}', "
                     "0 with lines dt 3 lc rgb 'black'\n",
                     kColors[3]);
    s += "unset multiplot\n";
    return fig;
}

// ---- The statistics of events: of the pooled events of one or several files ----

// Which files, for the messages: "A.h5" or "A.h5 and 2 more".
std::string filesText(const std::vector<std::string>& files, bool names_only = false) {
    namespace fs = std::filesystem;
    const std::string first = names_only ? fs::path(files.front()).filename().string() : files.front();
    return files.size() == 1 ? first : fmt::format("{} and {} more", first, files.size() - 1);
}

// Columns of unequal lengths side by side in $DATA: the shorter ones padded with NaN (gnuplot
// skips those points).
void padColumns(Figure& fig) {
    std::size_t rows = 0;
    for (const auto& c : fig.cols) rows = std::max(rows, c.size());
    for (auto& c : fig.cols) c.resize(rows, NAN);
}

// The values > 0 (what a log axis shows), their CCDF, and the fitted law's P(X >= x) at each
// x >= x_min: (n_tail / n) (x / x_min)^(1 - alpha), NaN below x_min or without a fit.
struct LogCcdf {
    Ccdf ccdf;
    std::vector<double> fit;
};
LogCcdf logCcdf(const std::vector<double>& v, const PowerLawFit& f) {
    std::vector<double> pos;
    for (double x : v)
        if (std::isfinite(x) && x > 0) pos.push_back(x);
    LogCcdf c{complementaryCdf(pos), {}};
    for (double x : c.ccdf.x)
        c.fit.push_back(f.fitted && x >= f.x_min ? static_cast<double>(f.n_tail) / static_cast<double>(f.n) *
                                                       std::pow(x / f.x_min, 1 - f.alpha)
                                                 : NAN);
    return c;
}

// Tics of the log x axis of a CCDF over the values v: powers of ten over two decades or more;
// below that 1, 2 and 5 times the powers of ten inside the range (gnuplot would label one or none).
std::string logXTics(const std::vector<double>& v) {
    double lo = INFINITY, hi = 0;
    for (double x : v)
        if (x > 0 && std::isfinite(x)) lo = std::min(lo, x), hi = std::max(hi, x);
    if (!(hi > 0) || hi / lo >= 100) return "set format x '10^{%L}'\nset xtics autofreq\n";
    std::string tics;
    for (double e = std::floor(std::log10(lo / 1.6)); e <= std::ceil(std::log10(hi * 1.6)); ++e)
        for (double m : {1.0, 2.0, 5.0}) {
            const double x = m * std::pow(10.0, e);
            if (x >= lo / 1.6 && x <= hi * 1.6) tics += fmt::format("{}{:g}", tics.empty() ? "" : ", ", x);
        }
    return "set format x '%g'\nset xtics (" + (tics.empty() ? num(lo) : tics) + ")\n";
}

// Text cut at spaces into lines of at most `width` characters (a long word stays whole).
std::vector<std::string> wrapWords(const std::string& text, std::size_t width) {
    std::vector<std::string> lines;
    std::stringstream words(text);
    std::string line;
    for (std::string w; words >> w;) {
        if (!line.empty() && line.size() + 1 + w.size() > width) lines.push_back(line), line.clear();
        line += (line.empty() ? "" : " ") + w;
    }
    if (!line.empty()) lines.push_back(line);
    return lines;
}

// One log-log panel of a CCDF (columns xcol, xcol+1 = P, xcol+2 = the fit) and its fit. The
// key sits bottom left, where a CCDF (falling from P = 1) leaves room: the points, the
// exponent, x_min, KS and the tail, or why there is no fit (noenhanced: it may hold underscores).
std::string ccdfPanel(const LogCcdf& c, const PowerLawFit& f, std::size_t xcol, const std::string& xlabel,
                      const char* color, const std::string& what) {
    std::string s = "set logscale xy\nset format y '10^{%L}'\n" + logXTics(c.ccdf.x);
    s += fmt::format("set xlabel {}\nset ylabel 'P(X ≥ x)'\n", gpQuote(xlabel));
    s += "set key bottom left Left reverse box lc rgb '#cccccc' samplen 2\n";
    if (c.ccdf.x.empty()) {
        s += "set xrange [1:10]\nset yrange [0.1:1]\nunset key\n";
        s += fmt::format("set label 2 {} at graph 0.5, graph 0.5 center noenhanced\nplot NaN notitle\nunset label 2\n",
                         gpQuote("no " + what + " > 0 to draw"));
        return s;
    }
    // The ranges hug the data with a margin (a single point has no range of its own), and a
    // decade below the smallest P for the key.
    const double lo = c.ccdf.x.front(), hi = c.ccdf.x.back();
    s += fmt::format("set xrange [{}:{}]\nset yrange [{}:1.6]\n", num(lo / 1.6), num(hi * 1.6),
                     num(c.ccdf.p.back() / 12));
    const auto entry = [](const std::string& text, bool enhanced) {
        return fmt::format(", \\\n     keyentry with lines lc rgb '#ffffff' title {}{}", gpQuote(text),
                           enhanced ? "" : " noenhanced");
    };
    s += fmt::format("plot $DATA using {}:{} with points pt 7 ps 0.6 lc rgb '{}' title {}", xcol, xcol + 1, color,
                     gpQuote(fmt::format("CCDF, n = {}", f.n)));
    if (f.fitted) {
        s += fmt::format(", \\\n     $DATA using {}:{} with lines lw 1.5 lc rgb 'black' title {}", xcol, xcol + 2,
                         gpQuote(fmt::format("fit: α = {:.2f} ± {:.2f}", f.alpha, f.alpha_err)));
        s += entry(fmt::format("x_{{min}} = {:.3g}", f.x_min), true);
        s += entry(fmt::format("KS = {:.2f}, n_{{tail}} = {}", f.ks, f.n_tail), true);
    } else {
        for (const std::string& line : wrapWords("no fit: " + f.why, 26)) s += entry(line, false);
    }
    return s + "\n";
}

Figure eventSizes(const EventSamples& s, const std::vector<std::string>& files) {
    const PowerLawFit fit_size = fitPowerLaw(s.sizes), fit_ekin = fitPowerLaw(s.ekin_peaks);
    const LogCcdf cs = logCcdf(s.sizes, fit_size), ce = logCcdf(s.ekin_peaks, fit_ekin);
    if (cs.ccdf.x.empty() && ce.ccdf.x.empty())
        throw PlotError(fmt::format("{}: no complete precursor event to draw ({} event{} in /events/precursors, {} "
                                    "left open): nothing to plot for event-sizes",
                                    filesText(files), s.events, s.events == 1 ? "" : "s", s.open));
    Figure fig;
    fig.add("drop_per_disk", cs.ccdf.x);
    fig.add("ccdf_drop_per_disk", cs.ccdf.p);
    fig.add("fit_drop_per_disk", cs.fit);
    fig.add("ekin_peak", ce.ccdf.x);
    fig.add("ccdf_ekin_peak", ce.ccdf.p);
    fig.add("fit_ekin_peak", ce.fit);
    padColumns(fig);
    std::string& g = fig.commands;
    g += "unset label 1\n"; // the page title says it
    g += fmt::format("set multiplot layout 1,2 margins 0.1,0.98,0.12,0.9 spacing 0.13,0 title {} noenhanced\n",
                     gpQuote(fmt::format("{}: sizes of {} complete event{} of {} run{}", filesText(files, true),
                                         s.sizes.size(), s.sizes.size() == 1 ? "" : "s", s.runs.size(),
                                         s.runs.size() == 1 ? "" : "s")));
    g += ccdfPanel(cs, fit_size, 1, "ΔM_s / N", kColors[0], "ΔM_s/N");
    g += ccdfPanel(ce, fit_ekin, 4, "E_{kin} peak", kColors[1], "E_kin peak");
    g += "unset multiplot\n";
    return fig;
}

Figure waitingTimesFigure(const EventSamples& s, const std::vector<std::string>& files) {
    const PowerLawFit f = fitPowerLaw(s.waits);
    const LogCcdf c = logCcdf(s.waits, f);
    if (c.ccdf.x.empty())
        throw PlotError(fmt::format("{}: no waiting time to draw: it needs two events in one run file ({} event{} in "
                                    "{} file{})",
                                    filesText(files), s.events, s.events == 1 ? "" : "s", s.runs.size(),
                                    s.runs.size() == 1 ? "" : "s"));
    Figure fig;
    fig.add("waiting_time", c.ccdf.x);
    fig.add("ccdf", c.ccdf.p);
    fig.add("fit", c.fit);
    const SampleSummary sum = summarize(s.waits);
    fig.commands += fmt::format("set title {} noenhanced\n",
                                gpQuote(fmt::format("{} waiting times of {} run{}: mean {:.3g}, median {:.3g}", sum.n,
                                                    s.runs.size(), s.runs.size() == 1 ? "" : "s", sum.mean, sum.median)));
    fig.commands += ccdfPanel(c, f, 1, "waiting time Δt between successive events", kColors[2], "waiting time");
    return fig;
}

Figure eventRateFigure(const EventSamples& s, const std::vector<std::string>& files) {
    const std::vector<RateBin> bins = eventRate(s.loads, s.spans, rateBins(s.events));
    if (bins.empty())
        throw PlotError(fmt::format("{}: no loading rows with f/f0: the rate of events against the load cannot be "
                                    "drawn",
                                    filesText(files)));
    Figure fig;
    std::vector<double> at, rate, events, exposure;
    double top = 0;
    for (const RateBin& b : bins) {
        at.push_back((b.from + b.to) / 2);
        rate.push_back(b.rate);
        events.push_back(static_cast<double>(b.events));
        exposure.push_back(b.exposure);
        if (std::isfinite(b.rate)) top = std::max(top, b.rate);
    }
    fig.add("f_over_f0", at);
    fig.add("rate", rate);
    fig.add("events", events);
    fig.add("exposure", exposure);
    std::string& g = fig.commands;
    g += fmt::format("set title {} noenhanced\n",
                     gpQuote(fmt::format("{} event{} of {} run{}, {} bins", s.events, s.events == 1 ? "" : "s",
                                         s.runs.size(), s.runs.size() == 1 ? "" : "s", bins.size())));
    g += "set xlabel 'f/f_0'\nset ylabel 'events per unit f/f_0 per run'\nunset key\n";
    g += fmt::format("set xrange [{}:{}]\nset yrange [0:{}]\n", num(bins.front().from), num(bins.back().to),
                     num(top > 0 ? 1.15 * top : 1));
    g += fmt::format("set boxwidth {} absolute\nset style fill solid 0.35 border lc rgb '{}'\n",
                     num(bins.front().to - bins.front().from), kColors[0]);
    g += fmt::format("plot $DATA using 1:2 with boxes lc rgb '{}' notitle\n", kColors[0]);
    return fig;
}

Figure buildEventFigure(const std::string& name, const std::vector<std::string>& files) {
    EventSamples s;
    try {
        s = poolEvents(readRunEvents(files));
    } catch (const EventFileError& e) {
        throw PlotError(e.what());
    }
    if (name == "event-sizes") return eventSizes(s, files);
    if (name == "waiting-times") return waitingTimesFigure(s, files);
    return eventRateFigure(s, files);
}

Figure buildFigure(const Run& run, const std::string& name, int event) {
    if (name == "precursor") return precursor(run, event);
    Figure fig = name == "stress-strain"     ? stressStrain(run)
                 : name == "kinetic-energy"  ? kineticEnergy(run)
                 : name == "volume-contacts" ? volumeContacts(run)
                 : name == "power"           ? power(run)
                 : name == "sliding"         ? sliding(run)
                 : name == "normal-forces"   ? normalForces(run)
                 : name == "transitions"     ? transitions(run)
                                             : ttest(run);
    for (const auto& f : kFigures)
        if (name == f.name) fig.title = f.what;
    return fig;
}

XRange parseXRange(const std::string& text) {
    XRange r;
    r.text = text;
    if (text.empty()) return r;
    if (text == "all") {
        r.mode = XRange::Mode::All;
        return r;
    }
    const auto colon = text.find(':');
    char* end = nullptr;
    bool ok = colon != std::string::npos;
    if (ok) {
        const std::string a = text.substr(0, colon), b = text.substr(colon + 1);
        r.lo = std::strtod(a.c_str(), &end);
        ok = !a.empty() && *end == '\0';
        r.hi = std::strtod(b.c_str(), &end);
        ok = ok && !b.empty() && *end == '\0' && std::isfinite(r.lo) && std::isfinite(r.hi) && r.lo < r.hi;
    }
    if (!ok)
        throw PlotError(fmt::format("--xrange {}: expected LO:HI with LO < HI (f/f0; the strain for stress-strain), "
                                    "e.g. --xrange 1.5:2.3, or `all` for the whole loading (the default: up to failure "
                                    "and {:g} % of the loading's range beyond)",
                                    text, 100 * kPastFailure));
    r.mode = XRange::Mode::Given;
    return r;
}

std::string lower(std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

// The terminal line for the output's extension.
std::string terminalFor(const PlotOptions& o) {
    const std::string ext = lower(std::filesystem::path(o.output).extension().string());
    const int font = std::clamp(std::min(o.width, o.height) / 48, 7, 28);
    if (ext == ".png") return fmt::format("set terminal pngcairo size {},{} enhanced font 'Sans,{}'", o.width, o.height, font);
    if (ext == ".svg")
        return fmt::format("set terminal svg size {},{} enhanced font 'Sans,{}' background rgb 'white'", o.width,
                           o.height, font);
    if (ext == ".pdf")
        return fmt::format("set terminal pdfcairo size {}in,{}in enhanced font 'Sans,{}'", num(o.width / 100.0),
                           num(o.height / 100.0), font);
    throw PlotError(fmt::format("cannot plot to {}: the output must end in .png, .svg or .pdf", o.output));
}

std::string findOnPath(const std::string& program) {
    const char* path = std::getenv("PATH");
    if (!path) return {};
    std::stringstream dirs(path);
    std::string dir;
    while (std::getline(dirs, dir, ':')) {
        const std::string cand = (dir.empty() ? std::string(".") : dir) + "/" + program;
        struct stat st{};
        if (::stat(cand.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(cand.c_str(), X_OK) == 0) return cand;
    }
    return {};
}

// A temporary file, removed when this goes out of scope.
struct TempFile {
    std::string path;
    int fd = -1;
    explicit TempFile(const char* suffix) {
        std::error_code ec;
        std::string dir = std::filesystem::temp_directory_path(ec).string();
        if (ec || dir.empty()) dir = "/tmp";
        std::string templ = dir + "/grainscope-plot-XXXXXX" + suffix;
        std::vector<char> buf(templ.begin(), templ.end());
        buf.push_back('\0');
        fd = ::mkstemps(buf.data(), static_cast<int>(std::strlen(suffix)));
        if (fd < 0)
            throw PlotError(fmt::format("cannot create a temporary file in {} ({})", dir, std::strerror(errno)),
                            kExitGnuplot);
        path = buf.data();
    }
    TempFile(const TempFile&) = delete;
    TempFile& operator=(const TempFile&) = delete;
    ~TempFile() {
        if (fd >= 0) ::close(fd);
        ::unlink(path.c_str());
    }
};

std::string readAll(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// Runs `gnuplot script` and returns its exit status; its stderr in `messages`.
int runGnuplot(const std::string& gnuplot, const std::string& script, std::string& messages) {
    TempFile file(".gp"), err(".err");
    for (std::size_t done = 0; done < script.size();) {
        const ssize_t w = ::write(file.fd, script.data() + done, script.size() - done);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0)
            throw PlotError(fmt::format("cannot write the gnuplot script {} ({})", file.path, std::strerror(errno)),
                            kExitGnuplot);
        done += static_cast<std::size_t>(w);
    }
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_adddup2(&fa, err.fd, 2);
    std::vector<std::string> args = {"gnuplot", file.path};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, gnuplot.c_str(), &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) throw PlotError(fmt::format("cannot start {} ({})", gnuplot, std::strerror(rc)));
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0)
        if (errno != EINTR) throw PlotError(fmt::format("waiting for gnuplot: {}", std::strerror(errno)), kExitGnuplot);
    messages = readAll(err.path);
    if (WIFEXITED(status)) return WEXITSTATUS(status);
    return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

// The figure's rows, space-separated, full precision.
std::string rowsText(const Figure& fig) {
    std::string s;
    for (std::size_t r = 0; r < fig.rows(); ++r) {
        for (std::size_t c = 0; c < fig.cols.size(); ++c) {
            if (c) s += ' ';
            s += num(fig.cols[c][r]);
        }
        s += '\n';
    }
    return s;
}

void writeDataFile(const std::string& path, const Figure& fig) {
    std::FILE* out = std::fopen(path.c_str(), "w");
    if (!out) throw PlotError(fmt::format("cannot write --data {} ({})", path, std::strerror(errno)));
    std::string text = "#";
    for (const auto& n : fig.names) text += " " + n;
    text += "\n";
    text += rowsText(fig);
    const bool ok = std::fwrite(text.data(), 1, text.size(), out) == text.size();
    const int saved = errno;
    if (std::fclose(out) != 0 || !ok)
        throw PlotError(fmt::format("cannot write --data {} ({})", path, std::strerror(ok ? errno : saved)),
                        kExitNumerical);
}

std::string dataBlock(const Figure& fig) {
    std::string s = "$DATA << EOD\n";
    s += rowsText(fig);
    return s + "EOD\n";
}

Run readRun(const std::string& path) {
    h5::silenceErrors();
    Run run;
    run.path = path;
    try {
        const RunFileReader f(path);
        run.series = f.seriesTable();
        run.precursors = f.eventTable(layout::event::kPrecursors);
        if (const auto failure = f.event(layout::event::kFailure)) {
            run.failure_f = failure->numberOr(layout::event::kFOverF0, run.failure_f);
            run.failure_t = failure->numberOr(layout::event::kT, run.failure_t);
        }
    } catch (const h5::H5Error& e) {
        const std::string what = e.what();
        throw PlotError(what.find(path) == std::string::npos ? path + ": " + what : what);
    }
    return run;
}

int plot(const PlotOptions& o) {
    const auto known = std::find_if(kFigures.begin(), kFigures.end(),
                                    [&](const FigureInfo& f) { return o.figure == f.name; });
    if (known == kFigures.end())
        throw PlotError(fmt::format("unknown figure '{}': the figures are {}", o.figure, figureList()));
    const bool has_event = o.has_event || o.event != -1;
    if (has_event && o.figure != "precursor")
        throw PlotError(fmt::format("--event is for --figure precursor only (not {})", o.figure));
    if (o.figure == "precursor" && !has_event)
        throw PlotError("--figure precursor needs --event K (K = 0 for the first row of /events/precursors)");

    if (o.width < 16 || o.height < 16 || o.width > 20000 || o.height > 20000)
        throw PlotError(fmt::format("--size {}x{} is out of range: width and height must be 16 to 20000 pixels",
                                    o.width, o.height));
    if (o.output.empty()) throw PlotError("no output file: -o OUT.png, .svg or .pdf");
    const std::string terminal = terminalFor(o);
    try {
        checkOutputFile(o.output, o.force, "-o");
        if (!o.data.empty()) checkOutputFile(o.data, o.force, "--data");
    } catch (const OutputRefused& e) {
        throw PlotError(e.what());
    }

    if (!o.pooled.empty() && !eventFigure(o.figure))
        throw PlotError(fmt::format("--figure {} draws one run file ({} given): several files are for the figures of "
                                    "event statistics (event-sizes, waiting-times, event-rate)",
                                    o.figure, 1 + o.pooled.size()));
    std::vector<std::string> files = {o.file};
    files.insert(files.end(), o.pooled.begin(), o.pooled.end());
    const XRange range = parseXRange(o.xrange);
    if (!o.xrange.empty() && (eventFigure(o.figure) || o.figure == "precursor"))
        throw PlotError(fmt::format("--xrange is for the figures against the load and stress-strain (not {})", o.figure));
    if (!o.title.empty() && o.no_title) throw PlotError("give --title T or --no-title, not both");
    const Figure fig = [&] {
        if (eventFigure(o.figure)) return buildEventFigure(o.figure, files);
        Run run = readRun(o.file);
        run.range = range;
        run.title = o.title;
        run.no_title = o.no_title;
        return buildFigure(run, o.figure, o.event);
    }();

    const std::string gnuplot = findOnPath("gnuplot");
    if (gnuplot.empty()) throw PlotError("gnuplot not found on PATH: install Debian's gnuplot-nox (apt-get install gnuplot-nox)");

    // The output must be writable before gnuplot is asked to write it.
    namespace fs = std::filesystem;
    std::error_code ec;
    const bool existed = fs::exists(o.output, ec);
    if (std::FILE* probe = std::fopen(o.output.c_str(), "a")) std::fclose(probe);
    else throw PlotError(fmt::format("cannot write {} ({})", o.output, std::strerror(errno)));
    if (!o.data.empty()) writeDataFile(o.data, fig);

    std::string script = "set encoding utf8\n" + terminal + "\n";
    script += fmt::format("set output {}\n", gpQuote(o.output));
    // The title: --title, or the figure's own (what it shows) for the figures against the load;
    // the event figures keep the file and figure small in the corner. --no-title: none.
    const std::string title = !o.title.empty() ? o.title : fig.title;
    if (o.figure != "precursor" && !o.no_title) {
        if (!title.empty())
            script += fmt::format("set title {} noenhanced{}\n", gpQuote(title), fig.marks ? " offset 0,2.2" : "");
        else
            script += fmt::format("set label 1 {} at screen 0.01, screen 0.985 left noenhanced textcolor rgb '#606060'\n",
                                  gpQuote(fmt::format("{}: {}", filesText(files, /*names_only=*/true), o.figure)));
    }
    // The arrows of the events sit in the margin above the graph, under the title.
    if (fig.marks) script += fmt::format("set tmargin {}\n", title.empty() || o.no_title ? 4.5 : 6);
    script += "set grid lc rgb '#e4e4e4'\nset border lw 1\nset autoscale xfix\n";
    script += dataBlock(fig);
    script += fig.commands;
    script += "unset output\n";

    std::string messages;
    const int status = runGnuplot(gnuplot, script, messages);
    const bool made = fs::exists(o.output, ec) && fs::file_size(o.output, ec) > 0;
    if (status != 0 || !made) {
        if (!existed) fs::remove(o.output, ec);
        throw PlotError(fmt::format("gnuplot ({}) failed drawing {} of {}{}:\n{}", gnuplot, o.figure, filesText(files),
                                    status ? fmt::format(" (exit status {})", status) : ", no output written",
                                    messages.empty() ? "(no messages)" : messages),
                        kExitGnuplot);
    }
    if (!o.quiet) std::cout << fmt::format("wrote {} ({}, {} rows)\n", o.output, o.figure, fig.rows());
    return kExitOk;
}

} // namespace

const std::vector<FigureInfo>& plotFigures() { return kFigures; }

std::string gnuplotDraw(const std::string& output, int width, int height, const std::string& body) {
    PlotOptions o;
    o.output = output;
    o.width = width;
    o.height = height;
    try {
        const std::string terminal = terminalFor(o);
        const std::string gnuplot = findOnPath("gnuplot");
        if (gnuplot.empty()) return "gnuplot not found on PATH: install Debian's gnuplot-nox (apt-get install gnuplot-nox)";
        std::string script = "set encoding utf8\n" + terminal + "\n";
        script += fmt::format("set output {}\n", gpQuote(output));
        script += body + "unset output\n";
        std::string messages;
        const int status = runGnuplot(gnuplot, script, messages);
        std::error_code ec;
        if (status != 0 || !std::filesystem::exists(output, ec) || std::filesystem::file_size(output, ec) == 0)
            return fmt::format("gnuplot failed drawing {} (exit status {}): {}", output, status, messages);
    } catch (const PlotError& e) {
        return e.what();
    }
    return {};
}

std::string gnuplotQuote(const std::string& s) { return gpQuote(s); }

int plotCommand(const PlotOptions& o) {
    try {
        return plot(o);
    } catch (const PlotError& e) {
        std::cerr << "grainscope plot: " << e.what() << "\n";
        return e.code;
    }
}

} // namespace gs
