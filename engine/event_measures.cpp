#include "event_measures.h"

#include "types.h"

#include <Eigen/Dense>

#include <algorithm>
#include <iterator>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace gs {

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

void requireSize(std::size_t got, std::size_t want, const char* what) {
    if (got != want)
        throw std::invalid_argument(std::string(what) + " has " + std::to_string(got) + " values, expected " +
                                    std::to_string(want));
}

// The pairs as sorted, distinct (min, max) ids.
std::vector<std::pair<std::int64_t, std::int64_t>> pairSet(std::span<const std::int64_t> ij, const char* what) {
    if (ij.size() % 2 != 0)
        throw std::invalid_argument(std::string(what) + ": a contact list holds pairs, not " +
                                    std::to_string(ij.size()) + " ids");
    std::vector<std::pair<std::int64_t, std::int64_t>> s;
    s.reserve(ij.size() / 2);
    for (std::size_t k = 0; k + 1 < ij.size(); k += 2)
        s.emplace_back(std::min(ij[k], ij[k + 1]), std::max(ij[k], ij[k + 1]));
    std::sort(s.begin(), s.end());
    s.erase(std::unique(s.begin(), s.end()), s.end());
    return s;
}

using PairSet = std::vector<std::pair<std::int64_t, std::int64_t>>;

PairSet minus(const PairSet& a, const PairSet& b) {
    PairSet d;
    std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(d));
    return d;
}

} // namespace

std::vector<double> diskMasses(std::span<const double> r, double density) {
    std::vector<double> m(r.size());
    for (std::size_t k = 0; k < r.size(); ++k) m[k] = density * kPi * r[k] * r[k];
    return m;
}

LinearField fitLinearField(std::span<const double> x, std::span<const double> v, std::span<const double> m) {
    const std::size_t n = m.size();
    requireSize(x.size(), 2 * n, "x");
    requireSize(v.size(), 2 * n, "v");
    LinearField f;
    double mass = 0;
    Eigen::Vector2d xm = Eigen::Vector2d::Zero(), vm = Eigen::Vector2d::Zero();
    for (std::size_t k = 0; k < n; ++k) {
        mass += m[k];
        xm += m[k] * Eigen::Vector2d(x[2 * k], x[2 * k + 1]);
        vm += m[k] * Eigen::Vector2d(v[2 * k], v[2 * k + 1]);
    }
    if (!(mass > 0)) return f;
    xm /= mass;
    vm /= mass;
    // Centred sums: C = sum m X X^T, D = sum m V X^T; A = D C^+.
    Eigen::Matrix2d c = Eigen::Matrix2d::Zero(), d = Eigen::Matrix2d::Zero();
    for (std::size_t k = 0; k < n; ++k) {
        const Eigen::Vector2d X = Eigen::Vector2d(x[2 * k], x[2 * k + 1]) - xm;
        const Eigen::Vector2d V = Eigen::Vector2d(v[2 * k], v[2 * k + 1]) - vm;
        c += m[k] * X * X.transpose();
        d += m[k] * V * X.transpose();
    }
    // C is symmetric: its eigen-decomposition is its SVD.
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(c);
    const Eigen::Vector2d lambda = eig.eigenvalues();
    const double largest = std::max(std::abs(lambda(0)), std::abs(lambda(1)));
    Eigen::Vector2d inv = Eigen::Vector2d::Zero();
    for (int k = 0; k < 2; ++k)
        if (largest > 0 && std::abs(lambda(k)) > 1e-12 * largest) inv(k) = 1 / lambda(k);
    const Eigen::Matrix2d c_plus = eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
    const Eigen::Matrix2d a = d * c_plus;
    const Eigen::Vector2d b = vm - a * xm;
    for (int i = 0; i < 2; ++i) {
        for (int j = 0; j < 2; ++j) f.a[i][j] = a(i, j);
        f.b[i] = b(i);
    }
    return f;
}

std::vector<double> nonAffineVelocities(std::span<const double> x, std::span<const double> v, const LinearField& f) {
    requireSize(v.size(), x.size(), "v");
    if (x.size() % 2 != 0) throw std::invalid_argument("x holds 2N values, not " + std::to_string(x.size()));
    std::vector<double> u(v.size());
    for (std::size_t k = 0; k + 1 < x.size(); k += 2) {
        u[k] = v[k] - f.vx(x[k], x[k + 1]);
        u[k + 1] = v[k + 1] - f.vy(x[k], x[k + 1]);
    }
    return u;
}

