// The views' CPU side (scene_builder.h): for each view the disks' colours, the segments,
// the dots and the legend, from a frame. A few µs per thousand disks.
#include "scene_builder.h"

#include "views/ke.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace gs::render {

namespace {

// The value below which a share p of `v` lies (nearest rank); 0 for an empty v.
double percentile(std::vector<float>& scratch, double p) {
    if (scratch.empty()) return 0;
    const std::size_t k = std::min(scratch.size() - 1, static_cast<std::size_t>(p * (scratch.size() - 1) + 0.5));
    std::nth_element(scratch.begin(), scratch.begin() + k, scratch.end());
    return scratch[k];
}

std::string num(double v, const char* fmt = "%.3g") {
    char buf[64];
    std::snprintf(buf, sizeof buf, fmt, v);
    return buf;
}

class SceneBuilder {
public:
    SceneBuilder(const Frame& f, const Mapping& m, Scene& s, std::vector<float>& scratch)
        : f_(f), m_(m), s_(s), scratch_(scratch) {
        n_ = std::min({f.x.size(), f.y.size(), f.r.size()});
        double sr = 0;
        for (std::size_t i = 0; i < n_; ++i) sr += f.r[i];
        mean_r_ = n_ ? sr / n_ : 0.01;
        if (!(mean_r_ > 0)) mean_r_ = 0.01;
    }

    void build(View v) {
        switch (v) {
        case View::Ke: ke(); break;
        case View::KeHot: keHot(); break;
        case View::Velocity: velocity(); break;
        case View::Sliding: sliding(); break;
        case View::Boxes: boxes(); break;
        case View::Forces: forces(); break;
        case View::Status: status(); break;
        case View::Rotation: rotation(); break;
        case View::Displacement: displacement(); break;
        }
        walls();
    }

private:
    const Frame& f_;
    const Mapping& m_;
    Scene& s_;
    std::vector<float>& scratch_;
    std::size_t n_ = 0;
    double mean_r_ = 0.01;

    void plainDisks(Rgb8 c, std::uint8_t a = 255) {
        for (std::size_t i = 0; i < n_; ++i) s_.disks.push_back(disk(f_.x[i], f_.y[i], f_.r[i], c, a));
    }
    // A dot of radius `frac` mean radii, at least `min_px` pixels.
    float dotRadius(double frac, double min_px) const {
        return static_cast<float>(std::max(frac * mean_r_, min_px / m_.scale));
    }
    void walls() {
        if (!f_.has_walls) return;
        const float l = f_.x_left, r = f_.x_right, b = f_.y_bottom, t = f_.y_top;
        const float w = 2.0f;
        s_.lines.push_back(seg(l, b, r, b, w, kWall));
        s_.lines.push_back(seg(r, b, r, t, w, kWall));
        s_.lines.push_back(seg(r, t, l, t, w, kWall));
        s_.lines.push_back(seg(l, t, l, b, w, kWall));
    }
    void bar(Colormap map, double lo, double hi, const std::vector<double>& tick_values, const char* fmt) {
        s_.legend.has_bar = true;
        s_.legend.map = map;
        for (double v : tick_values) s_.legend.ticks.push_back({(v - lo) / (hi - lo), num(v, fmt)});
    }

    void ke() {
        const KeScale sc = keScale(f_);
        const bool have = f_.ke.size() >= n_;
        for (std::size_t i = 0; i < n_; ++i)
            s_.disks.push_back(disk(f_.x[i], f_.y[i], f_.r[i], have ? keColor(f_.ke[i], sc) : kLightGrey));
        s_.legend.title = "kinetic energy per disk, log10 scale";
        s_.legend.has_bar = true;
        s_.legend.map = Colormap::Viridis;
        for (int k = static_cast<int>(std::ceil(sc.lo - 1e-9)); k <= std::floor(sc.hi + 1e-9); ++k)
            s_.legend.ticks.push_back({(k - sc.lo) / (sc.hi - sc.lo), "1e" + std::to_string(k)});
        s_.legend.notes.push_back("6 decades below the max (" + num(std::pow(10.0, sc.hi)) + ")");
        if (!have) s_.legend.notes.push_back("(no ke in this frame)");
    }

