// ke: disks coloured by log10(ke), Viridis, 6 decades under the frame's most energetic disk.
#include "ke.h"

#include "scene_builder.h"

#include <cmath>
#include <string>

namespace gs::render {

KeScale keScale(const Frame& f, const ColourRange* fixed) { return keScaleOf(f.ke, fixed); }

KeScale keScaleOf(const std::vector<float>& ke, const ColourRange* fixed) {
    if (fixed && fixed->lo > 0 && fixed->hi > fixed->lo) return {std::log10(fixed->lo), std::log10(fixed->hi)};
    float mx = 0;
    for (float k : ke)
        if (k > mx) mx = k;
    KeScale s;
    if (mx > 0) {
        s.hi = std::log10(static_cast<double>(mx));
        s.lo = s.hi - 6;
    }
    return s;
}

Rgb8 keColor(double ke, const KeScale& s) {
    if (!(ke > 0)) return colormap(Colormap::Viridis, 0);
    return colormap(Colormap::Viridis, (std::log10(ke) - s.lo) / (s.hi - s.lo));
}

void keLikeView(SceneBuilder& b, const std::vector<float>& ke, const std::string& title) {
    const Frame& f = b.f;
    Legend& lg = b.s.legend;
    const KeScale sc = keScaleOf(ke, b.range);
    const bool have = ke.size() >= b.n;
    for (std::size_t i = 0; i < b.n; ++i)
        b.s.disks.push_back(disk(f.x[i], f.y[i], f.r[i], have ? keColor(ke[i], sc) : kLightGrey));
    lg.title = title;
    lg.has_bar = true;
    lg.map = Colormap::Viridis;
    for (int k = static_cast<int>(std::ceil(sc.lo - 1e-9)); k <= std::floor(sc.hi + 1e-9); ++k)
        lg.ticks.push_back({(k - sc.lo) / (sc.hi - sc.lo), "1e" + std::to_string(k)});
    if (b.range) {
        lg.notes.push_back("fixed " + num(b.range->lo) + " .. " + num(b.range->hi));
        lg.notes.push_back("(" + b.range->note + ")");
    }
    else {
        lg.notes.push_back("6 decades below this frame's max");
        lg.notes.push_back("(" + num(std::pow(10.0, sc.hi)) + "; a scale per frame)");
    }
    if (!have) lg.notes.push_back("(no energies in this frame)");
}

namespace {
void build(SceneBuilder& b) { keLikeView(b, b.f.ke, "kinetic energy per disk, log10 scale"); }
} // namespace

extern constinit const ViewDescriptor kViewKe = {
    .id = View::Ke,
    .name = "ke",
    .help = "disks coloured by log10 of their kinetic energy (Viridis, 6 decades under the max)",
    .needs = {.kinetic = true},
    .build = build,
};

} // namespace gs::render
