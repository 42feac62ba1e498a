// `grainscope tradeoff`: a tiny matrix (the quick study restricted to two settings and two
// seeds) writes its csv, table and figures with a row per setting, and a rerun resumes
// without running a finished case again.
#include "helpers.h"

#include "studies/case_runner.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace gs {
namespace {

namespace fs = std::filesystem;

std::string slurp(const std::string& path) {
    std::ifstream f(path);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
}

int countLines(const std::string& text) { return static_cast<int>(std::count(text.begin(), text.end(), '\n')); }

TEST(Tradeoff, TinyMatrixWritesItsReportAndResumes) {
    const std::string dir = test::scratchDir("tradeoff");
    const std::string cmd = test::grainscope() + " tradeoff --quick --seeds 2 --settings spc_10 --scenes " +
                            test::sourceDir() + "/scenes -o " + dir;
    auto r = test::runCommand(cmd);
    ASSERT_EQ(r.code, 0) << r.output;
    // The cases: pair, gas and LAMMPS for each of the 2 settings, one preparation and two
    // loadings per seed.
    EXPECT_NE(r.output.find("12 cases, 0 already finished"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("[12/12]"), std::string::npos) << r.output;
    int cases = 0;
    for (const auto& e : fs::directory_iterator(dir + "/cases")) cases += e.path().extension() == ".json";
    EXPECT_EQ(cases, 12);

    const std::string csv = slurp(dir + "/tradeoff.csv");
    EXPECT_EQ(countLines(csv), 3) << csv; // header, reference, spc_10
    EXPECT_EQ(csv.rfind("setting,knob,value,n,seeds,cpu_load_s", 0), 0u) << csv;
    EXPECT_NE(csv.find("\nreference,reference,"), std::string::npos) << csv;
    EXPECT_NE(csv.find("\nspc_10,integrator.steps_per_contact,\"10\","), std::string::npos) << csv;

    const std::string md = slurp(dir + "/tradeoff.md");
    EXPECT_NE(md.find("12 of 12 cases finished"), std::string::npos) << md;
    EXPECT_NE(md.find("| **reference** | 2/2 |"), std::string::npos) << md;
    EXPECT_NE(md.find("| `integrator.steps_per_contact` = 10 | 2/2 |"), std::string::npos) << md;
    for (const char* f : {"/pareto.png", "/pareto.svg"}) {
        ASSERT_TRUE(fs::exists(dir + f)) << f;
        EXPECT_GT(fs::file_size(dir + f), 1000u) << f;
    }
    EXPECT_EQ(slurp(dir + "/pareto.png").substr(1, 3), "PNG");
    EXPECT_NE(slurp(dir + "/pareto.svg").find("<svg"), std::string::npos);

    // A rerun finds every case finished and runs none (the result files stay untouched).
    std::map<std::string, fs::file_time_type> before;
    for (const auto& e : fs::directory_iterator(dir + "/cases")) before[e.path().string()] = fs::last_write_time(e.path());
    r = test::runCommand(cmd);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("12 cases, 12 already finished"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("[1/12]"), std::string::npos) << r.output;
    for (const auto& [path, t] : before) EXPECT_EQ(fs::last_write_time(path), t) << path;

    // A case whose result is removed is run again, and only that one.
    fs::remove(dir + "/cases/load-spc_10-s2.json");
    r = test::runCommand(cmd);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("12 cases, 11 already finished"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("load-spc_10-s2"), std::string::npos) << r.output;
    EXPECT_TRUE(fs::exists(dir + "/cases/load-spc_10-s2.json"));

    // Results copied without the run files: a loading still to run brings its preparation back.
    fs::remove(dir + "/cases/load-spc_10-s1.json");
    fs::remove(dir + "/runs/prep-dynamic-n256-s1.h5");
    r = test::runCommand(cmd);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("12 cases, 10 already finished"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("prep-dynamic-n256-s1         ok"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("load-spc_10-s1               ok"), std::string::npos) << r.output;
}

// The same matrix under `mpirun -n 2` (the studies' case runner hands the cases to both ranks):
// every case finishes, the report is written, and a rerun under MPI runs none.
TEST(Tradeoff, RunsOnTheRanksOfAnMpiJob) {
    if (!studies::builtWithMpi() || test::runCommand("command -v mpirun").code != 0)
        GTEST_SKIP() << "no MPI in this build (or no mpirun)";
    const std::string dir = test::scratchDir("tradeoff-mpi");
    const std::string cmd = "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun -n 2 --oversubscribe --mca "
                            "btl self,vader " + test::grainscope() + " tradeoff --quick --seeds 2 --jobs 1 --settings "
                            "spc_10 --scenes " + test::sourceDir() + "/scenes -o " + dir;
    auto r = test::runCommand(cmd);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("12 cases, 0 already finished in " + dir + "; 1 at a time on each of 2 ranks"),
              std::string::npos) << r.output;
    EXPECT_NE(r.output.find("[12/12]"), std::string::npos) << r.output;
    EXPECT_NE(slurp(dir + "/tradeoff.md").find("12 of 12 cases finished"), std::string::npos);
    r = test::runCommand(cmd);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("12 cases, 12 already finished"), std::string::npos) << r.output;
}

// The full study's matrix (--list runs nothing): five seeds of each biaxial setting but two of
// the finer steps (2 and 4 times the reference's cost) and three and one of the larger N, which
// are varied about FIRE and load.alpha x16 (the reference protocol at N = 16384 takes hours).
TEST(Tradeoff, FullMatrixSeedsAndTheNKnob) {
    auto r = test::runCommand(test::grainscope() + " tradeoff --list -o " + test::scratchDir("tradeoff-list") +
                              " --scenes " + test::sourceDir() + "/scenes");
    ASSERT_EQ(r.code, 0) << r.output;
    const std::string& out = r.output;
    EXPECT_NE(out.find("109 cases, 16 settings"), std::string::npos) << out;
    auto has = [&](const std::string& line) { return out.find(line + "\n") != std::string::npos || out.find(line + " (") != std::string::npos; };
    EXPECT_TRUE(has("load-reference-s5"));
    EXPECT_TRUE(has("load-float-s5"));
    EXPECT_TRUE(has("load-spc_200-s2"));
    EXPECT_FALSE(has("load-spc_200-s3"));
    EXPECT_FALSE(has("load-spc_100-s3"));
    EXPECT_TRUE(has("load-n_1024-s5 (after prep-fire-n1024-s5)"));
    EXPECT_TRUE(has("load-n_4096-s3 (after prep-fire-n4096-s3)"));
    EXPECT_FALSE(has("load-n_4096-s4"));
    EXPECT_TRUE(has("load-n_16384-s1 (after prep-fire-n16384-s1)"));
    EXPECT_FALSE(has("load-n_16384-s2"));
    EXPECT_EQ(out.find("prep-dynamic-n4096"), std::string::npos) << out;
}

TEST(Tradeoff, BadOptionsAreUsageErrors) {
    auto r = test::runCommand(test::grainscope() + " tradeoff --quick --settings spc_7 --list --scenes " + test::sourceDir() + "/scenes");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("--settings spc_7: no such setting; the settings are reference spc_5"), std::string::npos)
        << r.output;
    r = test::runCommand(test::grainscope() + " tradeoff --quick --jobs 0 -o /tmp/x");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("--jobs 0: must be at least 1"), std::string::npos) << r.output;
}

} // namespace
} // namespace gs
