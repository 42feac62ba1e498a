// render/: colour maps, views, the GL renderer (pixels of known disks, zoom, HUD region),
// PNG round trip, MP4 frames, the render thread (back-pressure, segments, errors).
#include "render/colormap.h"
#include "helpers.h"
#include "render/gl_context.h"
#include "render/movie.h"
#include "render/pipeline.h"
#include "render/png.h"
#include "render/renderer.h"
#include "render/scene_builder.h"
#include "render/views.h"
#include "render/views/ke.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include <unistd.h>

using namespace gs::render;
namespace fs = std::filesystem;

// Under AddressSanitizer with fast_unwind_on_malloc=0 (tools/sanitize set it until 2026-12-21),
// llvmpipe's LLVM JIT deadlocks: registering a shader's EH frames allocates inside libgcc's FDE
// lookup, and ASan's slow unwinder takes the same libgcc lock again. Those builds render with
// softpipe (no JIT, GL 3.3, slow but enough for these small frames), chosen before the first
// context, so that a run with full stacks (to name a leak's function) still works.
#if defined(__SANITIZE_ADDRESS__)
#define GS_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define GS_TEST_ASAN 1
#endif
#endif
#ifdef GS_TEST_ASAN
static const bool kSoftpipeUnderAsan = [] { return setenv("GALLIUM_DRIVER", "softpipe", 0) == 0; }();
// Mesa keeps one state-tracker manager per process, allocated by the first context and never
// freed: not ours to free, and not a leak that grows.
extern "C" const char* __lsan_default_suppressions() { return "leak:OSMesaCreateContextAttribs\n"; }
#endif
// Under ThreadSanitizer: llvmpipe's rasteriser threads synchronise through Mesa's own futexes,
// which TSan (Mesa is not instrumented) does not see: every report inside libOSMesa is that.
#if defined(__SANITIZE_THREAD__)
#define GS_TEST_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define GS_TEST_TSAN 1
#endif
#endif
#ifdef GS_TEST_TSAN
extern "C" const char* __tsan_default_suppressions() { return "race:libOSMesa.so\n"; }
#endif

namespace {

// Per process (other checkouts may run the suite on this machine at the same time); removed
// when the process's tests pass.
fs::path freshDir(const std::string& name) { return gs::test::scratchDir("render_" + name); }

// Three disks of known positions, radii and kinetic energies in a walled 10 x 10 box.
Frame threeDisks() {
    Frame f;
    f.has_walls = true;
    f.x_left = 0, f.x_right = 10, f.y_bottom = 0, f.y_top = 10;
    f.x = {2.0f, 5.0f, 8.0f};
    f.y = {3.0f, 5.0f, 7.0f};
    f.r = {1.0f, 0.8f, 1.2f};
    f.ke = {1e-2f, 1e-4f, 1e-7f};
    f.t = 1.5, f.f_over_f0 = 0.42, f.strain = 3e-3, f.ekin = 0.0101;
    f.sliding_count = 7, f.contacts_count = 20;
    for (int k = 0; k <= 50; ++k) f.history.push_back({0.01f * k, static_cast<float>(k % 7), 0.001f * k});
    f.title = "three";
    return f;
}

Rgb8 pixel(const Image& img, int x, int y) {
    const std::uint8_t* p = img.at(x, y);
    return {p[0], p[1], p[2]};
}

// Where along a row (dir = +1/-1 in x) or column (in y) the pixel colour crosses halfway between
// the disk's colour and the background: the edge, in pixels from the centre pixel's centre.
double edgeDistance(const Image& img, int cx, int cy, int dx, int dy, Rgb8 inside, Rgb8 outside) {
    // channel with the largest contrast
    const int d[3] = {inside.r - outside.r, inside.g - outside.g, inside.b - outside.b};
    int c = 0;
    for (int k = 1; k < 3; ++k)
        if (std::abs(d[k]) > std::abs(d[c])) c = k;
    auto frac = [&](int k) {
        const std::uint8_t* p = img.at(cx + k * dx, cy + k * dy);
        const int o = c == 0 ? outside.r : c == 1 ? outside.g : outside.b;
        return (p[c] - o) / static_cast<double>(d[c]);
    };
    double prev = frac(0);
    for (int k = 1;; ++k) {
        const int x = cx + k * dx, y = cy + k * dy;
        if (x < 0 || y < 0 || x >= img.w || y >= img.h) return -1;
        const double f = frac(k);
        if (f < 0.5) return (k - 1) + (prev - 0.5) / (prev - f); // linear between the two pixel centres
        prev = f;
    }
}

// The brief asks for the edge within a pixel of the true radius; it is within 0.1 px here, and a
// tighter bound catches a coverage formula that is off by half a pixel.
constexpr double kEdgeTol = 0.35;

bool near(Rgb8 a, Rgb8 b, int tol) {
    return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol;
}

} // namespace

TEST(RenderColormap, EndpointsClampAndMidpoints) {
    EXPECT_EQ(colormap(Colormap::Viridis, 0), (Rgb8{68, 1, 84}));
    EXPECT_EQ(colormap(Colormap::Viridis, 1), (Rgb8{253, 231, 37}));
    EXPECT_EQ(colormap(Colormap::Viridis, -3), colormap(Colormap::Viridis, 0));
    EXPECT_EQ(colormap(Colormap::Viridis, 7), colormap(Colormap::Viridis, 1));
    EXPECT_EQ(colormap(Colormap::Viridis, std::nan("")), colormap(Colormap::Viridis, 0));
    EXPECT_EQ(colormap(Colormap::Diverging, 0.5), (Rgb8{247, 247, 247}));
    // Halfway between two control points is their mean.
    EXPECT_EQ(colormap(Colormap::Viridis, 0.0625), (Rgb8{70, 23, 103}));
    // Viridis gets lighter along the map (perceptual: sum of channels as a rough proxy).
    int last = -1;
    for (int k = 0; k <= 20; ++k) {
        const Rgb8 c = colormap(Colormap::Viridis, k / 20.0);
        const int l = 2 * c.r + 7 * c.g + c.b;
        EXPECT_GT(l, last) << "at t = " << k / 20.0;
        last = l;
    }
}

