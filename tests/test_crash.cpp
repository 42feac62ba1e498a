// Crash consistency through the command, by fault injection: a run killed (SIGKILL) at many
// moments — during steps, inside HDF5's flushes, during a snapshot write, during a checkpoint
// write — and then resumed must equal the straight run in every dataset; so must a run stopped
// by a full disk. Two writers on one file, and a real full filesystem (tmpfs, when the test
// may mount one), are covered too.
//
// The kills come from tests/fault/fault_inject.c (LD_PRELOAD), which counts the process's
// writes to the run file and kills it at a chosen one, or at a chosen write after a named
// moment (gs_fault_point) of the recorder. GS_FAULT_MOMENTS sets the number of moments of the
// sweep (default 40; the closing note's sweep used more).
#include "runfile/checkpoint.h"
#include "runfile/h5.h"
#include "helpers.h"
#include "run_compare.h"

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <sys/mount.h>
#include <unistd.h>

namespace gs {
namespace {

namespace fs = std::filesystem;

const std::string kGs = test::grainscope();
// A short biaxial run: preparation and some loading, ~270 rows, 5 snapshots, phase events.
const std::string kScene = test::sourceDir() +
                           "/scenes/biaxial_tiny.toml --set prepare.global_damping_time=0.6 "
                           "--set prepare.particle_damping_time=0.6 --set load.max_time=1.5 "
                           "--set output.snapshot_interval=0.5";
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAsan = true;
#else
constexpr bool kAsan = false;
#endif
#if defined(__SANITIZE_THREAD__)
constexpr bool kTsan = true;
#else
constexpr bool kTsan = false;
#endif
// Under AddressSanitizer the preloaded library comes before ASan's runtime: tell ASan that
// this is meant (the library only wraps write and pwrite).
const std::string kPreload = std::string(kAsan ? "ASAN_OPTIONS=verify_asan_link_order=0:$ASAN_OPTIONS " : "") +
                             "LD_PRELOAD=" + std::string(test::kFaultLib);

struct Calibration {
    long writes = 0;                       // writes to the run file in a whole run
    std::map<std::string, int> points;     // how often each named moment came
    std::map<std::string, long> first_len; // writes between the first "X-begin" and "X-end"
    std::map<std::string, long> last;      // the write count at each named moment's last coming
};

Calibration calibrate(const std::string& dir, const std::string& checkpoint_every = "0.02") {
    const std::string log = dir + "/calibration-" + checkpoint_every + ".log";
    std::filesystem::remove(log); // the library appends
    const auto r = test::runCommand(kPreload + " GS_FAULT_LOG=" + log + " " + kGs + " run " + kScene + " -o " + dir +
                                    "/cal.h5 --quiet --force --checkpoint-every " + checkpoint_every);
    EXPECT_EQ(r.code, 0) << r.output;
    Calibration c;
    std::ifstream in(log);
    std::string word, name;
    std::map<std::string, long> begin;
    while (in >> word) {
        if (word == "writes") {
            in >> c.writes;
        } else if (word == "point") {
            long at = 0;
            in >> name >> at;
            ++c.points[name];
            c.last[name] = at;
            const auto dash = name.rfind('-');
            const std::string what = name.substr(0, dash), edge = name.substr(dash + 1);
            if (edge == "begin" && !begin.count(what)) begin[what] = at;
            if (edge == "end" && !c.first_len.count(what)) c.first_len[what] = at - begin[what];
        }
    }
    return c;
}

class Crash : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        h5::silenceErrors();
        dir_ = new std::string(test::scratchDir("crash"));
        const auto r = test::runCommand(kGs + " run " + kScene + " -o " + *dir_ + "/straight.h5 --quiet");
        ASSERT_EQ(r.code, 0) << r.output;
    }
    static void TearDownTestSuite() { delete dir_; }
    void SetUp() override {
        if (kTsan) GTEST_SKIP() << "LD_PRELOAD fault injection is not run under ThreadSanitizer (no threads here)";
    }
    static std::string straight() { return *dir_ + "/straight.h5"; }
    static std::string* dir_;
};
std::string* Crash::dir_ = nullptr;

