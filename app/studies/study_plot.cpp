// `grainscope plot DIR/study.h5 --figure ensemble-...`: a study's summaries against its axes,
// each case a point, each group of seeds its mean ± sd (and ± se), and the spread's scaling
// (study.h). Drawn by gnuplot through the `plot` command's terminal (commands/plot.h).
#include "study.h"

#include "commands/commands.h"
#include "commands/output_rule.h"
#include "commands/plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

namespace gs {

namespace {

using study::Group;
using study::Stat;

const std::vector<std::pair<std::string, std::string>>& summaryFigures() {
    static const std::vector<std::pair<std::string, std::string>> f = {
        {"failure_f_over_f0", "failure load f/f0"},
        {"sliding_max_per_disk", "M_s maximum per disk"},
        {"sliding_max", "M_s maximum"},
        {"sliding_max_f_over_f0", "load f/f0 at the M_s maximum"},
        {"precursors_before_failure", "precursors before failure"},
        {"first_precursor_f_over_f0", "load f/f0 at the first precursor"},
        {"volume_min", "smallest volume"},
        {"ekin_after_grain_damping", "E_kin after the preparation"},
        {"mean_overlap_ratio_prepared", "mean overlap / mean radius, prepared"},
        {"wall_seconds", "wall time of a case [s]"},
        {"cpu_seconds", "CPU time of a case [s]"},
    };
    return f;
}

std::string num(double v) { return std::isnan(v) ? "NaN" : fmt::format("{:.17g}", v); }

} // namespace

std::vector<EnsembleFigure> ensembleFigures() {
    std::vector<EnsembleFigure> out = {
        {"ensemble-failure", "the failure load against the study's axis (N by default): every case, each group's "
                             "mean ± sd and ± standard error"},
        {"ensemble-spread", "the seed-to-seed sd of the failure load and of M_s max / N against N (log-log), with "
                            "the fitted power laws"},
    };
    for (const auto& [name, what] : summaryFigures())
        if (name != "failure_f_over_f0") out.push_back({"ensemble-" + name, what + " against the study's axis"});
    return out;
}

std::vector<std::string> studyRunFiles(const std::string& study_file) {
    const StudyData d = readStudyFile(study_file);
    const auto dir = std::filesystem::path(study_file).parent_path();
    std::vector<std::string> out;
    const StudyTextColumn* file = d.text("file");
    const StudyTextColumn* status = d.text("status");
    for (std::size_t r = 0; file && status && r < file->values.size(); ++r)
        if (status->values[r] == "done") out.push_back((dir / file->values[r]).string());
    return out;
}

int ensemblePlot(const std::string& study_file, const std::string& figure, const std::string& output, int width,
                 int height, bool force, const std::string& xaxis) {
    auto fail = [&](const std::string& m) {
        std::fprintf(stderr, "grainscope plot: %s\n", m.c_str());
        return kExitUsage;
    };
    StudyData d;
    try {
        d = readStudyFile(study_file);
        checkOutputFile(output, force, "-o");
    } catch (const std::exception& e) {
        return fail(e.what());
    }
    std::vector<std::string> names;
    for (const auto& f : ensembleFigures()) names.push_back(f.name);
    if (std::find(names.begin(), names.end(), figure) == names.end())
        return fail(fmt::format("{}: --figure {}: not a figure of a study file; they are {} (and event-sizes, "
                                "waiting-times, event-rate of the pooled events)",
                                study_file, figure, fmt::join(names, ", ")));
    // The x axis: --x, else packing.n when it varies, else the first axis but the seed.
    std::string x = xaxis;
    if (x.empty()) {
        for (const auto& a : d.axes)
            if (a == "packing.n") x = a;
        for (const auto& a : d.axes)
            if (x.empty() && a != study::kSeedKey) x = a;
        if (x.empty() && !d.axes.empty()) x = d.axes.front();
    }
    const StudyColumn* xc = d.param(x);
    if (!xc)
        return fail(fmt::format("{}: --x {}: not a numeric axis of the study; its axes are {}", study_file,
                                x.empty() ? "(none)" : x, fmt::join(d.axes, ", ")));
    const std::vector<Group> groups = study::groupsOf(d);
    const StudyTextColumn* status = d.text("status");
    auto column = [&](const std::string& n) -> const StudyColumn* { return d.summaryColumn(n); };
    bool logx = false;
    {
        double lo = INFINITY, hi = 0;
        for (double v : xc->values) lo = std::min(lo, v), hi = std::max(hi, v);
        logx = lo > 0 && hi / lo >= 8;
    }
    std::ostringstream body;
    const std::string title = d.name + " (" + std::to_string(xc->values.size()) + " cases)";
    body << "set title " << gnuplotQuote(title) << " noenhanced\nset grid\n"
         << "set key outside below center horizontal maxcols 2 box lc rgb '#cccccc'\n"; // never over a point
    // A log x axis: gnuplot leaves the legend below too little room under its labels.
    if (logx || figure == "ensemble-spread") body << "set logscale x\nset bmargin 7.5\n";
    const std::string xlabel = x == "packing.n"    ? "N (disks)"
                               : x == "load.alpha" ? "loading rate alpha = df_y/dt (load.alpha)"
                                                   : x;
    body << "set xlabel " << gnuplotQuote(xlabel) << " noenhanced\n";
    auto groupX = [&](const Group& g) {
        double s = 0;
        for (std::size_t r : g.rows) s += xc->values[r];
        return s / g.rows.size();
    };
    if (figure == "ensemble-spread") {
        if (x != "packing.n") return fail(fmt::format("{}: --figure ensemble-spread needs packing.n as an axis", study_file));
        std::vector<double> gx;
        std::vector<Stat> sf, sm;
        for (const Group& g : groups) {
            std::vector<double> f, m;
            for (std::size_t r : g.rows) {
                if (status->values[r] != "done") continue;
                f.push_back(column("failure_f_over_f0")->values[r]);
                m.push_back(column("sliding_max_per_disk")->values[r]);
            }
            gx.push_back(groupX(g));
            sf.push_back(study::statOf(f));
            sm.push_back(study::statOf(m));
        }
        const study::SpreadFit ff = study::fitSpread(gx, sf), fm = study::fitSpread(gx, sm);
        if (ff.points < 2 && fm.points < 2)
            return fail(fmt::format("{}: --figure ensemble-spread needs two sizes with at least two finished seeds each",
                                    study_file));
        body << "$D << EOD\n";
        for (std::size_t k = 0; k < gx.size(); ++k)
            body << num(gx[k]) << " " << num(sf[k].sd) << " " << num(sf[k].sd / std::sqrt(2.0 * std::max(1, sf[k].n - 1)))
                 << " " << num(sm[k].sd) << " " << num(sm[k].sd / std::sqrt(2.0 * std::max(1, sm[k].n - 1))) << "\n";
        body << "EOD\nset logscale xy\nset ylabel 'seed-to-seed standard deviation'\n"
             << "set xrange [*:*]\nset offsets graph 0.05, graph 0.05, 0, 0\n";
        body << "plot $D u 1:2:3 w yerrorbars pt 7 lc rgb '#0060ad' t 'sd of failure f/f0 (± its error)'";
        if (ff.points >= 2)
            body << fmt::format(", {:.17g}*x**({:.17g}) w l lc rgb '#0060ad' dt 2 t {}", ff.prefactor, ff.exponent,
                                gnuplotQuote(fmt::format("fit: N^{{{:.2f} ± {:.2f}}}", ff.exponent, ff.exponent_se)));
        body << ", $D u 1:4:5 w yerrorbars pt 5 lc rgb '#dd181f' t 'sd of M_s max / N'";
        if (fm.points >= 2)
            body << fmt::format(", {:.17g}*x**({:.17g}) w l lc rgb '#dd181f' dt 2 t {}", fm.prefactor, fm.exponent,
                                gnuplotQuote(fmt::format("fit: N^{{{:.2f} ± {:.2f}}}", fm.exponent, fm.exponent_se)));
        body << "\n";
    } else {
        const std::string name = figure == "ensemble-failure" ? "failure_f_over_f0" : figure.substr(9);
        std::string label = name;
        for (const auto& [n, l] : summaryFigures())
            if (n == name) label = l;
        const StudyColumn* yc = column(name);
        if (!yc) return fail(fmt::format("{}: the study file has no summary {}", study_file, name));
        body << "set ylabel " << gnuplotQuote(label) << "\n";
        body << "$C << EOD\n";
        int points = 0;
        for (std::size_t r = 0; r < yc->values.size(); ++r)
            if (status->values[r] == "done" && !std::isnan(yc->values[r])) {
                body << num(xc->values[r]) << " " << num(yc->values[r]) << "\n";
                ++points;
            }
        body << "EOD\n$G << EOD\n";
        double lo = INFINITY, hi = -INFINITY; // what the points and the sd bars span
        for (double v : yc->values)
            if (!std::isnan(v)) lo = std::min(lo, v), hi = std::max(hi, v);
        for (const Group& g : groups) {
            std::vector<double> v;
            for (std::size_t r : g.rows)
                if (status->values[r] == "done") v.push_back(yc->values[r]);
            const Stat s = study::statOf(v);
            if (s.n == 0) continue;
            if (s.n > 1) lo = std::min(lo, s.mean - s.sd), hi = std::max(hi, s.mean + s.sd);
            body << num(groupX(g)) << " " << num(s.mean) << " " << num(std::isnan(s.sd) ? 0 : s.sd) << " "
                 << num(std::isnan(s.se) ? 0 : s.se) << " " << s.n << "\n";
        }
        body << "EOD\n";
        if (points == 0) return fail(fmt::format("{}: no finished case has a value of {}", study_file, name));
        body << "set offsets graph 0.05, graph 0.05, graph 0.05, graph 0.05\n";
        // A count or a time near zero: the axis starts at 0, not at the margin's -5 % below it.
        // (the margin's offsets widen a fixed bound too: the top is given as well)
        const bool count = name == "precursors_before_failure" || name == "sliding_max" || name == "wall_seconds" ||
                           name == "cpu_seconds";
        if (count && hi > 0 && lo < 0.25 * hi) body << fmt::format("set yrange [0:{}]\n", num(1.05 * hi));
        body << "plot $C u 1:2 w p pt 6 ps 0.8 lc rgb '#909090' t 'each case', "
                "$G u 1:2:3 w yerrorbars pt 7 ps 1.2 lw 2 lc rgb '#0060ad' t 'group mean ± sd', "
                "$G u 1:2:4 w yerrorbars pt 7 ps 1.2 lw 4 lc rgb '#dd181f' t '± standard error'\n";
    }
    const std::string err = gnuplotDraw(output, width, height, body.str());
    if (!err.empty()) {
        std::fprintf(stderr, "grainscope plot: %s\n", err.c_str());
        return kExitNumerical;
    }
    std::printf("wrote %s (%s of %s)\n", output.c_str(), figure.c_str(), study_file.c_str());
    return kExitOk;
}

} // namespace gs
