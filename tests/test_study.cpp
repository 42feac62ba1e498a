// `grainscope study`: a small study of biaxial_tiny seeds gives, case by case, the same run
// files bit for bit as the single runs, here and under `mpirun -n 3`; finished cases are not
// run again; killed (the coordinator, a case's process, everything at once; under MPI the whole
// job) and started again it completes with the same results; a numerical failure is recorded
// and the study goes on; bad study files are refused naming the key. Plus the statistics.
#include "helpers.h"
#include "run_compare.h"

#include "runfile/study_file.h"
#include "studies/case_runner.h"
#include "studies/study.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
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

void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

std::string tinyScene() { return test::sourceDir() + "/scenes/biaxial_tiny.toml"; }

// A study of biaxial_tiny: `sweep` and `extra` are TOML tables of its cases.
std::string studyFile(const std::string& dir, const std::string& sweep, const std::string& extra = "") {
    const std::string path = dir + "/study.toml";
    write(path, "[study]\nname = \"t\"\nscene = \"" + tinyScene() +
                    "\"\nthreads = 1\nset = [\"output.snapshot_interval=5.0\"]\n\n" + sweep + "\n" + extra);
    return path;
}

// The single run of a case, as `grainscope run` with the study's overrides.
std::string singleRun(const std::string& dir, const std::string& id, const std::string& sets) {
    fs::create_directories(dir);
    const std::string out = dir + "/" + id + ".h5";
    const auto r = test::runCommand(test::grainscope() + " run " + tinyScene() +
                                    " --set output.snapshot_interval=5.0 --set integrator.threads=1 " + sets + " -o " +
                                    out + " -q");
    EXPECT_EQ(r.code, 0) << r.output;
    return out;
}

// The differences of two run files in what a run computes: every row, event, the final
// checkpoint (snapshots left out: a case interrupted by a signal holds the snapshot of its stop).
std::vector<std::string> resultDifferences(const std::string& a, const std::string& b) {
    std::vector<std::string> out;
    for (const auto& d : test::runFileDifferences(a, b))
        if (d.rfind("/snapshots", 0) != 0 && d.find("snapshots only in") == std::string::npos) out.push_back(d);
    return out;
}

bool haveMpi() {
    if (!studies::builtWithMpi()) return false;
    return test::runCommand("command -v mpirun").code == 0;
}

std::string mpirun(int n) {
    return "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1 mpirun -n " +
           std::to_string(n) + " --oversubscribe --mca btl self,vader ";
}

double summaryOf(const StudyData& d, const std::string& name, std::size_t row) {
    const StudyColumn* c = d.summaryColumn(name);
    return c ? c->values.at(row) : NAN;
}

// The cases of scenes/study_tiny.toml, as the --set of their single runs.
const std::map<std::string, std::string> kTinyCases = {
    {"n128-seed1", "--set packing.n=128 --set scene.seed=1"}, {"n128-seed2", "--set packing.n=128 --set scene.seed=2"},
    {"n128-seed3", "--set packing.n=128 --set scene.seed=3"}, {"n256-seed1", "--set packing.n=256 --set scene.seed=1"},
    {"n256-seed2", "--set packing.n=256 --set scene.seed=2"}, {"n256-seed3", "--set packing.n=256 --set scene.seed=3"},
    {"n160-seed9", "--set packing.n=160 --set scene.seed=9"},
};

