// The force kernels of the step, specialised at compile time for what a phase models.
//
// The pair pass computes every listed pair on its own (no writes to the disks), so it
// runs on any number of threads and the compiler can vectorise it: gathers of the two
// disks, then straight-line arithmetic with selects instead of branches. Each pair
// stores its force on i and both torques in arrays parallel to the list.
//
// The accumulate pass then sums, for each disk, its pairs in list order (exactly the
// order of a serial scatter loop, so the result does not depend on the thread count),
// adds the walls and the preparation damping, and gives the second half kick.
//
// Internal to the engine (simulation.cpp and the kernel tests).
#pragma once

#include "contact_law.h"
#include "params.h"
#include "state.h"

#include <cmath>
#include <cstdint>
#include <vector>

namespace gs::kernel {

// Per-pair results of the last pair pass (not state: recomputed from the state).
struct PairScratch {
    std::vector<Real> fx, fy;   // force on i (j gets the opposite)
    std::vector<Real> tq;       // torques: tq[2k] on i, tq[2k + 1] on j (torque -= tq)
    // Incidence of the list: the pairs of disk a are inc[first[a]] .. inc[first[a + 1] - 1],
    // each as 2k (a is pair k's i) or 2k + 1 (a is its j), in increasing k: the order in
    // which a serial loop over the pairs would add them.
    std::vector<Index> first, inc;
    std::vector<std::int32_t> code;   // status after the pass (0 C, 1 S, 2 O), before it is stored
    std::uint64_t version = ~0ull; // pairs.version of the list described
    Index size = -1;               // its size
};

// What one range of the pair pass found.
struct PairStats {
    std::int64_t count[kTransitionCount] = {};
    std::int64_t over = 0; // pairs overlapping beyond checks.max_overlap
};

struct Geometry {
    Real lx = 0, ly = 0;         // periodic box (Periodic kernels)
    Real inv_lx = 0, inv_ly = 0;
};

// Pair pass over [k0, k1). T is the arithmetic of the contact law (double or float);
// the centre differences are taken in double first, so that float keeps the digits of
// overlaps of 1e-3 r (the difference of two positions of order 1 would lose them).
template <class T, bool Friction, bool Periodic>
void pairPass(const Particles& p, PairList& c, PairScratch& s, const ContactParams& cp, Real mu, Real dt,
              Real max_overlap, const Geometry& g, Index k0, Index k1, PairStats& st) {
    const Index* __restrict I = c.i.data();
    const Index* __restrict J = c.j.data();
    const Real* __restrict x = p.x.data();
    const Real* __restrict y = p.y.data();
    const Real* __restrict vx = p.vx.data();
    const Real* __restrict vy = p.vy.data();
    const Real* __restrict w = p.omega.data();
    const Real* __restrict r = p.r.data();
    Real* __restrict spring = c.spring.data();
    Real* __restrict fn_out = c.fn.data();
    Real* __restrict ft_out = c.ft.data();
    std::uint8_t* __restrict status = reinterpret_cast<std::uint8_t*>(c.status.data());
    Real* __restrict pfx = s.fx.data();
    Real* __restrict pfy = s.fy.data();
    Real* __restrict ptq = s.tq.data();
    const T kn = T(cp.kn), kt = T(cp.kt), gn = T(cp.gamma_n), gt = T(cp.gamma_t), muT = T(mu), dtT = T(dt);
    const T mov = T(max_overlap);
    std::int32_t* __restrict code = s.code.data();
    std::int64_t over = 0;
    constexpr std::int32_t C = 0, S = 1, O = 2;
    // 1. The contact law, on doubles (or floats) only: one vector width for the whole loop.
#pragma GCC ivdep // pairs write only their own slots; the gathers read the disks
    for (Index k = k0; k < k1; ++k) {
        const Index a = I[k], b = J[k];
        Real dxd = x[a] - x[b], dyd = y[a] - y[b];
        if constexpr (Periodic) {
            dxd -= g.lx * std::nearbyint(dxd * g.inv_lx);
            dyd -= g.ly * std::nearbyint(dyd * g.inv_ly);
        }
        const T dx = T(dxd), dy = T(dyd);
        const T ra = T(r[a]), rb = T(r[b]);
        const T rs = ra + rb;
        const T d2 = dx * dx + dy * dy;
        const bool touch = d2 < rs * rs;
        const T d = std::sqrt(d2);
        const T nx = dx / d, ny = dy / d;
        const T delta = rs - d;
        const T dvx = T(vx[a]) - T(vx[b]), dvy = T(vy[a]) - T(vy[b]);
        const T vn = dvx * nx + dvy * ny;
        T fn = kn * delta - gn * vn;
        fn = fn < 0 ? T(0) : fn;
        fn = touch ? fn : T(0);
        const T excess = delta - mov * (ra < rb ? ra : rb);
        over += touch & (excess > 0);
        std::int32_t after = touch ? C : O;
        T ft = 0;
        if constexpr (Friction) {
            const T tx = -ny, ty = nx;
            const T vt = dvx * tx + dvy * ty;
            const T rate = -ra * T(w[a]) - rb * T(w[b]) + rs / d * vt;
            T sp = T(spring[k]) + rate * dtT;
            T f = -kt * sp - gt * rate;
            const T limit = muT * fn;
            const bool slide = std::abs(f) > limit;
            const T fcap = std::copysign(limit, f);
            const T spcap = -(fcap + gt * rate) / kt;
            f = slide ? fcap : f;
            sp = slide ? spcap : sp;
            ft = touch ? f : T(0);
            spring[k] = touch ? Real(sp) : Real(0);
            after = touch ? (slide ? S : C) : O;
            const T la = d * ra / rs;
            ptq[2 * k] = Real(la * ft);
            ptq[2 * k + 1] = Real((d - la) * ft);
        } else {
            spring[k] = 0;
        }
        code[k] = after;
        fn_out[k] = Real(fn);
        ft_out[k] = Real(ft);
        if constexpr (Friction) {
            pfx[k] = Real(fn * nx - ft * ny);
            pfy[k] = Real(fn * ny + ft * nx);
        } else {
            pfx[k] = Real(fn * nx);
            pfy[k] = Real(fn * ny);
        }
    }
    // 2. The status and its transitions, on small integers.
    std::int64_t cs = 0, sc = 0, so = 0, co = 0, os = 0, oc = 0;
    for (Index k = k0; k < k1; ++k) {
        const std::int32_t before = status[k], after = code[k];
        status[k] = static_cast<std::uint8_t>(after);
        cs += (before == C) & (after == S);
        sc += (before == S) & (after == C);
        so += (before == S) & (after == O);
        co += (before == C) & (after == O);
        os += (before == O) & (after == S);
        oc += (before == O) & (after == C);
    }
    st.count[kCS] += cs;
    st.count[kSC] += sc;
    st.count[kSO] += so;
    st.count[kCO] += co;
    st.count[kOS] += os;
    st.count[kOC] += oc;
    st.over += over;
}

enum class Damping { None, Global, Particle };

// One disk's contact with the walls (Walls kernels), to be summed into the wall totals.
struct WallTouch {
    Index slot;
    Real left, right, bottom, top;
};

// What the accumulate pass needs besides the arrays.
struct AccumulateInput {
    const Walls* walls = nullptr;
    ContactParams contact;
    Real cx = 0, cy = 0;  // global damping: c_g V_cm (force per unit mass)
    Real c = 0;           // particle damping rate
    Real half_dt = 0;     // kick: v += half_dt f / m
};

// Accumulate pass over the disks [a0, a1): pair sums in list order, walls, damping, and
// (Kick) the second half kick. Wall contacts are appended to `touches` in slot order.
template <bool Friction, bool HasWalls, Damping D, bool Kick>
void accumulate(Particles& p, const PairScratch& s, const AccumulateInput& in, Index a0, Index a1,
                std::vector<WallTouch>& touches) {
    const Index* __restrict first = s.first.data();
    const Index* __restrict inc = s.inc.data();
    const Real* __restrict pfx = s.fx.data();
    const Real* __restrict pfy = s.fy.data();
    const Real* __restrict ptq = s.tq.data();
    const ContactParams cp = in.contact;
    const Real* __restrict x = p.x.data();
    const Real* __restrict y = p.y.data();
    Real* __restrict vx = p.vx.data();
    Real* __restrict vy = p.vy.data();
    Real* __restrict w = p.omega.data();
    const Real* __restrict r = p.r.data();
    const Real* __restrict mass = p.mass.data();
    const Real* __restrict inertia = p.inertia.data();
    Real* __restrict fxo = p.fx.data();
    Real* __restrict fyo = p.fy.data();
    Real* __restrict tqo = p.torque.data();
    const Real half_dt = in.half_dt, cx = in.cx, cy = in.cy, c = in.c;
    Walls wl{};
    if constexpr (HasWalls) wl = *in.walls;
    for (Index a = a0; a < a1; ++a) {
        Real fx = 0, fy = 0, tq = 0;
        const Index e1 = first[a + 1];
        for (Index e = first[a]; e < e1; ++e) {
            const Index q = inc[e], k = q >> 1;
            const Real sign = Real(1 - 2 * (q & 1)); // j receives the opposite force: x + (-y) == x - y
            fx += sign * pfx[k];
            fy += sign * pfy[k];
            if constexpr (Friction) tq -= ptq[q];
        }
        if constexpr (HasWalls) {
            const Real ra = r[a];
            const Real dl = ra - (x[a] - wl.x_left), dr = ra - (wl.x_right - x[a]);
            const Real db = ra - (y[a] - wl.y_bottom), dtp = ra - (wl.y_top - y[a]);
            if (dl > 0 || dr > 0 || db > 0 || dtp > 0) [[unlikely]] {
                auto press = [&cp](Real delta, Real rate) { return delta > 0 ? wallNormalForce(cp, delta, rate) : Real(0); };
                const Real left = press(dl, -vx[a]);
                const Real right = press(dr, vx[a] - wl.v_right);
                const Real bottom = press(db, -vy[a]);
                const Real top = press(dtp, vy[a] - wl.v_top);
                fx += left - right;
                fy += bottom - top;
                touches.push_back({a, left, right, bottom, top});
            } else {
                fx += Real(0) - Real(0); // as a disk away from the walls always did (-0 becomes +0)
                fy += Real(0) - Real(0);
            }
        }
        if constexpr (D == Damping::Global) {
            fx -= cx * mass[a];
            fy -= cy * mass[a];
        } else if constexpr (D == Damping::Particle) {
            fx -= c * mass[a] * vx[a];
            fy -= c * mass[a] * vy[a];
            tq -= c * inertia[a] * w[a];
        }
        fxo[a] = fx;
        fyo[a] = fy;
        tqo[a] = tq;
        if constexpr (Kick) {
            const Real im = 1 / mass[a];
            vx[a] += half_dt * fx * im;
            vy[a] += half_dt * fy * im;
            w[a] += half_dt * tq / inertia[a];
        }
    }
}

// Builds the incidence of the list (row, jrow, jpair) for n disks.
void buildIncidence(const PairList& c, Index n, PairScratch& s);

} // namespace gs::kernel
