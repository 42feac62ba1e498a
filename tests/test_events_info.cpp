// `grainscope events` (the precursor table rebuilt offline; with --stats the statistics of the
// tables of several files, pooled) and what `info` says about a biaxial run: the precursor
// list and the paper's Table 1 (two regimes around the maximum of M_s). Most checks run on a
// small synthetic run file whose events and trends are planted, so the expected answers are
// known exactly; one runs on a recorded run, where the rebuilt table must equal the online one
// bit for bit.
#include "commands/commands.h"
#include "commands/events_command.h"
#include "runfile/file_lock.h"
#include "runfile/h5.h"
#include "helpers.h"
#include "runfile/recorder.h"
#include "runfile/run_file.h"
#include "scene/scene_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace gs {
namespace {

namespace fs = std::filesystem;

// ---- A tiny JSON reader: enough to check that the output parses and to look values up ----
struct Json {
    enum Kind { Null, Bool, Number, String, Array, Object } kind = Null;
    double number = 0;
    bool boolean = false;
    std::string text;
    std::vector<Json> items;
    std::map<std::string, Json> fields;
    const Json& operator[](const std::string& key) const {
        static const Json none;
        const auto it = fields.find(key);
        return it == fields.end() ? none : it->second;
    }
    bool has(const std::string& key) const { return fields.count(key) != 0; }
};

class JsonParser {
public:
    explicit JsonParser(const std::string& s) : s_(s) {}
    Json parse() {
        Json v = value();
        space();
        if (pos_ != s_.size()) fail("trailing text");
        return v;
    }
    bool ok() const { return error_.empty(); }
    const std::string& error() const { return error_; }

private:
    void fail(const std::string& what) {
        if (error_.empty()) error_ = what + " at offset " + std::to_string(pos_);
        pos_ = s_.size();
    }
    void space() {
        while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
    }
    bool eat(char c) {
        space();
        if (pos_ < s_.size() && s_[pos_] == c) {
            ++pos_;
            return true;
        }
        return false;
    }
    std::string str() {
        if (!eat('"')) fail("expected a string");
        std::string o;
        while (pos_ < s_.size() && s_[pos_] != '"') {
            if (s_[pos_] == '\\' && pos_ + 1 < s_.size()) ++pos_;
            o += s_[pos_++];
        }
        if (pos_ >= s_.size()) fail("unterminated string");
        ++pos_;
        return o;
    }
    Json value() {
        Json v;
        space();
        if (pos_ >= s_.size()) {
            fail("unexpected end");
            return v;
        }
        const char c = s_[pos_];
        if (c == '{') {
            ++pos_;
            v.kind = Json::Object;
            if (eat('}')) return v;
            do {
                const std::string k = str();
                if (!eat(':')) fail("expected ':'");
                v.fields[k] = value();
            } while (eat(','));
            if (!eat('}')) fail("expected '}'");
        } else if (c == '[') {
            ++pos_;
            v.kind = Json::Array;
            if (eat(']')) return v;
            do v.items.push_back(value());
            while (eat(','));
            if (!eat(']')) fail("expected ']'");
        } else if (c == '"') {
            v.kind = Json::String;
            v.text = str();
        } else if (s_.compare(pos_, 4, "true") == 0 || s_.compare(pos_, 5, "false") == 0) {
            v.kind = Json::Bool;
            v.boolean = s_[pos_] == 't';
            pos_ += v.boolean ? 4 : 5;
        } else if (s_.compare(pos_, 4, "null") == 0) {
            pos_ += 4;
        } else {
            std::size_t used = 0;
            try {
                v.number = std::stod(s_.substr(pos_, 40), &used);
            } catch (...) {
                fail("bad value");
            }
            v.kind = Json::Number;
            pos_ += used;
        }
        return v;
    }
    const std::string& s_;
    std::size_t pos_ = 0;
    std::string error_;
};

// ---- The synthetic run ----
// Phase 0 for t < 1, then 200 loading rows j = 0..199 (t = 1 + 0.01 j, f/f0 = 1 + 0.005 j),
// failure at j = 190. M_s rises 20 + j to its maximum 100 at j = 80 (f/f0 = 1.4), then falls
// by one every 15 rows (never 10% within the window: no event). Planted plunges: at j = 30
// and 60 (closed: M_s falls 15 below the onset and regains half of it four rows later), and
// at j = 186, still falling at failure (open: "into failure"). Five dense rows after j = 40
// carry values that would spoil everything if they were used for trends or fed to the
// detector (M_s = 0, t-test 1000, volume 0), and transitions that must be counted.
constexpr int kLoad = 200, kFail = 190, kMax = 80;
constexpr int kPlunge1 = 30, kPlunge2 = 60, kPlunge3 = 186;
constexpr double kDenseCs = 3;
constexpr int kDenseRows = 5;

double loadT(int j) { return 1 + 0.01 * j; }
double loadF(int j) { return 1 + 0.005 * j; }

double slidingAt(int j) {
    double base = j <= kMax ? 20 + j : 100 - (j - kMax) / 15;
    const int closed[] = {0, 8, 14, 18, 9, 2};
    for (int j0 : {kPlunge1, kPlunge2})
        if (j >= j0 && j < j0 + 6) base -= closed[j - j0];
    const int open[] = {0, 12, 20, 25, 28};
    if (j >= kPlunge3 && j < kFail) base -= open[j - kPlunge3];
    if (j >= kFail) base = 10; // failure: the packing collapses (these rows are after it)
    return base;
}

struct Series {
    std::map<std::string, std::vector<double>> c;
    void row(const std::map<std::string, double>& v) {
        for (const auto& [k, x] : v) c[k].push_back(x);
    }
};

Series syntheticSeries(bool with_dense) {
    Series s;
    auto add = [&](double t, double phase, double f, double ms, double vol, double fn, double tt, double cs, double sc,
                   double so, double dense) {
        s.row({{"t", t},
               {"step", std::round(t * 1000)},
               {"phase", phase},
               {"f_over_f0", f},
               {"sliding", ms},
               {"strain", phase == 2 ? 0.001 * (t - 1) : 0},
               {"contacts", 400},
               {"ekin", 1e-6 * (1 + ms)},
               {"volume", vol},
               {"fn_sliding_mean", fn},
               {"ttest", tt},
               {"stiffness", 10 - t},
               {"cs", cs},
               {"sc", sc},
               {"so", so},
               {"co", 0},
               {"os", 0},
               {"oc", 0},
               {"dense", dense}});
    };
    for (int k = 0; k < 100; ++k) add(0.01 * k, 0, 0, 0, 1.0, NAN, NAN, 0, 0, 0, 0);
    for (int j = 0; j < kLoad; ++j) {
        const double f = loadF(j), alt = (j % 2 ? 1 : -1);
        const bool before = j <= kMax;
        const double vol = before ? 1 - 0.01 * (f - 1) : 0.996 + 0.02 * (f - 1.4);
        const double fn = before ? 0.1 + 0.2 * (f - 1) : 0.18 + 0.001 * alt; // a plateau after the maximum
        const double tt = before ? -1 + 0.1 * alt : 2 + 0.1 * alt;
        if (j < kFail)
            add(loadT(j), 2, f, slidingAt(j), vol, fn, tt, before ? 5 : 1, before ? 2 : 1, before ? 1 : 4, 0);
        else
            add(loadT(j), 2, f, slidingAt(j), vol + 0.01, fn, 50, 0, 0, 50, 0); // after failure: left out
        if (with_dense && j == 40)
            for (int m = 1; m <= kDenseRows; ++m)
                add(loadT(j) + 0.001 * m, 2, f, 0, 0, 1000, 1000, kDenseCs, 0, 0, 1);
    }
    return s;
}

// Writes a run file from scratch: /scene (biaxial_tiny, resolved), /series, /events/failure,
// root attributes of a finished run.
void writeSyntheticRun(const std::string& path, const Series& s, bool finished = true, bool free_scene = false) {
    h5::silenceErrors();
    SceneParams scene = loadScene(test::sourceDir() + (free_scene ? "/scenes/pair_head_on.toml"
                                                                  : "/scenes/biaxial_tiny.toml"));
    // The planted series is one of instantaneous rows: the paper's rule reads it as it is
    // (the averaged rule has its own tests, test_precursors.cpp, and the recorded runs below).
    scene.events.rule = PrecursorRule::Paper;
    h5::Handle f = h5::createFile(path);
    const std::string text = sceneToToml(scene);
    h5::writeString(f, "scene", text);
    h5::setAttr(f, "scene_fnv1a", static_cast<std::int64_t>(fnv1a(text)));
    h5::setAttr(f, "wall_seconds", 1.0);
    h5::setAttr(f, "steps_run", std::int64_t(3000));
    if (finished) h5::setAttr(f, "last_stop", std::string("done"));
    h5::Handle g = h5::openOrCreateGroup(f, "series");
    for (const auto& [name, v] : s.c) h5::writeDoubles(g, name, v);
    h5::Handle ev = h5::openOrCreateGroup(f, "events");
    h5::Handle ls = h5::openOrCreateGroup(ev, "loading_start");
    h5::setAttr(ls, "t", 1.0);
    h5::setAttr(ls, "step", std::int64_t(1000));
    h5::Handle fail = h5::openOrCreateGroup(ev, "failure");
    h5::setAttr(fail, "t", loadT(kFail));
    h5::setAttr(fail, "t_load", loadT(kFail) - 1);
    h5::setAttr(fail, "f_over_f0", loadF(kFail));
    h5::setAttr(fail, "step", std::int64_t(std::llround(loadT(kFail) * 1000)));
    h5::flush(f);
}

struct Captured {
    int code;
    std::string out, err;
};

Captured events(const std::string& file, std::vector<std::string> sets = {}, bool write = true, bool json = false) {
    EventsOptions o;
    o.file = file;
    o.sets = std::move(sets);
    o.write = write;
    o.json = json;
    testing::internal::CaptureStdout();
    testing::internal::CaptureStderr();
    const int code = eventsCommand(o);
    Captured c{code, testing::internal::GetCapturedStdout(), testing::internal::GetCapturedStderr()};
    return c;
}

bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

class EventsInfo : public testing::Test {
protected:
    void SetUp() override {
        dir_ = test::scratchDir("events_info");
        file_ = dir_ + "/synthetic.h5";
        writeSyntheticRun(file_, syntheticSeries(/*with_dense=*/true));
    }
    std::string dir_, file_;
};

TEST_F(EventsInfo, FindsExactlyThePlantedEventsWritesThemAndThenReportsIdentical) {
    const auto dry = events(file_, {}, /*write=*/false);
    ASSERT_EQ(dry.code, 0) << dry.err;
    EXPECT_TRUE(contains(dry.out, "3 precursors from")) << dry.out;
    EXPECT_TRUE(contains(dry.out, "no online table")) << dry.out;
    EXPECT_TRUE(contains(dry.out, "dry run")) << dry.out;
    {
        h5::Handle f = openRunFile(file_);
        EXPECT_FALSE(h5::exists(f, "events/precursors")) << "a dry run changed the file";
    }

    const auto first = events(file_);
    ASSERT_EQ(first.code, 0) << first.err;
    EXPECT_TRUE(contains(first.out, "written to " + file_ + ":/events/precursors")) << first.out;
    EXPECT_TRUE(contains(first.out, "(into failure)")) << first.out;
    {
        h5::Handle f = openRunFile(file_);
        const auto table = readPrecursorTable(f);
        ASSERT_TRUE(table.has_value());
        ASSERT_EQ(table->size(), 3u);
        for (const std::string& c : precursorColumns())
            EXPECT_EQ(h5::readDoubles(f, "events/precursors/" + c).size(), 3u) << c;
        const auto& a = (*table)[0];
        EXPECT_EQ(a.t_start, loadT(kPlunge1));
        EXPECT_EQ(a.t_min, loadT(kPlunge1 + 3));
        EXPECT_EQ(a.t_end, loadT(kPlunge1 + 4));
        EXPECT_EQ(a.f_over_f0, loadF(kPlunge1));
        EXPECT_EQ(a.sliding_before, 50);
        EXPECT_EQ(a.sliding_min, 35);
        EXPECT_EQ(a.sliding_max_before, 50);
        EXPECT_DOUBLE_EQ(a.drop_fraction, 15.0 / 50);
        EXPECT_TRUE(a.complete);
        const auto& b = (*table)[1];
        EXPECT_EQ(b.t_start, loadT(kPlunge2));
        EXPECT_EQ(b.sliding_before, 80);
        EXPECT_EQ(b.sliding_min, 65);
        EXPECT_TRUE(b.complete);
        const auto& c = (*table)[2];
        EXPECT_EQ(c.t_start, loadT(kPlunge3));
        EXPECT_EQ(c.t_min, loadT(kFail - 1));
        EXPECT_EQ(c.t_end, loadT(kFail - 1)); // the last row before failure
        EXPECT_EQ(c.sliding_max_before, 100);
        EXPECT_FALSE(c.complete);
        EXPECT_EQ(h5::getAttrDouble(h5::openGroup(f, "events/precursors"), "threshold"), 0.1);
    }

    const auto second = events(file_, {}, /*write=*/false);
    ASSERT_EQ(second.code, 0) << second.err;
    EXPECT_TRUE(contains(second.out, "identical to the online table (3 events)")) << second.out;

    // Other parameters give another table, and the comparison says how it differs.
    const auto strict = events(file_, {"events.threshold=0.2"}, /*write=*/false);
    ASSERT_EQ(strict.code, 0) << strict.err;
    EXPECT_TRUE(contains(strict.out, "threshold = 0.2")) << strict.out;
    EXPECT_TRUE(contains(strict.out, "differs from the online table")) << strict.out;

    const auto js = events(file_, {}, /*write=*/false, /*json=*/true);
    ASSERT_EQ(js.code, 0) << js.err;
    JsonParser p(js.out);
    const Json j = p.parse();
    ASSERT_TRUE(p.ok()) << p.error() << "\n" << js.out;
    EXPECT_TRUE(j["identical"].boolean);
    EXPECT_EQ(j["events"].number, 3);
    ASSERT_EQ(j["precursors"].items.size(), 3u);
    EXPECT_TRUE(j["precursors"].items[2]["into_failure"].boolean);
    EXPECT_EQ(j["precursors"].items[0]["t_start"].number, loadT(kPlunge1));
}

TEST_F(EventsInfo, InfoListsThePrecursorsAndTheTwoRegimesOfTable1) {
    ASSERT_EQ(events(file_).code, 0);
    const auto text = test::runCommand(test::grainscope() + " info " + file_);
    ASSERT_EQ(text.code, 0) << text.output;
    EXPECT_TRUE(contains(text.output, "maximum M_s before failure = 100 at f/f0 = 1.40000, t = 1.8")) << text.output;
    EXPECT_TRUE(contains(text.output, "first precursor at f/f0 = 1.15000, t = 1.3 (event 0)")) << text.output;
    EXPECT_TRUE(contains(text.output, "minimum volume before failure = 0.996 at f/f0 = 1.40000")) << text.output;
    EXPECT_TRUE(contains(text.output, "precursors (3):")) << text.output;
    EXPECT_TRUE(contains(text.output, "50 → 35")) << text.output;
    EXPECT_TRUE(contains(text.output, "(into failure)")) << text.output;
    EXPECT_TRUE(contains(text.output, "C→S (cs = 420)")) << text.output; // 81 rows x 5 + 5 dense rows x 3
    EXPECT_TRUE(contains(text.output, "S→O (so = 436)")) << text.output; // 109 rows x 4

    const auto r = test::runCommand(test::grainscope() + " info " + file_ + " --json");
    ASSERT_EQ(r.code, 0) << r.output;
    JsonParser p(r.output);
    const Json j = p.parse();
    ASSERT_TRUE(p.ok()) << p.error() << "\n" << r.output;
    // The keys info had before stay.
    for (const char* k : {"file", "scene", "n", "rows", "failure_f_over_f0", "sliding_max", "sliding_max_f_over_f0"})
        EXPECT_TRUE(j.has(k)) << k;
    EXPECT_EQ(j["sliding_max"].number, 100);
    EXPECT_EQ(j["sliding_max_t"].number, loadT(kMax));
    EXPECT_EQ(j["volume_min_f_over_f0"].number, loadF(kMax));
    EXPECT_EQ(j["first_precursor_t"].number, loadT(kPlunge1));
    ASSERT_EQ(j["precursors"].items.size(), 3u);
    const Json& e0 = j["precursors"].items[0];
    for (const char* k : {"k", "t_start", "t_min", "t_end", "f_over_f0", "sliding_before", "sliding_min",
                          "drop_fraction", "ekin_peak", "stiffness_min", "ttest_max", "complete"})
        EXPECT_TRUE(e0.has(k)) << k;
    EXPECT_FALSE(j["precursors"].items[2]["complete"].boolean);

    const Json& a = j["regimes"]["before_max"];
    const Json& b = j["regimes"]["after_max"];
    EXPECT_TRUE(j["regimes"]["to_failure"].boolean);
    EXPECT_EQ(a["rows"].number, kMax + 1); // regular rows j = 0..80, the maximum's included
    EXPECT_EQ(b["rows"].number, kFail - kMax);
    EXPECT_EQ(a["dominant_change"].text, "cs");
    EXPECT_EQ(b["dominant_change"].text, "so");
    EXPECT_EQ(a["changes"]["cs"].number, (kMax + 1) * 5 + kDenseRows * kDenseCs);
    EXPECT_EQ(b["changes"]["so"].number, (kFail - kMax - 1) * 4);
    EXPECT_EQ(a["sliding"].text, "increases");
    EXPECT_EQ(b["sliding"].text, "decreases");
    EXPECT_EQ(a["ttest"].text, "< 0 (uniform)");
    EXPECT_EQ(b["ttest"].text, "> 0 (clustered)");
    EXPECT_NEAR(a["ttest_mean"].number, -1, 0.01);
    EXPECT_EQ(a["fn_sliding_mean"].text, "increases");
    EXPECT_EQ(b["fn_sliding_mean"].text, "flat");
    EXPECT_NEAR(a["fn_sliding_mean_slope"].number, 0.2, 1e-9);
    EXPECT_EQ(a["volume"].text, "decreases");
    EXPECT_EQ(b["volume"].text, "increases");
    EXPECT_NEAR(a["volume_slope"].number, -0.01, 1e-9);
    EXPECT_NEAR(b["volume_slope"].number, 0.02, 1e-9);
}

TEST_F(EventsInfo, ColumnsNotRecordedAreSaidSo) {
    Series s = syntheticSeries(/*with_dense=*/false);
    for (const char* c : {"volume", "ttest", "fn_sliding_mean", "cs", "sc", "so", "co", "os", "oc", "dense"})
        s.c.erase(c);
    const std::string file = dir_ + "/few_columns.h5";
    writeSyntheticRun(file, s);
    const auto r = test::runCommand(test::grainscope() + " info " + file + " --json");
    ASSERT_EQ(r.code, 0) << r.output;
    JsonParser p(r.output);
    const Json j = p.parse();
    ASSERT_TRUE(p.ok()) << p.error() << "\n" << r.output;
    const Json& a = j["regimes"]["before_max"];
    EXPECT_EQ(a["dominant_change"].text, "n/a (not recorded)");
    EXPECT_EQ(a["ttest"].text, "n/a (not recorded)");
    EXPECT_EQ(a["volume"].text, "n/a (not recorded)");
    EXPECT_EQ(a["fn_sliding_mean"].text, "n/a (not recorded)");
    EXPECT_EQ(a["sliding"].text, "increases");
    EXPECT_EQ(j["precursors"].kind, Json::Null); // no table in this file
    const auto text = test::runCommand(test::grainscope() + " info " + file);
    EXPECT_TRUE(contains(text.output, "precursors: not recorded")) << text.output;
    // Without a dense column every row is regular: the same three events.
    const auto e = events(file, {}, /*write=*/false);
    ASSERT_EQ(e.code, 0) << e.err;
    EXPECT_TRUE(contains(e.out, "3 precursors from 190 regular loading rows before failure")) << e.out;
}

TEST_F(EventsInfo, ErrorsExitTwoAndNameTheFile) {
    const auto missing = events(dir_ + "/nope.h5");
    EXPECT_EQ(missing.code, 2);
    EXPECT_TRUE(contains(missing.err, dir_ + "/nope.h5")) << missing.err;

    const std::string junk = dir_ + "/junk.h5";
    { std::ofstream(junk) << "not an HDF5 file at all"; }
    const auto bad = events(junk);
    EXPECT_EQ(bad.code, 2);
    EXPECT_TRUE(contains(bad.err, junk)) << bad.err;

    for (const char* set : {"events.threshold=3", "contact.mu=0.1", "events", "events.threshold=abc"}) {
        const auto r = events(file_, {set});
        EXPECT_EQ(r.code, 2) << set;
        EXPECT_TRUE(contains(r.err, file_)) << set << ": " << r.err;
        EXPECT_TRUE(contains(r.err, "--set")) << set << ": " << r.err;
    }

    Series s = syntheticSeries(false);
    s.c.erase("sliding");
    const std::string no_ms = dir_ + "/no_sliding.h5";
    writeSyntheticRun(no_ms, s);
    const auto r = events(no_ms);
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(contains(r.err, no_ms) && contains(r.err, "/series/sliding")) << r.err;

    const std::string free_file = dir_ + "/free.h5";
    writeSyntheticRun(free_file, syntheticSeries(false), true, /*free_scene=*/true);
    const auto fr = events(free_file);
    EXPECT_EQ(fr.code, 2);
    EXPECT_TRUE(contains(fr.err, free_file) && contains(fr.err, "free scene")) << fr.err;

    // A run that has not reached its end: writing would mix with what resume appends.
    const std::string unfinished = dir_ + "/unfinished.h5";
    writeSyntheticRun(unfinished, syntheticSeries(true), /*finished=*/false);
    const auto un = events(unfinished);
    EXPECT_EQ(un.code, 2);
    EXPECT_TRUE(contains(un.err, unfinished) && contains(un.err, "--dry-run")) << un.err;
    EXPECT_EQ(events(unfinished, {}, /*write=*/false).code, 0);
}

TEST_F(EventsInfo, AFileBeingWrittenIsRefused) {
    FileLock held = FileLock::acquire(file_, /*create=*/false); // as a running grainscope holds it
    const auto r = events(file_);
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(contains(r.err, file_)) << r.err;
    EXPECT_EQ(events(file_, {}, /*write=*/false).code, 0) << "a dry run takes no lock";
    held.release();
    EXPECT_EQ(events(file_).code, 0);
}

// The number of rows of a file's precursor table (0 without one), and of its complete ones.
std::pair<std::size_t, std::size_t> tableCounts(const std::string& file) {
    h5::Handle f = openRunFile(file);
    const auto table = readPrecursorTable(f);
    std::size_t complete = 0;
    if (table)
        for (const Precursor& p : *table) complete += p.complete;
    return {table ? table->size() : 0, complete};
}

std::string readBytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// `events A B ... --stats` through the command line: the events of several files pooled (two
// synthetic runs with tables of their own, and a recorded biaxial_tiny), the files only read.
TEST_F(EventsInfo, StatsPoolTheEventsOfSeveralFilesAndOnlyReadThem) {
    ASSERT_EQ(events(file_).code, 0); // its table: the three planted events, one into failure
    const std::string strict = dir_ + "/strict.h5";
    writeSyntheticRun(strict, syntheticSeries(false));
    ASSERT_EQ(events(strict, {"events.threshold=0.3"}).code, 0); // another table
    const std::string recorded = test::sharedRun(test::sourceDir() + "/scenes/biaxial_tiny.toml");
    const std::vector<std::string> files = {file_, strict, recorded};
    std::size_t total = 0, complete = 0, waits = 0;
    for (const auto& f : files) {
        const auto [n, c] = tableCounts(f);
        total += n, complete += c, waits += n > 0 ? n - 1 : 0;
    }
    ASSERT_GT(total, 3u);
    std::vector<std::string> before;
    for (const auto& f : files) before.push_back(readBytes(f));

    std::string args;
    for (const auto& f : files) args += " " + f;
    const auto js = test::runCommand(test::grainscope() + " events" + args + " --stats --json");
    ASSERT_EQ(js.code, 0) << js.output;
    JsonParser p(js.output);
    const Json j = p.parse();
    ASSERT_TRUE(p.ok()) << p.error() << "\n" << js.output;
    EXPECT_EQ(j["events"].number, total) << "the pooled count is the sum of the files' counts";
    ASSERT_EQ(j["files"].items.size(), 3u);
    for (std::size_t k = 0; k < files.size(); ++k) {
        EXPECT_EQ(j["files"].items[k]["file"].text, files[k]);
        EXPECT_EQ(j["files"].items[k]["events"].number, tableCounts(files[k]).first) << files[k];
    }
    EXPECT_EQ(j["files"].items[0]["n"].number, 256); // biaxial_tiny's N, from /scene
    EXPECT_EQ(j["open"].number, total - complete);
    EXPECT_EQ(j["sizes"]["n"].number, complete); // an event left open has no size
    EXPECT_EQ(j["waiting_times"]["n"].number, waits); // within each run, never across two
    double binned = 0;
    for (const Json& b : j["rate"].items) binned += b["events"].number;
    EXPECT_EQ(binned, total);
    for (const char* k : {"sizes", "ekin_peak", "waiting_times"}) {
        const Json& fit = j[k]["fit"];
        EXPECT_TRUE(fit.has("fitted") && fit.has("alpha") && fit.has("alpha_err") && fit.has("x_min") &&
                    fit.has("ks") && fit.has("n_tail"))
            << k;
        EXPECT_TRUE(fit["fitted"].boolean || !fit["why"].text.empty()) << k;
    }
    for (std::size_t k = 0; k < files.size(); ++k) EXPECT_TRUE(readBytes(files[k]) == before[k]) << files[k] << " changed";

    const auto text = test::runCommand(test::grainscope() + " events" + args + " --stats");
    ASSERT_EQ(text.code, 0) << text.output;
    EXPECT_TRUE(contains(text.output, "event statistics of 3 run files, pooled: " + std::to_string(total) + " events"))
        << text.output;
    EXPECT_TRUE(contains(text.output, "power law:")) << text.output;
    EXPECT_TRUE(contains(text.output, "waiting times")) << text.output;

    // One file: its own table, too small a sample for a fit, which it says.
    const auto one = test::runCommand(test::grainscope() + " events " + file_ + " --stats");
    ASSERT_EQ(one.code, 0) << one.output;
    EXPECT_TRUE(contains(one.output, "event statistics of 1 run file: 3 events (1 left open")) << one.output;
    EXPECT_TRUE(contains(one.output, "not fitted: only 2 values: a fit needs at least 10")) << one.output;
}

TEST_F(EventsInfo, StatsNameTheBadFileAndExitTwo) {
    ASSERT_EQ(events(file_).code, 0);
    const std::string gs = test::grainscope() + " events ";
    const std::string missing = dir_ + "/nope.h5";
    auto r = test::runCommand(gs + file_ + " " + missing + " --stats");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_TRUE(contains(r.output, missing)) << r.output;

    const std::string no_table = dir_ + "/no_table.h5"; // a run file whose table was never made
    writeSyntheticRun(no_table, syntheticSeries(false));
    r = test::runCommand(gs + file_ + " " + no_table + " --stats --json");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_TRUE(contains(r.output, no_table + ": no precursor table (/events/precursors)")) << r.output;

    const std::string free_file = dir_ + "/free.h5";
    writeSyntheticRun(free_file, syntheticSeries(false), true, /*free_scene=*/true);
    r = test::runCommand(gs + free_file + " --stats");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_TRUE(contains(r.output, free_file + ": a free scene has no loading")) << r.output;

    const std::string junk = dir_ + "/junk.h5";
    { std::ofstream(junk) << "not an HDF5 file at all"; }
    r = test::runCommand(gs + junk + " --stats");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_TRUE(contains(r.output, junk)) << r.output;

    // Without --stats: one file, as before; --set is for the rebuild only.
    r = test::runCommand(gs + file_ + " " + file_ + " --dry-run");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_TRUE(contains(r.output, "several files are for --stats")) << r.output;
    r = test::runCommand(gs + file_ + " --stats --set events.threshold=0.2");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_TRUE(contains(r.output, "--set is for the rebuild")) << r.output;
    r = test::runCommand(gs + file_ + " --dry-run");
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_TRUE(contains(r.output, "identical to the online table (3 events)")) << r.output;
}

// On a recorded run (dense rows around events included) the offline rebuild equals the online
// table row by row, bit for bit; writing it back keeps it so, and info still reads the file.
TEST(EventsRecorded, RebuildOfARecordedRunIsIdenticalToTheOnlineTable) {
    const std::string dir = test::scratchDir("events_recorded");
    const std::string file = dir + "/tiny.h5";
    const auto run = test::runCommand(test::grainscope() + " run " + test::sourceDir() +
                                      "/scenes/biaxial_tiny.toml -o " + file + " --quiet");
    ASSERT_EQ(run.code, 0) << run.output;
    std::size_t online = 0;
    {
        h5::Handle f = openRunFile(file);
        const auto table = readPrecursorTable(f);
        ASSERT_TRUE(table.has_value());
        online = table->size();
    }
    const auto first = events(file);
    ASSERT_EQ(first.code, 0) << first.err;
    EXPECT_TRUE(contains(first.out, "identical to the online table (" + std::to_string(online) + " events)"))
        << first.out;
    const auto second = events(file, {}, false);
    EXPECT_TRUE(contains(second.out, "identical to the online table (" + std::to_string(online) + " events)"))
        << second.out;
    const auto info = test::runCommand(test::grainscope() + " info " + file + " --json");
    ASSERT_EQ(info.code, 0) << info.output;
    JsonParser p(info.output);
    const Json j = p.parse();
    ASSERT_TRUE(p.ok()) << p.error();
    EXPECT_EQ(j["precursors"].items.size(), online);
    EXPECT_TRUE(j["regimes"]["before_max"].has("sliding"));
}

// The averaged rule's list is a fact of the trajectory, not of the output: biaxial_tiny recorded
// with rows every 0.005, 0.01 and 0.02 and without dense rows has the same cells and the same
// events, every detector column bit for bit, online and rebuilt offline.
TEST(EventsRecorded, TheListDoesNotDependOnTheOutputCadence) {
    const std::string dir = test::scratchDir("events_cadence");
    const std::vector<std::pair<std::string, std::string>> runs = {
        {"default", ""},
        {"half", "--set output.sample_interval=0.005"},
        {"double", "--set output.sample_interval=0.02"},
        {"nodense", "--set output.dense_interval=0.01"}};
    std::vector<std::vector<Precursor>> lists;
    std::vector<std::vector<PrecursorRow>> cells;
    for (const auto& [name, sets] : runs) {
        SCOPED_TRACE(name);
        const std::string file = dir + "/" + name + ".h5";
        const auto run = test::runCommand(test::grainscope() + " run " + test::sourceDir() +
                                          "/scenes/biaxial_tiny.toml -o " + file + " --quiet " + sets);
        ASSERT_EQ(run.code, 0) << run.output;
        const RunFileReader f(file);
        const auto table = f.precursors();
        ASSERT_TRUE(table.has_value());
        lists.push_back(*table);
        cells.push_back(f.cells().value());
        const auto rebuilt = events(file, {}, /*write=*/false);
        EXPECT_TRUE(contains(rebuilt.out, "identical to the online table (" + std::to_string(table->size()) + " events)"))
            << rebuilt.out;
    }
    ASSERT_GE(lists[0].size(), 2u) << "biaxial_tiny has events at its [events] (significance 3)";
    for (std::size_t r = 1; r < runs.size(); ++r) {
        SCOPED_TRACE(runs[r].first);
        ASSERT_EQ(cells[r].size(), cells[0].size());
        for (std::size_t k = 0; k < cells[0].size(); ++k)
            ASSERT_EQ(cellRow(cells[r][k]), cellRow(cells[0][k])) << "cell " << k;
        ASSERT_EQ(lists[r].size(), lists[0].size());
        for (std::size_t k = 0; k < lists[0].size(); ++k) {
            const auto a = precursorRow(lists[r][k]), b = precursorRow(lists[0][k]);
            for (std::size_t c = 0; c < a.size(); ++c)
                EXPECT_TRUE(std::memcmp(&a[c], &b[c], sizeof(double)) == 0)
                    << "event " << k << ", " << precursorColumns()[c] << ": " << a[c] << " vs " << b[c];
        }
    }
}

} // namespace
} // namespace gs
