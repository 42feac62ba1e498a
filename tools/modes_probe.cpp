// modes_probe: what the lowest eigenmode of (K + K^T)/2 at a snapshot is, and whether K is the
// Hessian of the enthalpy there (docs/analyses.md, "What the eigenvalues say").
//
//   modes_probe FILE.h5 STEP [--relax T] [--amp A] [--restore-as-is]
//
// The snapshot's contacts are sorted by (id_i, id_j) before app/runfile/snapshot_state.cpp rebuilds the
// Simulation (the fix of its lost springs, see docs/analyses.md); --restore-as-is skips that.
//
// Prints for the snapshot: phase, mu, ekin, the residual (out-of-balance) force, the lowest
// eigenvalues of K_sym (dense, all of them: exact zeros included), the lowest eigenvector's
// participation ratio and its largest disks (contacts, forces, directions), the term-by-term
// split of u.K.u, and the lowest eigenvalue with the sliding contacts treated (a) as assembled
// (s mu dFn), (b) as closed springs kt and (c) as frictionless, (d) with every contact
// frictionless. With mu = 0 it compares u.K.u with d2H/de2 by central differences of
// H = U_elastic (kn delta^2 / 2 per overlap, all pairs by brute force, walls included)
// + f_x x_right + f_y y_top. --relax T: runs the engine T time units from the snapshot with the
// particle damping of the scene (mu = 0), velocities zeroed, once unperturbed and once displaced
// by A u (A = --amp, default 1e-4 of the mean radius), and prints H(t), the projection of the
// displacement on u and the lowest eigenvalue at the end.
//
// Built with the project (target grainscope_modes_probe, tools/CMakeLists.txt): build/tools/modes_probe.
#include "runfile/recorder.h"
#include "runfile/run_file.h"
#include "scene/scene_file.h"
#include "runfile/snapshot_state.h"
#include "engine/stiffness.h"
#include "engine/contact_law.h"
#include "runfile/h5.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

using namespace gs;

