// grainscope step, the console (app/console/): the Session command layer in process, and the
// command line (scripts, --json, a terminal) as a user drives it.
#include "helpers.h"
#include "run_compare.h"

#include "runfile/checkpoint.h"
#include "runfile/h5.h"
#include "engine/observables.h"
#include "engine/precursors.h"
#include "runfile/recorder.h"
#include "runfile/run_file.h"
#include "runfile/run_reader.h"
#include "engine/runner.h"
#include "scene/scene_file.h"
#include "console/session.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

namespace gs {
namespace {

using test::expectSameState;

using json = nlohmann::json;
namespace fs = std::filesystem;

std::string tinyScene() { return test::sourceDir() + "/scenes/biaxial_tiny.toml"; }

CommandResult ok(Session& s, const std::string& line) {
    CommandResult r = s.execute(line);
    EXPECT_TRUE(r.ok) << line << ": " << r.error;
    return r;
}

TEST(Console, MarkRewindStepsAgainBitIdentically) {
    auto s = Session::open(tinyScene());
    ok(*s, "until phase >= 2");
    ok(*s, "run 0.7"); // into the loading, where contacts slide
    const State at_mark = s->simulation().state();
    ok(*s, "mark a");
    ok(*s, "step 3000");
    const State first = s->simulation().state();
    ASSERT_NE(first.step, at_mark.step);
    ASSERT_NE(first.particles.x, at_mark.particles.x); // the step did move the disks
    ok(*s, "rewind a");
    expectSameState(s->simulation().state(), at_mark);
    ok(*s, "step 3000");
    expectSameState(s->simulation().state(), first);
}

TEST(Console, RewindCutsTheRecordingBackToTheMark) {
    const std::string dir = test::scratchDir("console_rewind_file");
    // Straight: to the same moment without marks; the other goes further, rewinds and comes again.
    {
        auto s = Session::open(tinyScene());
        ok(*s, "until phase >= 2");
        ok(*s, "run 1.5");
        ok(*s, "save " + dir + "/straight.h5");
    }
    {
        auto s = Session::open(tinyScene());
        ok(*s, "until phase >= 2");
        ok(*s, "run 0.5");
        ok(*s, "mark m");
        ok(*s, "run 2.5"); // past the end of the other: rows, snapshots and precursors to cut
        ok(*s, "rewind m");
        ok(*s, "run 1.0");
        ok(*s, "save " + dir + "/rewound.h5");
    }
    std::vector<std::string> diffs;
    for (const std::string& d : test::runFileDifferences(dir + "/straight.h5", dir + "/rewound.h5"))
        if (d.find("steps_run") == std::string::npos) diffs.push_back(d); // the rewound one ran more steps
    EXPECT_TRUE(diffs.empty()) << diffs.size() << " differences, the first: " << diffs.front();
}

// A saved session is a run file that resume continues exactly as the session itself went on.
TEST(Console, ASavedSessionResumesAsTheSessionWentOn) {
    const std::string dir = test::scratchDir("console_save_equals");
    double t_end = 0;
    {
        auto s = Session::open(tinyScene());
        ok(*s, "until phase >= 2");
        ok(*s, "run 0.4");
        ok(*s, "save " + dir + "/resumed.h5");
        ok(*s, "run 0.6");
        t_end = s->simulation().state().time;
        ok(*s, "save " + dir + "/session.h5");
    }
    const auto r = test::runCommand(fmt::format("{} resume {}/resumed.h5 --until {:.17g} --quiet", test::grainscope(), dir,
                                                t_end));
    ASSERT_EQ(r.code, 0) << r.output;
    const auto diffs = test::runFileDifferences(dir + "/session.h5", dir + "/resumed.h5");
    EXPECT_TRUE(diffs.empty()) << diffs.size() << " differences, the first: " << diffs.front();
}

TEST(Console, UntilStopsAtTheFirstStepWhereItsConditionHolds) {
    auto s = Session::open(tinyScene());
    ok(*s, "until phase >= 2");
    ok(*s, "mark start");
    // Between two rows (sample_interval = 0.01 is ~155 steps): not the next sample.
    const double want = s->simulation().state().time + 0.123456;
    CommandResult r = ok(*s, fmt::format("until t >= {:.17g}", want));
    EXPECT_EQ(r.data["stopped"], "condition");
    const std::int64_t n = r.data["steps"];
    ASSERT_GT(n, 1);
    const double t_stop = s->simulation().state().time;
    EXPECT_GE(t_stop, want);
    EXPECT_NE(s->simulation().state().step % sampleEvery(s->simulation()), 0);
    ok(*s, "rewind start");
    ok(*s, fmt::format("step {}", n - 1));
    EXPECT_LT(s->simulation().state().time, want);

    // With max() over the run so far: a drop of M_s below 0.9 of its largest value.
    ok(*s, "rewind start");
    ok(*s, "until sliding >= 40");
    ok(*s, "mark loaded");
    r = ok(*s, "until sliding < 0.9 * max(sliding)");
    ASSERT_EQ(r.data["stopped"], "condition");
    const std::int64_t m = r.data["steps"];
    const double at = ok(*s, "get sliding").data["value"], peak = ok(*s, "get max(sliding)").data["value"];
    EXPECT_LT(at, 0.9 * peak);
    ok(*s, "rewind loaded");
    if (m > 1) ok(*s, fmt::format("step {}", m - 1));
    // One step earlier it did not hold (the maximum then is at most the final one).
    const double before = ok(*s, "get sliding").data["value"];
    const double peak_before = ok(*s, "get max(sliding)").data["value"];
    EXPECT_GE(before, 0.9 * peak_before);
}

TEST(Console, UntilPrecursorStopsAtTheFirstPrecursorOfARecordedRun) {
    const std::string file = test::sharedRun(tinyScene());
    // Where the recorded run's detector confirmed its first precursor: the same rule fed the
    // file's cells (/events/cells, the averaged rule); the watch confirms on the first step
    // past the cell's end.
    h5::silenceErrors();
    h5::Handle f = openRunFile(file);
    const auto first = h5::readDoubles(f, "events/precursors/t_start");
    ASSERT_FALSE(first.empty()) << "the tiny run has no precursor to stop at";
    const SceneParams scene = parseScene(readSceneText(f, file), file);
    ASSERT_EQ(scene.events.rule, PrecursorRule::Averaged);
    const RunFileReader reader(file);
    const auto cells = reader.cells();
    ASSERT_TRUE(cells.has_value());
    PrecursorDetector det(scene.events);
    double t_confirm = NAN;
    for (const PrecursorRow& c : *cells)
        if (std::isnan(t_confirm) && det.feed(c).kind == PrecursorEvent::Kind::Started) t_confirm = c.t + scene.events.cell / 2;
    ASSERT_FALSE(std::isnan(t_confirm));

    auto s = Session::open(tinyScene());
    const CommandResult r = ok(*s, "until precursor");
    EXPECT_EQ(r.data["stopped"], "precursor");
    EXPECT_EQ(r.data["precursor"]["index"], 0);
    EXPECT_DOUBLE_EQ(r.data["precursor"]["t_start"].get<double>(), first[0]);
    EXPECT_GE(s->simulation().state().time, t_confirm - 1e-12);
    EXPECT_LT(s->simulation().state().time, t_confirm + s->simulation().dt() + 1e-12);
    // And the next one is the file's second.
    if (first.size() > 1) {
        const CommandResult r2 = ok(*s, "until precursor");
        EXPECT_DOUBLE_EQ(r2.data["precursor"]["t_start"].get<double>(), first[1]);
    }
}

TEST(Console, SetChangesTheRateFromNowOnAndRefusesWhatMayNotChange) {
    auto s = Session::open(tinyScene());
    ok(*s, "until phase >= 2");
    ok(*s, "run 1");
    const double f_before = s->simulation().state().walls.f_applied_y;
    const double dt0 = s->simulation().dt();
    const CommandResult r = ok(*s, "set load.alpha 0.05");
    EXPECT_EQ(r.data["key"], "load.alpha");
    EXPECT_EQ(r.data["new"], "0.05");
    ok(*s, "step 100");
    // Continuous, and rising at the new rate (0.05 instead of 0.2).
    const double f_after = s->simulation().state().walls.f_applied_y;
    EXPECT_NEAR(f_after - f_before, 0.05 * 100 * dt0, 1e-9);
    ok(*s, "set integrator.steps_per_contact 60");
    EXPECT_NEAR(s->simulation().dt(), dt0 / 2, 1e-15);
    for (const char* bad : {"set packing.n 5", "set scene.type free", "set contact.kn 10", "set output.series [\"t\"]",
                            "set events.threshold 0.2", "set packing.r_max 0.1"}) {
        const CommandResult b = s->execute(bad);
        EXPECT_FALSE(b.ok) << bad;
        EXPECT_NE(b.error.find("may not change in the middle of a run"), std::string::npos) << b.error;
    }
    const CommandResult v = s->execute("set integrator.dt -1");
    EXPECT_FALSE(v.ok);
    EXPECT_NE(v.error.find("integrator"), std::string::npos) << v.error;
}

// Ctrl-C (the SIGINT handler sets the session's interrupt flag) stops an advance after a
// step; the session goes on from there.
TEST(Console, AnInterruptStopsAnAdvanceAndTheSessionGoesOn) {
    auto s = Session::open(tinyScene());
    std::thread ctrl_c([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
        s->interruptFlag().store(true);
    });
    const CommandResult r = s->execute("until failure");
    ctrl_c.join();
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_TRUE(r.interrupted);
    EXPECT_EQ(r.data["stopped"], "interrupted");
    EXPECT_FALSE(s->simulation().state().protocol.failed);
    const std::int64_t at = s->simulation().state().step;
    EXPECT_GT(at, 0);
    EXPECT_EQ(r.data["step"], at);
    const CommandResult next = ok(*s, "step 10");
    EXPECT_FALSE(next.interrupted);
    EXPECT_EQ(s->simulation().state().step, at + 10);
}

// A finished run goes on once its stop condition is moved (set, resume --set).
TEST(Console, AMovedStopConditionLetsAFinishedRunGoOn) {
    auto s = Session::open(tinyScene(), {"load.max_time=0.3"});
    CommandResult r = ok(*s, "until failure");
    ASSERT_EQ(r.data["stopped"], "end");
    const double t_done = s->simulation().state().time;
    EXPECT_FALSE(s->execute("step 10").ok); // finished
    ok(*s, "set load.max_time 0.6");
    r = ok(*s, "until failure");
    EXPECT_EQ(r.data["stopped"], "end");
    EXPECT_NEAR(s->simulation().state().time - t_done, 0.3, 0.01);

    const std::string dir = test::scratchDir("console_moved_stop");
    ok(*s, "save " + dir + "/done.h5");
    auto c = test::runCommand(test::grainscope() + " resume " + dir + "/done.h5 --quiet");
    EXPECT_EQ(c.code, 2) << c.output; // nothing to resume
    EXPECT_NE(c.output.find("--set load.stop_strain, load.max_time"), std::string::npos) << c.output;
    c = test::runCommand(test::grainscope() + " resume " + dir + "/done.h5 --quiet --set load.max_time=0.8");
    ASSERT_EQ(c.code, 0) << c.output;
    h5::silenceErrors();
    h5::Handle f = openRunFile(dir + "/done.h5");
    const auto t = h5::readDoubles(f, "series/t");
    EXPECT_NEAR(t.back() - t_done, 0.5, 0.01);
}

// Each bad command gives its own message and the session goes on.
TEST(Console, BadCommandsEachGiveTheirMessage) {
    auto s = Session::open(tinyScene());
    const std::pair<const char*, const char*> cases[] = {
        {"frobnicate", "unknown command 'frobnicate'"},
        {"step", "expected `step N`"},
        {"step -3", "N >= 1"},
        {"run x", "expected `run T`"},
        {"until", "expected `until EXPR`"},
        {"until foo >= 1", "unknown quantity 'foo'"},
        {"until sliding", "needs a comparison"},
        {"until sliding >= ", "expression ends"},
        {"until (sliding >= 1", "expected ')'"},
        {"until sqrt(ekin) > 1", "unknown function 'sqrt'"},
        {"get", "expected `get EXPR`"},
        {"view rotation", "needs the start of the loading"},
        {"view nope", "nope"},
        {"view mode", "grainscope modes"},
        {"zoom 1 1 0 0", "x1 > x0"},
        {"snap picture.jpg", "must end in .png"},
        {"snap /no/such/dir/a.png", "does not exist"},
        {"record stop", "nothing is being recorded"},
        {"rewind nowhere", "no such mark"},
        {"grain 100000", "no such disk"},
        {"contacts near 0 0", "contacts near X Y R"},
        {"goto x=1", "goto t=T"},
        {"save out.txt", "must end in .h5"},
        {"help nosuch", "no such command"},
        {"set packing.n 12", "may not change"},
    };
    for (const auto& [line, want] : cases) {
        const CommandResult r = s->execute(line);
        EXPECT_FALSE(r.ok) << line;
        EXPECT_NE(r.error.find(want), std::string::npos) << line << " -> " << r.error;
    }
    // The session goes on.
    EXPECT_TRUE(s->execute("step 10").ok);
    EXPECT_EQ(s->simulation().state().step, 10);
}

TEST(Console, WalksTheSnapshotsOfARecordedFile) {
    const std::string file = test::sharedRun(tinyScene());
    auto s = Session::open(file);
    const double t_end = s->simulation().state().time;
    CommandResult r = ok(*s, "goto t=6");
    EXPECT_NEAR(s->simulation().state().time, 6.0, 0.05);
    const std::int64_t at = s->simulation().state().step;
    r = ok(*s, "next");
    EXPECT_GT(s->simulation().state().step, at);
    // The next snapshot: the regular one at t = 7 or a dense one of the trigger before it.
    EXPECT_GT(s->simulation().state().time, 6.0);
    EXPECT_LE(s->simulation().state().time, 7.0 + 1e-6);
    r = ok(*s, "prev");
    EXPECT_EQ(s->simulation().state().step, at);
    // The run's rows up to here are the bookkeeping: max() is that of the file up to t = 6.
    const double peak = ok(*s, "get max(sliding)").data["value"];
    EXPECT_GT(peak, 0);
    // Advancing from a snapshot records a branch; the file itself is not changed.
    ok(*s, "step 50");
    EXPECT_EQ(s->simulation().state().step, at + 50);
    EXPECT_LT(s->simulation().state().time, t_end);
}

// A branch continues the past of its snapshot: `snapshots`, `series`, the walks and the
// bookkeeping see the file's snapshots and rows up to the branch point, then the branch's own
// (the workbench's timeline kept the branch's alone: 537 snapshots became 11).
TEST(Console, ABranchKeepsThePastOfItsSnapshot) {
    const std::string file = test::sharedRun(tinyScene());
    auto s = Session::open(file);
    const json all = ok(*s, "snapshots").data["snapshots"];
    const double t_at = ok(*s, "goto t=6").data["t"];
    const std::int64_t at = s->simulation().state().step;
    std::size_t file_upto = 0, file_rows_upto = 0;
    for (const json& e : all) file_upto += e["step"].get<std::int64_t>() <= at;
    {
        const RunFileReader f(file);
        const auto t = f.requiredColumn("t"), dense = f.requiredColumn("dense");
        for (std::size_t k = 0; k < t.size(); ++k) file_rows_upto += dense[k] == 0 && t[k] < t_at - 1e-12;
    }
    const double peak_file = ok(*s, "get max(sliding)").data["value"];
    ok(*s, "run 2.5"); // the branch: past a snapshot of its own (snapshot_interval 1)
    const json after = ok(*s, "snapshots").data["snapshots"];
    ASSERT_GT(after.size(), file_upto);
    for (std::size_t k = 0; k < file_upto; ++k) {
        EXPECT_EQ(after[k]["step"], all[k]["step"]);
        EXPECT_EQ(after[k]["branch"], 0);
    }
    for (std::size_t k = file_upto; k < after.size(); ++k) {
        EXPECT_GT(after[k]["step"].get<std::int64_t>(), at);
        EXPECT_EQ(after[k]["branch"], 1);
    }
    // The rows: the file's before the branch point, then the branch's.
    const CommandResult series = ok(*s, "series t");
    const auto ts = series.data["columns"]["t"].get<std::vector<double>>();
    EXPECT_GT(ts.size(), file_rows_upto);
    EXPECT_TRUE(std::is_sorted(ts.begin(), ts.end()));
    EXPECT_LE(ts.back(), s->simulation().state().time);
    EXPECT_GT(ts.back(), t_at + 2.0); // the branch's rows
    EXPECT_GE(ok(*s, "get max(sliding)").data["value"].get<double>(), peak_file);
    // Back to a snapshot of the file before the branch point, and forward to the branch's own.
    const json& early = all[1];
    ok(*s, fmt::format("goto step={}", early["step"].get<std::int64_t>()));
    EXPECT_EQ(s->simulation().state().step, early["step"].get<std::int64_t>());
    const json& own = after.back();
    const CommandResult g = ok(*s, fmt::format("goto step={}", own["step"].get<std::int64_t>()));
    EXPECT_EQ(g.data["branch"], 1);
    EXPECT_EQ(s->simulation().state().step, own["step"].get<std::int64_t>());
    // The loading's start (in the file, not the branch) still gives the strain and the reference.
    EXPECT_EQ(g.data["phase"], "loading");
    EXPECT_GT(g.data["strain"].get<double>(), 0);
    EXPECT_GE(ok(*s, "get max(sliding)").data["value"].get<double>(), peak_file);
    EXPECT_TRUE(ok(*s, "events").data.contains("loading_start"));
}

// pick: the disk under a point, or the one whose edge is nearest (the workbench's click).
TEST(Console, PickFindsTheDiskUnderAPointOrTheNearestEdge) {
    auto s = Session::open(tinyScene());
    ok(*s, "step 10");
    const Particles& p = s->simulation().state().particles;
    for (Index k : {Index(0), Index(17), p.size() - 1}) {
        // A point inside disk k, off its centre.
        const double x = p.x[k] + 0.3 * p.r[k], y = p.y[k] - 0.2 * p.r[k];
        const CommandResult r = ok(*s, fmt::format("pick {:.17g} {:.17g}", x, y));
        EXPECT_EQ(r.data["id"].get<long long>(), p.id[k]);
        EXPECT_TRUE(r.data["pick"]["inside"].get<bool>());
        EXPECT_EQ(r.data["pick"]["gap"].get<double>(), 0.0);
        EXPECT_NE(r.text.find(fmt::format("inside disk {}", p.id[k])), std::string::npos) << r.text;
        EXPECT_NE(r.text.find(fmt::format("disk {}: x = (", p.id[k])), std::string::npos) << r.text; // grain's text
    }
    // Outside the packing: the disk whose edge is nearest, found here by brute force.
    const double x = -0.5, y = 0.25;
    Index best = 0;
    for (Index k = 0; k < p.size(); ++k)
        if (std::hypot(p.x[k] - x, p.y[k] - y) - p.r[k] < std::hypot(p.x[best] - x, p.y[best] - y) - p.r[best]) best = k;
    const CommandResult r = ok(*s, "pick -0.5 0.25");
    EXPECT_EQ(r.data["id"].get<long long>(), p.id[best]);
    EXPECT_FALSE(r.data["pick"]["inside"].get<bool>());
    EXPECT_NEAR(r.data["pick"]["gap"].get<double>(), std::hypot(p.x[best] - x, p.y[best] - y) - p.r[best], 1e-15);
    const CommandResult bad = s->execute("pick 0.1");
    EXPECT_FALSE(bad.ok);
    EXPECT_EQ(bad.error, "pick: expected `pick X Y` (a point of the packing, y up)");
}

// series: the regular rows of the recording so far, as /series of the saved file has them.
TEST(Console, SeriesGivesTheRegularRowsOfTheRecording) {
    const std::string dir = test::scratchDir("console_series");
    auto s = Session::open(tinyScene());
    ok(*s, "run 2.345");
    const CommandResult r = ok(*s, "series t sliding");
    ok(*s, "save " + dir + "/run.h5");
    const h5::Handle f = h5::openFile(dir + "/run.h5", false);
    const auto t = h5::readDoubles(f, "series/t"), dense = h5::readDoubles(f, "series/dense"),
               sliding = h5::readDoubles(f, "series/sliding");
    std::vector<double> want_t, want_sliding;
    for (std::size_t k = 0; k < t.size(); ++k)
        if (dense[k] == 0 && t[k] <= s->simulation().state().time) want_t.push_back(t[k]), want_sliding.push_back(sliding[k]);
    ASSERT_GT(want_t.size(), 200u);
    EXPECT_EQ(r.data["rows"].get<std::size_t>(), want_t.size());
    EXPECT_EQ(r.data["columns"]["t"].get<std::vector<double>>(), want_t);
    EXPECT_EQ(r.data["columns"]["sliding"].get<std::vector<double>>(), want_sliding);
    const CommandResult bad = s->execute("series t nonsense");
    EXPECT_FALSE(bad.ok);
    EXPECT_EQ(bad.error.rfind("series nonsense: no such column; the columns: t, step, ", 0), 0u) << bad.error;
}

// snapshots: what goto walks, by step.
TEST(Console, SnapshotsListsWhatGotoWalks) {
    auto s = Session::open(test::sharedRun(tinyScene()));
    const CommandResult r = ok(*s, "snapshots");
    const json& list = r.data["snapshots"];
    ASSERT_GE(list.size(), 5u);
    EXPECT_EQ(r.data["last_stop"], "done"); // the shared run went to its end: its last snapshot is the end
    for (std::size_t k = 1; k < list.size(); ++k)
        EXPECT_LT(list[k - 1]["step"].get<long long>(), list[k]["step"].get<long long>());
    const json& third = list[2];
    const CommandResult g = ok(*s, fmt::format("goto t={:.17g}", third["t"].get<double>()));
    EXPECT_EQ(g.data["snapshot"], third["name"]);
    EXPECT_EQ(s->simulation().state().step, third["step"].get<long long>());
}

// set alone: what may change and the value each has now.
TEST(Console, SetAloneGivesTheValueOfEveryChangeableKey) {
    auto s = Session::open(tinyScene());
    EXPECT_EQ(ok(*s, "set").data["values"]["load.alpha"], "0.2");
    ok(*s, "set load.alpha 0.35");
    const CommandResult r = ok(*s, "set");
    EXPECT_EQ(r.data["values"]["load.alpha"], "0.35");
    EXPECT_EQ(r.data["values"]["output.sample_interval"], "0.01");
}

// --- the command line -------------------------------------------------------------------

std::string writeScript(const std::string& dir, const std::string& name, const std::string& text) {
    const std::string path = dir + "/" + name;
    std::ofstream(path) << text;
    return path;
}

TEST(ConsoleCli, JsonHasTheDocumentedFieldsOfEveryCommand) {
    const std::string dir = test::scratchDir("console_json");
    const std::string script = writeScript(dir, "all.gs",
                                           "help\n"
                                           "step 20\n"
                                           "until phase >= 2\n"
                                           "run 0.3\n"
                                           "show\n"
                                           "get sliding / max(sliding)\n"
                                           "events\n"
                                           "contacts near 0.35 0.35 0.05\n"
                                           "grain 7\n"
                                           "set render.size 320x240\n"
                                           "view forces\n"
                                           "zoom 0.1 0.1 0.5 0.5\n"
                                           "snap " + dir + "/a.png\n"
                                           "zoom off\n"
                                           "record " + dir + "/m.mp4 every 200\n"
                                           "mark m\n"
                                           "step 1000\n"
                                           "record stop\n"
                                           "rewind m\n"
                                           "save " + dir + "/s.h5\n"
                                           "goto t=5\n"
                                           "until failure\n"
                                           "bogus\n"
                                           "quit\n");
    const auto r = test::runCommand("(" + test::grainscope() + " step " + tinyScene() + " --json --keep-going --script " +
                                    script + " 2>/dev/null)");
    EXPECT_EQ(r.code, 2) << r.output; // bogus failed, the rest ran (--keep-going)
    std::istringstream in(r.output);
    std::map<std::string, json> by;
    int lines = 0;
    for (std::string line; std::getline(in, line);) {
        json j;
        ASSERT_NO_THROW(j = json::parse(line)) << line;
        ASSERT_TRUE(j.contains("command") && j.contains("ok")) << line;
        by[j["command"].get<std::string>() + (j["command"] == "record" && j.contains("frames") ? "-stop" : "")] = j;
        ++lines;
    }
    EXPECT_EQ(lines, 24);
    auto has = [&](const std::string& cmd, std::initializer_list<const char*> fields) {
        ASSERT_TRUE(by.count(cmd)) << cmd;
        EXPECT_TRUE(by[cmd]["ok"].get<bool>() || cmd == "bogus") << cmd << ": " << by[cmd].dump();
        for (const char* f : fields) EXPECT_TRUE(by[cmd].contains(f)) << cmd << " lacks " << f << ": " << by[cmd].dump();
    };
    has("help", {"commands", "text"});
    has("step", {"steps", "t", "step", "phase", "f_over_f0", "strain", "stopped", "wall_s", "dt"});
    has("until", {"steps", "t", "step", "stopped"});
    has("run", {"steps", "t", "stopped"});
    has("show", {"values", "t", "step", "phase"});
    EXPECT_EQ(by["show"]["values"].size(), sampleNames().size());
    has("get", {"expression", "value", "t", "step"});
    has("events", {"precursors"});
    has("contacts", {"contacts", "count"});
    has("grain", {"id", "x", "y", "vx", "vy", "omega", "r", "ke", "contacts"});
    has("set", {"key", "old", "new"});
    has("view", {"view"});
    has("zoom", {"zoom"});
    has("snap", {"file", "view", "width", "height"});
    EXPECT_EQ(by["snap"]["width"], 320);
    has("record", {"file", "view", "every_steps"});
    has("record-stop", {"file", "frames"});
    EXPECT_EQ(by["record-stop"]["frames"], 6); // the first and one every 200 steps of 1000
    has("mark", {"name", "t", "step"});
    has("rewind", {"name", "t", "step"});
    has("save", {"file", "t"});
    has("goto", {"snapshot", "snapshots", "t", "step"});
    EXPECT_EQ(by["until"]["stopped"], "failure"); // the last until
    ASSERT_TRUE(by.count("bogus"));
    EXPECT_FALSE(by["bogus"]["ok"].get<bool>());
    EXPECT_TRUE(by["bogus"].contains("error"));
    EXPECT_EQ(by["bogus"]["line"], 23);
    EXPECT_TRUE(fs::exists(dir + "/a.png"));
    EXPECT_TRUE(fs::exists(dir + "/m.mp4"));
}

TEST(ConsoleCli, AScriptStopsAtItsFirstBadLineWithItsNumber) {
    const std::string dir = test::scratchDir("console_script_error");
    const std::string script = writeScript(dir, "bad.gs", "# a comment\nstep 10\nuntil nosuch > 1\nsave " + dir +
                                                              "/never.h5\n");
    auto r = test::runCommand(test::grainscope() + " step " + tinyScene() + " --script " + script);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("bad.gs:3: until: unknown quantity 'nosuch'"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir + "/never.h5")); // line 4 did not run
    // --keep-going runs on, and still says that a line failed.
    r = test::runCommand(test::grainscope() + " step " + tinyScene() + " --keep-going --script " + script);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_TRUE(fs::exists(dir + "/never.h5"));
    // Piped standard input is a script too.
    r = test::runCommand("printf 'step 5\\nnope\\nstep 5\\n' | " + test::grainscope() + " step " + tinyScene());
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("stdin:2: unknown command 'nope'"), std::string::npos) << r.output;
    // A target that is neither.
    r = test::runCommand(test::grainscope() + " step /no/such/scene.toml");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("no such file"), std::string::npos) << r.output;
}

