#include "kernels.h"

#include <algorithm>

namespace gs::kernel {

void buildRows(const PairList& c, const Particles& p, PairScratch& s) {
    const Index n = p.size();
    const auto size = static_cast<std::size_t>(n) + 1;
    const Index m = c.size();
    s.row.assign(size, 0);
    std::vector<Index> col(size, 0); // col[a] .. col[a + 1]: a's pairs as j, in by_j
    for (Index k = 0; k < m; ++k) {
        ++s.row[c.i[k] + 1];
        ++col[c.j[k] + 1];
    }
    for (Index a = 0; a < n; ++a) {
        s.row[a + 1] += s.row[a];
        col[a + 1] += col[a];
    }
    std::vector<Index> by_j(static_cast<std::size_t>(m)), next(col.begin(), col.end() - 1);
    for (Index k = 0; k < m; ++k) by_j[next[c.j[k]]++] = k; // stable: list order
    // Within each chunk, the disks by their number of pairs (stable: slot order), and their
    // shares in that order.
    s.order.resize(static_cast<std::size_t>(n));
    s.count.resize(static_cast<std::size_t>(n));
    s.lanes.resize(static_cast<std::size_t>(n));
    s.entry.resize(2 * static_cast<std::size_t>(m));
    const Index chunks = (n + kSumChunk - 1) / kSumChunk;
    s.chunk_entry.assign(static_cast<std::size_t>(chunks) + 1, 0);
    Index t = 0;
    std::vector<Index> sorted, slots;
    for (Index ch = 0; ch < chunks; ++ch) {
        const Index b = ch * kSumChunk, e = std::min<Index>(b + kSumChunk, n);
        auto pairs = [&](Index a) { return (s.row[a + 1] - s.row[a]) + (col[a + 1] - col[a]); };
        // A counting sort by the number of pairs: stable, as std::stable_sort, in O(disks).
        Index most = 0;
        for (Index a = b; a < e; ++a) most = std::max(most, pairs(a));
        slots.assign(static_cast<std::size_t>(most) + 2, 0);
        for (Index a = b; a < e; ++a) ++slots[static_cast<std::size_t>(pairs(a)) + 1];
        for (std::size_t c = 1; c < slots.size(); ++c) slots[c] += slots[c - 1];
        sorted.resize(static_cast<std::size_t>(e - b));
        for (Index a = b; a < e; ++a) sorted[static_cast<std::size_t>(slots[static_cast<std::size_t>(pairs(a))]++)] = a;
        s.chunk_entry[static_cast<std::size_t>(ch)] = t;
        // Share u of disk a (its u-th term, in the order of its sum).
        auto share = [&](Index a, Index u) {
            const Index as_j = col[a + 1] - col[a];
            return static_cast<std::uint32_t>(u < as_j ? m + by_j[col[a] + u] : s.row[a] + (u - as_j));
        };
        for (Index pos = b; pos < e;) {
            const Index cnt = pairs(sorted[static_cast<std::size_t>(pos - b)]);
            Index run = pos + 1; // the disks from pos on with as many pairs
            while (run < e && pairs(sorted[static_cast<std::size_t>(run - b)]) == cnt) ++run;
            // Whole groups of kLanes: their shares interleaved (term u of the group's disks
            // side by side), summed in lanes; the rest of the run disk after disk.
            for (; run - pos >= kLanes; pos += kLanes) {
                const auto q = static_cast<std::size_t>(pos);
                for (Index l = 0; l < kLanes; ++l) {
                    s.order[q + l] = sorted[static_cast<std::size_t>(pos + l - b)];
                    s.count[q + l] = cnt;
                    s.lanes[q + l] = l == 0;
                }
                for (Index u = 0; u < cnt; ++u)
                    for (Index l = 0; l < kLanes; ++l) s.entry[static_cast<std::size_t>(t++)] = share(s.order[q + l], u);
            }
            for (; pos < run; ++pos) {
                const auto q = static_cast<std::size_t>(pos);
                const Index d = sorted[static_cast<std::size_t>(pos - b)];
                s.order[q] = d;
                s.count[q] = cnt;
                s.lanes[q] = 0;
                for (Index u = 0; u < cnt; ++u) s.entry[static_cast<std::size_t>(t++)] = share(d, u);
            }
        }
    }
    s.chunk_entry[static_cast<std::size_t>(chunks)] = t;
    s.inv_mass.resize(static_cast<std::size_t>(n));
    for (Index a = 0; a < n; ++a) s.inv_mass[static_cast<std::size_t>(a)] = 1 / p.mass[a];
    s.version = c.version;
    s.size = m;
}

} // namespace gs::kernel
