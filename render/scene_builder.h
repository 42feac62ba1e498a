// What a view puts on screen, built on the CPU: the disks and segments as the renderer's
// instances, in draw order, and the view's legend. Each view's build function (views/*.cpp,
// registered in views/list.h) fills a Scene through a SceneBuilder; the renderer
// (renderer.cpp) uploads and rasterises it. GL-free.
#pragma once

#include "frame.h"
#include "legend.h"
#include "mapping.h"
#include "views.h"

#include <cstdint>
#include <string>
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

// What a view's build function works with: the frame, its mapping, the scene to fill, reused
// working memory, and the helpers the views share.
class SceneBuilder {
public:
    SceneBuilder(const Frame& f, const Mapping& m, Scene& s, std::vector<float>& scratch,
                 const ColourRange* range = nullptr);

    const Frame& f;
    const Mapping& m;
    Scene& s;
    std::vector<float>& scratch; // working memory, e.g. for percentile
    const ColourRange* range;    // a fixed colour range (null: the frame's own scale)
    std::size_t n = 0;           // disks (the shortest of f.x, f.y, f.r)
    double mean_r = 0.01;        // their mean radius (0.01 if none)

    // Every disk in one colour.
    void plainDisks(Rgb8 c, std::uint8_t a = 255);
    // A dot of radius `frac` mean radii, at least `min_px` pixels (world units).
    float dotRadius(double frac, double min_px) const;
    // The legend's colour bar over [lo, hi] with labelled ticks at tick_values (printf `fmt`).
    void bar(Colormap map, double lo, double hi, const std::vector<double>& tick_values, const char* fmt);
    // The walls as 2 px dark grey lines, where the frame has them (after every view).
    void walls();
};

// The value below which a share p of `v` lies (nearest rank; reorders v); 0 for an empty v.
double percentile(std::vector<float>& v, double p);
// printf-formatted number for legends.
std::string num(double v, const char* fmt = "%.3g");

// Clears `s` and fills it with view v of frame f (scratch: reused working memory; range: a
// fixed colour range, RenderSettings::range).
void buildScene(const Frame& f, const Mapping& m, View v, Scene& s, std::vector<float>& scratch,
                const ColourRange* range = nullptr);


} // namespace gs::render
