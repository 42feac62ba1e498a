// The paper's spatial and energetic analyses of one moment (Secs. 3.4-4), computed from
// the state on demand and read-only: the t-test of the sliding contacts (Eq. 11), the power
// of the applied wall forces and the hot grains (Figs. 14, 15). Definitions: docs/analyses.md.
#pragma once

#include "simulation.h"

#include <vector>

namespace gs {

// Points counted in a tiling of the rectangle [x0, x0 + nx wx] x [y0, y0 + ny wy] into
// nx x ny equal boxes, row-major from the bottom: counts[iy * nx + ix].
struct BoxCount {
    int nx = 0, ny = 0;
    double x0 = 0, y0 = 0; // lower left corner of box (0, 0)
    double wx = 0, wy = 0; // box sides
    std::vector<int> counts;
};

// Tiles [x0, x0 + lx] x [y0, y0 + ly] with nx = max(1, round(lx / side)) by
// ny = max(1, round(ly / side)) boxes of lx/nx x ly/ny (nearly square, the tiling covers the
// rectangle exactly) and counts the points in each. A point on or beyond the outer boundary
// is clamped into the edge box, so every finite point is counted; non-finite points are not.
// side <= 0 or a non-positive extent gives one box along that axis; more than 1e8 boxes
// (a side far too small) is std::invalid_argument.
BoxCount countInBoxes(const std::vector<double>& px, const std::vector<double>& py, double x0, double y0,
                      double lx, double ly, double side);

// Index-of-dispersion t-test of box counts (paper Eq. 11): mean and sample variance (n - 1)
// of the counts of the n boxes, t = (var - mean) / sqrt(2 / (n - 1)). t < 0: more even
// than a Poisson process, t > 0: clustered. NaN fields when n < 2.
struct TTest {
    double t, mean, var;
    int boxes;
};
TTest tTest(const BoxCount& boxes);

// Contact points of the sliding disk-disk contacts: the middle of the overlap on the line of
// centres, x_a + (r_a - delta/2) n_ab (the formula of the recorder's contact_point).
void slidingContactPoints(const Simulation& sim, std::vector<double>& px, std::vector<double>& py);

// The sliding contacts counted in boxes of side side_in_diameters * (mean disk diameter)
// tiling the box between the walls, or for scenes without walls the bounding box of the
// disks (their extents x +- r, y +- r). What the renderer's `boxes` view draws.
BoxCount slidingBoxes(const Simulation& sim, double side_in_diameters = 4);

// tTest(slidingBoxes(sim, side_in_diameters)): the paper's t of M_s.
TTest slidingTTest(const Simulation& sim, double side_in_diameters = 4);

// Power of the applied wall forces on the packing, positive when the walls do work on it:
// -(f_applied_x v_right + f_applied_y v_top) (the applied forces push inward), the rate of
// state.work. 0 without walls.
double wallPower(const Simulation& sim);

// Disks whose kinetic energy (translation + rotation) exceeds the mean, as a fraction of
// the disks, and the share of the total kinetic energy they carry. {0, 0} when ekin = 0.
struct HotGrains {
    double fraction, share;
};
HotGrains hotGrains(const Simulation& sim);

} // namespace gs
