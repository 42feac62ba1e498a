// The force kernels of the step, specialised at compile time for what a phase models.
//
// The contact law runs over a range of the list as one straight-line loop with selects
// instead of branches, on doubles (or floats) only, so that the compiler vectorises it
// (gathers of the two disks). It writes each pair's shares (the force on i, its opposite
// for j, the two torques) to arrays parallel to the list (PairForces); a second short loop
// sets the statuses and counts their transitions. The per-disk work then takes each disk's
// sum from those arrays in the order of the plain serial scatter loop (first the pairs where
// the disk is j, then those where it is i, each in list order), adds the walls and the
// preparation damping, and gives the second half kick. Every force is added in one fixed
// order: every thread count gives the results of the serial loop bit for bit.
//
// The force pass (forcePass): threads own runs of 64-disk chunks and the pairs whose i is
// theirs (the list is sorted by i). Below 65536 disks (Simulation::refreshScratch) every
// chunk's per-disk work is a second stage after all pairs, and with more than one thread the
// runs are items that the threads take in turn (Simulation::forcePass, ItemQueue in
// parallel.h: each its own range's first); from there on the pass does it
// as soon as all of a chunk's pairs are done, while its shares are in the cache, and only a
// chunk whose disks other threads' pairs read waits for the second stage.
//
// The data they share are in kernel_types.h, the disks' records and the AVX-512 loop that
// reads them in kernel_records.h. Internal to the engine (simulation.cpp and the kernel tests).
#pragma once

#include "contact_law.h"
#include "kernel_records.h"
#include "kernel_types.h"
#include "params.h"
#include "state.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

namespace gs::kernel {

// The contact law of pairs [k0, k1): writes the pairs' spring, status, fn and ft, and their
// forces to `out`; counts transitions and overlaps into `st`, and returns the number of
// sliding pairs. T is the arithmetic (double or float); the centre differences are taken in
// double first, so that float keeps the digits of overlaps of 1e-3 r. `rec` (packRecords of
// every disk, or null): with AVX-512, double pairs go eight at a time through contactBlocks,
// the same operations in the same order on vector registers (the same bits), the range's
// tail as one masked block; every range without records through the loop below.
template <class T, bool Friction, bool Periodic>
inline std::int64_t contactRange(const Particles& p, PairList& c, const ContactParams& cp, Real mu, Real dt,
                                 Real max_overlap, const Geometry& g, [[maybe_unused]] const Real* rec, Index k0,
                                 Index k1, PairForces& out, PairStats& st) {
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
    Real* __restrict bfx = out.fx.data();
    Real* __restrict bfy = out.fy.data();
    Real* __restrict bfxj = out.fx.data() + out.size;
    Real* __restrict bfyj = out.fy.data() + out.size;
    Real* __restrict bti = out.t.data();
    Real* __restrict btj = out.t.data() + out.size;
    Real* __restrict breset = out.reset.data();
    std::int32_t* __restrict code = out.code.data();
    const T kn = T(cp.kn), kt = T(cp.kt), gn = T(cp.gamma_n), gt = T(cp.gamma_t), muT = T(mu), dtT = T(dt);
    const T mov = T(max_overlap);
    constexpr std::int32_t C = 0, S = 1, O = 2;
    std::int64_t over = 0, sliding = 0, cs = 0, sc = 0, so = 0, co = 0, os = 0, oc = 0;
    Index q0 = k0; // where the loop below begins (contactBlocks did the pairs before)
#if GS_RECORD_KERNEL
    if constexpr (std::is_same_v<T, double>)
        if (rec) q0 = contactBlocks<Friction, Periodic>(rec, c, cp, mu, dt, max_overlap, g, k0, k1, out, over, sliding);
#endif
    GS_IVDEP // pairs write only their own slots; the gathers read the disks
    for (Index q = q0; q < k1; ++q) {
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
        // (reciprocals would change every trajectory's round-off).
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
            const Real fxq = Real(fn * nx - ft * ny), fyq = Real(fn * ny + ft * nx);
            bfx[q] = fxq;
            bfy[q] = fyq;
            bfxj[q] = -fxq;
            bfyj[q] = -fyq;
        } else {
            // No spring and no ft: both stay 0 (Simulation zeroes them when a frictionless
            // phase begins: computeForces' prepareModes).
            const Real fxq = Real(fn * nx), fyq = Real(fn * ny);
            bfx[q] = fxq;
            bfy[q] = fyq;
            bfxj[q] = -fxq;
            bfyj[q] = -fyq;
        }
        code[q] = after;
        fn_out[q] = Real(fn);
        if constexpr (Friction) ft_out[q] = Real(ft);
    }
    // The statuses and their transitions (a loop of its own: with the bytes of the statuses in
    // it, the loop above would not vectorise).
    for (Index q = k0; q < k1; ++q) {
        const std::int32_t before = status[q], after = code[q];
        cs += (before == C) & (after == S);
        sc += (before == S) & (after == C);
        so += (before == S) & (after == O);
        co += (before == C) & (after == O);
        os += (before == O) & (after == S);
        oc += (before == O) & (after == C);
        status[q] = static_cast<std::uint8_t>(after);
    }
    st.count[kCS] += cs;
    st.count[kSC] += sc;
    st.count[kSO] += so;
    st.count[kCO] += co;
    st.count[kOS] += os;
    st.count[kOC] += oc;
    st.over += over;
    return sliding;
}

