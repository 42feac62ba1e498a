// The stiffness matrix (engine/stiffness.h) against the contact law itself: K u must be the
// central finite difference of the elastic contact forces along u, with the tangential
// springs advanced as the engine advances them (D += rate dt, the rate from the motion u).
#include "helpers.h"
#include "engine/stiffness.h"

#include "engine/contact_law.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>

namespace gs {
namespace {

// A small jittered hexagonal packing of unit spacing with overlaps of up to ~10 % of a
// radius, frictional (Loading phase / free scene). With walls, the box cuts into the
// outermost disks so that some touch each wall.
Simulation makePacking(unsigned long long seed, int nx, int ny, bool walls) {
    Random rng(seed);
    std::vector<test::Disk> disks;
    for (int iy = 0; iy < ny; ++iy)
        for (int ix = 0; ix < nx; ++ix)
            disks.push_back({ix + 0.5 * (iy % 2) + rng.uniform(-0.03, 0.03), iy * std::sqrt(0.75) + rng.uniform(-0.03, 0.03),
                             0.5 * rng.uniform(0.97, 1.08)});
    if (!walls) return Simulation(test::freeScene(disks), makeInitialState(test::freeScene(disks)));
    Model p;
    p.type = SceneType::Biaxial;
    p.packing.n = static_cast<int>(disks.size());
    p.packing.r_min = 0.45;
    p.packing.r_max = 0.55;
    State s;
    Particles& q = s.particles;
    q.resize(p.packing.n);
    double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
    for (Index k = 0; k < q.size(); ++k) {
        q.x[k] = disks[k].x;
        q.y[k] = disks[k].y;
        q.r[k] = disks[k].r;
        q.mass[k] = kPi * q.r[k] * q.r[k];
        q.inertia[k] = 0.5 * q.mass[k] * q.r[k] * q.r[k];
        q.id[k] = k;
        xmin = std::min(xmin, q.x[k] - q.r[k]);
        xmax = std::max(xmax, q.x[k] + q.r[k]);
        ymin = std::min(ymin, q.y[k] - q.r[k]);
        ymax = std::max(ymax, q.y[k] + q.r[k]);
    }
    s.walls.present = true;
    s.walls.x_left = xmin + 0.04;
    s.walls.x_right = xmax - 0.04;
    s.walls.y_bottom = ymin + 0.04;
    s.walls.y_top = ymax - 0.04;
    s.protocol.phase = Phase::Loading;
    s.protocol.lx0 = s.walls.lx();
    s.protocol.ly0 = s.walls.ly();
    return Simulation(p, std::move(s));
}

// Gives every touching pair a tangential spring: closed ones well inside the Coulomb cone,
// and a fraction `sliding` of them sliding (spring at twice the cap, force at the cap), so
// that small motions change no status.
void setSprings(Simulation& sim, unsigned long long seed, double sliding) {
    Random rng(seed);
    auto& c = sim.mutableState().pairs;
    const auto& p = sim.state().particles;
    const ContactParams& cp = sim.params().contact;
    const double mu = sim.drive().mu;
    for (Index k = 0; k < c.size(); ++k) {
        if (c.status[k] == ContactStatus::Open) continue;
        const Index a = c.i[k], b = c.j[k];
        const double fn = cp.kn * (p.r[a] + p.r[b] - std::hypot(p.x[a] - p.x[b], p.y[a] - p.y[b]));
        const double s = rng.uniform() < 0.5 ? -1 : 1;
        if (rng.uniform() < sliding) {
            c.status[k] = ContactStatus::Sliding;
            c.ft[k] = s * mu * fn;
            c.spring[k] = -2 * s * mu * fn / cp.kt;
        } else {
            c.status[k] = ContactStatus::Closed;
            c.spring[k] = -s * rng.uniform(0.0, 0.5) * mu * fn / cp.kt;
            c.ft[k] = -cp.kt * c.spring[k];
        }
    }
}

std::vector<double> randomVector(std::size_t n, unsigned long long seed) {
    Random rng(seed);
    std::vector<double> u(n);
    for (double& x : u) x = rng.uniform(-1, 1);
    return u;
}

// The elastic generalised forces (fx, fy, torque / R per slot; the disks' forces on the
// right and top walls) with every position moved by s u and the springs advanced by the
// contact law over a time s with the velocities u (dashpots off). Counts status changes.
std::vector<double> elasticForces(const Simulation& sim, const std::vector<double>& u, double s, int* changes) {
    const auto& p = sim.state().particles;
    const auto& c = sim.state().pairs;
    const auto& w = sim.state().walls;
    ContactParams cp = sim.params().contact;
    cp.gamma_n = cp.gamma_t = 0;
    const double rbar = stiffnessRotationScale(sim);
    const Index n = p.size();
    std::vector<double> x(n), y(n), f(stiffnessDofs(sim), 0.0);
    for (Index k = 0; k < n; ++k) {
        x[k] = p.x[k] + s * u[3 * k];
        y[k] = p.y[k] + s * u[3 * k + 1];
    }
    for (Index k = 0; k < c.size(); ++k) {
        if (c.status[k] == ContactStatus::Open) continue;
        const Index a = c.i[k], b = c.j[k];
        const double dx = x[a] - x[b], dy = y[a] - y[b], d = std::hypot(dx, dy);
        const double delta = p.r[a] + p.r[b] - d;
        if (delta <= 0) {
            ++*changes;
            continue;
        }
        PairKinematics kin{dx / d, dy / d, d, delta, u[3 * a] - u[3 * b], u[3 * a + 1] - u[3 * b + 1],
                           u[3 * a + 2] / rbar, u[3 * b + 2] / rbar, p.r[a], p.r[b]};
        const PairForce pf = computePairForce(cp, sim.drive().mu, kin, c.spring[k], s);
        if (pf.status != c.status[k]) ++*changes;
        const double fx = pf.fn * kin.nx - pf.ft * kin.ny, fy = pf.fn * kin.ny + pf.ft * kin.nx;
        const double la = leverArm(p.r[a], p.r[b], d);
        f[3 * a] += fx;
        f[3 * a + 1] += fy;
        f[3 * b] -= fx;
        f[3 * b + 1] -= fy;
        f[3 * a + 2] -= la * pf.ft / rbar;
        f[3 * b + 2] -= (d - la) * pf.ft / rbar;
    }
    if (w.present) {
        const std::size_t xr = 3 * static_cast<std::size_t>(n);
        const double right = w.x_right + s * u[xr], top = w.y_top + s * u[xr + 1];
        for (Index k = 0; k < n; ++k) {
            const double r = p.r[k];
            const double o[4] = {r - (x[k] - w.x_left), r - (right - x[k]), r - (y[k] - w.y_bottom), r - (top - y[k])};
            const double o0[4] = {r - (p.x[k] - w.x_left), r - (w.x_right - p.x[k]), r - (p.y[k] - w.y_bottom),
                                  r - (w.y_top - p.y[k])};
            for (int m = 0; m < 4; ++m)
                if ((o[m] > 0) != (o0[m] > 0)) ++*changes;
            if (o[0] > 0) f[3 * k] += cp.kn * o[0];
            if (o[1] > 0) {
                f[3 * k] -= cp.kn * o[1];
                f[xr] += cp.kn * o[1];
            }
            if (o[2] > 0) f[3 * k + 1] += cp.kn * o[2];
            if (o[3] > 0) {
                f[3 * k + 1] -= cp.kn * o[3];
                f[xr + 1] += cp.kn * o[3];
            }
        }
    }
    return f;
}

double norm(const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x * x;
    return std::sqrt(s);
}

double relativeError(const std::vector<double>& a, const std::vector<double>& b) {
    std::vector<double> d(a.size());
    for (std::size_t k = 0; k < a.size(); ++k) d[k] = a[k] - b[k];
    return norm(d) / std::max(norm(b), 1e-300);
}

// -(G(+eps) - G(-eps)) / (2 eps), asserting that no contact changed status.
std::vector<double> finiteDifference(const Simulation& sim, const std::vector<double>& u, double eps = 1e-6) {
    int changes = 0;
    const auto fp = elasticForces(sim, u, eps, &changes);
    const auto fm = elasticForces(sim, u, -eps, &changes);
    EXPECT_EQ(changes, 0) << "the finite difference crossed a status change";
    std::vector<double> k(fp.size());
    for (std::size_t m = 0; m < k.size(); ++m) k[m] = -(fp[m] - fm[m]) / (2 * eps);
    return k;
}

int touching(const Simulation& sim, ContactStatus st) {
    int m = 0;
    for (ContactStatus s : sim.state().pairs.status) m += s == st;
    return m;
}

TEST(Stiffness, ProductIsTheCentralDifferenceOfTheContactForces) {
    for (unsigned long long seed = 1; seed <= 6; ++seed)
        for (bool walls : {false, true}) {
            Simulation sim = makePacking(seed, 6, 6, walls);
            setSprings(sim, seed + 100, 0.25);
            ASSERT_GT(touching(sim, ContactStatus::Closed), 20);
            ASSERT_GT(touching(sim, ContactStatus::Sliding), 3);
            const auto u = randomVector(stiffnessDofs(sim), seed + 200);
            const auto ku = stiffnessProduct(sim, u);
            EXPECT_LT(relativeError(ku, finiteDifference(sim, u)), 1e-6) << "seed " << seed << " walls " << walls;
        }
}

TEST(Stiffness, EachComponentMatchesTheFiniteDifference) {
    // Column by column, so that no small block hides behind the large ones.
    Simulation sim = makePacking(9, 5, 5, true);
    setSprings(sim, 19, 0.3);
    const Eigen::SparseMatrix<double> K = assembleStiffness(sim);
    const std::size_t n = stiffnessDofs(sim);
    for (std::size_t col = 0; col < n; ++col) {
        std::vector<double> e(n, 0.0);
        e[col] = 1;
        const auto fd = finiteDifference(sim, e);
        const auto ku = stiffnessProduct(sim, e);
        for (std::size_t row = 0; row < n; ++row) {
            EXPECT_NEAR(ku[row], fd[row], 1e-6 * 1600) << "row " << row << " col " << col;
            EXPECT_NEAR(K.coeff(static_cast<int>(row), static_cast<int>(col)), ku[row], 1e-12 * 1600);
        }
    }
}

TEST(Stiffness, RigidTranslationGivesZero) {
    Simulation sim = makePacking(3, 6, 6, false);
    setSprings(sim, 33, 0.25);
    const Index n = sim.state().particles.size();
    std::vector<double> u(stiffnessDofs(sim), 0.0);
    for (Index k = 0; k < n; ++k) {
        u[3 * k] = 0.8;
        u[3 * k + 1] = -0.6;
    }
    for (double x : stiffnessProduct(sim, u)) EXPECT_NEAR(x, 0, 1e-10);
}

TEST(Stiffness, RigidTranslationWithTheWallsAlongGivesZeroWhereNoFixedWallIsTouched) {
    // Walls: the disks touch only the movable right and top walls.
    Simulation sim = makePacking(4, 5, 5, true);
    auto& w = sim.mutableState().walls;
    w.x_left -= 1;
    w.y_bottom -= 1;
    setSprings(sim, 44, 0.25);
    const Index n = sim.state().particles.size();
    std::vector<double> u(stiffnessDofs(sim), 0.0);
    for (Index k = 0; k < n; ++k) {
        u[3 * k] = 0.3;
        u[3 * k + 1] = 0.7;
    }
    u[3 * n] = 0.3;
    u[3 * n + 1] = 0.7;
    for (double x : stiffnessProduct(sim, u)) EXPECT_NEAR(x, 0, 1e-10);
}

TEST(Stiffness, RigidRotationRotatesTheForces) {
    Simulation sim = makePacking(5, 6, 6, false);
    setSprings(sim, 55, 0.25);
    const auto& p = sim.state().particles;
    const Index n = p.size();
    const double omega = 0.7, cx = 2.0, cy = 1.5, rbar = stiffnessRotationScale(sim);
    std::vector<double> u(stiffnessDofs(sim));
    for (Index k = 0; k < n; ++k) {
        u[3 * k] = -omega * (p.y[k] - cy);
        u[3 * k + 1] = omega * (p.x[k] - cx);
        u[3 * k + 2] = rbar * omega;
    }
    int changes = 0;
    const auto f = elasticForces(sim, std::vector<double>(u.size(), 0.0), 0, &changes);
    const auto ku = stiffnessProduct(sim, u);
    for (Index k = 0; k < n; ++k) {
        EXPECT_NEAR(ku[3 * k], omega * f[3 * k + 1], 1e-10);
        EXPECT_NEAR(ku[3 * k + 1], -omega * f[3 * k], 1e-10);
        EXPECT_NEAR(ku[3 * k + 2], 0, 1e-10);
    }
}

// Two disks of radius 0.5 along x, pressed by 0.02.
Simulation pressedPair(double vx_left, double vx_right) {
    const auto scene = test::freeScene({{0, 0, 0.5, vx_left}, {0.98, 0, 0.5, vx_right}});
    return Simulation(scene, makeInitialState(scene));
}

TEST(Stiffness, SinglePressedContactIsStiffAlongTheNormal) {
    Simulation sim = pressedPair(1, -1);
    ASSERT_EQ(touching(sim, ContactStatus::Closed), 1);
    // v.K.v = kn (du.n)^2 = 4 kn, v.v = 2 (no tangential motion, no spring yet).
    EXPECT_NEAR(stiffnessQuotient(sim), 2 * sim.params().contact.kn, 1e-9);
    Simulation rest = pressedPair(0, 0);
    EXPECT_TRUE(std::isnan(stiffnessQuotient(rest)));
}

TEST(Stiffness, TangentialMotionOfAClosedContactSeesTheSpringAndTheGeometricTerm) {
    Simulation sim = pressedPair(0, 0);
    const double kn = sim.params().contact.kn, kt = sim.params().contact.kt;
    const double d = 0.98, fn = kn * 0.02;
    // Slot order is not the input order: move slot 1 along y relative to slot 0.
    std::vector<double> u(6, 0.0);
    u[4] = 1;
    const auto ku = stiffnessProduct(sim, u);
    // The spring (overlap factor (ri + rj)/d) and the turning normal: k_yy = kt (ri+rj)/d - Fn/d.
    EXPECT_NEAR(ku[4], kt * 1.0 / d - fn / d, 1e-9);
    EXPECT_NEAR(ku[1], -ku[4], 1e-12);
    // Without friction (preparation), only the geometric term is left.
    Model p = sim.params();
    p.contact.mu = 0;
    Simulation frictionless(p, makeInitialState(p));
    EXPECT_NEAR(stiffnessProduct(frictionless, u)[4], -fn / d, 1e-9);
}

TEST(Stiffness, SlidingContactCouplesTheTangentialForceToTheNormalMotion) {
    Simulation sim = pressedPair(0, 0);
    const ContactParams& cp = sim.params().contact;
    const double mu = cp.mu, fn = cp.kn * 0.02, d = 0.98;
    auto& c = sim.mutableState().pairs;
    ASSERT_EQ(c.size(), 1);
    c.status[0] = ContactStatus::Sliding;
    c.ft[0] = mu * fn; // slip sign +1
    c.spring[0] = -2 * mu * fn / cp.kt;
    const auto K = assembleStiffness(sim);
    // Finite differences agree (the contact stays at the cap on both sides).
    for (int col = 0; col < 6; ++col) {
        std::vector<double> e(6, 0.0);
        e[col] = 1;
        const auto fd = finiteDifference(sim, e);
        for (int row = 0; row < 6; ++row) EXPECT_NEAR(K.coeff(row, col), fd[row], 1e-6 * cp.kn) << row << " " << col;
    }
    // With n = (x_0 - x_1)/d = +-x and t = (0, n_x): a tangential motion has no spring, only
    // the geometric term of the turning normal; a normal motion drives the tangential force
    // at s mu kn (d ft/d x_0 = -s mu kn n_x, the force on slot 0 along y is ft n_x); the
    // turning normal rotates Ft into x: K_x0,y0 = s mu Fn / d.
    const int x0 = 0, y0 = 1;
    EXPECT_NEAR(K.coeff(y0, y0), -fn / d, 1e-9);
    EXPECT_NEAR(K.coeff(y0, x0), mu * cp.kn, 1e-9);
    EXPECT_NEAR(K.coeff(x0, y0), mu * fn / d, 1e-9);
    EXPECT_GT(std::abs(K.coeff(y0, x0) - K.coeff(x0, y0)), 100.0); // not symmetric
}

TEST(Stiffness, AssembledMatrixTimesVectorEqualsTheProduct) {
    for (bool walls : {false, true}) {
        Simulation sim = makePacking(7, 8, 7, walls);
        setSprings(sim, 77, 0.3);
        const auto K = assembleStiffness(sim);
        const auto u = randomVector(stiffnessDofs(sim), 78);
        const Eigen::VectorXd ku = K * Eigen::Map<const Eigen::VectorXd>(u.data(), static_cast<Eigen::Index>(u.size()));
        const auto free = stiffnessProduct(sim, u);
        for (std::size_t k = 0; k < u.size(); ++k) EXPECT_NEAR(ku[static_cast<Eigen::Index>(k)], free[k], 1e-9);
    }
}

TEST(Stiffness, QuotientIsTheRayleighQuotientOfTheCurrentVelocities) {
    Simulation sim = makePacking(8, 6, 6, true);
    setSprings(sim, 88, 0.2);
    auto& st = sim.mutableState();
    const auto v = randomVector(stiffnessDofs(sim), 89);
    const double rbar = stiffnessRotationScale(sim);
    const Index n = st.particles.size();
    for (Index k = 0; k < n; ++k) {
        st.particles.vx[k] = v[3 * k];
        st.particles.vy[k] = v[3 * k + 1];
        st.particles.omega[k] = v[3 * k + 2] / rbar;
    }
    st.walls.v_right = v[3 * n];
    st.walls.v_top = v[3 * n + 1];
    const auto g = generalisedVelocity(sim);
    for (std::size_t k = 0; k < v.size(); ++k) EXPECT_NEAR(g[k], v[k], 1e-15);
    const auto kv = stiffnessProduct(sim, v);
    double vkv = 0, vv = 0;
    for (std::size_t k = 0; k < v.size(); ++k) {
        vkv += v[k] * kv[k];
        vv += v[k] * v[k];
    }
    EXPECT_NEAR(stiffnessQuotient(sim), vkv / vv, 1e-9 * std::abs(vkv / vv));
    EXPECT_THROW(stiffnessProduct(sim, std::vector<double>(3)), std::invalid_argument);
}

} // namespace
} // namespace gs
