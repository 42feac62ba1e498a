// The records of the disks (x, y, vx, vy, omega, r side by side, one cache line a disk) and
// the contact law's double loop on AVX-512 registers that reads them (contactBlocks), eight
// pairs a block; GS_RECORD_KERNEL says whether this build has it. Internal to the engine
// (engine/kernels.h, Simulation's predict and force pass).
#pragma once

#include "kernel_types.h"
#include "params.h"

#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>
#define GS_RECORD_KERNEL 1 // the pair pass's double kernel on AVX-512 registers, eight pairs a block
#else
#define GS_RECORD_KERNEL 0
#endif

namespace gs::kernel {

// What the contact law reads of each disk, side by side: x, y, vx, vy, omega and r of slot a
// at rec[kRecord a] .. rec[kRecord a + 5] (64 bytes, one cache line; 64-byte aligned). With
// AVX-512 (GS_RECORD_KERNEL) the double pass loads eight pairs' disks as sixteen vectors and
// transposes them, where the gathers (or on AMD cores 96 scalar loads and their inserts) of
// twelve arrays took most of the loop's instructions. Derived from the state each step
// (Simulation::predict, or the force pass itself when the disks moved otherwise).
constexpr Index kRecord = 8;

#if GS_RECORD_KERNEL
namespace simd {
inline __m512d neg(__m512d a) {
    return _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(a), _mm512_set1_epi64(INT64_MIN)));
}
// std::copysign(mag, sgn), bit for bit.
inline __m512d copysign(__m512d mag, __m512d sgn) {
    const __m512i s = _mm512_set1_epi64(INT64_MIN);
    return _mm512_castsi512_pd(_mm512_or_si512(_mm512_andnot_si512(s, _mm512_castpd_si512(mag)),
                                               _mm512_and_si512(s, _mm512_castpd_si512(sgn))));
}
// Rows r[0..7] of an 8 x 8 block transposed: out[c] holds element c of every row (c < m).
inline void transpose8(const __m512d r[8], __m512d* out, int m) {
    const __m512d t0 = _mm512_unpacklo_pd(r[0], r[1]), t1 = _mm512_unpackhi_pd(r[0], r[1]);
    const __m512d t2 = _mm512_unpacklo_pd(r[2], r[3]), t3 = _mm512_unpackhi_pd(r[2], r[3]);
    const __m512d t4 = _mm512_unpacklo_pd(r[4], r[5]), t5 = _mm512_unpackhi_pd(r[4], r[5]);
    const __m512d t6 = _mm512_unpacklo_pd(r[6], r[7]), t7 = _mm512_unpackhi_pd(r[6], r[7]);
    // t0 = a0 b0 a2 b2 a4 b4 a6 b6, t1 = a1 b1 a3 b3 a5 b5 a7 b7 (a, b: rows 0 and 1)
    const __m512i even = _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0), odd = _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2);
    const __m512d s0 = _mm512_permutex2var_pd(t0, even, t2), s1 = _mm512_permutex2var_pd(t1, even, t3);
    const __m512d s2 = _mm512_permutex2var_pd(t0, odd, t2), s3 = _mm512_permutex2var_pd(t1, odd, t3);
    const __m512d s4 = _mm512_permutex2var_pd(t4, even, t6), s5 = _mm512_permutex2var_pd(t5, even, t7);
    const __m512d s6 = _mm512_permutex2var_pd(t4, odd, t6), s7 = _mm512_permutex2var_pd(t5, odd, t7);
    // s0 = a0 b0 c0 d0 a4 b4 c4 d4, s1 = a1 .. d1 a5 .. d5, s2 = a2 .. a6 .., s3 = a3 .. a7 ..
    const __m512i lo = _mm512_set_epi64(11, 10, 9, 8, 3, 2, 1, 0), hi = _mm512_set_epi64(15, 14, 13, 12, 7, 6, 5, 4);
    const __m512d* s[4][2] = {{&s0, &s4}, {&s1, &s5}, {&s2, &s6}, {&s3, &s7}};
    for (int c = 0; c < m; ++c)
        out[c] = _mm512_permutex2var_pd(*s[c % 4][0], c < 4 ? lo : hi, *s[c % 4][1]);
}
// The records of disks idx[0..7]: x, y, vx, vy, omega, r, each as a vector of eight lanes.
inline void loadRecords8(const Real* __restrict rec, const Index* __restrict idx, __m512d out[6]) {
    __m512d r[8];
    for (int l = 0; l < 8; ++l) r[l] = _mm512_load_pd(rec + kRecord * static_cast<std::ptrdiff_t>(idx[l]));
    transpose8(r, out, 6);
}
} // namespace simd
#endif

