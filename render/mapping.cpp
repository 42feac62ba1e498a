#include "mapping.h"

#include "layout.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace gs::render {

WorldRect fullView(const Frame& f) {
    double x0 = f.x_left, x1 = f.x_right, y0 = f.y_bottom, y1 = f.y_top;
    if (!(x1 > x0)) x0 -= 0.5, x1 = x0 + 1;
    if (!(y1 > y0)) y0 -= 0.5, y1 = y0 + 1;
    const double margin = 0.03 * std::max(x1 - x0, y1 - y0);
    return {x0 - margin, y0 - margin, x1 + margin, y1 + margin};
}

RenderSettings zoomedOn(RenderSettings s, const Frame& f, double cx, double cy, double half) {
    if (!(half > 0) || !std::isfinite(half) || !std::isfinite(cx) || !std::isfinite(cy))
        throw std::invalid_argument("zoom on (" + std::to_string(cx) + ", " + std::to_string(cy) + ") with half-width " +
                                    std::to_string(half) + ": expected a finite centre and a half-width > 0");
    const WorldRect v = fullView(f);
    half = std::min(half, 0.5 * std::max(v.x1 - v.x0, v.y1 - v.y0));
    // One axis: the window's centre, inside [lo + half, hi - half] (the middle when too narrow).
    auto place = [half](double c, double lo, double hi) {
        return hi - lo <= 2 * half ? 0.5 * (lo + hi) : std::clamp(c, lo + half, hi - half);
    };
    const double x = place(cx, v.x0, v.x1), y = place(cy, v.y0, v.y1);
    s.has_zoom = true;
    s.zx0 = x - half, s.zx1 = x + half;
    s.zy0 = y - half, s.zy1 = y + half;
    return s;
}

Mapping worldToPixel(const Frame& f, const RenderSettings& s, const PixelRect* picture) {
    double x0, y0, x1, y1;
    if (s.has_zoom) {
        x0 = s.zx0, y0 = s.zy0, x1 = s.zx1, y1 = s.zy1;
        if (!(x1 > x0) || !(y1 > y0))
            throw std::invalid_argument("zoom rectangle [" + std::to_string(x0) + ", " + std::to_string(x1) +
                                        "] x [" + std::to_string(y0) + ", " + std::to_string(y1) +
                                        "] is empty: expected zx1 > zx0 and zy1 > zy0");
    } else {
        const WorldRect v = fullView(f);
        x0 = v.x0, y0 = v.y0, x1 = v.x1, y1 = v.y1;
    }
    const PixelRect area = picture ? *picture : frameLayout(f, s).picture; // beside the HUD and the legend (layout.h)
    Mapping m;
    m.scale = std::min(area.width() / (x1 - x0), area.height() / (y1 - y0));
    m.wx0 = x0;
    m.wy1 = y1;
    m.ox = area.x0 + 0.5 * (area.width() - m.scale * (x1 - x0));
    m.oy = area.y0 + 0.5 * (area.height() - m.scale * (y1 - y0));
    return m;
}

} // namespace gs::render
