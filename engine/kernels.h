// The force kernels of the step, specialised at compile time for what a phase models.
//
// The pair pass walks the list in blocks of kBlock pairs. Within a block the contact law
// runs as straight-line arithmetic with selects instead of branches on doubles (or floats)
// only, so that the compiler vectorises it (gathers of the two disks); its results stay in
// small arrays in the first-level cache. A scalar loop then adds each pair's force to its
// two disks, in list order: exactly the serial scatter loop, so one thread gives the
// results of the plain loop bit for bit.
//
// Threads own contiguous ranges of disks and the pairs whose i is theirs (the list is
// sorted by i). A pair whose j lies beyond the range adds its share to the thread's spill
// (one entry per disk between the range's end and the farthest j), which the next range
// adds after its own pairs: a given thread count gives one result, whatever the scheduling.
//
// The per-disk pass then adds the spill, the walls and the preparation damping, and gives
// the second half kick.
//
// Internal to the engine (simulation.cpp and the kernel tests).
#pragma once

#include "contact_law.h"
#include "params.h"
#include "state.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace gs::kernel {

constexpr Index kBlock = 128;

// Derived from the pair list (not state): row[a] .. row[a + 1] are the pairs whose i is a.
struct PairScratch {
    std::vector<Index> row;
    std::uint64_t version = ~0ull; // pairs.version of the list described
    Index size = -1;               // its size
};

// Forces on the disks [base, base + fx.size()) from pairs of the range before them.
struct Spill {
    Index base = 0;
    std::vector<Real> fx, fy, tq;
    Index k0 = -1, k1 = -1;        // the pairs it was sized for
    std::uint64_t version = ~0ull; // of the list
};

// What one range of the pair pass found.
struct PairStats {
    std::int64_t count[kTransitionCount] = {};
    std::int64_t over = 0; // pairs overlapping beyond checks.max_overlap
    Real reset_energy = 0; // sum of the pairs' PairForce::reset_energy, in list order
};

struct Geometry {
    Real lx = 0, ly = 0; // periodic box (Periodic kernels)
    Real inv_lx = 0, inv_ly = 0;
};

// Per-pair results of one block, in the first-level cache.
struct Block {
    alignas(64) Real fx[kBlock], fy[kBlock], ti[kBlock], tj[kBlock];
    alignas(64) Real reset[kBlock]; // PairForce::reset_energy (Friction kernels)
    alignas(64) std::int32_t code[kBlock];
    std::int64_t sliding = 0; // pairs of the block on the Coulomb cap (Friction kernels)
};

// The contact law of pairs [k0, k1) (at most kBlock of them) into `out`; writes the
// pairs' spring, fn and ft. T is the arithmetic (double or float); the centre differences
// are taken in double first, so that float keeps the digits of overlaps of 1e-3 r.
template <class T, bool Friction, bool Periodic>
inline std::int64_t contactBlock(const Particles& p, PairList& c, const ContactParams& cp, Real mu, Real dt,
                                 Real max_overlap, const Geometry& g, Index k0, Index k1, Block& out) {
    const Index* __restrict I = c.i.data() + k0;
    const Index* __restrict J = c.j.data() + k0;
    const Real* __restrict x = p.x.data();
    const Real* __restrict y = p.y.data();
    const Real* __restrict vx = p.vx.data();
    const Real* __restrict vy = p.vy.data();
    const Real* __restrict w = p.omega.data();
    const Real* __restrict r = p.r.data();
    Real* __restrict spring = c.spring.data() + k0;
    Real* __restrict fn_out = c.fn.data() + k0;
    Real* __restrict ft_out = c.ft.data() + k0;
    Real* __restrict bfx = out.fx;
    Real* __restrict bfy = out.fy;
    Real* __restrict bti = out.ti;
    Real* __restrict btj = out.tj;
    Real* __restrict breset = out.reset;
    std::int32_t* __restrict code = out.code;
    const T kn = T(cp.kn), kt = T(cp.kt), gn = T(cp.gamma_n), gt = T(cp.gamma_t), muT = T(mu), dtT = T(dt);
    const T mov = T(max_overlap);
    constexpr std::int32_t C = 0, S = 1, O = 2;
    std::int64_t over = 0, sliding = 0;
    const Index m = k1 - k0;
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC ivdep // pairs write only their own slots; the gathers read the disks
#endif
    for (Index q = 0; q < m; ++q) {
        const Index a = I[q], b = J[q];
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
        // Divisions, not reciprocals: the results of the serial loop of before, bit for bit
        // (reciprocals measured no faster: the pass is bound by its gathers).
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
            T sp = T(spring[q]) + rate * dtT;
            T f = -kt * sp - gt * rate;
            const T limit = muT * fn;
            const bool slide = std::abs(f) > limit;
            const T fcap = std::copysign(limit, f);
            const T spcap = -(fcap + gt * rate) / kt;
            f = slide ? fcap : f;
            // The cap's change of the spring's energy, 1/2 kt (D^2 - D*^2) as contact_law.h has it.
            const T du = T(0.5) * kt * (spcap * spcap - sp * sp);
            breset[q] = (touch & slide) ? Real(du) : Real(0);
            sp = slide ? spcap : sp;
            ft = touch ? f : T(0);
            spring[q] = touch ? Real(sp) : Real(0);
            after = touch ? (slide ? S : C) : O;
            sliding += touch & slide;
            const T la = d * ra / rs;
            bti[q] = Real(la * ft);
            btj[q] = Real((d - la) * ft);
            bfx[q] = Real(fn * nx - ft * ny);
            bfy[q] = Real(fn * ny + ft * nx);
        } else {
            spring[q] = 0;
            bfx[q] = Real(fn * nx);
            bfy[q] = Real(fn * ny);
        }
        code[q] = after;
        fn_out[q] = Real(fn);
        ft_out[q] = Real(ft);
    }
    out.sliding = sliding;
    return over;
}

