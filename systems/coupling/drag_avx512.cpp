// AVX-512 particle loop of DragForces; see drag_avx512.hpp for what it computes and why it
// matches the scalar loop bit for bit. Each step names the scalar expression it mirrors
// (coupling.hpp: Stencil::at and DragForces::kernel; drag_laws.hpp: Ergun1952): keep them in step.
#include "systems/coupling/drag_avx512.hpp"
#include "systems/coupling/cell_rows.hpp"
#include "engine/simd_kernel.hpp"

// GCC 12 warns inside its own AVX-512 headers (_mm512_undefined_pd in the masked intrinsics).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>

#include <cstdint>
#include <numbers>

namespace fb::coupling::simd {

namespace {
const fb::simd::KernelSwitch drag_switch{"FLUIDBED_DRAG_KERNEL"};
} // namespace

fb::simd::Kernel drag_kernel() { return drag_switch.get(); }
void set_drag_kernel(fb::simd::Kernel k) { drag_switch.set(k); }

#if defined(__x86_64__) && defined(__GNUC__)
#define FB_AVX512 __attribute__((target("avx512f,avx512vl,avx512bw,avx512dq")))
#define FB_AVX512_INLINE                                                                          \
    __attribute__((target("avx512f,avx512vl,avx512bw,avx512dq"), always_inline)) inline

namespace {

constexpr int lanes = 8;

FB_AVX512_INLINE __m512d mul(__m512d a, __m512d b) { return _mm512_mul_pd(a, b); }
FB_AVX512_INLINE __m512d add(__m512d a, __m512d b) { return _mm512_add_pd(a, b); }
FB_AVX512_INLINE __m512d sub(__m512d a, __m512d b) { return _mm512_sub_pd(a, b); }
FB_AVX512_INLINE __m512d div(__m512d a, __m512d b) { return _mm512_div_pd(a, b); }
FB_AVX512_INLINE __m512d set1(double a) { return _mm512_set1_pd(a); }

// One axis of Stencil::at (trilinear): q = max(-0.5, min((p - lo)/h - 0.5, n - 0.5)), the base
// cell floor(q) and the weight f = q - floor(q) of the cell above. The operand order of min and
// max is that of std::min / std::max, so a NaN position becomes -0.5 as in the scalar code:
// std::min(q, hi) = hi < q ? hi : q = MINPD(hi, q); std::max(-0.5, m) = m > -0.5 ? m : -0.5.
FB_AVX512_INLINE void axis(__m512d p, double lo, double h, int n, __m256i& base, __m512d& f) {
    const __m512d s = sub(div(sub(p, set1(lo)), set1(h)), set1(0.5));
    const __m512d q = _mm512_max_pd(_mm512_min_pd(set1(n - 0.5), s), set1(-0.5));
    const __m256i t = _mm512_cvttpd_epi32(q); // truncation: q >= -0.5
    const __mmask8 below = _mm512_cmp_pd_mask(q, _mm512_cvtepi32_pd(t), _CMP_LT_OQ);
    base = _mm256_mask_sub_epi32(t, below, t, _mm256_set1_epi32(1));
    f = sub(q, _mm512_cvtepi32_pd(base));
}

// std::clamp(b + o, 0, n - 1) * stride.
FB_AVX512_INLINE __m256i cell_axis(__m256i base, int o, int n, int stride) {
    const __m256i v = _mm256_add_epi32(base, _mm256_set1_epi32(o));
    const __m256i c = _mm256_min_epi32(_mm256_max_epi32(v, _mm256_setzero_si256()),
                                       _mm256_set1_epi32(n - 1));
    return _mm256_mullo_epi32(c, _mm256_set1_epi32(stride));
}

// In-register transpose of 8 rows of 8 (row j: particle j's eight sums) into the 8 columns
// (column k: quantity k of the 8 particles): 24 permutes. It replaced a store of the rows and a
// gather per column, whose latency held ~16 % of the loop's samples (perf, packed B bed).
FB_AVX512_INLINE void transpose8(const __m512d r[8], __m512d col[8]) {
    __m512d t[8];
    for (int p = 0; p < 4; ++p) {
        t[2 * p] = _mm512_unpacklo_pd(r[2 * p], r[2 * p + 1]);     // (r_2p,k r_2p+1,k), k even
        t[2 * p + 1] = _mm512_unpackhi_pd(r[2 * p], r[2 * p + 1]); // the same for k odd
    }
    for (int odd = 0; odd < 2; ++odd) {
        const __m512d v0 = _mm512_shuffle_f64x2(t[odd], t[2 + odd], 0x44);
        const __m512d v1 = _mm512_shuffle_f64x2(t[odd], t[2 + odd], 0xEE);
        const __m512d w0 = _mm512_shuffle_f64x2(t[4 + odd], t[6 + odd], 0x44);
        const __m512d w1 = _mm512_shuffle_f64x2(t[4 + odd], t[6 + odd], 0xEE);
        col[0 + odd] = _mm512_shuffle_f64x2(v0, w0, 0x88);
        col[2 + odd] = _mm512_shuffle_f64x2(v0, w0, 0xDD);
        col[4 + odd] = _mm512_shuffle_f64x2(v1, w1, 0x88);
        col[6 + odd] = _mm512_shuffle_f64x2(v1, w1, 0xDD);
    }
}

} // namespace

FB_AVX512 std::size_t drag_rows_avx512(const DragArrays& a, const Grid& g, const LawLanes& law,
                                       bool first, double inv_n, std::size_t begin,
                                       std::size_t end) {
    const int sy = g.n[0], sz = g.n[0] * g.n[1];
    const __m512d pi6 = set1(std::numbers::pi / 6.0), one = set1(1.0), vinv_n = set1(inv_n);
    const __m512d sign = set1(-0.0);
    alignas(64) double w[8][lanes];
    alignas(64) std::int32_t cell[8][lanes];

    std::size_t i = begin;
    for (; i + lanes <= end; i += lanes) {
        // 1. The stencils (Stencil::at) and, per corner c, its cell and weight (DragForces:
        //    w = wx[o0] * wy[o1] * wz[o2], cell = ix[o0] + iy[o1] + iz[o2]).
        __m256i b0, b1, b2;
        __m512d f0, f1, f2;
        axis(_mm512_loadu_pd(a.x0 + i), g.lo[0], g.h[0], g.n[0], b0, f0);
        axis(_mm512_loadu_pd(a.x1 + i), g.lo[1], g.h[1], g.n[1], b1, f1);
        axis(_mm512_loadu_pd(a.x2 + i), g.lo[2], g.h[2], g.n[2], b2, f2);
        const __m512d wx[2] = {sub(one, f0), f0}, wy[2] = {sub(one, f1), f1},
                      wz[2] = {sub(one, f2), f2};
        const __m256i ix[2] = {cell_axis(b0, 0, g.n[0], 1), cell_axis(b0, 1, g.n[0], 1)};
        const __m256i iy[2] = {cell_axis(b1, 0, g.n[1], sy), cell_axis(b1, 1, g.n[1], sy)};
        const __m256i iz[2] = {cell_axis(b2, 0, g.n[2], sz), cell_axis(b2, 1, g.n[2], sz)};
        for (int c = 0; c < 8; ++c) {
            const int o0 = c & 1, o1 = (c >> 1) & 1, o2 = (c >> 2) & 1;
            _mm512_store_pd(w[c], mul(mul(wx[o0], wy[o1]), wz[o2]));
            _mm256_store_si256(reinterpret_cast<__m256i*>(cell[c]),
                               _mm256_add_epi32(_mm256_add_epi32(ix[o0], iy[o1]), iz[o2]));
        }
        // 2. Per particle, acc += w * record over the 8 corners in order (the scalar loop's
        //    five pairs, here one 8-wide and one 2-wide multiply-add).
        __m512d s8[lanes];
        __m128d s2[lanes];
        // Corner by corner, the 8 particles' sums side by side: 8 independent addition chains
        // instead of one particle's chain of 8 dependent additions at a time (each sum still
        // adds its corners in the order c = 0..7).
        for (int j = 0; j < lanes; ++j) {
            s8[j] = _mm512_setzero_pd();
            s2[j] = _mm_setzero_pd();
        }
        // The first eight quantities of a cell are one aligned cache line (an 80-byte record
        // split three lines in four); gp_z is in its own array, its lane 0 the scalar's sum.
        for (int c = 0; c < 8; ++c)
            for (int j = 0; j < lanes; ++j) {
                const std::size_t q = std::size_t(cell[c][j]);
                const __m512d wv = set1(w[c][j]);
                s8[j] = add(s8[j], mul(wv, _mm512_load_pd(a.cell + 8 * q)));
                s2[j] = _mm_add_sd(s2[j], _mm_mul_sd(_mm512_castpd512_pd128(wv), _mm_load_sd(a.cell_gp_z + q)));
            }
        __m512d col[8];
        transpose8(s8, col);
        // The tail's first element (gp_z) of the 8 particles: pairs, then the four lanes.
        __m512d gz = _mm512_castpd128_pd512(_mm_unpacklo_pd(s2[0], s2[1]));
        gz = _mm512_insertf64x2(gz, _mm_unpacklo_pd(s2[2], s2[3]), 1);
        gz = _mm512_insertf64x2(gz, _mm_unpacklo_pd(s2[4], s2[5]), 2);
        gz = _mm512_insertf64x2(gz, _mm_unpacklo_pd(s2[6], s2[7]), 3);
        const __m512d ea = col[0], ra = col[1], ma = col[2];
        const __m512d ua[3] = {col[3], col[4], col[5]};
        const __m512d ga[3] = {col[6], col[7], gz};

        // 3. slip = u(x_a) - v_a, |slip|, the law, K_a = V_a beta/(1-eps), and the forces.
        const __m512d d = _mm512_loadu_pd(a.d + i);
        const __m512d Va = mul(mul(mul(pi6, d), d), d);
        const __m512d s[3] = {sub(ua[0], _mm512_loadu_pd(a.v0 + i)),
                              sub(ua[1], _mm512_loadu_pd(a.v1 + i)),
                              sub(ua[2], _mm512_loadu_pd(a.v2 + i))};
        // slip2 = 0 + s0^2 + s1^2 + s2^2 (0 + x is x for x >= 0).
        const __m512d slip = _mm512_sqrt_pd(add(add(mul(s[0], s[0]), mul(s[1], s[1])), mul(s[2], s[2])));
        __m512d coef = _mm512_setzero_pd();
        __mmask8 scalar_lanes = 0xff;
        if (law.kind != LawLanes::Kind::scalar) {
            // Ergun1952: 150 (1 - eps) mu / (eps d d) + 1.75 rho slip / d.
            coef = add(div(mul(mul(set1(150.0), sub(one, ea)), ma), mul(mul(ea, d), d)),
                       div(mul(mul(set1(1.75), ra), slip), d));
            scalar_lanes = law.kind == LawLanes::Kind::gidaspow
                               ? __mmask8(~_mm512_cmp_pd_mask(ea, set1(law.eps_switch), _CMP_LT_OQ))
                               : __mmask8(0);
        }
        if (scalar_lanes) {
            alignas(64) double e_[lanes], r_[lanes], m_[lanes], d_[lanes], s_[lanes], c_[lanes];
            _mm512_store_pd(e_, ea);
            _mm512_store_pd(r_, ra);
            _mm512_store_pd(m_, ma);
            _mm512_store_pd(d_, d);
            _mm512_store_pd(s_, slip);
            _mm512_store_pd(c_, coef);
            for (int j = 0; j < lanes; ++j)
                if (scalar_lanes >> j & 1)
                    c_[j] = law.coefficient(law.law, e_[j], r_[j], m_[j], d_[j], s_[j]);
            coef = _mm512_load_pd(c_);
        }
        const __m512d Ka = mul(Va, coef);
        const __m512d kn = mul(vinv_n, Ka);
        _mm512_storeu_pd(a.km + i, first ? kn : add(_mm512_loadu_pd(a.km + i), kn));
        const __m512d neg_Va = _mm512_xor_pd(Va, sign); // -Va, exactly
        double* const fd[3] = {a.fd0, a.fd1, a.fd2};
        double* const fm[3] = {a.fm0, a.fm1, a.fm2};
        double* const fp[3] = {a.fp0, a.fp1, a.fp2};
        for (int k = 0; k < 3; ++k) {
            const __m512d F = mul(Ka, s[k]);
            const __m512d Fn = mul(vinv_n, F);
            _mm512_storeu_pd(fd[k] + i, F);
            _mm512_storeu_pd(fm[k] + i, first ? Fn : add(_mm512_loadu_pd(fm[k] + i), Fn));
            _mm512_storeu_pd(fp[k] + i, mul(neg_Va, ga[k]));
        }
    }
    return i;
}

FB_AVX512 std::size_t stencil_bins_avx512(const Grid& g, const double* const x[3],
                                          std::uint32_t* bin, double* const f_out[3],
                                          std::size_t begin, std::size_t end) {
    const __m256i one = _mm256_set1_epi32(1);
    const __m256i nb0 = _mm256_set1_epi32(g.n[0] + 1), nb1 = _mm256_set1_epi32(g.n[1] + 1);
    std::size_t i = begin;
    for (; i + lanes <= end; i += lanes) {
        __m256i b[3];
        __m512d f[3];
        for (int e = 0; e < 3; ++e) {
            axis(_mm512_loadu_pd(x[e] + i), g.lo[e], g.h[e], g.n[e], b[e], f[e]);
            _mm512_storeu_pd(f_out[e] + i, f[e]);
        }
        // The scalar key in size_t, reduced mod 2^32: the same as these 32-bit products.
        const __m256i k = _mm256_add_epi32(
            _mm256_add_epi32(b[0], one),
            _mm256_mullo_epi32(nb0, _mm256_add_epi32(_mm256_add_epi32(b[1], one),
                                                     _mm256_mullo_epi32(nb1, _mm256_add_epi32(b[2], one)))));
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(bin + i), k);
    }
    return i;
}

// GasToCells' rows (cell_rows.hpp), vectorised by GCC from the baseline loop's source.
FB_AVX512_AUTOVEC
void cell_row_avx512(const CellRow& r, std::size_t n) {
    cell_row(r, n);
}

#else

void cell_row_avx512(const CellRow&, std::size_t) {} // never chosen: avx512_supported() is false

std::size_t stencil_bins_avx512(const Grid&, const double* const*, std::uint32_t*,
                                double* const*, std::size_t begin, std::size_t) {
    return begin; // never chosen: avx512_supported() is false
}

std::size_t drag_rows_avx512(const DragArrays&, const Grid&, const LawLanes&, bool, double,
                             std::size_t begin, std::size_t) {
    return begin; // never chosen: avx512_supported() is false
}

#endif

} // namespace fb::coupling::simd
