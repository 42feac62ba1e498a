#include "parallel.h"

#include <algorithm>
#include <cstdlib>
#include <map>
#include <mutex>
#include <string>

namespace gs {

namespace {
// A waiting thread spins on the atomic (no PAUSE instruction: hypervisors take a vCPU that
// keeps pausing off its core; measured: 0.6 ms a hand-over), then sleeps on it: waking a
// sleeping thread costs tens of microseconds on this VM. How long it spins adapts to how its
// waits end (SpinBudget): up to SpinBudget::kMax loads (about 100 microseconds: longer than
// the imbalance between two threads' parts of a stage; measured on an empty job: 1.7 us a
// hand-over with 20000 spins, 1.3 us with 2^18) while they end in the spin, halved each time
// one does not, down to SpinBudget::kMin. A run alone on its cores keeps spinning its waits
// out as before; one that shares its cores with another run (more runnable threads than
// cores) soon sleeps instead of burning the core that the thread it waits for needs
// (docs/performance.md, "Two runs side by side"). Yielding the core between the spin and the
// sleep helped there too but cost a run alone 5-8 % (measured on the paper's loading).

// Spins (budget.spins loads), then sleeps until `a` differs from `old`; returns its
// new value and adapts the budget.
template <class T>
T waitWhileEquals(const std::atomic<T>& a, T old, SpinBudget& budget) {
    T v = a.load(std::memory_order_acquire);
    for (int spin = 0; v == old && spin < budget.spins; ++spin) v = a.load(std::memory_order_acquire);
    if (v != old) {
        budget.endedInSpin();
        return v;
    }
    budget.endedBeyond();
    while (v == old) {
        a.wait(old, std::memory_order_acquire);
        v = a.load(std::memory_order_acquire);
    }
    return v;
}
} // namespace

int resolveThreads(int n) {
    if (n > 0) return n;
    if (const char* env = std::getenv("OMP_NUM_THREADS")) {
        char* end = nullptr;
        const long v = std::strtol(env, &end, 10);
        if (end != env && v > 0 && v <= 1024) return static_cast<int>(v);
    }
    const unsigned hw = std::thread::hardware_concurrency();
    return hw > 0 ? static_cast<int>(hw) : 1;
}

int defaultThreads(std::int64_t disks, int reserved) {
    const int cores = std::max(1, resolveThreads(0) - std::max(0, reserved));
    return std::max(1, std::min(cores, static_cast<int>(disks / kDisksPerThread)));
}

WorkerPool::WorkerPool(int threads) : threads_(threads < 1 ? 1 : threads) {
    for (int t = 1; t < threads_; ++t) workers_.emplace_back([this, t] { work(t); });
}

WorkerPool::~WorkerPool() {
    stop_.store(true, std::memory_order_release);
    generation_.fetch_add(1, std::memory_order_acq_rel);
    generation_.notify_all();
    for (auto& w : workers_) w.join();
}

// The caller publishes the job with a new generation; each worker runs its part and
// counts down `pending_`; the caller runs part 0 and waits for the count to reach 0.
void WorkerPool::dispatch() {
    pending_.store(threads_ - 1, std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_acq_rel);
    generation_.notify_all();
    job_(arg_, 0);
    for (int left = pending_.load(std::memory_order_acquire); left != 0;)
        left = waitWhileEquals(pending_, left, caller_spins_);
}

void WorkerPool::work(int t) {
    std::uint32_t seen = 0;
    SpinBudget budget;
    for (;;) {
        // Spin a little (the next step comes within microseconds), then sleep.
        const std::uint32_t g = waitWhileEquals(generation_, seen, budget);
        seen = g;
        if (stop_.load(std::memory_order_acquire)) return;
        job_(arg_, t);
        if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) pending_.notify_one();
    }
}

void ItemQueue::reset(std::int64_t n, int parts) {
    if (static_cast<int>(ranges_.size()) != parts) ranges_ = std::vector<Range>(static_cast<std::size_t>(parts));
    for (int t = 0; t < parts; ++t) {
        std::int64_t b, e;
        splitRange(n, parts, t, b, e);
        ranges_[static_cast<std::size_t>(t)].v.store(static_cast<std::uint64_t>(b) | static_cast<std::uint64_t>(e) << 32,
                                                     std::memory_order_relaxed);
    }
}

std::int64_t ItemQueue::take(int t) {
    const int parts = static_cast<int>(ranges_.size());
    for (int k = 0; k < parts; ++k) {
        auto& r = ranges_[static_cast<std::size_t>((t + k) % parts)].v;
        std::uint64_t v = r.load(std::memory_order_relaxed);
        for (;;) {
            const std::uint64_t front = v & 0xffffffffu, back = v >> 32;
            if (front >= back) break;
            // Our own range from the front, the others' from the back.
            const std::uint64_t next = k == 0 ? v + 1 : v - (std::uint64_t{1} << 32);
            if (r.compare_exchange_weak(v, next, std::memory_order_relaxed))
                return static_cast<std::int64_t>(k == 0 ? front : back - 1);
        }
    }
    return -1;
}

std::shared_ptr<WorkerPool> WorkerPool::shared(int threads) {
    static std::mutex m;
    static std::map<int, std::weak_ptr<WorkerPool>> pools;
    std::lock_guard<std::mutex> lock(m);
    auto& slot = pools[threads];
    auto pool = slot.lock();
    if (!pool) {
        pool = std::make_shared<WorkerPool>(threads);
        slot = pool;
    }
    return pool;
}

} // namespace gs
