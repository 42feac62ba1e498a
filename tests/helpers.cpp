#include "helpers.h"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace gs::test {

namespace {

// The scratch directories this test process made: removed at its end when every test passed
// (a suite leaves gigabytes of runs, movies and checkpoints behind otherwise), kept and named
// when one failed, kept always with GS_KEEP_SCRATCH=1. At the program's end, not the test's:
// some suites share one directory between their tests (made in SetUpTestSuite).
std::vector<std::filesystem::path>& scratchDirs() {
    static std::vector<std::filesystem::path> dirs;
    return dirs;
}

class ScratchCleanup : public testing::EmptyTestEventListener {
    void OnTestProgramEnd(const testing::UnitTest& unit) override {
        const char* keep = std::getenv("GS_KEEP_SCRATCH");
        const bool kept = !unit.Passed() || (keep && std::string(keep) == "1");
        for (const auto& d : scratchDirs()) {
            if (kept) {
                std::fprintf(stderr, "scratch directory kept: %s\n", d.c_str());
            } else {
                std::error_code ec;
                std::filesystem::remove_all(d, ec);
            }
        }
    }
};

// gtest_main runs the tests; the listener joins before it, at static initialisation.
[[maybe_unused]] const bool kCleanupListening = [] {
    testing::UnitTest::GetInstance()->listeners().Append(new ScratchCleanup);
    return true;
}();

} // namespace

std::string scratchDir(const std::string& name) {
    namespace fs = std::filesystem;
    const fs::path p = fs::temp_directory_path() / ("grainscope_test_" + name + "_" + std::to_string(getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    scratchDirs().push_back(p);
    return p.string();
}

std::string sharedRun(const std::string& args) {
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("grainscope_shared_runs_" + std::to_string(getuid()));
    fs::create_directories(dir);
    std::error_code ec;
    const auto size = fs::file_size(grainscope(), ec);
    const auto when = fs::last_write_time(grainscope(), ec).time_since_epoch().count();
    std::uint64_t h = 1469598103934665603ull;
    for (unsigned char c : args + "|" + grainscope() + "|" + std::to_string(size) + "|" + std::to_string(when)) {
        h ^= c;
        h *= 1099511628211ull;
    }
    char key[17];
    std::snprintf(key, sizeof key, "%016llx", static_cast<unsigned long long>(h));
    const std::string file = (dir / (std::string(key) + ".h5")).string();
    const std::string done = (dir / (std::string(key) + ".done")).string();
    const int lock = ::open((dir / (std::string(key) + ".lock")).c_str(), O_RDWR | O_CREAT, 0644);
    if (lock >= 0) ::flock(lock, LOCK_EX);
    if (!fs::exists(done)) {
        const auto r = runCommand(grainscope() + " run " + args + " -o " + file + " --force --quiet");
        if (r.code == 0) std::ofstream(done) << args << "\n";
        else ADD_FAILURE() << "recording " << file << " (" << args << ") failed (" << r.code << "):\n" << r.output;
    }
    if (lock >= 0) ::close(lock); // releases the lock
    return file;
}

void expectSameState(const State& a, const State& b) {
    const Particles &p = a.particles, &q = b.particles;
    auto same = [](const auto& u, const auto& v, const char* what) {
        ASSERT_EQ(u.size(), v.size()) << what;
        // The bits (memcmp): +0 and -0, or two NaNs, differ as results of the engine.
        for (std::size_t k = 0; k < u.size(); ++k)
            ASSERT_EQ(std::memcmp(&u[k], &v[k], sizeof u[k]), 0) << what << "[" << k << "]";
    };
    same(p.x, q.x, "x");
    same(p.y, q.y, "y");
    same(p.vx, q.vx, "vx");
    same(p.vy, q.vy, "vy");
    same(p.theta, q.theta, "theta");
    same(p.omega, q.omega, "omega");
    same(p.fx, q.fx, "fx");
    same(p.fy, q.fy, "fy");
    same(p.torque, q.torque, "torque");
    same(p.id, q.id, "id");
    same(a.pairs.i, b.pairs.i, "pair_i");
    same(a.pairs.j, b.pairs.j, "pair_j");
    same(a.pairs.spring, b.pairs.spring, "pair_spring");
    same(a.pairs.status, b.pairs.status, "pair_status");
    same(a.pairs.fn, b.pairs.fn, "pair_fn");
    same(a.pairs.ft, b.pairs.ft, "pair_ft");
    same(a.pairs.x_ref, b.pairs.x_ref, "x_ref");
    EXPECT_EQ(a.walls.x_right, b.walls.x_right);
    EXPECT_EQ(a.walls.y_top, b.walls.y_top);
    EXPECT_EQ(a.walls.v_right, b.walls.v_right);
    EXPECT_EQ(a.walls.v_top, b.walls.v_top);
    EXPECT_EQ(a.walls.f_applied_y, b.walls.f_applied_y);
    EXPECT_EQ(a.time, b.time);
    EXPECT_EQ(a.step, b.step);
    EXPECT_EQ(a.work, b.work);
    EXPECT_EQ(a.transitions, b.transitions);
}

} // namespace gs::test
