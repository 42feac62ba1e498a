// Stability at the extremes (docs/stability.md): the time step from every stability limit,
// the energy check exact for the Coulomb cap, and every knob at its extremes either correct
// within a stated tolerance or stopped with a named error.
#include "engine/contact_law.h"
#include "helpers.h"
#include "scene/scene_file.h"
#include "engine/stability.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdlib>
#include <fstream>
#include <optional>

using namespace gs;

namespace {

// The spectral radius of one velocity Verlet step of x'' = -w2 x - c x' (stability.h).
double stepRadius(double w2, double c, double h) {
    const double tr = 2 - w2 * h * h - c * h, det = 1 - c * h;
    const std::complex<double> disc = std::sqrt(std::complex<double>(tr * tr - 4 * det));
    return std::max(std::abs((tr + disc) / 2.0), std::abs((tr - disc) / 2.0));
}

// Two disks of radius r, disk 0 at speed v at `angle` degrees from the line of centres.
SceneParams pair(double r0, double r1, double v, double angle, double kn, double gamma, double mu, double spc) {
    const double a = angle * kPi / 180, gap = 1e-4 * (r0 + r1);
    test::Disk d0{-r0 - gap / 2, 0, r0, v * std::cos(a), v * std::sin(a)};
    test::Disk d1{r1 + gap / 2, 0, r1};
    SceneParams p = test::freeScene({d0, d1});
    p.contact.kn = p.contact.kt = kn;
    p.contact.gamma_n = p.contact.gamma_t = gamma;
    p.contact.mu = mu;
    p.integrator.steps_per_contact = spc;
    p.integrator.threads = 1;
    const double m0 = kPi * r0 * r0, m1 = kPi * r1 * r1;
    p.duration = gap / v + 3 * contactTime(kn, m0 * m1 / (m0 + m1)); // approach, contact, and away
    return p;
}

// Runs to the end; the failure's message, or nothing.
std::optional<std::string> runToEnd(Simulation& sim, std::int64_t max_steps = 20'000'000) {
    try {
        for (std::int64_t k = 0; k < max_steps && !sim.done(); ++k) sim.step();
    } catch (const NumericalError& e) {
        return std::string(e.what());
    }
    return std::nullopt;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// biaxial_tiny prepared (the start of its loading), shared by the wall and load tests.
const State& preparedTiny(SceneParams* scene = nullptr) {
    static SceneParams p;
    static std::optional<State> s;
    if (!s) {
        p = loadScene(test::sourceDir() + "/scenes/biaxial_tiny.toml", {parseOverride("render.views=[]")});
        p.integrator.threads = 1;
        Simulation sim(p, makeInitialState(p));
        while (sim.state().protocol.phase != Phase::Loading) sim.step();
        s = sim.state();
    }
    if (scene) *scene = p;
    return *s;
}

} // namespace

// ---- The limits ------------------------------------------------------------------------

TEST(StabilityLimits, VerletStableStepIsWhereTheStepMatrixLeavesTheUnitCircle) {
    // Undamped (h = 2/w), the paper's damping, critical, strongly overdamped (h -> 2/c), pure damping.
    for (const auto& [w2, c] : std::vector<std::pair<double, double>>{
             {1e6, 0}, {1.07e7, 1267}, {1e6, 2e3}, {4.07e7, 2.55e6}, {0, 1.0}}) {
        const double h = verletStableStep(w2, c);
        EXPECT_LE(stepRadius(w2, c, h * (1 - 1e-6)), 1 + 1e-9) << w2 << " " << c;
        EXPECT_GT(stepRadius(w2, c, h * (1 + 1e-3)), 1 + 1e-7) << w2 << " " << c;
    }
    EXPECT_DOUBLE_EQ(verletStableStep(1e6, 0), 2e-3);
    // The accepted step of the tangential mode: the largest at which no eigenvalue of the
    // step has a negative real part (the mode does not flip sign from step to step).
    auto leastRealPart = [](double w2, double c, double h) {
        const double tr = 2 - w2 * h * h - c * h, det = 1 - c * h;
        const std::complex<double> disc = std::sqrt(std::complex<double>(tr * tr - 4 * det));
        return std::min(((tr + disc) / 2.0).real(), ((tr - disc) / 2.0).real());
    };
    for (const auto& [w2, c] : std::vector<std::pair<double, double>>{{1e6, 0}, {7.96e6, 945}, {5.09e8, 6.05e4}}) {
        const double h = verletMonotoneStep(w2, c);
        EXPECT_GE(leastRealPart(w2, c, h * (1 - 1e-6)), -1e-9) << w2 << " " << c;
        EXPECT_LT(leastRealPart(w2, c, h * (1 + 1e-3)), -1e-7) << w2 << " " << c;
        EXPECT_LT(h, verletStableStep(w2, c));
    }
    EXPECT_NEAR(verletStableStep(1.0, 1e6) * 1e6 / 2, 1.0, 1e-6); // gamma dt / m_eff < 2
}

TEST(StabilityLimits, ThePaperScenesKeepTheContactTimeOver50) {
    for (const char* name : {"biaxial_small", "biaxial_paper"}) {
        const SceneParams p = loadScene(test::sourceDir() + "/scenes/" + name + ".toml", {});
        const TimeStepChoice c = chooseTimeStep(p);
        EXPECT_EQ(c.set_by, "contact time") << name;
        EXPECT_DOUBLE_EQ(c.dt, c.t_c / 50) << name;
        const double m = kPi * p.packing.r_min * p.packing.r_min; // two of the smallest disks
        EXPECT_DOUBLE_EQ(c.t_c, kPi * std::sqrt(m / 2 / p.contact.kn)) << name;
        ASSERT_GE(c.closest, 0);
        EXPECT_LT(c.closest_ratio, 0.25) << name; // every mode within a quarter of its limit
        EXPECT_EQ(c.limits.size(), 4u) << name;   // contact, tangential, wall, damping
    }
}

TEST(StabilityLimits, TheOverdampedPairAndTheLightWallSetTheStep) {
    // The overdamped pair: gamma = 100, kn = 1600, r = 0.005 (zeta = 200).
    const TimeStepChoice d = chooseTimeStep(pair(0.005, 0.005, 0.1, 0, 1600, 100, 0, 50));
    EXPECT_EQ(d.set_by, "contact");
    const double m_eff = kPi * 0.005 * 0.005 / 2;
    EXPECT_NEAR(100 * d.dt / m_eff, 2 * kLimitScale / 50, 1e-3); // gamma dt / m_eff = 0.5 at 50 steps
    // A wall of mass 1e-6 pressed by the 26 disks that fit along it (biaxial_tiny).
    SceneParams w;
    preparedTiny(&w);
    w.walls.mass = 1e-6;
    const TimeStepChoice c = chooseTimeStep(w);
    EXPECT_EQ(c.set_by, "wall");
    EXPECT_LT(c.dt, c.t_c / 50 / 5); // the disk-wall pair alone would give t_c / 50
}

TEST(StabilityLimits, TheSceneReaderRefusesAStepBeyondALimit) {
    const std::string base = "[scene]\ntype = \"free\"\nname = \"p\"\n[particles]\nx = [-0.0051, 0.0051]\n"
                             "y = [0.0, 0.0]\nr = [0.005, 0.005]\nvx = [0.1, 0.0]\n[contact]\nkn = 1600.0\n"
                             "gamma_n = 0.19\nmu = 0.0\n[run]\nduration = 0.01\n";
    try {
        parseScene(base + "[integrator]\nsteps_per_contact = 1.5\n", "s.toml");
        FAIL() << "steps_per_contact = 1.5 accepted";
    } catch (const SceneError& e) {
        const std::string m = e.what();
        for (const char* part : {"s.toml", "[integrator] steps_per_contact", "= 1.5", "stability limit",
                                 "normal contact", "must be > "})
            EXPECT_TRUE(contains(m, part)) << m;
    }
    try {
        parseScene(base + "[integrator]\ndt = 1e-3\n", "s.toml");
        FAIL() << "dt = 1e-3 accepted";
    } catch (const SceneError& e) {
        EXPECT_TRUE(contains(e.what(), "[integrator] dt")) << e.what();
        EXPECT_TRUE(contains(e.what(), "dt must be < ")) << e.what();
    }
    EXPECT_NO_THROW(parseScene(base + "[integrator]\nsteps_per_contact = 20\n", "s.toml"));
    // With friction: stable at 9 steps per contact, but its tangential mode would chatter
    // (it alternates in sign below 7.1 steps per contact; accepted from 7.1 / 0.75 = 9.5).
    std::string friction = base;
    friction.replace(friction.find("mu = 0.0"), 8, "mu = 0.25");
    try {
        parseScene(friction + "[integrator]\nsteps_per_contact = 9\n", "s.toml");
        FAIL() << "steps_per_contact = 9 accepted with friction";
    } catch (const SceneError& e) {
        EXPECT_TRUE(contains(e.what(), "does not chatter")) << e.what();
        EXPECT_TRUE(contains(e.what(), "tangential contact")) << e.what();
    }
    EXPECT_NO_THROW(parseScene(friction + "[integrator]\nsteps_per_contact = 10\n", "s.toml"));
    // Through the command line: exit 2.
    const std::string dir = test::scratchDir("extremes_refuse");
    std::ofstream(dir + "/s.toml") << base;
    const auto r = test::runCommand(test::grainscope() + " run " + dir + "/s.toml -o " + dir +
                                    "/s.h5 --quiet --set integrator.steps_per_contact=1.2");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_TRUE(contains(r.output, "steps_per_contact")) << r.output;
}

// ---- The energy check and the Coulomb cap --------------------------------------------

// The oblique impact of the issue (r = 0.005, V = 0.1, kn = 1600, gamma = 0.19, mu = 0.25)
// integrated independently of the engine at t_c / 20000: disk 0's velocity and spin after.
struct After {
    double vx, vy, w;
};

After exactOblique(double angle) {
    const SceneParams p = pair(0.005, 0.005, 0.1, angle, 1600, 0.19, 0.25, 50);
    const double r = 0.005, m = kPi * r * r, in = m * r * r / 2;
    const double dt = contactTime(1600, m / 2) / 20000;
    double x[2] = {p.particles.x[0], p.particles.x[1]}, y[2] = {0, 0};
    double vx[2] = {p.particles.vx[0], 0}, vy[2] = {p.particles.vy[0], 0}, w[2] = {0, 0}, spring = 0;
    double fx = 0, fy = 0, tq0 = 0, tq1 = 0;
    for (double t = 0; t < p.duration; t += dt) {
        for (int k = 0; k < 2; ++k) { // half kick, drift
            const double s = k == 0 ? 1 : -1;
            vx[k] += dt / 2 * s * fx / m;
            vy[k] += dt / 2 * s * fy / m;
            w[k] += dt / 2 * (k == 0 ? tq0 : tq1) / in;
            x[k] += dt * vx[k];
            y[k] += dt * vy[k];
        }
        const double dx = x[0] - x[1], dy = y[0] - y[1], d = std::hypot(dx, dy);
        fx = fy = tq0 = tq1 = 0;
        if (d < 2 * r) {
            PairKinematics k{dx / d, dy / d, d, 2 * r - d, vx[0] - vx[1], vy[0] - vy[1], w[0], w[1], r, r};
            const PairForce f = computePairForce(p.contact, 0.25, k, spring, dt);
            spring = f.spring;
            fx = f.fn * k.nx - f.ft * k.ny;
            fy = f.fn * k.ny + f.ft * k.nx;
            tq0 = -leverArm(r, r, d) * f.ft;
            tq1 = -(d - leverArm(r, r, d)) * f.ft;
        } else {
            spring = 0;
        }
        for (int k = 0; k < 2; ++k) {
            const double s = k == 0 ? 1 : -1;
            vx[k] += dt / 2 * s * fx / m;
            vy[k] += dt / 2 * s * fy / m;
            w[k] += dt / 2 * (k == 0 ? tq0 : tq1) / in;
        }
    }
    return {vx[0], vy[0], w[0]};
}

TEST(EnergyCheck, ObliqueImpactFromStickingToSlidingPassesAtEveryStepAndMatchesTheExactLaw) {
    // 10 deg sticks through most of the contact, 75 deg slides throughout (the case).
    for (double angle : {10.0, 30.0, 45.0, 60.0, 75.0}) {
        const After ex = exactOblique(angle);
        for (double spc : {20.0, 50.0, 400.0, 1000.0}) {
            SceneParams p = pair(0.005, 0.005, 0.1, angle, 1600, 0.19, 0.25, spc);
            p.checks.interval = 1;
            Simulation sim(p, makeInitialState(p));
            Real worst = 0; // the check's margin, over every step
            std::optional<std::string> failure;
            while (!sim.done() && !failure) {
                failure = runToEnd(sim, 1);
                worst = std::max(worst, sim.checkedEnergy() - sim.state().energy0);
            }
            ASSERT_FALSE(failure) << angle << " deg, " << spc << " steps per contact: " << *failure;
            // The checked energy never rises (the law only dissipates) beyond the step's error.
            EXPECT_LT(worst, 0.05 * sim.state().energy0) << angle << " " << spc;
            const auto& q = sim.state().particles;
            // The dashpots' force jumps when the contact forms (fn = -gamma_n vn > 0 at zero
            // overlap), so the error has a first-order part: 0.5 V / spc + 3 (pi / spc)^2 V
            // bounds it here (measured: 1.4e-4 V at 1000 steps per contact).
            const double tol = 0.5 * 0.1 / spc + 3 * std::pow(kPi / spc, 2) * 0.1;
            EXPECT_NEAR(q.vx[0], ex.vx, tol) << angle << " " << spc;
            EXPECT_NEAR(q.vy[0], ex.vy, tol) << angle << " " << spc;
            EXPECT_NEAR(q.omega[0] * 0.005, ex.w * 0.005, tol) << angle << " " << spc;
        }
    }
}

TEST(EnergyCheck, TheRescalingsSpringEnergyIsWhatTheOldCheckMistookForCreatedEnergy) {
    // 75 deg at 400 steps per contact: counting 1/2 kt D_t^2 of the capped spring as stored
    // energy exceeded the initial energy by 14% (the issue: 4.49e-7 against 3.93e-7).
    SceneParams p = pair(0.005, 0.005, 0.1, 75, 1600, 0.19, 0.25, 400);
    p.checks.interval = 0;
    Simulation sim(p, makeInitialState(p));
    Real old_worst = 0;
    while (!sim.done()) {
        sim.step();
        old_worst = std::max(old_worst, sim.kineticEnergy() + sim.elasticEnergy() - sim.state().energy0);
        EXPECT_LE(sim.checkedEnergy(), sim.state().energy0 * (1 + 1e-4));
    }
    EXPECT_GT(old_worst, 0.1 * sim.state().energy0);
    EXPECT_GT(sim.state().reset_energy, 0); // the cap made spring energy the disks did not pay for
}

TEST(EnergyCheck, ASmallerTimeStepNeverTurnsAGoodRunIntoAFailure) {
    // A frictional dense gas and the oblique impact, from 20 to 2000 steps per contact.
    for (double spc : {20.0, 50.0, 100.0, 200.0, 400.0, 1000.0, 2000.0}) {
        SceneParams g = test::gasScene(60, 0.2, 0.01, 0.5, 3);
        g.contact.mu = 0.25;
        g.integrator.steps_per_contact = spc;
        g.integrator.threads = 1;
        g.checks.interval = 1;
        g.duration = 40 * chooseTimeStep(g).t_c;
        Simulation sim(g, makeInitialState(g));
        const auto f = runToEnd(sim);
        EXPECT_FALSE(f) << spc << ": " << *f;
        SceneParams o = pair(0.005, 0.005, 0.1, 75, 1600, 0.19, 0.25, spc);
        o.checks.interval = 1;
        Simulation s2(o, makeInitialState(o));
        const auto f2 = runToEnd(s2);
        EXPECT_FALSE(f2) << spc << ": " << *f2;
    }
}

// ---- Stiffness, damping, friction, sizes ---------------------------------------------

TEST(Extremes, StiffnessFrom1e2To1e8GivesTheElasticBounceAndTheContactTime) {
    for (double kn : {1e2, 1e4, 1e6, 1e8}) {
        SceneParams p = pair(0.005, 0.005, 0.1, 0, kn, 0, 0, 50);
        p.checks.interval = 1;
        Simulation sim(p, makeInitialState(p));
        double t_in = -1, t_out = -1;
        std::optional<std::string> f;
        while (!sim.done() && !f) {
            f = runToEnd(sim, 1);
            const bool touching = sim.state().pairs.size() > 0 && sim.state().pairs.status[0] != ContactStatus::Open;
            if (touching && t_in < 0) t_in = sim.state().time;
            if (!touching && t_in >= 0 && t_out < 0) t_out = sim.state().time;
        }
        ASSERT_FALSE(f) << kn << ": " << *f;
        const auto& q = sim.state().particles;
        EXPECT_NEAR(q.vx[1] - q.vx[0], 0.1, 2e-3 * 0.1) << kn;  // restitution 1 within 0.2%
        EXPECT_NEAR(q.vx[0] + q.vx[1], 0.1, 1e-12) << kn;        // momentum exactly
        EXPECT_NEAR((t_out - t_in) / sim.timeStepChoice().t_c, 1, 2.0 / 50) << kn; // t_c within two steps
    }
}

TEST(Extremes, DampingFrom0ToStronglyOverdampedLowersTheRestitutionTo0WithoutFailing) {
    double last = 1.01;
    for (double gamma : {0.0, 0.01, 0.19, 0.5, 1.0, 10.0, 100.0}) { // zeta = gamma / 0.50: 0 .. 200
        SceneParams p = pair(0.005, 0.005, 0.1, 0, 1600, gamma, 0, 50);
        p.checks.interval = 1;
        p.duration = 2e-3;
        Simulation sim(p, makeInitialState(p));
        const auto f = runToEnd(sim);
        ASSERT_FALSE(f) << gamma << ": " << *f;
        const auto& q = sim.state().particles;
        const double e = (q.vx[1] - q.vx[0]) / 0.1;
        EXPECT_LT(e, last) << gamma;
        EXPECT_GE(e, -1e-9) << gamma;
        EXPECT_NEAR(q.vx[0] + q.vx[1], 0.1, 1e-12) << gamma;
        last = e;
    }
    EXPECT_LT(last, 1e-3); // zeta = 200: the pair stops (it creeps apart at k delta / gamma)
}

// A contact slides with a normal force only where |ft| would pass mu fn; with mu = 1e6 never.
// (A contact whose normal force the dashpot clips to 0 as it opens is freed by the cap and
// counts as sliding with ft = 0: that is the law, and it is not a slide under load.)
void expectNoSlidingUnderLoad(Simulation& sim) {
    while (!sim.done()) {
        sim.step();
        const auto& c = sim.state().pairs;
        for (Index k = 0; k < c.size(); ++k)
            if (c.status[k] == ContactStatus::Sliding) {
                ASSERT_EQ(c.fn[k], 0) << "step " << sim.state().step;
                ASSERT_EQ(c.ft[k], 0);
            }
    }
}

TEST(Extremes, FrictionlessContactsNeverTurnTheDisksAndInfiniteFrictionNeverSlides) {
    for (double angle : {30.0, 75.0}) {
        SceneParams p = pair(0.005, 0.005, 0.1, angle, 1600, 0.19, 0, 50);
        Simulation a(p, makeInitialState(p));
        ASSERT_FALSE(runToEnd(a));
        EXPECT_EQ(a.state().particles.omega[0], 0); // mu = 0: no tangential force, no torque
        EXPECT_EQ(a.state().particles.omega[1], 0);
        EXPECT_EQ(a.state().pairs.spring[0], 0);
        p.contact.mu = 1e6;
        Simulation b(p, makeInitialState(p));
        expectNoSlidingUnderLoad(b);
        EXPECT_NE(b.state().particles.omega[0], 0) << angle; // it sticks and rolls
    }
    SceneParams g = test::gasScene(80, 0.2, 0.01, 0.5, 5);
    g.contact.mu = 1e6;
    g.integrator.threads = 1;
    g.duration = 60 * chooseTimeStep(g).t_c;
    Simulation s(g, makeInitialState(g));
    expectNoSlidingUnderLoad(s);
    EXPECT_GT(s.state().transitions[kOC], 10); // contacts did form
}

TEST(Extremes, SizeRatio1To10BouncesElasticallyWithTheStepOfTheLightDisk) {
    SceneParams p = pair(0.005, 0.05, 0.1, 0, 1600, 0, 0, 50);
    p.checks.interval = 1;
    Simulation sim(p, makeInitialState(p));
    ASSERT_FALSE(runToEnd(sim));
    const double m0 = kPi * 0.005 * 0.005, m1 = 100 * m0;
    const auto& q = sim.state().particles;
    // Elastic: v0' = (m0 - m1) / (m0 + m1) V, v1' = 2 m0 / (m0 + m1) V, within 0.2% of V.
    EXPECT_NEAR(q.vx[0], (m0 - m1) / (m0 + m1) * 0.1, 2e-4);
    EXPECT_NEAR(q.vx[1], 2 * m0 / (m0 + m1) * 0.1, 2e-4);
    EXPECT_DOUBLE_EQ(sim.timeStepChoice().t_c, contactTime(1600, m0 / 2));
}

// ---- Scenes at their smallest ----------------------------------------------------------

TEST(Extremes, OneDiskInTheBiaxialBoxIsSqueezedByF0OnEachSide) {
    SceneParams p = loadScene(test::sourceDir() + "/scenes/biaxial_tiny.toml",
                              {parseOverride("packing.n=1"), parseOverride("packing.r_max=0.05"),
                               parseOverride("packing.r_min=0.05"), parseOverride("render.views=[]")});
    p.integrator.threads = 1;
    p.load.max_time = 0.5;
    Simulation sim(p, makeInitialState(p));
    ASSERT_FALSE(runToEnd(sim));
    // The preparation leaves the disk at rest with overlap f0 / kn on the walls of each pair
    // (the loading then adds alpha t on top and bottom): lx = 2 r - 2 f0 / kn within 1e-3 of it.
    const double delta = p.walls.f0 / p.contact.kn;
    EXPECT_NEAR(sim.state().walls.lx(), 2 * 0.05 - 2 * delta, 1e-3 * delta);
    const double fy = sim.state().walls.f_applied_y;
    EXPECT_NEAR(sim.state().walls.ly(), 2 * 0.05 - 2 * fy / p.contact.kn, 2e-2 * delta);
}

TEST(Extremes, TwoDisksInTheBiaxialBoxBalanceTheWallForces) {
    SceneParams p = loadScene(test::sourceDir() + "/scenes/biaxial_tiny.toml",
                              {parseOverride("packing.n=2"), parseOverride("packing.r_max=0.1"),
                               parseOverride("packing.r_min=0.1"), parseOverride("packing.box=0.42"),
                               parseOverride("render.views=[]")});
    p.integrator.threads = 1;
    p.load.max_time = 0.5;
    Simulation sim(p, makeInitialState(p));
    const auto f = runToEnd(sim);
    ASSERT_FALSE(f) << *f;
    const auto& w = sim.state().walls;
    // Each wall carries the force applied to its opposite within 1% (a quasi-static balance).
    EXPECT_NEAR(w.f_left, w.f_applied_x, 1e-2 * w.f_applied_x);
    EXPECT_NEAR(w.f_bottom, w.f_applied_y, 1e-2 * w.f_applied_y);
}

TEST(Extremes, AFreeSceneWithoutDisksIsRefused) {
    try {
        parseScene("[scene]\ntype = \"free\"\nname = \"e\"\n[particles]\nx = []\ny = []\nr = []\n[run]\nduration = 1.0\n",
                   "empty.toml");
        FAIL() << "accepted";
    } catch (const SceneError& e) {
        EXPECT_TRUE(contains(e.what(), "empty.toml: [particles] x")) << e.what();
        EXPECT_TRUE(contains(e.what(), "needs at least one disk")) << e.what();
    }
}

TEST(Extremes, ADiskOverlappingAWallAtTheStartLeavesWithTheSpringsEnergy) {
    SceneParams p = loadScene(test::sourceDir() + "/scenes/biaxial_tiny.toml",
                              {parseOverride("packing.n=1"), parseOverride("packing.r_max=0.05"),
                               parseOverride("packing.r_min=0.05"), parseOverride("contact.gamma_n=0"),
                               parseOverride("prepare.global_damping=0"), parseOverride("render.views=[]")});
    p.integrator.threads = 1;
    p.checks.interval = 1;
    State s = makeInitialState(p);
    const double d0 = 1e-3; // overlap with the left wall, 2% of r
    s.particles.x[0] = 0.05 - d0;
    s.particles.y[0] = 0.5;
    s.particles.vx[0] = s.particles.vy[0] = s.particles.omega[0] = 0;
    Simulation sim(p, std::move(s));
    const double m = kPi * 0.05 * 0.05;
    for (int k = 0; k < 200; ++k) sim.step(); // 4 contact times of a disk on a fixed wall
    // Elastic: 1/2 kn d0^2 = 1/2 m v^2, within 0.5%.
    EXPECT_NEAR(sim.state().particles.vx[0], d0 * std::sqrt(p.contact.kn / m), 5e-3 * d0 * std::sqrt(p.contact.kn / m));
}

TEST(Extremes, ADiskFastEnoughToCrossAnotherInOneStepIsStoppedAndNamed) {
    SceneParams p = pair(0.01, 0.01, 1e4, 0, 1600, 0.19, 0.25, 50);
    Simulation sim(p, makeInitialState(p));
    const auto f = runToEnd(sim);
    ASSERT_TRUE(f);
    for (const char* part : {"numerical failure at step 1 ", "disk 0 moved", "neighbour skin", "neighbor.skin",
                             "integrator.dt"})
        EXPECT_TRUE(contains(*f, part)) << *f;
}

// ---- Walls and loading -----------------------------------------------------------------

TEST(Extremes, AWallOfMass1em6IsStableAtTheChosenStepAndFailedAtTheOldOne) {
    SceneParams p;
    const State& prepared = preparedTiny(&p);
    p.walls.mass = 1e-6;
    p.prepare.particle_damping = 0; // the loading: friction on, no damping
    // At the old step (t_c / 30 of the disk-wall pair) the wall's mode goes unstable.
    SceneParams old = p;
    old.integrator.dt = chooseTimeStep(p).t_c / 30;
    Simulation a(old, prepared, /*forces_valid=*/true);
    const auto f = runToEnd(a, 20000);
    ASSERT_TRUE(f) << "the wall should go unstable at dt = " << old.integrator.dt;
    EXPECT_TRUE(contains(*f, "wall")) << *f;
    EXPECT_TRUE(contains(*f, "walls.mass")) << *f;
    Simulation b(p, prepared, /*forces_valid=*/true);
    EXPECT_EQ(b.timeStepChoice().set_by, "wall");
    const auto g = runToEnd(b, 20000);
    EXPECT_FALSE(g) << *g;
}

TEST(Extremes, AWallOfMass1e6FallsAsAHeavyBodyUnderF0) {
    SceneParams p = loadScene(test::sourceDir() + "/scenes/biaxial_tiny.toml",
                              {parseOverride("walls.mass=1e6"), parseOverride("packing.v_init=0"),
                               parseOverride("render.views=[]")});
    p.integrator.threads = 1;
    SceneParams light = p;
    light.walls.mass = 0.01;
    EXPECT_EQ(chooseTimeStep(p).dt, chooseTimeStep(light).dt); // a heavy wall sets nothing
    Simulation sim(p, makeInitialState(p));
    const double y0 = sim.state().walls.y_top;
    for (int k = 0; k < 5000; ++k) sim.step();
    // No disk reaches it: y = y0 - f0 t^2 / (2 M), exact for constant force up to round-off.
    const double t = sim.state().time, fall = p.walls.f0 * t * t / (2 * p.walls.mass);
    EXPECT_EQ(sim.state().walls.f_top, 0);
    EXPECT_NEAR(y0 - sim.state().walls.y_top, fall, 1e-12 + 1e-9 * fall);
}

TEST(Extremes, LoadRate0KeepsF0AndRate1e3EndsCleanly) {
    SceneParams p;
    const State& prepared = preparedTiny(&p);
    p.load.alpha = 0;
    Simulation a(p, prepared, true);
    for (int k = 0; k < 3000; ++k) {
        a.step();
        ASSERT_EQ(a.state().walls.f_applied_y, p.walls.f0);
    }
    p.load.alpha = 1e3;
    Simulation b(p, prepared, true);
    const auto f = runToEnd(b, 2'000'000);
    if (f) { // a named overlap failure that blames the load, or a clean end at the stop strain
        EXPECT_TRUE(contains(*f, "load.alpha")) << *f;
    } else {
        EXPECT_TRUE(b.done());
        EXPECT_GE(b.strain(), p.load.stop_strain);
        b.checkState();
    }
}

// ---- Float precision -------------------------------------------------------------------

TEST(Extremes, FloatOverlapsNearItsResolutionGiveTheForceToOneUlpOfTheRadiusSum) {
    const double r = 0.01, ulp = std::nextafter(float(2 * r), 1.0f) - float(2 * r); // 1.86e-9
    for (int n : {1, 2, 5, 10, 100, 1000}) {
        const double delta = n * ulp;
        SceneParams p = test::freeScene({{-r + delta / 2, 0, r}, {r - delta / 2, 0, r}});
        p.integrator.threads = 1;
        p.contact.mu = 0.25;
        Simulation d(p, makeInitialState(p));
        p.integrator.precision = Precision::Float;
        Simulation f(p, makeInitialState(p));
        ASSERT_EQ(d.state().pairs.size(), 1);
        const double fd = d.state().pairs.fn[0], ff = f.state().pairs.fn[0];
        EXPECT_NEAR(fd, p.contact.kn * delta, 1e-6 * p.contact.kn * delta) << n;
        EXPECT_GE(ff, 0) << n;
        EXPECT_NEAR(ff, fd, p.contact.kn * ulp) << n; // the overlap to one ulp of r_i + r_j
    }
}

// ---- Long runs -------------------------------------------------------------------------

// An elastic frictionless gas in a periodic box: the energy error stays bounded by its random
// walk over the collisions, and the momentum drifts by round-off only.
// GRAINSCOPE_LONG_STEPS sets the steps (default 1e6; bench/stability_longrun.sh runs 1e8).
TEST(Extremes, ALongElasticRunKeepsItsEnergyAndMomentum) {
    const char* env = std::getenv("GRAINSCOPE_LONG_STEPS");
    const std::int64_t steps = env ? std::atoll(env) : 1'000'000;
    // 12 disks on a 4 x 3 lattice of spacing 0.05 (radii 0.014 .. 0.02), random velocities.
    Random rng(9);
    std::vector<test::Disk> disks;
    for (int k = 0; k < 12; ++k)
        disks.push_back({0.025 + 0.05 * (k % 4), 0.025 + 0.0667 * (k / 4), 0.02 * rng.uniform(0.7, 1.0),
                         rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)});
    SceneParams p = test::freeScene(disks);
    p.type = SceneType::Periodic;
    p.periodic = PeriodicParams{0, 0, 0.2, 0.2, 0};
    p.packing.r_min = 0.014; // the smallest radius possible: the lightest pair
    p.packing.density = 1;
    p.contact.gamma_n = p.contact.gamma_t = 0;
    p.contact.mu = 0;
    p.integrator.threads = 1;
    p.checks.interval = 0;
    p.duration = 1e30;
    Simulation sim(p, makeInitialState(p));
    auto momentum = [&](int axis) {
        double s = 0;
        const auto& q = sim.state().particles;
        for (Index k = 0; k < q.size(); ++k) s += q.mass[k] * (axis ? q.vy[k] : q.vx[k]);
        return s;
    };
    const double e0 = sim.kineticEnergy() + sim.elasticEnergy(), px0 = momentum(0), py0 = momentum(1);
    double worst = 0, scale = 0;
    const auto& q = sim.state().particles;
    for (Index k = 0; k < q.size(); ++k) scale += q.mass[k] * std::hypot(q.vx[k], q.vy[k]);
    for (std::int64_t k = 0; k < steps; ++k) {
        sim.step();
        if (k % 1000 == 0) worst = std::max(worst, std::abs(sim.kineticEnergy() + sim.elasticEnergy() - e0) / e0);
    }
    const double drift = (sim.kineticEnergy() + sim.elasticEnergy() - e0) / e0;
    const double dp = std::hypot(momentum(0) - px0, momentum(1) - py0) / scale;
    std::printf("steps %lld: energy error at the end %.3g, worst %.3g; momentum drift %.3g of sum m|v|\n",
                static_cast<long long>(steps), drift, worst, dp);
    // Bounds from the 1e8-step run (docs/stability.md): each collision leaves an energy error
    // of either sign (the force's slope jumps at contact, so Verlet keeps no shadow energy
    // across it) and the error walks as sqrt(steps): worst 2.0e-3 at 1e6, 3.1e-2 at 1e8, so
    // 6e-3 sqrt(steps / 1e6); the momentum's round-off: 7.9e-16 at 1e6, 9.6e-14 at 1e8.
    const double n6 = std::max(1.0, static_cast<double>(steps) / 1e6);
    EXPECT_LT(worst, 6e-3 * std::sqrt(n6));
    EXPECT_LT(dp, 1e-13 * n6);
}

