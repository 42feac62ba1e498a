#include "neighbor.h"

#include "parallel.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace gs {

namespace {

struct Grid {
    Real x0 = 0, y0 = 0, h = 1;
    int nx = 1, ny = 1;
    int cellOf(Real x, Real y) const { return index((y - y0) / h, ny) * nx + index((x - x0) / h, nx); }
    // floor(u) clamped to 0 .. n - 1, clamped before the conversion: a disk far off (or not
    // finite) after a step that the checks are about to reject must not overflow an int.
    static int index(Real u, int n) { return u >= 1 ? (u < n ? static_cast<int>(u) : n - 1) : 0; }
};

// Cells of size h along an extent, 1 .. cap, computed in floating point so that no
// extent, however large or not finite, overflows the conversion.
int cellCount(Real extent, Real h, double cap) {
    const double c = extent / h + 1;
    return c >= 1 ? static_cast<int>(std::min(c, cap)) : 1; // NaN: 1
}

Grid makeGrid(const Particles& p, Real range) {
    Grid g;
    const Index n = p.size();
    if (n == 0) return g;
    Real xmin = p.x[0], xmax = p.x[0], ymin = p.y[0], ymax = p.y[0];
    for (Index k = 1; k < n; ++k) {
        xmin = std::min(xmin, p.x[k]);
        xmax = std::max(xmax, p.x[k]);
        ymin = std::min(ymin, p.y[k]);
        ymax = std::max(ymax, p.y[k]);
    }
    g.h = range;
    g.x0 = xmin;
    g.y0 = ymin;
    // Cap the grid so that scattered disks cannot ask for an absurd number of cells.
    const double cap = 4.0 * n + 16.0;
    g.nx = cellCount(xmax - xmin, range, cap);
    g.ny = cellCount(ymax - ymin, range, cap);
    const double most = std::numeric_limits<int>::max(); // uncapped, as before, but no overflow
    while (static_cast<double>(g.nx) * g.ny > cap) {     // ends: once h is infinite, one cell
        g.h *= 2;
        g.nx = cellCount(xmax - xmin, g.h, most);
        g.ny = cellCount(ymax - ymin, g.h, most);
    }
    return g;
}

} // namespace

