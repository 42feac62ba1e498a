// How a picture is framed, GL-free: the renderer's settings (size, overlays, zoom) and the
// world -> pixel mapping they give for a frame. Shared by the scene builder (scene_builder.h),
// the GL renderer (renderer.h) and the app (the workbench maps clicks back to the world).
#pragma once

#include "frame.h"
#include "legend.h"

#include <optional>
#include <string>

namespace gs::render {

// A colour scale held fixed over every frame (a film's whole length), in the view's own units:
// ke the kinetic energy per disk at the bar's ends (lo > 0: a log scale), rotation radians,
// displacement lengths. `note` says where it came from, for the legend ("scene's range",
// "--range", "over 120 snapshots"). The views without a colour scale ignore it.
struct ColourRange {
    double lo = 0, hi = 1;
    std::string note;
};

struct RenderSettings {
    int width = 1280, height = 720; // pixels
    bool hud = true;                // the HUD panel (layout.h: beside the packing, never over it)
    bool legend = true;             // the view's legend (layout.h); independent of hud
    // Zoom: exactly the world rectangle [zx0, zx1] x [zy0, zy1] fills the image. Where its
    // aspect ratio differs from the image's, the scale is the smaller of the two fits and the
    // rectangle is centred (more than the rectangle shows along the other axis).
    bool has_zoom = false;
    double zx0 = 0, zy0 = 0, zx1 = 1, zy1 = 1;
    // Pixels at the left and the right kept for overlays beside the picture (the workbench's
    // panels): the packing (or the zoom rectangle) is fitted and centred in the columns between,
    // over the whole height, and the HUD and the legend keep their fixed places at the top of
    // those columns (layout.h, Arrangement::Inset). 0: layout.h lays the overlays out.
    int inset_left = 0, inset_right = 0;
    // A fixed colour range (ColourRange); none: each frame's own scale, which the legend says.
    std::optional<ColourRange> range;
    // Films: the layout of the first frame drawn (layout.h) for every later one, so that the
    // HUD, the legend and the picture stay where they are when the box changes its shape (a
    // renderer lays each frame out anew otherwise).
    bool hold_layout = false;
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
// Both within the picture of the frame's layout (layout.h: what the HUD and the legend leave;
// the columns [inset_left, width - inset_right) where those are given).
// Throws std::invalid_argument for an empty zoom rectangle. `picture`: the rectangle to fit into
// instead of the frame's own layout's (a held layout, RenderSettings::hold_layout).
Mapping worldToPixel(const Frame& f, const RenderSettings& s, const PixelRect* picture = nullptr);

// A world rectangle, y up.
struct WorldRect {
    double x0 = 0, y0 = 0, x1 = 1, y1 = 1;
};

// What the picture shows without zoom: the box plus its margin (before the letterbox).
WorldRect fullView(const Frame& f);

// `s` zoomed on the square of half-width `half` about (cx, cy) (a zoom rectangle, as above),
// kept inside fullView(f): the half-width is at most half fullView's larger side, and the square
// is shifted along an axis where it would cross fullView's edge (centred on it where it is
// wider than fullView). So (cx, cy) maps to the image's centre unless it lies within `half`
// of the box's edge. Throws std::invalid_argument unless half > 0 and cx, cy are finite.
RenderSettings zoomedOn(RenderSettings s, const Frame& f, double cx, double cy, double half);

} // namespace gs::render
