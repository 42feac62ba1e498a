// What a view puts on screen, built on the CPU (scene_builder.cpp): the disks and segments
// as the renderer's instances, in draw order, and the view's legend. The renderer
// (renderer.cpp) uploads and rasterises them.
#pragma once

#include "frame.h"
#include "legend.h"
#include "mapping.h"
#include "views.h"

#include <cstdint>
#include <vector>

namespace gs::render {

struct DiskInst {
    float x, y, r;
    std::uint8_t rgba[4];
};
struct SegInst {
    float x0, y0, x1, y1, width_px;
    std::uint8_t rgba[4];
};

inline DiskInst disk(float x, float y, float r, Rgb8 c, std::uint8_t a = 255) { return {x, y, r, {c.r, c.g, c.b, a}}; }
inline SegInst seg(float x0, float y0, float x1, float y1, float w, Rgb8 c, std::uint8_t a = 255) {
    return {x0, y0, x1, y1, w, {c.r, c.g, c.b, a}};
}

// What one view puts on screen, in draw order: hard rectangles, disks, lines, dots.
struct Scene {
    std::vector<SegInst> rects; // heat-map cells (hard edges)
    std::vector<DiskInst> disks;
    std::vector<SegInst> lines; // antialiased
    std::vector<DiskInst> dots; // on top of everything
    Legend legend;
    void clear() {
        rects.clear();
        disks.clear();
        lines.clear();
        dots.clear();
        legend = Legend{};
    }
};

// Clears `s` and fills it with view v of frame f (scratch: reused working memory).
void buildScene(const Frame& f, const Mapping& m, View v, Scene& s, std::vector<float>& scratch);

} // namespace gs::render