    void keHot() {
        const bool have = f_.ke.size() >= n_;
        double mean = 0, total = 0;
        for (std::size_t i = 0; have && i < n_; ++i) total += f_.ke[i];
        mean = n_ ? total / n_ : 0;
        double frac = f_.ke_hot_fraction, share = f_.ke_hot_share;
        if (have && frac == 0 && share == 0 && total > 0) { // frame without the precomputed shares
            std::size_t hot = 0;
            double e = 0;
            for (std::size_t i = 0; i < n_; ++i)
                if (f_.ke[i] > mean) ++hot, e += f_.ke[i];
            frac = static_cast<double>(hot) / n_;
            share = e / total;
        }
        for (std::size_t i = 0; i < n_; ++i)
            s_.disks.push_back(disk(f_.x[i], f_.y[i], f_.r[i], have && f_.ke[i] > mean ? kBlack : kLightGrey));
        s_.legend.title = "hot disks (ke above the mean ke)";
        s_.legend.swatches.push_back({LegendSwatch::Shape::Disk, kBlack, 6,
                                      "ke > mean: " + num(100 * frac, "%.1f") + "% of disks, " +
                                          num(100 * share, "%.1f") + "% of E_kin"});
        s_.legend.swatches.push_back({LegendSwatch::Shape::Disk, kLightGrey, 6, "ke <= mean"});
        s_.legend.notes.push_back("mean ke = " + num(mean));
    }

    void velocity() {
        plainDisks(kLightGrey);
        const bool have = f_.vx.size() >= n_ && f_.vy.size() >= n_;
        scratch_.clear();
        for (std::size_t i = 0; have && i < n_; ++i) scratch_.push_back(std::hypot(f_.vx[i], f_.vy[i]));
        const double p99 = percentile(scratch_, 0.99);
        const double d = 2 * mean_r_;
        const double k = p99 > 0 ? d / p99 : 0; // world length per unit speed
        const double min_len = 0.5 / m_.scale;  // arrows shorter than half a pixel are left out
        for (std::size_t i = 0; have && k > 0 && i < n_; ++i) {
            const double ax = f_.vx[i] * k, ay = f_.vy[i] * k;
            const double len = std::hypot(ax, ay);
            if (len < min_len) continue;
            arrow(f_.x[i], f_.y[i], f_.x[i] + ax, f_.y[i] + ay, 1.2f, kArrow);
        }
        const bool other = !f_.vector_label.empty();
        s_.legend.title = other ? f_.vector_label : "velocity";
        s_.legend.swatches.push_back({LegendSwatch::Shape::Arrow, kArrow, static_cast<float>(d * m_.scale),
                                      "= 1 mean diameter"});
        s_.legend.notes.push_back((other ? "= |u| " : "= |v| ") + num(p99) + " (99th percentile)");
    }
    void arrow(double x0, double y0, double x1, double y1, float w, Rgb8 c) {
        s_.lines.push_back(seg(x0, y0, x1, y1, w, c));
        const double dx = x1 - x0, dy = y1 - y0, len = std::hypot(dx, dy);
        if (len * m_.scale < 4) return; // a head would be a blur under 4 px: shaft only (and cheaper)
        const double head = std::min(0.35 * len, std::max(0.25 * len, 3.0 / m_.scale));
        const double ux = dx / len, uy = dy / len;
        const double ca = std::cos(0.45), sa = std::sin(0.45);
        for (double sgn : {1.0, -1.0}) {
            const double hx = -ux * ca + sgn * uy * sa, hy = -uy * ca - sgn * ux * sa;
            s_.lines.push_back(seg(x1, y1, x1 + head * hx, y1 + head * hy, w, c));
        }
    }

    void sliding() {
        plainDisks(kLightGrey);
        const float rd = dotRadius(0.3, 1.5);
        std::size_t count = 0;
        for (const FrameContact& c : f_.contacts)
            if (c.status == 1) s_.dots.push_back(disk(c.px, c.py, rd, kSlidingRed)), ++count;
        s_.legend.title = "sliding contacts";
        s_.legend.swatches.push_back({LegendSwatch::Shape::Disk, kSlidingRed, 3,
                                      "sliding contact (" + std::to_string(count) + ")"});
        s_.legend.swatches.push_back({LegendSwatch::Shape::Disk, kLightGrey, 6, "disk"});
    }

    void boxes() {
        const BoxGrid& g = f_.boxes;
        int mx = 0;
        const bool have = g.nx > 0 && g.ny > 0 && g.counts.size() >= static_cast<std::size_t>(g.nx) * g.ny;
        for (int i = 0; have && i < g.nx * g.ny; ++i) mx = std::max(mx, g.counts[i]);
        const double top = std::max(mx, 1);
        for (int iy = 0; have && iy < g.ny; ++iy) {
            const double yc = g.y0 + (iy + 0.5) * g.wy;
            const float h_px = static_cast<float>(g.wy * m_.scale);
            for (int ix = 0; ix < g.nx; ++ix) {
                const Rgb8 c = colormap(Colormap::Heat, g.counts[iy * g.nx + ix] / top);
                s_.rects.push_back(seg(g.x0 + ix * g.wx, yc, g.x0 + (ix + 1) * g.wx, yc, h_px, c));
            }
        }
        plainDisks({60, 60, 60}, 40); // faint outlines of the packing
        s_.legend.title = "sliding contacts per box";
        std::vector<double> ticks;
        const int step = std::max(1, static_cast<int>(std::ceil(top / 5)));
        for (int v = 0; v <= top; v += step) ticks.push_back(v);
        bar(Colormap::Heat, 0, top, ticks, "%.0f");
        s_.legend.notes.push_back(have ? std::to_string(g.nx) + " x " + std::to_string(g.ny) + " boxes, max " +
                                             std::to_string(mx)
                                       : "(no box counts in this frame)");
    }