// Storage for the records of n disks, 64-byte aligned (the pass's aligned loads).
struct Records {
    std::vector<Real> buf;
    // The records' start, for n disks (the contents are kept when n is unchanged).
    Real* reserve(Index n) {
        const auto need = static_cast<std::size_t>(n) * kRecord + kRecord;
        if (buf.size() != need) buf.assign(need, 0);
        const auto addr = reinterpret_cast<std::uintptr_t>(buf.data());
        return buf.data() + ((64 - addr % 64) % 64) / sizeof(Real);
    }
};

// The records of the disks [a0, a1) from six arrays: x, y, vx, vy, omega, r.
inline void packRecords(const Real* const src[6], Index a0, Index a1, Real* __restrict rec) {
    Index a = a0;
#if GS_RECORD_KERNEL
    for (; a + 8 <= a1; a += 8) {
        __m512d r[8], out[8];
        for (int f = 0; f < 6; ++f) r[f] = _mm512_loadu_pd(src[f] + a);
        r[6] = r[7] = _mm512_setzero_pd();
        simd::transpose8(r, out, 8);
        for (int l = 0; l < 8; ++l) _mm512_store_pd(rec + kRecord * static_cast<std::ptrdiff_t>(a + l), out[l]);
    }
#endif
    for (; a < a1; ++a) {
        Real* __restrict q = rec + kRecord * static_cast<std::ptrdiff_t>(a);
        for (int f = 0; f < 6; ++f) q[f] = src[f][a];
        q[6] = q[7] = 0;
    }
}

// The records of the disks [a0, a1) from the state.
inline void packRecords(const Particles& p, Index a0, Index a1, Real* __restrict rec) {
    const Real* const src[6] = {p.x.data(), p.y.data(), p.vx.data(), p.vy.data(), p.omega.data(), p.r.data()};
    packRecords(src, a0, a1, rec);
}