TEST(Study, EveryCaseIsItsSingleRunBitForBitHereAndUnderMpi) {
    const std::string dir = test::scratchDir("study-equal");
    const std::string study = test::sourceDir() + "/scenes/study_tiny.toml";
    auto r = test::runCommand(test::grainscope() + " study " + study + " -o " + dir + "/local");
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("7 cases in"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("7 of 7 cases done, 0 failed"), std::string::npos) << r.output;
    for (const auto& [id, sets] : kTinyCases) {
        const std::string single = singleRun(dir + "/single", id, sets);
        EXPECT_EQ(test::runFileDifferences(dir + "/local/" + id + ".h5", single), std::vector<std::string>{}) << id;
    }
    // study.h5: a row per case, its summary that of `info --json`.
    const StudyData d = readStudyFile(dir + "/local/study.h5");
    ASSERT_EQ(d.text("id")->values.size(), 7u);
    EXPECT_EQ(d.axes, (std::vector<std::string>{"packing.n", "scene.seed"}));
    for (std::size_t k = 0; k < 7; ++k) {
        const std::string id = d.text("id")->values[k];
        EXPECT_EQ(d.text("status")->values[k], "done") << id;
        const auto info = nlohmann::json::parse(
            test::runCommand(test::grainscope() + " info --json " + dir + "/local/" + id + ".h5").output);
        EXPECT_EQ(summaryOf(d, "failure_f_over_f0", k), info["failure_f_over_f0"].get<double>()) << id;
        EXPECT_EQ(summaryOf(d, "sliding_max", k), info["sliding_max"].get<double>()) << id;
        EXPECT_EQ(summaryOf(d, "sliding_max_per_disk", k), info["sliding_max"].get<double>() / info["n"].get<double>());
        EXPECT_EQ(summaryOf(d, "precursors", k), double(info["precursors"].size())) << id;
        EXPECT_EQ(d.param("packing.n")->values[k], info["n"].get<double>()) << id;
    }
    // The pooled precursors: every case's table, each row naming its case.
    std::size_t pooled = 0;
    for (std::size_t k = 0; k < 7; ++k) pooled += static_cast<std::size_t>(summaryOf(d, "precursors", k));
    ASSERT_FALSE(d.events.empty());
    EXPECT_EQ(d.events.front().name, "case");
    EXPECT_EQ(d.events.front().values.size(), pooled);
    const std::string csv = slurp(dir + "/local/study.csv");
    EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 8) << csv;
    EXPECT_NE(slurp(dir + "/local/study.md").find("| n = 128 | 3 of 3 |"), std::string::npos)
        << slurp(dir + "/local/study.md");

    // Started again: nothing runs, nothing is written but the results.
    std::map<std::string, fs::file_time_type> before;
    for (const auto& [id, sets] : kTinyCases) before[id] = fs::last_write_time(dir + "/local/" + id + ".h5");
    r = test::runCommand(test::grainscope() + " study " + study + " -o " + dir + "/local");
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("7 done, 0 failed, 0 to run"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("start "), std::string::npos) << r.output;
    for (const auto& [id, t] : before) EXPECT_EQ(fs::last_write_time(dir + "/local/" + id + ".h5"), t) << id;

    // The ensemble figures draw from study.h5.
    r = test::runCommand(test::grainscope() + " plot " + dir + "/local/study.h5 --figure ensemble-failure -o " + dir +
                         "/f.png");
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(slurp(dir + "/f.png").substr(1, 3), "PNG");
    // A count's axis starts at 0 (the margin below the data would put it at a negative count).
    r = test::runCommand(test::grainscope() + " plot " + dir +
                         "/local/study.h5 --figure ensemble-precursors_before_failure -o " + dir + "/c.svg");
    ASSERT_EQ(r.code, 0) << r.output;
    const std::string svg = slurp(dir + "/c.svg");
    EXPECT_NE(svg.find("> 0</tspan>"), std::string::npos) << "no tick at 0";
    EXPECT_EQ(svg.find("> -"), std::string::npos) << "a negative tick label";
    r = test::runCommand(test::grainscope() + " plot " + dir + "/local/study.h5 --figure event-sizes -o " + dir +
                         "/e.png");
    EXPECT_EQ(r.code, pooled >= 2 ? 0 : 2) << r.output;

    if (!haveMpi()) GTEST_SKIP() << "no MPI in this build (or no mpirun): the local half passed";
    r = test::runCommand(mpirun(3) + test::grainscope() + " study " + study + " -o " + dir + "/mpi");
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("on 3 ranks"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("on rank 1"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("on rank 2"), std::string::npos) << r.output;
    for (const auto& [id, sets] : kTinyCases)
        EXPECT_EQ(test::runFileDifferences(dir + "/mpi/" + id + ".h5", dir + "/single/" + id + ".h5"),
                  std::vector<std::string>{})
            << id;
}

// Starts a study in the background, waits until its cases' run files exist and a moment
// more, then runs `kill` (a shell command; $S is the study's pid) and waits for it to end.
test::CommandResult killedStudy(const std::string& launch, const std::string& dir, const std::string& kill) {
    const std::string sh = "(" + launch + " > " + dir + "/killed.log 2>&1 & S=$!; i=0; "
                           "while [ ! -e " + dir + "/n512-seed1.h5 ] || [ ! -e " + dir + "/n512-seed2.h5 ]; do "
                           "sleep 0.05; i=$((i+1)); [ $i -gt 1200 ] && break; done; sleep 1.2; " + kill +
                           "; wait $S; echo exit=$?; i=0; "
                           // the cases' processes end too (a SIGINT from their dead parent)
                           "while pgrep -f '^" + test::grainscope() + " .*" + dir + "/n512' > /dev/null; do sleep 0.05; i=$((i+1)); [ $i -gt 600 ] && break; done)";
    return test::runCommand(sh);
}

