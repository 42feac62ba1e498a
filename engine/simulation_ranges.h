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

// One disk's share of the step's largest speed and displacement since the rebuild
// (kernel_types.h; the per-disk pass of velocity Verlet uses it too).
using kernel::trackLargestMove;

} // namespace gs
