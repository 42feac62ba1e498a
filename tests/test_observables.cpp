// Observables and what the recorder does with them: observers pay only for the quantities
// they declare (evaluation counters), the energy balance of the loading (power against work,
// work against the mechanical energy without and with dissipation, the dashpot dissipation
// integrated independently), and a run with the precursor trigger stopped by --until inside
// and around its events and resumed is bit-identical to the straight run.
#include "runfile/h5.h"
#include "helpers.h"
#include "engine/observables.h"
#include "runfile/recorder.h"
#include "run_compare.h"
#include "engine/runner.h"
#include "scene/scene_file.h"

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

namespace gs {
namespace {

const std::string kTiny = test::sourceDir() + "/scenes/biaxial_tiny.toml";

// biaxial_tiny with a short preparation and loading (about 9400 steps, 60 rows).
SceneParams shortTiny(const std::vector<std::string>& sets) {
    std::vector<Override> o{parseOverride("prepare.global_damping_time=0.2"),
                            parseOverride("prepare.particle_damping_time=0.2"), parseOverride("load.max_time=0.2")};
    for (const auto& s : sets) o.push_back(parseOverride(s));
    return loadScene(kTiny, o);
}

// Records `scene` into `path` through gs::run with the recorder as the only observer, as the
// command does (row at step 0, run, final snapshot and checkpoint); returns the rows written.
std::size_t record(const SceneParams& scene, const std::string& path) {
    auto rec = Recorder::create(path, scene);
    Simulation sim(scene, makeInitialState(scene));
    rec->beginSegment(sim);
    sampleNow(sim, {rec.get()});
    EXPECT_EQ(run(sim, {rec.get()}, RunControl{}), StopReason::Done);
    rec->drain();
    rec->writeSnapshot(sim);
    rec->writeCheckpoint(sim);
    rec->finishSegment(sim, "done");
    rec.reset();
    h5::Handle f = h5::openFile(path, false);
    return h5::readDoubles(f, "series/t").size();
}

std::int64_t total(const EvaluationCounts& c) { return c.ttest + c.stiffness + c.hot + c.elastic; }

TEST(DeclaredNeeds, ARecorderOfTAndEkinComputesNothingExpensive) {
    h5::silenceErrors();
    const std::string dir = test::scratchDir("needs");
    const SceneParams scene = shortTiny({"output.series=[\"t\", \"ekin\"]", "events.precursors=false"});
    const EvaluationCounts before = evaluationCounts();
    const std::size_t rows = record(scene, dir + "/few.h5");
    const EvaluationCounts after = evaluationCounts();
    ASSERT_GT(rows, 40u);
    EXPECT_EQ(after.ttest, before.ttest);
    EXPECT_EQ(after.stiffness, before.stiffness);
    EXPECT_EQ(after.hot, before.hot);
    EXPECT_EQ(after.elastic, before.elastic);
    h5::Handle f = h5::openFile(dir + "/few.h5", false);
    const auto names = h5::children(h5::openGroup(f, "series"));
    EXPECT_EQ(std::set<std::string>(names.begin(), names.end()), (std::set<std::string>{"t", "step", "dense", "ekin"}));
    EXPECT_EQ(names.size(), 4u);
    const auto ekin = h5::readDoubles(f, "series/ekin"), dense = h5::readDoubles(f, "series/dense");
    ASSERT_EQ(ekin.size(), rows);
    for (std::size_t k = 0; k < rows; ++k) {
        EXPECT_TRUE(std::isfinite(ekin[k])) << k;
        EXPECT_EQ(dense[k], 0) << k; // no trigger: regular rows only
    }
}

TEST(DeclaredNeeds, ARecorderOfAllColumnsEvaluatesEachOncePerRow) {
    h5::silenceErrors();
    const std::string dir = test::scratchDir("needs_all");
    const SceneParams scene = shortTiny({"events.precursors=false"});
    const EvaluationCounts before = evaluationCounts();
    const std::size_t rows = record(scene, dir + "/all.h5");
    const EvaluationCounts after = evaluationCounts();
    ASSERT_GT(rows, 40u);
    // One evaluation of each per row: the counters are real, and a row is measured once.
    EXPECT_EQ(after.ttest - before.ttest, static_cast<std::int64_t>(rows));
    EXPECT_EQ(after.stiffness - before.stiffness, static_cast<std::int64_t>(rows));
    EXPECT_EQ(after.hot - before.hot, static_cast<std::int64_t>(rows));
    EXPECT_EQ(after.elastic - before.elastic, static_cast<std::int64_t>(rows));
    h5::Handle f = h5::openFile(dir + "/all.h5", false);
    EXPECT_EQ(h5::children(h5::openGroup(f, "series")).size(), sampleNames().size());
}

// The runner's rows (measure with the step's workers: the stiffness on a worker thread
// beside the rest) hold the values of the serial measure, bit for bit, and count once.
TEST(DeclaredNeeds, MeasureWithTheStepsWorkersGivesTheSerialRowBitForBit) {
    SceneParams scene = shortTiny({"integrator.threads=2"});
    Simulation sim(scene, makeInitialState(scene));
    ASSERT_EQ(sim.threads(), 2);
    while (sim.state().protocol.phase != Phase::Loading) sim.step();
    for (int k = 0; k < 400; ++k) sim.step();
    const Sample serial = measure(sim, kAllNeeds);
    const EvaluationCounts before = evaluationCounts();
    const Sample split = measure(sim, kAllNeeds, /*workers=*/true);
    const EvaluationCounts after = evaluationCounts();
    EXPECT_EQ(after.stiffness - before.stiffness, 1);
    EXPECT_EQ(after.ttest - before.ttest, 1);
    EXPECT_EQ(split.measured, kAllNeeds);
    ASSERT_TRUE(std::isfinite(serial.stiffness));
    const auto a = sampleValues(serial), b = sampleValues(split);
    ASSERT_EQ(a.size(), b.size());
    const auto names = sampleNames();
    for (std::size_t k = 0; k < a.size(); ++k) {
        if (std::isnan(a[k])) EXPECT_TRUE(std::isnan(b[k])) << names[k];
        else EXPECT_EQ(a[k], b[k]) << names[k];
    }
}

TEST(DeclaredNeeds, MeasureOfEkinLeavesEveryOtherFieldNaN) {
    const SceneParams scene = shortTiny({});
    Simulation sim(scene, makeInitialState(scene));
    for (int k = 0; k < 50; ++k) sim.step();
    const EvaluationCounts before = evaluationCounts();
    const Sample s = measure(sim, kQEkin);
    EXPECT_EQ(total(evaluationCounts()), total(before));
    EXPECT_EQ(s.measured, kQEkin);
    EXPECT_EQ(s.ekin, sim.kineticEnergy());
    EXPECT_EQ(s.t, sim.state().time);   // every row knows when it is
    EXPECT_EQ(s.step, 50);
    EXPECT_EQ(s.dense, 0);
    const auto names = sampleNames();
    const auto values = sampleValues(s);
    for (std::size_t k = 0; k < names.size(); ++k) {
        if (names[k] == "t" || names[k] == "step" || names[k] == "dense" || names[k] == "ekin") continue;
        EXPECT_TRUE(std::isnan(values[k])) << names[k] << " = " << values[k];
    }
}

// ---------------------------------------------------------------------------------------
// Energy balance of the loading
// ---------------------------------------------------------------------------------------

// biaxial_tiny prepared once (its own preparation: 2 + 3 time units), stopped at the first
// step of the loading. The variants below load this same packing with other contact laws and
// time steps.
struct Prepared {
    SceneParams scene;
    State state;
    Real dt = 0;
};
const Prepared& prepared() {
    static const Prepared p = [] {
        Prepared out;
        out.scene = loadScene(kTiny);
        Simulation sim(out.scene, makeInitialState(out.scene));
        while (sim.state().protocol.phase != Phase::Loading) sim.step();
        out.state = sim.state();
        out.dt = sim.dt();
        return out;
    }();
    return p;
}

// The prepared packing loaded with contact law `c` and time step dt (work counted from 0).
Simulation loading(const ContactParams& c, Real dt) {
    const Prepared& p = prepared();
    SceneParams scene = p.scene;
    scene.contact = c;
    scene.integrator.dt = dt;
    State st = p.state;
    st.work = 0;
    return Simulation(scene, std::move(st));
}

Real mechanicalEnergy(const Simulation& sim) {
    return sim.kineticEnergy() + sim.wallKineticEnergy() + sim.elasticEnergy();
}

TEST(EnergyBalance, IntegratedPowerEqualsTheChangeOfWork) {
    // The default contact law (friction and damping on): the balance of the walls alone.
    const Prepared& p = prepared();
    Simulation sim = loading(p.scene.contact, p.dt);
    const Real h = sim.dt();
    const int every = 4;        // rows every 4 steps: a fine output.sample_interval
    const int steps = 16000;    // about 1 time unit: the ramp (0.2) and the linear load after it
    std::vector<Sample> rows{measure(sim, kQState | kQPower)};
    for (int k = 1; k <= steps; ++k) {
        sim.step();
        if (k % every == 0) rows.push_back(measure(sim, kQState | kQPower));
    }
    Real trapezoid = 0, bias = 0;
    for (std::size_t k = 1; k < rows.size(); ++k) {
        trapezoid += Real(0.5) * (rows[k].t - rows[k - 1].t) * (rows[k].power + rows[k - 1].power);
        // The engine adds -dt f(t_n) v_{n+1/2} (the applied force at the start of the step,
        // with the displacement of the step): against the trapezoid of -f v this lags by half
        // the change of f over the step, -1/2 sum df dy (f_x is constant, only f_y changes).
        bias += -Real(0.5) * (rows[k].f_y - rows[k - 1].f_y) * (rows[k].ly - rows[k - 1].ly) / every;
    }
    const Real dwork = rows.back().work - rows.front().work;
    const Real scale = std::abs(dwork);
    ASSERT_GT(scale, 1e-4); // the walls do work: the load moves them
    // Error budget of trapezoid - dwork (rows every H = 4 dt):
    //  - the half-step lag above, -(1/2) sum df dy = O(alpha dt |dy|): the test computes it
    //    from the rows (with dy of a row interval spread evenly over its steps), so only its
    //    second-order remainder stays;
    //  - the trapezoid's quadrature error, by Euler-Maclaurin (H^2/12)(P'(end) - P'(start)),
    //    a boundary term: P' = -f a_wall with |a_wall| <= max|f_wall - f_applied| / m_wall,
    //    bounded here by (H^2/12) * 2 * max|f| * max|f_wall - f| / m_wall;
    //  - the velocity's half kicks, (dt^2/4)(f a)|_0^N: smaller than the previous by 3 / 16.
    // The terms are O(dt H), all bounded by boundary values, not growing with the interval.
    Real fmax = 0, gmax = 0;
    for (const Sample& r : rows) {
        fmax = std::max({fmax, std::abs(r.f_x), std::abs(r.f_y)});
        gmax = std::max({gmax, std::abs(r.fw_right - r.f_x), std::abs(r.fw_top - r.f_y)});
    }
    const Real H = every * h;
    const Real tol = 2 * (H * H / 12 + h * h / 4) * 2 * fmax * gmax / p.scene.walls.mass + 1e-12 * scale;
    EXPECT_NEAR(trapezoid, dwork + bias, tol) << "bias " << bias << ", work " << dwork;
    // Without the lag correction the two still agree to O(alpha dt |dy|), far below the work.
    EXPECT_NEAR(trapezoid, dwork, std::abs(bias) + tol);
    EXPECT_LT(std::abs(bias), 1e-3 * scale);
}

// Power dissipated by the contact dashpots at this moment (contact_law.h, computeWallForces),
// from positions and velocities alone. A disk pair with overlap delta > 0 and separation rate
// vn = (v_i - v_j).n pushes with Fn = max(0, kn delta - gn vn); a wall with approach rate
// delta' with max(0, kn delta + gn delta'), the same law (vn = -delta'). The contact forces
// do power Fn vn on the pair, the spring stores -kn delta vn of it: the rest, (Fn - kn delta) vn,
// leaves the mechanical energy. Unclamped that is -gn vn^2; clamped (kn delta - gn vn < 0,
// a fast separation, Fn = 0) the spring's energy is lost instead: -kn delta vn. Frictionless
// (mu = 0): no tangential force, so gamma_t never acts.
Real dashpotPower(const Simulation& sim) {
    const State& st = sim.state();
    const Particles& p = st.particles;
    const ContactParams& c = sim.params().contact;
    auto loss = [&c](Real delta, Real vn) {
        if (delta <= 0) return Real(0);
        return c.kn * delta - c.gamma_n * vn >= 0 ? c.gamma_n * vn * vn : c.kn * delta * vn;
    };
    Real d = 0;
    const PairList& pl = st.pairs; // the Verlet list holds every touching pair
    for (Index k = 0; k < pl.size(); ++k) {
        const Index a = pl.i[k], b = pl.j[k];
        const Real dx = p.x[a] - p.x[b], dy = p.y[a] - p.y[b];
        const Real dist = std::hypot(dx, dy);
        const Real vn = ((p.vx[a] - p.vx[b]) * dx + (p.vy[a] - p.vy[b]) * dy) / dist;
        d += loss(p.r[a] + p.r[b] - dist, vn);
    }
    const Walls& w = st.walls;
    for (Index k = 0; k < p.size(); ++k) {
        const Real r = p.r[k];
        // Separation rate vn = -delta' for each wall.
        d += loss(r - (p.x[k] - w.x_left), p.vx[k]);
        d += loss(r - (w.x_right - p.x[k]), -(p.vx[k] - w.v_right));
        d += loss(r - (p.y[k] - w.y_bottom), p.vy[k]);
        d += loss(r - (w.y_top - p.y[k]), -(p.vy[k] - w.v_top));
    }
    return d;
}

struct Balance {
    Real dwork = 0;      // change of state.work over the interval
    Real lag = 0;        // -(1/2) sum_n (f_{n+1} - f_n).(x_{n+1} - x_n) of the movable walls
    Real denergy = 0;    // change of ekin + ekin_walls + e_elastic
    Real kicks = 0;      // change of sum (dt/2)^2 |F|^2 / (2m) over disks and walls (see below)
    Real crossings = 0;  // sum kn |delta_n delta_{n+1}| / 2 over contacts that opened or closed in a step
    Real dissipated = 0; // trapezoid of dashpotPower over the steps
};

// sum (dt/2)^2 |F|^2 / (2 m) (and the rotations, and the walls' net forces): velocity Verlet
// changes the kinetic energy by the trapezoid of the forces' work plus the change of this.
Real kickTerm(const Simulation& sim) {
    const State& st = sim.state();
    const Particles& p = st.particles;
    const Real h = Real(0.5) * sim.dt();
    Real s = 0;
    for (Index k = 0; k < p.size(); ++k)
        s += (p.fx[k] * p.fx[k] + p.fy[k] * p.fy[k]) / p.mass[k] + p.torque[k] * p.torque[k] / p.inertia[k];
    const Walls& w = st.walls;
    const Real gx = w.f_right - w.f_applied_x, gy = w.f_top - w.f_applied_y;
    s += (gx * gx + gy * gy) / sim.params().walls.mass;
    return Real(0.5) * h * h * s;
}

// Loads the prepared packing with contact law c and time step dt for `duration`.
Balance loadAndBalance(const ContactParams& c, Real dt, Real duration) {
    Simulation sim = loading(c, dt);
    const State& st = sim.state();
    const Particles& p = st.particles;
    const Real e0 = mechanicalEnergy(sim), w0 = st.work, k0 = kickTerm(sim);
    Balance b;
    Real d_prev = dashpotPower(sim);
    const Index n = p.size();
    std::vector<Real> xo(n), yo(n); // positions before the step, by disk id
    const auto steps = static_cast<std::int64_t>(std::llround(duration / dt));
    for (std::int64_t k = 0; k < steps; ++k) {
        const Walls wo = st.walls;
        for (Index q = 0; q < n; ++q) {
            xo[p.id[q]] = p.x[q];
            yo[p.id[q]] = p.y[q];
        }
        sim.step();
        const Walls& w = st.walls;
        b.lag -= Real(0.5) * ((w.f_applied_x - wo.f_applied_x) * (w.x_right - wo.x_right) +
                              (w.f_applied_y - wo.f_applied_y) * (w.y_top - wo.y_top));
        // Contacts that closed or opened within the step: the spring force has a kink at
        // delta = 0, where the trapezoid of its work (what Verlet does) and the stored energy
        // part by kn |delta_n delta_{n+1}| / 2 (delta linear over the step).
        auto cross = [&](Real d0, Real d1) {
            if (d0 * d1 < 0) b.crossings += Real(0.5) * c.kn * std::abs(d0 * d1);
        };
        for (Index q = 0; q < st.pairs.size(); ++q) {
            const Index a = st.pairs.i[q], bb = st.pairs.j[q];
            const Id ia = p.id[a], ib = p.id[bb];
            const Real rs = p.r[a] + p.r[bb];
            cross(rs - std::hypot(xo[ia] - xo[ib], yo[ia] - yo[ib]), rs - std::hypot(p.x[a] - p.x[bb], p.y[a] - p.y[bb]));
        }
        for (Index q = 0; q < n; ++q) {
            const Real r = p.r[q], x0 = xo[p.id[q]], y0 = yo[p.id[q]];
            cross(r - (x0 - wo.x_left), r - (p.x[q] - w.x_left));
            cross(r - (wo.x_right - x0), r - (w.x_right - p.x[q]));
            cross(r - (y0 - wo.y_bottom), r - (p.y[q] - w.y_bottom));
            cross(r - (wo.y_top - y0), r - (w.y_top - p.y[q]));
        }
        const Real d = dashpotPower(sim);
        b.dissipated += Real(0.5) * dt * (d + d_prev);
        d_prev = d;
    }
    EXPECT_EQ(st.protocol.phase, Phase::Loading);
    b.dwork = st.work - w0;
    b.denergy = mechanicalEnergy(sim) - e0;
    b.kicks = kickTerm(sim) - k0;
    return b;
}

TEST(EnergyBalance, WithoutDissipationWorkEqualsTheChangeOfMechanicalEnergy) {
    const Prepared& p = prepared();
    ContactParams c = p.scene.contact;
    c.gamma_n = c.gamma_t = 0;
    c.mu = 0; // the loading switches friction on (mu); nothing else dissipates there: the
              // preparation's global and particle damping are off (Simulation::updateDrive)
    const Real duration = 1.0;
    const Balance b[3] = {loadAndBalance(c, p.dt, duration), loadAndBalance(c, p.dt / 2, duration),
                          loadAndBalance(c, p.dt / 4, duration)};
    // Velocity Verlet changes the kinetic energy by exactly the trapezoid of the forces' work
    // over each step plus the change of `kicks` (a boundary term, O(dt^2)). For the applied
    // wall forces that trapezoid is work + lag (the engine's work uses the force at the start
    // of the step). For the springs it is -(change of e_elastic) up to: at a contact that
    // opened or closed within the step (the law's kink at delta = 0), kn |delta_n delta_n+1| / 2
    // at most (`crossings`: every term O(kn (vn dt)^2), their number per unit time fixed, so
    // the bound is O(dt^2)); elsewhere the trapezoid's error along the curved path of a
    // smooth spring is O(dt^3) per step, O(dt^2) in all, and far smaller (the measured errors
    // are 0.2-0.3 of `crossings`).
    for (int k = 0; k < 3; ++k) {
        const Balance& x = b[k];
        ASSERT_GT(x.dwork, 1e-4) << k;
        const Real err = x.dwork + x.lag + x.kicks - x.denergy;
        EXPECT_LE(std::abs(err), x.crossings + 1e-12 * x.dwork)
            << "dt/" << (1 << k) << ": work " << x.dwork << ", energy " << x.denergy << ", lag " << x.lag << ", kicks "
            << x.kicks;
        // The balance is a real check: its tolerance a small part of the work (the packings
        // prepared with a fixed and with the adaptive skin, the same physics with other
        // round-off, give 0.1 % and 0.35 % at dt).
        EXPECT_LT(x.crossings, 1e-2 * x.dwork) << k;
    }
    for (int k = 0; k < 2; ++k) {
        // The tolerance shrinks as dt^2 (the trajectories differ in detail: not exactly 4) ...
        const Real ratio = b[k].crossings / b[k + 1].crossings;
        EXPECT_GT(ratio, 2.5) << k;
        EXPECT_LT(ratio, 7.0) << k;
        // ... and the engine's work lags the symmetric one at first order: -(alpha dt / 2) dy_top.
        EXPECT_NEAR(b[k].lag / b[k + 1].lag, 2.0, 0.2) << k;
    }
}

TEST(EnergyBalance, DashpotsDissipateWhatTheBalanceMisses) {
    const Prepared& p = prepared();
    ContactParams c = p.scene.contact; // gamma_n = gamma_t = 0.19 (gamma_t idle without friction)
    c.mu = 0;
    const Real duration = 1.0;
    const Real tc = lightestPairContactTime(p.scene);
    Real rel_prev = 0;
    for (Real dt : {p.dt, p.dt / 2}) {
        const Balance b = loadAndBalance(c, dt, duration);
        const Real D = b.dwork - b.denergy; // dissipated: what the walls put in and the packing does not hold
        EXPECT_GT(D, 0);
        EXPECT_GT(D, 0.01 * b.dwork); // the dashpots matter here
        // dashpotPower integrates gn vn^2 (or the clamped spring's power) with the full-step
        // velocities; the engine's dashpot acts with the half-step ones (v_n+1/2, computeForces
        // runs between the kicks), which lag by dt/2: a relative difference of order
        // (dt/2) |dvn/dt| / |vn| ~ dt / (2 t_c) over a contact of duration t_c. The jumps of
        // the dissipation rate where a contact opens or closes inside a step add trapezoid
        // errors of zero mean and the same order. The remaining terms of the conservative
        // balance (lag, kicks, crossings above) are bounded as there.
        const Real tol = dt / (2 * tc) * b.dissipated + std::abs(b.lag) + std::abs(b.kicks) + b.crossings;
        EXPECT_NEAR(D, b.dissipated, tol) << "dt = " << dt << ", t_c = " << tc;
        const Real rel = std::abs(D - b.dissipated) / b.dissipated;
        if (rel_prev > 0) {
            EXPECT_LT(rel, 0.75 * rel_prev); // converges with dt
        }
        rel_prev = rel;
    }
}

// ---------------------------------------------------------------------------------------
// The trigger across --until and resume
// ---------------------------------------------------------------------------------------

class TriggerResume : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        h5::silenceErrors();
        dir_ = new std::string(test::scratchDir("trigger_resume"));
        result_ = new test::CommandResult(
            test::runCommand(test::grainscope() + " run " + kTiny + " -o " + straight() + " --quiet"));
    }
    static void TearDownTestSuite() {
        delete dir_;
        delete result_;
    }
    static std::string straight() { return *dir_ + "/straight.h5"; }
    struct Event {
        double t_start, t_end;
    };
    static std::vector<Event> events(hid_t f) {
        const auto a = h5::readDoubles(f, "events/precursors/t_start"), b = h5::readDoubles(f, "events/precursors/t_end");
        EXPECT_EQ(a.size(), b.size());
        std::vector<Event> out;
        for (std::size_t k = 0; k < std::min(a.size(), b.size()); ++k) out.push_back({a[k], b[k]});
        return out;
    }
    static std::string* dir_;
    static test::CommandResult* result_;
};
std::string* TriggerResume::dir_ = nullptr;
test::CommandResult* TriggerResume::result_ = nullptr;

