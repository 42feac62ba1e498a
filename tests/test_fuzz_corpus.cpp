// The fuzz corpus (tests/fuzz/corpus/) replayed by the ordinary suite: every input either
// fails with a SceneError or loads, survives sceneToToml -> parseScene bit for bit and sets
// up and steps without anything but the documented errors; plus the inputs that the
// fuzzers found, each as its own test (README "Sanitizers and fuzzing").
#include "fuzz/scene_fuzz_input.h"
#include "helpers.h"

#include "engine/neighbor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace gs {
namespace {

namespace fs = std::filesystem;

std::string readFile(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

// "" if the input loads and round-trips or fails with a SceneError; else what went wrong.
std::string replay(const std::string& data) {
    SceneParams p;
    try {
        p = fuzz::parseInput(fuzz::splitInput(data));
    } catch (const SceneError&) {
        return {};
    }
    const std::string why = fuzz::checkRoundTrip(p);
    if (!why.empty()) return why;
    fuzz::setUpAndStep(p, 5);
    return {};
}

TEST(FuzzCorpus, EveryInputFailsCleanlyOrRoundTrips) {
    const fs::path dir = fs::path(test::sourceDir()) / "tests" / "fuzz" / "corpus";
    int n = 0;
    for (const auto& e : fs::directory_iterator(dir)) {
        if (!e.is_regular_file()) continue;
        ++n;
        EXPECT_EQ(replay(readFile(e.path())), "") << e.path();
    }
    EXPECT_GE(n, 10) << "the corpus in " << dir << " looks empty";
}

TEST(FuzzCorpus, TheSeparatorSplitsSceneAndOverrides) {
    const auto in = fuzz::splitInput("[scene]\ntype = \"free\"\n#--set\na.b=1\n\nc.d=\"x\"");
    EXPECT_EQ(in.scene, "[scene]\ntype = \"free\"\n");
    ASSERT_EQ(in.sets.size(), 2u);
    EXPECT_EQ(in.sets[0], "a.b=1");
    EXPECT_EQ(in.sets[1], "c.d=\"x\"");
}

// fuzz_scene: a bare-word --set value that is not UTF-8 was taken as a string that the
// run file's TOML cannot hold: sceneToToml wrote byte 0xA1 as \u00A1, which reads back as
// U+00A1 (two bytes), so a resumed run would have had another name. Now a SceneError.
TEST(FuzzRegression, BareWordOverrideMustBeUtf8Text) {
    const std::string scene = "[scene]\ntype = \"biaxial\"\n[packing]\nn = 4\n";
    try {
        parseScene(scene, "t.toml", {parseOverride("scene.name=run\xA1")});
        ADD_FAILURE() << "no error for a name that is not UTF-8";
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("--set scene.name"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("UTF-8"), std::string::npos) << e.what();
    }
    for (const char* bad : {"\xC0\xAF", "\xED\xA0\x80", "\xF4\x90\x80\x80", "\xE2\x82"}) // overlong, surrogate, > U+10FFFF, cut
        EXPECT_THROW(parseScene(scene, "t.toml", {parseOverride(std::string("scene.name=x") + bad)}), SceneError);
    const SceneParams p = parseScene(scene, "t.toml", {parseOverride("scene.name=caf\xC3\xA9-\xF0\x9F\x98\x80")});
    EXPECT_EQ(p.name, "caf\xC3\xA9-\xF0\x9F\x98\x80");
    EXPECT_EQ(fuzz::checkRoundTrip(p), "");
}

// fuzz_scene: a name holding a newline and three quotes, name = "a'''b\nc", was written by
// toml++ 3.3 as a multi-line literal string that ends at those quotes: the run file's
// scene text did not parse back. Names (file names) may not hold control characters now.
TEST(FuzzRegression, NameWithControlCharactersIsRefused) {
    for (const char* name : {"a'''b\\nc", "a\\tb", "x\\u007F", "a\\rb"}) {
        const std::string text = std::string("[scene]\ntype = \"biaxial\"\nname = \"") + name + "\"\n[packing]\nn = 1\n";
        try {
            parseScene(text, "t.toml");
            ADD_FAILURE() << "no error for name = " << name;
        } catch (const SceneError& e) {
            EXPECT_NE(std::string(e.what()).find("[scene] name"), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find("control characters"), std::string::npos) << e.what();
        }
    }
    const SceneParams p = parseScene("[scene]\ntype = \"biaxial\"\nname = \"a'''b \\\"c\\\" d'\"\n[packing]\nn = 1\n", "t.toml");
    EXPECT_EQ(p.name, "a'''b \"c\" d'");
    EXPECT_EQ(fuzz::checkRoundTrip(p), "");
}

// fuzz_scene (an input written for it): checks.interval is read as a 64-bit integer and was
// stored in an int: 2147483648 became -2147483648 (the resolved scene did not parse back) and
// 4294967296 became 0, which silently switched the checks off. Now out of range.
TEST(FuzzRegression, CheckIntervalMustFitAnInt) {
    const std::string scene = "[scene]\ntype = \"biaxial\"\n[packing]\nn = 4\n";
    for (const char* v : {"2147483648", "4294967296", "9223372036854775807"}) {
        try {
            parseScene(scene, "t.toml", {parseOverride(std::string("checks.interval=") + v)});
            ADD_FAILURE() << "no error for checks.interval = " << v;
        } catch (const SceneError& e) {
            EXPECT_NE(std::string(e.what()).find("--set checks.interval"), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find("2147483647"), std::string::npos) << e.what();
        }
    }
    const SceneParams p = parseScene(scene, "t.toml", {parseOverride("checks.interval=2147483647")});
    EXPECT_EQ(p.checks.interval, 2147483647);
    EXPECT_EQ(fuzz::checkRoundTrip(p), "");
}

// fuzz_scene: toml++ 3.3 inputs that reach undefined behaviour or an internal assertion
// inside toml++ when it is compiled with the checks on (tests/fuzz/CMakeLists.txt); through
// the library grainscope links they must be clean syntax errors.
TEST(FuzzRegression, TomlInputsThatTripTomlppAreSyntaxErrors) {
    for (const char* text : {"[#s ", "\xCE\x80/!"}) {
        try {
            parseScene(text, "t.toml");
            ADD_FAILURE() << "no error for " << text;
        } catch (const SceneError& e) {
            EXPECT_NE(std::string(e.what()).find("TOML syntax error"), std::string::npos) << e.what();
        }
    }
}

// fuzz_setup: integrator.dt = 3.3e38 flings the disks to ~1e60 in one step; the neighbour
// rebuild that precedes the skin check converted cell counts like 4.7e60 to int (UB). The
// grid is now computed before any conversion, also for disks at infinity or NaN.
TEST(FuzzRegression, NeighbourGridSurvivesDisksFarOffOrNotFinite) {
    const Real inf = std::numeric_limits<Real>::infinity(), nan = std::numeric_limits<Real>::quiet_NaN();
    Particles p;
    const std::vector<std::pair<Real, Real>> at = {{0, 0}, {0.05, 0}, {1e300, 1e300}, {-1e300, 3}, {inf, 0}, {nan, 1}, {0, -inf}};
    p.resize(static_cast<Index>(at.size()));
    for (std::size_t k = 0; k < at.size(); ++k) {
        p.x[k] = at[k].first;
        p.y[k] = at[k].second;
        p.r[k] = 0.03;
    }
    PairList pairs;
    rebuildPairs(p, pairs, 0.01, /*reorder=*/true);
    const auto listed = listedPairs(p, pairs);
    ASSERT_EQ(listed.size(), 1u);
    EXPECT_EQ(std::minmax(listed[0].first, listed[0].second), std::minmax(Id(0), Id(1)));

    // The scene reader refuses such a step (beyond every stability limit); the engine, given
    // it anyway, must still stop with a named error rather than crash in the grid.
    EXPECT_THROW(parseScene("[scene]\ntype = \"biaxial\"\n[packing]\nn = 64\n[integrator]\ndt = 3.3e38\n", "t.toml"),
                 SceneError);
    SceneParams s = parseScene("[scene]\ntype = \"biaxial\"\n[packing]\nn = 64\n", "t.toml");
    s.integrator.dt = 3.3e38;
    Simulation sim(s, makeInitialState(s));
    EXPECT_THROW(sim.step(), NumericalError);
}

} // namespace
} // namespace gs
