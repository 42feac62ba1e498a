// Time per stage of the step on a recorded state: the newest checkpoint of a run file is
// loaded and stepped (nothing is recorded), so that changes to the kernels can be timed
// without the recorder and with many repetitions.
//
//   grainscope_bench_step RUN.h5 [--steps K] [--reps R] [--threads T] [--float] [--skin S]
//
// --skin S sets neighbor.skin (a fraction of r_max), fixed (neighbor.adaptive = false), and rebuilds
// the list before timing; without it the run file's scene decides (neighbor.adaptive, true by
// default, also in a file from before the key: so that the engine of now is timed).
//
// Prints, per repetition of K steps, ns per particle-step of the whole step and of each
// stage; then the minimum and the median over the R repetitions. Every repetition starts
// from the same checkpoint.
#include "runfile/checkpoint.h"
#include "runfile/h5.h"
#include "runfile/run_file.h"
#include "scene/scene_file.h"
#include "engine/simulation.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <exception>
#include <string>
#include <vector>

using namespace gs;

int main(int argc, char** argv) {
    const char* usage = "usage: %s RUN.h5 [--steps K] [--reps R] [--threads T] [--float] [--skin S]\n";
    if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
        std::fprintf(argc < 2 ? stderr : stdout, usage, argv[0]);
        return argc < 2 ? 2 : 0;
    }
    const std::string path = argv[1];
    int steps = 2000, reps = 5, threads = 1;
    bool single = false;
    double skin = -1;
    for (int k = 2; k < argc; ++k) {
        const std::string a = argv[k];
        if (a == "--steps" && k + 1 < argc) steps = std::atoi(argv[++k]);
        else if (a == "--reps" && k + 1 < argc) reps = std::atoi(argv[++k]);
        else if (a == "--threads" && k + 1 < argc) threads = std::atoi(argv[++k]);
        else if (a == "--float") single = true;
        else if (a == "--skin" && k + 1 < argc) skin = std::atof(argv[++k]);
        else {
            std::fprintf(stderr, "unknown argument %s\n", a.c_str());
            std::fprintf(stderr, usage, argv[0]);
            return 2;
        }
    }
    if (steps < 1 || reps < 1 || threads < 1) {
        std::fprintf(stderr, "--steps, --reps and --threads must be at least 1 (got %d, %d, %d)\n", steps, reps, threads);
        return 2;
    }
    h5::silenceErrors();
    SceneParams scene;
    State st;
    try {
        h5::Handle f = h5::openFile(path, false);
        scene = parseScene(readSceneText(f, path), path + ":/scene");
        st = readCheckpoint(f);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", path.c_str(), e.what());
        return 2;
    }
    scene.integrator.threads = threads;
    if (single) scene.integrator.precision = Precision::Float;
    scene.checks.interval = 0;
    if (skin >= 0) {
        scene.neighbor.skin = skin;
        scene.neighbor.adaptive = false;
    }
    struct Row {
        double total, predict, neighbors, pairs, perdisk, rest, cpu;
    };
    std::vector<Row> rows;
    const double n = st.particles.size();
    std::printf("# %s: N = %.0f, %d pairs, %d steps x %d reps, %d threads, %s\n", path.c_str(), n, st.pairs.size(),
                steps, reps, threads, single ? "float" : "double");
    std::printf("# ns per particle-step (wall): total predict neighbours pairs per-disk rest; cpu: CPU time of all threads\n");
    for (int r = 0; r < reps; ++r) {
        Simulation sim(scene, st, /*forces_valid=*/true);
        if (skin >= 0) sim.rebuildNeighbors(/*reorder=*/true);
        for (int k = 0; k < 20; ++k) sim.step(); // warm caches and threads
        const StepProfile p0 = sim.profile();
        const auto b0 = sim.state().pairs.rebuilds;
        const auto t0 = std::chrono::steady_clock::now();
        const std::clock_t c0 = std::clock();
        for (int k = 0; k < steps; ++k) sim.step();
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
        const StepProfile& p = sim.profile();
        const double u = 1e9 / (n * steps);
        Row row{wall * u,
                (p.predict - p0.predict) * u,
                (p.neighbors - p0.neighbors) * u,
                (p.pairs - p0.pairs) * u,
                (p.forces - p0.forces - (p.pairs - p0.pairs)) * u,
                0,
                cpu * u};
        row.rest = row.total - row.predict - row.neighbors - row.pairs - row.perdisk;
        rows.push_back(row);
        std::printf("rep %d: %.2f %.2f %.2f %.2f %.2f %.2f  cpu %.2f  pairs %d rebuilds %lld\n", r, row.total,
                    row.predict, row.neighbors, row.pairs, row.perdisk, row.rest, row.cpu, sim.state().pairs.size(),
                    static_cast<long long>(sim.state().pairs.rebuilds - b0));
    }
    auto stat = [&](double Row::*m, bool med) {
        std::vector<double> v;
        for (const Row& r : rows) v.push_back(r.*m);
        std::sort(v.begin(), v.end());
        return med ? v[v.size() / 2] : v.front();
    };
    for (bool med : {false, true})
        std::printf("%s: %.2f %.2f %.2f %.2f %.2f %.2f  cpu %.2f (all threads)  (%.3g particle-steps/s)\n",
                    med ? "median" : "min", stat(&Row::total, med), stat(&Row::predict, med), stat(&Row::neighbors, med),
                    stat(&Row::pairs, med), stat(&Row::perdisk, med), stat(&Row::rest, med), stat(&Row::cpu, med),
                    1e9 / stat(&Row::total, med));
    return 0;
}
