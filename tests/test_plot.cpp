// Figures (`plot`) and CSV export of a run file: every figure renders at the requested size
// in each format, --data holds the plotted columns, the event figures pool several files, the
// errors name what is wrong.
#include "commands/export_csv.h"
#include "runfile/h5.h"
#include "helpers.h"
#include "commands/plot.h"
#include "runfile/run_file.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <tuple>
#include <fstream>
#include <sstream>
#include <sys/stat.h>

namespace gs {
namespace {

namespace fs = std::filesystem;

std::string readText(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// Width and height from a PNG's IHDR chunk; {0, 0} when it is not a PNG.
std::pair<unsigned, unsigned> pngSize(const std::string& path) {
    const std::string s = readText(path);
    if (s.size() < 24 || s.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0 || s.compare(12, 4, "IHDR") != 0) return {0, 0};
    auto be32 = [&](std::size_t at) {
        unsigned v = 0;
        for (int k = 0; k < 4; ++k) v = (v << 8) | static_cast<unsigned char>(s[at + k]);
        return v;
    };
    return {be32(16), be32(20)};
}

struct Captured {
    int code;
    std::string err;
};

Captured plotCapture(const PlotOptions& o) {
    testing::internal::CaptureStderr();
    testing::internal::CaptureStdout();
    const int code = plotCommand(o);
    testing::internal::GetCapturedStdout();
    return {code, testing::internal::GetCapturedStderr()};
}

Captured exportCapture(const std::string& file, const std::string& dir) {
    testing::internal::CaptureStderr();
    testing::internal::CaptureStdout();
    const int code = exportCsv(file, dir);
    testing::internal::GetCapturedStdout();
    return {code, testing::internal::GetCapturedStderr()};
}

// Sets PATH for the lifetime of this object.
class PathOverride {
public:
    explicit PathOverride(const std::string& path) {
        if (const char* p = std::getenv("PATH")) old_ = p;
        setenv("PATH", path.c_str(), 1);
    }
    ~PathOverride() { setenv("PATH", old_.c_str(), 1); }

private:
    std::string old_;
};

std::vector<std::string> splitLines(const std::string& text) {
    std::vector<std::string> lines;
    std::stringstream ss(text);
    for (std::string l; std::getline(ss, l);) lines.push_back(l);
    return lines;
}

std::size_t countWords(const std::string& line, char sep) {
    std::size_t n = 0;
    std::stringstream ss(line);
    for (std::string w; std::getline(ss, w, sep);)
        if (!w.empty()) ++n;
    return n;
}

class Plot : public testing::Test {
protected:
    // A tiny recorded run (`recorded`) and a copy (`full`) given the columns and the
    // precursor table a tiny run may not have yet: power, ttest, stiffness, /events/precursors.
    static void SetUpTestSuite() {
        if (!dir_.empty()) return; // once for Plot and Export
        dir_ = test::scratchDir("plot");
        recorded_ = test::sharedRun(test::sourceDir() + "/scenes/biaxial_tiny.toml");
        full_ = dir_ + "/full.h5";
        fs::copy_file(recorded_, full_, fs::copy_options::overwrite_existing);
        h5::silenceErrors();
        h5::Handle f = h5::openFile(full_, /*writable=*/true);
        h5::Handle s = h5::openGroup(f, "series");
        const auto t = h5::readDoubles(s, "t");
        const auto fo = h5::readDoubles(s, "f_over_f0");
        const auto ph = h5::readDoubles(s, "phase");
        // Missing, or NaN throughout: a run that did not measure it.
        auto synth = [&](const char* name, auto fn) {
            if (h5::exists(s, name)) {
                const auto v = h5::readDoubles(s, name);
                bool some = false;
                for (std::size_t k = 0; k < v.size(); ++k) some = some || (ph[k] == 2 && !std::isnan(v[k]));
                if (some) return;
            }
            std::vector<double> v(t.size());
            for (std::size_t k = 0; k < t.size(); ++k) v[k] = fn(k);
            h5::writeDoubles(s, name, v);
        };
        synth("power", [&](std::size_t k) { return 1e-3 * fo[k] * fo[k]; });
        synth("ttest", [&](std::size_t k) { return std::sin(t[k]); });
        synth("stiffness", [&](std::size_t k) { return std::cos(3 * t[k]); });
        if (!h5::exists(f, "events/precursors")) {
            // Two events on loading rows, a third of the way and half way.
            std::vector<std::size_t> load;
            for (std::size_t k = 0; k < ph.size(); ++k)
                if (ph[k] == 2) load.push_back(k);
            ASSERT_GT(load.size(), 40u);
            h5::Handle ev = h5::openOrCreateGroup(f, "events");
            h5::Handle p = h5::openOrCreateGroup(ev, "precursors");
            std::vector<double> ts, tm, te, ff;
            for (std::size_t at : {load[load.size() / 3], load[load.size() / 2]}) {
                ts.push_back(t[at]);
                tm.push_back(t[at + 2]);
                te.push_back(t[at + 5]);
                ff.push_back(fo[at]);
            }
            h5::writeDoubles(p, "t_start", ts);
            h5::writeDoubles(p, "t_min", tm);
            h5::writeDoubles(p, "t_end", te);
            h5::writeDoubles(p, "f_over_f0", ff);
            h5::writeInts(p, "sliding_before", {40, 50});
            h5::writeInts(p, "sliding_min", {30, 45});
            for (const char* c : {"drop_fraction", "ekin_peak", "t_ekin_peak", "stiffness_min", "ttest_max"})
                h5::writeDoubles(p, c, {0.25, 0.1});
        }
        h5::flush(f);
    }

    // Rows of phase 2; regular: not counting the extra (dense) rows, except a last one.
    static std::size_t loadingRows(const std::string& file, bool regular = false) {
        h5::Handle f = openRunFile(file);
        const auto phase = h5::readDoubles(f, "series/phase");
        const auto dense = h5::exists(f, "series/dense") ? h5::readDoubles(f, "series/dense")
                                                         : std::vector<double>(phase.size(), 0);
        std::size_t n = 0, last = 0;
        for (std::size_t k = 0; k < phase.size(); ++k)
            if (phase[k] == 2) {
                n += !regular || dense[k] != 1;
                last = k;
            }
        if (regular && dense[last] == 1) ++n;
        return n;
    }

    static std::size_t precursorRows(const std::string& file) {
        h5::Handle f = openRunFile(file);
        return h5::readDoubles(f, "events/precursors/t_start").size();
    }

    static PlotOptions options(const std::string& file, const std::string& figure, const std::string& out) {
        PlotOptions o;
        o.file = file;
        o.figure = figure;
        o.output = out;
        o.width = 640;
        o.height = 480;
        if (figure == "precursor") o.event = 0;
        o.force = true; // the tests draw over their own outputs; the rule itself: OverwriteNeedsForce
        return o;
    }

    static std::string dir_, recorded_, full_;
};
std::string Plot::dir_, Plot::recorded_, Plot::full_;

class Export : public Plot {};

TEST_F(Plot, EveryFigureRendersAPngOfTheRequestedSize) {
    for (const FigureInfo& fig : plotFigures()) {
        const std::string out = dir_ + "/" + fig.name + ".png";
        PlotOptions o = options(full_, fig.name, out);
        o.width = 520 + 10 * static_cast<int>(std::string(fig.name).size()); // a different size each
        o.height = 390;
        const auto r = plotCapture(o);
        ASSERT_EQ(r.code, 0) << fig.name << ": " << r.err;
        const auto [w, h] = pngSize(out);
        EXPECT_EQ(w, static_cast<unsigned>(o.width)) << fig.name;
        EXPECT_EQ(h, 390u) << fig.name;
        EXPECT_GT(fs::file_size(out), 8000u) << fig.name << ": an almost empty image";
    }
}

TEST_F(Plot, TheRecordedFileDrawsWhatItHasAndNamesWhatItLacks) {
    // The figures of the columns every run file has, straight from the recording; the newer
    // columns either draw or are named as missing (whichever this grainscope records).
    for (const FigureInfo& fig : plotFigures()) {
        const std::string out = dir_ + "/recorded-" + fig.name + ".png";
        const auto r = plotCapture(options(recorded_, fig.name, out));
        const std::string name = fig.name;
        if (name == "power" || name == "ttest" || name == "precursor" || name == "event-sizes" ||
            name == "waiting-times" || name == "event-rate") {
            if (r.code == 0) continue;
            EXPECT_EQ(r.code, 2) << r.err;
            EXPECT_NE(r.err.find(recorded_), std::string::npos) << r.err;
            EXPECT_TRUE(r.err.find("has no series column") != std::string::npos ||
                        r.err.find("holds no values") != std::string::npos ||
                        r.err.find("has no precursor events") != std::string::npos ||
                        r.err.find("no precursor table") != std::string::npos ||
                        r.err.find("no complete precursor event") != std::string::npos ||
                        r.err.find("no waiting time") != std::string::npos)
                << r.err;
            continue;
        }
        ASSERT_EQ(r.code, 0) << name << ": " << r.err;
        EXPECT_EQ(pngSize(out), std::make_pair(640u, 480u)) << name;
    }
}

TEST_F(Plot, DataFileHoldsThePlottedColumns) {
    const std::size_t loading = loadingRows(full_), regularLoading = loadingRows(full_, /*regular=*/true);
    ASSERT_GT(loading, 10u);
    struct Case {
        const char* figure;
        std::vector<std::string> columns;
    } cases[] = {
        {"stress-strain", {"strain", "stress"}},
        {"kinetic-energy", {"f_over_f0", "ekin"}},
        {"volume-contacts", {"f_over_f0", "dV_over_V0", "dM_over_M0"}},
        {"power", {"f_over_f0", "power", "contacts"}},
        {"sliding", {"f_over_f0", "sliding"}},
        {"normal-forces", {"f_over_f0", "fn_mean", "fn_sliding_mean"}},
        {"transitions", {"f_over_f0", "cs", "sc", "so", "co", "os", "oc"}},
        {"ttest", {"f_over_f0", "ttest"}},
        {"precursor", {"t", "sliding", "ekin", "stiffness", "ttest"}},
        {"event-sizes",
         {"drop_per_disk", "ccdf_drop_per_disk", "fit_drop_per_disk", "ekin_peak", "ccdf_ekin_peak", "fit_ekin_peak"}},
        {"waiting-times", {"waiting_time", "ccdf", "fit"}},
        {"event-rate", {"f_over_f0", "rate", "events", "exposure"}},
    };
    for (const Case& c : cases) {
        PlotOptions o = options(full_, c.figure, dir_ + "/data-" + c.figure + ".png");
        o.data = dir_ + "/" + c.figure + ".dat";
        // The whole loading (the default stops shortly after failure: TheAxesCoverTheLoadingUpToFailure).
        const std::string fig = c.figure;
        if (fig != "precursor" && fig.rfind("event", 0) != 0 && fig != "waiting-times") o.xrange = "all";
        const auto r = plotCapture(o);
        ASSERT_EQ(r.code, 0) << c.figure << ": " << r.err;
        const auto lines = splitLines(readText(o.data));
        ASSERT_FALSE(lines.empty()) << c.figure;
        std::string header = "#";
        for (const auto& n : c.columns) header += " " + n;
        EXPECT_EQ(lines[0], header) << c.figure;
        for (std::size_t k = 1; k < lines.size(); ++k)
            ASSERT_EQ(countWords(lines[k], ' '), c.columns.size()) << c.figure << " line " << k << ": " << lines[k];
        if (std::string(c.figure) == "precursor") {
            // The event (t_start to t_end: 5 rows) and at least 10 rows either side.
            EXPECT_GE(lines.size() - 1, 25u);
            EXPECT_LT(lines.size() - 1, loading);
        } else if (std::string(c.figure).rfind("event", 0) == 0 || std::string(c.figure) == "waiting-times") {
            // Rows of the events, not of the series: at most one per event (and checked below).
            EXPECT_GE(lines.size() - 1, 1u) << c.figure;
            EXPECT_LE(lines.size() - 1, std::max<std::size_t>(precursorRows(full_), 20)) << c.figure;
        } else if (std::string(c.figure) == "transitions") {
            EXPECT_EQ(lines.size() - 1, regularLoading) << c.figure << ": regular loading rows";
        } else {
            EXPECT_EQ(lines.size() - 1, loading) << c.figure << ": loading rows only";
        }
    }
    // The values are the file's, at full precision: the first loading row's E_kin.
    h5::Handle f = openRunFile(full_);
    const auto phase = h5::readDoubles(f, "series/phase");
    const auto ekin = h5::readDoubles(f, "series/ekin");
    std::size_t first = 0;
    while (phase[first] != 2) ++first;
    std::stringstream row(splitLines(readText(dir_ + "/kinetic-energy.dat"))[1]);
    double x = 0, e = 0;
    row >> x >> e;
    EXPECT_EQ(e, ekin[first]);
}

// The figures of event statistics pool the events of several files: the counts add up, and a
// sample pooled with itself keeps its CCDF; the other figures take one file.
TEST_F(Plot, EventFiguresPoolTheEventsOfSeveralFiles) {
    const std::string copy = dir_ + "/pooled_copy.h5";
    fs::copy_file(full_, copy, fs::copy_options::overwrite_existing);
    const auto data = [&](const std::string& figure, const std::vector<std::string>& more) {
        PlotOptions o = options(full_, figure, dir_ + "/pooled-" + figure + ".png");
        o.pooled = more;
        o.data = dir_ + "/pooled-" + figure + std::to_string(more.size()) + ".dat";
        const auto r = plotCapture(o);
        EXPECT_EQ(r.code, 0) << figure << ": " << r.err;
        std::vector<std::vector<double>> rows;
        const auto lines = splitLines(readText(o.data));
        for (std::size_t k = 1; k < lines.size(); ++k) {
            std::stringstream ss(lines[k]);
            std::vector<double> row;
            for (std::string w; ss >> w;) row.push_back(std::strtod(w.c_str(), nullptr));
            rows.push_back(row);
        }
        return rows;
    };
    const auto rate1 = data("event-rate", {}), rate2 = data("event-rate", {copy});
    ASSERT_EQ(rate1.size(), rate2.size());
    double events1 = 0, events2 = 0;
    for (std::size_t k = 0; k < rate1.size(); ++k) {
        events1 += rate1[k][2], events2 += rate2[k][2];
        EXPECT_EQ(rate2[k][3], 2 * rate1[k][3]) << "bin " << k << ": two runs cover it";
        if (std::isfinite(rate1[k][1])) {
            EXPECT_DOUBLE_EQ(rate2[k][1], rate1[k][1]) << "bin " << k;
        }
    }
    EXPECT_EQ(events1, static_cast<double>(precursorRows(full_)));
    EXPECT_EQ(events2, 2 * events1);
    for (const char* figure : {"event-sizes", "waiting-times"}) {
        const auto one = data(figure, {}), two = data(figure, {copy});
        ASSERT_EQ(one.size(), two.size()) << figure;
        for (std::size_t k = 0; k < one.size(); ++k)
            for (std::size_t c = 0; c < 2 && c < one[k].size(); ++c)
                if (std::isfinite(one[k][c])) {
                    EXPECT_DOUBLE_EQ(two[k][c], one[k][c]) << figure << " row " << k;
                }
    }

    // Another figure with two files; an event figure of a file without a precursor table.
    PlotOptions o = options(full_, "sliding", dir_ + "/x.png");
    o.pooled = {copy};
    auto r = plotCapture(o);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--figure sliding draws one run file (2 given)"), std::string::npos) << r.err;
    const std::string bare = dir_ + "/no_table.h5";
    fs::copy_file(full_, bare, fs::copy_options::overwrite_existing);
    {
        h5::Handle f = h5::openFile(bare, true);
        h5::remove(f, "events/precursors");
        h5::flush(f);
    }
    o = options(full_, "event-sizes", dir_ + "/x.png");
    o.pooled = {bare};
    r = plotCapture(o);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find(bare + ": no precursor table"), std::string::npos) << r.err;
}

// Too few events for a fit: the figure is drawn, and says why there is no power law.
TEST_F(Plot, EventSizesOfTooFewEventsSayWhyThereIsNoFit) {
    const std::string file = dir_ + "/few_events.h5";
    fs::copy_file(full_, file, fs::copy_options::overwrite_existing);
    {
        h5::Handle f = h5::openFile(file, true);
        h5::remove(f, "events/precursors");
        h5::Handle p = h5::openOrCreateGroup(h5::openOrCreateGroup(f, "events"), "precursors");
        h5::writeDoubles(p, "t_start", {6.0, 6.5, 7.5});
        h5::writeDoubles(p, "f_over_f0", {1.2, 1.4, 1.8});
        h5::writeDoubles(p, "sliding_before", {40, 50, 60});
        h5::writeDoubles(p, "sliding_min", {30, 45, 40});
        h5::writeDoubles(p, "ekin_peak", {1e-6, 3e-6, 2e-5});
        h5::flush(f);
    }
    PlotOptions o = options(file, "event-sizes", dir_ + "/few.png");
    o.data = dir_ + "/few.dat";
    const auto r = plotCapture(o);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(pngSize(o.output), std::make_pair(640u, 480u));
    const auto lines = splitLines(readText(o.data));
    ASSERT_EQ(lines.size(), 4u); // three sizes (10, 5 and 20 of N) and three peaks
    EXPECT_NE(lines[1].find(" 1 NaN "), std::string::npos) << lines[1]; // P(X >= smallest) = 1, no fit line
    h5::Handle f = openRunFile(file);
    EXPECT_EQ(h5::readDoubles(f, "events/precursors/t_start").size(), 3u); // plot only reads
}

TEST_F(Plot, SvgAndPdfOutputs) {
    PlotOptions o = options(full_, "sliding", dir_ + "/sliding.svg");
    auto r = plotCapture(o);
    ASSERT_EQ(r.code, 0) << r.err;
    const std::string svg = readText(o.output);
    EXPECT_NE(svg.find("<svg"), std::string::npos);
    EXPECT_NE(svg.find("width=\"640\""), std::string::npos) << svg.substr(0, 600);
    EXPECT_NE(svg.find("height=\"480\""), std::string::npos) << svg.substr(0, 600);

    o = options(full_, "precursor", dir_ + "/precursor.PDF"); // the extension in any case
    r = plotCapture(o);
    ASSERT_EQ(r.code, 0) << r.err;
    const std::string pdf = readText(o.output);
    EXPECT_EQ(pdf.compare(0, 5, "%PDF-"), 0);
    // 6.4 x 4.8 inches at 72 points an inch.
    EXPECT_NE(pdf.find("/MediaBox [ 0 0 460"), std::string::npos); // cairo rounds to whole points
    EXPECT_NE(pdf.find(" 345"), std::string::npos);
}

// The precursor figure's E_kin panel: its tick labels are short numbers (the power of ten goes
// to the label, "E_kin [10^-6]"), or powers of ten over two decades or more; never
// "3.0·10^-6", which pushed the label off a 640 px figure.
TEST_F(Plot, ThePrecursorFiguresEnergyTicksLeaveItsLabelRoom) {
    PlotOptions o = options(full_, "precursor", dir_ + "/precursor-ticks.svg");
    const auto r = plotCapture(o);
    ASSERT_EQ(r.code, 0) << r.err;
    const std::string svg = readText(o.output);
    EXPECT_EQ(svg.find("\u00b710"), std::string::npos) << "a tick label with its own power of ten";
    const auto label = svg.find(">kin</tspan>");
    ASSERT_NE(label, std::string::npos) << "no E_kin label";
    const std::string rest = svg.substr(label, svg.find("</text>", label) - label);
    const bool scaled = rest.find(" [10</tspan>") != std::string::npos;
    const bool powers = svg.find(">10</tspan><tspan font-family=\"Sans\"  font-size=") != std::string::npos;
    EXPECT_TRUE(scaled || powers) << rest;
    if (scaled) EXPECT_NE(rest.find("]</tspan>"), std::string::npos) << rest;
}

TEST_F(Plot, PathsWithQuotesAndSpacesAreSafe) {
    const std::string sub = dir_ + "/it's a \"dir\"; $(touch pwned)";
    fs::create_directories(sub);
    const std::string in = sub + "/run 'one'.h5";
    fs::copy_file(full_, in, fs::copy_options::overwrite_existing);
    PlotOptions o = options(in, "kinetic-energy", sub + "/E 'kin' `x`.png");
    const auto r = plotCapture(o);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(pngSize(o.output), std::make_pair(640u, 480u));
    EXPECT_FALSE(fs::exists("pwned"));
    EXPECT_FALSE(fs::exists(sub + "/pwned"));
}

TEST_F(Plot, UnknownFigureListsTheFigures) {
    const auto r = plotCapture(options(full_, "stress_strain", dir_ + "/x.png"));
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("unknown figure 'stress_strain'"), std::string::npos) << r.err;
    for (const FigureInfo& fig : plotFigures()) EXPECT_NE(r.err.find(fig.name), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ + "/x.png"));
}

