// The machine's limits that bound the step (bench/performance.sh turns them into the limit
// estimate of docs/performance-table.md): the double-precision arithmetic peak of one core
// without FMA (the engine builds with -ffp-contract=off), for the instruction set this build
// targets; the rate of its divider (divisions and square roots share it); and the bandwidth
// of a triad (a = b + s c) with its arrays in the second-level cache, in the last-level cache
// and in memory, on one thread and on two (the thread counts of the table).
//
//   grainscope_bench_limits [--reps R]
// Prints one line per measurement, `name value unit`, the best of R (default 5) repetitions.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

// One vector register's worth of doubles for the build's instruction set (GCC vector
// extensions: 8 lanes on AVX-512, 4 on AVX2, 2 on SSE2).
#if defined(__AVX512F__)
constexpr int kLanes = 8;
#elif defined(__AVX__)
constexpr int kLanes = 4;
#else
constexpr int kLanes = 2;
#endif
typedef double Vec __attribute__((vector_size(kLanes * sizeof(double))));

// 16 independent chains, each an add and a multiply a round (no contraction into FMA: the
// file builds with -ffp-contract=off as the engine does): 32 kLanes flops a round.
[[gnu::noinline]] double flopsLoop(long rounds, double seed) {
    Vec a[16], m, c;
    for (int l = 0; l < kLanes; ++l) {
        m[l] = 1.0000001;
        c[l] = 1e-9 * seed;
    }
    for (int k = 0; k < 16; ++k) a[k] = m * (k + seed);
    for (long r = 0; r < rounds; ++r)
        for (int k = 0; k < 16; ++k) a[k] = a[k] * m + c;
    double s = 0;
    for (int k = 0; k < 16; ++k)
        for (int l = 0; l < kLanes; ++l) s += a[k][l];
    return s;
}

// 16 independent chains of divisions, a[k] = m / a[k] (the values go back and forth between
// a and m / a): 16 kLanes divisions a round, as many as the divider takes at once.
[[gnu::noinline]] double divideLoop(long rounds, double seed) {
    Vec a[16], m;
    for (int l = 0; l < kLanes; ++l) m[l] = 2 + seed;
    for (int k = 0; k < 16; ++k)
        for (int l = 0; l < kLanes; ++l) a[k][l] = 1 + 0.01 * k;
    for (long r = 0; r < rounds; ++r)
        for (int k = 0; k < 16; ++k) a[k] = m / a[k];
    double s = 0;
    for (int k = 0; k < 16; ++k)
        for (int l = 0; l < kLanes; ++l) s += a[k][l];
    return s;
}

// Operations a nanosecond of loop(rounds, seed), which does ops_per_round a round, the best of
// reps (its result is kept, so that the loop is not optimised away).
double bestRate(int reps, long rounds, double ops_per_round, double (*loop)(long, double)) {
    double best = 0, sink = 0;
    for (int r = 0; r < reps; ++r) {
        const auto t0 = Clock::now();
        sink += loop(rounds, 1 + r);
        const double s = std::chrono::duration<double>(Clock::now() - t0).count();
        best = std::max(best, ops_per_round * rounds / s * 1e-9);
    }
    if (sink == 0) std::printf("# (sink %g)\n", sink);
    return best;
}

[[gnu::noinline]] void triad(double* __restrict a, const double* __restrict b, const double* __restrict c, double s,
                             std::size_t n) {
    for (std::size_t k = 0; k < n; ++k) a[k] = b[k] + s * c[k];
}

// GB/s of the triad on `threads` threads, each on arrays of `bytes` in all (three arrays),
// counted as 24 bytes an element (two read, one written), the best of reps.
double triadGBs(std::size_t bytes, int threads, int reps) {
    const std::size_t n = std::max<std::size_t>(1024, bytes / 24);
    std::vector<std::vector<double>> a(threads), b(threads), c(threads);
    for (int t = 0; t < threads; ++t) {
        a[t].assign(n, 0);
        b[t].assign(n, 1);
        c[t].assign(n, 2);
    }
    // Enough passes for about 0.2 s at 20 GB/s.
    const long passes = std::max<long>(3, static_cast<long>(4e9 / (24.0 * n)));
    double best = 0;
    for (int r = 0; r < reps; ++r) {
        const auto t0 = Clock::now();
        std::vector<std::thread> pool;
        for (int t = 0; t < threads; ++t)
            pool.emplace_back([&, t] {
                for (long p = 0; p < passes; ++p) triad(a[t].data(), b[t].data(), c[t].data(), 1e-3 * (p + 1), n);
            });
        for (auto& th : pool) th.join();
        const double s = std::chrono::duration<double>(Clock::now() - t0).count();
        best = std::max(best, 24.0 * n * passes * threads / s * 1e-9);
    }
    return best;
}

} // namespace

int main(int argc, char** argv) {
    int reps = 5;
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        if (a == "--reps" && k + 1 < argc) reps = std::atoi(argv[++k]);
        else {
            std::fprintf(stderr, "usage: %s [--reps R]\n", argv[0]);
            return 2;
        }
    }
    if (reps < 1) {
        std::fprintf(stderr, "--reps must be at least 1 (got %d)\n", reps);
        return 2;
    }
    std::printf("# best of %d; %d doubles a vector; %u cores\n", reps, kLanes, std::thread::hardware_concurrency());
    std::printf("peak_gflops_1core %.1f Gflop/s\n", bestRate(reps, 20'000'000, 32.0 * kLanes, flopsLoop));
    std::printf("divides_1core %.2f per ns\n", bestRate(reps, 2'000'000, 16.0 * kLanes, divideLoop));
    struct Size {
        const char* name;
        std::size_t bytes;
    } sizes[] = {{"l2", std::size_t{384} << 10}, {"l3", std::size_t{8} << 20}, {"memory", std::size_t{768} << 20}};
    for (const Size& s : sizes) {
        std::printf("triad_%s_1thread %.1f GB/s\n", s.name, triadGBs(s.bytes, 1, reps));
        std::printf("triad_%s_2threads %.1f GB/s\n", s.name, triadGBs(s.bytes, 2, reps));
    }
    return 0;
}
