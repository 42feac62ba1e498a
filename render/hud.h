// The Dear ImGui overlays: the HUD panel (top-left, hudRegion) and the legend box (top-right,
// legendRegion). Built and drawn on the thread that owns the GL context. ImGui's current
// context is a process global: every use here holds one process-wide mutex, so renderers on
// different threads take turns.
#pragma once

#include "frame.h"
#include "legend.h"
#include "ui.h"
#include "views.h"

#include <memory>

namespace gs::render {

class Hud {
public:
    // Needs the renderer's GL context current (creates the ImGui context, font atlas and
    // the OpenGL3 backend's objects).
    Hud(int width, int height);
    ~Hud();
    Hud(const Hud&) = delete;
    Hud& operator=(const Hud&) = delete;

    // Draws into the current framebuffer; leaves alpha writes masked and GL state as found
    // by the backend (it restores what it changes). With `ui`, its events are fed to ImGui's
    // input first and its panels are built after the HUD and the legend (ui.h).
    void draw(const Frame& f, View v, const Legend* legend, bool panel, UiLayer* ui = nullptr);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace gs::render