TEST_F(Plot, MissingColumnIsNamed) {
    const std::string file = dir_ + "/no_ttest.h5";
    fs::copy_file(full_, file, fs::copy_options::overwrite_existing);
    {
        h5::Handle f = h5::openFile(file, true);
        h5::remove(f, "series/ttest");
        h5::flush(f);
    }
    for (const char* figure : {"ttest", "precursor"}) {
        const auto r = plotCapture(options(file, figure, dir_ + "/x.png"));
        EXPECT_EQ(r.code, 2) << figure;
        EXPECT_NE(r.err.find(file + " has no series column 'ttest'"), std::string::npos) << r.err;
        EXPECT_NE(r.err.find("without the t-test"), std::string::npos) << r.err;
    }
    EXPECT_EQ(plotCapture(options(file, "sliding", dir_ + "/x.png")).code, 0);

    // The column is there but the run did not measure it.
    {
        h5::Handle f = h5::openFile(file, true);
        const auto t = h5::readDoubles(f, "series/t");
        h5::Handle s = h5::openGroup(f, "series");
        h5::writeDoubles(s, "ttest", std::vector<double>(t.size(), NAN));
        h5::flush(f);
    }
    const auto r = plotCapture(options(file, "ttest", dir_ + "/x.png"));
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find(file + ": series column 'ttest' holds no values"), std::string::npos) << r.err;
}

