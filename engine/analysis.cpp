#include "analysis.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace gs {

namespace {

// Boxes along one axis and the index of a coordinate, clamped into [0, n - 1].
int boxesAlong(double extent, double side) {
    if (!(extent > 0) || !(side > 0)) return 1;
    const double n = std::round(extent / side);
    if (!(n >= 1)) return 1;
    return n > 1e6 ? 1000000 : static_cast<int>(n);
}

int boxIndex(double p, double origin, double width, int n) {
    if (!(width > 0)) return 0;
    const double s = std::floor((p - origin) / width);
    if (s <= 0) return 0;
    if (s >= n - 1) return n - 1;
    return static_cast<int>(s);
}

} // namespace

BoxCount countInBoxes(const std::vector<double>& px, const std::vector<double>& py, double x0, double y0,
                      double lx, double ly, double side) {
    BoxCount b;
    b.nx = boxesAlong(lx, side);
    b.ny = boxesAlong(ly, side);
    if (static_cast<double>(b.nx) * b.ny > 1e8)
        throw std::invalid_argument("countInBoxes: a side of " + std::to_string(side) + " tiles " + std::to_string(lx) +
                                    " x " + std::to_string(ly) + " into more than 1e8 boxes");
    b.x0 = x0;
    b.y0 = y0;
    b.wx = lx / b.nx;
    b.wy = ly / b.ny;
    b.counts.assign(static_cast<std::size_t>(b.nx) * b.ny, 0);
    const std::size_t n = std::min(px.size(), py.size());
    for (std::size_t k = 0; k < n; ++k) {
        if (!std::isfinite(px[k]) || !std::isfinite(py[k])) continue;
        const int ix = boxIndex(px[k], x0, b.wx, b.nx);
        const int iy = boxIndex(py[k], y0, b.wy, b.ny);
        ++b.counts[static_cast<std::size_t>(iy) * b.nx + ix];
    }
    return b;
}

TTest tTest(const BoxCount& boxes) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const int n = static_cast<int>(boxes.counts.size());
    if (n < 2) return {nan, nan, nan, n};
    double sum = 0;
    for (int c : boxes.counts) sum += c;
    const double mean = sum / n;
    double ss = 0;
    for (int c : boxes.counts) ss += (c - mean) * (c - mean);
    const double var = ss / (n - 1);
    return {(var - mean) / std::sqrt(2.0 / (n - 1)), mean, var, n};
}

void slidingContactPoints(const Simulation& sim, std::vector<double>& px, std::vector<double>& py) {
    const auto& p = sim.state().particles;
    const auto& c = sim.state().pairs;
    px.clear();
    py.clear();
    for (Index k = 0; k < c.size(); ++k) {
        if (c.status[k] != ContactStatus::Sliding) continue;
        const Index a = c.i[k], b = c.j[k];
        const Real dx = p.x[b] - p.x[a], dy = p.y[b] - p.y[a];
        const Real d = std::hypot(dx, dy);
        if (!(d > 0)) continue;
        // Symmetric in a <-> b: (r_a - delta/2) + (r_b - delta/2) = d.
        const Real along = p.r[a] - Real(0.5) * (p.r[a] + p.r[b] - d);
        px.push_back(p.x[a] + along * dx / d);
        py.push_back(p.y[a] + along * dy / d);
    }
}

BoxCount slidingBoxes(const Simulation& sim, double side_in_diameters) {
    const auto& p = sim.state().particles;
    const auto& w = sim.state().walls;
    double rsum = 0;
    for (Index k = 0; k < p.size(); ++k) rsum += p.r[k];
    const double diameter = p.size() > 0 ? 2 * rsum / p.size() : 0;
    double x0, y0, lx, ly;
    if (w.present) {
        x0 = w.x_left;
        y0 = w.y_bottom;
        lx = w.lx();
        ly = w.ly();
    } else if (p.size() > 0) {
        double xmin = std::numeric_limits<double>::infinity(), ymin = xmin, xmax = -xmin, ymax = -xmin;
        for (Index k = 0; k < p.size(); ++k) {
            xmin = std::min(xmin, p.x[k] - p.r[k]);
            xmax = std::max(xmax, p.x[k] + p.r[k]);
            ymin = std::min(ymin, p.y[k] - p.r[k]);
            ymax = std::max(ymax, p.y[k] + p.r[k]);
        }
        x0 = xmin;
        y0 = ymin;
        lx = xmax - xmin;
        ly = ymax - ymin;
    } else {
        x0 = y0 = lx = ly = 0;
    }
    std::vector<double> px, py;
    slidingContactPoints(sim, px, py);
    return countInBoxes(px, py, x0, y0, lx, ly, side_in_diameters * diameter);
}

TTest slidingTTest(const Simulation& sim, double side_in_diameters) {
    return tTest(slidingBoxes(sim, side_in_diameters));
}

double wallPower(const Simulation& sim) {
    const auto& w = sim.state().walls;
    if (!w.present) return 0;
    // predict() adds -dt (f_applied_x v_right + f_applied_y v_top) to state.work.
    return -(w.f_applied_x * w.v_right + w.f_applied_y * w.v_top);
}

HotGrains hotGrains(const Simulation& sim) {
    const auto& p = sim.state().particles;
    const Index n = p.size();
    if (n == 0) return {0, 0};
    std::vector<double> e(static_cast<std::size_t>(n));
    double total = 0;
    for (Index k = 0; k < n; ++k) {
        e[k] = 0.5 * (p.mass[k] * (p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k]) + p.inertia[k] * p.omega[k] * p.omega[k]);
        total += e[k];
    }
    if (!(total > 0)) return {0, 0};
    const double mean = total / n;
    Index hot = 0;
    double hot_e = 0;
    for (Index k = 0; k < n; ++k)
        if (e[k] > mean) {
            ++hot;
            hot_e += e[k];
        }
    return {static_cast<double>(hot) / n, hot_e / total};
}

} // namespace gs
