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
    for (std::size_t i = 0; i < n; ++i) {
        const Rgb8 c = have ? colormap(Colormap::Diverging, 0.5 + 0.5 * f.rotation[i] / R) : kLightGrey;
        b.s.disks.push_back(disk(f.x[i], f.y[i], f.r[i], c));
    }
    b.bar(Colormap::Diverging, -R, R, {-R, 0.0, R}, "%.2g");
    lg.notes.push_back("blue clockwise, red counter-clockwise");
    lg.notes.push_back("scale +-99th percentile of |rotation|");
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