// State::reset_energy's share of the disks [a0, a1) is summed in pieces: blocks of whole
// disks of at most kBlock pairs (a disk with more is cut into pieces of kBlock), each summed
// in eight fixed lanes (pair q of a piece starting at q0 in lane (q - q0) % 8, in list
// order), the lanes then added in turn: the order of its sums since the kernels were first
// vectorised. resetPieces gives the pieces' bounds (derived from the rows once per list).
inline void resetPieces(const Index* row, Index a0, Index a1, std::vector<Index>& bounds) {
    bounds.clear();
    Index d0 = a0;
    while (d0 < a1) {
        Index d1 = d0 + 1;
        while (d1 < a1 && row[d1 + 1] - row[d0] <= kBlock) ++d1;
        for (Index q0 = row[d0]; q0 < row[d1]; q0 += kBlock) bounds.push_back(q0);
        d0 = d1;
    }
    bounds.push_back(row[a1]);
}

// The sum over the pieces of `bounds` (resetPieces, derived once per list: finding them
// anew every step cost 4 % of the step).
inline Real resetEnergy(const std::vector<Index>& bounds, const PairForces& out) {
    const Real* __restrict R = out.reset.data();
    Real reset = 0;
    for (std::size_t k = 0; k + 1 < bounds.size(); ++k) {
        const Index q0 = bounds[k], m = bounds[k + 1] - q0;
        Real lane[8] = {};
        Index q = 0;
        for (; q + 8 <= m; q += 8)
            for (int l = 0; l < 8; ++l) lane[l] += R[q0 + q + l];
        for (int l = 0; q + l < m; ++l) lane[l] += R[q0 + q + l];
        for (int l = 0; l < 8; ++l) reset += lane[l];
    }
    return reset;
}

// Pair pass alone (the kernel tests): the pairs [row[a0], row[a1]) of the disks [a0, a1), into `out`.
template <class T, bool Friction, bool Periodic>
void pairPass(const Particles& p, PairList& c, const Index* row, const ContactParams& cp, Real mu, Real dt,
              Real max_overlap, const Geometry& g, Index a0, Index a1, PairForces& out, PairStats& st,
              const Real* rec = nullptr) {
    const Index k0 = row[a0], k1 = row[a1];
    const std::int64_t sliding =
        contactRange<T, Friction, Periodic>(p, c, cp, mu, dt, max_overlap, g, rec, k0, k1, out, st);
    if constexpr (Friction)
        if (sliding > 0) {
            std::vector<Index> bounds;
            resetPieces(row, a0, a1, bounds);
            st.reset_energy += resetEnergy(bounds, out);
        }
}