    void forces() {
        plainDisks(kFaintGrey);
        double sum = 0;
        std::size_t m = 0;
        for (const FrameContact& c : f_.contacts)
            if (c.fn > 0) sum += c.fn, ++m;
        const double mean = m ? sum / m : 1;
        const double w_mean = 0.4 * mean_r_ * m_.scale; // pixels for a mean force
        const double w_max = 2 * mean_r_ * m_.scale;    // capped at one mean diameter
        for (const FrameContact& c : f_.contacts) {
            if (!(c.fn > 0) || c.i < 0 || c.j < 0 || static_cast<std::size_t>(c.i) >= n_ ||
                static_cast<std::size_t>(c.j) >= n_)
                continue;
            const float w = static_cast<float>(std::min(w_max, w_mean * c.fn / mean));
            s_.lines.push_back(seg(f_.x[c.i], f_.y[c.i], f_.x[c.j], f_.y[c.j], w, kForce));
        }
        s_.legend.title = "force chains";
        s_.legend.swatches.push_back({LegendSwatch::Shape::Line, kForce, static_cast<float>(std::max(1.0, w_mean)),
                                      "width ~ fn / mean fn (mean " + num(mean) + ")"});
        s_.legend.notes.push_back(std::to_string(m) + " contacts with fn > 0");
    }

    void status() {
        plainDisks(kFaintGrey);
        const float rd = dotRadius(0.3, 1.5);
        std::size_t nc = 0, ns = 0, nch = 0;
        for (const FrameContact& c : f_.contacts)
            if (c.changed) s_.dots.push_back(disk(c.px, c.py, 1.8f * rd, kChanged)), ++nch;
        for (const FrameContact& c : f_.contacts) {
            s_.dots.push_back(disk(c.px, c.py, rd, c.status == 1 ? kSlidingStatus : kClosedBlue));
            ++(c.status == 1 ? ns : nc);
        }
        s_.legend.title = "contact status";
        s_.legend.swatches.push_back({LegendSwatch::Shape::Disk, kClosedBlue, 3, "C closed (" + std::to_string(nc) + ")"});
        s_.legend.swatches.push_back(
            {LegendSwatch::Shape::Disk, kSlidingStatus, 3, "S sliding (" + std::to_string(ns) + ")"});
        s_.legend.swatches.push_back(
            {LegendSwatch::Shape::Ring, kChanged, 5, "status changed (" + std::to_string(nch) + ")"});
    }

    void rotation() {
        const bool have = f_.rotation.size() >= n_;
        scratch_.clear();
        for (std::size_t i = 0; have && i < n_; ++i) scratch_.push_back(std::fabs(f_.rotation[i]));
        double R = percentile(scratch_, 0.99);
        if (!(R > 0)) R = 1e-12;
        for (std::size_t i = 0; i < n_; ++i) {
            const Rgb8 c = have ? colormap(Colormap::Diverging, 0.5 + 0.5 * f_.rotation[i] / R) : kLightGrey;
            s_.disks.push_back(disk(f_.x[i], f_.y[i], f_.r[i], c));
        }
        s_.legend.title = "rotation since loading began [rad]";
        bar(Colormap::Diverging, -R, R, {-R, 0.0, R}, "%.2g");
        s_.legend.notes.push_back("blue clockwise, red counter-clockwise");
        s_.legend.notes.push_back("scale +-99th percentile of |rotation|");
    }

    void displacement() {
        const bool have = f_.dx.size() >= n_ && f_.dy.size() >= n_;
        scratch_.clear();
        for (std::size_t i = 0; have && i < n_; ++i) scratch_.push_back(std::hypot(f_.dx[i], f_.dy[i]));
        double D = percentile(scratch_, 0.99);
        if (!(D > 0)) D = 1e-12;
        for (std::size_t i = 0; i < n_; ++i) {
            const Rgb8 c = have ? colormap(Colormap::Viridis, std::hypot(f_.dx[i], f_.dy[i]) / D) : kLightGrey;
            s_.disks.push_back(disk(f_.x[i], f_.y[i], f_.r[i], c));
        }
        s_.legend.title = "|non-affine displacement|";
        bar(Colormap::Viridis, 0, D, {0.0, 0.5 * D, D}, "%.2g");
        s_.legend.notes.push_back("scale 0 .. 99th percentile (" + num(D / (2 * mean_r_), "%.2g") + " diameters)");
    }
};

} // namespace

void buildScene(const Frame& f, const Mapping& m, View v, Scene& s, std::vector<float>& scratch) {
    s.clear();
    SceneBuilder(f, m, s, scratch).build(v);
}

} // namespace gs::render