TEST(Study, KilledAnyWayAndStartedAgainItCompletesWithTheSameResults) {
    const std::string dir = test::scratchDir("study-kill");
    const std::string study = studyFile(dir, "[[sweep]]\npacking.n = 512\nscene.seed = [1, 2]\n");
    const std::string single = dir + "/single";
    for (int s : {1, 2})
        singleRun(single, "n512-seed" + std::to_string(s), "--set packing.n=512 --set scene.seed=" + std::to_string(s));
    struct Way {
        const char* name;
        std::string kill;
    };
    const std::vector<Way> ways = {
        {"the coordinator (SIGKILL)", test::grainscope() + " study " + study + " -o " + dir + "/coord1 > " + dir +
                                          "/coord1/second.log 2>&1; kill -KILL $S"},
        {"a case's process (SIGKILL)", "pkill -KILL -f '^" + test::grainscope() + " run .*-o " + dir + "/coord2/n512-seed2.h5'"},
        {"everything at once (SIGKILL)", "pkill -KILL -f '^" + test::grainscope() + " .*" + dir + "/coord3'"},
    };
    int k = 0;
    for (const Way& w : ways) {
        const std::string out = dir + "/coord" + std::to_string(++k);
        fs::create_directories(out);
        std::string kill = w.kill;
        const auto r = killedStudy(test::grainscope() + " study " + study + " -o " + out, out, kill);
        EXPECT_EQ(r.output.find("exit=0"), std::string::npos) << w.name << ": the study was not stopped\n"
                                                              << r.output << slurp(out + "/killed.log");
        const auto again = test::runCommand(test::grainscope() + " study " + study + " -o " + out);
        ASSERT_EQ(again.code, 0) << w.name << "\n" << again.output;
        EXPECT_NE(again.output.find("2 of 2 cases done"), std::string::npos) << w.name << "\n" << again.output;
        for (int s : {1, 2}) {
            const std::string id = "n512-seed" + std::to_string(s);
            EXPECT_EQ(resultDifferences(out + "/" + id + ".h5", single + "/" + id + ".h5"), std::vector<std::string>{})
                << w.name << ": " << id << "\n" << slurp(out + "/killed.log") << again.output;
        }
    }
    // A second study in the same directory is refused while the first runs.
    EXPECT_NE(slurp(dir + "/coord1/second.log").find("another `grainscope study` is running in this directory"),
              std::string::npos)
        << slurp(dir + "/coord1/second.log");
    // A case's process killed: the study says so and how it goes on.
    EXPECT_NE(slurp(dir + "/coord2/killed.log").find("killed by signal 9: the study's next start resumes it"),
              std::string::npos)
        << slurp(dir + "/coord2/killed.log");

    if (!haveMpi()) GTEST_SKIP() << "no MPI in this build (or no mpirun): the local ways passed";
    // Under MPI: the whole job (mpirun and every rank), one worker rank alone (rank 1's study
    // process, found by its environment; mpirun then ends the job), and mpirun interrupted.
    const std::string ranks = "pgrep -f '^" + test::grainscope() + " study .*-o " + dir + "/mpi";
    const std::vector<Way> mpi_ways = {
        {"the MPI job (SIGKILL)", "pkill -KILL -f '^(mpirun|" + test::grainscope() + ") .*" + dir + "/mpi1'"},
        {"a worker rank (SIGKILL)", "for p in $(" + ranks + "2$'); do tr '\\0' '\\n' < /proc/$p/environ | "
                                    "grep -qx OMPI_COMM_WORLD_RANK=1 && kill -KILL $p; done"},
        // What Slurm's --signal=B:INT sends (docs/study.sbatch): the cases checkpoint and say so.
        {"mpirun interrupted (SIGINT)", "kill -INT $S"},
    };
    k = 0;
    for (const Way& w : mpi_ways) {
        const std::string out = dir + "/mpi" + std::to_string(++k);
        fs::create_directories(out);
        const auto r = killedStudy(mpirun(3) + test::grainscope() + " study " + study + " -o " + out, out, w.kill);
        EXPECT_EQ(r.output.find("exit=0"), std::string::npos) << w.name << ": the job was not stopped\n"
                                                              << r.output << slurp(out + "/killed.log");
        if (k == 3)
            EXPECT_NE(slurp(out + "/killed.log").find("interrupted (checkpointed): the study's next start resumes it"),
                      std::string::npos)
                << slurp(out + "/killed.log");
        const auto again = test::runCommand(mpirun(2) + test::grainscope() + " study " + study + " -o " + out);
        ASSERT_EQ(again.code, 0) << w.name << "\n" << again.output;
        EXPECT_NE(again.output.find("2 of 2 cases done"), std::string::npos) << w.name << "\n" << again.output;
        for (int s : {1, 2}) {
            const std::string id = "n512-seed" + std::to_string(s);
            EXPECT_EQ(resultDifferences(out + "/" + id + ".h5", single + "/" + id + ".h5"), std::vector<std::string>{})
                << "MPI, " << w.name << ": " << id << "\n" << slurp(out + "/killed.log") << again.output;
        }
    }
}

