// The workbench's C++ parts: the ImGui input layer of the renderer (render/ui.h), the kept
// scene of panel-only redraws, the token, the JPEG frames. The server, the page and the
// browser are tested by tests/test_workbench_http.py and tests/test_workbench_browser.py.
#include "workbench/jpeg.h"
#include "render/renderer.h"
#include "workbench/token.h"

#include <gtest/gtest.h>
#include <imgui.h>
#include <stb_image.h>

#include <cmath>
#include <cstring>
#include <set>

namespace gs {
namespace {

using render::UiEvent;

render::Frame twoDisks() {
    render::Frame f;
    f.has_walls = true;
    f.x_left = 0, f.x_right = 10, f.y_bottom = 0, f.y_top = 10;
    f.x = {3.0f, 7.0f};
    f.y = {3.0f, 6.0f};
    f.r = {1.5f, 1.0f};
    f.ke = {1e-2f, 1e-5f};
    return f;
}

UiEvent move(float x, float y) {
    UiEvent e;
    e.kind = UiEvent::Kind::Move;
    e.x = x, e.y = y;
    return e;
}
UiEvent button(bool down, int b = 0) {
    UiEvent e;
    e.kind = down ? UiEvent::Kind::Down : UiEvent::Kind::Up;
    e.button = b;
    return e;
}

// A window with one button at a known place; counts its clicks and where drags began.
struct Probe {
    int clicks = 0;
    bool hovered = false;
    float drag_x = -1, drag_y = -1;
    void build() {
        ImGui::SetNextWindowPos(ImVec2(100, 100), ImGuiCond_Always);
        ImGui::SetNextWindowSize(ImVec2(200, 100), ImGuiCond_Always);
        ImGui::Begin("probe", nullptr, ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoSavedSettings);
        ImGui::SetCursorScreenPos(ImVec2(120, 120));
        if (ImGui::Button("press me", ImVec2(100, 30))) ++clicks;
        hovered = ImGui::IsItemHovered();
        ImGui::End();
        if (ImGui::IsMouseClicked(1)) drag_x = ImGui::GetIO().MousePos.x, drag_y = ImGui::GetIO().MousePos.y;
    }
};

TEST(WorkbenchUi, AClickInOneBatchReachesTheButtonOnce) {
    render::Renderer r({480, 360, false, false});
    const render::Frame f = twoDisks();
    Probe probe;
    render::UiLayer ui;
    ui.build = [&] { probe.build(); };
    r.draw(f, render::View::Ke, &ui); // ImGui hovers the windows of the frame before
    ui.events = {move(170, 135)};
    r.draw(f, render::View::Ke, &ui);
    EXPECT_TRUE(probe.hovered);
    EXPECT_EQ(probe.clicks, 0);
    // Press and release in one batch, as one HTTP post brings them: one click, not zero.
    ui.events = {move(170, 135), button(true), button(false)};
    r.draw(f, render::View::Ke, &ui);
    EXPECT_EQ(probe.clicks, 1);
    ui.events = {button(true), button(false), button(true), button(false)};
    r.draw(f, render::View::Ke, &ui);
    EXPECT_EQ(probe.clicks, 3);
    // Outside the button: no click.
    ui.events = {move(400, 300), button(true), button(false)};
    r.draw(f, render::View::Ke, &ui);
    EXPECT_EQ(probe.clicks, 3);
    EXPECT_FALSE(probe.hovered);
    // A right-button drag in one batch begins where the button went down, not where it ended.
    ui.events = {move(50, 60), button(true, 1), move(200, 250), move(300, 320), button(false, 1)};
    r.draw(f, render::View::Ke, &ui);
    EXPECT_EQ(probe.drag_x, 50);
    EXPECT_EQ(probe.drag_y, 60);
}

TEST(WorkbenchUi, AKeptSceneRedrawsTheSamePixelsAndPanelsComeOnTop) {
    render::Renderer r({480, 360, true, true});
    const render::Frame f = twoDisks();
    render::UiLayer none;
    none.build = [] {};
    const render::Image first = r.draw(f, render::View::Ke, &none);
    const render::Image again = r.draw(f, render::View::Ke, &none, /*reuse_scene=*/true);
    EXPECT_EQ(first.rgba, again.rgba);
    // The same as a draw without panels, which never keeps a scene.
    // (Another renderer, another context: llvmpipe gives the same bits; softpipe, which the ASan
    // build renders with, differs by one level in a few pixels between contexts.)
    render::Renderer plain({480, 360, true, true});
    const render::Image& pl = plain.draw(f, render::View::Ke);
    int worst = 0;
    for (std::size_t k = 0; k < pl.rgba.size(); ++k) worst = std::max(worst, std::abs(pl.rgba[k] - first.rgba[k]));
    EXPECT_LE(worst, 1);
    // A panel changes only its own pixels, on the kept scene as on a fresh one.
    Probe probe;
    render::UiLayer ui;
    ui.build = [&] { probe.build(); };
    const render::Image with_panel = r.draw(f, render::View::Ke, &ui, true);
    std::size_t changed_inside = 0, changed_outside = 0;
    for (int y = 0; y < 360; ++y)
        for (int x = 0; x < 480; ++x) {
            const bool differs = std::memcmp(with_panel.at(x, y), first.at(x, y), 4) != 0;
            const bool inside = x >= 99 && x <= 301 && y >= 99 && y <= 201;
            (inside ? changed_inside : changed_outside) += differs;
        }
    EXPECT_GT(changed_inside, 1000u);
    EXPECT_EQ(changed_outside, 0u);
    const render::Image fresh = r.draw(f, render::View::Ke, &ui, false);
    EXPECT_EQ(fresh.rgba, with_panel.rgba);
}

TEST(WorkbenchToken, IsLongRandomHexAndComparedWhole) {
    std::set<std::string> seen;
    for (int k = 0; k < 50; ++k) {
        const std::string t = workbench::makeToken();
        ASSERT_EQ(t.size(), 32u);
        EXPECT_EQ(t.find_first_not_of("0123456789abcdef"), std::string::npos) << t;
        seen.insert(t);
    }
    EXPECT_EQ(seen.size(), 50u);
    const std::string t = *seen.begin();
    EXPECT_TRUE(workbench::sameToken(t, t));
    EXPECT_FALSE(workbench::sameToken("", t));
    EXPECT_FALSE(workbench::sameToken(t.substr(0, 31), t));
    EXPECT_FALSE(workbench::sameToken(t + "0", t));
    std::string one_off = t;
    one_off[20] = one_off[20] == 'a' ? 'b' : 'a';
    EXPECT_FALSE(workbench::sameToken(one_off, t));
}

TEST(WorkbenchJpeg, DecodesToTheImageWithinJpegError) {
    render::Image img;
    img.resize(64, 48);
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x) {
            std::uint8_t* p = img.at(x, y);
            p[0] = static_cast<std::uint8_t>(x < 32 ? 200 : 20);
            p[1] = static_cast<std::uint8_t>(y < 24 ? 40 : 180);
            p[2] = 100;
            p[3] = 255;
        }
    const std::string jpeg = workbench::encodeJpeg(img, 90);
    ASSERT_GT(jpeg.size(), 100u);
    int w = 0, h = 0, n = 0;
    unsigned char* d = stbi_load_from_memory(reinterpret_cast<const unsigned char*>(jpeg.data()),
                                             static_cast<int>(jpeg.size()), &w, &h, &n, 3);
    ASSERT_NE(d, nullptr);
    EXPECT_EQ(w, 64);
    EXPECT_EQ(h, 48);
    // Away from the edges between the blocks of colour, every pixel within a few levels.
    int worst = 0;
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x) {
            if (std::abs(x - 32) < 6 || std::abs(y - 24) < 6) continue;
            for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(d[3 * (y * 64 + x) + c] - img.at(x, y)[c]));
        }
    stbi_image_free(d);
    EXPECT_LE(worst, 12);
}

} // namespace
} // namespace gs
