// velocity: light grey disks, an arrow from each centre; the 99th-percentile speed is one mean
// diameter long; arrows are cut where they would cross a wall. Also draws other per-disk vectors (Frame::vector_label, e.g. a mode of K).
#include "scene_builder.h"

#include <algorithm>
#include <cmath>

namespace gs::render {

namespace {
// An arrow from (x0, y0) to (x1, y1): a shaft and a two-stroke head 35 % of its length, at
// least 4 px and at most 8 px (half the arrow at most), so that the direction reads at any zoom.
void arrow(SceneBuilder& b, double x0, double y0, double x1, double y1, float w, Rgb8 c) {
    const double scale = b.m.scale;
    b.s.lines.push_back(seg(x0, y0, x1, y1, w, c));
    const double dx = x1 - x0, dy = y1 - y0, len = std::hypot(dx, dy);
    if (len * scale < 4) return; // a head would be a blur under 4 px: shaft only (and cheaper)
    const double head = std::min(0.5 * len, std::clamp(0.35 * len, 4.0 / scale, 8.0 / scale));
    const double ux = dx / len, uy = dy / len;
    const double ca = std::cos(0.5), sa = std::sin(0.5);
    for (double sgn : {1.0, -1.0}) {
        const double hx = -ux * ca + sgn * uy * sa, hy = -uy * ca - sgn * ux * sa;
        b.s.lines.push_back(seg(x1, y1, x1 + head * hx, y1 + head * hy, w, c));
    }
}

// The fraction of (ax, ay) from (x, y) that stays inside the box [x0, x1] x [y0, y1] (1: all).
double insideFraction(double x, double y, double ax, double ay, double x0, double x1, double y0, double y1) {
    double t = 1;
    if (ax > 0 && x + ax > x1) t = std::min(t, (x1 - x) / ax);
    if (ax < 0 && x + ax < x0) t = std::min(t, (x0 - x) / ax);
    if (ay > 0 && y + ay > y1) t = std::min(t, (y1 - y) / ay);
    if (ay < 0 && y + ay < y0) t = std::min(t, (y0 - y) / ay);
    return std::max(0.0, t);
}

void build(SceneBuilder& b) {
    const Frame& f = b.f;
    const std::size_t n = b.n;
    Legend& lg = b.s.legend;
    b.plainDisks(kLightGrey);
    const bool have = f.vx.size() >= n && f.vy.size() >= n;
    b.scratch.clear();
    for (std::size_t i = 0; have && i < n; ++i) b.scratch.push_back(std::hypot(f.vx[i], f.vy[i]));
    const double p99 = percentile(b.scratch, 0.99);
    const double d = 2 * b.mean_r;
    const double k = p99 > 0 ? d / p99 : 0; // world length per unit speed
    const double min_len = 0.5 / b.m.scale; // arrows shorter than half a pixel are left out
    for (std::size_t i = 0; have && k > 0 && i < n; ++i) {
        double ax = f.vx[i] * k, ay = f.vy[i] * k;
        if (f.has_walls) { // cut at the walls: an arrow never leaves the box
            const double t = insideFraction(f.x[i], f.y[i], ax, ay, f.x_left, f.x_right, f.y_bottom, f.y_top);
            ax *= t, ay *= t;
        }
        const double len = std::hypot(ax, ay);
        if (len < min_len) continue;
        arrow(b, f.x[i], f.y[i], f.x[i] + ax, f.y[i] + ay, 1.4f, kArrow);
    }
    const bool other = !f.vector_label.empty();
    lg.title = other ? f.vector_label : "velocity";
    lg.swatches.push_back({LegendSwatch::Shape::Arrow, kArrow, static_cast<float>(d * b.m.scale), "= 1 mean diameter"});
    lg.notes.push_back((other ? "= |u| " : "= |v| ") + num(p99) + " (99th percentile)");
}
} // namespace

extern constinit const ViewDescriptor kViewVelocity = {
    .id = View::Velocity,
    .name = "velocity",
    .help = "light grey disks, an arrow from each centre (the 99th-percentile speed is one mean diameter)",
    .needs = {.velocity = true},
    .build = build,
};

} // namespace gs::render