// Pair pass of one thread: the disks [a0, a1) and their pairs [k0, k1) = row[a0] .. row[a1].
// Sets the disks' fx, fy (and torque) to the sum of their pairs of this range in list
// order; shares of disks beyond a1 go to `spill` (base a1, sized for the farthest j).
// Blocks hold whole disks (at most kBlock pairs), so that the sum of each disk's own pairs
// runs in a register: a sum in memory would chain every pair to the store before it.
template <class T, bool Friction, bool Periodic>
void pairPass(Particles& p, PairList& c, const Index* row, const ContactParams& cp, Real mu, Real dt,
              Real max_overlap, const Geometry& g, Index a0, Index a1, Spill& spill, PairStats& st) {
    Real* __restrict fx = p.fx.data();
    Real* __restrict fy = p.fy.data();
    Real* __restrict tq = p.torque.data();
    const Index* __restrict J = c.j.data();
    std::uint8_t* __restrict status = reinterpret_cast<std::uint8_t*>(c.status.data());
    const Index k0 = row[a0], k1 = row[a1];
    for (Index a = a0; a < a1; ++a) fx[a] = fy[a] = tq[a] = 0;
    // The farthest j beyond the range: found once per list (and range), not every step.
    if (spill.version != c.version || spill.base != a1 || spill.k0 != k0 || spill.k1 != k1) {
        Index span = 0;
        for (Index k = k0; k < k1; ++k) span = J[k] - a1 + 1 > span ? J[k] - a1 + 1 : span;
        spill.base = a1;
        spill.k0 = k0;
        spill.k1 = k1;
        spill.version = c.version;
        spill.fx.resize(static_cast<std::size_t>(span));
        spill.fy.resize(static_cast<std::size_t>(span));
        spill.tq.resize(static_cast<std::size_t>(span));
    }
    std::fill(spill.fx.begin(), spill.fx.end(), Real(0));
    std::fill(spill.fy.begin(), spill.fy.end(), Real(0));
    std::fill(spill.tq.begin(), spill.tq.end(), Real(0));
    Real* __restrict sfx = spill.fx.data(); // indexed by disk - a1
    Real* __restrict sfy = spill.fy.data();
    Real* __restrict stq = spill.tq.data();
    std::int64_t cs = 0, sc = 0, so = 0, co = 0, os = 0, oc = 0;
    Real reset = 0;
    constexpr std::int32_t C = 0, S = 1, O = 2;
    Block blk;
    // Pairs [k0_, k1_) of disk a, whose block starts at pair `base`: a's sum in a register.
    auto addPairsOf = [&](Index a, Index k0_, Index k1_, Index base) {
        Real sx = fx[a], sy = fy[a], sq = tq[a];
        for (Index k = k0_; k < k1_; ++k) {
            const Index q = k - base, b = J[k];
            sx += blk.fx[q];
            sy += blk.fy[q];
            if constexpr (Friction) sq -= blk.ti[q];
            if (b < a1) [[likely]] {
                fx[b] -= blk.fx[q];
                fy[b] -= blk.fy[q];
                if constexpr (Friction) tq[b] -= blk.tj[q];
            } else {
                sfx[b - a1] -= blk.fx[q];
                sfy[b - a1] -= blk.fy[q];
                if constexpr (Friction) stq[b - a1] -= blk.tj[q];
            }
        }
        fx[a] = sx;
        fy[a] = sy;
        tq[a] = sq;
    };
    // The statuses of the block's pairs [q0, q1) and their transitions.
    auto statuses = [&](Index q0, Index q1) {
        for (Index k = q0; k < q1; ++k) {
            const std::int32_t before = status[k], after = blk.code[k - q0];
            cs += (before == C) & (after == S);
            sc += (before == S) & (after == C);
            so += (before == S) & (after == O);
            co += (before == C) & (after == O);
            os += (before == O) & (after == S);
            oc += (before == O) & (after == C);
            status[k] = static_cast<std::uint8_t>(after);
        }
    };
    Index d0 = a0;
    while (d0 < a1) {
        // The disks [d0, d1) whose pairs fit in one block (a disk has far fewer than kBlock;
        // one that has more is done in pieces, in order).
        Index d1 = d0 + 1;
        while (d1 < a1 && row[d1 + 1] - row[d0] <= kBlock) ++d1;
        const Index b0 = row[d0], b1 = row[d1];
        for (Index q0 = b0; q0 < b1; q0 += kBlock) {
            const Index q1 = q0 + kBlock < b1 ? q0 + kBlock : b1;
            st.over += contactBlock<T, Friction, Periodic>(p, c, cp, mu, dt, max_overlap, g, q0, q1, blk);
            // The block's share of State::reset_energy: eight sums in fixed lanes (they
            // vectorise, and a chain of adds per pair would cost a tenth of the pass), only for
            // blocks with a pair on the cap.
            if constexpr (Friction)
                if (blk.sliding > 0) {
                    const Index m = q1 - q0, m8 = (m + 7) / 8 * 8;
                    for (Index q = m; q < m8; ++q) blk.reset[q] = 0;
                    Real lane[8] = {};
                    for (Index q = 0; q < m8; q += 8)
                        for (int l = 0; l < 8; ++l) lane[l] += blk.reset[q + l];
                    for (int l = 0; l < 8; ++l) reset += lane[l];
                }
            if (b1 - b0 > kBlock) addPairsOf(d0, q0, q1, q0);
            else
                for (Index a = d0; a < d1; ++a) addPairsOf(a, row[a], row[a + 1], b0);
            statuses(q0, q1);
        }
        d0 = d1;
    }
    st.count[kCS] += cs;
    st.count[kSC] += sc;
    st.count[kSO] += so;
    st.count[kCO] += co;
    st.count[kOS] += os;
    st.count[kOC] += oc;
    st.reset_energy += reset;
}