TEST(RenderViews, NamesParseAndNeeds) {
    for (View v : kAllViews) EXPECT_EQ(parseView(std::string(viewName(v))), v);
    EXPECT_EQ(parseView("ke-hot"), View::KeHot);
    try {
        parseView("kinetic");
        FAIL() << "parseView accepted 'kinetic'";
    } catch (const std::invalid_argument& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("'kinetic'"), std::string::npos) << m;
        for (View v : kAllViews) EXPECT_NE(m.find(std::string(viewName(v))), std::string::npos) << m;
    }
    EXPECT_TRUE(needsOf(View::Ke).kinetic);
    EXPECT_FALSE(needsOf(View::Ke).contacts);
    EXPECT_TRUE(needsOf(View::Status).changed);
    EXPECT_TRUE(needsOf(View::Boxes).boxes);
    EXPECT_TRUE(needsOf(View::Displacement).displacement);
}

bool sameNeeds(const FrameNeeds& a, const FrameNeeds& b) {
    return a.disks == b.disks && a.kinetic == b.kinetic && a.velocity == b.velocity && a.contacts == b.contacts &&
           a.changed == b.changed && a.boxes == b.boxes && a.rotation == b.rotation && a.displacement == b.displacement;
}

// The registry (views/list.h) is the source of truth: every entry is complete, sits at its enum
// value, round-trips through its name, and an unknown name's error lists every registered name.
TEST(RenderViews, RegistryIsCompleteAndConsistent) {
    std::set<std::string> names;
    std::string joined;
    for (std::size_t k = 0; k < kAllViews.size(); ++k) {
        const View v = kAllViews[k];
        const ViewDescriptor& d = describe(v);
        const std::string name(d.name);
        EXPECT_EQ(static_cast<std::size_t>(v), k) << name;
        EXPECT_EQ(d.id, v) << name;
        EXPECT_FALSE(name.empty());
        EXPECT_EQ(name.find_first_of(" ,'\"\t"), std::string::npos) << "'" << name << "'"; // a word in lists
        EXPECT_FALSE(d.help.empty()) << name;
        EXPECT_NE(d.build, nullptr) << name;
        EXPECT_TRUE(d.needs.disks) << name;
        EXPECT_EQ(viewName(v), d.name);
        EXPECT_EQ(parseView(name), v) << name;
        EXPECT_TRUE(sameNeeds(needsOf(v), d.needs)) << name;
        EXPECT_TRUE(names.insert(name).second) << "two views named " << name;
        joined += (joined.empty() ? "" : ", ") + name;
    }
    EXPECT_EQ(viewNames(), joined);
    try {
        parseView("kinetic");
        FAIL() << "parseView accepted 'kinetic'";
    } catch (const std::invalid_argument& e) {
        EXPECT_EQ(std::string(e.what()), "unknown view 'kinetic': expected one of " + joined);
    }
    // Every view draws something on a frame that holds what it needs (and only that).
    Frame f;
    f.has_walls = true;
    f.x = {0.3f, 0.7f};
    f.y = {0.5f, 0.5f};
    f.r = {0.2f, 0.2f};
    for (View v : kAllViews) {
        Scene s;
        std::vector<float> scratch;
        buildScene(f, worldToPixel(f, RenderSettings{}), v, s, scratch);
        EXPECT_GE(s.lines.size(), 4u) << viewName(v); // the walls, after the view
        EXPECT_FALSE(s.legend.title.empty()) << viewName(v);
    }
    // Rotation and displacement with nothing to measure yet (before the loading: zeros) say
    // so, instead of a colour bar of +-1e-12.
    f.rotation = {0.0f, 0.0f};
    f.dx = {0.0f, 0.0f};
    f.dy = {0.0f, 0.0f};
    for (View v : {View::Rotation, View::Displacement}) {
        Scene s;
        std::vector<float> scratch;
        buildScene(f, worldToPixel(f, RenderSettings{}), v, s, scratch);
        ASSERT_FALSE(s.legend.notes.empty()) << viewName(v);
        EXPECT_EQ(s.legend.notes.back(), "none yet: measured from the loading's start") << viewName(v);
        EXPECT_FALSE(s.legend.has_bar) << viewName(v) << ": no colour bar";
    }
}