namespace {

enum class Treat { AsIs, SlidingClosed, SlidingFree, AllFree };

// K as a dense matrix, re-derived here term by term (same formulas as engine/stiffness.cpp)
// with a choice of how the tangential force of each contact is linearised.
Eigen::MatrixXd denseK(const Simulation& sim, Treat treat) {
    const auto& p = sim.state().particles;
    const auto& c = sim.state().pairs;
    const auto& cp = sim.params().contact;
    const Real mu = sim.drive().mu, rbar = stiffnessRotationScale(sim);
    const int n = static_cast<int>(stiffnessDofs(sim));
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n, n);
    for (Index k = 0; k < c.size(); ++k) {
        if (c.status[k] == ContactStatus::Open) continue;
        const Index a = c.i[k], b = c.j[k];
        const Real dx = p.x[a] - p.x[b], dy = p.y[a] - p.y[b], rs = p.r[a] + p.r[b];
        const Real d = std::hypot(dx, dy);
        if (d >= rs) continue;
        const Real nx = dx / d, ny = dy / d, tx = -ny, ty = nx, fn = cp.kn * (rs - d);
        // mode 0 none, 1 spring, 2 capped
        int mode = 0;
        Real ft = 0, smu = 0;
        const bool sliding = c.status[k] == ContactStatus::Sliding;
        if (mu > 0 && treat != Treat::AllFree) {
            if (sliding) {
                const Real s = c.ft[k] != 0 ? std::copysign(Real(1), c.ft[k]) : std::copysign(Real(1), -c.spring[k]);
                smu = s * mu;
                ft = smu * fn;
                mode = treat == Treat::AsIs ? 2 : treat == Treat::SlidingClosed ? 1 : 0;
                if (mode == 0) ft = 0;
            } else {
                mode = 1;
                ft = -cp.kt * c.spring[k];
            }
        }
        const int dof[6] = {3 * a, 3 * a + 1, 3 * a + 2, 3 * b, 3 * b + 1, 3 * b + 2};
        for (int col = 0; col < 6; ++col) {
            Real u[6] = {0, 0, 0, 0, 0, 0};
            u[col] = 1;
            const Real dux = u[0] - u[3], duy = u[1] - u[4];
            const Real A = dux * nx + duy * ny, B = dux * tx + duy * ty;
            const Real wa = u[2] / rbar, wb = u[5] / rbar;
            const Real fn_dot = -cp.kn * A;
            Real ft_dot = 0;
            if (mode == 1) ft_dot = -cp.kt * (-p.r[a] * wa - p.r[b] * wb + rs / d * B);
            if (mode == 2) ft_dot = smu * fn_dot;
            const Real turn = B / d;
            const Real fx_dot = fn_dot * nx + ft_dot * tx + turn * (fn * tx - ft * nx);
            const Real fy_dot = fn_dot * ny + ft_dot * ty + turn * (fn * ty - ft * ny);
            const Real la = d * p.r[a] / rs, lb = d - la;
            const Real ta = -(A * p.r[a] / rs) * ft - la * ft_dot, tb = -(A * p.r[b] / rs) * ft - lb * ft_dot;
            const Real o[6] = {-fx_dot, -fy_dot, -ta / rbar, fx_dot, fy_dot, -tb / rbar};
            for (int row = 0; row < 6; ++row) K(dof[row], dof[col]) += o[row];
        }
    }
    const auto& w = sim.state().walls;
    if (w.present) {
        const int xr = 3 * p.size(), yt = xr + 1;
        for (Index k = 0; k < p.size(); ++k) {
            const Real r = p.r[k];
            const int x = 3 * k, y = x + 1;
            if (r - (p.x[k] - w.x_left) > 0) K(x, x) += cp.kn;
            if (r - (p.y[k] - w.y_bottom) > 0) K(y, y) += cp.kn;
            if (r - (w.x_right - p.x[k]) > 0) {
                K(x, x) += cp.kn; K(x, xr) -= cp.kn; K(xr, x) -= cp.kn; K(xr, xr) += cp.kn;
            }
            if (r - (w.y_top - p.y[k]) > 0) {
                K(y, y) += cp.kn; K(y, yt) -= cp.kn; K(yt, y) -= cp.kn; K(yt, yt) += cp.kn;
            }
        }
    }
    return K;
}

// H = U_elastic + f_x x_right + f_y y_top for disk positions X (2N) and walls (x_right, y_top),
// every pair by brute force (independent of the pair list).
double enthalpy(const Simulation& sim, const std::vector<double>& X, double xr, double yt) {
    const auto& p = sim.state().particles;
    const auto& w = sim.state().walls;
    const Real kn = sim.params().contact.kn;
    const Index n = p.size();
    double u = 0;
    for (Index i = 0; i < n; ++i) {
        for (Index j = i + 1; j < n; ++j) {
            const double d = std::hypot(X[2 * i] - X[2 * j], X[2 * i + 1] - X[2 * j + 1]);
            const double del = p.r[i] + p.r[j] - d;
            if (del > 0) u += 0.5 * kn * del * del;
        }
        const double r = p.r[i];
        for (double del : {r - (X[2 * i] - w.x_left), r - (xr - X[2 * i]), r - (X[2 * i + 1] - w.y_bottom), r - (yt - X[2 * i + 1])})
            if (del > 0) u += 0.5 * kn * del * del;
    }
    return u + w.f_applied_x * xr + w.f_applied_y * yt;
}

struct Eig {
    Eigen::VectorXd values;
    Eigen::MatrixXd vectors;
};
Eig symEig(const Eigen::MatrixXd& K) {
    Eigen::MatrixXd S = 0.5 * (K + K.transpose());
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(S);
    return {es.eigenvalues(), es.eigenvectors()};
}

void printLowest(const char* label, const Eig& e, int count) {
    std::printf("%s:", label);
    for (int q = 0; q < count && q < e.values.size(); ++q) std::printf(" %.6g", e.values[q]);
    int neg = 0;
    for (int q = 0; q < e.values.size(); ++q) neg += e.values[q] < -1e-9 * std::abs(e.values[e.values.size() - 1]);
    std::printf("   (%d negative, largest %.6g)\n", neg, e.values[e.values.size() - 1]);
}

