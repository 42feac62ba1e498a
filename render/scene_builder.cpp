// The views' shared CPU side (scene_builder.h); each view's own part is in views/*.cpp.
// A few µs per thousand disks.
#include "scene_builder.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace gs::render {

double percentile(std::vector<float>& scratch, double p) {
    if (scratch.empty()) return 0;
    const std::size_t k = std::min(scratch.size() - 1, static_cast<std::size_t>(p * (scratch.size() - 1) + 0.5));
    std::nth_element(scratch.begin(), scratch.begin() + k, scratch.end());
    return scratch[k];
}

std::string num(double v, const char* fmt) {
    char buf[64];
    std::snprintf(buf, sizeof buf, fmt, v);
    return buf;
}

SceneBuilder::SceneBuilder(const Frame& frame, const Mapping& mapping, Scene& scene, std::vector<float>& work,
                           const ColourRange* fixed)
    : f(frame), m(mapping), s(scene), scratch(work), range(fixed) {
    n = std::min({f.x.size(), f.y.size(), f.r.size()});
    double sr = 0;
    for (std::size_t i = 0; i < n; ++i) sr += f.r[i];
    mean_r = n ? sr / n : 0.01;
    if (!(mean_r > 0)) mean_r = 0.01;
}

void SceneBuilder::plainDisks(Rgb8 c, std::uint8_t a) {
    for (std::size_t i = 0; i < n; ++i) s.disks.push_back(disk(f.x[i], f.y[i], f.r[i], c, a));
}

float SceneBuilder::dotRadius(double frac, double min_px) const {
    return static_cast<float>(std::max(frac * mean_r, min_px / m.scale));
}

void SceneBuilder::walls() {
    if (!f.has_walls) return;
    const float l = f.x_left, r = f.x_right, b = f.y_bottom, t = f.y_top;
    const float w = 2.0f;
    s.lines.push_back(seg(l, b, r, b, w, kWall));
    s.lines.push_back(seg(r, b, r, t, w, kWall));
    s.lines.push_back(seg(r, t, l, t, w, kWall));
    s.lines.push_back(seg(l, t, l, b, w, kWall));
}

void SceneBuilder::bar(Colormap map, double lo, double hi, const std::vector<double>& tick_values, const char* fmt) {
    s.legend.has_bar = true;
    s.legend.map = map;
    for (double v : tick_values) s.legend.ticks.push_back({(v - lo) / (hi - lo), num(v, fmt)});
}

bool hasColourScale(View v) {
    return v == View::Ke || v == View::KeNonaffine || v == View::Rotation || v == View::Displacement;
}

double ownScaleTop(const Frame& f, View v) {
    const std::size_t n = std::min({f.x.size(), f.y.size(), f.r.size()});
    std::vector<float> w;
    if (v == View::Ke || v == View::KeNonaffine) {
        const std::vector<float>& e = v == View::Ke ? f.ke : f.ke_nonaffine;
        float mx = 0;
        for (std::size_t i = 0; i < std::min(n, e.size()); ++i) mx = std::max(mx, e[i]);
        return mx;
    }
    if (v == View::Rotation && f.rotation.size() >= n) {
        for (std::size_t i = 0; i < n; ++i) w.push_back(std::fabs(f.rotation[i]));
        return percentile(w, 0.99);
    }
    if (v == View::Displacement && f.dx.size() >= n && f.dy.size() >= n) {
        for (std::size_t i = 0; i < n; ++i) w.push_back(std::hypot(f.dx[i], f.dy[i]));
        return percentile(w, 0.99);
    }
    return 0;
}

ColourRange rangeFromTop(View v, double top) {
    if (v == View::Ke || v == View::KeNonaffine) return {top * 1e-6, top, ""};
    if (v == View::Rotation) return {-top, top, ""};
    return {0, top, ""};
}

void buildScene(const Frame& f, const Mapping& m, View v, Scene& s, std::vector<float>& scratch,
                const ColourRange* range) {
    s.clear();
    SceneBuilder b(f, m, s, scratch, range);
    describe(v).build(b);
    b.walls();
}

} // namespace gs::render