TEST(Study, ANumericalFailureIsRecordedAndTheStudyFinishes) {
    const std::string dir = test::scratchDir("study-fail");
    const std::string study = studyFile(dir, "[[sweep]]\npacking.n = 128\nscene.seed = [1, 2]\n",
                                        "[[case]]\npacking.n = 128\nscene.seed = 3\nchecks.max_overlap = 0.001\n");
    auto r = test::runCommand(test::grainscope() + " study " + study + " -o " + dir + "/s");
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("2 of 3 cases done, 1 failed"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("FAILED n128-seed3-max_overlap0.001"), std::string::npos) << r.output;
    const StudyData d = readStudyFile(dir + "/s/study.h5");
    const auto& ids = d.text("id")->values;
    const auto it = std::find(ids.begin(), ids.end(), "n128-seed3-max_overlap0.001");
    ASSERT_NE(it, ids.end());
    const std::size_t row = static_cast<std::size_t>(it - ids.begin());
    EXPECT_EQ(d.text("status")->values[row], "failed");
    EXPECT_NE(d.text("message")->values[row].find("numerical failure at step"), std::string::npos)
        << d.text("message")->values[row];
    EXPECT_NE(d.text("message")->values[row].find("beyond checks.max_overlap = 0.001"), std::string::npos);
    // Started again, the failed case stays failed and is not run; --retry-failed runs it anew.
    r = test::runCommand(test::grainscope() + " study " + study + " -o " + dir + "/s");
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("2 done, 1 failed, 0 to run"), std::string::npos) << r.output;
    r = test::runCommand(test::grainscope() + " study " + study + " -o " + dir + "/s --retry-failed");
    EXPECT_NE(r.output.find("1 to run"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("FAILED n128-seed3"), std::string::npos) << r.output;
}