// Resumes `file` to the end and compares it with the straight run; "" when equal. A file
// killed after it was finished (while the process closed it) has nothing to resume.
std::string resumeAndCompare(const std::string& file, const std::string& straight) {
    const auto r = test::runCommand(kGs + " resume " + file + " --quiet");
    const bool finished = r.code == 2 && r.output.find("already reached its stop condition") != std::string::npos;
    if (r.code != 0 && !finished) return fmt::format("resume exited {}: {}", r.code, r.output);
    const auto diffs = test::runFileDifferences(straight, file);
    std::string out;
    for (const auto& d : diffs) out += d + "\n";
    return out;
}

TEST_F(Crash, KilledAtAnyMomentAndResumedEqualsTheStraightRun) {
    const Calibration cal = calibrate(*dir_);
    ASSERT_GT(cal.writes, 1000);
    ASSERT_GE(cal.points.at("checkpoint-begin"), 4);
    ASSERT_GE(cal.points.at("snapshot-begin"), 3);
    const long ck_len = cal.first_len.at("checkpoint"), snap_len = cal.first_len.at("snapshot");
    ASSERT_GT(ck_len, 3);
    ASSERT_GT(snap_len, 3);

    const char* env = std::getenv("GS_FAULT_MOMENTS");
    const int moments = env ? std::max(8, std::atoi(env)) : kAsan ? 16 : 40; // ASan: ~3x slower
    // Half the moments spread evenly over the run's writes, the rest at every kind of
    // offset inside checkpoint and snapshot writes (first and later ones).
    std::vector<std::string> faults;
    const int uniform = moments / 2;
    for (int i = 0; i < uniform; ++i)
        faults.push_back(fmt::format("GS_FAULT_KILL_AT={}", 1 + (cal.writes - 1) * (2 * i + 1) / (2 * uniform)));
    faults.push_back(fmt::format("GS_FAULT_KILL_AT={}", cal.writes - 1)); // while the finished file is closed
    const int ck_count = cal.points.at("checkpoint-begin"), snap_count = cal.points.at("snapshot-begin");
    for (int i = 0; static_cast<int>(faults.size()) < moments; ++i) {
        const bool ck = i % 3 != 2;
        const int nth = 1 + (i * 7) % (ck ? std::min(ck_count, 6) : snap_count);
        const long len = ck ? ck_len : snap_len;
        const long offset = (i * 5) % (len + 2); // 0 .. len + 1: at the begin point up to just past the end
        faults.push_back(fmt::format("GS_FAULT_POINT={}-begin:{}:{}", ck ? "checkpoint" : "snapshot", nth, offset));
    }

    int killed = 0, equal = 0, before_first_checkpoint = 0;
    for (std::size_t k = 0; k < faults.size(); ++k) {
        const std::string file = fmt::format("{}/kill{}.h5", *dir_, k);
        const auto r = test::runCommand(kPreload + " " + faults[k] + " " + kGs + " run " + kScene + " -o " + file +
                                        " --quiet --checkpoint-every 0.02");
        if (r.code == 0) { // the fault came after the end
            EXPECT_TRUE(test::runFileDifferences(straight(), file).empty()) << faults[k];
            continue;
        }
        ++killed;
        EXPECT_NE(r.code, 2) << faults[k] << ": " << r.output;
        const auto info = test::runCommand(kGs + " info " + file);
        EXPECT_EQ(info.code, 0) << faults[k] << ": info on the killed file: " << info.output;
        h5::Handle f = h5::openFile(file, false);
        bool has_checkpoint = true;
        try {
            newestCheckpoint(f);
        } catch (const h5::H5Error&) {
            has_checkpoint = false;
        }
        f.reset();
        if (!has_checkpoint) { // killed before the first checkpoint was whole: resume says so
            const auto res = test::runCommand(kGs + " resume " + file + " --quiet");
            EXPECT_EQ(res.code, 2) << res.output;
            EXPECT_NE(res.output.find("holds no complete checkpoint"), std::string::npos) << res.output;
            ++before_first_checkpoint;
            continue;
        }
        const std::string diff = resumeAndCompare(file, straight());
        EXPECT_EQ(diff, "") << faults[k];
        if (diff.empty()) ++equal;
        fs::remove(file);
    }
    std::printf("fault sweep: %zu moments, %d killed, %d resumed equal to the straight run, %d before the first "
                "checkpoint\n",
                faults.size(), killed, equal, before_first_checkpoint);
    EXPECT_GE(killed, moments * 3 / 4);
}