// The disks of chunk `chunk`: fx, fy and torque set to the sums of their pairs, in the order
// of the serial scatter loop (minus the pairs where the disk is j, then plus those where it
// is i, each in list order; x + (-f) is x - f exactly). Spin = false (frictionless, and no
// disk turning: Simulation::prepareModes) leaves the torques alone: they are all 0.
template <bool Friction, bool Spin = true>
inline void sumChunk(Particles& p, const PairScratch& s, const PairForces& f, Index chunk) {
    const Real* __restrict pfx = f.fx.data();
    const Real* __restrict pfy = f.fy.data();
    const Real* __restrict pt = f.t.data();
    const std::uint32_t* __restrict entry = s.entry.data();
    Real* __restrict fx = p.fx.data();
    Real* __restrict fy = p.fy.data();
    Real* __restrict tq = p.torque.data();
    const Index b = chunk * kSumChunk, e = std::min<Index>(b + kSumChunk, p.size());
    const Index* __restrict order = s.order.data();
    const Index* __restrict count = s.count.data();
    const std::uint8_t* __restrict lanes = s.lanes.data();
    Index t = s.chunk_entry[chunk];
    for (Index pos = b; pos < e;) {
        const Index a = order[pos], cnt = count[pos];
        if (lanes[pos]) {
            // kLanes disks with cnt pairs each: kLanes independent chains of adds, each in its
            // disk's own order (term u of lane l at entry t + u kLanes + l).
            Real x[kLanes] = {}, y[kLanes] = {}, q[kLanes] = {};
            const std::uint32_t* __restrict g = entry + t;
            for (Index u = 0; u < cnt; ++u, g += kLanes)
                for (Index l = 0; l < kLanes; ++l) {
                    x[l] += pfx[g[l]];
                    y[l] += pfy[g[l]];
                    if constexpr (Friction) q[l] -= pt[g[l]];
                }
            for (Index l = 0; l < kLanes; ++l) {
                const Index d = order[pos + l];
                fx[d] = x[l];
                fy[d] = y[l];
                if constexpr (Spin) tq[d] = q[l];
            }
            t += kLanes * cnt;
            pos += kLanes;
            continue;
        }
        // Two disks with as many pairs are summed side by side: two independent chains of
        // adds instead of one, each in its disk's own order.
        const std::uint32_t* __restrict e1 = entry + t;
        Real x = 0, y = 0, q = 0;
        if (pos + 1 < e && count[pos + 1] == cnt) {
            const Index a2 = order[pos + 1];
            const std::uint32_t* __restrict e2 = e1 + cnt;
            Real x2 = 0, y2 = 0, q2 = 0;
            for (Index u = 0; u < cnt; ++u) {
                const std::uint32_t k = e1[u], k2 = e2[u];
                x += pfx[k];
                y += pfy[k];
                x2 += pfx[k2];
                y2 += pfy[k2];
                if constexpr (Friction) {
                    q -= pt[k];
                    q2 -= pt[k2];
                }
            }
            fx[a2] = x2;
            fy[a2] = y2;
            if constexpr (Spin) tq[a2] = q2;
            t += cnt;
            ++pos;
        } else {
            for (Index u = 0; u < cnt; ++u) {
                const std::uint32_t k = e1[u];
                x += pfx[k];
                y += pfy[k];
                if constexpr (Friction) q -= pt[k];
            }
        }
        fx[a] = x;
        fy[a] = y;
        if constexpr (Spin) tq[a] = q;
        t += cnt;
        ++pos;
    }
}

// The disks' fx, fy and torque: the sums of their pairs only (all chunks).
template <bool Friction, bool Spin = true>
void sumPairs(Particles& p, const PairScratch& s, const PairForces& f) {
    const Index chunks = (p.size() + kSumChunk - 1) / kSumChunk;
    for (Index c = 0; c < chunks; ++c) sumChunk<Friction, Spin>(p, s, f, c);
}

enum class Damping { None, Global, Particle };

// One disk's contact with the walls (Walls kernels), to be summed into the wall totals.
struct WallTouch {
    Index slot;
    Real left, right, bottom, top;
};