std::vector<double> diskKineticEnergies(std::span<const double> v, std::span<const double> r,
                                        std::span<const double> omega, double density, double spin_offset) {
    const std::size_t n = r.size();
    requireSize(v.size(), 2 * n, "v");
    if (!omega.empty()) requireSize(omega.size(), n, "omega");
    std::vector<double> e(n);
    for (std::size_t k = 0; k < n; ++k) {
        const double m = density * kPi * r[k] * r[k];
        e[k] = 0.5 * m * (v[2 * k] * v[2 * k] + v[2 * k + 1] * v[2 * k + 1]);
        if (!omega.empty()) {
            const double w = omega[k] - spin_offset;
            e[k] += 0.5 * (0.5 * m * r[k] * r[k]) * w * w;
        }
    }
    return e;
}

HotShare hotShare(std::span<const double> energy) {
    HotShare h;
    const std::size_t n = energy.size();
    if (n == 0) return h;
    double total = 0;
    for (double e : energy) total += e;
    if (!std::isfinite(total) || total < 0) return h;
    if (total == 0) {
        h.fraction = h.share = 0;
        return h;
    }
    const double mean = total / static_cast<double>(n);
    double hot_e = 0;
    for (double e : energy)
        if (e > mean) {
            ++h.hot;
            hot_e += e;
        }
    h.fraction = static_cast<double>(h.hot) / static_cast<double>(n);
    h.share = hot_e / total;
    return h;
}

Epicentre findEpicentre(std::span<const double> x, std::span<const double> energy, double window) {
    const std::size_t n = energy.size();
    requireSize(x.size(), 2 * n, "x");
    if (!(window > 0) || !std::isfinite(window))
        throw std::invalid_argument("the epicentre's window must be a positive length, not " + std::to_string(window));
    Epicentre out;
    double total = 0;
    for (double e : energy) total += e;
    if (n == 0 || !std::isfinite(total) || !(total > 0)) return out;
    const double mean = total / static_cast<double>(n);

    // The hot disks and their weights q = e - mean.
    std::vector<double> hx, hy, q;
    for (std::size_t k = 0; k < n; ++k)
        if (energy[k] > mean) {
            hx.push_back(x[2 * k]);
            hy.push_back(x[2 * k + 1]);
            q.push_back(energy[k] - mean);
        }
    const std::size_t h = q.size();
    out.hot = h;
    if (h == 0) return out;
    const double w2 = window * window;

    // 1. The windowed weight of each hot disk, on a grid of cells of side `window` (sorted
    // cell keys; each disk looks at its own cell and the eight around it).
    double x0 = hx[0], y0 = hy[0];
    for (std::size_t k = 0; k < h; ++k) x0 = std::min(x0, hx[k]), y0 = std::min(y0, hy[k]);
    using Key = std::pair<std::int64_t, std::int64_t>;
    auto cellOf = [&](std::size_t k) {
        return Key{static_cast<std::int64_t>(std::floor((hx[k] - x0) / window)),
                   static_cast<std::int64_t>(std::floor((hy[k] - y0) / window))};
    };
    std::vector<std::pair<Key, std::size_t>> cells(h);
    for (std::size_t k = 0; k < h; ++k) cells[k] = {cellOf(k), k};
    std::sort(cells.begin(), cells.end());
    std::size_t best = 0;
    double best_s = -1;
    for (std::size_t k = 0; k < h; ++k) {
        const Key c = cellOf(k);
        double s = 0;
        for (std::int64_t dx = -1; dx <= 1; ++dx)
            for (std::int64_t dy = -1; dy <= 1; ++dy) {
                const Key want{c.first + dx, c.second + dy};
                auto lo = std::lower_bound(cells.begin(), cells.end(), std::make_pair(want, std::size_t(0)));
                for (auto it = lo; it != cells.end() && it->first == want; ++it) {
                    const std::size_t j = it->second;
                    const double ex = hx[j] - hx[k], ey = hy[j] - hy[k];
                    if (ex * ex + ey * ey <= w2) s += q[j];
                }
            }
        if (s > best_s) best_s = s, best = k; // the first on ties
    }

    // 2. Mean shift from there.
    double cx = hx[best], cy = hy[best];
    for (int it = 0; it < 100; ++it) {
        double sw = 0, sx = 0, sy = 0;
        for (std::size_t j = 0; j < h; ++j) {
            const double ex = hx[j] - cx, ey = hy[j] - cy;
            if (ex * ex + ey * ey <= w2) sw += q[j], sx += q[j] * hx[j], sy += q[j] * hy[j];
        }
        // Never empty: some disk of the previous window lies within w of its weighted mean.
        const double nx = sx / sw, ny = sy / sw;
        const double moved = std::hypot(nx - cx, ny - cy);
        cx = nx, cy = ny;
        out.iterations = it + 1;
        if (moved <= 1e-12 * window) break;
    }
    out.x = cx;
    out.y = cy;

    // 3. The half-weight radius.
    std::vector<std::pair<double, double>> dq(h); // distance, weight
    double q_total = 0;
    for (std::size_t j = 0; j < h; ++j) {
        dq[j] = {std::hypot(hx[j] - cx, hy[j] - cy), q[j]};
        q_total += q[j];
    }
    std::sort(dq.begin(), dq.end());
    double acc = 0;
    for (std::size_t j = 0; j < h; ++j) {
        acc += dq[j].second;
        // Disks at the same distance count together (d included).
        if (acc >= 0.5 * q_total && (j + 1 == h || dq[j + 1].first > dq[j].first)) {
            out.radius = dq[j].first;
            break;
        }
    }
    if (std::isnan(out.radius)) out.radius = dq.back().first; // rounding of the sum
    return out;
}

