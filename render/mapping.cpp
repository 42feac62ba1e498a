#include "mapping.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace gs::render {

Mapping worldToPixel(const Frame& f, const RenderSettings& s) {
    double x0, y0, x1, y1;
    if (s.has_zoom) {
        x0 = s.zx0, y0 = s.zy0, x1 = s.zx1, y1 = s.zy1;
        if (!(x1 > x0) || !(y1 > y0))
            throw std::invalid_argument("zoom rectangle [" + std::to_string(x0) + ", " + std::to_string(x1) +
                                        "] x [" + std::to_string(y0) + ", " + std::to_string(y1) +
                                        "] is empty: expected zx1 > zx0 and zy1 > zy0");
    } else {
        x0 = f.x_left, x1 = f.x_right, y0 = f.y_bottom, y1 = f.y_top;
        if (!(x1 > x0)) x0 -= 0.5, x1 = x0 + 1;
        if (!(y1 > y0)) y0 -= 0.5, y1 = y0 + 1;
        const double margin = 0.03 * std::max(x1 - x0, y1 - y0);
        x0 -= margin, x1 += margin, y0 -= margin, y1 += margin;
    }
    Mapping m;
    m.scale = std::min(s.width / (x1 - x0), s.height / (y1 - y0));
    m.wx0 = x0;
    m.wy1 = y1;
    m.ox = 0.5 * (s.width - m.scale * (x1 - x0));
    m.oy = 0.5 * (s.height - m.scale * (y1 - y0));
    return m;
}

} // namespace gs::render
