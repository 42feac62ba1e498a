// The data the force kernels share (engine/kernels.h): the chunks and lanes of the per-disk
// sums, what the kernels derive from the list (PairScratch), what the pair pass leaves for the
// per-disk pass (PairForces) and what it counts (PairStats), and the periodic box's geometry.
// Internal to the engine.
#pragma once

#include "state.h"

#include <bit>
#include <cstdint>
#include <vector>

// A loop whose iterations write only their own elements, whatever the pointers (the
// compiler cannot prove it through the gathers and the arrays of a vector): vectorise it
// without the runtime checks of overlap.
#if defined(__clang__)
#define GS_IVDEP _Pragma("clang loop vectorize(assume_safety)")
#elif defined(__GNUC__)
#define GS_IVDEP _Pragma("GCC ivdep")
#else
#define GS_IVDEP
#endif

namespace gs::kernel {

// The blocks in which State::reset_energy is summed (whole disks, at most kBlock pairs):
// the order of its sums since the kernels were first vectorised.
constexpr Index kBlock = 128;

// The disks whose sums the per-disk pass takes together (and a thread's share of that pass
// is a run of whole chunks).
constexpr Index kSumChunk = 64;

// Disks of a chunk with as many pairs are summed kLanes at a time, each in a lane of its own
// (its own order of terms), their shares interleaved in PairScratch::entry.
constexpr Index kLanes = 8;

// Derived from the pair list (not state). row[a] .. row[a + 1] are the pairs whose i is a.
// For the per-disk sums: within each chunk of kSumChunk disks, the disks ordered by their
// number of pairs (order, count; so that the loop over a disk's pairs runs the same number
// of times for long stretches and its exit is predicted), and each disk's shares in entry,
// first those where it is j, then those where it is i, each in list order: pair k's share
// for its i is PairForces entry k, for its j entry size + k. Within each run of disks with
// as many pairs (cnt), whole groups of kLanes disks come first, their shares interleaved
// (term u of the group's disk l at u kLanes + l: lanes[pos] = 1 at the group's first
// position), so that the group is summed as kLanes independent sums; the rest of the run
// disk after disk.
struct PairScratch {
    std::vector<Index> row;
    std::vector<Real> inv_mass;        // 1 / mass of each slot (the slots move with the list)
    std::vector<Index> order, count;   // by chunk, then by number of pairs
    std::vector<std::uint8_t> lanes;   // 1 where order[pos] begins a group of kLanes (below)
    std::vector<std::uint32_t> entry;  // the shares of order[0], order[1], ... (PairForces entries)
    std::vector<Index> chunk_entry;    // where each chunk's shares begin in entry
    std::uint64_t version = ~0ull;     // pairs.version of the list described
    Index size = -1;                   // its size
};

// What the pair pass leaves for the per-disk pass, parallel to the list (derived, not state).
struct PairForces {
    // The shares of pair k: its i's at k, its j's at size + k (the force's opposite, so that a
    // disk's sum only adds; x + (-f) is x - f exactly).
    std::vector<Real> fx, fy;
    std::vector<Real> t;            // lever arm times ft (Friction kernels), to be subtracted
    std::vector<Real> reset;        // PairForce::reset_energy (Friction kernels)
    std::vector<std::int32_t> code; // the status after this step
    Index size = 0;                 // of the list
    void resize(Index m) {
        const auto s = static_cast<std::size_t>(m);
        size = m;
        fx.resize(2 * s);
        fy.resize(2 * s);
        t.resize(2 * s);
        reset.resize(s);
        code.resize(s);
    }
};

// What one range of the pair pass found (one per thread: a cache line of its own).
struct alignas(64) PairStats {
    std::int64_t count[kTransitionCount] = {};
    std::int64_t over = 0;    // pairs overlapping beyond checks.max_overlap
    std::int64_t sliding = 0; // pairs sliding after this step (forcePass)
    Real reset_energy = 0;    // sum of the pairs' PairForce::reset_energy (resetEnergy's order)
};

struct Geometry {
    Real lx = 0, ly = 0; // periodic box (Periodic kernels)
    Real inv_lx = 0, inv_ly = 0;
};

// One disk's share of a step's largest speed and displacement since the rebuild (predict,
// predictGear, the per-disk pass's next drift): maxima as integers, since the bits of a
// double >= 0 order as the number does (and NaN above infinity), and integer maxima vectorise.
inline void trackLargestMove(Real vx, Real vy, Real ex, Real ey, std::int64_t& m2, std::int64_t& ref2) {
    const Real v2 = vx * vx + vy * vy;
    const Real e2 = ex * ex + ey * ey;
    const std::int64_t bv = std::bit_cast<std::int64_t>(v2), be = std::bit_cast<std::int64_t>(e2);
    m2 = bv > m2 ? bv : m2;
    ref2 = be > ref2 ? be : ref2;
}

} // namespace gs::kernel