TEST_F(Plot, TransitionsSumTheDenseRowsIntoTheRegularOnes) {
    const std::string file = dir_ + "/dense.h5";
    fs::copy_file(full_, file, fs::copy_options::overwrite_existing);
    std::size_t loading = 0, regular = 0;
    double cs_total = 0;
    {
        h5::Handle f = h5::openFile(file, true);
        h5::Handle s = h5::openGroup(f, "series");
        const auto ph = h5::readDoubles(s, "phase");
        const auto cs = h5::readDoubles(s, "cs");
        std::vector<double> dense(ph.size(), 0);
        for (std::size_t k = 0; k < ph.size(); ++k) {
            if (ph[k] != 2) continue;
            dense[k] = (loading % 4 != 3) ? 1 : 0; // three dense rows, then a regular one
            regular += dense[k] == 0;
            ++loading;
            cs_total += cs[k];
        }
        if (dense.back() == 1) ++regular; // the last row closes the sum
        h5::writeDoubles(s, "dense", dense);
        h5::flush(f);
    }
    PlotOptions o = options(file, "transitions", dir_ + "/dense.png");
    o.data = dir_ + "/dense.dat";
    o.xrange = "all";
    const auto r = plotCapture(o);
    ASSERT_EQ(r.code, 0) << r.err;
    const auto lines = splitLines(readText(o.data));
    ASSERT_EQ(lines.size(), regular + 1);
    double sum = 0;
    for (std::size_t k = 1; k < lines.size(); ++k) {
        std::stringstream ss(lines[k]);
        double f = 0, c = 0;
        ss >> f >> c;
        sum += c;
    }
    EXPECT_EQ(sum, cs_total);
}