// What the per-disk pass needs besides the arrays.
struct AccumulateInput {
    const Walls* walls = nullptr;
    ContactParams contact;
    Real cx = 0, cy = 0;  // global damping: c_g V_cm (force per unit mass)
    Real c = 0;           // particle damping rate
    Real half_dt = 0;     // kick: v += half_dt f / m
    const Real* inv_mass = nullptr; // 1 / m (PairScratch::inv_mass)
    // Ahead kernels (velocity Verlet): the next step's first half kick and drift, as predict
    // would do them, written here instead of to the state (which stays at t): x, y, vx, vy,
    // theta and omega of every disk (theta and omega with Spin only), the records of the next
    // force pass (rec, or null), and each chunk's largest speed and displacement since the
    // rebuild (moves[2 c], moves[2 c + 1], squared, as trackLargestMove has them).
    Real dt = 0;
    Real* ahead[6] = {};
    const Real* x_ref = nullptr;
    const Real* y_ref = nullptr;
    Real* rec = nullptr;
    std::int64_t* moves = nullptr;
};

// Eight flags of one byte each (0 or 1) as one word: flag l at bit 8 l.
inline std::uint64_t flags8(const std::uint8_t* f) {
    static_assert(std::endian::native == std::endian::little);
    std::uint64_t word;
    std::memcpy(&word, f, sizeof word);
    return word;
}

