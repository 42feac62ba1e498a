// rotation: each disk's signed rotation since loading began, Diverging, +- the 99th percentile.
#include "scene_builder.h"

#include <cmath>

namespace gs::render {

namespace {
void build(SceneBuilder& b) {
    const Frame& f = b.f;
    const std::size_t n = b.n;
    Legend& lg = b.s.legend;
    const bool have = f.rotation.size() >= n;
    b.scratch.clear();
    for (std::size_t i = 0; have && i < n; ++i) b.scratch.push_back(std::fabs(f.rotation[i]));
    double R = percentile(b.scratch, 0.99);
    lg.title = "rotation since loading began [rad]";
    if (!(R > 0)) { // before the loading (or at its start): nothing to scale, say so
        for (std::size_t i = 0; i < n; ++i) b.s.disks.push_back(disk(f.x[i], f.y[i], f.r[i], kLightGrey));
        lg.notes.push_back("none yet: measured from the loading's start");
        return;
    }
    const double lo = b.range ? b.range->lo : -R, hi = b.range ? b.range->hi : R;
    for (std::size_t i = 0; i < n; ++i) {
        const Rgb8 c = have ? colormap(Colormap::Diverging, (f.rotation[i] - lo) / (hi - lo)) : kLightGrey;
        b.s.disks.push_back(disk(f.x[i], f.y[i], f.r[i], c));
    }
    std::vector<double> ticks = {lo, hi};
    if (lo < 0 && hi > 0) ticks.insert(ticks.begin() + 1, 0.0);
    b.bar(Colormap::Diverging, lo, hi, ticks, "%.2g");
    lg.notes.push_back("blue clockwise, red counter-clockwise");
    if (b.range) {
        lg.notes.push_back("fixed " + num(lo, "%.2g") + " .. " + num(hi, "%.2g"));
        lg.notes.push_back("(" + b.range->note + ")");
    }
    else lg.notes.push_back("+-99th pct of this frame's");
}
} // namespace

extern constinit const ViewDescriptor kViewRotation = {
    .id = View::Rotation,
    .name = "rotation",
    .help = "signed rotation since loading began (blue clockwise, red counter-clockwise)",
    .needs = {.rotation = true},
    .build = build,
};

} // namespace gs::render
