// The Dear ImGui overlays: the HUD panel and the legend box, where the frame's layout puts them
// (layout.h). Built and drawn on the thread that owns the GL context. ImGui's current
// context is a process global: every use here holds one process-wide mutex, so renderers on
// different threads take turns.
#pragma once

#include "frame.h"
#include "layout.h"
#include "legend.h"
#include "ui.h"
#include "views.h"

#include <memory>
#include <string>
#include <vector>

namespace gs::render {

// A piece of text an overlay wrote: its pixel box and the overlay's region.
struct TextBox {
    float x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    PixelRect region;
    std::string text;
};

class Hud {
public:
    // Needs the renderer's GL context current (creates the ImGui context, font atlas and
    // the OpenGL3 backend's objects). scale: UiMetrics::u of the layout (text 13 u px).
    Hud(int width, int height, float scale = 1);
    ~Hud();
    Hud(const Hud&) = delete;
    Hud& operator=(const Hud&) = delete;

    // Draws into the current framebuffer; leaves alpha writes masked and GL state as found
    // by the backend (it restores what it changes). With `ui`, its events are fed to ImGui's
    // input first and its panels are built after the HUD and the legend (ui.h).
    // The panel goes in layout.hud (none where empty), the legend in fitLegend(*legend, layout).
    void draw(const Frame& f, View v, const Legend* legend, const FrameLayout& layout, UiLayer* ui = nullptr);
    // Every piece of text the last draw wrote (the tests check none is clipped or overlaps).
    const std::vector<TextBox>& lastText() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace gs::render