// A fixed colour range (a film's whole length): the same value gets the same colour in every
// frame, whatever each frame's own extreme; without it, the scale follows each frame. The
// legend says which is in force. movie --range run takes the largest top of its frames.
TEST(RenderViews, AFixedColourRangeHoldsOverFrames) {
    auto frame = [](float ke_max, float rot_max, float d_max) {
        Frame f;
        f.has_walls = true;
        f.x = {0.2f, 0.5f, 0.8f};
        f.y = {0.5f, 0.5f, 0.5f};
        f.r = {0.1f, 0.1f, 0.1f};
        f.ke = {1e-9f, 1e-7f, ke_max};
        f.rotation = {0.01f, -0.02f, rot_max};
        f.dx = {0.001f, 0.002f, d_max};
        f.dy = {0.0f, 0.0f, 0.0f};
        return f;
    };
    const Frame calm = frame(1e-6f, 0.05f, 0.004f), wild = frame(1e-3f, 0.5f, 0.04f);
    auto colour = [](const Frame& f, View v, const ColourRange* range, std::size_t disk, Scene* keep = nullptr) {
        Scene s;
        std::vector<float> scratch;
        buildScene(f, worldToPixel(f, RenderSettings{}), v, s, scratch, range);
        if (keep) *keep = s;
        const auto& c = s.disks.at(disk).rgba;
        return std::array<int, 3>{c[0], c[1], c[2]};
    };
    const ColourRange ke_range{1e-12, 1e-3, "--range"}, rot_range{-0.5, 0.5, "--range"}, d_range{0, 0.04, "--range"};
    for (const auto& [v, range] : std::vector<std::pair<View, ColourRange>>{
             {View::Ke, ke_range}, {View::Rotation, rot_range}, {View::Displacement, d_range}}) {
        // Disk 1 holds the same value in both frames: one colour with the range, two without.
        EXPECT_EQ(colour(calm, v, &range, 1), colour(wild, v, &range, 1)) << viewName(v);
        EXPECT_NE(colour(calm, v, nullptr, 1), colour(wild, v, nullptr, 1)) << viewName(v);
        Scene s;
        colour(calm, v, &range, 0, &s);
        ASSERT_GE(s.legend.notes.size(), 2u) << viewName(v);
        EXPECT_EQ(s.legend.notes.back(), "(--range)") << viewName(v);
        EXPECT_EQ(s.legend.notes[s.legend.notes.size() - 2].rfind("fixed ", 0), 0u) << s.legend.notes[0];
        colour(calm, v, nullptr, 0, &s);
        bool per_frame = false;
        for (const auto& n : s.legend.notes) per_frame = per_frame || n.find("this frame's") != std::string::npos;
        EXPECT_TRUE(per_frame) << viewName(v) << ": the legend says the scale follows each frame";
    }
    // The ke colour under a fixed range is keColor on that range's log scale.
    const std::array<int, 3> expect = [&] {
        const Rgb8 c = keColor(1e-7, KeScale{-12, -3});
        return std::array<int, 3>{c.r, c.g, c.b};
    }();
    EXPECT_EQ(colour(calm, View::Ke, &ke_range, 1), expect);
    // Each frame's own top, and the ranges a top gives.
    EXPECT_FLOAT_EQ(static_cast<float>(ownScaleTop(wild, View::Ke)), 1e-3f);
    EXPECT_FLOAT_EQ(static_cast<float>(ownScaleTop(wild, View::Rotation)), 0.5f); // the 99th percentile of 3 values
    EXPECT_EQ(ownScaleTop(wild, View::Sliding), 0);
    const ColourRange k = rangeFromTop(View::Ke, 1e-3), r = rangeFromTop(View::Rotation, 0.5),
                      d = rangeFromTop(View::Displacement, 0.04);
    EXPECT_DOUBLE_EQ(k.lo, 1e-9);
    EXPECT_DOUBLE_EQ(k.hi, 1e-3);
    EXPECT_DOUBLE_EQ(r.lo, -0.5);
    EXPECT_DOUBLE_EQ(d.lo, 0);
    EXPECT_DOUBLE_EQ(d.hi, 0.04);
    EXPECT_TRUE(hasColourScale(View::Ke) && hasColourScale(View::Rotation) && hasColourScale(View::Displacement));
    EXPECT_FALSE(hasColourScale(View::Sliding) || hasColourScale(View::Status) || hasColourScale(View::Forces));
}

TEST(RenderContext, ReportsGLVersionAndRenderer) {
    const GLInfo info = probeGLInfo();
    std::printf("[ GL       ] %s (vendor %s)\n", info.summary().c_str(), info.vendor.c_str());
    EXPECT_EQ(info.backend, "OSMesa");
    EXPECT_FALSE(info.renderer.empty());
    int major = 0;
    std::sscanf(info.version.c_str(), "%d", &major);
    EXPECT_GE(major, 3) << info.version;
}

TEST(RenderDraw, ThreeDisksHaveTheirColoursBackgroundAndRadius) {
    RenderSettings s;
    s.width = 640, s.height = 480, s.hud = false, s.legend = false;
    Renderer r(s);
    const Frame f = threeDisks();
    const Image& img = r.draw(f, View::Ke);
    ASSERT_EQ(img.w, 640);
    ASSERT_EQ(img.h, 480);

    // The mapping, worked out by hand: box 10 + 2 x 3 % margin = 10.6 fits 480 px; centred in x.
    const double scale = 480 / 10.6;
    const Mapping m = worldToPixel(f, s);
    EXPECT_NEAR(m.scale, scale, 1e-9);
    EXPECT_NEAR(m.px(-0.3), 80, 1e-9);
    EXPECT_NEAR(m.py(10.3), 0, 1e-9);

    const KeScale ks = keScale(f);
    EXPECT_NEAR(ks.hi, -2, 1e-6);
    EXPECT_NEAR(ks.lo, -8, 1e-6);
    const Rgb8 expected[3] = {colormap(Colormap::Viridis, 1.0), colormap(Colormap::Viridis, 4.0 / 6),
                              colormap(Colormap::Viridis, 1.0 / 6)};
    for (int i = 0; i < 3; ++i) {
        const double px = m.px(f.x[i]), py = m.py(f.y[i]);
        const int cx = static_cast<int>(px), cy = static_cast<int>(py);
        EXPECT_EQ(pixel(img, cx, cy), keColor(f.ke[i], ks)) << "disk " << i;
        EXPECT_TRUE(near(pixel(img, cx, cy), expected[i], 1)) << "disk " << i;
        EXPECT_EQ(img.at(cx, cy)[3], 255);
        // The edge in four directions, within kEdgeTol pixels of the true radius (measured from the
        // centre pixel's centre, which is off the disk's centre by < 0.5 px: corrected here).
        const double rpx = f.r[i] * scale;
        const double ox = cx + 0.5 - px, oy = cy + 0.5 - py;
        EXPECT_NEAR(edgeDistance(img, cx, cy, +1, 0, expected[i], kBackground) + ox, rpx, kEdgeTol) << "disk " << i;
        EXPECT_NEAR(edgeDistance(img, cx, cy, -1, 0, expected[i], kBackground) - ox, rpx, kEdgeTol) << "disk " << i;
        EXPECT_NEAR(edgeDistance(img, cx, cy, 0, +1, expected[i], kBackground) + oy, rpx, kEdgeTol) << "disk " << i;
        EXPECT_NEAR(edgeDistance(img, cx, cy, 0, -1, expected[i], kBackground) - oy, rpx, kEdgeTol) << "disk " << i;
        // Just outside the radius (1.5 px) is background.
        EXPECT_EQ(pixel(img, static_cast<int>(px + rpx + 1.5), cy), kBackground) << "disk " << i;
    }
    // Background: letterbox margin, an empty spot inside the box; every pixel opaque.
    EXPECT_EQ(pixel(img, 10, 240), kBackground);
    EXPECT_EQ(pixel(img, static_cast<int>(m.px(8)), static_cast<int>(m.py(2))), kBackground);
    // The walls are drawn where they are (2 px dark lines).
    const Rgb8 wall = pixel(img, static_cast<int>(m.px(0)), static_cast<int>(m.py(5)));
    EXPECT_LT(wall.r, 160) << "no wall at x = 0";
    const Rgb8 top = pixel(img, static_cast<int>(m.px(5)), static_cast<int>(m.py(10)));
    EXPECT_LT(top.r, 160) << "no wall at y = 10";
    for (std::size_t k = 3; k < img.rgba.size(); k += 4) ASSERT_EQ(img.rgba[k], 255) << "alpha at byte " << k;
}