double residualForce(const Simulation& sim, double& fmax, double& fmean_contact) {
    // Elastic out-of-balance: recompute from the positions (dashpots excluded) via K-free sums.
    const auto& p = sim.state().particles;
    const auto& c = sim.state().pairs;
    const auto& cp = sim.params().contact;
    const Index n = p.size();
    std::vector<double> fx(n, 0), fy(n, 0);
    double sumfn = 0;
    int nc = 0;
    for (Index k = 0; k < c.size(); ++k) {
        const Index a = c.i[k], b = c.j[k];
        const Real dx = p.x[a] - p.x[b], dy = p.y[a] - p.y[b], rs = p.r[a] + p.r[b];
        const Real d = std::hypot(dx, dy);
        if (d >= rs) continue;
        const Real fn = cp.kn * (rs - d);
        Real ft = 0;
        if (sim.drive().mu > 0) ft = c.ft[k];
        const Real nx = dx / d, ny = dy / d;
        fx[a] += fn * nx - ft * ny; fy[a] += fn * ny + ft * nx;
        fx[b] -= fn * nx - ft * ny; fy[b] -= fn * ny + ft * nx;
        sumfn += fn;
        ++nc;
    }
    const auto& w = sim.state().walls;
    for (Index k = 0; k < n; ++k) {
        const Real r = p.r[k];
        auto pr = [&](Real del) { return del > 0 ? cp.kn * del : 0.0; };
        fx[k] += pr(r - (p.x[k] - w.x_left)) - pr(r - (w.x_right - p.x[k]));
        fy[k] += pr(r - (p.y[k] - w.y_bottom)) - pr(r - (w.y_top - p.y[k]));
    }
    double s2 = 0;
    fmax = 0;
    for (Index k = 0; k < n; ++k) {
        const double f = std::hypot(fx[k], fy[k]);
        s2 += f * f;
        fmax = std::max(fmax, f);
    }
    fmean_contact = nc ? sumfn / nc : 0;
    return std::sqrt(s2 / n);
}

struct DiskInfo {
    int z = 0, zw = 0;
    std::vector<std::string> lines;
};

void describeMode(const Simulation& sim, const Eigen::VectorXd& u) {
    const auto& p = sim.state().particles;
    const auto& c = sim.state().pairs;
    const auto& cp = sim.params().contact;
    const Index n = p.size();
    std::vector<double> m2(n);
    double s2 = 0, s4 = 0;
    for (Index k = 0; k < n; ++k) {
        m2[k] = u[3 * k] * u[3 * k] + u[3 * k + 1] * u[3 * k + 1] + u[3 * k + 2] * u[3 * k + 2];
        s2 += m2[k];
        s4 += m2[k] * m2[k];
    }
    const double pr = s2 * s2 / (n * s4);
    std::printf("  lowest mode: participation ratio (sum|u_k|^2)^2/(N sum|u_k|^4) = %.4f (N = %d, ~%.1f disks)",
                pr, (int)n, pr * n);
    if (u.size() > 3 * n) std::printf("; walls u_right = %.3g, u_top = %.3g", u[3 * n], u[3 * n + 1]);
    std::printf("\n");
    std::vector<Index> order(n);
    for (Index k = 0; k < n; ++k) order[k] = k;
    std::sort(order.begin(), order.end(), [&](Index a, Index b) { return m2[a] > m2[b]; });
    double cum = 0;
    for (int q = 0; q < 6; ++q) {
        const Index k = order[q];
        cum += m2[k];
        int z = 0;
        std::string desc;
        double fsx = 0, fsy = 0;
        for (Index e = 0; e < c.size(); ++e) {
            if (c.i[e] != k && c.j[e] != k) continue;
            const Index o = c.i[e] == k ? c.j[e] : c.i[e];
            const Real dx = p.x[k] - p.x[o], dy = p.y[k] - p.y[o];
            const Real d = std::hypot(dx, dy), del = p.r[k] + p.r[o] - d;
            if (del <= 0) continue;
            ++z;
            char buf[160];
            std::snprintf(buf, sizeof buf, " [disk %d: fn %.3g, normal %.0f deg%s]", (int)o, cp.kn * del,
                          std::atan2(dy, dx) * 180 / kPi, c.status[e] == ContactStatus::Sliding ? ", S" : "");
            desc += buf;
            fsx += cp.kn * del * dx / d;
            fsy += cp.kn * del * dy / d;
        }
        const auto& w = sim.state().walls;
        const Real r = p.r[k];
        const char* names[4] = {"left", "right", "bottom", "top"};
        const Real dels[4] = {r - (p.x[k] - w.x_left), r - (w.x_right - p.x[k]), r - (p.y[k] - w.y_bottom), r - (w.y_top - p.y[k])};
        for (int q2 = 0; q2 < 4; ++q2)
            if (dels[q2] > 0) {
                ++z;
                char buf[80];
                std::snprintf(buf, sizeof buf, " [wall %s: fn %.3g]", names[q2], cp.kn * dels[q2]);
                desc += buf;
            }
        std::printf("   slot %3d r=%.4g |u|^2=%.3f (cum %.3f) u=(%.3f,%.3f,%.3f) z=%d:%s\n", (int)k, p.r[k], m2[k], cum,
                    u[3 * k], u[3 * k + 1], u[3 * k + 2], z, desc.c_str());
    }
}