// A case is named by its values' shortest text that reads back the same, and the same text
// goes to its `run --set` (toml++ alone writes 0.0064 as 0.0064000000000000003).
TEST(Study, CasesAreNamedByTheShortestTextOfTheirValues) {
    const std::string dir = test::scratchDir("study-names");
    const std::string study = studyFile(dir, "[[sweep]]\nload.alpha = [6.4e-3, 1.0, 2.5e-7]\nscene.seed = 1\n");
    const auto r = test::runCommand(test::grainscope() + " study " + study + " -o " + dir + "/s --list");
    ASSERT_EQ(r.code, 0) << r.output;
    for (const char* id : {"alpha0.0064-seed1 ", "alpha1.0-seed1 ", "alpha2.5e-07-seed1 "})
        EXPECT_NE(r.output.find(id), std::string::npos) << id << "\n" << r.output;
    EXPECT_EQ(r.output.find("00000"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("3 cases: 3 to run"), std::string::npos) << r.output;
}

// One axis besides the seed: study.md compares each value with the base scene's, paired by
// seed, and its numbers are the differences of the cases' own summaries.
TEST(Study, AnAxisBesidesTheSeedIsComparedPairedBySeed) {
    const std::string dir = test::scratchDir("study-paired");
    const std::string study = studyFile(dir, "[[sweep]]\npacking.n = 128\nload.alpha = [0.4, 0.2]\nscene.seed = [1, 2]\n");
    const auto r = test::runCommand(test::grainscope() + " study " + study + " -o " + dir + "/s -q");
    ASSERT_EQ(r.code, 0) << r.output;
    const std::string md = slurp(dir + "/s/study.md");
    EXPECT_NE(md.find("## Paired by seed, against load.alpha = 0.2, the base scene's"), std::string::npos) << md;
    const StudyData d = readStudyFile(dir + "/s/study.h5");
    const auto& ids = d.text("id")->values;
    auto at = [&](const std::string& id) {
        const auto k = static_cast<std::size_t>(std::find(ids.begin(), ids.end(), id) - ids.begin());
        return d.summaryColumn("failure_f_over_f0")->values.at(k);
    };
    const double d1 = at("alpha0.4-n128-seed1") - at("alpha0.2-n128-seed1");
    const double d2 = at("alpha0.4-n128-seed2") - at("alpha0.2-n128-seed2");
    const std::string row = fmt::format("| alpha = 0.4, n = 128 | {:+.3g} ± ", (d1 + d2) / 2);
    EXPECT_NE(md.find(row), std::string::npos) << row << "\n" << md;
    EXPECT_NE(md.find("(± "), std::string::npos);
    EXPECT_EQ(md.find("| alpha = 0.2, n = 128 | +"), std::string::npos) << "the reference is not compared with itself";
}

TEST(Study, BadStudyFilesAreRefusedNamingTheKey) {
    const std::string dir = test::scratchDir("study-bad");
    struct Bad {
        std::string text, says;
    };
    const std::string head = "[study]\nscene = \"" + tinyScene() + "\"\n";
    const std::vector<Bad> bad = {
        {"[[sweep]]\nscene.seed = [1]\n", "[study] is missing"},
        {"[study]\nscen = \"x.toml\"\n", "[study] scen: no such key; the keys are scene, name, threads, set"},
        {"[study]\nscene = \"nosuch.toml\"\n[[sweep]]\nscene.seed = [1]\n", "[study] scene = \"nosuch.toml\": there is no such file"},
        {head + "[[sweep]]\npacking.nn = [1, 2]\n", "[[sweep]] 1: packing.nn: there is no such scene key"},
        {head + "[[sweep]]\nscene.seed = { from = 5, to = 2 }\n", "scene.seed = { from = 5, to = 2 }: `to` is below `from`"},
        {head + "[[sweep]]\nscene.seed = { from = 1.5, to = 2 }\n", "scene.seed.from = 1.5: a range takes integers"},
        {head + "[[case]]\nscene.seed = [1, 2]\n", "[[case]] 1: scene.seed: a [[case]] gives one value of each key (2 given)"},
        {head + "[[sweep]]\npacking.n = [-5]\n", "case n-5: "},
        {head + "threads = 0\n[[sweep]]\nscene.seed = [1]\n", "[study] threads = 0: expected an integer 1 .. 256"},
        {head + "[[sweep]]\nintegrator.threads = [1, 2]\n", "integrator.threads: give the threads of every case as [study] threads"},
        {head + "[sweeps]\nscene.seed = [1]\n", "[sweeps]: not a part of a study file"},
        {head, "no case: give a [[sweep]]"},
        {head + "[collect]\nevent = true\n[[sweep]]\nscene.seed = [1]\n", "[collect] event: no such key"},
        {"[study\n", "TOML syntax error"},
    };
    int k = 0;
    for (const Bad& b : bad) {
        const std::string path = dir + "/bad" + std::to_string(++k) + ".toml";
        write(path, b.text);
        const auto r = test::runCommand(test::grainscope() + " study " + path + " -o " + dir + "/out" + std::to_string(k));
        EXPECT_EQ(r.code, 2) << b.text << "\n" << r.output;
        EXPECT_NE(r.output.find(path), std::string::npos) << "the message names the file\n" << r.output;
        EXPECT_NE(r.output.find(b.says), std::string::npos) << b.text << "\n" << r.output;
        EXPECT_FALSE(fs::exists(dir + "/out" + std::to_string(k) + "/logs")) << "nothing ran for a bad file";
    }
    // -o a file, --only an axis the study does not have, a case file made by another study.
    const std::string good = studyFile(dir, "[[sweep]]\npacking.n = 128\nscene.seed = [1]\n");
    write(dir + "/afile", "x");
    auto r = test::runCommand(test::grainscope() + " study " + good + " -o " + dir + "/afile");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("-o " + dir + "/afile: that is a file"), std::string::npos) << r.output;
    r = test::runCommand(test::grainscope() + " study " + good + " -o " + dir + "/o --only load.alpha=1");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("--only load.alpha=1: expected AXIS=V1,V2 with AXIS one of the study's axes: packing.n, "
                            "scene.seed"),
              std::string::npos)
        << r.output;
    fs::create_directories(dir + "/other");
    singleRun(dir + "/other", "n128-seed1", "--set packing.n=128 --set scene.seed=2"); // another seed under its name
    r = test::runCommand(test::grainscope() + " study " + good + " -o " + dir + "/other");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("n128-seed1.h5 holds another scene than case n128-seed1"), std::string::npos) << r.output;
}

