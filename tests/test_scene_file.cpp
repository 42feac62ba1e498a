// Scene files: every bad input is rejected with a message that names the key.
#include "helpers.h"
#include "scene/scene_file.h"
#include "render/views.h"
#include "engine/params_check.h"
#include "engine/simulation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace gs {
namespace {

const char* kBiaxial = "[scene]\ntype = \"biaxial\"\n[packing]\nn = 64\n";

std::string errorOf(const std::string& text, const std::vector<Override>& o = {}) {
    try {
        parseScene(text, "bad.toml", o);
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}

void expectMentions(const std::string& msg, std::initializer_list<const char*> parts) {
    ASSERT_FALSE(msg.empty()) << "no error raised";
    for (const char* p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
}

TEST(SceneFile, UnknownKeyIsNamed) {
    expectMentions(errorOf(std::string(kBiaxial) + "[contact]\nkn = 1600\nstiffness = 3\n"),
                   {"bad.toml", "[contact] stiffness", "unknown key", "kn"});
    expectMentions(errorOf(std::string(kBiaxial) + "[contacts]\nkn = 1\n"), {"unknown section [contacts]"});
}

TEST(SceneFile, MissingRequiredKeyIsNamed) {
    expectMentions(errorOf("[scene]\ntype = \"biaxial\"\n"), {"[packing] n", "missing"});
    expectMentions(errorOf("[packing]\nn = 3\n"), {"[scene] type", "missing"});
    expectMentions(errorOf("[scene]\ntype = \"free\"\n[particles]\nx = [0.0]\ny = [0.0]\nr = [0.1]\n"),
                   {"[run] duration", "missing"});
}

TEST(SceneFile, WrongTypeIsNamed) {
    expectMentions(errorOf("[scene]\ntype = \"biaxial\"\n[packing]\nn = \"many\"\n"),
                   {"[packing] n", "\"many\"", "expected an integer"});
    expectMentions(errorOf(std::string(kBiaxial) + "[contact]\nkn = \"stiff\"\n"), {"[contact] kn", "expected a number"});
    expectMentions(errorOf(std::string(kBiaxial) + "[packing.sub]\n"), {"[packing] sub"});
}

TEST(SceneFile, OutOfRangeValuesAreNamedWithWhatIsAllowed) {
    expectMentions(errorOf("[scene]\ntype = \"biaxial\"\n[packing]\nn = 0\n"), {"[packing] n", "= 0", "must be in 1"});
    expectMentions(errorOf("[scene]\ntype = \"biaxial\"\n[packing]\nn = 10\nr_min = 0.02\nr_max = 0.01\n"),
                   {"[packing] r_min", "0.02", "<= r_max"});
    expectMentions(errorOf(std::string(kBiaxial) + "[integrator]\ndt = 0.0\n"), {"[integrator] dt", "= 0", "> 0"});
    expectMentions(errorOf(std::string(kBiaxial) + "[integrator]\ndt = -1e-5\n"), {"[integrator] dt", "-1e-05", "> 0"});
    expectMentions(errorOf(std::string(kBiaxial) + "[contact]\nmu = -0.1\n"), {"[contact] mu", "-0.1", ">= 0"});
    expectMentions(errorOf(std::string(kBiaxial) + "[integrator]\nscheme = \"rk4\"\n"),
                   {"[integrator] scheme", "\"rk4\"", "\"verlet\""});
    expectMentions(errorOf(std::string(kBiaxial) + "[output]\nsample_interval = 0\n"), {"[output] sample_interval"});
}

TEST(SceneFile, UnknownViewListsTheRegisteredViews) {
    std::string allowed;
    for (render::View v : render::kAllViews) allowed += (allowed.empty() ? "\"" : ", \"") + std::string(render::viewName(v)) + "\"";
    EXPECT_EQ(errorOf(std::string(kBiaxial) + "[render]\nviews = [\"ke\", \"kinetic\"]\n"),
              "bad.toml: [render] views: element 1 = \"kinetic\" is not allowed: expected one of " + allowed);
    EXPECT_EQ(errorOf(std::string(kBiaxial) + "[render]\nviews = [\"ke\", \"status\"]\ninterval = 0.5\n"), "");
}

TEST(SceneFile, FreeSceneArraysMustMatchAndNotOverlap) {
    const std::string head = "[scene]\ntype = \"free\"\n[run]\nduration = 1.0\n[particles]\n";
    expectMentions(errorOf(head + "x = [0.0, 1.0]\ny = [0.0]\nr = [0.1, 0.1]\n"),
                   {"[particles] y", "1 elements", "x has 2", "equal length"});
    expectMentions(errorOf(head + "x = [0.0, 0.15]\ny = [0.0, 0.0]\nr = [0.1, 0.1]\n"),
                   {"[particles] x", "disks 0 and 1 overlap"});
    expectMentions(errorOf(head + "x = [0.0]\ny = [0.0]\nr = [-0.1]\n"), {"[particles] r", "element 0", "> 0"});
    expectMentions(errorOf(head + "x = [0.0]\ny = [0.0]\nr = [0.1]\n[packing]\nn = 3\n"), {"[packing]", "biaxial"});
}

TEST(SceneFile, OverridesApplyAndAreNamedInErrors) {
    SceneParams p = parseScene(kBiaxial, "ok.toml", {parseOverride("contact.mu=0.3"), parseOverride("scene.name=renamed")});
    EXPECT_DOUBLE_EQ(p.contact.mu, 0.3);
    EXPECT_EQ(p.name, "renamed");
    expectMentions(errorOf(kBiaxial, {parseOverride("contact.kn=-5")}), {"--set contact.kn", "-5", "> 0"});
    try {
        parseOverride("contact_kn=5");
        FAIL();
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("section.key=value"), std::string::npos);
    }
}

TEST(SceneFile, SyntaxErrorsNameTheLine) {
    expectMentions(errorOf("[scene]\ntype = \"biaxial\"\n[packing\nn = 3\n"), {"bad.toml:3", "syntax"});
}

TEST(SceneFile, DerivedRadiiFollowThePapersMassAndSize) {
    SceneParams p = parseScene("[scene]\ntype = \"biaxial\"\n[packing]\nn = 1024\n", "x");
    EXPECT_NEAR(p.packing.r_max, 3.5e-3 * 4, 1e-15);
    EXPECT_NEAR(p.packing.r_min, 0.7 * 3.5e-3 * 4, 1e-15);
}

// neighbor.adaptive defaults to true in a scene file; a run file's /scene written before the
// key existed (no adaptive in [neighbor]) reads as the fixed skin it was run with; one written
// since says which, and is read as written.
TEST(SceneFile, StoredSceneWithoutAdaptiveKeepsTheFixedSkin) {
    const std::string base = "[scene]\ntype = \"biaxial\"\n[packing]\nn = 4\n[neighbor]\nskin = 0.2\n";
    EXPECT_TRUE(parseScene(base, "s.toml").neighbor.adaptive);
    EXPECT_FALSE(parseStoredScene(base, "r.h5:/scene").neighbor.adaptive);
    EXPECT_FALSE(parseStoredScene("[scene]\ntype = \"biaxial\"\n[packing]\nn = 4\n", "r.h5:/scene").neighbor.adaptive);
    for (bool adaptive : {true, false}) {
        SceneParams p = parseScene(base, "s.toml");
        p.neighbor.adaptive = adaptive;
        const SceneParams q = parseStoredScene(sceneToToml(p), "r.h5:/scene");
        EXPECT_EQ(q.neighbor.adaptive, adaptive);
        EXPECT_EQ(q.neighbor.skin, 0.2);
    }
    try {
        parseScene(base + "adaptive = 1\n", "s.toml");
        FAIL() << "adaptive = 1 accepted";
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("adaptive"), std::string::npos) << e.what();
    }
}

TEST(SceneFile, ResolvedTomlRoundTrips) {
    namespace fs = std::filesystem;
    int count = 0;
    for (const auto& e : fs::directory_iterator(test::sourceDir() + "/scenes")) {
        if (e.path().extension() != ".toml") continue;
        if (e.path().filename().string().rfind("study_", 0) == 0) { // a study file (docs/studies.md), no scene
            EXPECT_THROW(
                {
                    try {
                        loadScene(e.path().string());
                    } catch (const SceneError& err) {
                        EXPECT_NE(std::string(err.what()).find("is a study file"), std::string::npos) << err.what();
                        throw;
                    }
                },
                SceneError);
            continue;
        }
        ++count;
        // A periodic scene reads its packing file: the suite's own small one, not the peer's
        // (which lives outside the repository).
        std::vector<Override> o;
        if (e.path().filename().string().rfind("lammps", 0) == 0) {
            const std::string data = test::scratchDir("roundtrip_packing") + "/p.data";
            std::ofstream(data) << "title\n\n2 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n\nAtoms # sphere\n\n"
                                   "1 1 0.1 15 0.25 0.5 0\n2 1 0.1 15 0.75 0.5 0\n";
            o.push_back(parseOverride("packing.file=" + data));
        }
        const SceneParams p = loadScene(e.path().string(), o);
        const std::string text = sceneToToml(p);
        const SceneParams q = parseScene(text, "resolved");
        EXPECT_EQ(sceneToToml(q), text) << e.path();
        EXPECT_EQ(q.packing.r_max, p.packing.r_max);
        EXPECT_EQ(q.contact.gamma_t, p.contact.gamma_t);
        if (p.type != SceneType::Periodic) EXPECT_EQ(q.particles.x, p.particles.x); // periodic: from the file
        else EXPECT_EQ(q.packing.n, static_cast<int>(p.particles.x.size()));
        EXPECT_EQ(q.load.alpha, p.load.alpha);
    }
    EXPECT_GE(count, 5);
}


// A model built in C++ is checked as a scene file is: Simulation refuses a value out of range
// with a ModelError that names the section, the key, the value and what is allowed, in the
// words of the scene file's message (the same rule, params_check.cpp).
TEST(ModelCheck, SimulationRefusesABadModelBuiltInCxxNamingTheKey) {
    const SceneParams good = test::tinyBiaxial();
    const State st = makeInitialState(good);
    auto refusal = [&](auto change) -> ModelError {
        SceneParams p = good;
        change(p);
        try {
            Simulation sim(p, st);
        } catch (const ModelError& e) {
            return e;
        }
        ADD_FAILURE() << "accepted";
        return ModelError("", "", "");
    };
    const ModelError kn = refusal([](SceneParams& p) { p.contact.kn = -1; });
    EXPECT_EQ(kn.section(), "contact");
    EXPECT_EQ(kn.key(), "kn");
    EXPECT_STREQ(kn.what(), "[contact] kn = -1 is out of range: must be > 0");
    // The scene file says the same of the same value.
    EXPECT_EQ(errorOf(std::string(kBiaxial) + "[contact]\nkn = -1\n"), "bad.toml: [contact] kn: " + kn.detail());

    const ModelError dt = refusal([](SceneParams& p) { p.integrator.dt = std::nan(""); });
    EXPECT_EQ(dt.key(), "dt");
    expectMentions(dt.what(), {"[integrator] dt", "nan", "not a finite number"});
    // Gear with friction is the scene file's policy (checkSchemeFriction), not a range.
    SceneParams gear = good;
    gear.integrator.scheme = Scheme::Gear;
    EXPECT_NO_THROW(validate(gear));
    try {
        checkSchemeFriction(gear.integrator, gear.contact);
        ADD_FAILURE() << "Gear with friction accepted";
    } catch (const ModelError& e) {
        expectMentions(e.what(), {"[integrator] scheme", "gear", "contact.mu = 0.25"});
    }
    const ModelError r = refusal([](SceneParams& p) { p.packing.r_min = 2 * p.packing.r_max; });
    EXPECT_EQ(r.key(), "r_min");
    expectMentions(refusal([](SceneParams& p) { p.output.dense_interval = 1; }).what(),
                   {"[output] dense_interval", "output.sample_interval = 0.01"});
    expectMentions(refusal([](SceneParams& p) { p.load.max_time = 0; }).what(), {"[load] max_time = 0", "> 0"});
    // And setParams, a change between steps.
    Simulation sim(good, st);
    SceneParams bad = good;
    bad.checks.max_overlap = -0.5;
    EXPECT_THROW(sim.setParams(bad), ModelError);
    EXPECT_EQ(sim.params().checks.max_overlap, good.checks.max_overlap);
    // 0 is integrator.dt's "derived", and radii of 0 are derived too (PackingParams).
    SceneParams derived = good;
    derived.integrator.dt = 0;
    derived.packing.r_min = derived.packing.r_max = 0;
    EXPECT_NO_THROW(validate(derived));
}

// The derived default of output.dense_interval has one owner (denseInterval), which the scene
// file and the runner both use.
TEST(ModelCheck, TheDenseIntervalsDefaultHasOneOwner) {
    OutputParams o;
    o.sample_interval = 0.02;
    EXPECT_EQ(denseInterval(o), 0.02 / 10);
    EXPECT_EQ(parseScene(std::string(kBiaxial) + "[output]\nsample_interval = 0.02\n", "x").output.dense_interval,
              denseInterval(o));
    o.dense_interval = 0.005;
    EXPECT_EQ(denseInterval(o), 0.005);
}

} // namespace
} // namespace gs