TEST_F(Crash, KilledAgainDuringResumeStillEqualsTheStraightRun) {
    for (int k = 0; k < 3; ++k) {
        const std::string file = fmt::format("{}/twice{}.h5", *dir_, k);
        auto r = test::runCommand(kPreload + " GS_FAULT_POINT=checkpoint-begin:" + std::to_string(3 + k) + ":" +
                                  std::to_string(2 + 3 * k) + " " + kGs + " run " + kScene + " -o " + file +
                                  " --quiet --checkpoint-every 0.02");
        ASSERT_NE(r.code, 0);
        // The resume is killed too: while it cuts the file back (first writes) or later.
        r = test::runCommand(kPreload + " GS_FAULT_KILL_AT=" + std::to_string(1 + 400 * k) + " " + kGs + " resume " +
                             file + " --quiet --checkpoint-every 0.02");
        ASSERT_NE(r.code, 0) << r.output;
        EXPECT_EQ(resumeAndCompare(file, straight()), "");
    }
}

TEST_F(Crash, ByKillDashNineAfterAWhileAsAUserWould) {
    for (int k = 0; k < 3; ++k) {
        const std::string file = fmt::format("{}/user{}.h5", *dir_, k);
        const std::string sleep = fmt::format("0.{}", 15 + 20 * k);
        const auto r = test::runCommand("sh -c '" + kGs + " run " + kScene + " -o " + file +
                                        " --quiet --checkpoint-every 0.05 & pid=$!; sleep " + sleep +
                                        "; kill -9 $pid; wait $pid; echo exit=$?'");
        if (r.output.find("exit=0") != std::string::npos) continue; // finished first on a fast machine
        if (!fs::exists(file)) continue; // killed before it created the file, on a loaded machine
        const std::string diff = resumeAndCompare(file, straight());
        if (diff.find("no complete checkpoint") != std::string::npos) continue; // killed before the first one
        EXPECT_EQ(diff, "") << "killed after " << sleep << " s";
    }
}

TEST_F(Crash, AFullDiskStopsTheRunWithExitOneAndResumeFinishesItLater) {
    const Calibration cal = calibrate(*dir_);
    for (int k = 0; k < 4; ++k) {
        const long at = cal.writes * (2 * k + 1) / 8;
        const std::string file = fmt::format("{}/full{}.h5", *dir_, k);
        const auto r = test::runCommand(kPreload + " GS_FAULT_ENOSPC_AT=" + std::to_string(at) + " " + kGs + " run " +
                                        kScene + " -o " + file + " --quiet --checkpoint-every 0.02");
        if (r.code == 0) continue; // the file never grew after that write
        EXPECT_EQ(r.code, 1) << r.output;
        EXPECT_NE(r.output.find(file), std::string::npos) << r.output;
        EXPECT_NE(r.output.find("No space left on device"), std::string::npos) << r.output;
        EXPECT_NE(r.output.find("grainscope resume"), std::string::npos) << r.output;
        const auto info = test::runCommand(kGs + " info " + file);
        EXPECT_EQ(info.code, 0) << info.output;
        EXPECT_EQ(resumeAndCompare(file, straight()), "") << "disk full at write " << at;
    }
}