// By default a figure against the load ends shortly after failure (5 % of the loading's range
// of f/f0), so that the collapse does not set its axes; --xrange all, LO:HI; the title and
// every mark in the legend.
TEST_F(Plot, TheAxesCoverTheLoadingUpToFailure) {
    h5::Handle f = openRunFile(full_);
    const auto phase = h5::readDoubles(f, "series/phase"), fo = h5::readDoubles(f, "series/f_over_f0");
    ASSERT_TRUE(h5::exists(f, "events/failure")) << "biaxial_tiny fails";
    h5::Handle failure = h5::openGroup(f, "events/failure");
    const double ff = h5::getAttrDouble(failure, "f_over_f0");
    double first = NAN;
    std::size_t to_failure = 0, all = 0, inside = 0;
    for (std::size_t k = 0; k < phase.size(); ++k) {
        if (phase[k] != 2) continue;
        if (std::isnan(first)) first = fo[k];
        ++all;
        to_failure += fo[k] <= ff + 0.05 * (ff - first);
        inside += fo[k] >= 1.2 && fo[k] <= 1.5;
    }
    ASSERT_LT(to_failure, all) << "the run goes on past failure";
    auto rowsOf = [&](const std::string& xrange) {
        PlotOptions o = options(full_, "sliding", dir_ + "/range.svg");
        o.data = dir_ + "/range.dat";
        o.xrange = xrange;
        const auto r = plotCapture(o);
        EXPECT_EQ(r.code, 0) << r.err;
        const auto lines = splitLines(readText(o.data));
        double lo = INFINITY, hi = -INFINITY;
        for (std::size_t k = 1; k < lines.size(); ++k) {
            const double x = std::stod(lines[k]);
            lo = std::min(lo, x), hi = std::max(hi, x);
        }
        return std::make_tuple(lines.size() - 1, lo, hi);
    };
    const auto [n0, lo0, hi0] = rowsOf("");
    EXPECT_EQ(n0, to_failure);
    EXPECT_GE(hi0, ff);
    EXPECT_LE(hi0, ff + 0.05 * (ff - first));
    // The marks and the title: the precursors and the failure have their legend entries.
    const std::string svg = readText(dir_ + "/range.svg");
    for (const char* text : {"precursor (start)", "failure", "sliding contacts M_s vs f/f0"})
        EXPECT_NE(svg.find(text), std::string::npos) << text;
    EXPECT_EQ(std::get<0>(rowsOf("all")), all);
    const auto [n2, lo2, hi2] = rowsOf("1.2:1.5");
    EXPECT_EQ(n2, inside);
    EXPECT_GE(lo2, 1.2);
    EXPECT_LE(hi2, 1.5);

    PlotOptions o = options(full_, "sliding", dir_ + "/titled.svg");
    o.title = "Fig. 5: M_s of biaxial_tiny";
    ASSERT_EQ(plotCapture(o).code, 0);
    EXPECT_NE(readText(o.output).find("Fig. 5: M_s of biaxial_tiny"), std::string::npos);
    o.title.clear();
    o.no_title = true;
    ASSERT_EQ(plotCapture(o).code, 0);
    EXPECT_EQ(readText(o.output).find("sliding contacts M_s vs f/f0"), std::string::npos);

    for (const std::string bad : {"2:1", "x", "1.2:", "nan:2"}) {
        o = options(full_, "sliding", dir_ + "/bad.png");
        o.xrange = bad;
        const auto r = plotCapture(o);
        EXPECT_EQ(r.code, 2) << bad;
        EXPECT_NE(r.err.find("--xrange " + bad + ": expected LO:HI with LO < HI"), std::string::npos) << r.err;
    }
    o = options(full_, "sliding", dir_ + "/bad.png");
    o.xrange = "5:6";
    auto r = plotCapture(o);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--xrange 5:6 holds no loading row: the loading spans f/f0 = "), std::string::npos) << r.err;
    o = options(full_, "precursor", dir_ + "/bad.png");
    o.xrange = "1:2";
    r = plotCapture(o);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--xrange is for the figures against the load and stress-strain (not precursor)"),
              std::string::npos)
        << r.err;
}