void rebuildPairs(Particles& p, PairList& pairs, Real skin, bool reorder, const Box* box, WorkerPool* pool) {
    const Index n = p.size();
    const bool periodic = box && box->periodic;
    if (periodic) // wrap into [lo, lo + l)
        for (Index k = 0; k < n; ++k) {
            p.x[k] -= box->lx * std::floor((p.x[k] - box->x_lo) / box->lx);
            p.y[k] -= box->ly * std::floor((p.y[k] - box->y_lo) / box->ly);
        }
    // 1. Set the old list aside. It is sorted by (i, j), so the pairs of old slot i form
    //    row i: rows[i] .. rows[i + 1].
    PairList old;
    old.i.swap(pairs.i);
    old.j.swap(pairs.j);
    old.spring.swap(pairs.spring);
    old.status.swap(pairs.status);
    old.fn.swap(pairs.fn);
    old.ft.swap(pairs.ft);
    std::vector<Index> rows(static_cast<std::size_t>(n) + 1, 0);
    for (Index k = 0; k < old.size(); ++k) {
        assert(k == 0 || old.i[k - 1] <= old.i[k]);
        ++rows[old.i[k] + 1];
    }
    for (Index k = 0; k < n; ++k) rows[k + 1] += rows[k];

    Real rmax = 0;
    for (Index k = 0; k < n; ++k) rmax = std::max(rmax, p.r[k]);
    const Real range = 2 * rmax + skin;
    Grid g;
    if (periodic) {
        g.x0 = box->x_lo;
        g.y0 = box->y_lo;
        g.nx = static_cast<int>(box->lx / range);
        g.ny = static_cast<int>(box->ly / range);
        if (g.nx < 3 || g.ny < 3)
            throw std::invalid_argument("periodic box " + std::to_string(box->lx) + " x " + std::to_string(box->ly) +
                                        " is smaller than three neighbour cells of 2 r_max + skin = " +
                                        std::to_string(range) + " along a side");
        g.h = std::max(box->lx / g.nx, box->ly / g.ny); // cellOf uses one size: the larger, cells stay >= range
        g.nx = std::max(1, static_cast<int>(box->lx / g.h));
        g.ny = std::max(1, static_cast<int>(box->ly / g.h));
    } else {
        g = makeGrid(p, range);
    }
    const Real lx = periodic ? box->lx : 0, ly = periodic ? box->ly : 0;
    const int ncell = g.nx * g.ny;

    // 2. Counting sort of the disks by cell.
    std::vector<int> cell(n);
    std::vector<Index> start(ncell + 1, 0);
    for (Index k = 0; k < n; ++k) {
        cell[k] = g.cellOf(p.x[k], p.y[k]);
        ++start[cell[k] + 1];
    }
    for (int c = 0; c < ncell; ++c) start[c + 1] += start[c];
    std::vector<Index> order(n);
    {
        std::vector<Index> fill(start.begin(), start.end() - 1);
        for (Index k = 0; k < n; ++k) order[fill[cell[k]]++] = k;
    }
    std::vector<Index> old_slot(n); // new slot -> old slot
    if (reorder) {
        p.permute(order);
        old_slot = order;
        for (Index k = 0; k < n; ++k) order[k] = k;
        for (Index k = 0; k < n; ++k) cell[k] = g.cellOf(p.x[k], p.y[k]);
    } else {
        for (Index k = 0; k < n; ++k) old_slot[k] = k;
    }
    // 3. The pairs (i < j by slot) of the disks of each thread's range of slots, each disk's
    //    partners sorted by slot: the ranges' lists joined in range order are the list
    //    sorted by (i, j), the same for every thread count.
    pairs.clear();
    const int parts = pool ? pool->threads() : 1;
    std::vector<std::vector<Index>> part_i(static_cast<std::size_t>(parts - 1)), part_j(part_i.size());
    auto search = [&](int t) {
        std::vector<Index>& out_i = t == 0 ? pairs.i : part_i[static_cast<std::size_t>(t - 1)];
        std::vector<Index>& out_j = t == 0 ? pairs.j : part_j[static_cast<std::size_t>(t - 1)];
        std::int64_t a0, a1;
        splitRange(n, parts, t, a0, a1);
        for (Index a = static_cast<Index>(a0); a < static_cast<Index>(a1); ++a) {
            const std::size_t first = out_j.size();
            const int c = cell[a];
            const int cx = c % g.nx, cy = c / g.nx;
            for (int oy = -1; oy <= 1; ++oy) {
                int yy = cy + oy;
                if (periodic) yy = (yy + g.ny) % g.ny;
                else if (yy < 0 || yy >= g.ny) continue;
                for (int ox = -1; ox <= 1; ++ox) {
                    int xx = cx + ox;
                    if (periodic) xx = (xx + g.nx) % g.nx;
                    else if (xx < 0 || xx >= g.nx) continue;
                    const int cc = yy * g.nx + xx;
                    for (Index s = start[cc]; s < start[cc + 1]; ++s) {
                        const Index b = order[s];
                        if (b <= a) continue;
                        Real dx = p.x[a] - p.x[b], dy = p.y[a] - p.y[b];
                        if (periodic) {
                            dx -= lx * std::nearbyint(dx / lx);
                            dy -= ly * std::nearbyint(dy / ly);
                        }
                        const Real cut = p.r[a] + p.r[b] + skin;
                        if (dx * dx + dy * dy < cut * cut) {
                            out_i.push_back(a);
                            out_j.push_back(b);
                        }
                    }
                }
            }
            // The partners in the order of the cell sweep: sorted, for the canonical list.
            std::sort(out_j.begin() + static_cast<std::ptrdiff_t>(first), out_j.end());
        }
    };
    if (parts == 1) search(0);
    else pool->run([&search](int t) { search(t); });
    for (std::size_t t = 0; t < part_i.size(); ++t) {
        pairs.i.insert(pairs.i.end(), part_i[t].begin(), part_i[t].end());
        pairs.j.insert(pairs.j.end(), part_j[t].begin(), part_j[t].end());
    }
    // 4. Re-attach the history (each pair its own: any split of the list gives the same).
    const Index m = pairs.size();
    pairs.spring.assign(m, 0);
    pairs.status.assign(m, ContactStatus::Open);
    pairs.fn.assign(m, 0);
    pairs.ft.assign(m, 0);
    auto attach = [&](int t) {
        std::int64_t k0, k1;
        splitRange(m, parts, t, k0, k1);
        for (Index k = static_cast<Index>(k0); k < static_cast<Index>(k1); ++k) {
            Index lo = old_slot[pairs.i[k]], hi = old_slot[pairs.j[k]];
            if (lo > hi) std::swap(lo, hi); // the spring is symmetric under i <-> j
            for (Index s = rows[lo]; s < rows[lo + 1]; ++s) {
                if (old.j[s] != hi) continue;
                if (old.status[s] != ContactStatus::Open) {
                    pairs.spring[k] = old.spring[s];
                    pairs.status[k] = old.status[s];
                    pairs.fn[k] = old.fn[s];
                    pairs.ft[k] = old.ft[s];
                }
                break;
            }
        }
    };
    if (parts == 1) attach(0);
    else pool->run([&attach](int t) { attach(t); });
    pairs.x_ref = p.x;
    pairs.y_ref = p.y;
    ++pairs.rebuilds;
    ++pairs.version;
}