// Stopped after the run's last checkpoint (at its end), while the segment's totals and the
// catalogue are written (a full disk found there, as a CI run did, or a kill): resume finds
// the run at its end, and the snapshot of the stop keeps its mark (layout::snapshot::kStop)
// when it is written again. With checkpoints only at the start and the end the writes are
// the same in every run, so the moment is the same on any machine.
TEST_F(Crash, StoppedAfterTheLastCheckpointItResumesToTheSameFile) {
    const Calibration cal = calibrate(*dir_, "1e6");
    ASSERT_EQ(cal.points.at("checkpoint-end"), 2);
    const long end = cal.last.at("checkpoint-end");
    ASSERT_GT(cal.writes, end + 1);
    for (long at : {end + 1, (end + cal.writes) / 2}) {
        const std::string file = fmt::format("{}/afterlast{}.h5", *dir_, at);
        const auto r = test::runCommand(kPreload + " GS_FAULT_KILL_AT=" + std::to_string(at) + " " + kGs + " run " +
                                        kScene + " -o " + file + " --quiet --checkpoint-every 1e6");
        EXPECT_NE(r.code, 0) << r.output;
        EXPECT_EQ(resumeAndCompare(file, straight()), "") << "killed at write " << at;
    }
}

TEST_F(Crash, ASecondWriterIsRefusedWhileReadersGoOn) {
    const std::string file = *dir_ + "/busy.h5";
    // A long run in the background; its process holds the lock until it is stopped.
    const std::string pidfile = *dir_ + "/busy.pid";
    ASSERT_EQ(std::system(("sh -c '" + kGs + " run " + test::sourceDir() + "/scenes/biaxial_small.toml -o " + file +
                           " --quiet >/dev/null 2>&1 & echo $! > " + pidfile + "'")
                              .c_str()),
              0);
    std::string pid;
    std::ifstream(pidfile) >> pid;
    for (int i = 0; i < 100 && test::runCommand(kGs + " info " + file).code != 0; ++i) usleep(50000);
    auto r = test::runCommand(kGs + " resume " + file);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("another process is writing"), std::string::npos) << r.output;
    r = test::runCommand(kGs + " run " + kScene + " -o " + file + " --force --quiet");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("another process is writing"), std::string::npos) << r.output;
    r = test::runCommand(kGs + " info " + file);
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("biaxial_small"), std::string::npos) << r.output;
    std::system(("kill -INT " + pid).c_str());
    for (int i = 0; i < 200 && std::system(("kill -0 " + pid + " 2>/dev/null").c_str()) == 0; ++i) usleep(50000);
    // Once it has stopped, the file is free again (resumed a little past its checkpoint,
    // wherever the interrupt found it on a loaded machine).
    r = test::runCommand(kGs + " info " + file + " --json");
    const auto at = r.output.find("\"t_checkpoint\": ");
    ASSERT_NE(at, std::string::npos) << r.output;
    const double t_checkpoint = std::stod(r.output.substr(at + 16));
    r = test::runCommand(kGs + " resume " + file + " --until " + std::to_string(t_checkpoint + 0.02) + " --quiet");
    EXPECT_EQ(r.code, 0) << r.output;
}

// A real full filesystem: a tmpfs too small for the run, then made larger. Needs the right
// to mount (root); skipped otherwise.
TEST_F(Crash, ARealFullTmpfsThenMoreRoom) {
    const std::string mnt = *dir_ + "/small_fs";
    fs::create_directories(mnt);
    if (geteuid() != 0 || mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=700k") != 0)
        GTEST_SKIP() << "cannot mount a tmpfs here (needs root)";
    const std::string file = mnt + "/run.h5";
    const auto r = test::runCommand(kGs + " run " + kScene + " -o " + file + " --quiet --checkpoint-every 0.02");
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find("No space left on device"), std::string::npos) << r.output;
    EXPECT_EQ(test::runCommand(kGs + " info " + file).code, 0);
    ASSERT_EQ(mount("tmpfs", mnt.c_str(), "tmpfs", MS_REMOUNT, "size=16m"), 0);
    EXPECT_EQ(resumeAndCompare(file, straight()), "");
    umount(mnt.c_str());
}

} // namespace
} // namespace gs