TEST_F(Plot, EventOutOfRangeSaysHowManyThereAre) {
    const std::size_t n = precursorRows(full_);
    PlotOptions o = options(full_, "precursor", dir_ + "/x.png");
    for (int bad : {static_cast<int>(n), 99, -5}) {
        o.event = bad;
        const auto r = plotCapture(o);
        EXPECT_EQ(r.code, 2);
        EXPECT_NE(r.err.find(fmt::format("has {} precursor event", n)), std::string::npos) << r.err;
        EXPECT_NE(r.err.find("--event " + std::to_string(bad)), std::string::npos) << r.err;
    }
    o.event = -1;
    auto r = plotCapture(o);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("needs --event"), std::string::npos) << r.err;
    o = options(full_, "sliding", dir_ + "/x.png");
    o.event = 0;
    r = plotCapture(o);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--event is for --figure precursor"), std::string::npos) << r.err;
}

TEST_F(Plot, NoLoadingRows) {
    const std::string file = dir_ + "/prep.h5";
    const auto run = test::runCommand(test::grainscope() + " run " + test::sourceDir() +
                                      "/scenes/biaxial_tiny.toml -o " + file + " --quiet --until 0.5");
    ASSERT_EQ(run.code, 0) << run.output;
    const auto r = plotCapture(options(file, "sliding", dir_ + "/x.png"));
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("no loading-phase rows"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(file), std::string::npos) << r.err;
}

