// The force passes of the step (kernel::forcePass), compiled here once for every variant the
// engine runs, so that this file alone can take flags of its own: GRAINSCOPE_GATHERS=off
// (CMakeLists.txt) builds it without AVX-512 gathers, which are slower than scalar loads on
// the AMD cores measured (docs/performance.md). The results are the same bit for bit: a
// gather and eight loads read the same values. On AVX-512 the double passes read the disks
// from their records instead (kernel_records.h, contactBlocks), and gathers matter only for float.
#include "kernels.h"

namespace gs::kernel {

#define GS_DEFINE_FORCE_PASS(T, F, P)                                                                                   \
    template void forcePass<T, F, P>(Particles&, PairList&, const PairScratch&, const ContactParams&, Real, Real,       \
                                     Real, const Geometry&, const Real*, Index, Index, const char*, PairForces&,        \
                                     PairStats&, ChunkFinish, const AccumulateInput&, std::vector<WallTouch>&,          \
                                     const std::vector<Index>&);
GS_FORCE_PASSES(GS_DEFINE_FORCE_PASS)
#undef GS_DEFINE_FORCE_PASS

} // namespace gs::kernel
