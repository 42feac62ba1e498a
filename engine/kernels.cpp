#include "kernels.h"

namespace gs::kernel {

void buildIncidence(const PairList& c, Index n, PairScratch& s) {
    const Index m = c.size();
    s.first.assign(static_cast<std::size_t>(n) + 1, 0);
    for (Index k = 0; k < m; ++k) {
        ++s.first[c.i[k] + 1];
        ++s.first[c.j[k] + 1];
    }
    for (Index a = 0; a < n; ++a) s.first[a + 1] += s.first[a];
    s.inc.resize(2 * static_cast<std::size_t>(m));
    std::vector<Index> fill(s.first.begin(), s.first.end() - 1);
    for (Index k = 0; k < m; ++k) { // increasing k: each disk's entries in list order
        s.inc[fill[c.i[k]]++] = 2 * k;
        s.inc[fill[c.j[k]]++] = 2 * k + 1;
    }
    s.fx.resize(m);
    s.fy.resize(m);
    s.code.resize(m);
    s.tq.assign(2 * static_cast<std::size_t>(m), 0);
    s.version = c.version;
    s.size = m;
}

} // namespace gs::kernel
