// The command line: exit codes, messages, interrupts, resume through the file.
#include "runfile/checkpoint.h"
#include "runfile/h5.h"
#include "helpers.h"
#include "runfile/version.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

namespace gs {
namespace {

std::string writeScene(const std::string& dir, const std::string& name, const std::string& text) {
    const std::string path = dir + "/" + name;
    std::ofstream(path) << text;
    return path;
}

const std::string kGs = test::grainscope();
std::string scene(const char* name) { return test::sourceDir() + "/scenes/" + name; }

TEST(Cli, BadScenesExitWithTwoAndNameTheKey) {
    const std::string dir = test::scratchDir("cli_bad");
    struct Case {
        const char* text;
        const char* key;
    } cases[] = {
        {"[scene]\ntype = \"biaxial\"\n[packing]\nn = -3\n", "[packing] n"},
        {"[scene]\ntype = \"biaxial\"\n[packing]\nn = 10\n[contact]\nfriction = 1\n", "[contact] friction"},
        {"[scene]\ntype = \"biaxial\"\n[packing]\nn = 10\n[integrator]\ndt = 0\n", "[integrator] dt"},
        {"[scene]\ntype = \"biaxial\"\n", "[packing] n"},
        {"[scene]\ntype = \"biaxial\"\n[packing]\nn = 10\nr_min = 0.2\nr_max = 0.1\n", "[packing] r_min"},
        {"[scene]\ntype = \"biaxial\"\n[packing]\nn = 10\n[contact]\nmu = -0.5\n", "[contact] mu"},
        {"[scene]\ntype = \"free\"\n[run]\nduration = 1.0\n[particles]\nx = [0.0, 1.0]\ny = [0.0]\nr = [0.1, 0.1]\n",
         "[particles] y"},
        {"[scene]\ntype = \"free\"\n[run]\nduration = 1.0\n[particles]\nx = [0.0, 0.1]\ny = [0.0, 0.0]\nr = [0.1, 0.1]\n",
         "overlap"},
        {"[scene]\ntype = \"biaxial\"\n[packing]\nn = 10\n[packing]\nn = 11\n", "syntax"},
        {"[scene]\ntype = \"biaxial\"\n[packing]\nn = 100000\nr_max = 0.05\n", "without overlap"},
    };
    int k = 0;
    for (const Case& c : cases) {
        const std::string path = writeScene(dir, "bad" + std::to_string(k++) + ".toml", c.text);
        const auto r = test::runCommand(kGs + " run " + path + " -o " + dir + "/out.h5 --quiet");
        EXPECT_EQ(r.code, 2) << r.output;
        EXPECT_NE(r.output.find(c.key), std::string::npos) << r.output;
        EXPECT_NE(r.output.find(path), std::string::npos) << r.output;
    }
    const auto r = test::runCommand(kGs + " run " + scene("biaxial_tiny.toml") + " --set contact.mu=-1 -o " + dir +
                                    "/o.h5 --quiet");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("--set contact.mu"), std::string::npos) << r.output;
    const auto missing = test::runCommand(kGs + " run " + dir + "/nope.toml --quiet");
    EXPECT_EQ(missing.code, 2);
    EXPECT_NE(missing.output.find("cannot open"), std::string::npos) << missing.output;
}

TEST(Cli, UnwritableOutputFailsAtOnce) {
    const std::string dir = test::scratchDir("cli_out");
    auto r = test::runCommand(kGs + " run " + scene("biaxial_small.toml") + " -o /nonexistent/dir/x.h5 --quiet");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("/nonexistent/dir"), std::string::npos) << r.output;
    std::ofstream(dir + "/exists.h5") << "x";
    r = test::runCommand(kGs + " run " + scene("pair_head_on.toml") + " -o " + dir + "/exists.h5 --quiet");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("--force"), std::string::npos) << r.output;
}

TEST(Cli, UsageErrorsAndHelp) {
    EXPECT_EQ(test::runCommand(kGs).code, 2);
    EXPECT_EQ(test::runCommand(kGs + " frobnicate").code, 2);
    EXPECT_EQ(test::runCommand(kGs + " run").code, 2);
    for (const char* sub : {"run", "resume", "info"}) {
        const auto r = test::runCommand(kGs + " " + sub + " --help");
        EXPECT_EQ(r.code, 0) << sub;
        EXPECT_NE(r.output.find("Usage"), std::string::npos) << r.output;
    }
    const auto r = test::runCommand(kGs + " resume /nonexistent.h5");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("/nonexistent.h5"), std::string::npos);
}

TEST(Cli, NumericalFailureExitsWithOneAndKeepsTheFile) {
    h5::silenceErrors();
    const std::string out = test::scratchDir("cli_num") + "/blow.h5";
    // A time step beyond a stability limit is refused before anything runs (exit 2); an
    // overlap limit far below what the preparation reaches stops the run numerically.
    const auto refused = test::runCommand(kGs + " run " + scene("biaxial_tiny.toml") +
                                          " --set integrator.steps_per_contact=1.2 -o " + out + " --quiet");
    EXPECT_EQ(refused.code, 2) << refused.output;
    const auto r = test::runCommand(kGs + " run " + scene("biaxial_tiny.toml") +
                                    " --set checks.max_overlap=1e-3 -o " + out + " --quiet");
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find("numerical failure at step"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("time step"), std::string::npos) << r.output;
    h5::Handle f = h5::openFile(out, false);
    EXPECT_GE(h5::readDoubles(f, "series/t").size(), 1u);
    const auto x = h5::readDoubles(f, newestCheckpoint(f) + "/x");
    for (double v : x) EXPECT_TRUE(std::isfinite(v));
}