// u.K.u split into the terms of docs/analyses.md: normal kn a^2, tangential spring kt w^2,
// geometric -(Fn/d) b^2, the Ft terms, the sliding coupling; walls kn.
void splitQuadratic(const Simulation& sim, const Eigen::VectorXd& u) {
    const auto& p = sim.state().particles;
    const auto& c = sim.state().pairs;
    const auto& cp = sim.params().contact;
    const Real mu = sim.drive().mu, rbar = stiffnessRotationScale(sim);
    double tn = 0, tt = 0, tg = 0, tf = 0, ts = 0, tw = 0;
    for (Index k = 0; k < c.size(); ++k) {
        if (c.status[k] == ContactStatus::Open) continue;
        const Index a = c.i[k], b = c.j[k];
        const Real dx = p.x[a] - p.x[b], dy = p.y[a] - p.y[b], rs = p.r[a] + p.r[b];
        const Real d = std::hypot(dx, dy);
        if (d >= rs) continue;
        const Real nx = dx / d, ny = dy / d, tx = -ny, ty = nx, fn = cp.kn * (rs - d);
        const Real dux = u[3 * a] - u[3 * b], duy = u[3 * a + 1] - u[3 * b + 1];
        const Real A = dux * nx + duy * ny, B = dux * tx + duy * ty;
        const Real wa = u[3 * a + 2] / rbar, wb = u[3 * b + 2] / rbar;
        const Real Dd = -p.r[a] * wa - p.r[b] * wb + rs / d * B;
        tn += cp.kn * A * A;
        tg += -(fn / d) * B * B;
        if (!(mu > 0)) continue;
        Real ft;
        if (c.status[k] == ContactStatus::Sliding) {
            const Real s = c.ft[k] != 0 ? std::copysign(Real(1), c.ft[k]) : std::copysign(Real(1), -c.spring[k]);
            ft = s * mu * fn;
            // u.K.u of Ft' = s mu Fn': -(Ft' * (B - la wa - lb wb))... computed from the kernel below
            const Real la = d * p.r[a] / rs, lb = d - la;
            const Real ftd = s * mu * (-cp.kn * A);
            ts += -ftd * (B - la * wa - lb * wb); // the work of Ft' along the tangential slip
        } else {
            ft = -cp.kt * c.spring[k];
            tt += cp.kt * (d / rs) * Dd * Dd; // Ft rate -kt D' along the slip (d/rs) D' of the contact
        }
        // Ft geometric terms: -(turn)(-Ft) n.du ... -> (Ft/d) a b + (a Ft)(r_a wa + r_b wb)/rs
        tf += (ft / d) * A * B + A * ft * (p.r[a] * wa + p.r[b] * wb) / rs;
    }
    const auto& w = sim.state().walls;
    if (w.present) {
        const Index n = p.size();
        for (Index k = 0; k < n; ++k) {
            const Real r = p.r[k];
            if (r - (p.x[k] - w.x_left) > 0) tw += cp.kn * u[3 * k] * u[3 * k];
            if (r - (p.y[k] - w.y_bottom) > 0) tw += cp.kn * u[3 * k + 1] * u[3 * k + 1];
            if (r - (w.x_right - p.x[k]) > 0) tw += cp.kn * std::pow(u[3 * k] - u[3 * n], 2);
            if (r - (w.y_top - p.y[k]) > 0) tw += cp.kn * std::pow(u[3 * k + 1] - u[3 * n + 1], 2);
        }
    }
    std::printf("  u.K.u split: normal kn a^2 %.6g, spring kt w^2 %.6g, geometric -(Fn/d) b^2 %.6g, Ft terms %.6g, "
                "sliding s mu dFn %.6g, walls %.6g; sum %.6g\n",
                tn, tt, tg, tf, ts, tw, tn + tt + tg + tf + ts + tw);
}