// ---- Failure mid-run: the file keeps its series and a checkpoint to resume from -------------

TEST(Extremes, ANumericalFailureMidRunLeavesAResumableFile) {
    const std::string dir = test::scratchDir("extremes_failure");
    // The pair meets at t ~ 0.02; a tolerance of 1e-12 makes the energy check stop it there.
    std::ofstream(dir + "/p.toml") << "[scene]\ntype = \"free\"\nname = \"p\"\n[particles]\n"
                                      "x = [-0.0105, 0.0105]\ny = [0.0, 0.0]\nr = [0.01, 0.01]\n"
                                      "vx = [0.05, 0.0]\nvy = [0.02, 0.0]\n[contact]\nkn = 1600.0\n"
                                      "gamma_n = 0.0\nmu = 0.25\n[checks]\nenergy_tolerance = 1e-12\ninterval = 1\n"
                                      "[run]\nduration = 0.04\n[output]\nsample_interval = 1e-3\n";
    const std::string f = dir + "/p.h5", G = test::grainscope();
    const auto run = test::runCommand(G + " run " + dir + "/p.toml -o " + f + " --quiet --checkpoint-every 1e-6");
    ASSERT_EQ(run.code, 1) << run.output;
    for (const char* part : {"numerical failure at step", "mechanical energy", "checks.energy_tolerance",
                             "most energetic disk", "keeps every row"})
        EXPECT_TRUE(contains(run.output, part)) << run.output;
    const auto info = test::runCommand(G + " info " + f + " --json");
    ASSERT_EQ(info.code, 0) << info.output;
    EXPECT_TRUE(contains(info.output, "\"t_checkpoint\": 0.0")) << info.output; // a checkpoint during the run
    const auto res = test::runCommand(G + " resume " + f + " --quiet --set checks.energy_tolerance=0.1");
    ASSERT_EQ(res.code, 0) << res.output;
    const auto done = test::runCommand(G + " info " + f + " --json");
    EXPECT_TRUE(contains(done.output, "\"last_stop\": \"done\"")) << done.output;
    EXPECT_TRUE(contains(done.output, "\"rows\": 41")) << done.output; // t = 0 .. 0.04 every 1e-3
}
