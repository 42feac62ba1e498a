// What writing a snapshot costs the thread that steps the engine, stored plain or compressed
// (h5::Storage): every snapshot of a run file is read once, then written again, in each
// round and for each storage in turn, into a fresh run file made as the recorder makes it
// (h5::createFile: the journaling driver), each write followed by a commit (h5::flush), as
// Recorder::onSnapshot does. Times the write and its commit per snapshot.
//
//   grainscope_bench_snapshot_write RUN.h5 [--rounds R] [--max M] [--dir DIR]
//
// Prints per round and storage the median ms per snapshot (write + commit) and the file's
// size; then the medians over the rounds and the ratio compressed/plain.
#include "runfile/h5.h"
#include "runfile/layout.h"
#include "runfile/run_reader.h"
#include "runfile/snapshot.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

using namespace gs;

namespace {
double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n == 0 ? 0 : n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
} // namespace

int main(int argc, char** argv) {
    const char* usage = "usage: %s RUN.h5 [--rounds R] [--max M] [--dir DIR]\n";
    if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
        std::fprintf(argc < 2 ? stderr : stdout, usage, argv[0]);
        return argc < 2 ? 2 : 0;
    }
    const std::string path = argv[1];
    int rounds = 3;
    std::size_t max = static_cast<std::size_t>(-1);
    std::string dir = std::filesystem::temp_directory_path().string();
    for (int k = 2; k < argc; ++k) {
        const std::string a = argv[k];
        if (a == "--rounds" && k + 1 < argc) rounds = std::atoi(argv[++k]);
        else if (a == "--max" && k + 1 < argc) max = static_cast<std::size_t>(std::atol(argv[++k]));
        else if (a == "--dir" && k + 1 < argc) dir = argv[++k];
        else {
            std::fprintf(stderr, "unknown argument %s\n", a.c_str());
            std::fprintf(stderr, usage, argv[0]);
            return 2;
        }
    }
    if (rounds < 1) {
        std::fprintf(stderr, "--rounds must be at least 1\n");
        return 2;
    }
    h5::silenceErrors();
    try {
        std::vector<SnapshotData> snaps;
        std::size_t raw = 0;
        {
            const RunFileReader f(path);
            for (const SnapshotInfo& s : f.snapshots()) {
                if (snaps.size() >= max) break;
                snaps.push_back(f.snapshot(s));
                const SnapshotData& d = snaps.back();
                raw += 8 * (d.x.size() + d.v.size() + d.theta.size() + d.omega.size() + d.r.size() + d.walls.size() +
                            d.contact_ij.size() + d.contact_status.size() + d.contact_fn.size() +
                            d.contact_ft.size() + d.contact_point.size() + d.contact_normal.size());
            }
        }
        if (snaps.empty()) {
            std::fprintf(stderr, "%s has no snapshots\n", path.c_str());
            return 2;
        }
        std::printf("# %s: %zu snapshots, %.1f kB raw each; deflate level %u\n", path.c_str(), snaps.size(),
                    raw / 1e3 / snaps.size(), h5::kDeflateLevel);
        const std::pair<const char*, h5::Storage> kinds[] = {{"plain", h5::Storage::Plain},
                                                              {"compressed", h5::Storage::Compressed}};
        std::vector<double> med[2];
        std::uintmax_t bytes[2] = {0, 0};
        for (int r = 0; r < rounds; ++r) {
            for (int k = 0; k < 2; ++k) {
                const std::string out = dir + "/gs-bench-snapshot-write-" + kinds[k].first + ".h5";
                std::vector<double> ms;
                {
                    h5::Handle file = h5::createFile(out);
                    h5::Handle group = h5::openOrCreateGroup(file, layout::kSnapshots);
                    h5::flush(file);
                    for (const SnapshotData& d : snaps) {
                        const auto t0 = std::chrono::steady_clock::now();
                        writeSnapshotData(group, d, {}, kinds[k].second);
                        h5::flush(file);
                        ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                                         .count());
                    }
                }
                bytes[k] = std::filesystem::file_size(out);
                std::filesystem::remove(out);
                med[k].push_back(median(ms));
                std::printf("round %d %-10s %.3f ms/snapshot (write + commit)  file %.2f MB\n", r + 1,
                            kinds[k].first, med[k].back(), bytes[k] / 1e6);
            }
        }
        const double p = median(med[0]), c = median(med[1]);
        std::printf("median: plain %.3f ms, compressed %.3f ms a snapshot (+%.3f ms, x%.2f); file %.2f MB -> %.2f MB "
                    "(%.3f)\n",
                    p, c, c - p, c / p, bytes[0] / 1e6, bytes[1] / 1e6, double(bytes[0]) / bytes[1]);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 1;
    }
    return 0;
}