TEST(StudyStats, MeanSdSeAndTheSpreadFit) {
    const study::Stat s = study::statOf({1, 2, 3, 4, NAN});
    EXPECT_EQ(s.n, 4);
    EXPECT_DOUBLE_EQ(s.mean, 2.5);
    EXPECT_DOUBLE_EQ(s.sd, std::sqrt(5.0 / 3.0));
    EXPECT_DOUBLE_EQ(s.se, std::sqrt(5.0 / 3.0) / 2.0);
    EXPECT_EQ(study::statOf({}).n, 0);
    EXPECT_TRUE(std::isnan(study::statOf({7}).sd));
    // sd = 3 N^-0.5 exactly: the fit gives it back with chi2 = 0.
    std::vector<double> n = {256, 1024, 4096};
    std::vector<study::Stat> st(3);
    for (int k = 0; k < 3; ++k) st[k].n = 8, st[k].sd = 3 * std::pow(n[k], -0.5);
    const study::SpreadFit f = study::fitSpread(n, st);
    EXPECT_EQ(f.points, 3);
    EXPECT_NEAR(f.exponent, -0.5, 1e-12);
    EXPECT_NEAR(f.prefactor, 3, 1e-9);
    EXPECT_NEAR(f.chi2_per_dof, 0, 1e-12);
    // Two points of n = 8 (weights 14 each) a factor 4 apart in N: var(b) = (1/14 + 1/14) / ln(4)^2.
    const study::SpreadFit two = study::fitSpread({256, 1024}, {st[0], st[1]});
    EXPECT_NEAR(two.exponent_se, std::sqrt(2.0 / 14.0) / std::log(4.0), 1e-12);
    EXPECT_TRUE(std::isnan(study::fitSpread({256}, {st[0]}).exponent));
}

// Paired by seed: each case minus the reference's case of the same seed; a case without a
// partner (seed 3 at alpha 2), a failed one and a NaN are left out.
TEST(StudyStats, PairedBySeedTakesTheDifferencesOfTheSameSeed) {
    StudyData d;
    d.axes = {"load.alpha", "scene.seed"};
    //                     alpha 1: seeds 1 2 3 | alpha 2: seeds 1 2 4 5 | alpha 4: seeds 1 2
    const std::vector<double> alpha = {1, 1, 1, 2, 2, 2, 2, 4, 4};
    const std::vector<double> seed = {1, 2, 3, 1, 2, 4, 5, 1, 2};
    const std::vector<double> fail = {2.0, 2.2, 2.4, 2.1, 2.5, 9.0, 9.0, 2.3, NAN};
    std::vector<std::string> ids, status;
    for (std::size_t k = 0; k < alpha.size(); ++k) ids.push_back(std::to_string(k)), status.push_back("done");
    status[6] = "failed";
    d.cases = {{"id", ids}, {"status", status}};
    d.params = {{"load.alpha", alpha}, {"scene.seed", seed}};
    d.summary = {{"failure_f_over_f0", fail}};
    const std::vector<study::Group> g = study::groupsOf(d);
    ASSERT_EQ(g.size(), 3u);
    EXPECT_EQ(g[1].label, "alpha = 2");
    const std::vector<study::Stat> p = study::pairedBySeed(d, g, 0, "failure_f_over_f0");
    ASSERT_EQ(p.size(), 3u);
    EXPECT_EQ(p[0].n, 3); // the reference against itself
    EXPECT_DOUBLE_EQ(p[0].mean, 0);
    EXPECT_EQ(p[1].n, 2); // seeds 1 and 2: +0.1 and +0.3 (seed 4 has no partner, seed 5 failed)
    EXPECT_NEAR(p[1].mean, 0.2, 1e-12);
    EXPECT_NEAR(p[1].sd, std::sqrt(0.02), 1e-12);
    EXPECT_NEAR(p[1].se, 0.1, 1e-12);
    EXPECT_EQ(p[2].n, 1); // seed 1 only: seed 2's value is NaN
    EXPECT_NEAR(p[2].mean, 0.3, 1e-12);
    EXPECT_EQ(study::pairedBySeed(d, g, 0, "no_such_summary")[1].n, 0);
}

} // namespace
} // namespace gs