TEST_F(TriggerResume, StraightRunKeepsDenseRowsAndSnapshotsAroundItsEvents) {
    ASSERT_EQ(result_->code, 0) << result_->output;
    h5::Handle f = h5::openFile(straight(), false);
    const SceneParams scene = parseScene(h5::readString(f, "scene"), "scene");
    const auto ev = events(f);
    ASSERT_GE(ev.size(), 1u) << "biaxial_tiny has precursors to keep dense rows around";
    const double pre = scene.output.pretrigger, post = scene.output.dense_window;
    auto near = [&](double t) {
        for (const Event& e : ev)
            if (t >= e.t_start - pre && t <= e.t_end + post) return true;
        return false;
    };
    const auto t = h5::readDoubles(f, "series/t"), dense = h5::readDoubles(f, "series/dense");
    ASSERT_EQ(t.size(), dense.size());
    int dense_rows = 0;
    for (std::size_t k = 1; k < t.size(); ++k) EXPECT_GT(t[k], t[k - 1]) << "row " << k;
    for (std::size_t k = 0; k < t.size(); ++k) {
        if (dense[k] == 0) continue;
        EXPECT_EQ(dense[k], 1) << k;
        ++dense_rows;
        EXPECT_TRUE(near(t[k])) << "dense row " << k << " at t = " << t[k] << " is far from every precursor";
    }
    EXPECT_GT(dense_rows, 0);
    int dense_snaps = 0;
    h5::Handle snaps = h5::openGroup(f, "snapshots");
    for (const std::string& name : h5::children(snaps)) {
        h5::Handle g = h5::openGroup(snaps, name);
        ASSERT_TRUE(h5::hasAttr(g, "dense")) << name;
        if (h5::getAttrInt(g, "dense") == 0) continue;
        ++dense_snaps;
        const double ts = h5::getAttrDouble(g, "t");
        EXPECT_TRUE(near(ts)) << "dense snapshot " << name << " at t = " << ts << " is far from every precursor";
        EXPECT_EQ(h5::getAttrInt(g, "phase"), 2) << name;
    }
    EXPECT_GT(dense_snaps, 0);
}

