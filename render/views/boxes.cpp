// boxes: a heat map of the sliding contacts per box (Frame::boxes), disks faint on top.
#include "scene_builder.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace gs::render {

namespace {
void build(SceneBuilder& b) {
    const BoxGrid& g = b.f.boxes;
    Legend& lg = b.s.legend;
    int mx = 0;
    const bool have = g.nx > 0 && g.ny > 0 && g.counts.size() >= static_cast<std::size_t>(g.nx) * g.ny;
    for (int i = 0; have && i < g.nx * g.ny; ++i) mx = std::max(mx, g.counts[i]);
    const double top = std::max(mx, 1);
    for (int iy = 0; have && iy < g.ny; ++iy) {
        const double yc = g.y0 + (iy + 0.5) * g.wy;
        const float h_px = static_cast<float>(g.wy * b.m.scale);
        for (int ix = 0; ix < g.nx; ++ix) {
            const Rgb8 c = colormap(Colormap::Heat, g.counts[iy * g.nx + ix] / top);
            b.s.rects.push_back(seg(g.x0 + ix * g.wx, yc, g.x0 + (ix + 1) * g.wx, yc, h_px, c));
        }
    }
    b.plainDisks({60, 60, 60}, 40); // faint outlines of the packing
    lg.title = "sliding contacts per box";
    std::vector<double> ticks;
    const int step = std::max(1, static_cast<int>(std::ceil(top / 5)));
    for (int v = 0; v <= top; v += step) ticks.push_back(v);
    b.bar(Colormap::Heat, 0, top, ticks, "%.0f");
    lg.notes.push_back(have ? std::to_string(g.nx) + " x " + std::to_string(g.ny) + " boxes, max " + std::to_string(mx)
                            : "(no box counts in this frame)");
}
} // namespace

extern constinit const ViewDescriptor kViewBoxes = {
    .id = View::Boxes,
    .name = "boxes",
    .help = "heat map of the sliding contacts per box (0 .. the frame's max), disks faint on top",
    .needs = {.boxes = true},
    .build = build,
};

} // namespace gs::render
