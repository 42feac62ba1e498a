// The integrator schemes (integrator.scheme): velocity Verlet, symplectic Euler and Gear's
// predictor-corrector against exact binary collisions, their orders of convergence, energy
// conservation of an elastic gas, and a bit-identical resume for each.
#include "helpers.h"
#include "run_compare.h"
#include "runfile/run_file.h"
#include "scene/scene_file.h"
#include "studies/tradeoff.h"

#include <gtest/gtest.h>

#include <cmath>

namespace gs {
namespace {

const char* name(Scheme s) { return s == Scheme::Verlet ? "verlet" : s == Scheme::Euler ? "euler" : "gear"; }

// Head-on collision of two equal disks (r = 0.01, V = 0.1 each): restitution and contact
// duration, the ends of the contact interpolated between steps (the overlap's crossing of
// 0 at the start, the unclamped normal force's crossing of 0 at the end), so that the
// duration is not quantised to dt.
struct Collision {
    Real e = 0, duration = 0, dt = 0;
};

Collision headOn(Scheme scheme, Real steps_per_contact, Real gamma = 0.19, Real gap = 0) {
    const Real r = 0.01, v = 0.1, kn = 1600;
    SceneParams p = test::freeScene({{-r - gap / 2, 0, r, v, 0}, {r + gap / 2, 0, r, -v, 0}}, 0.003);
    p.contact.kn = p.contact.kt = kn;
    p.contact.gamma_n = p.contact.gamma_t = gamma;
    p.integrator.scheme = scheme;
    p.integrator.steps_per_contact = steps_per_contact;
    Simulation sim(p, makeInitialState(p));
    const tradeoff::HeadOn h = tradeoff::runHeadOn(sim); // the trade study's measurement
    return {h.restitution, h.duration, sim.dt()};
}

const Real kMass = kPi * 0.01 * 0.01;

// The error of the restitution (relative) and of the duration (relative) at a step.
struct Errors {
    Real e, t;
};
Errors errorsAt(Scheme s, Real spc, Real gamma = 0.19, Real gap = 0) {
    const auto [e_exact, t_exact] = test::exactCollision(1600, gamma, kMass / 2);
    const Collision c = headOn(s, spc, gamma, gap);
    return {std::abs(c.e - e_exact) / e_exact, std::abs(c.duration - t_exact) / t_exact};
}

class SchemeCollision : public ::testing::TestWithParam<Scheme> {};

// Every scheme converges to the exact clamped spring-dashpot at a fine step.
TEST_P(SchemeCollision, RestitutionAndDurationMatchTheExactSolution) {
    const Scheme s = GetParam();
    for (Real gamma : {0.0, 0.19, 0.4}) {
        const Errors err = errorsAt(s, 1000, gamma);
        EXPECT_LT(err.e, 2e-3) << name(s) << " gamma " << gamma;
        EXPECT_LT(err.t, 2e-3) << name(s) << " gamma " << gamma;
    }
}

INSTANTIATE_TEST_SUITE_P(Schemes, SchemeCollision, ::testing::Values(Scheme::Verlet, Scheme::Euler, Scheme::Gear),
                         [](const auto& info) { return std::string(name(info.param)); });

// Orders of convergence when dt halves (steps_per_contact 50 -> 100 -> 200), with the disks
// touching at t = 0 so that the contact's start falls on a step for every dt (a gap puts
// it at a phase of the step that changes with dt, and the ratios scatter; docs/tradeoff.md).
// Elastic (gamma = 0): velocity Verlet third order in the restitution and second in the
// duration; symplectic Euler gives Verlet's trajectory exactly (kick-drift steps are
// velocity Verlet conjugated by a half kick), so the same numbers; Gear fourth and fifth
// order. Damped (gamma = 0.19): the dashpot force jumps from 0 to gamma V at the first touch,
// and every scheme is first order there.
struct Orders {
    Errors a, b, c; // at t_c/50, /100, /200
    Real ratioE() const { return std::sqrt((a.e / b.e) * (b.e / c.e)); } // geometric mean of the two halvings
    Real ratioT() const { return std::sqrt((a.t / b.t) * (b.t / c.t)); }
};
Orders ordersOf(Scheme s, Real gamma) {
    Orders o{errorsAt(s, 50, gamma), errorsAt(s, 100, gamma), errorsAt(s, 200, gamma)};
    std::printf("gamma %.2f %-6s restitution error %.3e %.3e %.3e (ratio %.2f), duration error %.3e %.3e %.3e "
                "(ratio %.2f)\n",
                gamma, name(s), o.a.e, o.b.e, o.c.e, o.ratioE(), o.a.t, o.b.t, o.c.t, o.ratioT());
    return o;
}

TEST(SchemeOrder, ElasticPairConvergesAtEachSchemesOrder) {
    const Orders v = ordersOf(Scheme::Verlet, 0), e = ordersOf(Scheme::Euler, 0), g = ordersOf(Scheme::Gear, 0);
    EXPECT_GT(v.ratioE(), 6.5);
    EXPECT_NEAR(v.ratioT(), 4.0, 0.4);
    EXPECT_NEAR(e.a.e, v.a.e, 1e-9); // the same trajectory
    EXPECT_NEAR(e.c.t, v.c.t, 1e-9);
    EXPECT_GT(g.ratioE(), 13.0);
    EXPECT_GT(g.ratioT(), 25.0);
    EXPECT_LT(g.a.e, v.c.e); // Gear at t_c/50 beats Verlet at t_c/200
}

TEST(SchemeOrder, DampedPairIsFirstOrderForEveryScheme) {
    for (Scheme s : {Scheme::Verlet, Scheme::Euler, Scheme::Gear}) {
        const Orders o = ordersOf(s, 0.19);
        EXPECT_GT(o.ratioE(), 1.7) << name(s);
        EXPECT_LT(o.ratioE(), 2.5) << name(s);
        EXPECT_LT(o.c.e, 4e-3) << name(s);
    }
}

// Elastic frictionless gas (gamma = 0, mu = 0): the largest relative energy error over
// the run, bounded and shrinking with dt for every scheme.
Real gasEnergyError(Scheme s, Real steps_per_contact) {
    return test::elasticGasEnergyError(steps_per_contact, s, /*checks=*/false);
}

TEST(SchemeEnergy, ElasticGasEnergyErrorIsBoundedAndShrinksWithDt) {
    for (Scheme s : {Scheme::Verlet, Scheme::Euler, Scheme::Gear}) {
        const Real e50 = gasEnergyError(s, 50), e100 = gasEnergyError(s, 100);
        std::printf("%-6s gas energy error %.3e at t_c/50, %.3e at t_c/100 (ratio %.2f)\n", name(s), e50, e100,
                    e50 / e100);
        EXPECT_LT(e50, 0.05) << name(s);
        EXPECT_GT(e50 / e100, s == Scheme::Euler ? 1.6 : 3.0) << name(s);
    }
}

// Momentum is conserved to round-off by every scheme (pair forces are equal and opposite,
// and each scheme's update is linear in the force).
TEST(SchemeMomentum, FreeGasConservesMomentum) {
    for (Scheme s : {Scheme::Euler, Scheme::Gear}) {
        SceneParams p = test::gasScene(200, 0.3, 0.01, 1.0, 7);
        p.duration = 0.1;
        p.integrator.scheme = s;
        Simulation sim(p, makeInitialState(p));
        auto momentum = [&] {
            const auto& q = sim.state().particles;
            Real px = 0, py = 0, scale = 0;
            for (Index k = 0; k < q.size(); ++k) {
                px += q.mass[k] * q.vx[k];
                py += q.mass[k] * q.vy[k];
                scale += q.mass[k] * std::hypot(q.vx[k], q.vy[k]);
            }
            return std::array<Real, 3>{px, py, scale};
        };
        const auto m0 = momentum();
        while (!sim.done()) sim.step();
        const auto m1 = momentum();
        EXPECT_NEAR(m1[0], m0[0], 1e-12 * m0[2]) << name(s);
        EXPECT_NEAR(m1[1], m0[1], 1e-12 * m0[2]) << name(s);
        EXPECT_GT(sim.state().transitions[kOC] + sim.state().transitions[kOS], 20) << name(s);
    }
}

// The scene file names the scheme, and the resolved scene keeps it.
TEST(SchemeScene, ReadAndWrittenBack) {
    for (const char* word : {"verlet", "euler", "gear"}) {
        const SceneParams p =
            loadScene(test::sourceDir() + "/scenes/biaxial_tiny.toml",
                      {parseOverride(std::string("integrator.scheme=") + word), parseOverride("contact.mu=0")});
        EXPECT_STREQ(name(p.integrator.scheme), word);
        const SceneParams q = parseScene(sceneToToml(p), "resolved");
        EXPECT_EQ(q.integrator.scheme, p.integrator.scheme);
    }
}

// Gear is measured to chatter with friction (docs/stability.md): the reader refuses it with
// friction, naming the key, the value and what to use, and warns for it with dashpots alone.
TEST(SchemeScene, GearRefusedWithFrictionWarnedWithDashpots) {
    auto load = [](const char* word, std::vector<std::string> sets) {
        std::vector<Override> o{parseOverride(std::string("integrator.scheme=") + word)};
        for (const auto& x : sets) o.push_back(parseOverride(x));
        return loadScene(test::sourceDir() + "/scenes/biaxial_tiny.toml", o);
    };
    auto warned = [&](const char* word, std::vector<std::string> sets) {
        for (const auto& w : sceneWarnings(load(word, std::move(sets))))
            if (w.find("integrator.scheme = \"gear\"") != std::string::npos) return true;
        return false;
    };
    try {
        load("gear", {});
        ADD_FAILURE() << "gear with contact.mu = 0.25 was accepted";
    } catch (const SceneError& e) {
        const std::string m = e.what();
        EXPECT_EQ(m.rfind("--set integrator.scheme: = \"gear\" cannot be used with friction", 0), 0u) << m;
        EXPECT_NE(m.find("contact.mu = 0.25"), std::string::npos) << m;
        EXPECT_NE(m.find("use \"verlet\""), std::string::npos) << m;
    }
    EXPECT_NO_THROW(load("verlet", {}));
    EXPECT_NO_THROW(load("euler", {}));
    EXPECT_FALSE(warned("verlet", {}));
    EXPECT_FALSE(warned("euler", {}));
    EXPECT_TRUE(warned("gear", {"contact.mu=0"})); // dashpots alone
    EXPECT_FALSE(warned("gear", {"contact.mu=0", "contact.gamma_n=0"}));
}

// Run 2N against run N + resume N, through the command, for each scheme: every dataset of
// the two files equal (Gear's derivatives are in the checkpoint). And a run continued under
// another scheme (resume --set integrator.scheme=...) goes on.
class SchemeResume : public ::testing::TestWithParam<const char*> {};

TEST_P(SchemeResume, RunThenResumeEqualsTheStraightRun) {
    h5::silenceErrors();
    const std::string dir = test::scratchDir(std::string("scheme-resume-") + GetParam());
    const std::string gs = test::grainscope();
    const std::string scene = test::sourceDir() +
                              "/scenes/biaxial_tiny.toml --set prepare.global_damping_time=0.6 "
                              "--set prepare.particle_damping_time=0.6 --set load.max_time=1.5 "
                              "--set output.snapshot_interval=0.5 --set contact.mu=0 --set integrator.scheme=" +
                              GetParam();
    auto r = test::runCommand(gs + " run " + scene + " -o " + dir + "/straight.h5 --quiet");
    ASSERT_EQ(r.code, 0) << r.output;
    r = test::runCommand(gs + " run " + scene + " -o " + dir + "/split.h5 --quiet --until 1.7");
    ASSERT_EQ(r.code, 0) << r.output;
    r = test::runCommand(gs + " resume " + dir + "/split.h5 --quiet");
    ASSERT_EQ(r.code, 0) << r.output;
    // Equal but for the snapshot of the final state that the stop at --until wrote.
    const auto diffs = test::runFileDifferences(dir + "/straight.h5", dir + "/split.h5");
    std::string all;
    for (const auto& d : diffs) all += d + "\n";
    ASSERT_LE(diffs.size(), 1u) << all;
    if (!diffs.empty()) {
        EXPECT_EQ(diffs[0].rfind("/snapshots: objects differ: only in the first [], only in the second [", 0), 0u) << all;
    }
    // The checkpoint holds Gear's derivatives only under Gear.
    r = test::runCommand("h5ls " + dir + "/straight.h5/checkpoint/a");
    EXPECT_EQ(r.output.find("wall_gear") != std::string::npos, std::string(GetParam()) == "gear") << r.output;
}

INSTANTIATE_TEST_SUITE_P(Schemes, SchemeResume, ::testing::Values("verlet", "euler", "gear"));

TEST(SchemeResume, ContinuesUnderAnotherScheme) {
    h5::silenceErrors();
    const std::string dir = test::scratchDir("scheme-switch");
    const std::string gs = test::grainscope();
    const std::string scene = test::sourceDir() +
                              "/scenes/biaxial_tiny.toml --set prepare.global_damping_time=0.6 "
                              "--set prepare.particle_damping_time=0.6 --set load.max_time=1.5 --set contact.mu=0";
    auto r = test::runCommand(gs + " run " + scene + " -o " + dir + "/a.h5 --quiet --until 1.3");
    ASSERT_EQ(r.code, 0) << r.output;
    for (const char* s : {"gear", "euler"}) {
        const std::string f = dir + "/" + s + ".h5";
        ASSERT_EQ(test::runCommand("cp " + dir + "/a.h5 " + f).code, 0);
        r = test::runCommand(gs + " resume " + f + " --quiet --set integrator.scheme=" + s);
        ASSERT_EQ(r.code, 0) << r.output;
        r = test::runCommand(gs + " info " + f + " --json");
        EXPECT_NE(r.output.find("\"last_stop\": \"done\""), std::string::npos) << r.output;
        h5::Handle file = openRunFile(f);
        const SceneParams p = parseScene(readSceneText(file, f), f);
        EXPECT_STREQ(name(p.integrator.scheme), s);
    }
}

} // namespace
} // namespace gs
