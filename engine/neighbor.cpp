#include "neighbor.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace gs {

namespace {

std::uint64_t pairKey(Id a, Id b) {
    if (a > b) std::swap(a, b);
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
           static_cast<std::uint32_t>(b);
}

struct History {
    std::uint64_t key;
    Real spring;
    ContactStatus status;
    Real fn, ft;
};

struct Grid {
    Real x0 = 0, y0 = 0, h = 1;
    int nx = 1, ny = 1;
    int cellOf(Real x, Real y) const {
        int cx = static_cast<int>((x - x0) / h);
        int cy = static_cast<int>((y - y0) / h);
        cx = std::clamp(cx, 0, nx - 1);
        cy = std::clamp(cy, 0, ny - 1);
        return cy * nx + cx;
    }
};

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
    g.nx = static_cast<int>(std::min<double>((xmax - xmin) / range + 1, cap));
    g.ny = static_cast<int>(std::min<double>((ymax - ymin) / range + 1, cap));
    while (static_cast<double>(g.nx) * g.ny > cap) {
        g.h *= 2;
        g.nx = static_cast<int>((xmax - xmin) / g.h + 1);
        g.ny = static_cast<int>((ymax - ymin) / g.h + 1);
    }
    return g;
}

} // namespace

Real maxDisplacementSquared(const Particles& p, const PairList& pairs) {
    Real m = 0;
    const Index n = p.size();
    for (Index k = 0; k < n; ++k) {
        const Real dx = p.x[k] - pairs.x_ref[k], dy = p.y[k] - pairs.y_ref[k];
        m = std::max(m, dx * dx + dy * dy);
    }
    return m;
}

void rebuildPairs(Particles& p, PairList& pairs, Real skin, bool reorder) {
    const Index n = p.size();
    // 1. Keep the history of touching pairs, keyed by particle ids.
    std::vector<History> old;
    old.reserve(pairs.size());
    for (Index k = 0; k < pairs.size(); ++k) {
        if (pairs.status[k] == ContactStatus::Open) continue;
        old.push_back({pairKey(p.id[pairs.i[k]], p.id[pairs.j[k]]), pairs.spring[k], pairs.status[k],
                       pairs.fn[k], pairs.ft[k]});
    }
    std::sort(old.begin(), old.end(), [](const History& a, const History& b) { return a.key < b.key; });

    Real rmax = 0;
    for (Index k = 0; k < n; ++k) rmax = std::max(rmax, p.r[k]);
    const Real range = 2 * rmax + skin;
    Grid g = makeGrid(p, range);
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
    if (reorder) {
        p.permute(order);
        for (Index k = 0; k < n; ++k) order[k] = k;
        for (Index k = 0; k < n; ++k) cell[k] = g.cellOf(p.x[k], p.y[k]);
    }
    // slot -> position in cell order, to emit pairs (i < j by slot) sorted by i.
    pairs.clear();
    for (Index a = 0; a < n; ++a) {
        const int c = cell[a];
        const int cx = c % g.nx, cy = c / g.nx;
        for (int oy = -1; oy <= 1; ++oy) {
            const int yy = cy + oy;
            if (yy < 0 || yy >= g.ny) continue;
            for (int ox = -1; ox <= 1; ++ox) {
                const int xx = cx + ox;
                if (xx < 0 || xx >= g.nx) continue;
                const int cc = yy * g.nx + xx;
                for (Index s = start[cc]; s < start[cc + 1]; ++s) {
                    const Index b = order[s];
                    if (b <= a) continue;
                    const Real dx = p.x[a] - p.x[b], dy = p.y[a] - p.y[b];
                    const Real cut = p.r[a] + p.r[b] + skin;
                    if (dx * dx + dy * dy < cut * cut) {
                        pairs.i.push_back(a);
                        pairs.j.push_back(b);
                    }
                }
            }
        }
    }
    // Within one i the order of j follows the cell sweep; sort each (short) run of j for a
    // canonical list sorted by (i, j).
    for (std::size_t k = 0; k < pairs.i.size();) {
        std::size_t e = k + 1;
        while (e < pairs.i.size() && pairs.i[e] == pairs.i[k]) ++e;
        std::sort(pairs.j.begin() + static_cast<std::ptrdiff_t>(k), pairs.j.begin() + static_cast<std::ptrdiff_t>(e));
        k = e;
    }
    // 3. Re-attach the history.
    const Index m = pairs.size();
    pairs.spring.assign(m, 0);
    pairs.status.assign(m, ContactStatus::Open);
    pairs.fn.assign(m, 0);
    pairs.ft.assign(m, 0);
    for (Index k = 0; k < m; ++k) {
        const std::uint64_t key = pairKey(p.id[pairs.i[k]], p.id[pairs.j[k]]);
        auto it = std::lower_bound(old.begin(), old.end(), key,
                                   [](const History& h, std::uint64_t v) { return h.key < v; });
        if (it != old.end() && it->key == key) {
            pairs.spring[k] = it->spring;
            pairs.status[k] = it->status;
            pairs.fn[k] = it->fn;
            pairs.ft[k] = it->ft;
        }
    }
    pairs.x_ref = p.x;
    pairs.y_ref = p.y;
    ++pairs.rebuilds;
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