// Per-disk pass over the disks [a0, a1), whose fx, fy and torque hold the sums of their
// pairs (sumChunk): the walls, the damping and (Kick) the second half kick. Wall contacts go
// to `touches` in slot order. In three loops over each run of kSumChunk disks, so that the
// last (every disk) vectorises: the disks overlapping a wall, found with selects; their wall
// forces, one by one (a few disks at the edges); the damping and the kick. Spin = false
// (no friction, no disk turning) leaves the torques and the angular velocities alone. Ahead
// (with Kick): then the next step's half kick and drift into in.ahead (AccumulateInput).
template <bool Friction, bool Spin, bool HasWalls, Damping D, bool Kick, bool Ahead = false>
void accumulate(Particles& p, const AccumulateInput& in, Index a0, Index a1, std::vector<WallTouch>& touches) {
    static_assert(Kick || !Ahead, "the next half kick follows this one");
    const ContactParams cp = in.contact;
    const Real* __restrict x = p.x.data();
    const Real* __restrict y = p.y.data();
    Real* __restrict vx = p.vx.data();
    Real* __restrict vy = p.vy.data();
    Real* __restrict w = p.omega.data();
    const Real* __restrict r = p.r.data();
    const Real* __restrict mass = p.mass.data();
    const Real* __restrict inv_mass = in.inv_mass;
    const Real* __restrict inertia = p.inertia.data();
    Real* __restrict fxo = p.fx.data();
    Real* __restrict fyo = p.fy.data();
    Real* __restrict tqo = p.torque.data();
    const Real half_dt = in.half_dt, cx = in.cx, cy = in.cy, c = in.c, dt = in.dt;
    const Real* __restrict th = p.theta.data();
    Real* __restrict ax = in.ahead[0];
    Real* __restrict ay = in.ahead[1];
    Real* __restrict avx = in.ahead[2];
    Real* __restrict avy = in.ahead[3];
    Real* __restrict ath = in.ahead[4];
    Real* __restrict aw = in.ahead[5];
    const Real* __restrict xr = in.x_ref;
    const Real* __restrict yr = in.y_ref;
    Walls wl{};
    if constexpr (HasWalls) wl = *in.walls;
    // How far disk a reaches into each wall (positive: it touches).
    auto reach = [&](Index a, Real& dl, Real& dr, Real& db, Real& dtp) {
        const Real ra = r[a];
        dl = ra - (x[a] - wl.x_left);
        dr = ra - (wl.x_right - x[a]);
        db = ra - (y[a] - wl.y_bottom);
        dtp = ra - (wl.y_top - y[a]);
    };
    std::uint8_t touching[kSumChunk];
    for (Index b0 = a0; b0 < a1; b0 += kSumChunk) {
        const Index b1 = std::min<Index>(b0 + kSumChunk, a1);
        if constexpr (HasWalls) {
            int any = 0;
            for (Index a = b0; a < b1; ++a) {
                Real dl, dr, db, dtp;
                reach(a, dl, dr, db, dtp);
                const int t = (dl > 0) | (dr > 0) | (db > 0) | (dtp > 0);
                touching[a - b0] = static_cast<std::uint8_t>(t);
                any |= t;
            }
            if (any) {
                // The touching disks in slot order, eight flags a word, instead of a test of each
                // of the 64 (most chunks hold a disk at the left or right wall: the rows of
                // cells run from wall to wall).
                if (b1 - b0 < kSumChunk) std::fill(touching + (b1 - b0), touching + kSumChunk, std::uint8_t(0));
                for (Index w0 = 0; w0 < b1 - b0; w0 += 8)
                    for (std::uint64_t word = flags8(touching + w0); word; word &= word - 1) {
                        const Index a = b0 + w0 + std::countr_zero(word) / 8;
                        Real dl, dr, db, dtp;
                        reach(a, dl, dr, db, dtp);
                        auto press = [&cp](Real delta, Real rate) { return delta > 0 ? wallNormalForce(cp, delta, rate) : Real(0); };
                        const Real left = press(dl, -vx[a]);
                        const Real right = press(dr, vx[a] - wl.v_right);
                        const Real bottom = press(db, -vy[a]);
                        const Real top = press(dtp, vy[a] - wl.v_top);
                        fxo[a] += left - right;
                        fyo[a] += bottom - top;
                        touches.push_back({a, left, right, bottom, top});
                    }
            }
        }
        std::int64_t m2 = 0, ref2 = 0;
        GS_IVDEP // each disk writes only its own elements
        for (Index a = b0; a < b1; ++a) {
            Real fx = fxo[a], fy = fyo[a], tq = Spin ? tqo[a] : Real(0);
            if constexpr (HasWalls) {
                // A disk away from the walls adds 0 - 0 as it always did (-0 becomes +0).
                fx = touching[a - b0] ? fx : fx + (Real(0) - Real(0));
                fy = touching[a - b0] ? fy : fy + (Real(0) - Real(0));
            }
            if constexpr (D == Damping::Global) {
                fx -= cx * mass[a];
                fy -= cy * mass[a];
            } else if constexpr (D == Damping::Particle) {
                fx -= c * mass[a] * vx[a];
                fy -= c * mass[a] * vy[a];
                if constexpr (Spin) tq -= c * inertia[a] * w[a];
            }
            fxo[a] = fx;
            fyo[a] = fy;
            if constexpr (Spin) tqo[a] = tq;
            if constexpr (Kick) {
                const Real im = inv_mass[a]; // 1 / mass[a]
                const Real kx = half_dt * fx * im, ky = half_dt * fy * im;
                vx[a] += kx;
                vy[a] += ky;
                const Real kw = Spin ? half_dt * tq / inertia[a] : Real(0);
                if constexpr (Spin) w[a] += kw;
                if constexpr (Ahead) {
                    // predict's v += h f / m and x += dt v of the next step, as it has them.
                    const Real nvx = vx[a] + kx, nvy = vy[a] + ky;
                    const Real nx = x[a] + dt * nvx, ny = y[a] + dt * nvy;
                    ax[a] = nx;
                    ay[a] = ny;
                    avx[a] = nvx;
                    avy[a] = nvy;
                    if constexpr (Spin) {
                        const Real nw = w[a] + kw;
                        aw[a] = nw;
                        ath[a] = th[a] + dt * nw;
                    }
                    trackLargestMove(nvx, nvy, nx - xr[a], ny - yr[a], m2, ref2);
                }
            }
        }
        if constexpr (Ahead) {
            const Index chunk = b0 / kSumChunk;
            in.moves[2 * chunk] = m2;
            in.moves[2 * chunk + 1] = ref2;
            if (in.rec) {
                const Real* const src[6] = {ax, ay, avx, avy, Spin ? aw : w, r};
                packRecords(src, b0, b1, in.rec);
            }
        }
    }
}

// The per-disk work of one chunk once all its pairs are done: the sums of its disks' pairs,
// then the walls, the damping and the kick. Chosen once per step (a pointer, so that the
// pair pass is not instantiated for every variant of the per-disk pass).
using ChunkFinish = void (*)(Particles&, const PairScratch&, const PairForces&, const AccumulateInput&, Index chunk,
                             std::vector<WallTouch>&);

