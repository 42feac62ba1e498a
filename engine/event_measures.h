// Measures of one precursor event on plain arrays (paper Sec. 4; docs/analyses.md, "The
// precursor catalogue"): where it happened, how localised its kinetic energy is, and which
// contacts it changed. Pure functions: no state, no files, no pixels; the catalogue
// (app/runfile/event_catalogue.h) feeds them a run file's snapshots.
//
// Arrays: disk k is row k. Positions x and velocities v are interleaved (x0, y0, x1, y1, ...:
// 2N values), radii r and spins omega N values (omega may be empty: no rotation counted).
// Masses are density pi r^2 and moments of inertia m r^2 / 2 (engine/setup.cpp's setMass).
// Contact lists are interleaved pairs of disk ids (i0, j0, i1, j1, ...), the snapshots'
// contact_ij: the touching disk-disk pairs.
//
// Why non-affine. During the loading the walls deform the box and the disks follow them: the
// affine motion of the deforming box is itself about the whole kinetic energy of the packing.
// At the N = 16384 run's first real precursor (f/f0 = 1.676) E_kin rises only from 1.6e-10 to
// 2.6e-10 and 33-39 % of the disks are "above the mean" at its peak: the hottest disks of the
// raw energy are those nearest the moving walls (a uniform strain rate gives a speed growing
// linearly towards them), and a centroid of raw kinetic energy points at the walls, not at the
// event. The event's own energy is what is left once the affine motion is taken out: each
// disk's velocity less a linear field v = A x + b fitted to all the disks' velocities (mass
// weighted least squares), and its spin less the field's rotation rate (A_yx - A_xy)/2. The
// fit needs no knowledge of the walls (it is the box's motion as the disks themselves show
// it) and removes a rigid translation, a rigid rotation and any uniform strain rate exactly.
// The raw measures stay available beside it (the paper's, and the series' ke_hot_*).
//
//   fitLinearField    A, b minimising sum_k m_k |v_k - A x_k - b|^2: with the mass-weighted
//                     means xm, vm and the centred X_k = x_k - xm, V_k = v_k - vm,
//                     A = (sum m V X^T) (sum m X X^T)^+ and b = vm - A xm (^+: the
//                     pseudo-inverse, singular values below 1e-12 of the largest taken as
//                     0, so collinear disks give the least-norm A; one disk: A = 0, b = v).
//   hotShare          the paper's localisation measure of a list of energies e_k (N > 0):
//                     the mean e_mean = sum e / N, the hot disks e_k > e_mean, fraction =
//                     (hot disks) / N, share = (sum of their e) / (sum e). {0, 0} when the
//                     sum is 0 (as the series' ke_hot_fraction); NaN for N = 0 or a
//                     non-finite or negative sum.
//   findEpicentre     on energies e_k at positions x_k, with a window radius w (a length):
//                     the weights are the excess energies of the hot disks,
//                     q_k = e_k - e_mean for e_k > e_mean (0 for the others), which take out
//                     the uniform background that every disk carries;
//                     1. start: the hot disk with the largest windowed weight
//                        S_k = sum of q_j over the hot j with |x_j - x_k| <= w (the centre of
//                        the densest excess energy; the first such disk on ties);
//                     2. refine: c <- sum q_j x_j / sum q_j over the hot j with |x_j - c| <= w
//                        (mean shift with a flat kernel), until c moves by at most 1e-12 w or
//                        after 100 steps; the epicentre is the last c;
//                     3. radius: the smallest distance d from the epicentre such that the hot
//                        disks within d (d included) carry at least half of sum q over all
//                        the hot disks (the weighted median of their distances; a uniform
//                        disk of radius R gives R / sqrt 2).
//                     A single hot outlier far away (a rattler) cannot win step 1 against a
//                     region of many hot disks, and a second, weaker region does not pull the
//                     result towards it (the window excludes it), which a plain centroid
//                     would. Distances are Euclidean (no periodic images). NaN (hot = 0)
//                     when no disk is above the mean.
//   contactChanges    before B, after A and optionally later L (each a set of pairs: every
//                     pair taken as (min, max) and counted once): lost = |B \ A|, gained =
//                     |A \ B|, lost_permanently = |(B \ A) \ L| (lost and not back later),
//                     gained_permanently = |(A \ B) n L| (gained and still there later); NaN
//                     permanent counts without L.
//   measureEventSnapshot   the above on one snapshot: the paper's measure on the raw and on
//                     the non-affine kinetic energy (translation + rotation), and the
//                     epicentre on the non-affine one with w = window_diameters * the mean
//                     diameter 2 mean(r).
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace gs {

// v(x) = A x + b, with A = a[i][j] = d v_i / d x_j.
struct LinearField {
    double a[2][2] = {{0, 0}, {0, 0}};
    double b[2] = {0, 0};
    double spin() const { return 0.5 * (a[1][0] - a[0][1]); } // its rotation rate
    double vx(double x, double y) const { return a[0][0] * x + a[0][1] * y + b[0]; }
    double vy(double x, double y) const { return a[1][0] * x + a[1][1] * y + b[1]; }
};

// density pi r_k^2 for each radius.
std::vector<double> diskMasses(std::span<const double> r, double density = 1);

// The mass-weighted least-squares linear field of the velocities v (2N) at x (2N) with the
// masses m (N, >= 0). No disk or no mass: the zero field. Throws std::invalid_argument for
// arrays of other lengths.
LinearField fitLinearField(std::span<const double> x, std::span<const double> v, std::span<const double> m);

// Each velocity less the field at its disk's centre (2N values).
std::vector<double> nonAffineVelocities(std::span<const double> x, std::span<const double> v, const LinearField& f);

// (m |v|^2 + I omega^2) / 2 of each disk: v 2N, r N, omega N or empty (no rotation);
// spin_offset is subtracted from every omega (the field's spin, for the non-affine energy).
std::vector<double> diskKineticEnergies(std::span<const double> v, std::span<const double> r,
                                        std::span<const double> omega, double density = 1,
                                        double spin_offset = 0);

// The paper's localisation measure (above).
struct HotShare {
    double fraction = std::numeric_limits<double>::quiet_NaN(); // hot disks / N
    double share = std::numeric_limits<double>::quiet_NaN();    // their share of the energy
    std::size_t hot = 0;                                        // the hot disks
};
HotShare hotShare(std::span<const double> energy);

struct Epicentre {
    double x = std::numeric_limits<double>::quiet_NaN(), y = std::numeric_limits<double>::quiet_NaN();
    double radius = std::numeric_limits<double>::quiet_NaN(); // the half-weight radius
    std::size_t hot = 0;  // the hot disks the weights came from
    int iterations = 0;   // refining steps taken
};
// Throws std::invalid_argument for energy not of x.size() / 2 values or a window that is not
// a positive finite length.
Epicentre findEpicentre(std::span<const double> x, std::span<const double> energy, double window);

struct ContactChanges {
    double lost = 0, gained = 0;
    double lost_permanently = std::numeric_limits<double>::quiet_NaN();
    double gained_permanently = std::numeric_limits<double>::quiet_NaN();
};
// Pairs interleaved (2M ids); throws std::invalid_argument for an odd length.
ContactChanges contactChanges(std::span<const std::int64_t> before, std::span<const std::int64_t> after);
ContactChanges contactChanges(std::span<const std::int64_t> before, std::span<const std::int64_t> after,
                              std::span<const std::int64_t> later);

// One snapshot's disks.
struct DiskMotion {
    std::span<const double> x, v, r; // 2N, 2N, N
    std::span<const double> omega;   // N, or empty: no rotation
    double density = 1;
};
struct EpicentreParams {
    double window_diameters = 5; // the window radius w in mean disk diameters (> 0)
};
struct SnapshotMeasures {
    HotShare raw;           // on each disk's kinetic energy
    HotShare non_affine;    // on the kinetic energy less the fitted field's
    Epicentre epicentre;    // on the non-affine energy
    LinearField field;      // the fitted field
    double ekin = 0, ekin_non_affine = 0; // the sums
};
// Throws std::invalid_argument for arrays of inconsistent lengths or a bad window.
SnapshotMeasures measureEventSnapshot(const DiskMotion& disks, const EpicentreParams& params = {});
// Each disk's non-affine kinetic energy (the linear field fitted to this state taken out).
std::vector<double> nonAffineEnergies(const DiskMotion& disks);
// The epicentre's window for these disks: params.window_diameters mean diameters.
double epicentreWindow(const DiskMotion& disks, const EpicentreParams& params);

} // namespace gs
