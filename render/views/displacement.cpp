// displacement: |non-affine displacement| since loading began, Viridis, 0 .. the 99th percentile.
#include "scene_builder.h"

#include <cmath>

namespace gs::render {

namespace {
void build(SceneBuilder& b) {
    const Frame& f = b.f;
    const std::size_t n = b.n;
    Legend& lg = b.s.legend;
    const bool have = f.dx.size() >= n && f.dy.size() >= n;
    b.scratch.clear();
    for (std::size_t i = 0; have && i < n; ++i) b.scratch.push_back(std::hypot(f.dx[i], f.dy[i]));
    double D = percentile(b.scratch, 0.99);
    lg.title = "|non-affine displacement|";
    if (!(D > 0)) { // before the loading (or at its start): nothing to scale, say so
        for (std::size_t i = 0; i < n; ++i) b.s.disks.push_back(disk(f.x[i], f.y[i], f.r[i], kLightGrey));
        lg.notes.push_back("none yet: measured from the loading's start");
        return;
    }
    const double lo = b.range ? b.range->lo : 0, hi = b.range ? b.range->hi : D;
    for (std::size_t i = 0; i < n; ++i) {
        const Rgb8 c = have ? colormap(Colormap::Viridis, (std::hypot(f.dx[i], f.dy[i]) - lo) / (hi - lo)) : kLightGrey;
        b.s.disks.push_back(disk(f.x[i], f.y[i], f.r[i], c));
    }
    b.bar(Colormap::Viridis, lo, hi, {lo, 0.5 * (lo + hi), hi}, "%.2g");
    if (b.range) {
        lg.notes.push_back("fixed " + num(lo, "%.2g") + " .. " + num(hi, "%.2g"));
        lg.notes.push_back("(" + b.range->note + ")");
    }
    else lg.notes.push_back("0 .. this frame's 99th pct (" + num(D / (2 * b.mean_r), "%.2g") + " diameters)");
}
} // namespace

extern constinit const ViewDescriptor kViewDisplacement = {
    .id = View::Displacement,
    .name = "displacement",
    .help = "|non-affine displacement| since loading began (Viridis, 0 .. the 99th percentile)",
    .needs = {.displacement = true},
    .build = build,
};

} // namespace gs::render