enum class Damping { None, Global, Particle };

// One disk's contact with the walls (Walls kernels), to be summed into the wall totals.
struct WallTouch {
    Index slot;
    Real left, right, bottom, top;
};

// Adds the shares that `s` holds for the disks [a0, a1).
inline void accumulateSpill(Particles& p, const Spill& s, Index a0, Index a1, bool torque) {
    const Index b = s.base > a0 ? s.base : a0;
    const Index e = a1 < s.base + static_cast<Index>(s.fx.size()) ? a1 : s.base + static_cast<Index>(s.fx.size());
    for (Index a = b; a < e; ++a) {
        p.fx[a] += s.fx[a - s.base];
        p.fy[a] += s.fy[a - s.base];
        if (torque) p.torque[a] += s.tq[a - s.base];
    }
}

// What the per-disk pass needs besides the arrays.
struct AccumulateInput {
    const Walls* walls = nullptr;
    const Spill* spill = nullptr; // of the range before (or none)
    ContactParams contact;
    Real cx = 0, cy = 0;  // global damping: c_g V_cm (force per unit mass)
    Real c = 0;           // particle damping rate
    Real half_dt = 0;     // kick: v += half_dt f / m
};

// Per-disk pass over the disks [a0, a1): the spill of the range before, the walls, the
// damping and (Kick) the second half kick. Wall contacts go to `touches` in slot order.
template <bool Friction, bool HasWalls, Damping D, bool Kick>
void accumulate(Particles& p, const AccumulateInput& in, Index a0, Index a1, std::vector<WallTouch>& touches) {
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
    if (in.spill) accumulateSpill(p, *in.spill, a0, a1, Friction);
    const Real half_dt = in.half_dt, cx = in.cx, cy = in.cy, c = in.c;
    Walls wl{};
    if constexpr (HasWalls) wl = *in.walls;
    for (Index a = a0; a < a1; ++a) {
        Real fx = fxo[a], fy = fyo[a], tq = tqo[a];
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

// row[a] .. row[a + 1]: the pairs whose i is disk a, for n disks.
void buildRows(const PairList& c, Index n, PairScratch& s);

} // namespace gs::kernel