// Insets: the packing fitted in the columns between them (the workbench's panels stand in the
// insets and cover none of the box).
TEST(RenderDraw, InsetsKeepTheirColumnsFreeOfThePacking) {
    const Frame f = threeDisks();
    RenderSettings s;
    s.width = 640, s.height = 480, s.hud = false, s.legend = false;
    s.inset_left = 200, s.inset_right = 100;
    const Mapping m = worldToPixel(f, s);
    // The box 10 + 2 x 3 % margin = 10.6 fits the 340 px between the insets, centred in height.
    EXPECT_NEAR(m.scale, 340 / 10.6, 1e-9);
    EXPECT_NEAR(m.px(-0.3), 200, 1e-9);
    EXPECT_NEAR(m.px(10.3), 540, 1e-9);
    EXPECT_NEAR(m.py(5), 240, 1e-9);
    Renderer r(s);
    const Image& img = r.draw(f, View::Ke);
    for (int y = 0; y < 480; y += 3)
        for (int x : {0, 100, 199, 541, 600, 639}) ASSERT_EQ(pixel(img, x, y), kBackground) << x << ", " << y;
    EXPECT_LT(pixel(img, static_cast<int>(m.px(0)), static_cast<int>(m.py(5))).r, 160) << "no wall at x = 0";
    EXPECT_LT(pixel(img, static_cast<int>(m.px(10)) - 1, static_cast<int>(m.py(5))).r, 160) << "no wall at x = 10";
    // A zoom rectangle too fills the columns between, not the image.
    s.has_zoom = true, s.zx0 = 0, s.zy0 = 0, s.zx1 = 4, s.zy1 = 4;
    const Mapping z = worldToPixel(f, s);
    EXPECT_NEAR(z.scale, 340 / 4.0, 1e-9);
    EXPECT_NEAR(z.px(0), 200, 1e-9);
    EXPECT_NEAR(z.px(4), 540, 1e-9);
    // Insets that leave too little: the whole width.
    s.has_zoom = false, s.inset_left = 400, s.inset_right = 300;
    EXPECT_NEAR(worldToPixel(f, s).scale, 480 / 10.6, 1e-9);
}

TEST(RenderDraw, ZoomMapsTheRectangleOntoTheImage) {
    const Frame f = threeDisks();
    // [0, 8] x [1, 7] at 640 x 480: 80 px per unit; and [4, 6] x [4.25, 5.75]: 320 px per unit,
    // where disk 1 (r = 0.8) is 256 px: larger than a GL point, drawn as a quad.
    struct Case {
        double x0, y0, x1, y1;
    };
    for (Case c : {Case{0, 1, 8, 7}, Case{4, 4.25, 6, 5.75}}) {
        RenderSettings s;
        s.width = 640, s.height = 480, s.hud = false, s.legend = false;
        s.has_zoom = true, s.zx0 = c.x0, s.zy0 = c.y0, s.zx1 = c.x1, s.zy1 = c.y1;
        Renderer r(s);
        const Image& img = r.draw(f, View::Ke);
        const double scale = 640 / (c.x1 - c.x0);
        const Mapping m = worldToPixel(f, s);
        EXPECT_NEAR(m.scale, scale, 1e-9);
        EXPECT_NEAR(m.px(c.x0), 0, 1e-9);
        EXPECT_NEAR(m.py(c.y1), 0, 1e-9);
        EXPECT_NEAR(m.px(c.x1), 640, 1e-9);
        EXPECT_NEAR(m.py(c.y0), 480, 1e-9);
        const KeScale ks = keScale(f);
        // disk 1 at (5, 5)
        const double px = (5 - c.x0) * scale, py = (c.y1 - 5) * scale;
        const int cx = static_cast<int>(px), cy = static_cast<int>(py);
        const Rgb8 col = keColor(f.ke[1], ks);
        EXPECT_EQ(pixel(img, cx, cy), col);
        const double rpx = 0.8 * scale, ox = cx + 0.5 - px;
        EXPECT_NEAR(edgeDistance(img, cx, cy, +1, 0, col, kBackground) + ox, rpx, kEdgeTol) << "zoom " << c.x0;
        EXPECT_NEAR(edgeDistance(img, cx, cy, -1, 0, col, kBackground) - ox, rpx, kEdgeTol) << "zoom " << c.x0;
        // Disk 0 at (2, 3), r = 1: inside the first zoom, outside the second.
        if (c.x0 == 0) {
            EXPECT_EQ(pixel(img, static_cast<int>(2 * scale), static_cast<int>((7 - 3) * scale)), keColor(f.ke[0], ks));
        }
        EXPECT_EQ(pixel(img, 2, 2), kBackground);
    }
}

