// ke-hot: the paper's mode, disks above the mean kinetic energy black, the others light grey.
#include "scene_builder.h"

#include <string>

namespace gs::render {

namespace {
void build(SceneBuilder& b) {
    const Frame& f = b.f;
    const std::size_t n = b.n;
    Legend& lg = b.s.legend;
    const bool have = f.ke.size() >= n;
    double mean = 0, total = 0;
    for (std::size_t i = 0; have && i < n; ++i) total += f.ke[i];
    mean = n ? total / n : 0;
    double frac = f.ke_hot_fraction, share = f.ke_hot_share;
    if (have && frac == 0 && share == 0 && total > 0) { // frame without the precomputed shares
        std::size_t hot = 0;
        double e = 0;
        for (std::size_t i = 0; i < n; ++i)
            if (f.ke[i] > mean) ++hot, e += f.ke[i];
        frac = static_cast<double>(hot) / n;
        share = e / total;
    }
    for (std::size_t i = 0; i < n; ++i)
        b.s.disks.push_back(disk(f.x[i], f.y[i], f.r[i], have && f.ke[i] > mean ? kBlack : kLightGrey));
    lg.title = "hot disks (ke above the mean ke)";
    lg.swatches.push_back({LegendSwatch::Shape::Disk, kBlack, 6,
                           "ke > mean: " + num(100 * frac, "%.1f") + "% of disks, " + num(100 * share, "%.1f") +
                               "% of E_kin"});
    lg.swatches.push_back({LegendSwatch::Shape::Disk, kLightGrey, 6, "ke <= mean"});
    lg.notes.push_back("mean ke = " + num(mean));
}
} // namespace

extern constinit const ViewDescriptor kViewKeHot = {
    .id = View::KeHot,
    .name = "ke-hot",
    .help = "disks above the mean kinetic energy black, the others light grey (the paper's hot grains)",
    .needs = {.kinetic = true},
    .build = build,
};

} // namespace gs::render
