// Worker threads for the step: a fixed set of threads that run one function each per
// call and then wait for the next call. The engine splits its loops into contiguous
// ranges of equal size, one per thread; every result that combines several ranges is
// combined in range order, so a given thread count reproduces itself bit for bit.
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
    std::vector<std::thread> workers_;
};

// The range [begin, end) of part t of n items split into `parts` contiguous parts.
inline void splitRange(std::int64_t n, int parts, int t, std::int64_t& begin, std::int64_t& end) {
    begin = n * t / parts;
    end = n * (t + 1) / parts;
}

} // namespace gs