TEST(ConsoleCli, SavedRunResumesAndResumeSetChangesTheTimeStep) {
    const std::string dir = test::scratchDir("console_save_resume");
    const std::string script = writeScript(dir, "s.gs", "until phase >= 2\nrun 0.5\nsave " + dir + "/s.h5\n");
    auto r = test::runCommand(test::grainscope() + " step " + tinyScene() + " --script " + script);
    ASSERT_EQ(r.code, 0) << r.output;
    r = test::runCommand(test::grainscope() + " resume " + dir + "/s.h5 --until 6 --quiet --set integrator.dt=2e-5 "
                                              "--set load.alpha=0.1 --set neighbor.adaptive=false --set neighbor.skin=0.2");
    ASSERT_EQ(r.code, 0) << r.output;
    h5::silenceErrors();
    h5::Handle f = openRunFile(dir + "/s.h5");
    const SceneParams scene = parseScene(readSceneText(f, dir + "/s.h5"), "s");
    EXPECT_EQ(scene.integrator.dt, 2e-5);
    EXPECT_EQ(scene.load.alpha, 0.1);
    EXPECT_FALSE(scene.neighbor.adaptive);
    EXPECT_EQ(scene.neighbor.skin, 0.2);
    // The engine took the new skin: the list at the end is one of the fixed 0.2 r_max.
    const State st = readCheckpoint(f);
    EXPECT_EQ(st.pairs.skin, 0.2 * *std::max_element(st.particles.r.begin(), st.particles.r.end()));
    const auto t = h5::readDoubles(f, "series/t"), fy = h5::readDoubles(f, "series/f_y"),
               dense = h5::readDoubles(f, "series/dense");
    // f_y has no jump where the rate changed (t ~ 5.5): between regular rows it rises at most
    // at the old rate 0.2, and at the end at the new one, 0.1.
    std::vector<double> rt, rf;
    for (std::size_t k = 0; k < t.size(); ++k)
        if (dense[k] == 0 && t[k] > 5.2) {
            rt.push_back(t[k]);
            rf.push_back(fy[k]);
        }
    ASSERT_GT(rt.size(), 20u);
    double worst = 0;
    for (std::size_t k = 1; k < rt.size(); ++k) worst = std::max(worst, (rf[k] - rf[k - 1]) / (rt[k] - rt[k - 1]));
    EXPECT_LT(worst, 0.2 * 1.01);
    const std::size_t e = rt.size() - 1;
    EXPECT_NEAR((rf[e] - rf[e - 10]) / (rt[e] - rt[e - 10]), 0.1, 1e-6);
    // What may not change is refused, exit 2.
    r = test::runCommand(test::grainscope() + " resume " + dir + "/s.h5 --set packing.n=7");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("packing.n: may not change in the middle of a run"), std::string::npos) << r.output;
}

TEST(ConsoleCli, ATerminalSessionShowsThePromptTakesALineAndQuits) {
    if (test::runCommand("command -v script").code != 0) GTEST_SKIP() << "script(1) (util-linux) is not installed";
    const std::string dir = test::scratchDir("console_tty");
    // script(1) gives the console a pseudo-terminal: the prompt and libedit, not the batch reader.
    // Lines typed ahead wait in the terminal until the prompt reads them.
    const auto r = test::runCommand("cd " + dir + " && printf 'get step\\rquit\\r' | "
                                    "HOME=" + dir + " script -qfec '" + test::grainscope() + " step " + tinyScene() +
                                    "' /dev/null");
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("grainscope> "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("step = 0"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("bye"), std::string::npos) << r.output;
    EXPECT_TRUE(fs::exists(dir + "/.grainscope_history")); // the line went into the history
}

} // namespace
} // namespace gs