// The fix of app/runfile/snapshot_state.cpp applied from outside: the contacts sorted by (id_i, id_j),
// the order rebuildPairs needs to re-attach springs, forces and statuses.
void sortContacts(SnapshotData& d) {
    const std::size_t m = d.contact_fn.size();
    std::vector<std::size_t> o(m);
    for (std::size_t q = 0; q < m; ++q) o[q] = q;
    std::sort(o.begin(), o.end(), [&d](std::size_t u, std::size_t v) {
        return std::pair(d.contact_ij[2 * u], d.contact_ij[2 * u + 1]) < std::pair(d.contact_ij[2 * v], d.contact_ij[2 * v + 1]);
    });
    SnapshotData s = d;
    for (std::size_t q = 0; q < m; ++q) {
        const std::size_t k = o[q];
        for (int c = 0; c < 2; ++c) {
            s.contact_ij[2 * q + c] = d.contact_ij[2 * k + c];
            s.contact_point[2 * q + c] = d.contact_point[2 * k + c];
            s.contact_normal[2 * q + c] = d.contact_normal[2 * k + c];
        }
        s.contact_status[q] = d.contact_status[k];
        s.contact_fn[q] = d.contact_fn[k];
        s.contact_ft[q] = d.contact_ft[k];
    }
    d = s;
}

// Dynamic stability of M x'' = -K x: eigenvalues of M^-1/2 K M^-1/2 (K non-symmetric).
void dynamicSpectrum(const Simulation& sim, const Eigen::MatrixXd& K) {
    const auto& p = sim.state().particles;
    const Real rbar = stiffnessRotationScale(sim);
    const int n = static_cast<int>(K.rows());
    Eigen::VectorXd ms(n);
    for (Index k = 0; k < p.size(); ++k) {
        ms[3 * k] = ms[3 * k + 1] = 1 / std::sqrt(p.mass[k]);
        ms[3 * k + 2] = rbar / std::sqrt(p.inertia[k]);
    }
    for (int q = 3 * p.size(); q < n; ++q) ms[q] = 1 / std::sqrt(sim.params().walls.mass);
    const Eigen::MatrixXd A = ms.asDiagonal() * K * ms.asDiagonal();
    Eigen::EigenSolver<Eigen::MatrixXd> es(A, false);
    const double scale = es.eigenvalues().cwiseAbs().maxCoeff();
    int neg = 0, cplx = 0;
    double re_min = 1e300, im_max = 0;
    for (int q = 0; q < n; ++q) {
        const auto z = es.eigenvalues()[q];
        re_min = std::min(re_min, z.real());
        im_max = std::max(im_max, std::abs(z.imag()));
        neg += z.real() < -1e-10 * scale;
        cplx += std::abs(z.imag()) > 1e-10 * scale;
    }
    std::printf("  M^-1 K (omega^2 of M x'' = -K x): %d with Re < 0 (min Re %.4g), %d complex (max |Im| %.4g; |omega^2|max %.4g)\n",
                neg, re_min, cplx, im_max, scale);
}

