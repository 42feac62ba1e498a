#include "kernels.h"

namespace gs::kernel {

void buildRows(const PairList& c, Index n, PairScratch& s) {
    s.row.assign(static_cast<std::size_t>(n) + 1, 0);
    for (Index k = 0; k < c.size(); ++k) ++s.row[c.i[k] + 1];
    for (Index a = 0; a < n; ++a) s.row[a + 1] += s.row[a];
    s.version = c.version;
    s.size = c.size();
}

} // namespace gs::kernel