// One overwrite rule (output_rule.h): an image or data file that exists is kept, byte for
// byte, unless --force; with it, replaced.
TEST_F(Plot, OverwriteNeedsForce) {
    const std::string out = dir_ + "/mine.svg", data = dir_ + "/mine.dat";
    std::ofstream(out) << "my own figure";
    PlotOptions o = options(full_, "sliding", out);
    o.force = false;
    auto r = plotCapture(o);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("-o " + out + ": the file exists; pass --force"), std::string::npos) << r.err;
    EXPECT_EQ(readText(out), "my own figure");
    // The data file is checked too, before the image is drawn.
    std::ofstream(data) << "my own data";
    o.output = dir_ + "/fresh.svg";
    o.data = data;
    r = plotCapture(o);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--data " + data + ": the file exists"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(o.output)) << "nothing is written when one output is refused";
    EXPECT_EQ(readText(data), "my own data");
    o.force = true;
    o.output = out;
    r = plotCapture(o);
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(readText(out).find("<svg"), std::string::npos);
}

TEST_F(Plot, BadOutputsAndInputs) {
    std::ofstream(dir_ + "/plain") << "x";
    auto r = plotCapture(options(full_, "sliding", dir_ + "/plain/x.png"));
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("-o " + dir_ + "/plain/x.png: " + dir_ + "/plain is a file, not a directory"), std::string::npos)
        << r.err;

    PlotOptions o = options(full_, "sliding", dir_ + "/x.png");
    o.data = dir_ + "/plain/x.dat";
    r = plotCapture(o);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--data " + o.data), std::string::npos) << r.err;

    r = plotCapture(options(full_, "sliding", dir_ + "/x.jpg"));
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find(".png, .svg or .pdf"), std::string::npos) << r.err;

    o = options(full_, "sliding", dir_ + "/x.png");
    o.width = 0;
    EXPECT_EQ(plotCapture(o).code, 2);

    r = plotCapture(options(dir_ + "/plain", "sliding", dir_ + "/x.png"));
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find(dir_ + "/plain"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("not an HDF5 file"), std::string::npos) << r.err;
}

