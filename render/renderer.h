// The GL renderer: draws a Frame as one of the views into an offscreen image.
// A Renderer owns its GL context and must be used on one thread only (the one that built it).
#pragma once

#include "frame.h"
#include "gl_context.h"
#include "hud.h"
#include "image.h"
#include "layout.h"
#include "legend.h"
#include "mapping.h"
#include "ui.h"
#include "views.h"

#include <memory>

namespace gs::render {

class Renderer {
public:
    // Creates the offscreen context (and ImGui when hud or legend is on) on the calling thread.
    explicit Renderer(RenderSettings s);
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    // Draws `f` as `v` and reads it back. The image is the renderer's own, reused: valid
    // until the next draw. Opaque (alpha 255 everywhere).
    const Image& draw(const Frame& f, View v);
    // The same with interactive panels (ui.h): `ui`'s events go to ImGui's input and its panels
    // are drawn after the HUD and the legend (the renderer makes its ImGui context if the HUD and
    // the legend are off). `reuse_scene`: the caller passes the frame and view of the previous
    // draw again; the scene under the overlays is copied back from that draw instead of being
    // drawn again (input that changes only the panels costs the overlays and the readback).
    const Image& draw(const Frame& f, View v, UiLayer* ui, bool reuse_scene = false);

    const RenderSettings& settings() const;
    // Changes the zoom of later draws (RenderSettings' has_zoom, zx0 .. zy1) without a new context.
    void setZoom(bool has_zoom, double x0, double y0, double x1, double y1);
    // The last draw's layout (layout.h): where its HUD and legend went (empty when off) and
    // the picture the packing was fitted in; the text the overlays wrote.
    PixelRect hudRegion() const;
    PixelRect legendRegion() const;
    const FrameLayout& layout() const;
    const std::vector<TextBox>& lastText() const;
    // The scene laid out as draw() lays it out, without the HUD and the legend (the tests
    // check that nothing of the packing lies under them).
    const Image& drawWithoutOverlays(const Frame& f, View v);
    GLInfo info();

    // Where the last draw spent its time (ms): geometry + GL draw, HUD and legend, readback.
    struct Timing {
        double scene_ms = 0, overlay_ms = 0, readback_ms = 0;
    };
    Timing lastTiming() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace gs::render
