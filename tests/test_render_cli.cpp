// Pictures through the grainscope binary, end to end: a biaxial_tiny run filmed live ([render]:
// movies and numbered PNGs with exactly the frames the observer submits), `grainscope render`
// (every view, --size, --zoom, --no-hud), `grainscope movie` (one frame per snapshot in range,
// --fps), the precursor films (pre-trigger ring, one movie per precursor per view), and the
// errors (exit 2 with a message that says what is wrong).
#include "runfile/h5.h"
#include "helpers.h"
#include "render/legend.h"
#include "render/mapping.h"
#include "film/frames.h"
#include "render/layout.h"
#include "render/renderer.h"
#include "render/movie.h"
#include "render/png.h"
#include "engine/precursors.h"
#include "runfile/run_file.h"
#include "runfile/run_reader.h"
#include "scene/scene_file.h"
#include "render/views.h"
#include "engine/precursor_watch.h"
#include "runfile/recorder.h"
#include "film/render_observer.h"
#include "engine/runner.h"
#include "engine/setup.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>

namespace gs {
namespace {

namespace fs = std::filesystem;

const std::string kGs = test::grainscope();
std::string tinyScene() { return test::sourceDir() + "/scenes/biaxial_tiny.toml"; }

// What the tests need to know of a finished run file, read with app/h5.h.
struct RunFacts {
    SceneParams scene;
    double dt = 0;                    // time step: last row's t over its step
    std::int64_t loading_step = -1;   // /events/loading_start
    std::int64_t last_step = 0;       // the last row (the run's end)
    std::int64_t failure_step = -1;   // /events/failure, -1 without
    struct Snap {
        std::int64_t step;
        double t;
    };
    std::vector<Snap> snaps;          // /snapshots, in step order
    std::vector<PrecursorRow> loading_rows; // the regular rows of the loading phase
    std::vector<std::int64_t> loading_row_steps;
    std::vector<double> precursor_t_start, precursor_t_end; // /events/precursors
};

RunFacts readFacts(const std::string& path) {
    RunFacts r;
    h5::Handle f = openRunFile(path);
    r.scene = parseScene(readSceneText(f, path), path + ":/scene");
    const auto step = h5::readDoubles(f, "series/step"), t = h5::readDoubles(f, "series/t"),
               phase = h5::readDoubles(f, "series/phase"), dense = h5::readDoubles(f, "series/dense"),
               fo = h5::readDoubles(f, "series/f_over_f0"), ms = h5::readDoubles(f, "series/sliding"),
               ek = h5::readDoubles(f, "series/ekin");
    r.last_step = static_cast<std::int64_t>(step.back());
    r.dt = t.back() / step.back();
    r.loading_step = h5::getAttrInt(h5::openGroup(f, "events/loading_start"), "step");
    if (h5::exists(f, "events/failure")) r.failure_step = h5::getAttrInt(h5::openGroup(f, "events/failure"), "step");
    for (std::size_t k = 0; k < step.size(); ++k) {
        if (phase[k] != 2 || dense[k] != 0) continue;
        r.loading_rows.push_back({t[k], fo[k], ms[k], ek[k], std::numeric_limits<double>::quiet_NaN(),
                                  std::numeric_limits<double>::quiet_NaN()});
        r.loading_row_steps.push_back(static_cast<std::int64_t>(step[k]));
    }
    h5::Handle g = h5::openGroup(f, "snapshots");
    for (const std::string& name : h5::children(g)) {
        h5::Handle s = h5::openGroup(g, name);
        r.snaps.push_back({h5::getAttrInt(s, "step"), h5::getAttrDouble(s, "t")});
    }
    std::sort(r.snaps.begin(), r.snaps.end(), [](const auto& a, const auto& b) { return a.step < b.step; });
    if (h5::exists(f, "events/precursors/t_start")) {
        r.precursor_t_start = h5::readDoubles(f, "events/precursors/t_start");
        r.precursor_t_end = h5::readDoubles(f, "events/precursors/t_end");
    }
    return r;
}

std::size_t snapshotsIn(const RunFacts& r, double from, double to) {
    return static_cast<std::size_t>(
        std::count_if(r.snaps.begin(), r.snaps.end(), [&](const RunFacts::Snap& s) { return s.t >= from && s.t <= to; }));
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// A run of biaxial_tiny with `sets` on top, written to dir/name.h5; its path.
std::string record(const std::string& dir, const std::string& name, const std::string& sets) {
    const std::string file = dir + "/" + name + ".h5";
    const auto r = test::runCommand(kGs + " run " + tinyScene() + " " + sets + " -o " + file + " --quiet");
    if (r.code != 0) ADD_FAILURE() << "recording " << file << " failed (" << r.code << "):\n" << r.output;
    return file;
}

// The run filmed during its loading, recorded once per process (the tests that need it ask).
class RenderCli : public ::testing::Test {
protected:
    static const std::string& dir() {
        static const std::string d = test::scratchDir("render_cli");
        return d;
    }
    // Recorded once for every test process of the build (test::sharedRun); read only.
    static const std::string& filmed() {
        static const std::string file = test::sharedRun(
            // The paper's rule: the tests below replay its detector on the recorded rows.
            tinyScene() + " --set 'events.rule=\"paper\"' --set output.snapshot_interval=0.5 --set 'render.views=[\"ke\",\"sliding\"]' "
                          "--set render.interval=0.25 --set 'render.on=\"loading\"' --set 'render.size=\"320x240\"' "
                          "--set render.frames=true");
        return file;
    }
    static const RunFacts& facts() {
        static const RunFacts f = readFacts(filmed());
        return f;
    }
    static std::string base() { return filmed().substr(0, filmed().size() - 3); }
};

TEST_F(RenderCli, LiveMoviesHoldEveryFrameOfTheLoading) {
    const RunFacts& r = facts();
    // The observer films at every step divisible by its frame step, from the step the loading
    // began (that step included) to the run's last.
    const std::int64_t every = std::llround(0.25 / r.dt);
    ASSERT_GT(every, 0);
    long long expected = 0;
    for (std::int64_t s = r.loading_step; s <= r.last_step; ++s) expected += s % every == 0;
    ASSERT_GT(expected, 10);
    for (const char* view : {"ke", "sliding"}) {
        SCOPED_TRACE(view);
        const std::string movie = base() + "-" + view + ".mp4";
        ASSERT_TRUE(fs::exists(movie)) << movie;
        const render::MovieProbe p = render::probeMovie(movie);
        EXPECT_EQ(p.frames, expected);
        EXPECT_EQ(p.w, 320);
        EXPECT_EQ(p.h, 240);
        EXPECT_EQ(p.codec, "h264");
        EXPECT_EQ(p.pix_fmt, "yuv420p");
        EXPECT_NEAR(p.fps, 30, 1e-6); // [render] fps default
        // render.frames: frame_000000.png .. one per movie frame, numbered without gaps.
        const fs::path pngs = base() + "-" + view;
        ASSERT_TRUE(fs::is_directory(pngs)) << pngs;
        std::set<std::string> names;
        for (const auto& e : fs::directory_iterator(pngs)) names.insert(e.path().filename().string());
        EXPECT_EQ(static_cast<long long>(names.size()), p.frames);
        for (long long k = 0; k < static_cast<long long>(names.size()); ++k) {
            char want[32];
            std::snprintf(want, sizeof want, "frame_%06lld.png", k);
            EXPECT_TRUE(names.count(want)) << want;
        }
        const render::Image last = render::readPng((pngs / *names.rbegin()).string());
        EXPECT_EQ(last.w, 320);
        EXPECT_EQ(last.h, 240);
    }
}

// A run stopped with --until and resumed films the rest beside its first movie, not over it;
// a run that stops before its first frame leaves no movie (no header-only MP4, no empty
// frame directory). Together the movies hold the straight run's frames.
TEST_F(RenderCli, AResumedRunFilmsBesideTheEarlierMovieAndTogetherTheyHoldEveryFrame) {
    const RunFacts& r = facts();
    const std::int64_t every = std::llround(0.25 / r.dt);
    long long expected = 0;
    for (std::int64_t s = r.loading_step; s <= r.last_step; ++s) expected += s % every == 0;
    const std::string dir = test::scratchDir("render_cli_resume");
    const std::string sets = " --set output.snapshot_interval=0.5 --set 'render.views=[\"ke\"]' --set render.interval=0.25 "
                             "--set 'render.on=\"loading\"' --set 'render.size=\"320x240\"' --set render.frames=true";
    const double t_load = r.loading_step * r.dt, t_end = r.last_step * r.dt;

    // Stopped before the loading: nothing filmed, nothing left behind.
    auto c = test::runCommand(fmt::format("{} run {}{} -o {}/seg.h5 --until {:.6g}", kGs, tinyScene(), sets, dir,
                                          0.5 * t_load));
    ASSERT_EQ(c.code, 0) << c.output;
    EXPECT_TRUE(contains(c.output, "no frame to film")) << c.output;
    EXPECT_FALSE(fs::exists(dir + "/seg-ke.mp4"));
    EXPECT_FALSE(fs::exists(dir + "/seg-ke"));
    // Resumed to the middle of the loading (-resume1-), then to the end (-resume2-): the first
    // movie keeps its frames, and each resume says where its film went.
    c = test::runCommand(fmt::format("{} resume {}/seg.h5 --until {:.6g}", kGs, dir, t_load + 0.5 * (t_end - t_load)));
    ASSERT_EQ(c.code, 0) << c.output;
    EXPECT_TRUE(contains(c.output, dir + "/seg-resume1-ke.mp4")) << c.output;
    const int first = render::probeMovie(dir + "/seg-resume1-ke.mp4").frames;
    EXPECT_GT(first, 0);
    c = test::runCommand(fmt::format("{} resume {}/seg.h5", kGs, dir));
    ASSERT_EQ(c.code, 0) << c.output;
    EXPECT_TRUE(contains(c.output, dir + "/seg-resume2-ke.mp4")) << c.output;
    EXPECT_EQ(render::probeMovie(dir + "/seg-resume1-ke.mp4").frames, first);
    const int second = render::probeMovie(dir + "/seg-resume2-ke.mp4").frames;
    EXPECT_GT(second, 0);
    EXPECT_EQ(first + second, expected);
    long long pngs = 0;
    for (const char* d : {"/seg-resume1-ke", "/seg-resume2-ke"})
        for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir + d)) ++pngs;
    EXPECT_EQ(pngs, expected);
}

TEST_F(RenderCli, RenderDrawsEveryViewAtTheRequestedSize) {
    const std::string file = filmed();
    // The nine views a run file draws by itself (a view that needs more, such as a stored
    // eigenmode, is not among them).
    const std::vector<std::string> names = {"ke",    "ke-hot", "velocity", "sliding",     "boxes",
                                            "forces", "status", "rotation", "displacement"};
    std::vector<render::Image> images;
    for (const std::string& name : names) {
        SCOPED_TRACE(name);
        const std::string png = dir() + "/view-" + name + ".png";
        const auto r = test::runCommand(kGs + " render " + file + " --view " + name + " --load 1.5 --size 320x240 -o " + png);
        ASSERT_EQ(r.code, 0) << r.output;
        EXPECT_TRUE(contains(r.output, "f/f0 = 1.5")) << r.output; // the loading snapshot nearest to 1.5
        images.push_back(render::readPng(png));
        EXPECT_EQ(images.back().w, 320);
        EXPECT_EQ(images.back().h, 240);
    }
    for (std::size_t a = 0; a < images.size(); ++a)
        for (std::size_t b = a + 1; b < images.size(); ++b)
            EXPECT_NE(images[a].rgba, images[b].rgba) << names[a] << " and " << names[b] << " look alike";
    // Without --size: 1280x720.
    const std::string big = dir() + "/default-size.png";
    ASSERT_EQ(test::runCommand(kGs + " render " + file + " --view ke --load 1.5 -o " + big).code, 0);
    const render::Image b = render::readPng(big);
    EXPECT_EQ(b.w, 1280);
    EXPECT_EQ(b.h, 720);
}

// --zoom, --no-hud and --no-legend reach the renderer: each still is, pixel for pixel, the
// snapshot drawn through the library with those settings. The overlays are laid out beside
// the packing (layout.h), so leaving one out gives the packing more room; nothing of the
// packing lies under an overlay that is drawn.
TEST_F(RenderCli, ZoomAndNoHud) {
    const std::string file = filmed();
    std::int64_t step = -1;
    auto draw = [&](const std::string& name, const std::string& extra) {
        const std::string png = dir() + "/" + name + ".png";
        const auto r = test::runCommand(kGs + " render " + file + " --view sliding --load 1.5 --size 640x360 " + extra +
                                        " -o " + png);
        EXPECT_EQ(r.code, 0) << r.output;
        const auto at = r.output.find("snapshot step ");
        if (at != std::string::npos) step = std::stoll(r.output.substr(at + 14));
        return render::readPng(png);
    };
    const render::Image plain = draw("plain", ""), zoomed = draw("zoomed", "--zoom 0.1,0.1,0.4,0.4"),
                        no_hud = draw("nohud", "--no-hud"), no_legend = draw("nolegend", "--no-legend"),
                        naked = draw("naked", "--no-hud --no-legend");
    ASSERT_GE(step, 0);
    ASSERT_EQ(plain.w, 640);
    ASSERT_EQ(zoomed.w, 640);
    EXPECT_NE(plain.rgba, zoomed.rgba);

    const RunFileReader reader(file);
    const SceneParams& scene = facts().scene;
    const SnapshotData d = reader.snapshot(step);
    FrameContext ctx = contextFromFile(reader, scene, d.t);
    const render::Frame frame = buildFrame(d, scene, render::needsOf(render::View::Sliding), ctx);
    struct Case {
        const char* name;
        const render::Image& cli;
        bool hud, legend;
        render::Arrangement arrangement;
    };
    const Case cases[] = {{"plain", plain, true, true, render::Arrangement::Columns},
                          {"--no-hud", no_hud, false, true, render::Arrangement::Columns},
                          {"--no-legend", no_legend, true, false, render::Arrangement::Columns},
                          {"--no-hud --no-legend", naked, false, false, render::Arrangement::Bare}};
    double plain_scale = 0;
    for (const Case& c : cases) {
        render::RenderSettings s;
        s.width = 640, s.height = 360, s.hud = c.hud, s.legend = c.legend;
        render::Renderer r(s);
        const render::Image& lib = r.draw(frame, render::View::Sliding);
        EXPECT_EQ(lib.rgba, c.cli.rgba) << c.name << ": the still is not the library's drawing with these settings";
        if (c.arrangement == render::Arrangement::Bare) {
            EXPECT_EQ(r.layout().arrangement, c.arrangement) << c.name;
        } else {
            EXPECT_NE(r.layout().arrangement, render::Arrangement::Bare) << c.name;
        }
        EXPECT_EQ(r.hudRegion().height() > 0, c.hud) << c.name;
        EXPECT_EQ(r.legendRegion().height() > 0, c.legend) << c.name;
        const double scale = render::worldToPixel(frame, s).scale;
        if (c.hud && c.legend) {
            plain_scale = scale;
        } else {
            EXPECT_GE(scale, plain_scale) << c.name << ": the packing lost room";
        }
        if (!c.hud && !c.legend) { // the bare packing fills the image
            EXPECT_EQ(r.layout().picture.width(), 640) << c.name;
        }
        const render::PixelRect hud = r.hudRegion(), legend = r.legendRegion();
        const render::Image& scene_only = r.drawWithoutOverlays(frame, render::View::Sliding);
        long long under = 0;
        for (int y = 0; y < s.height; ++y)
            for (int x = 0; x < s.width; ++x)
                if (hud.contains(x, y) || legend.contains(x, y))
                    under += render::Rgb8{scene_only.at(x, y)[0], scene_only.at(x, y)[1], scene_only.at(x, y)[2]} !=
                             render::kBackground;
        EXPECT_EQ(under, 0) << c.name << ": pixels of the packing under the HUD or the legend";
    }
}

// One colour range for a whole film: --range run (a first pass over its snapshots) says the
// range it holds; --range LO,HI; the scene's [render] range; what each refuses.
TEST_F(RenderCli, AFilmHoldsOneColourRange) {
    const std::string file = filmed();
    const RunFacts& r = facts();
    const std::size_t in_range = snapshotsIn(r, 6.0, 9.0);
    const std::string film = dir() + "/range.mp4";
    auto m = test::runCommand(kGs + " movie " + file + " --view ke --from 6 --to 9 --range run --size 320x240 -o " + film);
    ASSERT_EQ(m.code, 0) << m.output;
    EXPECT_NE(m.output.find(fmt::format("the largest scale of the film's {} snapshots, for every frame", in_range)),
              std::string::npos)
        << m.output;
    EXPECT_EQ(render::probeMovie(film).frames, static_cast<int>(in_range));
    m = test::runCommand(kGs + " movie " + file + " --view rotation --from 6 --to 9 --range -0.1,0.1 --size 320x240 -o " +
                         film + " --force");
    EXPECT_EQ(m.code, 0) << m.output;
    struct Bad {
        std::string cmd, says;
    };
    const std::vector<Bad> bad = {
        {" movie " + file + " --view ke --range 0,1 -o " + dir() + "/x.mp4", "--range 0,1: the ke view's scale is logarithmic"},
        {" movie " + file + " --view sliding --range run -o " + dir() + "/x.mp4", "--range run: the sliding view has no colour scale"},
        {" movie " + file + " --view ke --range 2,1 -o " + dir() + "/x.mp4", "--range 2,1: expected LO,HI with HI > LO"},
        {" render " + file + " --view ke --load 1.5 --range run -o " + dir() + "/x.png", "--range run is for movie"},
        {" run " + test::sourceDir() + "/scenes/biaxial_tiny.toml --set 'render.views=[\"ke\"]' --set render.interval=1 "
         "--set 'render.range=[0, 1]' -o " + dir() + "/x.h5",
         "render.range"},
    };
    for (const Bad& b : bad) {
        const auto res = test::runCommand(kGs + b.cmd);
        EXPECT_EQ(res.code, 2) << b.cmd << "\n" << res.output;
        EXPECT_NE(res.output.find(b.says), std::string::npos) << b.cmd << "\n" << res.output;
    }
}

TEST_F(RenderCli, MovieHasOneFramePerSnapshotInRange) {
    const std::string file = filmed();
    const RunFacts& r = facts();
    const std::size_t in_range = snapshotsIn(r, 6.0, 9.0);
    ASSERT_GT(in_range, 3u);
    const std::string part = dir() + "/part.mp4";
    auto m = test::runCommand(kGs + " movie " + file + " --view status --from 6 --to 9 --fps 12 --size 320x240 -o " + part);
    ASSERT_EQ(m.code, 0) << m.output;
    render::MovieProbe p = render::probeMovie(part);
    EXPECT_EQ(p.frames, static_cast<int>(in_range));
    EXPECT_NEAR(p.fps, 12, 1e-6);
    EXPECT_EQ(p.w, 320);
    EXPECT_EQ(p.h, 240);
    EXPECT_EQ(p.codec, "h264");
    EXPECT_EQ(p.pix_fmt, "yuv420p");
    // No range: every snapshot (preparation, loading start, dense ones, the final one).
    const std::string all = dir() + "/all.mp4";
    m = test::runCommand(kGs + " movie " + file + " --view ke --size 160x120 --quiet -o " + all);
    ASSERT_EQ(m.code, 0) << m.output;
    p = render::probeMovie(all);
    EXPECT_EQ(p.frames, static_cast<int>(r.snaps.size()));
    EXPECT_NEAR(p.fps, 30, 1e-6);
}

TEST_F(RenderCli, ErrorsExitTwoAndSayWhatIsWrong) {
    const std::string file = filmed();
    const RunFacts& r = facts();
    const std::string out = dir() + "/err.png", mp4 = dir() + "/err.mp4";
    struct Case {
        std::string args;     // after "grainscope "
        std::vector<std::string> says; // parts of the message
    };
    const std::string first = "step " + std::to_string(r.snaps.front().step),
                      last = "step " + std::to_string(r.snaps.back().step);
    std::vector<std::string> views;
    for (render::View v : render::kAllViews) views.emplace_back(render::viewName(v));
    std::vector<Case> cases = {
        {"render " + file + " --step 99999999 -o " + out, {"--step 99999999", "outside", first, last}},
        {"render " + file + " --time -5 -o " + out, {"--time -5", "outside", first, last}},
        {"render " + file + " --load 9 -o " + out, {"--load 9", "outside", first, last, "f/f0 ="}},
        {"render " + file + " --view nope --load 1.5 -o " + out, {"nope"}},
        {"movie " + file + " --view nope -o " + mp4, {"nope"}},
        {"render " + file + " --load 1.5 -o " + dir() + "/missing/x.png", {dir() + "/missing", "does not exist"}},
        {"movie " + file + " -o " + dir() + "/missing/x.mp4", {dir() + "/missing", "does not exist"}},
        {"render " + file + " --load 1.5 -o " + dir() + "/x.jpg", {"x.jpg", ".png"}},
        {"movie " + file + " -o " + dir() + "/x.avi", {"x.avi", ".mp4"}},
        {"render " + file + " --load 1.5 --size 321x240 -o " + out, {"--size 321x240", "even"}},
        {"render " + file + " --load 1.5 --size 8x8 -o " + out, {"--size 8x8", "16 .. 8192"}},
        {"render " + file + " --load 1.5 --size wide -o " + out, {"--size wide", "WIDTHxHEIGHT"}},
        {"render " + file + " --load 1.5 --size 320x240x2 -o " + out, {"--size 320x240x2"}},
        {"movie " + file + " --size 320 -o " + mp4, {"--size 320"}},
        {"render " + file + " --load 1.5 --zoom 1,2,0,3 -o " + out, {"--zoom 1,2,0,3", "x1 > x0"}},
        {"render " + file + " --load 1.5 --zoom 0,0,1 -o " + out, {"--zoom 0,0,1", "x0,y0,x1,y1"}},
        {"movie " + file + " --zoom a,b,c,d -o " + mp4, {"--zoom a,b,c,d"}},
        {"render " + file + " -o " + out, {"exactly one of --step, --time and --load"}},
        {"render " + file + " --step 0 --load 1.5 -o " + out, {"exactly one of --step, --time and --load"}},
        {"movie " + file + " --fps 0 -o " + mp4, {"--fps 0", "1 .. 240"}},
        {"movie " + file + " --from 100 --to 200 -o " + mp4, {"no snapshot in t = [100, 200]", first, last}},
        {"render " + dir() + "/nothing.h5 --load 1.5 -o " + out, {dir() + "/nothing.h5"}},
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(c.args);
        const auto res = test::runCommand(kGs + " " + c.args);
        EXPECT_EQ(res.code, 2) << res.output;
        for (const std::string& s : c.says) EXPECT_TRUE(contains(res.output, s)) << "expected '" << s << "' in:\n" << res.output;
    }
    // The unknown view's message lists the views there are.
    const auto v = test::runCommand(kGs + " render " + file + " --view nope --load 1.5 -o " + out);
    for (const std::string& name : views) EXPECT_TRUE(contains(v.output, name)) << name << " in:\n" << v.output;
    EXPECT_FALSE(fs::exists(out));
    EXPECT_FALSE(fs::exists(mp4));
}

TEST_F(RenderCli, AFileWithoutSnapshotsIsRefused) {
    // A copy of the run with every /snapshots group deleted (a run always writes at least its
    // final one and the one at the start of loading).
    const std::string copy = dir() + "/no-snapshots.h5";
    fs::copy_file(filmed(), copy, fs::copy_options::overwrite_existing);
    {
        h5::Handle f = h5::openFile(copy, /*writable=*/true);
        h5::Handle g = h5::openGroup(f, "snapshots");
        for (const std::string& name : h5::children(g)) h5::remove(g, name);
        ASSERT_TRUE(h5::children(g).empty());
    }
    const std::string out = dir() + "/none.png", mp4 = dir() + "/none.mp4";
    auto r = test::runCommand(kGs + " render " + copy + " --step 0 -o " + out);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_TRUE(contains(r.output, copy)) << r.output;
    EXPECT_TRUE(contains(r.output, "no snapshots")) << r.output;
    EXPECT_TRUE(contains(r.output, "output.snapshot_interval")) << r.output;
    r = test::runCommand(kGs + " movie " + copy + " -o " + mp4);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_TRUE(contains(r.output, copy)) << r.output;
    EXPECT_TRUE(contains(r.output, "no snapshots")) << r.output;
    EXPECT_FALSE(fs::exists(out));
    EXPECT_FALSE(fs::exists(mp4));
}

TEST(RenderCliScene, BadRenderSettingsAreRefusedBeforeTheRun) {
    const std::string dir = test::scratchDir("render_cli_scene");
    const std::string file = dir + "/x.h5";
    auto r = test::runCommand(kGs + " run " + tinyScene() + " --set 'render.views=[\"nope\"]' --set render.interval=0.25 -o " +
                              file + " --quiet");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_TRUE(contains(r.output, "views")) << r.output;
    EXPECT_TRUE(contains(r.output, "nope")) << r.output;
    EXPECT_TRUE(contains(r.output, "sliding")) << r.output; // lists what is allowed
    r = test::runCommand(kGs + " run " + tinyScene() +
                         " --set 'render.views=[\"ke\"]' --set render.interval=0.25 --set 'render.on=\"precursor\"'"
                         " --set events.precursors=false -o " + file + " --quiet");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_TRUE(contains(r.output, "events.precursors")) << r.output;
    EXPECT_FALSE(fs::exists(file));
    EXPECT_FALSE(fs::exists(dir + "/x-ke.mp4"));
}

// render.on = "precursor": frames go into a ring of the last pretrigger_frames frames; when the
// observer's detector (fed the same regular loading rows as the recorder's) confirms an event,
// a movie per view opens with the ring's frames, then takes every frame until the first one past
// t_end + output.dense_window (or the next event's start, which opens the next movie; or the
// run's end). Every frame step of the run fills the ring, preparation included. A film whose
// next event is confirmed before its first live frame holds its pre-trigger frames only, so
// "at least pretrigger_frames + 1 frames" does not hold for every film; the exact count does.
TEST(RenderCliPrecursor, OneMoviePerPrecursorAndViewWithItsPretriggerFrames) {
    const std::string dir = test::scratchDir("render_cli_precursor");
    constexpr int kEvery = 1000, kPre = 3;
    const std::string file =
        record(dir, "pre",
               // The paper's rule, whose detector this test replays on the rows (about 12 events).
               "--set 'events.rule=\"paper\"' --set 'render.views=[\"ke\",\"sliding\"]' --set render.every=" +
                   std::to_string(kEvery) +
                   " --set 'render.on=\"precursor\"' --set render.pretrigger_frames=" + std::to_string(kPre) +
                   " --set 'render.size=\"320x240\"'");
    const RunFacts r = readFacts(file);
    ASSERT_GE(r.precursor_t_start.size(), 5u) << "biaxial_tiny has about 12 precursors at the default [events]";

    // The observer's detector: rows of the loading before failure.
    PrecursorDetector det(r.scene.events);
    struct Film {
        std::int64_t confirmed = 0; // step of the row that started it
        double until = std::numeric_limits<double>::infinity();
    };
    std::vector<Film> films;
    std::vector<double> starts;
    for (std::size_t k = 0; k < r.loading_rows.size(); ++k) {
        if (r.failure_step >= 0 && r.loading_row_steps[k] >= r.failure_step) break;
        const PrecursorEvent e = det.feed(r.loading_rows[k]);
        if (e.kind == PrecursorEvent::Kind::Started) {
            films.push_back({r.loading_row_steps[k]});
            starts.push_back(e.record.t_start);
        } else if (e.kind == PrecursorEvent::Kind::Ended) {
            films.back().until = e.record.t_end + r.scene.output.dense_window;
        }
    }
    // The same events as the recorder's table.
    ASSERT_EQ(films.size(), r.precursor_t_start.size());
    for (std::size_t k = 0; k < films.size(); ++k) EXPECT_EQ(starts[k], r.precursor_t_start[k]) << k;

    // Expected frames of each film: the last kPre frame steps before its row (fewer at the
    // run's start), then the frame steps from its row on (a row comes before the frame of the
    // same step), to the first past `until`, stopping before the next film's row.
    std::vector<int> expected(films.size(), 0), pre(films.size(), 0);
    for (std::size_t k = 0; k < films.size(); ++k) {
        const std::int64_t c = films[k].confirmed;
        pre[k] = static_cast<int>(std::min<std::int64_t>(kPre, (c - 1) / kEvery));
        const std::int64_t next = k + 1 < films.size() ? films[k + 1].confirmed : std::numeric_limits<std::int64_t>::max();
        int live = 0;
        for (std::int64_t s = (c + kEvery - 1) / kEvery * kEvery; s <= r.last_step && s < next; s += kEvery) {
            ++live;
            if (static_cast<double>(s) * r.dt > films[k].until) break;
        }
        expected[k] = pre[k] + live;
    }

    int overlapping = 0;
    for (std::size_t k = 0; k < films.size(); ++k)
        for (const char* view : {"ke", "sliding"}) {
            char name[64];
            std::snprintf(name, sizeof name, "pre-precursor-%02zu-%s.mp4", k, view);
            SCOPED_TRACE(name);
            const std::string path = dir + "/" + name;
            ASSERT_TRUE(fs::exists(path));
            const bool overlaps = k > 0 && static_cast<double>(films[k].confirmed) * r.dt <= films[k - 1].until;
            overlapping += overlaps;
            render::MovieProbe p;
            try {
                p = render::probeMovie(path);
            } catch (const std::exception& e) {
                ADD_FAILURE() << e.what() << (overlaps ? " (starts while the previous film runs)" : "");
                continue;
            }
            EXPECT_EQ(p.frames, expected[k]) << "(" << pre[k] << " pre-trigger + " << expected[k] - pre[k] << " live)"
                                             << (overlaps ? "; starts while the previous film runs" : "");
            EXPECT_GE(p.frames, 1) << "an empty film";
            EXPECT_EQ(p.w, 320);
            EXPECT_EQ(p.h, 240);
        }
    char extra[64];
    std::snprintf(extra, sizeof extra, "pre-precursor-%02zu-ke.mp4", films.size());
    EXPECT_FALSE(fs::exists(dir + "/" + extra)) << "one movie per precursor";
    EXPECT_FALSE(fs::exists(dir + "/pre-ke.mp4")) << "precursor mode films segments only";
    std::printf("%zu precursor films, %d (per view) starting while the previous one still ran\n", films.size(),
                overlapping / 2);
}


// One watch per run: the recorder's /events/precursors and the film's precursor movies come
// from the same events (those a third subscriber hears), in process, as `grainscope run` wires them.
TEST(RenderCliPrecursor, TheRecorderAndTheFilmOnOneWatchSeeTheSameEvents) {
    h5::silenceErrors();
    const std::string dir = test::scratchDir("render_cli_watch");
    std::vector<Override> sets;
    for (const char* s : {"render.views=[\"ke\"]", "render.every=4000", "render.on=\"precursor\"",
                          "render.size=\"64x48\"", "render.pretrigger_frames=1"})
        sets.push_back(parseOverride(s));
    const SceneParams scene = loadScene(tinyScene(), sets);
    const std::unique_ptr<PrecursorWatch> watch = makePrecursorWatch(scene);
    ASSERT_TRUE(watch);
    struct Probe : PrecursorSubscriber {
        std::vector<double> starts, ends;
        void onPrecursorStart(const Precursor& p) override { starts.push_back(p.t_start); }
        void onPrecursorEnd(const Precursor& p, PrecursorClose) override { ends.push_back(p.t_start); }
    } probe;
    watch->subscribe(probe);
    const std::string path = dir + "/w.h5";
    {
        auto rec = Recorder::create(path, scene);
        rec->setWatch(*watch);
        Simulation sim(scene, makeInitialState(scene));
        RenderObserver film(scene, dir + "/w", sim.dt(), watch.get());
        rec->beginSegment(sim);
        sampleNow(sim, {watch.get(), rec.get()});
        ASSERT_EQ(run(sim, {watch.get(), rec.get(), &film}, RunControl{}), StopReason::Done);
        watch->close();
        rec->drain();
        rec->writeSnapshot(sim);
        rec->writeCheckpoint(sim);
        rec->finishSegment(sim, "done");
        film.finish(/*quiet=*/true);
        std::size_t movies = 0;
        for (const std::string& w : film.written()) movies += contains(w, "-precursor-") ? 1 : 0;
        ASSERT_GE(probe.starts.size(), 5u) << "biaxial_tiny has about 12 precursors at the default [events]";
        EXPECT_EQ(movies, probe.starts.size()); // one view: a movie per event
    }
    h5::Handle f = h5::openFile(path, false);
    EXPECT_EQ(h5::readDoubles(f, "events/precursors/t_start"), probe.ends);
    EXPECT_EQ(probe.starts, probe.ends);
}

} // namespace
} // namespace gs
