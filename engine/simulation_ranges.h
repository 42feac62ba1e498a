// Simulation::forEachRange, for the files that implement Simulation (simulation*.cpp): fn(t,
// begin, end) over the thread ranges of [0, n) on the worker pool. Not part of the engine's
// interface.
#pragma once

#include "parallel.h"
#include "simulation.h"

namespace gs {

template <class F>
void Simulation::forEachRange(std::int64_t n, F&& fn) {
    const int parts = threads_;
    pool_->run([&](int t) {
        std::int64_t b, e;
        splitRange(n, parts, t, b, e);
        fn(t, static_cast<Index>(b), static_cast<Index>(e));
    });
}

} // namespace gs