TEST_F(Plot, MissingGnuplotIsAClearError) {
    const std::string empty = dir_ + "/empty_path";
    fs::create_directories(empty);
    PathOverride path(empty);
    const auto r = plotCapture(options(full_, "sliding", dir_ + "/nognuplot.png"));
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("gnuplot not found on PATH: install Debian's gnuplot-nox"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ + "/nognuplot.png"));
}

TEST_F(Plot, GnuplotFailingShowsItsMessages) {
    const std::string bin = dir_ + "/fake_gnuplot";
    fs::create_directories(bin);
    std::ofstream(bin + "/gnuplot") << "#!/bin/sh\necho 'fake gnuplot: cannot draw' >&2\nexit 1\n";
    ::chmod((bin + "/gnuplot").c_str(), 0755);
    PathOverride path(bin);
    const auto r = plotCapture(options(full_, "sliding", dir_ + "/failed.png"));
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("fake gnuplot: cannot draw"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ + "/failed.png")); // no empty file left behind
}

TEST_F(Export, WritesTheSeriesAndTheEventTables) {
    const std::string out = dir_ + "/csv/nested";
    const auto r = exportCapture(full_, out);
    ASSERT_EQ(r.code, 0) << r.err;
    h5::Handle f = openRunFile(full_);
    const auto names = h5::children(h5::openGroup(f, "series"));
    const auto t = h5::readDoubles(f, "series/t");

    const auto lines = splitLines(readText(out + "/series.csv"));
    ASSERT_EQ(lines.size(), t.size() + 1);
    EXPECT_EQ(lines[0].rfind("t,step,phase,t_load,", 0), 0u) << lines[0]; // the documented order
    EXPECT_EQ(countWords(lines[0], ','), names.size());
    for (const auto& n : names) EXPECT_NE(("," + lines[0] + ",").find("," + n + ","), std::string::npos) << n;
    // Full precision: every value reads back to the same double.
    std::vector<std::string> header;
    {
        std::stringstream ss(lines[0]);
        for (std::string w; std::getline(ss, w, ',');) header.push_back(w);
    }
    for (std::size_t c = 0; c < header.size(); ++c) {
        const auto col = h5::readDoubles(f, "series/" + header[c]);
        for (std::size_t k = 1; k < lines.size(); k += 97) {
            std::stringstream ss(lines[k]);
            std::string w;
            for (std::size_t j = 0; j <= c; ++j) std::getline(ss, w, ',');
            const double v = std::strtod(w.c_str(), nullptr);
            if (std::isnan(col[k - 1])) EXPECT_TRUE(std::isnan(v)) << header[c];
            else EXPECT_EQ(v, col[k - 1]) << header[c] << " row " << k - 1 << ": " << w;
        }
    }

    const auto pre = splitLines(readText(out + "/precursors.csv"));
    ASSERT_EQ(pre.size(), precursorRows(full_) + 1);
    // The documented order (a recorded table may have more columns than the test's).
    std::size_t at = 0;
    for (const char* c : {"t_start", "t_min", "t_end", "f_over_f0", "sliding_before", "sliding_min", "drop_fraction",
                          "ekin_peak", "t_ekin_peak", "stiffness_min", "ttest_max"}) {
        const std::size_t found = ("," + pre[0] + ",").find("," + std::string(c) + ",");
        ASSERT_NE(found, std::string::npos) << c << " in " << pre[0];
        EXPECT_GE(found, at) << c << " in " << pre[0];
        at = found;
    }
    EXPECT_FALSE(fs::exists(out + "/failure.csv")); // attributes only: not a table
}

TEST_F(Export, ErrorsNameTheFileOrDirectory) {
    std::ofstream(dir_ + "/in_the_way") << "x";
    auto r = exportCapture(full_, dir_ + "/in_the_way/csv");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find(dir_ + "/in_the_way/csv"), std::string::npos) << r.err;
    r = exportCapture(full_, dir_ + "/in_the_way");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("in_the_way"), std::string::npos) << r.err;
    r = exportCapture(dir_ + "/nope.h5", dir_ + "/csv2");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find(dir_ + "/nope.h5 does not exist"), std::string::npos) << r.err;
}

} // namespace
} // namespace gs
