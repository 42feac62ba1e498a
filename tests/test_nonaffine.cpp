// The ke-nonaffine view's energies (app/film/frames.h, nonAffineKineticEnergy): a box whose
// right and top walls move, disks moving exactly with its affine field have only their rotation's
// energy left; one disk with an extra velocity has (1/2) m |extra|^2 more. The walls' velocities
// come from the snapshot (a running simulation's) or, for a file's snapshot, from the series'
// box size either side of its time.
#include "film/frames.h"
#include "render/frame.h"
#include "render/renderer.h"
#include "render/views.h"

#include <gtest/gtest.h>

#include <cmath>

namespace gs {
namespace {

constexpr double kDensity = 2.0;

SnapshotData stretchingBox(double v_right, double v_top) {
    SnapshotData d;
    d.t = 5.0;
    d.walls = {0.0, 2.0, 0.0, 4.0}; // lx 2, ly 4
    const double pts[][2] = {{0.5, 1.0}, {1.0, 2.0}, {1.5, 3.5}, {1.8, 0.2}};
    for (const auto& p : pts) {
        d.x.push_back(p[0]);
        d.x.push_back(p[1]);
        d.v.push_back(v_right * p[0] / 2.0);
        d.v.push_back(v_top * p[1] / 4.0);
        d.r.push_back(0.1);
        d.theta.push_back(0);
        d.omega.push_back(0);
    }
    return d;
}

double mass(double r) { return kDensity * kPi * r * r; }

TEST(NonAffineKe, TheBoxsAffineMotionIsTakenOff) {
    SnapshotData d = stretchingBox(0.3, -0.2);
    d.wall_v = {0.3, -0.2};
    d.v[2 * 2] += 0.05; // disk 2 moves against the field
    d.omega[3] = 4.0;   // disk 3 turns
    FrameContext ctx;
    std::string how;
    const std::vector<double> e = nonAffineKineticEnergy(d, ctx, kDensity, how);
    EXPECT_EQ(how, "the walls' velocities");
    ASSERT_EQ(e.size(), 4u);
    EXPECT_NEAR(e[0], 0, 1e-18);
    EXPECT_NEAR(e[1], 0, 1e-18);
    EXPECT_NEAR(e[2], 0.5 * mass(0.1) * 0.05 * 0.05, 1e-15);
    EXPECT_NEAR(e[3], 0.5 * (0.5 * mass(0.1) * 0.01) * 16.0, 1e-15);
}

TEST(NonAffineKe, AFilesSnapshotTakesTheWallsVelocitiesFromTheBoxSize) {
    const SnapshotData d = stretchingBox(0.3, -0.2); // no wall_v: read back from a file
    FrameContext ctx;
    // lx grows at 0.3, ly shrinks at 0.2, rows every 0.01 around t = 5 (and one at t itself).
    for (int k = -3; k <= 3; ++k) {
        const double t = 5.0 + 0.01 * k;
        ctx.box_t.push_back(t);
        ctx.box_lx.push_back(2.0 + 0.3 * (t - 5.0));
        ctx.box_ly.push_back(4.0 - 0.2 * (t - 5.0));
    }
    double vr = 0, vt = 0;
    ASSERT_TRUE(ctx.wallVelocities(5.0, vr, vt));
    EXPECT_NEAR(vr, 0.3, 1e-9);
    EXPECT_NEAR(vt, -0.2, 1e-9);
    ASSERT_TRUE(ctx.wallVelocities(5.004, vr, vt));
    EXPECT_NEAR(vr, 0.3, 1e-9);
    std::string how;
    const std::vector<double> e = nonAffineKineticEnergy(d, ctx, kDensity, how);
    EXPECT_EQ(how, "the walls' velocities from the box size's rows");
    for (double x : e) EXPECT_NEAR(x, 0, 1e-16);
    // No rows and no wall_v: nothing is taken off, and it says so.
    const std::vector<double> plain = nonAffineKineticEnergy(d, FrameContext{}, kDensity, how);
    EXPECT_EQ(how, "");
    EXPECT_NEAR(plain[3], 0.5 * mass(0.1) * ((0.3 * 0.9) * (0.3 * 0.9) + (0.2 * 0.05) * (0.2 * 0.05)), 1e-15);
    double a = 0, b = 0;
    EXPECT_FALSE(FrameContext{}.wallVelocities(5.0, a, b));
}

// The view draws those energies: the affine disks take the bottom colour, the one moving against
// the field the top; the legend says where the walls' velocities came from.
TEST(NonAffineKe, TheViewColoursTheEnergyLeft) {
    SnapshotData d = stretchingBox(0.3, -0.2);
    d.wall_v = {0.3, -0.2};
    d.v[2 * 2] += 0.05;
    FrameContext ctx;
    SceneParams scene;
    scene.type = SceneType::Biaxial;
    scene.walls.f0 = 1;
    const render::Frame f = buildFrame(d, scene, render::needsOf(render::View::KeNonaffine), ctx);
    ASSERT_EQ(f.ke_nonaffine.size(), 4u);
    EXPECT_EQ(f.affine_source, "the walls' velocities");
    EXPECT_GT(f.ke_nonaffine[2], 0);
    EXPECT_LT(f.ke_nonaffine[0], 1e-20f);
    EXPECT_LT(f.ekin_nonaffine, f.ekin);
    render::RenderSettings s;
    s.width = 1280, s.height = 720;
    render::Renderer r(s);
    r.draw(f, render::View::KeNonaffine);
    bool said = false;
    for (const render::TextBox& t : r.lastText()) said = said || t.text.find("affine field (the walls' velocities)") != std::string::npos;
    EXPECT_TRUE(said);
    const render::Mapping m = render::worldToPixel(f, s);
    const render::Image& img = r.draw(f, render::View::KeNonaffine);
    auto at = [&](int k) {
        const std::uint8_t* p = img.at(static_cast<int>(m.px(d.x[2 * k])), static_cast<int>(m.py(d.x[2 * k + 1])));
        return render::Rgb8{p[0], p[1], p[2]};
    };
    EXPECT_EQ(at(0), render::colormap(render::Colormap::Viridis, 0));
    EXPECT_EQ(at(2), render::colormap(render::Colormap::Viridis, 1));
}

} // namespace
} // namespace gs
