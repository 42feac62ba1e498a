// Simulation::forEachRange, for the files that implement Simulation (simulation*.cpp): fn(t,
// begin, end) over the thread ranges of [0, n) on the worker pool. Not part of the engine's
// interface.
#pragma once

#include "parallel.h"
#include "simulation.h"

#include <bit>
#include <chrono>
#include <cstdint>

namespace gs {

using Clock = std::chrono::steady_clock;

inline double secondsSince(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Sums over all disks (momentum, FIRE's power) are taken in fixed chunks of 8192 added in
// order: the same for every thread count, and a plain serial sum when n <= 8192.
constexpr std::int64_t kReduceChunk = 8192;

template <class F>
void Simulation::forEachRange(std::int64_t n, F&& fn) {
    const int parts = threads_;
    pool_->run([&](int t) {
        std::int64_t b, e;
        splitRange(n, parts, t, b, e);
        fn(t, static_cast<Index>(b), static_cast<Index>(e));
    });
}

// One disk's share of the step's largest speed and displacement since the rebuild (predict,
// predictGear): maxima as integers, since the bits of a double >= 0 order as the number does
// (and NaN above infinity), and integer maxima vectorise.
inline void trackLargestMove(Real vx, Real vy, Real ex, Real ey, std::int64_t& m2, std::int64_t& ref2) {
    const Real v2 = vx * vx + vy * vy;
    const Real e2 = ex * ex + ey * ey;
    const std::int64_t bv = std::bit_cast<std::int64_t>(v2), be = std::bit_cast<std::int64_t>(e2);
    m2 = bv > m2 ? bv : m2;
    ref2 = be > ref2 ? be : ref2;
}

} // namespace gs