// A frame with everything the overlays write: a long title, notes (an event film's), a
// history, every view's data.
Frame busyFrame() {
    Frame f = threeDisks();
    f.title = "biaxial_paper_with_a_long_name";
    f.step = 26375982, f.t = 127.2197, f.f_over_f0 = 2.20823, f.strain = 0.0312, f.ekin = 2.5e-10;
    f.sliding_count = 6961, f.contacts_count = 32361;
    f.notes = {"precursor 0 of 24: f/f0 = 1.67600", "t = 92.745 .. 92.815, M_s 6781 -> 4155"};
    f.vx = {1, 0, -1};
    f.vy = {0, 1, 0};
    f.rotation = {0.1f, -0.2f, 0};
    f.dx = f.dy = {0.01f, 0.02f, 0};
    f.contacts = {FrameContact{0, 1, 3.5f, 4.0f, 1.0f, 1, true}, FrameContact{1, 2, 6.5f, 6.0f, 0.5f, 2, false}};
    f.changed_since = 1.0;
    f.boxes.nx = f.boxes.ny = 2, f.boxes.wx = f.boxes.wy = 5, f.boxes.counts = {0, 1, 2, 3};
    return f;
}

// The HUD and the legend never cover a disk or a wall, nor clip or overlap their text, at the
// sizes films and figures are made at: the scene drawn without them has only background under
// their rectangles; every piece of text they wrote lies inside its overlay and clear of the
// others; the text scales with the image.
TEST(RenderHud, OverlaysLieBesideThePackingAndTheirTextFitsAtEverySize) {
    const Frame f = busyFrame();
    const std::pair<int, int> sizes[] = {{640, 360}, {1280, 720}, {1920, 1080}, {1024, 1024}, {720, 1280}, {640, 480}};
    for (const auto& [w, h] : sizes) {
        RenderSettings s;
        s.width = w, s.height = h;
        Renderer r(s);
        for (View v : kAllViews) {
            const std::string where = std::to_string(w) + "x" + std::to_string(h) + " " + std::string(viewName(v));
            r.draw(f, v);
            const FrameLayout& L = r.layout();
            const PixelRect hud = r.hudRegion(), legend = r.legendRegion();
            ASSERT_NE(L.arrangement, Arrangement::Bare) << where << ": " << L.dropped;
            ASSERT_GT(hud.height(), 0) << where;
            ASSERT_GT(legend.height(), 0) << where;
            EXPECT_FLOAT_EQ(L.ui.font, 13.0f * std::max(1.0f, std::min(w, h) / 720.0f)) << where;
            // Nothing of the packing (disks, walls) under an overlay.
            const Image& bare = r.drawWithoutOverlays(f, v);
            long long under = 0;
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x)
                    if ((hud.contains(x, y) || legend.contains(x, y)) && pixel(bare, x, y) != kBackground) ++under;
            EXPECT_EQ(under, 0) << where << ": pixels of the packing under the HUD or the legend";
            // The packing keeps most of its size: at least 60 % of the scale it has alone.
            RenderSettings alone = s;
            alone.hud = alone.legend = false;
            EXPECT_GE(worldToPixel(f, s).scale, 0.6 * worldToPixel(f, alone).scale) << where;
            // The text: inside its overlay, clear of the other text there.
            r.draw(f, v);
            const std::vector<TextBox> text = r.lastText();
            ASSERT_GE(text.size(), 12u) << where;
            for (const TextBox& t : text) {
                EXPECT_TRUE(t.x0 >= t.region.x0 && t.y0 >= t.region.y0 && t.x1 <= t.region.x1 && t.y1 <= t.region.y1)
                    << where << ": \"" << t.text << "\" [" << t.x0 << ", " << t.x1 << "] x [" << t.y0 << ", " << t.y1
                    << "] leaves its overlay [" << t.region.x0 << ", " << t.region.x1 << "] x [" << t.region.y0
                    << ", " << t.region.y1 << "]";
                EXPECT_TRUE(hud.contains(static_cast<int>(t.x0), static_cast<int>(t.y0)) ||
                            legend.contains(static_cast<int>(t.x0), static_cast<int>(t.y0)))
                    << where << ": \"" << t.text << "\"";
            }
            for (std::size_t i = 0; i < text.size(); ++i)
                for (std::size_t j = i + 1; j < text.size(); ++j) {
                    const TextBox &a = text[i], &b = text[j];
                    const bool overlap = a.x0 < b.x1 - 0.5f && b.x0 < a.x1 - 0.5f && a.y0 < b.y1 - 0.5f && b.y0 < a.y1 - 0.5f;
                    EXPECT_FALSE(overlap) << where << ": \"" << a.text << "\" overlaps \"" << b.text << "\"";
                }
        }
    }
}