void permuteParticles(Particles& p, PairList& pairs, const std::vector<Index>& perm) {
    const Index n = p.size();
    std::vector<Index> where(n); // old slot -> new slot
    for (Index k = 0; k < n; ++k) where[perm[k]] = k;
    p.permute(perm);
    std::vector<Real> xr(n), yr(n);
    for (Index k = 0; k < n; ++k) {
        xr[k] = pairs.x_ref[perm[k]];
        yr[k] = pairs.y_ref[perm[k]];
    }
    pairs.x_ref.swap(xr);
    pairs.y_ref.swap(yr);
    for (Index k = 0; k < pairs.size(); ++k) {
        Index a = where[pairs.i[k]], b = where[pairs.j[k]];
        if (a > b) std::swap(a, b); // the spring is symmetric under i <-> j
        pairs.i[k] = a;
        pairs.j[k] = b;
    }
    // Restore the list's order by (i, j), which rebuildPairs relies on.
    std::vector<Index> idx(pairs.size());
    std::iota(idx.begin(), idx.end(), 0);
    std::sort(idx.begin(), idx.end(), [&](Index u, Index v) {
        return pairs.i[u] != pairs.i[v] ? pairs.i[u] < pairs.i[v] : pairs.j[u] < pairs.j[v];
    });
    auto reorderBy = [&idx](auto& a) {
        auto out = a;
        for (std::size_t k = 0; k < idx.size(); ++k) out[k] = a[idx[k]];
        a.swap(out);
    };
    reorderBy(pairs.i);
    reorderBy(pairs.j);
    reorderBy(pairs.spring);
    reorderBy(pairs.status);
    reorderBy(pairs.fn);
    reorderBy(pairs.ft);
    ++pairs.version;
}

std::vector<std::pair<Id, Id>> bruteForcePairs(const Particles& p, Real skin) {
    std::vector<std::pair<Id, Id>> out;
    for (Index a = 0; a < p.size(); ++a)
        for (Index b = a + 1; b < p.size(); ++b) {
            const Real dx = p.x[a] - p.x[b], dy = p.y[a] - p.y[b];
            const Real cut = p.r[a] + p.r[b] + skin;
            if (dx * dx + dy * dy < cut * cut)
                out.emplace_back(std::min(p.id[a], p.id[b]), std::max(p.id[a], p.id[b]));
        }
    std::sort(out.begin(), out.end());
    return out;
}

std::vector<std::pair<Id, Id>> listedPairs(const Particles& p, const PairList& pairs) {
    std::vector<std::pair<Id, Id>> out;
    for (Index k = 0; k < pairs.size(); ++k) {
        const Id a = p.id[pairs.i[k]], b = p.id[pairs.j[k]];
        out.emplace_back(std::min(a, b), std::max(a, b));
    }
    std::sort(out.begin(), out.end());
    return out;
}

} // namespace gs
