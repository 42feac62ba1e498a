// Worker threads for the step: a fixed set of threads that run one function each per
// call and then wait for the next call. The engine splits its loops into contiguous
// ranges of equal size, one per thread; every result that combines several ranges is
// combined in range order, so a given thread count reproduces itself bit for bit. Work
// whose every result is its own (the force pass's chunks below 65536 disks) goes as items
// (ItemQueue): each thread its own range first, then what the others have left.
//
// std::thread rather than OpenMP: the pool spins briefly and then sleeps on an atomic
// (C++20 wait/notify), needs no runtime library, and ThreadSanitizer understands it.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <thread>
#include <vector>

namespace gs {

// Threads for integrator.threads = n: n itself when > 0, else OMP_NUM_THREADS when set
// (a positive integer), else std::thread::hardware_concurrency() (at least 1).
int resolveThreads(int n);

// Below this many disks per thread a step is too short for the hand-over between threads
// to pay (measured: bench/results/*-threads.txt).
constexpr int kDisksPerThread = 2048;

// The default of integrator.threads = 0: resolveThreads(0) less `reserved` cores (the
// renderer's while filming), at most one thread per kDisksPerThread disks, at least 1.
int defaultThreads(std::int64_t disks, int reserved = 0);

// How many loads a waiting thread of a WorkerPool spins before it sleeps: kMax while its
// waits end in the spin, halved (down to kMin) each time one does not (parallel.cpp).
struct SpinBudget {
    static constexpr int kMax = 1 << 18, kMin = 1 << 10;
    int spins = kMax;
    void endedInSpin() { spins = spins < kMax / 2 ? 2 * spins : kMax; }
    void endedBeyond() { spins = spins > 2 * kMin ? spins / 2 : kMin; }
};

class WorkerPool {
public:
    explicit WorkerPool(int threads);
    ~WorkerPool();
    WorkerPool(const WorkerPool&) = delete;
    WorkerPool& operator=(const WorkerPool&) = delete;

    int threads() const { return threads_; }

    // Calls fn(t) for every t in [0, threads()) at the same time (t = 0 on the calling
    // thread) and returns when all have returned. Not reentrant.
    template <class F>
    void run(F&& fn) {
        if (threads_ == 1) {
            fn(0);
            return;
        }
        job_ = [](void* f, int t) { (*static_cast<F*>(f))(t); };
        arg_ = &fn;
        dispatch();
    }

    // One pool per thread count, shared by every simulation of the process.
    static std::shared_ptr<WorkerPool> shared(int threads);

private:
    void dispatch();
    void work(int t);

    int threads_;
    void (*job_)(void*, int) = nullptr;
    void* arg_ = nullptr;
    std::atomic<std::uint32_t> generation_{0};
    std::atomic<int> pending_{0};
    std::atomic<bool> stop_{false};
    SpinBudget caller_spins_; // the calling thread's, waiting in dispatch
    std::vector<std::thread> workers_;
};

// Items [0, n) for the threads of one WorkerPool::run, split into contiguous ranges as
// splitRange does: each thread takes the items of its own range from the front, and when
// they are done takes those left in the other ranges from their back. So each thread keeps
// working on the data it had the step before (in its core's cache), and a thread slowed by
// its vCPU's host is relieved of the end of its range. For work whose results do not depend
// on which thread does it. reset() before the run (the pool's hand-over publishes it); a copy
// starts empty.
class ItemQueue {
public:
    ItemQueue() = default;
    ItemQueue(const ItemQueue&) {}
    ItemQueue& operator=(const ItemQueue&) { return *this; }
    void reset(std::int64_t n, int parts);
    // The next item for thread t, or -1 when none is left.
    std::int64_t take(int t);

private:
    struct alignas(64) Range {
        std::atomic<std::uint64_t> v{0}; // front in the low 32 bits, back in the high 32
    };
    std::vector<Range> ranges_;
};

// The range [begin, end) of part t of n items split into `parts` contiguous parts.
inline void splitRange(std::int64_t n, int parts, int t, std::int64_t& begin, std::int64_t& end) {
    begin = n * t / parts;
    end = n * (t + 1) / parts;
}

} // namespace gs