// The layout's choices: side columns for wide images, one column for square and tall ones, the
// workbench's fixed columns with insets, the overlays left out (and saying so) where an image
// is too small for them; each overlay off gives the packing its room.
TEST(RenderHud, TheLayoutFitsTheImage) {
    const Frame f = busyFrame();
    auto layoutAt = [&](int w, int h, bool hud = true, bool legend = true) {
        RenderSettings s;
        s.width = w, s.height = h, s.hud = hud, s.legend = legend;
        return frameLayout(f, s);
    };
    EXPECT_EQ(layoutAt(1280, 720).arrangement, Arrangement::Columns);
    EXPECT_EQ(layoutAt(1920, 1080).arrangement, Arrangement::Columns);
    EXPECT_EQ(layoutAt(1024, 1024).arrangement, Arrangement::Column);
    EXPECT_EQ(layoutAt(720, 1280).arrangement, Arrangement::Column);
    // At 1280x720 the columns fit beside the square packing: it keeps its whole height.
    RenderSettings wide;
    RenderSettings alone = wide;
    alone.hud = alone.legend = false;
    EXPECT_DOUBLE_EQ(worldToPixel(f, wide).scale, worldToPixel(f, alone).scale);
    const FrameLayout w = layoutAt(1280, 720);
    EXPECT_LE(w.hud.x1, w.picture.x0);
    EXPECT_LE(w.picture.x1, w.legend.x0);
    // Too small: left out, and said.
    const FrameLayout tiny = layoutAt(320, 240);
    EXPECT_EQ(tiny.arrangement, Arrangement::Bare);
    EXPECT_NE(tiny.dropped.find("320x240"), std::string::npos) << tiny.dropped;
    EXPECT_TRUE(layoutAt(320, 240, false, false).dropped.empty());
    // The workbench's insets keep their fixed places.
    RenderSettings inset;
    inset.inset_left = inset.inset_right = 356;
    inset.width = 1600, inset.height = 900;
    const FrameLayout in = frameLayout(f, inset);
    EXPECT_EQ(in.arrangement, Arrangement::Inset);
    EXPECT_EQ(in.picture.x0, 356);
    EXPECT_EQ(in.picture.x1, 1600 - 356);
    EXPECT_EQ(in.hud.x0, 8);
    EXPECT_EQ(in.hud.y1, 308);
    EXPECT_EQ(in.legend.x1, 1600 - 8);
    EXPECT_EQ(in.ui.u, 1.0f);
}

// A film keeps its first frame's layout (RenderSettings::hold_layout) when the box changes its
// shape; a still is laid out for its own frame.
TEST(RenderHud, AFilmHoldsItsFirstFramesLayout) {
    const Frame square = busyFrame();
    Frame wide = square;
    wide.x_right = 40; // a box four times wider than tall
    RenderSettings s; // 1280x720: the square box leaves room for side columns, the wide one does not
    Renderer still(s);
    still.draw(square, View::Ke);
    const FrameLayout first = still.layout();
    still.draw(wide, View::Ke);
    EXPECT_NE(still.layout().picture.x0, first.picture.x0) << "a still is laid out for its own frame";
    s.hold_layout = true;
    Renderer film(s);
    film.draw(square, View::Ke);
    film.draw(wide, View::Ke);
    EXPECT_EQ(film.layout().arrangement, first.arrangement);
    EXPECT_EQ(film.layout().picture.x0, first.picture.x0);
    EXPECT_EQ(film.layout().hud.y1, first.hud.y1);
    const Mapping m = worldToPixel(wide, s, &first.picture);
    EXPECT_GE(m.px(wide.x_left), first.picture.x0); // the wide box fitted into the held picture
    EXPECT_LE(m.px(wide.x_right), first.picture.x1 + 1e-9);
    const Image& bare = film.drawWithoutOverlays(wide, View::Ke);
    long long under = 0;
    for (int y = 0; y < s.height; ++y)
        for (int x = 0; x < s.width; ++x)
            if ((first.hud.contains(x, y) || first.legend.contains(x, y)) && pixel(bare, x, y) != kBackground) ++under;
    EXPECT_EQ(under, 0);
}

// What the layout measures is what ImGui draws: the wrapped lines of a text.
TEST(RenderHud, WrappedLinesCountAsImGuiWraps) {
    const UiMetrics ui = uiMetrics(1280, 720);
    EXPECT_EQ(ui.u, 1.0f);
    EXPECT_EQ(wrappedLines("", 100, ui), 1);
    EXPECT_EQ(wrappedLines("abc def", 7 * 7, ui), 1);  // 7 characters in 7 advances
    EXPECT_EQ(wrappedLines("abc defg", 7 * 7, ui), 2);
    EXPECT_EQ(wrappedLines("abcdefghij", 7 * 4, ui), 3); // a long word is broken
    EXPECT_EQ(uiMetrics(1920, 1080).u, 1.5f);
    EXPECT_EQ(uiMetrics(640, 360).u, 1.0f);
}

// The kinetic-energy bar has a tick a decade: on a narrow legend their labels ("1e-17" ...)
// ran into each other. Only labels that fit are written, every k-th from the largest value.
TEST(RenderHud, TickLabelsThatWouldOverlapAreThinnedKeepingTheLargest) {
    std::vector<float> x, w(7, 30.0f);
    for (int k = 0; k < 7; ++k) x.push_back(20.0f + 25.0f * k); // 25 px apart, 30 px labels
    const auto kept = visibleTickLabels(x, w, 0.0f, 200.0f, 6.0f);
    ASSERT_FALSE(kept.empty());
    EXPECT_EQ(kept.back(), 6u);
    EXPECT_EQ(kept, (std::vector<std::size_t>{0, 2, 4, 6})); // stride 2: 50 px apart
    for (std::size_t q = 1; q < kept.size(); ++q) {
        const float l0 = std::clamp(x[kept[q - 1]] - 15.0f, 0.0f, 170.0f), l1 = std::clamp(x[kept[q]] - 15.0f, 0.0f, 170.0f);
        EXPECT_GE(l1, l0 + 30.0f + 6.0f) << q;
    }
    // Room for all: all are kept; one label alone: kept; none: none.
    EXPECT_EQ(visibleTickLabels({0, 100, 200}, {30, 30, 30}, 0, 230, 6).size(), 3u);
    EXPECT_EQ(visibleTickLabels({50}, {300}, 0, 100, 6), (std::vector<std::size_t>{0}));
    EXPECT_TRUE(visibleTickLabels({}, {}, 0, 100, 6).empty());
}

