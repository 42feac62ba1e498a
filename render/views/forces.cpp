// forces: force chains, centre-to-centre segments between disks in contact, on faint disks:
// width ~ fn and colour fn / mean fn (the Heat map over 0 .. 3, stronger ones at its end),
// the strong chains drawn last, on top.
#include "scene_builder.h"

#include <algorithm>
#include <string>

namespace gs::render {

namespace {
constexpr double kTop = 3; // the colour bar's end, in mean forces (stronger ones take its colour)

void build(SceneBuilder& b) {
    const Frame& f = b.f;
    const std::size_t n = b.n;
    Legend& lg = b.s.legend;
    b.plainDisks(kFaintGrey);
    double sum = 0;
    std::size_t m = 0;
    for (const FrameContact& c : f.contacts)
        if (c.fn > 0) sum += c.fn, ++m;
    const double mean = m ? sum / m : 1;
    const double w_mean = 0.4 * b.mean_r * b.m.scale; // pixels for a mean force
    const double w_max = 2 * b.mean_r * b.m.scale;    // capped at one mean diameter
    std::vector<const FrameContact*> order;
    for (const FrameContact& c : f.contacts)
        if (c.fn > 0 && c.i >= 0 && c.j >= 0 && static_cast<std::size_t>(c.i) < n && static_cast<std::size_t>(c.j) < n)
            order.push_back(&c);
    std::stable_sort(order.begin(), order.end(), [](const FrameContact* a, const FrameContact* c) { return a->fn < c->fn; });
    for (const FrameContact* c : order) {
        const double rel = c->fn / mean;
        const float w = static_cast<float>(std::min(w_max, w_mean * rel));
        b.s.lines.push_back(seg(f.x[c->i], f.y[c->i], f.x[c->j], f.y[c->j], w, colormap(Colormap::Heat, rel / kTop)));
    }
    lg.title = "force chains: fn / mean fn";
    b.bar(Colormap::Heat, 0, kTop, {0, 1, 2, 3}, "%.0f");
    lg.swatches.push_back({LegendSwatch::Shape::Line, colormap(Colormap::Heat, 1 / kTop),
                           static_cast<float>(std::max(1.0, w_mean)), "width ~ fn (mean fn = " + num(mean) + ")"});
    lg.notes.push_back(std::to_string(m) + " contacts with fn > 0");
}
} // namespace

extern constinit const ViewDescriptor kViewForces = {
    .id = View::Forces,
    .name = "forces",
    .help = "force chains: segments between disks in contact, width ~ fn and colour fn / mean fn (0 .. 3), on faint disks",
    .needs = {.contacts = true},
    .build = build,
};

} // namespace gs::render
