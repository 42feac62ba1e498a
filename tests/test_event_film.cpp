// `grainscope movie FILE --event K [--zoom event]`, end to end on a recorded biaxial_tiny and in
// process: one frame per snapshot in the event's window (regular and dense ones), --before and
// --after, the event's numbers in the HUD, the zoom on its epicentre (the epicentre at the image's
// centre, checked through worldToPixel), and the errors (exit 2 with a message naming the file):
// K out of range, a file without precursors, no snapshot in the window, no epicentre columns.
#include "commands/event_film.h"
#include "film/frames.h"
#include "helpers.h"
#include "render/legend.h"
#include "render/mapping.h"
#include "render/movie.h"
#include "render/renderer.h"
#include "render/views.h"
#include "runfile/h5.h"
#include "runfile/layout.h"
#include "runfile/run_reader.h"
#include "scene/scene_file.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

namespace gs {
namespace {

namespace fs = std::filesystem;
namespace measure = layout::event::measure;

const std::string kGs = test::grainscope();
std::string tinyScene() { return test::sourceDir() + "/scenes/biaxial_tiny.toml"; }
bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// What the tests know of a run file, through the project's reader.
struct Facts {
    SceneParams scene;
    std::vector<Precursor> events;
    std::vector<SnapshotInfo> snaps; // in step (= time) order
};

Facts readFacts(const std::string& path) {
    const RunFileReader f(path);
    Facts r;
    r.scene = parseStoredScene(f.sceneText(), path + ":/scene");
    if (auto p = f.precursors()) r.events = *p;
    r.snaps = f.snapshots(/*with_force=*/true);
    return r;
}

std::size_t snapshotsIn(const Facts& r, double from, double to, std::size_t* dense = nullptr) {
    std::size_t n = 0;
    for (const SnapshotInfo& s : r.snaps)
        if (s.t >= from && s.t <= to) {
            ++n;
            if (dense) *dense += s.dense;
        }
    return n;
}

// The default window of event k: t_start - output.pretrigger .. t_end + output.dense_window.
std::pair<double, double> defaultWindow(const Facts& r, std::size_t k) {
    return {r.events[k].t_start - r.scene.output.pretrigger, r.events[k].t_end + r.scene.output.dense_window};
}

// Writes (or replaces) the catalogue's epicentre columns of /events/precursors in a copy.
void writeEpicentres(const std::string& path, const std::vector<double>& x, const std::vector<double>& y,
                     const std::vector<double>& radius) {
    h5::Handle f = h5::openFile(path, /*writable=*/true);
    h5::Handle g = h5::openGroup(f, layout::join(layout::kEvents, layout::event::kPrecursors));
    for (const auto& [name, v] : {std::pair{measure::kXEpicentre, &x}, std::pair{measure::kYEpicentre, &y},
                                  std::pair{measure::kRadius, &radius}}) {
        if (h5::exists(g, name)) h5::remove(g, name);
        h5::writeDoubles(g, name, *v);
    }
}

// Removes the epicentre columns, if a catalogue wrote them (a file as recorded before them).
void removeEpicentres(const std::string& path) {
    h5::Handle f = h5::openFile(path, /*writable=*/true);
    h5::Handle g = h5::openGroup(f, layout::join(layout::kEvents, layout::event::kPrecursors));
    for (const char* name : {measure::kXEpicentre, measure::kYEpicentre, measure::kRadius})
        if (h5::exists(g, name)) h5::remove(g, name);
}

class EventFilmCli : public ::testing::Test {
protected:
    static const std::string& dir() {
        static const std::string d = test::scratchDir("event_film");
        return d;
    }
    // The default biaxial_tiny, recorded once for every test process of the build; read only.
    static const std::string& file() {
        static const std::string f = test::sharedRun(tinyScene());
        return f;
    }
    static const Facts& facts() {
        static const Facts f = readFacts(file());
        return f;
    }
    // The event whose default window holds the most snapshots (dense ones among them).
    static std::size_t busiest() {
        const Facts& r = facts();
        std::size_t best = 0, most = 0;
        for (std::size_t k = 0; k < r.events.size(); ++k) {
            const auto [from, to] = defaultWindow(r, k);
            if (const std::size_t n = snapshotsIn(r, from, to); n > most) most = n, best = k;
        }
        return best;
    }
    static std::string copyOf(const std::string& name) {
        const std::string copy = dir() + "/" + name + ".h5";
        fs::copy_file(file(), copy, fs::copy_options::overwrite_existing);
        return copy;
    }
};

TEST_F(EventFilmCli, AFilmHasOneFramePerSnapshotInTheEventsWindow) {
    const Facts& r = facts();
    ASSERT_GE(r.events.size(), 1u) << "biaxial_tiny has precursors at the default [events] (3 with the averaged rule)";
    const std::size_t k = busiest();
    const auto [from, to] = defaultWindow(r, k);
    std::size_t dense = 0;
    const std::size_t in_window = snapshotsIn(r, from, to, &dense);
    ASSERT_GE(in_window, 3u);
    EXPECT_GT(dense, 0u) << "the window holds the trigger's dense snapshots";
    const std::string out = dir() + "/event.mp4";
    auto m = test::runCommand(fmt::format("{} movie {} --event {} --view status --size 320x240 -o {}", kGs, file(), k, out));
    ASSERT_EQ(m.code, 0) << m.output;
    EXPECT_TRUE(contains(m.output, fmt::format("event {} of {}", k, r.events.size()))) << m.output;
    EXPECT_TRUE(contains(m.output, fmt::format("{} frames", in_window))) << m.output;
    render::MovieProbe p = render::probeMovie(out);
    EXPECT_EQ(p.frames, static_cast<int>(in_window));
    EXPECT_EQ(p.w, 320);
    EXPECT_EQ(p.h, 240);

    // --before and --after set the window.
    const Precursor& e = r.events[k];
    const double before = 0.1, after = 0.3;
    const std::size_t narrow = snapshotsIn(r, e.t_start - before, e.t_end + after);
    ASSERT_GT(narrow, 0u);
    const std::string out2 = dir() + "/event-narrow.mp4";
    m = test::runCommand(fmt::format("{} movie {} --event {} --before {} --after {} --size 160x120 -q -o {}", kGs, file(), k,
                                     before, after, out2));
    ASSERT_EQ(m.code, 0) << m.output;
    EXPECT_EQ(render::probeMovie(out2).frames, static_cast<int>(narrow));

    // In process: the plan holds exactly those snapshots, in time order.
    const RunFileReader f(file());
    const EventFilm film = planEventFilm(f, r.scene, {static_cast<int>(k), before, after, false});
    ASSERT_EQ(film.frames.size(), narrow);
    for (std::size_t q = 0; q < film.frames.size(); ++q) {
        EXPECT_GE(film.frames[q].t, e.t_start - before);
        EXPECT_LE(film.frames[q].t, e.t_end + after);
        if (q) {
            EXPECT_LT(film.frames[q - 1].t, film.frames[q].t);
        }
    }
}

TEST_F(EventFilmCli, TheHudShowsTheEventsNumbers) {
    const Facts& r = facts();
    const std::size_t k = busiest();
    const RunFileReader f(file());
    const EventFilm film = planEventFilm(f, r.scene, {static_cast<int>(k)});
    const Precursor& e = r.events[k];
    const auto lines = eventHudLines(film, e.t_start + 0.125);
    ASSERT_EQ(lines.size(), 4u);
    EXPECT_TRUE(contains(lines[0], fmt::format("event {} of {}", k, r.events.size()))) << lines[0];
    EXPECT_TRUE(contains(lines[0], "t - t_start = +0.125")) << lines[0];
    EXPECT_TRUE(contains(lines[1], fmt::format("f/f0 = {:.4f} at its start", e.f_over_f0))) << lines[1];
    EXPECT_TRUE(contains(lines[2], fmt::format("M_s {:.4g} -> {:.4g} (drop {:.3g}%)", e.sliding_before, e.sliding_min,
                                               100 * e.drop_fraction)))
        << lines[2];
    EXPECT_TRUE(contains(lines[3], fmt::format("E_kin peak {:.3e}", e.ekin_peak))) << lines[3];
    EXPECT_TRUE(contains(eventHudLines(film, e.t_start - 0.25)[0], "t - t_start = -0.250"));

    // Drawn: the lines change the HUD panel's pixels and no other.
    const SnapshotData d = f.snapshot(film.frames.front());
    FrameContext ctx = contextFromFile(f, r.scene, d.t);
    render::Frame plain = buildFrame(d, r.scene, render::needsOf(render::View::Ke), ctx);
    render::Frame noted = plain;
    noted.notes = lines;
    render::RenderSettings s;
    s.width = 640;
    s.height = 360;
    render::Renderer renderer(s);
    const render::Image a = renderer.draw(plain, render::View::Ke);
    const std::vector<unsigned char> first = a.rgba;
    const render::PixelRect hud0 = renderer.hudRegion(), legend0 = renderer.legendRegion();
    const render::Image b = renderer.draw(noted, render::View::Ke);
    // The HUD grows by the lines (and the legend under it may move down); the packing stays.
    const render::PixelRect hud = renderer.hudRegion(), legend = renderer.legendRegion();
    EXPECT_GT(hud.height(), hud0.height());
    long long inside = 0, outside = 0;
    for (int y = 0; y < s.height; ++y)
        for (int x = 0; x < s.width; ++x) {
            const std::size_t at = 4 * (static_cast<std::size_t>(y) * s.width + x);
            const bool same = std::equal(first.begin() + at, first.begin() + at + 4, b.rgba.begin() + at);
            const bool overlay = hud.contains(x, y) || hud0.contains(x, y) || legend.contains(x, y) || legend0.contains(x, y);
            (overlay ? inside : outside) += !same;
        }
    EXPECT_GT(inside, 100);
    // The taller HUD may take the layout from one column to two (layout.h); where it keeps its
    // arrangement the packing's pixels are untouched, and in either case nothing lies under it.
    const render::Arrangement noted_arrangement = renderer.layout().arrangement;
    renderer.draw(plain, render::View::Ke);
    if (renderer.layout().arrangement == noted_arrangement) {
        EXPECT_EQ(outside, 0);
    }
    const render::Image& bare = renderer.drawWithoutOverlays(noted, render::View::Ke);
    long long under = 0;
    for (int y = 0; y < s.height; ++y)
        for (int x = 0; x < s.width; ++x)
            if (hud.contains(x, y) || legend.contains(x, y))
                under += !(bare.at(x, y)[0] == 255 && bare.at(x, y)[1] == 255 && bare.at(x, y)[2] == 255);
    EXPECT_EQ(under, 0) << "the packing under the HUD with the event's lines";
}

TEST_F(EventFilmCli, ZoomEventCentresTheEpicentre) {
    const Facts& r = facts();
    const std::size_t k = busiest();
    const RunFileReader reader(file());
    const EventFilm plain = planEventFilm(reader, r.scene, {static_cast<int>(k)});
    const SnapshotData d = reader.snapshot(plain.frames.front());
    // An epicentre inside the box, a little off its centre, as the catalogue would give it.
    const double x_left = d.walls[0], x_right = d.walls[1], y_bottom = d.walls[2], y_top = d.walls[3];
    const double cx = x_left + 0.45 * (x_right - x_left), cy = y_bottom + 0.55 * (y_top - y_bottom);
    const double radius = 0.12 * (x_right - x_left); // 3 radius: more than 5 diameters here
    const std::string copy = copyOf("epicentre");
    const std::size_t n = r.events.size();
    writeEpicentres(copy, std::vector<double>(n, cx), std::vector<double>(n, cy), std::vector<double>(n, radius));

    const std::string zoomed = dir() + "/zoomed.mp4";
    const auto m = test::runCommand(
        fmt::format("{} movie {} --event {} --zoom event --view ke --size 320x240 -o {}", kGs, copy, k, zoomed));
    ASSERT_EQ(m.code, 0) << m.output;
    EXPECT_EQ(render::probeMovie(zoomed).frames, static_cast<int>(plain.frames.size()));
    // The window it reports: "zoom [x0, x1] x [y0, y1] about the epicentre".
    double z[4];
    const auto at = m.output.find("zoom [");
    ASSERT_NE(at, std::string::npos) << m.output;
    ASSERT_EQ(std::sscanf(m.output.c_str() + at, "zoom [%lf, %lf] x [%lf, %lf]", &z[0], &z[1], &z[2], &z[3]), 4) << m.output;

    // In process, the same window: the epicentre at the image's centre, a square of half-width
    // max(3 radius, 5 mean diameters), more pixels per unit length than the whole box.
    const RunFileReader f(copy);
    const EventFilm film = planEventFilm(f, r.scene, {static_cast<int>(k), NAN, NAN, true});
    EXPECT_EQ(film.x_epicentre, cx);
    EXPECT_EQ(film.y_epicentre, cy);
    EXPECT_EQ(film.radius, radius);
    FrameContext ctx = contextFromFile(f, r.scene, d.t);
    const render::Frame frame = buildFrame(d, r.scene, render::needsOf(render::View::Ke), ctx);
    render::RenderSettings full;
    full.width = 320;
    full.height = 240;
    const render::RenderSettings s = eventZoom(film, full, frame, d.r);
    ASSERT_TRUE(s.has_zoom);
    EXPECT_NEAR(s.zx0, z[0], 1e-5 * std::abs(z[0]) + 1e-9);
    EXPECT_NEAR(s.zx1, z[1], 1e-5 * std::abs(z[1]) + 1e-9);
    EXPECT_NEAR(s.zy0, z[2], 1e-5 * std::abs(z[2]) + 1e-9);
    EXPECT_NEAR(s.zy1, z[3], 1e-5 * std::abs(z[3]) + 1e-9);
    double mean_d = 0;
    for (double q : d.r) mean_d += 2 * q / static_cast<double>(d.r.size());
    const double half = std::max(3 * radius, kZoomMinDiameters * mean_d);
    EXPECT_EQ(kZoomMinDiameters, 5);
    EXPECT_GT(3 * radius, kZoomMinDiameters * mean_d) << "the radius sets the window here";
    EXPECT_NEAR(s.zx1 - s.zx0, 2 * half, 1e-12);
    EXPECT_NEAR(s.zy1 - s.zy0, 2 * half, 1e-12);
    const render::Mapping mz = render::worldToPixel(frame, s), mf = render::worldToPixel(frame, full);
    EXPECT_NEAR(mz.px(cx), 0.5 * full.width, 1e-9);
    EXPECT_NEAR(mz.py(cy), 0.5 * full.height, 1e-9);
    EXPECT_GT(mz.scale, 1.25 * mf.scale);

    // Zoomed frames are not the whole box's.
    render::Renderer rz(s), rf(full);
    const std::vector<unsigned char> zoomed_px = rz.draw(frame, render::View::Ke).rgba;
    FrameContext ctx2 = contextFromFile(f, r.scene, d.t);
    EXPECT_NE(zoomed_px, rf.draw(buildFrame(d, r.scene, render::needsOf(render::View::Ke), ctx2), render::View::Ke).rgba);
}

// render::zoomedOn: a square about the point, kept inside the whole view (box + margin).
TEST(EventFilmZoom, TheSquareStaysInsideTheBox) {
    render::Frame f;
    f.has_walls = true;
    f.x_left = 0, f.x_right = 1, f.y_bottom = 0, f.y_top = 0.5;
    render::RenderSettings s;
    const render::WorldRect v = render::fullView(f);
    EXPECT_NEAR(v.x0, -0.03, 1e-15);
    EXPECT_NEAR(v.y1, 0.53, 1e-15);
    // Inside: centred on the point.
    render::RenderSettings z = render::zoomedOn(s, f, 0.4, 0.25, 0.1);
    EXPECT_TRUE(z.has_zoom);
    EXPECT_DOUBLE_EQ(z.zx0, 0.3);
    EXPECT_DOUBLE_EQ(z.zx1, 0.5);
    EXPECT_DOUBLE_EQ(z.zy0, 0.15);
    EXPECT_DOUBLE_EQ(z.zy1, 0.35);
    const render::Mapping m = render::worldToPixel(f, z);
    EXPECT_NEAR(m.px(0.4), 0.5 * s.width, 1e-9);
    EXPECT_NEAR(m.py(0.25), 0.5 * s.height, 1e-9);
    // Near the left wall: shifted, the same size, its left edge at the view's.
    z = render::zoomedOn(s, f, 0.01, 0.25, 0.1);
    EXPECT_DOUBLE_EQ(z.zx0, v.x0);
    EXPECT_DOUBLE_EQ(z.zx1 - z.zx0, 0.2);
    // Wider than the box along y: centred on it along y.
    z = render::zoomedOn(s, f, 0.5, 0.1, 0.4);
    EXPECT_DOUBLE_EQ(0.5 * (z.zy0 + z.zy1), 0.25);
    EXPECT_DOUBLE_EQ(z.zx1 - z.zx0, 0.8);
    // Larger than the whole view: at most half its larger side.
    z = render::zoomedOn(s, f, 0.5, 0.25, 5);
    EXPECT_NEAR(z.zx1 - z.zx0, v.x1 - v.x0, 1e-15);
    EXPECT_THROW(render::zoomedOn(s, f, 0.5, 0.25, 0), std::invalid_argument);
    EXPECT_THROW(render::zoomedOn(s, f, NAN, 0.25, 0.1), std::invalid_argument);
}

TEST_F(EventFilmCli, ErrorsExitTwoAndSayWhatIsWrong) {
    const Facts& r = facts();
    const std::size_t n = r.events.size();
    const std::string mp4 = dir() + "/err.mp4";
    // Without epicentre columns (as recorded before the catalogue measured them), and with NaN ones.
    const std::string bare = copyOf("no-epicentre");
    removeEpicentres(bare);
    const std::string nan = copyOf("nan-epicentre");
    writeEpicentres(nan, std::vector<double>(n, 0.3), std::vector<double>(n, NAN), std::vector<double>(n, 0.05));
    // Without /events/precursors.
    const std::string none = copyOf("no-precursors");
    {
        h5::Handle f = h5::openFile(none, true);
        h5::remove(h5::openGroup(f, layout::kEvents), layout::event::kPrecursors);
    }
    // Without the snapshots of event k's window.
    const std::size_t k = busiest();
    const auto [from, to] = defaultWindow(r, k);
    const std::string gap = copyOf("no-window");
    double before = -INFINITY, after = INFINITY;
    {
        h5::Handle f = h5::openFile(gap, true);
        h5::Handle g = h5::openGroup(f, layout::kSnapshots);
        for (const SnapshotInfo& s : r.snaps) {
            if (s.t >= from && s.t <= to) h5::remove(g, s.name);
            else if (s.t < from) before = std::max(before, s.t);
            else after = std::min(after, s.t);
        }
    }
    ASSERT_TRUE(std::isfinite(before) && std::isfinite(after));
    // Without any snapshot.
    const std::string blank = copyOf("no-snapshots");
    {
        h5::Handle f = h5::openFile(blank, true);
        h5::Handle g = h5::openGroup(f, layout::kSnapshots);
        for (const std::string& name : h5::children(g)) h5::remove(g, name);
    }
    struct Case {
        std::string args;              // after "grainscope movie "
        std::vector<std::string> says; // parts of the message
    };
    const std::vector<Case> cases = {
        {fmt::format("{} --event {}", file(), n),
         {file(), fmt::format("--event {} is out of range", n), fmt::format("{} precursor events", n),
          fmt::format("--event 0 to {}", n - 1)}},
        {fmt::format("{} --event -1", file()), {file(), "--event -1 is out of range"}},
        {none + " --event 0", {none, "no precursor events", "grainscope events"}},
        {fmt::format("{} --event {}", gap, k),
         {gap, fmt::format("no snapshot in the window of event {}", k), fmt::format("t = {:.6g}", before),
          fmt::format("t = {:.6g}", after), "--before/--after"}},
        {fmt::format("{} --event {}", blank, k), {blank, "no snapshots", "output.snapshot_interval"}},
        {fmt::format("{} --event {} --zoom event", bare, k),
         {bare, "--zoom event", measure::kXEpicentre, measure::kYEpicentre, measure::kRadius,
          "rebuild the catalogue with `grainscope events " + bare + "`"}},
        {fmt::format("{} --event {} --zoom event", nan, k),
         {nan, "--zoom event", "not all finite", "rebuild the catalogue with `grainscope events " + nan + "`"}},
        {file() + " --zoom event", {"--zoom event", "--event K"}},
        {file() + " --event 0 --from 1", {"--before/--after", "--from/--to"}},
        {file() + " --before 0.5", {"--before and --after are for --event K"}},
        {file() + " --event 0 --after -1", {"--after -1", ">= 0"}},
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(c.args);
        const auto res = test::runCommand(kGs + " movie " + c.args + " --size 160x120 -o " + mp4);
        EXPECT_EQ(res.code, 2) << res.output;
        for (const std::string& s : c.says) EXPECT_TRUE(contains(res.output, s)) << "expected '" << s << "' in:\n" << res.output;
        EXPECT_FALSE(fs::exists(mp4));
    }
}

} // namespace
} // namespace gs