TEST_F(TriggerResume, StoppedInsideAndAroundEventsAndResumedEqualsTheStraightRun) {
    ASSERT_EQ(result_->code, 0) << result_->output;
    std::vector<double> until;
    {
        h5::Handle f = h5::openFile(straight(), false);
        const auto ev = events(f);
        ASSERT_GE(ev.size(), 1u);
        // Before the first event (rows held, nothing triggered), between onset and end of the
        // first two (an open event, rows of its pre-trigger still held), after an end (inside
        // the dense window).
        for (std::size_t k = 0; k < std::min<std::size_t>(ev.size(), 2); ++k) {
            until.push_back(ev[k].t_start - 0.1);
            until.push_back(0.5 * (ev[k].t_start + ev[k].t_end));
            until.push_back(ev[k].t_end + 0.05);
        }
        std::sort(until.begin(), until.end());
        std::vector<double> spaced;
        for (double u : until)
            if (spaced.empty() || u > spaced.back() + 0.03) spaced.push_back(u);
        until = spaced;
    }
    const std::string pieces = *dir_ + "/pieces.h5";
    std::string cmd = test::grainscope() + " run " + kTiny + " -o " + pieces + " --quiet --until " +
                      fmt::format("{:.6f}", until[0]);
    auto r = test::runCommand(cmd);
    ASSERT_EQ(r.code, 0) << cmd << "\n" << r.output;
    for (std::size_t k = 1; k <= until.size(); ++k) {
        cmd = test::grainscope() + " resume " + pieces + " --quiet" +
              (k < until.size() ? fmt::format(" --until {:.6f}", until[k]) : std::string());
        r = test::runCommand(cmd);
        ASSERT_EQ(r.code, 0) << cmd << "\n" << r.output;
    }
    // Every run segment ends with a snapshot of its final state (docs/run-file.md), so the
    // pieces have one more snapshot at each --until stop than the straight run: exactly there,
    // regular (dense = 0). Those are taken out of a copy; then the files must be equal.
    const std::string trimmed = *dir_ + "/pieces_trimmed.h5";
    std::filesystem::copy_file(pieces, trimmed, std::filesystem::copy_options::overwrite_existing);
    {
        h5::Handle a = h5::openFile(straight(), false);
        const auto in_straight = h5::children(h5::openGroup(a, "snapshots"));
        const std::set<std::string> known(in_straight.begin(), in_straight.end());
        const double dt = timeStep(parseScene(h5::readString(a, "scene"), "scene"));
        h5::Handle b = h5::openFile(trimmed, true);
        h5::Handle snaps = h5::openGroup(b, "snapshots");
        std::size_t extra = 0;
        for (const std::string& name : h5::children(snaps)) {
            if (known.count(name)) continue;
            ++extra;
            {
                h5::Handle g = h5::openGroup(snaps, name);
                const double t = h5::getAttrDouble(g, "t");
                EXPECT_EQ(h5::getAttrInt(g, "dense"), 0) << name;
                const bool at_stop = std::any_of(until.begin(), until.end(), [&](double u) {
                    return std::abs(t - u) <= dt;
                });
                EXPECT_TRUE(at_stop) << "snapshot " << name << " at t = " << t << " is in the pieces only";
            }
            h5::remove(snaps, name);
        }
        EXPECT_LE(extra, until.size());
        h5::flush(b);
    }
    const auto diffs = test::runFileDifferences(straight(), trimmed);
    std::string all;
    for (const auto& d : diffs) all += d + "\n";
    EXPECT_TRUE(diffs.empty()) << "stopped at " << fmt::format("{}", fmt::join(until, ", ")) << ":\n" << all;
}

}  // namespace
}  // namespace gs
