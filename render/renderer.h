// The GL renderer: draws a Frame as one of the views into an offscreen image.
// A Renderer owns its GL context and must be used on one thread only (the one that built it).
#pragma once

#include "frame.h"
#include "gl_context.h"
#include "image.h"
#include "legend.h"
#include "ui.h"
#include "views.h"

#include <memory>

namespace gs::render {

struct RenderSettings {
    int width = 1280, height = 720; // pixels
    bool hud = true;                // the HUD panel (hudRegion)
    bool legend = true;             // the view's legend (legendRegion); independent of hud
    // Zoom: exactly the world rectangle [zx0, zx1] x [zy0, zy1] fills the image. Where its
    // aspect ratio differs from the image's, the scale is the smaller of the two fits and the
    // rectangle is centred (more than the rectangle shows along the other axis).
    bool has_zoom = false;
    double zx0 = 0, zy0 = 0, zx1 = 1, zy1 = 1;
};

// World -> pixel mapping. Pixel coordinates are top-down: pixel (i, j) covers
// [i, i + 1) x [j, j + 1), so a world point maps to the pixel floor(px), floor(py).
struct Mapping {
    double scale = 1;          // pixels per unit length
    double wx0 = 0, wy1 = 0;   // world point (left, top) mapped to pixel (ox, oy)
    double ox = 0, oy = 0;
    double px(double x) const { return ox + scale * (x - wx0); }
    double py(double y) const { return oy + scale * (wy1 - y); }
};

// Without zoom: the box (walls, or the frame's bounding region) plus a margin of 3 % of its
// larger side on every side, aspect kept and centred (letterbox), y up. With zoom: see above.
Mapping worldToPixel(const Frame& f, const RenderSettings& s);

// The ke view's scale: log10(ke) from hi - 6 to hi, hi = log10(max ke) (6 decades under the
// most energetic disk; ke <= 10^lo and ke <= 0 take the bottom colour).
struct KeScale {
    double lo = -6, hi = 0;
};
KeScale keScale(const Frame& f);
Rgb8 keColor(double ke, const KeScale& s);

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
    PixelRect hudRegion() const;
    PixelRect legendRegion() const;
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