template <bool Friction, bool Spin, bool HasWalls, Damping D, bool Kick, bool Ahead = false>
void finishChunk(Particles& p, const PairScratch& s, const PairForces& f, const AccumulateInput& in, Index chunk,
                 std::vector<WallTouch>& touches) {
    static_assert(Spin || !Friction, "friction turns the disks");
    sumChunk<Friction, Spin>(p, s, f, chunk);
    const Index a0 = chunk * kSumChunk, a1 = std::min<Index>(a0 + kSumChunk, p.size());
    accumulate<Friction, Spin, HasWalls, D, Kick, Ahead>(p, in, a0, a1, touches);
}

// The force pass of one thread, over the chunks [c0, c1) of disks and the pairs whose i is
// theirs: the contact law in runs of whole vectors (multiples of 8 pairs), and each chunk's
// per-disk work (`finish`) as soon as all its pairs are done, while its shares are still in
// the cache (at a million disks they would otherwise come back from memory). A pair (i, j)
// has j > i, so the pairs still to come never read a finished chunk's disks. A chunk marked
// in `deferred` holds a disk that pairs of another thread's range read (as their j): it is
// finished after all threads are done (the caller's second stage); no `deferred` leaves every
// chunk to that stage. reset_bounds: resetPieces of the range's disks (Friction kernels).
// rec: packRecords of every disk, or null (contactRange).
template <class T, bool Friction, bool Periodic>
void forcePass(Particles& p, PairList& c, const PairScratch& ps, const ContactParams& cp, Real mu, Real dt,
               Real max_overlap, const Geometry& g, const Real* rec, Index c0, Index c1, const char* deferred,
               PairForces& out, PairStats& st, ChunkFinish finish, const AccumulateInput& in,
               std::vector<WallTouch>& touches, const std::vector<Index>& reset_bounds) {
    if (c1 <= c0) return;
    const Index n = p.size();
    const Index* row = ps.row.data();
    auto chunkEnd = [n](Index ch) { return std::min<Index>((ch + 1) * kSumChunk, n); };
    const Index a0 = c0 * kSumChunk, a1 = chunkEnd(c1 - 1);
    const Index k0 = row[a0], k1 = row[a1];
    Index done = k0, next = c0; // pairs done; the next chunk to finish
    std::int64_t sliding = 0;
    if (!deferred) { // every chunk left to the second stage: the pairs in one run
        sliding = contactRange<T, Friction, Periodic>(p, c, cp, mu, dt, max_overlap, g, rec, k0, k1, out, st);
        c1 = c0;
    }
    for (Index ch = c0; ch < c1; ++ch) {
        const Index want = row[chunkEnd(ch)];
        const Index upto = ch + 1 == c1 ? k1 : k0 + (want - k0) / 8 * 8;
        if (upto > done) {
            sliding += contactRange<T, Friction, Periodic>(p, c, cp, mu, dt, max_overlap, g, rec, done, upto, out, st);
            done = upto;
        }
        for (; next < c1 && row[chunkEnd(next)] <= done; ++next)
            if (!deferred[next]) finish(p, ps, out, in, next, touches);
    }
    st.sliding += sliding;
    if constexpr (Friction)
        if (sliding > 0) st.reset_energy += resetEnergy(reset_bounds, out);
}

// The force passes the engine runs are compiled once, in pair_pass.cpp (which can be built
// with flags of its own: GRAINSCOPE_GATHERS in CMakeLists.txt); X(T, Friction, Periodic).
#define GS_FORCE_PASSES(X)                                                                                              \
    X(double, true, true) X(double, true, false) X(double, false, true) X(double, false, false)                        \
    X(float, true, true) X(float, true, false) X(float, false, true) X(float, false, false)
#define GS_DECLARE_FORCE_PASS(T, F, P)                                                                                  \
    extern template void forcePass<T, F, P>(Particles&, PairList&, const PairScratch&, const ContactParams&, Real,      \
                                            Real, Real, const Geometry&, const Real*, Index, Index, const char*,       \
                                            PairForces&, PairStats&, ChunkFinish, const AccumulateInput&,               \
                                            std::vector<WallTouch>&, const std::vector<Index>&);
GS_FORCE_PASSES(GS_DECLARE_FORCE_PASS)
#undef GS_DECLARE_FORCE_PASS

// The rows of the list, the order of the per-disk sums and the inverse masses.
void buildRows(const PairList& c, const Particles& p, PairScratch& s);

} // namespace gs::kernel