State relaxedCopy(const Simulation& sim, const Eigen::VectorXd& u, double amp) {
    State st = sim.state();
    auto& p = st.particles;
    for (Index k = 0; k < p.size(); ++k) {
        p.x[k] += amp * u[3 * k];
        p.y[k] += amp * u[3 * k + 1];
        p.vx[k] = p.vy[k] = p.omega[k] = 0;
    }
    if (st.walls.present) {
        st.walls.x_right += amp * u[3 * p.size()];
        st.walls.y_top += amp * u[3 * p.size() + 1];
        st.walls.v_right = st.walls.v_top = 0;
    }
    // Particle damping, mu = 0, for up to particle_damping_time: the clock is put back to the
    // start of that phase (nothing else depends on it before loading).
    st.protocol.phase = Phase::ParticleDamping;
    st.time = sim.params().prepare.global_damping_time;
    return st;
}

double Hof(const Simulation& s) {
    const auto& w = s.state().walls;
    return s.elasticEnergy() + w.f_applied_x * w.x_right + w.f_applied_y * w.y_top;
}

} // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: modes_probe FILE.h5 STEP [--relax T] [--amp A] [--restore-as-is]\n");
        return 2;
    }
    const std::string file = argv[1];
    const long long step = std::atoll(argv[2]);
    double relax = 0, amp = -1;
    for (int q = 3; q + 1 < argc; ++q) {
        if (!std::strcmp(argv[q], "--relax")) relax = std::atof(argv[q + 1]);
        if (!std::strcmp(argv[q], "--amp")) amp = std::atof(argv[q + 1]);
    }
    h5::Handle f = openRunFile(file);
    SceneParams scene = parseScene(readSceneText(f, file), file + ":/scene");
    SnapshotData d = readSnapshotData(h5::openGroup(f, "snapshots/" + snapshotName(step)));
    bool as_is = false;
    for (int q = 3; q < argc; ++q) as_is |= !std::strcmp(argv[q], "--restore-as-is");
    if (!as_is) sortContacts(d); // else: app/runfile/snapshot_state.cpp as it is (springs lost)
    Simulation sim = simulationFromSnapshot(d, scene, f);
    const auto& p = sim.state().particles;
    const Index n = p.size();
    int ns = 0, nc = 0;
    for (Index k = 0; k < sim.state().pairs.size(); ++k) {
        nc += sim.state().pairs.status[k] != ContactStatus::Open;
        ns += sim.state().pairs.status[k] == ContactStatus::Sliding;
    }
    double fmax, fmean;
    const double frms = residualForce(sim, fmax, fmean);
    std::printf("%s step %lld: t = %.6g, phase %lld, mu = %g, kn = %g, kt = %g, N = %d, contacts %d (sliding %d), "
                "ekin %.3g, f_y/f0 = %.4g\n",
                file.c_str(), step, d.t, static_cast<long long>(d.phase), sim.drive().mu, scene.contact.kn, scene.contact.kt, (int)n, nc, ns,
                sim.kineticEnergy(), d.f_y / scene.walls.f0);
    std::printf("  residual elastic force per disk: rms %.3g, max %.3g (mean contact Fn %.3g)\n", frms, fmax, fmean);

    // The engine's K against this file's re-derivation.
    const Eigen::MatrixXd Ke = Eigen::MatrixXd(assembleStiffness(sim));
    const Eigen::MatrixXd K = denseK(sim, Treat::AsIs);
    std::printf("  |K_engine - K_rederived|_max = %.3g (|K|_max = %.3g)\n", (Ke - K).cwiseAbs().maxCoeff(),
                K.cwiseAbs().maxCoeff());
    const Eig e = symEig(Ke);
    printLowest("  K_sym, lowest 6 (dense)", e, 6);
    // Without the empty rows (rotations without friction, rattlers): exact zero modes.
    std::vector<int> keep;
    for (int q = 0; q < Ke.rows(); ++q)
        if (Ke.row(q).cwiseAbs().maxCoeff() > 0) keep.push_back(q);
    Eigen::MatrixXd Kr(keep.size(), keep.size());
    for (std::size_t q = 0; q < keep.size(); ++q)
        for (std::size_t r = 0; r < keep.size(); ++r) Kr(q, r) = Ke(keep[q], keep[r]);
    const Eig er = symEig(Kr);
    std::printf("  %zu empty rows (exact zero modes) left out; ", Ke.rows() - keep.size());
    printLowest("lowest 6 of the rest", er, 6);
    // The lowest mode (of the rest; in the full layout).
    Eigen::VectorXd u = Eigen::VectorXd::Zero(Ke.rows());
    for (std::size_t q = 0; q < keep.size(); ++q) u[keep[q]] = er.vectors(q, 0);
    describeMode(sim, u);
    std::printf("  u.K.u = %.8g\n", u.dot(Ke * u));
    splitQuadratic(sim, u);
    if (sim.drive().mu > 0) {
        printLowest("  sliding as assembled (s mu dFn)", symEig(denseK(sim, Treat::AsIs)), 4);
        printLowest("  sliding as closed springs kt     ", symEig(denseK(sim, Treat::SlidingClosed)), 4);
        printLowest("  sliding as frictionless          ", symEig(denseK(sim, Treat::SlidingFree)), 4);
        printLowest("  all contacts frictionless (mu=0) ", symEig(denseK(sim, Treat::AllFree)), 4);
        // Eigenvalues of the non-symmetric K itself.
        Eigen::EigenSolver<Eigen::MatrixXd> es(Ke, false);
        double re_min = 1e300;
        int nneg = 0;
        for (int q = 0; q < es.eigenvalues().size(); ++q) {
            re_min = std::min(re_min, es.eigenvalues()[q].real());
            nneg += es.eigenvalues()[q].real() < -1e-9 * K.cwiseAbs().maxCoeff();
        }
        std::printf("  K itself (non-symmetric): smallest real part %.6g, %d with negative real part\n", re_min, nneg);
        dynamicSpectrum(sim, Ke);
        std::printf("  the same with sliding contacts as closed springs:\n");
        dynamicSpectrum(sim, denseK(sim, Treat::SlidingClosed));
    } else {
        // d2H/de2 by central differences against u.K.u; u has no rotations that matter (mu = 0).
        std::vector<double> X(2 * n);
        for (Index k = 0; k < n; ++k) {
            X[2 * k] = p.x[k];
            X[2 * k + 1] = p.y[k];
        }
        const auto& w = sim.state().walls;
        const double h0 = enthalpy(sim, X, w.x_right, w.y_top);
        const double uku = u.dot(Ke * u);
        Real rbar = stiffnessRotationScale(sim);
        for (double eps : {1e-4 * rbar, 1e-5 * rbar, 1e-6 * rbar}) {
            std::vector<double> Xp = X, Xm = X;
            for (Index k = 0; k < n; ++k)
                for (int c = 0; c < 2; ++c) {
                    Xp[2 * k + c] += eps * u[3 * k + c];
                    Xm[2 * k + c] -= eps * u[3 * k + c];
                }
            const double hp = enthalpy(sim, Xp, w.x_right + eps * u[3 * n], w.y_top + eps * u[3 * n + 1]);
            const double hm = enthalpy(sim, Xm, w.x_right - eps * u[3 * n], w.y_top - eps * u[3 * n + 1]);
            std::printf("  FD eps = %.3g: d2H/de2 = %.8g, dH/de = %.4g, u.K.u = %.8g\n", eps, (hp - 2 * h0 + hm) / (eps * eps),
                        (hp - hm) / (2 * eps), uku);
        }
        // Also along a few random directions.
        std::srand(1);
        double worst = 0;
        for (int r = 0; r < 5; ++r) {
            Eigen::VectorXd v(u.size());
            for (int q = 0; q < v.size(); ++q) v[q] = std::rand() / double(RAND_MAX) - 0.5;
            v /= v.norm();
            const double eps = 1e-5 * rbar;
            std::vector<double> Xp = X, Xm = X;
            for (Index k = 0; k < n; ++k)
                for (int c = 0; c < 2; ++c) {
                    Xp[2 * k + c] += eps * v[3 * k + c];
                    Xm[2 * k + c] -= eps * v[3 * k + c];
                }
            const double hp = enthalpy(sim, Xp, w.x_right + eps * v[3 * n], w.y_top + eps * v[3 * n + 1]);
            const double hm = enthalpy(sim, Xm, w.x_right - eps * v[3 * n], w.y_top - eps * v[3 * n + 1]);
            const double fd = (hp - 2 * h0 + hm) / (eps * eps), vkv = v.dot(Ke * v);
            worst = std::max(worst, std::abs(fd - vkv) / std::abs(vkv));
        }
        std::printf("  5 random directions: max |d2H/de2 - v.K.v| / |v.K.v| = %.3g\n", worst);
    }
    if (relax > 0) {
        const double a = amp > 0 ? amp : 1e-4 * stiffnessRotationScale(sim);
        for (double A : {0.0, a, -a}) {
            Simulation s(scene, relaxedCopy(sim, u, A));
            std::vector<double> x0(2 * n);
            for (Index k = 0; k < n; ++k) {
                x0[2 * k] = sim.state().particles.x[k];
                x0[2 * k + 1] = sim.state().particles.y[k];
            }
            // slots of s equal those of sim? rebuildPairs reorders: map by id.
            std::printf("  relax from the snapshot displaced by %.3g u (velocities 0, particle damping %g, mu = 0):\n", A,
                        scene.prepare.particle_damping);
            const double H0 = Hof(sim);
            const double tstart = s.state().time, tend = tstart + relax;
            double next = s.state().time;
            while (s.state().time < tend) {
                if (s.state().time >= next) {
                    // projection of the displacement from the snapshot on u
                    const auto& q = s.state().particles;
                    double proj = 0, dn2 = 0;
                    // u is in the slots of sim; s reordered its disks again: match by id
                    std::vector<Index> slotOfId(n);
                    for (Index k = 0; k < n; ++k) slotOfId[sim.state().particles.id[k]] = k;
                    for (Index k = 0; k < n; ++k) {
                        const Index j = slotOfId[q.id[k]];
                        const double ddx = q.x[k] - x0[2 * j], ddy = q.y[k] - x0[2 * j + 1];
                        proj += ddx * u[3 * j] + ddy * u[3 * j + 1];
                        dn2 += ddx * ddx + ddy * ddy;
                    }
                    proj += (s.state().walls.x_right - sim.state().walls.x_right) * u[3 * n] +
                            (s.state().walls.y_top - sim.state().walls.y_top) * u[3 * n + 1];
                    dn2 += std::pow(s.state().walls.x_right - sim.state().walls.x_right, 2) +
                           std::pow(s.state().walls.y_top - sim.state().walls.y_top, 2);
                    std::printf("    t-t0 = %.3f: H - H_snapshot = %.6g, ekin %.3g, |dx| = %.3g, dx.u = %.3g\n",
                                s.state().time - tstart, Hof(s) - H0, s.kineticEnergy(), std::sqrt(dn2), proj);
                    next += relax / 10;
                }
                s.step();
            }
            const Eigen::MatrixXd Kend = Eigen::MatrixXd(assembleStiffness(s));
            std::vector<int> kp;
            for (int q = 0; q < Kend.rows(); ++q)
                if (Kend.row(q).cwiseAbs().maxCoeff() > 0) kp.push_back(q);
            Eigen::MatrixXd Kq(kp.size(), kp.size());
            for (std::size_t q = 0; q < kp.size(); ++q)
                for (std::size_t r = 0; r < kp.size(); ++r) Kq(q, r) = Kend(kp[q], kp[r]);
            std::printf("    at the end: %zu empty rows; ", Kend.rows() - kp.size());
            printLowest("K_sym lowest 4 of the rest", symEig(Kq), 4);
        }
    }
    return 0;
}
