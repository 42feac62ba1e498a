// The surface a user touches first: every command that writes follows one overwrite rule, and
// each mistake is answered with its real cause (the cases of docs/surface.md, before and after).
#include "film/frames.h"
#include "helpers.h"
#include "runfile/run_reader.h"
#include "scene/scene_file.h"
#include "render/movie.h"
#include "render/views.h"
#include "runfile/h5.h"
#include "runfile/version.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <fstream>
#include <sstream>
#include <string>

namespace gs {
namespace {

namespace fs = std::filesystem;

const std::string kGs = test::grainscope();
std::string scene(const char* name) { return test::sourceDir() + "/scenes/" + name; }

std::string readAll(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

std::string firstLine(const std::string& text) {
    std::size_t a = text.find_first_not_of("\n");
    if (a == std::string::npos) return {};
    return text.substr(a, text.find('\n', a) - a);
}

class Surface : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = test::scratchDir("surface");
        tiny_ = dir_ + "/tiny.h5";
        fs::copy_file(test::sharedRun(scene("biaxial_tiny.toml")), tiny_);
        std::ofstream(dir_ + "/afile") << "x";
        fs::create_directories(dir_ + "/adir");
    }
    std::string dir_, tiny_;
};

struct Case {
    std::string args;     // after `grainscope`
    int code;             // expected exit code
    std::string says;     // expected in the first line of the output
    std::string not_says; // must not be anywhere in the output ("" for none)
};

// Each case of the tester's list: the exit code, and a first line that names the real cause.
TEST_F(Surface, MistakesAreAnsweredWithTheirRealCause) {
    const std::string T = scene("biaxial_tiny.toml");
    {
        std::ofstream trunc(dir_ + "/trunc.h5", std::ios::binary);
        trunc << readAll(tiny_).substr(0, 3000);
    }
    std::ofstream(dir_ + "/text.h5") << "hello\n";
    const std::string d = dir_;
    const Case cases[] = {
        {"simulate " + T, 2, "simulate is not a command; the commands are: run, resume", "A subcommand is required"},
        {"rnu " + T, 2, "(did you mean `run`?)", ""},
        {"run " + T + " --untill 1 -o " + d + "/a.h5", 2, "--untill is not an option of `run` (did you mean --until?)",
         "were not expected"},
        {"run " + T + " --checkpoint-every 0 -o " + d + "/a.h5", 2, "expected a number of seconds > 0", "179769"},
        {"render " + tiny_ + " --time nan -o " + d + "/x.png", 2, "--time nan: expected a finite run time", ""},
        {"render " + tiny_ + " --load inf -o " + d + "/x.png", 2, "--load inf: expected a finite load", ""},
        {"plot " + tiny_ + " --figure precursor --event -1 -o " + d + "/p.png", 2, "--event -1 is out of range", "needs --event"},
        {"run " + T + " -o " + d + "/adir -q", 2, "adir: that is a directory; give a file name", "the file exists"},
        {"run " + T + " -o " + d + "/afile/x.h5 -q", 2, "afile is a file, not a directory", "does not exist"},
        {"movie " + tiny_ + " --preset turbo -o " + d + "/m.mp4 -q", 2, "--preset: turbo not in {ultrafast", "x264 ["},
        {"tradeoff --quick --scenes " + test::sourceDir() + "/scenes -o " + d + "/afile", 2,
         "that is a file; the study needs a directory", "filesystem error"},
        {"info " + d + "/trunc.h5", 2, "trunc.h5 is truncated: 3000 bytes long where its HDF5 structure says", "sblock"},
        {"step " + d + "/trunc.h5", 2, d + "/trunc.h5 is truncated", "for writing"},
        {"run " + tiny_ + " -o " + d + "/b.h5 -q", 2, "is a run file (HDF5), not a scene (TOML): `grainscope resume",
         "TOML syntax error"},
        {"workbench " + d + "/text.h5", 2, "text.h5 is not a run file: it is not an HDF5 file", "TOML syntax error"},
        {"run " + T + " --until -5 -o " + d + "/c.h5 -q", 2, "--until -5: a run starts at t = 0", ""},
        {"render " + tiny_ + " --time 5 --zoom 10,10,11,11 -o " + d + "/z.png", 2,
         "--zoom 10,10,11,11: the rectangle holds no disk", ""},
        {"render " + tiny_ + " --time 1 --view rotation -o " + d + "/r.png", 2,
         "--view rotation: snapshot step 15500 (t = 0.996819) is not in the loading", ""},
        {"render " + tiny_ + " --time 1 --view displacement -o " + d + "/r.png", 2, "is not in the loading", ""},
    };
    for (const Case& c : cases) {
        const auto r = test::runCommand(kGs + " " + c.args + " </dev/null");
        EXPECT_EQ(r.code, c.code) << c.args << "\n" << r.output;
        EXPECT_NE(firstLine(r.output).find(c.says), std::string::npos) << c.args << "\n" << r.output;
        if (!c.not_says.empty()) EXPECT_EQ(r.output.find(c.not_says), std::string::npos) << c.args << "\n" << r.output;
    }
    for (const char* made : {"a.h5", "b.h5", "c.h5", "x.png", "z.png", "r.png", "m.mp4", "p.png"})
        EXPECT_FALSE(fs::exists(d + "/" + made)) << made << ": a refused command writes nothing";
    // The console: a key that does not exist is not "not changeable".
    const auto set = test::runCommand("echo 'set nosuch.key 3' | " + kGs + " step " + T);
    EXPECT_EQ(set.code, 2) << set.output;
    EXPECT_NE(set.output.find("set nosuch.key: there is no such scene key"), std::string::npos) << set.output;
    EXPECT_EQ(set.output.find("not a changeable parameter"), std::string::npos) << set.output;
}

TEST_F(Surface, VersionAndTopLevelHelp) {
    const auto v = test::runCommand(kGs + " --version");
    EXPECT_EQ(v.code, 0) << v.output;
    EXPECT_EQ(firstLine(v.output), fmt::format("grainscope {} (commit {})", grainscopeVersion(), gitCommit()));
    const auto h = test::runCommand(kGs + " --help");
    EXPECT_EQ(h.code, 0);
    EXPECT_NE(h.output.find("Start here"), std::string::npos) << h.output;
    EXPECT_NE(h.output.find("scenes/biaxial_tiny.toml"), std::string::npos) << h.output;
    EXPECT_NE(h.output.find("--version"), std::string::npos) << h.output;
}

// render, movie, plot and export keep a file that exists unless --force (the rule of run and
// the console's save); the refusal writes nothing, --force replaces.
TEST_F(Surface, EveryCommandThatWritesRefusesToOverwriteWithoutForce) {
    const std::string mine = "my own file\n";
    struct Writer {
        std::string args; // with {out}
        std::string out;  // the file in the way
    } writers[] = {
        {"render " + tiny_ + " --time 5 -o {out}", dir_ + "/exists.png"},
        {"movie " + tiny_ + " --from 5 --to 7 -q -o {out}", dir_ + "/exists.mp4"},
        {"plot " + tiny_ + " --figure stress-strain -o {out}", dir_ + "/exists.svg"},
        {"export " + tiny_ + " -q --csv " + dir_ + "/csv", dir_ + "/csv/series.csv"},
        {"export " + tiny_ + " -q --vtk " + dir_ + "/vtk", dir_ + "/vtk/run.pvd"},
        {"export " + tiny_ + " -q --lammps-dump {out}", dir_ + "/dump.lammpstrj"},
        {"export " + tiny_ + " -q --lammps-data {out}", dir_ + "/packing.data"},
        {"run " + scene("biaxial_tiny.toml") + " -q -o {out}", dir_ + "/exists.h5"},
    };
    for (const Writer& w : writers) {
        fs::create_directories(fs::path(w.out).parent_path());
        std::ofstream(w.out) << mine;
        std::string args = w.args;
        if (const auto at = args.find("{out}"); at != std::string::npos) args.replace(at, 5, w.out);
        const auto refused = test::runCommand(kGs + " " + args);
        EXPECT_EQ(refused.code, 2) << args << "\n" << refused.output;
        EXPECT_NE(refused.output.find("pass --force"), std::string::npos) << args << "\n" << refused.output;
        EXPECT_EQ(readAll(w.out), mine) << args << ": the refusal left the file as it was";
        const auto forced = test::runCommand(kGs + " " + args + " --force");
        EXPECT_EQ(forced.code, 0) << args << " --force\n" << forced.output;
        EXPECT_NE(readAll(w.out), mine) << args << " --force replaced it";
    }
    // A run's films are its outputs too.
    std::ofstream(dir_ + "/filmed-ke.mp4") << mine;
    const auto film = test::runCommand(kGs + " run " + scene("biaxial_tiny.toml") + " -q -o " + dir_ +
                                       "/filmed.h5 --set 'render.views=[\"ke\"]' --set render.interval=0.1");
    EXPECT_EQ(film.code, 2) << film.output;
    EXPECT_NE(film.output.find("filmed-ke.mp4: the file exists"), std::string::npos) << film.output;
    EXPECT_FALSE(fs::exists(dir_ + "/filmed.h5"));
}

// A refused resume leaves the file exactly as it was: its bytes and its modification time.
TEST_F(Surface, ARefusedResumeLeavesTheFileUntouched) {
    struct stat before {};
    ASSERT_EQ(stat(tiny_.c_str(), &before), 0);
    const std::string bytes = readAll(tiny_);
    for (const char* extra : {"", " --until 3", " --set nosuch.key=1"}) {
        const auto r = test::runCommand(kGs + " resume " + tiny_ + extra + " -q");
        EXPECT_EQ(r.code, 2) << extra << "\n" << r.output;
        struct stat after {};
        ASSERT_EQ(stat(tiny_.c_str(), &after), 0);
        EXPECT_EQ(after.st_mtim.tv_sec, before.st_mtim.tv_sec) << extra;
        EXPECT_EQ(after.st_mtim.tv_nsec, before.st_mtim.tv_nsec) << extra;
        EXPECT_TRUE(readAll(tiny_) == bytes) << extra << ": the file changed";
    }
}

// A segment killed on its way to --until U resumes to U (and says so), not to the scene's end;
// `info` shows the target; a segment that got there leaves no target behind. A film killed
// with its run plays up to the kill (fragmented MP4).
TEST_F(Surface, AKilledSegmentResumesToItsOwnTarget) {
    const std::string file = dir_ + "/killed.h5";
    // Killed (SIGKILL: no clean-up at all) once its film has a few frames.
    const std::string mp4 = dir_ + "/killed-ke.mp4";
    const auto r = test::runCommand(
        "(" + kGs + " run " + scene("biaxial_tiny.toml") + " -q -o " + file +
        " --until 10 --checkpoint-every 0.3 --set 'render.views=[\"ke\"]' --set render.interval=0.02 & pid=$!; "
        "for k in $(seq 1 3000); do [ $(stat -c %s " + mp4 + " 2>/dev/null || echo 0) -gt 150000 ] && break; "
        "kill -0 $pid 2>/dev/null || break; sleep 0.1; done; kill -9 $pid; wait $pid; echo \"exit $?\")");
    ASSERT_NE(r.output.find("exit 137"), std::string::npos) << "the run ended before the kill\n" << r.output;
    const auto info = test::runCommand(kGs + " info " + file);
    EXPECT_NE(info.output.find("the last segment was going to --until 10 and stopped short"), std::string::npos)
        << info.output;
    const auto json = test::runCommand(kGs + " info --json " + file);
    EXPECT_NE(json.output.find("\"segment_until\": 10"), std::string::npos) << json.output;
    const auto resumed = test::runCommand(kGs + " resume " + file + " --set render.views=[]");
    EXPECT_EQ(resumed.code, 0) << resumed.output;
    EXPECT_NE(resumed.output.find("the interrupted segment was going to --until 10: resuming to it"), std::string::npos)
        << resumed.output;
    // The film up to the kill, mended by the resume if the kill cut a frame, plays to its end.
    EXPECT_GT(render::probeMovie(mp4).frames, 0) << mp4 << " does not play";
    const auto after = test::runCommand(kGs + " info --json " + file);
    EXPECT_NE(after.output.find("\"last_stop\": \"until\""), std::string::npos) << after.output;
    EXPECT_NE(after.output.find("\"segment_until\": null"), std::string::npos) << after.output;
    // The next resume goes to the end, as after any --until that was reached.
    const auto end = test::runCommand(kGs + " resume " + file + " -q");
    EXPECT_EQ(end.code, 0) << end.output;
    EXPECT_NE(test::runCommand(kGs + " info --json " + file).output.find("\"last_stop\": \"done\""), std::string::npos);
}

// A large run says what it sets up, phase by phase, before its first progress line.
TEST_F(Surface, ALargeRunSaysWhatItSetsUp) {
    const auto r = test::runCommand(kGs + " run " + scene("biaxial_small.toml") + " -o " + dir_ +
                                    "/large.h5 --set packing.n=100000 --set 'render.views=[]' --until 1e-6");
    ASSERT_EQ(r.code, 0) << r.output;
    std::size_t at = 0;
    for (const char* stage : {"setting up biaxial_small: placing 100000 disks ...", "... done in",
                              "starting the engine: neighbour lists and the first forces ...", "... done in",
                              "recording the first row and checkpoint ...", "... done in"}) {
        at = r.output.find(stage, at);
        ASSERT_NE(at, std::string::npos) << stage << " (in this order)\n" << r.output;
    }
    // A small one does not.
    const auto small = test::runCommand(kGs + " run " + scene("biaxial_tiny.toml") + " -o " + dir_ + "/small.h5 --until 0.01");
    EXPECT_EQ(small.output.find("setting up"), std::string::npos) << small.output;
}

// Movies say how many frames they will have before the first; --every puts them on a uniform
// grid of run time (nearest snapshots, or --rebuild: stepped from the snapshot before).
TEST_F(Surface, MoviesAnnounceTheirFramesAndTakeAUniformGrid) {
    auto r = test::runCommand(kGs + " movie " + tiny_ + " --from 5 --to 9 --every 0.1 -o " + dir_ + "/grid.mp4");
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(firstLine(r.output).find("grainscope: " + tiny_ + ": 41 frames (t = "), 0u) << r.output;
    EXPECT_NE(firstLine(r.output).find("every 0.1 of run time, each the nearest of"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("ETA"), std::string::npos) << r.output;
    EXPECT_EQ(render::probeMovie(dir_ + "/grid.mp4").frames, 41);
    r = test::runCommand(kGs + " movie " + tiny_ + " --from 8 --to 8.5 --every 0.05 --rebuild -q -o " + dir_ + "/reb.mp4");
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(render::probeMovie(dir_ + "/reb.mp4").frames, 11);
    // One a snapshot: the film's changing pace is said.
    r = test::runCommand(kGs + " movie " + tiny_ + " -o " + dir_ + "/all.mp4");
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(firstLine(r.output).find("so the film's pace changes"), std::string::npos) << r.output;
    const int announced = std::atoi(firstLine(r.output).substr(firstLine(r.output).find(": ", 12) + 2).c_str());
    EXPECT_EQ(render::probeMovie(dir_ + "/all.mp4").frames, announced) << r.output;
    for (const char* bad : {"--every 0", "--every -1", "--every nan", "--rebuild", "--event 0 --every 0.1"}) {
        r = test::runCommand(kGs + " movie " + tiny_ + " " + bad + " -o " + dir_ + "/bad.mp4");
        EXPECT_EQ(r.code, 2) << bad << "\n" << r.output;
    }
    EXPECT_FALSE(fs::exists(dir_ + "/bad.mp4"));
}

// Batch stills: every view of one moment, one view of every snapshot in a range.
TEST_F(Surface, BatchStills) {
    auto r = test::runCommand(kGs + " render " + tiny_ + " --load 1.8 --view all -o " + dir_ + "/views");
    ASSERT_EQ(r.code, 0) << r.output;
    for (render::View v : render::kAllViews)
        EXPECT_TRUE(fs::exists(dir_ + "/views/" + std::string(render::viewName(v)) + ".png")) << render::viewName(v);
    r = test::runCommand(kGs + " render " + tiny_ + " --load 1.8 --view all -o " + dir_ + "/views");
    EXPECT_EQ(r.code, 2) << "the same again overwrites: refused without --force\n" << r.output;
    r = test::runCommand(kGs + " render " + tiny_ + " --each-snapshot --view sliding --from 3 --to 9 -o " + dir_ + "/each");
    ASSERT_EQ(r.code, 0) << r.output;
    std::size_t expected = 0;
    {
        h5::Handle f = h5::openFile(tiny_, false);
        for (const std::string& name : h5::children(h5::openGroup(f, "snapshots"))) {
            const double t = h5::getAttrDouble(h5::openGroup(f, "snapshots/" + name), "t");
            expected += t >= 3 && t <= 9;
        }
    }
    std::size_t written = 0;
    for (const auto& e : fs::directory_iterator(dir_ + "/each")) written += e.path().extension() == ".png";
    EXPECT_GT(expected, 5u);
    EXPECT_EQ(written, expected);
    r = test::runCommand(kGs + " render " + tiny_ + " --each-snapshot --time 5 -o " + dir_ + "/each2");
    EXPECT_EQ(r.code, 2) << r.output;
    r = test::runCommand(kGs + " render " + tiny_ + " --view all --time 5 -o " + dir_ + "/one.png");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("give a directory"), std::string::npos) << r.output;
}

// The status view of a still (and of a film's first frame) rings the contacts whose status
// changed since the snapshot before, not every contact; with no earlier snapshot, none.
TEST_F(Surface, StatusComparesWithTheSnapshotBefore) {
    h5::silenceErrors();
    const RunFileReader f(tiny_);
    const SceneParams sc = parseStoredScene(f.sceneText(), tiny_);
    std::vector<SnapshotInfo> snaps = f.snapshots();
    std::sort(snaps.begin(), snaps.end(), [](const SnapshotInfo& a, const SnapshotInfo& b) { return a.t < b.t; });
    ASSERT_GT(snaps.size(), 4u);
    render::FrameNeeds needs;
    needs.changed = true;
    for (std::size_t k : {std::size_t{0}, snaps.size() / 2, snaps.size() - 1}) {
        const SnapshotData d = f.snapshot(snaps[k]);
        FrameContext ctx = contextFromFile(f, sc, d.t);
        seedPreviousStatus(ctx, f, sc, d.t);
        const render::Frame frame = buildFrame(d, sc, needs, ctx);
        std::size_t changed = 0;
        for (const auto& c : frame.contacts) changed += c.changed;
        if (k == 0) {
            EXPECT_EQ(changed, 0u) << "the first snapshot has nothing before it";
            EXPECT_TRUE(std::isnan(frame.changed_since));
            continue;
        }
        // By hand: the pairs of the snapshot before and their status.
        const SnapshotData prev = f.snapshot(snaps[k - 1]);
        std::map<std::pair<std::int64_t, std::int64_t>, std::int64_t> before;
        for (std::size_t c = 0; c < prev.contact_status.size(); ++c)
            before[{prev.contact_ij[2 * c], prev.contact_ij[2 * c + 1]}] = prev.contact_status[c];
        std::size_t expected = 0;
        for (std::size_t c = 0; c < d.contact_status.size(); ++c) {
            const auto it = before.find({d.contact_ij[2 * c], d.contact_ij[2 * c + 1]});
            expected += it == before.end() || it->second != d.contact_status[c];
        }
        EXPECT_EQ(changed, expected) << "snapshot " << k;
        EXPECT_LT(changed, frame.contacts.size()) << "snapshot " << k << ": not every contact";
        EXPECT_EQ(frame.changed_since, prev.t);
    }
}

// A 64x48 film of `frames` frames: each its own pattern, or all of one grey `fill` (a tiny
// mdat, so that half the file holds no whole moov).
void writeFilm(const std::string& path, int frames, const render::MovieSettings& ms, int fill = -1) {
    render::MovieWriter w(path, 64, 48, ms);
    render::Image img;
    img.w = 64, img.h = 48;
    img.rgba.assign(64 * 48 * 4, 0);
    for (int k = 0; k < frames; ++k) {
        for (std::size_t p = 0; p < img.rgba.size(); ++p)
            img.rgba[p] = static_cast<std::uint8_t>(fill >= 0 ? fill : (p * 7 + k * 13) & 255);
        w.add(img);
    }
    w.finish();
}

// A fragmented film cut at any byte is mended to its last whole frame: it then decodes without
// error, with as many frames as whole fragments were left; a whole one is left as it is.
TEST(FragmentedMovie, CutAnywhereIsMendedToItsLastWholeFrame) {
    const std::string dir = test::scratchDir("fragmented");
    const std::string whole = dir + "/whole.mp4";
    render::MovieSettings ms;
    ms.fragmented = true;
    writeFilm(whole, 40, ms);
    EXPECT_EQ(render::probeMovie(whole).frames, 40);
    long long kept = -1;
    EXPECT_EQ(render::repairFragmentedMovie(whole, &kept), 0) << "a whole film is not changed";
    EXPECT_EQ(kept, 40) << "a fragment a frame";
    // Killed before its first frame: a header and nothing to keep (resume removes it).
    const std::string none = dir + "/none.mp4";
    writeFilm(none, 0, ms);
    EXPECT_EQ(render::repairFragmentedMovie(none, &kept), 0);
    EXPECT_EQ(kept, 0);
    const std::string bytes = readAll(whole);
    int previous = 0;
    for (const double share : {0.3, 0.5, 0.77, 0.99}) {
        const std::string cut = dir + fmt::format("/cut{}.mp4", share);
        std::ofstream(cut, std::ios::binary) << bytes.substr(0, static_cast<std::size_t>(share * bytes.size()));
        const long long removed = render::repairFragmentedMovie(cut);
        EXPECT_GE(removed, 0) << share;
        const auto probe = render::probeMovie(cut); // throws on a damaged packet
        EXPECT_GT(probe.frames, 0) << share;
        EXPECT_LE(probe.frames, 40) << share;
        if (share < 0.9) EXPECT_LT(probe.frames, 40) << share;
        EXPECT_GE(probe.frames, previous) << share << ": a longer piece keeps at least as many frames";
        previous = probe.frames;
        EXPECT_EQ(render::repairFragmentedMovie(cut), 0) << share << ": mended once is whole";
    }
    // A plain (faststart) MP4 cut short has no whole part to keep: left alone, -1.
    const std::string plain = dir + "/plain.mp4";
    writeFilm(plain, 5, render::MovieSettings{}, 128);
    const std::string p = readAll(plain);
    std::ofstream(plain, std::ios::binary) << p.substr(0, p.size() / 2);
    EXPECT_EQ(render::repairFragmentedMovie(plain), -1);
    EXPECT_EQ(render::repairFragmentedMovie(plain, &kept), 0) << "no moov: nothing of it plays";
    EXPECT_EQ(kept, 0);
    // A whole plain film is not a fragmented one without frames.
    const std::string plain_whole = dir + "/plain_whole.mp4";
    writeFilm(plain_whole, 3, render::MovieSettings{}, 90);
    EXPECT_EQ(render::repairFragmentedMovie(plain_whole, &kept), -1);
}

} // namespace
} // namespace gs