#if GS_RECORD_KERNEL
// contactRange's loop for double on AVX-512, over the pairs [k0, k1) in blocks of eight, the
// last (fewer than eight) as one masked block: the two disks of each pair from the records
// (packRecords), every other operation as the loop of contactRange has it, in its order (the
// same bits: no contraction, the same divisions and square root, selects as masks). Returns
// k1. (A tail through contactRange's scalar loop cost 16 % of the contact law at two threads
// on the paper's loading: the items taken in turn end every few hundred pairs.)
// GCC 12's intrinsics start from _mm512_undefined_pd(), which it calls used uninitialised
// once they are inlined into the block lambda below: a false alarm, silenced here only.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#endif
template <bool Friction, bool Periodic>
inline Index contactBlocks(const Real* __restrict rec, PairList& c, const ContactParams& cp, Real mu, Real dt,
                           Real max_overlap, const Geometry& g, Index k0, Index k1, PairForces& out,
                           std::int64_t& over, std::int64_t& sliding) {
    using namespace simd;
    const Index* __restrict I = c.i.data();
    const Index* __restrict J = c.j.data();
    Real* __restrict spring = c.spring.data();
    Real* __restrict fn_out = c.fn.data();
    Real* __restrict ft_out = c.ft.data();
    Real* __restrict bfx = out.fx.data();
    Real* __restrict bfy = out.fy.data();
    Real* __restrict bfxj = out.fx.data() + out.size;
    Real* __restrict bfyj = out.fy.data() + out.size;
    Real* __restrict bti = out.t.data();
    Real* __restrict btj = out.t.data() + out.size;
    Real* __restrict breset = out.reset.data();
    std::int32_t* __restrict code = out.code.data();
    const __m512d kn = _mm512_set1_pd(cp.kn), kt = _mm512_set1_pd(cp.kt), gn = _mm512_set1_pd(cp.gamma_n);
    const __m512d gt = _mm512_set1_pd(cp.gamma_t), muv = _mm512_set1_pd(mu), dtv = _mm512_set1_pd(dt);
    const __m512d mkt = _mm512_set1_pd(-cp.kt), half_kt = _mm512_set1_pd(Real(0.5) * cp.kt);
    const __m512d mov = _mm512_set1_pd(max_overlap), zero = _mm512_setzero_pd();
    const __m512d lx = _mm512_set1_pd(g.lx), ly = _mm512_set1_pd(g.ly);
    const __m512d ilx = _mm512_set1_pd(g.inv_lx), ily = _mm512_set1_pd(g.inv_ly);
    const __m256i C = _mm256_set1_epi32(0), S = _mm256_set1_epi32(1), O = _mm256_set1_epi32(2);
    // Pairs q .. q + 7 whose disks are ia[0..7] and ja[0..7], the lanes of `m` only stored
    // and counted (a tail block's other lanes repeat its first pair).
    auto block = [&]<bool Tail>(Index q, const Index* ia, const Index* ja, __mmask8 m) __attribute__((always_inline)) {
        auto store = [m](Real* to, __m512d v) {
            if constexpr (Tail) _mm512_mask_storeu_pd(to, m, v);
            else _mm512_storeu_pd(to, v);
        };
        __m512d A[6], B[6]; // x, y, vx, vy, omega, r of the pairs' i and j
        loadRecords8(rec, ia, A);
        loadRecords8(rec, ja, B);
        __m512d dx = _mm512_sub_pd(A[0], B[0]), dy = _mm512_sub_pd(A[1], B[1]);
        if constexpr (Periodic) {
            constexpr int kNearest = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;
            dx = _mm512_sub_pd(dx, _mm512_mul_pd(lx, _mm512_roundscale_pd(_mm512_mul_pd(dx, ilx), kNearest)));
            dy = _mm512_sub_pd(dy, _mm512_mul_pd(ly, _mm512_roundscale_pd(_mm512_mul_pd(dy, ily), kNearest)));
        }
        const __m512d ra = A[5], rb = B[5];
        const __m512d rs = _mm512_add_pd(ra, rb);
        const __m512d d2 = _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy));
        const __mmask8 touch = _mm512_cmp_pd_mask(d2, _mm512_mul_pd(rs, rs), _CMP_LT_OQ);
        const __m512d d = _mm512_sqrt_pd(d2);
        const __m512d nx = _mm512_div_pd(dx, d), ny = _mm512_div_pd(dy, d);
        const __m512d delta = _mm512_sub_pd(rs, d);
        const __m512d dvx = _mm512_sub_pd(A[2], B[2]), dvy = _mm512_sub_pd(A[3], B[3]);
        const __m512d vn = _mm512_add_pd(_mm512_mul_pd(dvx, nx), _mm512_mul_pd(dvy, ny));
        __m512d fn = _mm512_sub_pd(_mm512_mul_pd(kn, delta), _mm512_mul_pd(gn, vn));
        fn = _mm512_mask_mov_pd(fn, _mm512_cmp_pd_mask(fn, zero, _CMP_LT_OQ), zero);
        fn = _mm512_maskz_mov_pd(touch, fn);
        const __m512d excess = _mm512_sub_pd(delta, _mm512_mul_pd(mov, _mm512_min_pd(ra, rb)));
        over += std::popcount(static_cast<unsigned>(m & touch & _mm512_cmp_pd_mask(excess, zero, _CMP_GT_OQ)));
        __m256i after = _mm256_mask_mov_epi32(O, touch, C);
        __m512d ft = zero;
        if constexpr (Friction) {
            const __m512d vt = _mm512_add_pd(_mm512_mul_pd(dvx, neg(ny)), _mm512_mul_pd(dvy, nx));
            const __m512d rate = _mm512_add_pd(_mm512_sub_pd(_mm512_mul_pd(neg(ra), A[4]), _mm512_mul_pd(rb, B[4])),
                                               _mm512_mul_pd(_mm512_div_pd(rs, d), vt));
            const __m512d sp0 = Tail ? _mm512_maskz_loadu_pd(m, spring + q) : _mm512_loadu_pd(spring + q);
            __m512d sp = _mm512_add_pd(sp0, _mm512_mul_pd(rate, dtv));
            __m512d f = _mm512_sub_pd(_mm512_mul_pd(mkt, sp), _mm512_mul_pd(gt, rate));
            const __m512d limit = _mm512_mul_pd(muv, fn);
            const __mmask8 slide = _mm512_cmp_pd_mask(_mm512_abs_pd(f), limit, _CMP_GT_OQ);
            const __m512d fcap = copysign(limit, f);
            const __m512d spcap = _mm512_div_pd(neg(_mm512_add_pd(fcap, _mm512_mul_pd(gt, rate))), kt);
            f = _mm512_mask_mov_pd(f, slide, fcap);
            const __m512d du =
                _mm512_mul_pd(half_kt, _mm512_sub_pd(_mm512_mul_pd(spcap, spcap), _mm512_mul_pd(sp, sp)));
            const __mmask8 ts = touch & slide;
            store(breset + q, _mm512_maskz_mov_pd(ts, du));
            sp = _mm512_mask_mov_pd(sp, slide, spcap);
            ft = _mm512_maskz_mov_pd(touch, f);
            store(spring + q, _mm512_maskz_mov_pd(touch, sp));
            after = _mm256_mask_mov_epi32(after, ts, S);
            sliding += std::popcount(static_cast<unsigned>(m & ts));
            const __m512d la = _mm512_div_pd(_mm512_mul_pd(d, ra), rs);
            store(bti + q, _mm512_mul_pd(la, ft));
            store(btj + q, _mm512_mul_pd(_mm512_sub_pd(d, la), ft));
            const __m512d fxq = _mm512_sub_pd(_mm512_mul_pd(fn, nx), _mm512_mul_pd(ft, ny));
            const __m512d fyq = _mm512_add_pd(_mm512_mul_pd(fn, ny), _mm512_mul_pd(ft, nx));
            store(bfx + q, fxq);
            store(bfy + q, fyq);
            store(bfxj + q, neg(fxq));
            store(bfyj + q, neg(fyq));
        } else {
            const __m512d fxq = _mm512_mul_pd(fn, nx), fyq = _mm512_mul_pd(fn, ny);
            store(bfx + q, fxq);
            store(bfy + q, fyq);
            store(bfxj + q, neg(fxq));
            store(bfyj + q, neg(fyq));
        }
        if constexpr (Tail) _mm256_mask_storeu_epi32(code + q, m, after);
        else _mm256_storeu_si256(reinterpret_cast<__m256i*>(code + q), after);
        store(fn_out + q, fn);
        if constexpr (Friction) store(ft_out + q, ft);
    };
    Index q = k0;
    for (; q + 8 <= k1; q += 8) block.template operator()<false>(q, I + q, J + q, 0xff);
    if (q < k1) { // the last pairs, fewer than eight, as one masked block
        Index ia[8], ja[8];
        for (int l = 0; l < 8; ++l) {
            ia[l] = I[q + (q + l < k1 ? l : 0)];
            ja[l] = J[q + (q + l < k1 ? l : 0)];
        }
        block.template operator()<true>(q, ia, ja, static_cast<__mmask8>((1u << (k1 - q)) - 1));
        q = k1;
    }
    return q;
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#endif

} // namespace gs::kernel