ContactChanges contactChanges(std::span<const std::int64_t> before, std::span<const std::int64_t> after) {
    const PairSet b = pairSet(before, "before"), a = pairSet(after, "after");
    ContactChanges c;
    c.lost = static_cast<double>(minus(b, a).size());
    c.gained = static_cast<double>(minus(a, b).size());
    return c;
}

ContactChanges contactChanges(std::span<const std::int64_t> before, std::span<const std::int64_t> after,
                              std::span<const std::int64_t> later) {
    const PairSet b = pairSet(before, "before"), a = pairSet(after, "after"), l = pairSet(later, "later");
    const PairSet lost = minus(b, a), gained = minus(a, b);
    PairSet kept;
    std::set_intersection(gained.begin(), gained.end(), l.begin(), l.end(), std::back_inserter(kept));
    ContactChanges c;
    c.lost = static_cast<double>(lost.size());
    c.gained = static_cast<double>(gained.size());
    c.lost_permanently = static_cast<double>(minus(lost, l).size());
    c.gained_permanently = static_cast<double>(kept.size());
    return c;
}

std::vector<double> nonAffineEnergies(const DiskMotion& d) {
    const LinearField field = fitLinearField(d.x, d.v, diskMasses(d.r, d.density));
    return diskKineticEnergies(nonAffineVelocities(d.x, d.v, field), d.r, d.omega, d.density, field.spin());
}

double epicentreWindow(const DiskMotion& d, const EpicentreParams& params) {
    double rsum = 0;
    for (double r : d.r) rsum += r;
    return d.r.empty() ? 0 : params.window_diameters * 2 * rsum / static_cast<double>(d.r.size());
}

SnapshotMeasures measureEventSnapshot(const DiskMotion& d, const EpicentreParams& params) {
    const std::size_t n = d.r.size();
    requireSize(d.x.size(), 2 * n, "x");
    requireSize(d.v.size(), 2 * n, "v");
    if (!d.omega.empty()) requireSize(d.omega.size(), n, "omega");
    if (!(params.window_diameters > 0) || !std::isfinite(params.window_diameters))
        throw std::invalid_argument("window_diameters must be > 0, not " + std::to_string(params.window_diameters));
    SnapshotMeasures s;
    const std::vector<double> e = diskKineticEnergies(d.v, d.r, d.omega, d.density);
    s.raw = hotShare(e);
    s.field = fitLinearField(d.x, d.v, diskMasses(d.r, d.density));
    const std::vector<double> u = nonAffineVelocities(d.x, d.v, s.field);
    const std::vector<double> e_na = diskKineticEnergies(u, d.r, d.omega, d.density, s.field.spin());
    s.non_affine = hotShare(e_na);
    for (std::size_t k = 0; k < n; ++k) s.ekin += e[k], s.ekin_non_affine += e_na[k];
    double rsum = 0;
    for (double r : d.r) rsum += r;
    if (n > 0 && rsum > 0) s.epicentre = findEpicentre(d.x, e_na, params.window_diameters * 2 * rsum / n);
    return s;
}

} // namespace gs