// Shell words that wait until the run has created FILE (up to 20 s), then 0.5 s more: a fixed
// sleep alone signalled a process still starting up on a busy machine (the handlers are
// installed right after the file is created).
std::string afterStart(const std::string& file) {
    return "for i in $(seq 400); do [ -s " + file + " ] && break; sleep 0.05; done; sleep 0.5;";
}

TEST(Cli, InterruptWritesCheckpointAndResumeFinishes) {
    h5::silenceErrors();
    const std::string out = test::scratchDir("cli_int") + "/int.h5";
    const auto r = test::runCommand("sh -c '" + kGs + " run " + scene("biaxial_tiny.toml") + " -o " + out +
                                    " --quiet & pid=$!; " + afterStart(out) + " kill -INT $pid; wait $pid; echo exit=$?'");
    EXPECT_NE(r.output.find("exit=130"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("grainscope resume"), std::string::npos) << r.output;
    double t_int;
    {
        h5::Handle f = h5::openFile(out, false);
        h5::Handle g = h5::openGroup(f, newestCheckpoint(f));
        t_int = h5::getAttrDouble(g, "time");
        EXPECT_GT(t_int, 0);
        EXPECT_EQ(h5::getAttrString(f, "last_stop"), "interrupted");
    }
    const auto res = test::runCommand(kGs + " resume " + out + " --quiet");
    EXPECT_EQ(res.code, 0) << res.output;
    h5::Handle f = h5::openFile(out, false);
    const auto t = h5::readDoubles(f, "series/t");
    EXPECT_TRUE(std::is_sorted(t.begin(), t.end()));
    for (std::size_t k = 1; k < t.size(); ++k) EXPECT_GT(t[k], t[k - 1]);
    EXPECT_TRUE(h5::exists(f, "events/failure"));
}

TEST(Cli, ASignalDeliveredTwiceStillStopsCleanly) {
    // timeout(1) and terminals deliver SIGINT to the process and its group: two at once.
    h5::silenceErrors();
    const std::string out = test::scratchDir("cli_twice") + "/twice.h5";
    const auto r = test::runCommand("sh -c '" + kGs + " run " + scene("biaxial_tiny.toml") + " -o " + out +
                                    " --quiet & pid=$!; " + afterStart(out) + " kill -INT $pid; kill -INT $pid; wait $pid; echo exit=$?'");
    EXPECT_NE(r.output.find("exit=130"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("checkpoint written"), std::string::npos) << r.output;
    h5::Handle f = h5::openFile(out, false);
    EXPECT_EQ(h5::getAttrString(f, "last_stop"), "interrupted");
}

TEST(Cli, RunUntilThenResumeIsBitIdenticalToOneRun) {
    h5::silenceErrors();
    const std::string dir = test::scratchDir("cli_resume");
    const std::string sc = scene("biaxial_tiny.toml") + " --set load.max_time=1.0";
    ASSERT_EQ(test::runCommand(kGs + " run " + sc + " -o " + dir + "/one.h5 --quiet").code, 0);
    ASSERT_EQ(test::runCommand(kGs + " run " + sc + " -o " + dir + "/two.h5 --quiet --until 5.5").code, 0);
    const auto res = test::runCommand(kGs + " resume " + dir + "/two.h5 --quiet --until 5.8");
    ASSERT_EQ(res.code, 0) << res.output;
    ASSERT_EQ(test::runCommand(kGs + " resume " + dir + "/two.h5 --quiet").code, 0);
    h5::Handle a = h5::openFile(dir + "/one.h5", false), b = h5::openFile(dir + "/two.h5", false);
    const std::string ca = newestCheckpoint(a), cb = newestCheckpoint(b);
    for (const std::string name : {"/x", "/vy", "/omega", "/pair_spring", "series/t", "series/ekin", "series/sliding",
                                   "series/cs", "series/strain"}) {
        const bool ckpt = name[0] == '/';
        const auto u = h5::readDoubles(a, ckpt ? ca + name : name), v = h5::readDoubles(b, ckpt ? cb + name : name);
        ASSERT_EQ(u.size(), v.size()) << name;
        EXPECT_EQ(std::memcmp(u.data(), v.data(), u.size() * sizeof(double)), 0) << name;
    }
    a.reset();
    b.reset();
    // The segments' log: one line a segment, who ran it from which step.
    const auto info = test::runCommand(kGs + " info " + dir + "/two.h5 --json");
    ASSERT_EQ(info.code, 0) << info.output;
    const std::regex seg("\\{\"started_utc\": \"[0-9T:Z-]+\", \"git_commit\": \"([^\"]*)\", \"from_step\": ([0-9]+)\\}");
    std::vector<long long> from;
    for (std::sregex_iterator it(info.output.begin(), info.output.end(), seg), end; it != end; ++it) {
        EXPECT_EQ((*it)[1].str(), gitCommit());
        from.push_back(std::stoll((*it)[2].str()));
    }
    ASSERT_EQ(from.size(), 3u) << info.output;
    EXPECT_EQ(from[0], 0);
    EXPECT_GT(from[1], 0);
    EXPECT_GT(from[2], from[1]);
    const auto text = test::runCommand(kGs + " info " + dir + "/two.h5");
    EXPECT_NE(text.output.find(fmt::format("resumed 2 times: at step {} by commit {}", from[1], gitCommit())),
              std::string::npos)
        << text.output;
    EXPECT_EQ(test::runCommand(kGs + " info " + dir + "/one.h5").output.find("resumed"), std::string::npos);
}

} // namespace
} // namespace gs