// Velocity arrows stop at the walls: a disk next to the right wall moving right has an arrow
// a mean diameter long, which would reach past the wall; nothing is drawn beyond it.
TEST(RenderDraw, VelocityArrowsAreCutAtTheWalls) {
    Frame f = threeDisks();
    f.x[2] = 9.0f, f.y[2] = 5.0f, f.r[2] = 0.5f; // mean r 0.77: the arrow reaches x = 10.5
    f.vx = {0, 0, 1}, f.vy = {0, 0, 0};
    RenderSettings s;
    s.width = 640, s.height = 480, s.hud = false, s.legend = false;
    Renderer r(s);
    const Mapping m = worldToPixel(f, s);
    const Image& img = r.draw(f, View::Velocity);
    const int wall = static_cast<int>(m.px(10)), row = static_cast<int>(m.py(5));
    EXPECT_NE(pixel(img, wall - 3, row), kLightGrey) << "no arrow inside the box";
    for (int x = wall + 2; x < static_cast<int>(m.px(11.5)); ++x)
        for (int y = row - 6; y <= row + 6; ++y) ASSERT_EQ(pixel(img, x, y), kBackground) << "arrow past the wall at x " << x;
}

TEST(RenderDraw, ViewsDifferWhereTheyShouldAndKeHotIsBlackAboveTheMean) {
    Frame f = threeDisks();
    f.contacts = {FrameContact{0, 1, 3.5f, 4.0f, 2.0f, 1, false}, FrameContact{1, 2, 6.5f, 6.0f, 1.0f, 0, true}};
    RenderSettings s;
    s.width = 640, s.height = 480, s.hud = false, s.legend = false;
    Renderer r(s);
    const Mapping m = worldToPixel(f, s);
    auto at = [&](const Image& img, double x, double y) {
        return pixel(img, static_cast<int>(m.px(x)), static_cast<int>(m.py(y)));
    };
    {
        const Image& img = r.draw(f, View::KeHot); // mean ke ~ 3.4e-3: only disk 0 above
        EXPECT_EQ(at(img, 2, 3), kBlack);
        EXPECT_EQ(at(img, 5, 5), kLightGrey);
        EXPECT_EQ(at(img, 8, 7), kLightGrey);
    }
    {
        const Image& img = r.draw(f, View::Sliding);
        EXPECT_EQ(at(img, 3.5, 4.0), kSlidingRed);
        EXPECT_EQ(at(img, 6.5, 6.0), kBackground); // closed contact: no dot
    }
    {
        const Image& img = r.draw(f, View::Status);
        EXPECT_EQ(at(img, 3.5, 4.0), kSlidingStatus);
        EXPECT_EQ(at(img, 6.5, 6.0), kClosedBlue);
    }
    {
        // The segment from disk 0 to disk 1, on its midpoint: its colour is fn / mean fn on the
        // Heat map over 0 .. 3 (fn 1 of the contacts' mean 0.75 here, if both have fn > 0).
        double sum = 0;
        int m = 0;
        for (const FrameContact& c : f.contacts)
            if (c.fn > 0) sum += c.fn, ++m;
        const Image& img = r.draw(f, View::Forces);
        const Rgb8 mid = at(img, 3.5, 4.0), want = colormap(Colormap::Heat, f.contacts[0].fn / (sum / m) / 3);
        EXPECT_NEAR(mid.r, want.r, 3);
        EXPECT_NEAR(mid.g, want.g, 3);
        EXPECT_NEAR(mid.b, want.b, 3);
    }
}

TEST(RenderPng, RoundTripAndErrors) {
    const fs::path d = freshDir("png");
    RenderSettings s;
    s.width = 320, s.height = 240;
    Renderer r(s);
    const Image& img = r.draw(threeDisks(), View::Ke);
    const std::string path = (d / "a.png").string();
    writePng(path, img);
    const Image back = readPng(path);
    EXPECT_EQ(back.w, img.w);
    EXPECT_EQ(back.h, img.h);
    EXPECT_TRUE(back.rgba == img.rgba);
    const std::string bad = (d / "missing" / "b.png").string();
    try {
        writePng(bad, img);
        FAIL() << "wrote into a missing directory";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos) << e.what();
    }
    EXPECT_THROW(readPng(bad), std::runtime_error);
    fs::remove_all(d);
}

