// What a view's legend says, GL-free: built by the renderer for each frame, drawn by the HUD
// code with ImGui. Also the pixel rectangles the overlays occupy (layout.h places them).
#pragma once

#include "colormap.h"

#include <string>
#include <vector>

namespace gs::render {

// Pixels [x0, x1) x [y0, y1), rows top-down.
struct PixelRect {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    bool contains(int x, int y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
    int width() const { return x1 - x0; }
    int height() const { return y1 - y0; }
};

// Which tick labels to write under a colour bar [x0, x1]: label k is centred on its tick x[k]
// (clamped into the bar) and is width[k] wide. Every stride-th tick from the last (the largest
// value) is labelled, with the smallest stride at which no two labels come closer than gap;
// the ticks themselves are all drawn. Returns the indices, increasing.
std::vector<std::size_t> visibleTickLabels(const std::vector<float>& x, const std::vector<float>& width, float x0,
                                           float x1, float gap);

struct LegendTick {
    double t = 0;      // position along the bar, 0..1
    std::string label;
};

struct LegendSwatch {
    enum class Shape { Disk, Ring, Line, Arrow } shape = Shape::Disk;
    Rgb8 color;
    float size_px = 6;    // disk radius, line width, or arrow length in pixels
    std::string label;
};

struct Legend {
    std::string title;
    bool has_bar = false;
    Colormap map = Colormap::Viridis;
    std::vector<LegendTick> ticks;
    std::vector<LegendSwatch> swatches;
    std::vector<std::string> notes; // one line each
};

} // namespace gs::render
