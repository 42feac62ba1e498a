#include "colormap.h"

#include <algorithm>
#include <cmath>
#include <iterator>

namespace gs::render {

namespace {

struct Stop {
    double t;
    Rgb8 c;
};

// Control points written for grainscope (approximating the look of matplotlib's viridis,
// ColorBrewer's YlOrRd and RdBu); not copied tables.
constexpr Stop kViridis[] = {
    {0.000, {68, 1, 84}},    {0.125, {71, 44, 122}},  {0.250, {59, 81, 139}},
    {0.375, {44, 113, 142}}, {0.500, {33, 144, 141}}, {0.625, {39, 173, 129}},
    {0.750, {92, 200, 99}},  {0.875, {170, 220, 50}}, {1.000, {253, 231, 37}},
};
constexpr Stop kHeat[] = {
    {0.00, {255, 255, 204}}, {0.25, {254, 217, 118}}, {0.50, {253, 141, 60}},
    {0.75, {227, 26, 28}},   {1.00, {128, 0, 38}},
};
constexpr Stop kDiverging[] = {
    {0.00, {33, 102, 172}}, {0.25, {103, 169, 207}}, {0.50, {247, 247, 247}},
    {0.75, {239, 138, 98}}, {1.00, {178, 24, 43}},
};

template <std::size_t N>
Rgb8 lookup(const Stop (&stops)[N], double t) {
    if (!(t > 0)) return stops[0].c; // also NaN
    if (t >= 1) return stops[N - 1].c;
    std::size_t k = 1;
    while (k + 1 < N && stops[k].t < t) ++k;
    const Stop& a = stops[k - 1];
    const Stop& b = stops[k];
    const double u = (t - a.t) / (b.t - a.t);
    auto mix = [u](std::uint8_t x, std::uint8_t y) {
        return static_cast<std::uint8_t>(std::lround(x + (static_cast<double>(y) - x) * u));
    };
    return {mix(a.c.r, b.c.r), mix(a.c.g, b.c.g), mix(a.c.b, b.c.b)};
}

} // namespace

Rgb8 colormap(Colormap map, double t) {
    switch (map) {
    case Colormap::Viridis: return lookup(kViridis, t);
    case Colormap::Heat: return lookup(kHeat, t);
    case Colormap::Diverging: return lookup(kDiverging, t);
    }
    return {};
}

} // namespace gs::render
