// Cost of each analysis of engine/analysis.h, engine/stiffness.h, engine/precursors.h and
// app/commands/modes.h per evaluation, relative to one engine step, on a packed frictional state.
//
//   grainscope_bench_observables [N ...]   (default: 1024 16384)
//
// The packing: the biaxial scene's random lattice state (paper radii for N) squeezed to a
// packing fraction of 0.86 (overlaps everywhere) between heavy walls, relaxed under strong
// particle damping without friction, then loaded with friction on for a while so that
// contacts close, slide and open. Not a prepared quasi-static packing, but one with the paper's
// contact numbers and sliding fractions, which is what the costs depend on.
// Medians of repeated timings; results: bench/results/*-observables-cost.txt.
#include "engine/analysis.h"
#include "commands/modes.h"
#include "engine/observables.h"
#include "engine/precursors.h"
#include "scene/scene_params.h"
#include "engine/setup.h"
#include "engine/simulation.h"
#include "engine/stiffness.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

namespace {

using namespace gs;
using Clock = std::chrono::steady_clock;

double seconds(const std::function<void()>& f, int calls) {
    const auto t0 = Clock::now();
    for (int k = 0; k < calls; ++k) f();
    return std::chrono::duration<double>(Clock::now() - t0).count() / calls;
}

// Median over `reps` of the mean time of `calls` calls.
double median(const std::function<void()>& f, int calls, int reps) {
    std::vector<double> t;
    for (int r = 0; r < reps; ++r) t.push_back(seconds(f, calls));
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
}

Simulation packedState(int n, int relax_steps, int load_steps) {
    SceneParams p;
    p.type = SceneType::Biaxial;
    p.packing.n = n;
    deriveRadii(p.packing);
    p.prepare.global_damping_time = 0;
    p.prepare.particle_damping = 50;
    p.checks.interval = 0;        // a squeezed start: no energy balance
    p.checks.max_overlap = 1.0;   // and deep first overlaps
    p.walls.mass = 1e3;           // walls that hold the squeeze (the time step is set by disk pairs)
    State s = makeInitialState(p);
    double area = 0;
    for (Index k = 0; k < s.particles.size(); ++k) area += kPi * s.particles.r[k] * s.particles.r[k];
    const double scale = std::sqrt(area / 0.86) / p.packing.box;
    for (Index k = 0; k < s.particles.size(); ++k) {
        s.particles.x[k] *= scale;
        s.particles.y[k] *= scale;
        s.particles.vx[k] = s.particles.vy[k] = 0;
    }
    s.walls.x_right *= scale;
    s.walls.y_top *= scale;
    const double dt = timeStep(p);
    p.prepare.particle_damping_time = relax_steps * dt; // relax, then friction on
    Simulation sim(p, std::move(s));
    while (sim.state().protocol.phase != Phase::Loading) sim.step();
    for (int k = 0; k < load_steps; ++k) sim.step(); // loading with friction
    return sim;
}

void run(int n) {
    std::printf("## N = %d\n", n);
    const auto t0 = Clock::now();
    Simulation sim = packedState(n, 1500, 1500);
    const double prep = std::chrono::duration<double>(Clock::now() - t0).count();
    const Sample s = measure(sim);
    std::printf("packing: %.1f s to build; contacts %.0f (%.2f per disk), sliding %.0f, lx %.4f ly %.4f\n", prep,
                s.contacts, 2 * s.contacts / n, s.sliding, s.lx, s.ly);

    // One engine step, in loading (the state moves on: the analyses below see the last one).
    const double step = median([&] { sim.step(); }, n >= 8192 ? 50 : 400, 7);
    std::printf("%-34s %12s %12s\n", "evaluation", "median [s]", "/ step");
    auto row = [&](const char* name, double t) { std::printf("%-34s %12.3e %12.3f\n", name, t, t / step); };
    row("engine step", step);
    const int calls = n >= 8192 ? 20 : 200;
    volatile double sink = 0;
    row("measure() (series row, existing)", median([&] { sink = sink + measure(sim).sliding; }, calls, 7));
    row("slidingTTest", median([&] { sink = sink + slidingTTest(sim).t; }, calls, 7));
    row("wallPower", median([&] { sink = sink + wallPower(sim); }, calls * 100, 7));
    row("hotGrains", median([&] { sink = sink + hotGrains(sim).share; }, calls, 7));
    row("stiffnessQuotient (matrix-free)", median([&] { sink = sink + stiffnessQuotient(sim); }, calls, 7));
    row("assembleStiffness", median([&] { sink = sink + assembleStiffness(sim).nonZeros(); }, n >= 8192 ? 3 : 20, 5));
    PrecursorDetector det;
    double t = 0;
    row("PrecursorDetector::feed", median(
                                       [&] {
                                           t += 0.01;
                                           det.feed({t, 1.5, 500 + 3 * std::sin(t * 7), 1e-8, 100, -1});
                                       },
                                       100000, 7));
    const auto K = assembleStiffness(sim);
    Modes m;
    const double modes = median([&] { m = lowestModes(K, 6); }, 1, 3);
    row("lowestModes(K, 6) (assembled K)", modes);
    std::printf("modes: %ld dofs, %ld nonzeros; shift %.3e after %d factorization(s), %d restarts; lowest:",
                static_cast<long>(K.rows()), static_cast<long>(K.nonZeros()), m.shift, m.factorizations, m.iterations);
    for (double e : m.eigenvalues) std::printf(" %.4e", e);
    {
        const Eigen::SparseMatrix<double> kt = K.transpose();
        const Eigen::SparseMatrix<double> sym = 0.5 * (kt + K);
        const Eigen::Map<const Eigen::VectorXd> v(m.lowest_vector.data(), K.rows());
        std::printf("; residual |K_sym v - lambda v| = %.2e", (sym * v - m.eigenvalues[0] * v).norm());
    }
    std::printf("\n");
    {
        // The eigen solve on a calmer state: relaxed 20000 steps, friction on for one step
        // (springs start at 0): few or no negative eigenvalues, many near 0.
        const auto t1 = Clock::now();
        Simulation calm = packedState(n, 20000, 1);
        const double built = std::chrono::duration<double>(Clock::now() - t1).count();
        const auto Kc = assembleStiffness(calm);
        Modes mc;
        const double tc = median([&] { mc = lowestModes(Kc, 6); }, 1, 3);
        std::printf("calm state (%.1f s to build, ekin %.2e): lowestModes(K, 6) %.3e s = %.1f steps; shift %.3e after %d "
                    "factorization(s), %d restarts; lowest:",
                    built, calm.kineticEnergy(), tc, tc / step, mc.shift, mc.factorizations, mc.iterations);
        for (double e : mc.eigenvalues) std::printf(" %.4e", e);
        std::printf("\n");
    }
    std::printf("stiffnessQuotient now: %.4e; slidingTTest now: t = %.3f over %d boxes\n\n", stiffnessQuotient(sim),
                slidingTTest(sim).t, slidingTTest(sim).boxes);
    (void)sink;
}

} // namespace

int main(int argc, char** argv) {
    std::vector<int> ns;
    for (int k = 1; k < argc; ++k) ns.push_back(std::atoi(argv[k]));
    if (ns.empty()) ns = {1024, 16384};
    for (int n : ns) run(n);
}