TEST(RenderMovie, TwelveFramesProbeBack) {
    const fs::path d = freshDir("movie");
    const std::string path = (d / "m.mp4").string();
    RenderSettings s;
    s.width = 320, s.height = 240;
    Renderer r(s);
    Frame f = threeDisks();
    {
        MovieWriter mw(path, 320, 240, MovieSettings{});
        for (int k = 0; k < 12; ++k) {
            f.x[1] = 5.0f + 0.2f * k;
            mw.add(r.draw(f, View::Ke));
        }
        EXPECT_EQ(mw.frames(), 12);
        mw.finish();
    }
    const MovieProbe p = probeMovie(path);
    EXPECT_EQ(p.frames, 12);
    EXPECT_EQ(p.w, 320);
    EXPECT_EQ(p.h, 240);
    EXPECT_NEAR(p.fps, 30, 1e-6);
    EXPECT_EQ(p.codec, "h264");
    EXPECT_EQ(p.pix_fmt, "yuv420p");
    EXPECT_TRUE(p.bt709);
    EXPECT_TRUE(p.moov_first) << "not faststart";
    EXPECT_THROW(MovieWriter((d / "odd.mp4").string(), 321, 240), std::invalid_argument);
    const std::string bad = (d / "missing" / "m.mp4").string();
    try {
        MovieWriter mw(bad, 320, 240);
        FAIL() << "opened a movie in a missing directory";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
    EXPECT_THROW(probeMovie(bad), std::runtime_error);
    fs::remove_all(d);
}

namespace {
long countPngs(const fs::path& dir) {
    long n = 0;
    for (const auto& e : fs::directory_iterator(dir)) n += e.path().extension() == ".png";
    return n;
}
} // namespace

TEST(RenderPipeline, BackPressureBlocksAndEveryFrameArrives) {
    const fs::path d = freshDir("pipeline");
    PipelineSettings ps;
    ps.render.width = 320, ps.render.height = 240;
    ps.queue_capacity = 2;
    ps.outputs = {ViewOutput{View::Ke, (d / "ke").string(), (d / "ke.mp4").string()},
                  ViewOutput{View::Sliding, (d / "sliding").string(), ""}};
    constexpr int kFrames = 10;
    static constexpr int kDelayMs = 40;
    ps.before_frame = [](const Frame&) { std::this_thread::sleep_for(std::chrono::milliseconds(kDelayMs)); };
    RenderPipeline p(ps);
    EXPECT_TRUE(p.needs().kinetic);
    EXPECT_TRUE(p.needs().contacts);
    double blocked_ms = 0;
    for (int k = 0; k < kFrames; ++k) {
        Frame f = threeDisks();
        f.step = k;
        const auto t0 = std::chrono::steady_clock::now();
        EXPECT_TRUE(p.submit(std::move(f)));
        blocked_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        EXPECT_LE(p.maxQueued(), 2u);
    }
    // With 2 waiting and 1 being drawn, the last 7 submits each wait for one slow frame.
    EXPECT_GT(blocked_ms, 0.8 * (kFrames - 3) * kDelayMs) << "submit did not block";
    p.close();
    EXPECT_FALSE(p.submit(threeDisks()));
    EXPECT_EQ(p.framesDone(), kFrames);
    EXPECT_EQ(countPngs(d / "ke"), kFrames);
    EXPECT_EQ(countPngs(d / "sliding"), kFrames);
    EXPECT_TRUE(fs::exists(d / "ke" / "frame_000000.png"));
    EXPECT_TRUE(fs::exists(d / "ke" / "frame_000009.png"));
    EXPECT_EQ(probeMovie((d / "ke.mp4").string()).frames, kFrames);
    fs::remove_all(d);
}

TEST(RenderPipeline, SegmentMoviesGetTheirFrames) {
    const fs::path d = freshDir("segments");
    PipelineSettings ps;
    ps.render.width = 320, ps.render.height = 240;
    ps.outputs = {ViewOutput{View::Ke, "", (d / "all.mp4").string()}};
    RenderPipeline p(ps);
    EXPECT_FALSE(p.needs().contacts);
    const std::string a = (d / "precursor_1.mp4").string(), b = (d / "precursor_2.mp4").string();
    p.openMovie(View::Status, a);
    EXPECT_TRUE(p.needs().contacts);
    for (int k = 0; k < 3; ++k) p.submit(threeDisks());
    p.closeMovie(View::Status);
    for (int k = 0; k < 2; ++k) p.submit(threeDisks());
    p.openMovie(View::Status, b);
    for (int k = 0; k < 4; ++k) p.submit(threeDisks());
    p.close(); // closes b
    EXPECT_EQ(probeMovie(a).frames, 3);
    EXPECT_EQ(probeMovie(b).frames, 4);
    EXPECT_EQ(probeMovie((d / "all.mp4").string()).frames, 9);
    fs::remove_all(d);
}

TEST(RenderPipeline, ErrorsNameThePath) {
    const fs::path d = freshDir("errors");
    {   // a PNG directory that cannot be created (a regular file is in the way)
        std::ofstream(d / "file") << "x";
        PipelineSettings ps;
        ps.render.width = 320, ps.render.height = 240;
        const std::string bad = (d / "file" / "frames").string();
        ps.outputs = {ViewOutput{View::Ke, bad, ""}};
        try {
            RenderPipeline p(ps);
            FAIL() << "created a PNG directory under a file";
        } catch (const std::runtime_error& e) {
            EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
        }
    }
    {   // the directory disappears: the render thread's failure surfaces at submit or close
        PipelineSettings ps;
        ps.render.width = 320, ps.render.height = 240;
        const fs::path gone = d / "gone";
        ps.outputs = {ViewOutput{View::Ke, gone.string(), ""}};
        RenderPipeline p(ps);
        fs::remove_all(gone);
        std::string msg;
        try {
            for (int k = 0; k < 20; ++k) p.submit(threeDisks());
            p.close();
        } catch (const std::runtime_error& e) {
            msg = e.what();
        }
        EXPECT_NE(msg.find((gone / "frame_000000.png").string()), std::string::npos) << msg;
        EXPECT_THROW(p.submit(threeDisks()), std::runtime_error); // sticky
    }
    {   // a segment movie that cannot be opened
        PipelineSettings ps;
        ps.render.width = 320, ps.render.height = 240;
        RenderPipeline p(ps);
        const std::string bad = (d / "missing" / "seg.mp4").string();
        p.openMovie(View::Ke, bad);
        std::string msg;
        try {
            for (int k = 0; k < 20; ++k) p.submit(threeDisks());
            p.close();
        } catch (const std::runtime_error& e) {
            msg = e.what();
        }
        EXPECT_NE(msg.find(bad), std::string::npos) << msg;
    }
    fs::remove_all(d);
}
