// AVX-512 contact block for the linear spring-dashpot law; see contacts_avx512.hpp for what it
// computes and why it matches the scalar loop bit for bit. Each step below names the scalar
// expression it mirrors (particle_contacts.hpp, linear_spring_dashpot.hpp): keep them in step.
#include "systems/dem/contacts_avx512.hpp"

#include "systems/dem/vec3.hpp"
#include "systems/dem/wall_geometry.hpp"

// GCC 12 warns inside its own AVX-512 headers (_mm512_undefined_pd in the masked intrinsics).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <algorithm>
#include <bit>
#include <limits>
#include <immintrin.h>

namespace fb::dem::simd {

namespace {
const fb::simd::KernelSwitch contact_switch{"FLUIDBED_CONTACT_KERNEL"};
} // namespace

Kernel contact_kernel() {
    return contact_switch.get();
}

void set_contact_kernel(Kernel k) {
    contact_switch.set(k);
}

#if defined(__x86_64__) && defined(__GNUC__)
#define FB_AVX512 __attribute__((target("avx512f,avx512vl,avx512bw,avx512dq")))
// The stages that fill and read a chunk are compiled as opaque units (noipa): no inlining into
// each other and no interprocedural assumptions about the chunk between them. Why: with
// accumulate_walls inlined into lsd_walls_avx512, GCC 12 at -O1 and above deleted its whole
// loop (every wall force and spring lost; -O0 kept it, and so did dropping the spring
// write-back `a.spring[3 * w][i]`, or -fno-ipa-modref -fno-ipa-pure-const -fno-ipa-reference
// together). The cause inside GCC was not pinned down; a call per chunk of 256 contacts costs
// nothing, and the tests compare every bit against the scalar loops.
#define FB_AVX512_STAGE __attribute__((target("avx512f,avx512vl,avx512bw,avx512dq"), noipa))
#define FB_AVX512_INLINE                                                                           \
    __attribute__((target("avx512f,avx512vl,avx512bw,avx512dq"), always_inline)) inline

namespace {

// Touching entries of a run of rows, compacted; and their results. 8 spare lanes so that a
// full-width store of a compressed vector never runs past the end.
constexpr int chunk_cap = 256;
constexpr int lanes = 8;
// The spring prefetch distance: 640 entries (~130 rows, 7.7 KB of springs). 80 was enough while
// the springs sat in L3 (the B bed, 4.2 MB of them); the study's A bed has 16 MB, and from memory
// 640 ahead gave its contact loop 0.86-1.0 (median 0.92, 7 pairs), the B bed 1.00.
constexpr std::uint32_t ahead_entries = 640;
constexpr std::size_t wall_ahead = 16;      // the wall loop's, in near-wall particles

struct Chunk {
    alignas(64) std::uint32_t e[chunk_cap + lanes];
    alignas(64) std::uint32_t i[chunk_cap + lanes];
    alignas(64) std::uint32_t j[chunk_cap + lanes];
    alignas(64) double dx0[chunk_cap + lanes], dx1[chunk_cap + lanes], dx2[chunk_cap + lanes];
    alignas(64) double ri[chunk_cap + lanes], rj[chunk_cap + lanes];
    // The owner's state, broadcast per row in the compaction (a store per row is far cheaper
    // than a gather per 8 contacts), and the stored spring, deinterleaved from the contiguous
    // history there; evaluate() writes the new spring in its place.
    alignas(64) double vi0[chunk_cap + lanes], vi1[chunk_cap + lanes], vi2[chunk_cap + lanes];
    alignas(64) double wi0[chunk_cap + lanes], wi1[chunk_cap + lanes], wi2[chunk_cap + lanes];
    alignas(64) double imi[chunk_cap + lanes];
    alignas(64) double s0[chunk_cap + lanes], s1[chunk_cap + lanes], s2[chunk_cap + lanes];
    // Per contact, one line: F x y z, n x F_t x y z, 0, 0 (accumulate() scales n x F_t by the
    // owner's or the partner's radius on its way into BlockArrays::acc).
    alignas(64) double R[(chunk_cap + lanes) * acc_stride];
};

// The row being accumulated, carried from one chunk to the next: its owner, the running sums
// fi, ci of the scalar loop (lanes 0-2 and 3-5), and the owner's accumulators as they were at
// its first contact.
struct Row {
    std::uint32_t i = ~std::uint32_t{0};
    __m512d sum = {};
    __m512d base = {};
    alignas(64) double spare[acc_stride] = {}; // accumulate()'s store before a row's end
};

FB_AVX512_INLINE __m512d mul(__m512d a, __m512d b) {
    return _mm512_mul_pd(a, b);
}

FB_AVX512_INLINE __m512d add(__m512d a, __m512d b) {
    return _mm512_add_pd(a, b);
}

FB_AVX512_INLINE __m512d sub(__m512d a, __m512d b) {
    return _mm512_sub_pd(a, b);
}

FB_AVX512_INLINE __m512d
dot(__m512d a0, __m512d a1, __m512d a2, __m512d b0, __m512d b1, __m512d b2) {
    return add(add(mul(a0, b0), mul(a1, b1)), mul(a2, b2)); // a.x*b.x + a.y*b.y + a.z*b.z
}

// Gathers by eight scalar loads instead of VGATHERDPD: on this machine kind (2 cores of an AMD
// EPYC, 48 KiB L1D and 1 MiB L2 per core) the gathers of the partners' positions, velocities and
// spins held ~40 % of the samples of both stages, and the loads, two to a 128-bit half, then
// three inserts, made the whole step 1.065x faster on the A bed and 1.10x on the B bed (session
// 34). The indices are spilled once per eight entries and serve every column of them. Lanes off
// m must hold a valid index (every caller gives them 0 or the row's owner) and return +0.0, as
// the masked gather did.
struct Idx8 {
    alignas(32) std::uint32_t k[lanes];
};

FB_AVX512_INLINE Idx8 spill(__m256i idx) {
    Idx8 r;
    _mm256_store_si256(reinterpret_cast<__m256i*>(r.k), idx);
    return r;
}

FB_AVX512_INLINE __m512d gather(__mmask8 m, const Idx8& ix, const double* base) {
    const __m128d p0 = _mm_loadh_pd(_mm_load_sd(base + ix.k[0]), base + ix.k[1]);
    const __m128d p1 = _mm_loadh_pd(_mm_load_sd(base + ix.k[2]), base + ix.k[3]);
    const __m128d p2 = _mm_loadh_pd(_mm_load_sd(base + ix.k[4]), base + ix.k[5]);
    const __m128d p3 = _mm_loadh_pd(_mm_load_sd(base + ix.k[6]), base + ix.k[7]);
    const __m256d lo = _mm256_insertf128_pd(_mm256_castpd128_pd256(p0), p1, 1);
    const __m256d hi = _mm256_insertf128_pd(_mm256_castpd128_pd256(p2), p3, 1);
    return _mm512_maskz_mov_pd(m, _mm512_insertf64x4(_mm512_castpd256_pd512(lo), hi, 1));
}

// LinearSpringDashpot::evaluate on eight lanes, operation for operation, for the lanes of m:
// in n (unit normal), v (v_rel), delta, m_ab, mu_f (per lane: a frictionless wall has 0) and the
// stored spring s; out the new spring s, the tangential force ft and f_n (force = ft - f_n n).
// Returns the sliding lanes.
FB_AVX512_INLINE __mmask8 lsd_lanes(const LsdConstants& law,
                                    double dt,
                                    __mmask8 m,
                                    __m512d mu_f,
                                    __m512d n0,
                                    __m512d n1,
                                    __m512d n2,
                                    __m512d v0,
                                    __m512d v1,
                                    __m512d v2,
                                    __m512d delta,
                                    __m512d m_ab,
                                    __m512d& s0,
                                    __m512d& s1,
                                    __m512d& s2,
                                    __m512d& ft0,
                                    __m512d& ft1,
                                    __m512d& ft2,
                                    __m512d& f_n) {
    const __m512d zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0);
    const __m512d h = _mm512_set1_pd(dt);
    const __m512d k_n = _mm512_set1_pd(law.k_n), neg_k_t = _mm512_set1_pd(-law.k_t);
    const __m512d c_n = _mm512_set1_pd(law.c_n), c_t = _mm512_set1_pd(law.c_t);
    const __m512d neg_inv_k_t = _mm512_set1_pd(-1.0 / law.k_t);
    // The law: v_n = n . v_rel, v_t = v_rel - v_n n.
    const __m512d v_n = dot(n0, n1, n2, v0, v1, v2);
    const __m512d vt0 = sub(v0, mul(v_n, n0)), vt1 = sub(v1, mul(v_n, n1)),
                  vt2 = sub(v2, mul(v_n, n2));
    // Rotation into the tangent plane, for s2_old > 0 only.
    const __m512d s2_old = dot(s0, s1, s2, s0, s1, s2);
    const __mmask8 has = _mm512_mask_cmp_pd_mask(m, s2_old, zero, _CMP_GT_OQ);
    if (has) {
        const __m512d inv_s2 = _mm512_div_pd(one, s2_old);
        const __m512d s_n = dot(n0, n1, n2, s0, s1, s2);
        const __m512d p0 = sub(s0, mul(s_n, n0)), p1 = sub(s1, mul(s_n, n1)),
                      p2 = sub(s2, mul(s_n, n2)); // spring -= s_n * n
        const __m512d x = mul(mul(s_n, s_n), inv_s2);
        // 1 + x (0.5 + x (0.375 + x 0.3125))
        const __m512d g =
            add(one,
                mul(x,
                    add(_mm512_set1_pd(0.5),
                        mul(x, add(_mm512_set1_pd(0.375), mul(x, _mm512_set1_pd(0.3125)))))));
        const __mmask8 small = _mm512_mask_cmp_pd_mask(has, x, _mm512_set1_pd(1e-4), _CMP_LT_OQ);
        const __mmask8 big = has & __mmask8(~small);
        // Lanes with a spring: projected; the series where x is small.
        s0 = _mm512_mask_blend_pd(has, s0, p0);
        s1 = _mm512_mask_blend_pd(has, s1, p1);
        s2 = _mm512_mask_blend_pd(has, s2, p2);
        s0 = _mm512_mask_mul_pd(s0, small, g, p0);
        s1 = _mm512_mask_mul_pd(s1, small, g, p1);
        s2 = _mm512_mask_mul_pd(s2, small, g, p2);
        if (big) { // the exact root: rare (a turn of more than ~0.6 degrees in one step)
            const __m512d s2_new = dot(p0, p1, p2, p0, p1, p2);
            const __mmask8 nz = _mm512_mask_cmp_pd_mask(big, s2_new, zero, _CMP_GT_OQ);
            const __m512d r = _mm512_sqrt_pd(_mm512_div_pd(s2_old, s2_new));
            s0 = _mm512_mask_mul_pd(s0, nz, r, p0);
            s1 = _mm512_mask_mul_pd(s1, nz, r, p1);
            s2 = _mm512_mask_mul_pd(s2, nz, r, p2);
        }
    }
    s0 = add(s0, mul(h, vt0)); // spring += dt * v_t
    s1 = add(s1, mul(h, vt1));
    s2 = add(s2, mul(h, vt2));
    const __m512d sqrt_m = _mm512_sqrt_pd(m_ab);
    const __m512d eta_n = mul(c_n, sqrt_m), eta_t = mul(c_t, sqrt_m);
    f_n = add(mul(k_n, delta), mul(eta_n, v_n));
    // f_t = -k_t spring - eta_t v_t
    ft0 = sub(mul(neg_k_t, s0), mul(eta_t, vt0));
    ft1 = sub(mul(neg_k_t, s1), mul(eta_t, vt1));
    ft2 = sub(mul(neg_k_t, s2), mul(eta_t, vt2));
    const __m512d limit = mul(mu_f, _mm512_abs_pd(f_n));
    const __m512d ftt = dot(ft0, ft1, ft2, ft0, ft1, ft2);
    const __mmask8 slide = _mm512_mask_cmp_pd_mask(m, ftt, mul(limit, limit), _CMP_GT_OQ);
    if (slide) { // Coulomb: scale F_t to the limit, reset the spring to match it
        const __m512d r = _mm512_div_pd(limit, _mm512_sqrt_pd(ftt));
        ft0 = _mm512_mask_mul_pd(ft0, slide, r, ft0);
        ft1 = _mm512_mask_mul_pd(ft1, slide, r, ft1);
        ft2 = _mm512_mask_mul_pd(ft2, slide, r, ft2);
        s0 = _mm512_mask_mul_pd(s0, slide, neg_inv_k_t, add(ft0, mul(eta_t, vt0)));
        s1 = _mm512_mask_mul_pd(s1, slide, neg_inv_k_t, add(ft1, mul(eta_t, vt1)));
        s2 = _mm512_mask_mul_pd(s2, slide, neg_inv_k_t, add(ft2, mul(eta_t, vt2)));
    }
    return slide;
}

// Eight contacts' six results (one vector per component, lane = contact) as eight lines of
// BlockArrays::acc's layout: an 8 x 8 transpose with two zero rows, 22 shuffles; only moves.
FB_AVX512_INLINE void
store_lines(double* out, __m512d a0, __m512d a1, __m512d a2, __m512d a3, __m512d a4, __m512d a5) {
    const __m512d z = _mm512_setzero_pd();
    // t: pairs of components per contact, contacts (0,2,4,6) in lo, (1,3,5,7) in hi
    const __m512d t0 = _mm512_unpacklo_pd(a0, a1), t1 = _mm512_unpackhi_pd(a0, a1);
    const __m512d t2 = _mm512_unpacklo_pd(a2, a3), t3 = _mm512_unpackhi_pd(a2, a3);
    const __m512d t4 = _mm512_unpacklo_pd(a4, a5), t5 = _mm512_unpackhi_pd(a4, a5);
    // u: 128-bit lanes regrouped, contacts (0,4) (2,6) (1,5) (3,7)
    const __m512d u0 = _mm512_shuffle_f64x2(t0, t2, 0x88), u1 = _mm512_shuffle_f64x2(t0, t2, 0xdd);
    const __m512d u2 = _mm512_shuffle_f64x2(t1, t3, 0x88), u3 = _mm512_shuffle_f64x2(t1, t3, 0xdd);
    const __m512d u4 = _mm512_shuffle_f64x2(t4, z, 0x88), u5 = _mm512_shuffle_f64x2(t4, z, 0xdd);
    const __m512d u6 = _mm512_shuffle_f64x2(t5, z, 0x88), u7 = _mm512_shuffle_f64x2(t5, z, 0xdd);
    _mm512_store_pd(out + 0 * acc_stride, _mm512_shuffle_f64x2(u0, u4, 0x88));
    _mm512_store_pd(out + 4 * acc_stride, _mm512_shuffle_f64x2(u0, u4, 0xdd));
    _mm512_store_pd(out + 2 * acc_stride, _mm512_shuffle_f64x2(u1, u5, 0x88));
    _mm512_store_pd(out + 6 * acc_stride, _mm512_shuffle_f64x2(u1, u5, 0xdd));
    _mm512_store_pd(out + 1 * acc_stride, _mm512_shuffle_f64x2(u2, u6, 0x88));
    _mm512_store_pd(out + 5 * acc_stride, _mm512_shuffle_f64x2(u2, u6, 0xdd));
    _mm512_store_pd(out + 3 * acc_stride, _mm512_shuffle_f64x2(u3, u7, 0x88));
    _mm512_store_pd(out + 7 * acc_stride, _mm512_shuffle_f64x2(u3, u7, 0xdd));
}

// Evaluate contacts [0, n) of the chunk: springs written back, forces and torque arms stored.
// Uniform: every particle has the radius and inverse mass of particle 0 (BlockArrays::uniform),
// so r_i, r_j and m_ab are the same constants in every lane, computed as the general path does.
template <bool Uniform>
FB_AVX512_STAGE void evaluate(
    Chunk& c, int n, const BlockArrays& in, const LsdConstants& law, double dt, ContactStats& acc) {
    const BlockArrays a = in; // a local copy: the stores below cannot alias its pointers
    const __m512d one = _mm512_set1_pd(1.0), mu_f = _mm512_set1_pd(law.mu_f);
    double max_ratio = acc.max_overlap_ratio;
    // Uniform: 0.5 * d and 1 / (1/m + 1/m), the general path's operations on equal values.
    const __m512d r_all = _mm512_set1_pd(Uniform ? 0.5 * a.dia[0] : 0.0);
    const __m512d m_ab_all = _mm512_set1_pd(Uniform ? 1.0 / (a.inv_mass[0] + a.inv_mass[0]) : 0.0);
    __m512d max_delta = _mm512_set1_pd(-std::numeric_limits<double>::infinity());
    for (int k = 0; k < n; k += lanes) {
        const __mmask8 m = n - k >= lanes ? __mmask8(0xff) : __mmask8((1u << (n - k)) - 1);
        const Idx8 jv = spill(_mm256_maskz_loadu_epi32(m, c.j + k));
        const __m512d dx0 = _mm512_maskz_loadu_pd(m, c.dx0 + k);
        const __m512d dx1 = _mm512_maskz_loadu_pd(m, c.dx1 + k);
        const __m512d dx2 = _mm512_maskz_loadu_pd(m, c.dx2 + k);
        const __m512d ri = Uniform ? r_all : _mm512_maskz_loadu_pd(m, c.ri + k);
        const __m512d rj = Uniform ? r_all : _mm512_maskz_loadu_pd(m, c.rj + k);
        // Masked-off lanes compute on zeros (inf and NaN, never stored or counted).
        const __m512d d2 = dot(dx0, dx1, dx2, dx0, dx1, dx2);
        const __m512d dist = _mm512_sqrt_pd(d2);
        const __m512d inv_d2 = _mm512_div_pd(one, d2);
        const __m512d sn = mul(dist, inv_d2); // nrm = (dist * inv_d2) * dx
        const __m512d n0 = mul(sn, dx0), n1 = mul(sn, dx1), n2 = mul(sn, dx2);
        // v_rel = (vi - vj) + cross(ri * wi + rj * wj, nrm)
        const __m512d a0 = add(mul(ri, _mm512_loadu_pd(c.wi0 + k)), mul(rj, gather(m, jv, a.w0)));
        const __m512d a1 = add(mul(ri, _mm512_loadu_pd(c.wi1 + k)), mul(rj, gather(m, jv, a.w1)));
        const __m512d a2 = add(mul(ri, _mm512_loadu_pd(c.wi2 + k)), mul(rj, gather(m, jv, a.w2)));
        const __m512d v0 = add(sub(_mm512_loadu_pd(c.vi0 + k), gather(m, jv, a.u0)),
                               sub(mul(a1, n2), mul(a2, n1)));
        const __m512d v1 = add(sub(_mm512_loadu_pd(c.vi1 + k), gather(m, jv, a.u1)),
                               sub(mul(a2, n0), mul(a0, n2)));
        const __m512d v2 = add(sub(_mm512_loadu_pd(c.vi2 + k), gather(m, jv, a.u2)),
                               sub(mul(a0, n1), mul(a1, n0)));
        const __m512d delta = sub(add(ri, rj), dist); // rsum - dist
        const __m512d m_ab =
            Uniform
                ? m_ab_all
                : _mm512_div_pd(one, add(_mm512_loadu_pd(c.imi + k), gather(m, jv, a.inv_mass)));
        __m512d s0 = _mm512_loadu_pd(c.s0 + k), s1 = _mm512_loadu_pd(c.s1 + k),
                s2 = _mm512_loadu_pd(c.s2 + k);
        __m512d ft0, ft1, ft2, f_n;
        const __mmask8 slide = lsd_lanes(
            law, dt, m, mu_f, n0, n1, n2, v0, v1, v2, delta, m_ab, s0, s1, s2, ft0, ft1, ft2, f_n);
        _mm512_storeu_pd(c.s0 + k, s0); // written to the history by accumulate()
        _mm512_storeu_pd(c.s1 + k, s1);
        _mm512_storeu_pd(c.s2 + k, s2);
        // force = f_t - f_n n;  c = n x f_t; one line per contact
        store_lines(c.R + acc_stride * std::size_t(k),
                    sub(ft0, mul(f_n, n0)),
                    sub(ft1, mul(f_n, n1)),
                    sub(ft2, mul(f_n, n2)),
                    sub(mul(n1, ft2), mul(n2, ft1)),
                    sub(mul(n2, ft0), mul(n0, ft2)),
                    sub(mul(n0, ft1), mul(n1, ft0)));
        // delta / min(d_i, d_j), with d = 2 r exactly. Uniform: one divisor, and a correctly
        // rounded division by a positive constant is monotonic, so the largest quotient is the
        // largest delta's (divided once, below).
        if constexpr (Uniform) {
            max_delta = _mm512_mask_max_pd(max_delta, m, max_delta, delta);
        } else {
            const __m512d ratio =
                _mm512_div_pd(delta, mul(_mm512_set1_pd(2.0), _mm512_min_pd(ri, rj)));
            max_ratio = std::max(max_ratio, _mm512_mask_reduce_max_pd(m, ratio));
        }
        acc.contacts += std::popcount(static_cast<unsigned>(m));
        acc.sliding += std::popcount(static_cast<unsigned>(slide));
    }
    if constexpr (Uniform) {
        if (n > 0)
            max_ratio = std::max(max_ratio, _mm512_reduce_max_pd(max_delta) / (2.0 * r_all[0]));
    }
    acc.max_overlap_ratio = max_ratio;
}

// Add the chunk's results in list order, as the scalar loop does: the partner's reaction
// directly when it is below direct_end (this block or the next), else into its crossing slot;
// the owner's into its row sum, which goes into the owner's accumulator at the row's last
// contact. Branch-free over the rows: at a row's first contact the sums restart from +0.0 and
// the accumulator is read (nothing writes it between then and the row's end: its partners all
// have larger indices), and the row's total goes into the accumulator at the contact where the
// next one belongs to another row, or at the chunk's end (c.i[n] is a sentinel), where a row
// that goes on in the next chunk is stored once more at its true end. A branch on "new row"
// mispredicted about once per particle.
template <bool Uniform>
FB_AVX512_STAGE void
accumulate(const Chunk& c, int n, const BlockArrays& in, std::size_t direct_end, Row& row_io) {
    const BlockArrays a = in; // a local copy: the stores below cannot alias its pointers
    double* const acc = a.acc;
    const __m512d zero = _mm512_setzero_pd();
    // The reaction on the partner: -F, +r_j c, as the line times (-1, -1, -1, r_j, r_j, r_j, ..).
    // -1 * F is -F exactly, and x + (-y) is the IEEE x - y: the scalar loop's f_j -= F bit for
    // bit. The owner's row sum goes in as (F, r_i c), the sum times (1, 1, 1, r_i, r_i, r_i, ..);
    // a crossing slot holds (F, r_j c).
    const __m512d minus = _mm512_set1_pd(-1.0), plus = _mm512_set1_pd(1.0);
    const double r0 = 0.5 * a.dia[0]; // Uniform: every radius, as the other stages compute it
    const __m512d pj_all = _mm512_mask_mov_pd(minus, 0x38, _mm512_set1_pd(r0));
    const __m512d pi_all = _mm512_mask_mov_pd(plus, 0x38, _mm512_set1_pd(r0));
    std::uint32_t prev = row_io.i;
    __m512d sum = row_io.sum, base = row_io.base;
    double* const spare = row_io.spare;
    for (int q = 0; q < n; ++q) {
        const std::uint32_t i = c.i[q], j = c.j[q];
        const auto first = static_cast<__mmask8>(-static_cast<int>(i != prev));
        const auto last = static_cast<__mmask8>(-static_cast<int>(c.i[q + 1] != i));
        prev = i;
        const __m512d r = _mm512_load_pd(c.R + acc_stride * std::size_t(q));
        const __m512d pj =
            Uniform ? pj_all : _mm512_mask_broadcastsd_pd(minus, 0x38, _mm_load_sd(c.rj + q));
        const __m512d pi =
            Uniform ? pi_all : _mm512_mask_broadcastsd_pd(plus, 0x38, _mm_load_sd(c.ri + q));
        float* spring = a.spring + 3 * std::size_t{c.e[q]};
        spring[0] = static_cast<float>(c.s0[q]);
        spring[1] = static_cast<float>(c.s1[q]);
        spring[2] = static_cast<float>(c.s2[q]);
        if (j < direct_end) {
            double* const aj = acc + acc_stride * std::size_t{j};
            _mm512_store_pd(aj, _mm512_add_pd(_mm512_load_pd(aj), _mm512_mul_pd(r, pj)));
        } else {
            _mm512_mask_storeu_pd(a.crossing + 6 * std::size_t{a.slot[c.e[q]]},
                                  0x3f,
                                  _mm512_mask_mul_pd(r, 0x38, r, pj));
        }
        double* const ai = acc + acc_stride * std::size_t{i};
        base = _mm512_mask_mov_pd(base, first, _mm512_load_pd(ai));
        // fi = 0 at the row's start, then fi += F: (first ? +0 : fi) + F
        sum = _mm512_add_pd(_mm512_mask_mov_pd(sum, first, zero), r);
        // f[i] += fi at the row's last contact; before it, into a spare line. A masked store
        // to ai instead (mask empty but at the end) made the next contact's load of ai wait
        // for it: a load cannot take its data from a masked store.
        // The address is picked by a mask, not a branch (GCC made `last ? ai : spare` a branch,
        // mispredicted about once a row); the empty asm hides the mask's origin from it.
        auto pick = static_cast<std::uintptr_t>(0) - static_cast<std::uintptr_t>(last & 1u);
        asm("" : "+r"(pick));
        const auto ai_bits = reinterpret_cast<std::uintptr_t>(ai);
        const auto spare_bits = reinterpret_cast<std::uintptr_t>(spare);
        _mm512_store_pd(reinterpret_cast<double*>(spare_bits ^ ((ai_bits ^ spare_bits) & pick)),
                        _mm512_add_pd(base, _mm512_mul_pd(sum, pi)));
    }
    row_io.i = prev;
    row_io.sum = sum;
    row_io.base = base;
}

// Lines [zeroed, to) cleared, zeroed moved up to `to` (nothing when to <= zeroed).
FB_AVX512_INLINE void clear_up_to(double* acc, std::size_t to, std::size_t& zeroed) {
    if (to > zeroed) {
        std::fill(acc + acc_stride * zeroed, acc + acc_stride * to, 0.0);
        zeroed = to;
    }
}

// Clear the lines up to the largest index the sums of chunk c touch (its last owner, as rows
// increase, and its partners), never at or past zero_end, before accumulate() adds to them
// (lsd_block_avx512; n > 0).
FB_AVX512_INLINE void
clear_lines(const Chunk& c, int n, double* acc, std::size_t zero_end, std::size_t& zeroed) {
    __m512i top = _mm512_set1_epi32(int(c.i[n - 1]));
    for (int q = 0; q < n; q += 16) {
        const __mmask16 m = n - q >= 16 ? __mmask16(0xffff) : __mmask16((1u << (n - q)) - 1);
        top = _mm512_mask_max_epu32(top, m, top, _mm512_maskz_loadu_epi32(m, c.j + q));
    }
    clear_up_to(acc,
                std::min<std::size_t>(
                    zero_end,
                    std::size_t{static_cast<std::uint32_t>(_mm512_reduce_max_epu32(top))} + 1),
                zeroed);
}

// The owners' values of eight entries: lane k belongs to row i0 + r_k. Rows i0 .. i0 + span are
// consecutive, so when span < 8 one load of span + 1 values and a permute give all eight (the
// common case: a row has ~5 entries); a group that spans more rows (empty rows between) gathers.
struct Owners {
    std::size_t i0 = 0;
    __mmask8 rows = 0; // the rows i0 .. i0 + span (span < 8)
    bool wide = false; // span >= 8: gather by index instead
    __m512i r;         // r_k, 64-bit
    __m256i index;     // i0 + r_k, 32-bit
};

FB_AVX512_INLINE __m512d owner_values(const Owners& o, __mmask8 m, const double* base) {
    if (o.wide)
        return gather(m, spill(o.index), base);
    return _mm512_permutexvar_pd(o.r, _mm512_maskz_loadu_pd(o.rows, base + o.i0));
}

} // namespace

namespace {

template <bool Uniform>
FB_AVX512 ContactStats block_loop(const BlockArrays& in,
                                  const LsdConstants& law,
                                  double dt,
                                  std::size_t begin,
                                  std::size_t end,
                                  std::size_t direct_end,
                                  std::size_t zero_end,
                                  std::size_t& zeroed_io,
                                  ContactStats acc) {
    const BlockArrays a = in; // a local copy: the stores below cannot alias its pointers
    Chunk c;
    std::size_t zeroed = zeroed_io;
    Row row;
    int cnt = 0;
    const __m256i iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    const __m512d half = _mm512_set1_pd(0.5), zero = _mm512_setzero_pd();
    const __m512d r_all = _mm512_set1_pd(Uniform ? 0.5 * a.dia[0] : 0.0); // 0.5 * d, as below
    // The block's list entries eight at a time, across row boundaries (rows average ~5 entries:
    // one group per row left ~40 % of the lanes idle in the gathers below).
    const std::uint32_t e_first = a.offset[begin], e_last = a.offset[end];
    for (std::uint32_t e = e_first; e < e_last; e += lanes) {
        if (cnt > chunk_cap - lanes) {
            evaluate<Uniform>(c, cnt, a, law, dt, acc);
            clear_lines(c, cnt, a.acc, zero_end, zeroed);
            c.i[cnt] = ~std::uint32_t{0}; // the end of the chunk ends its last row
            accumulate<Uniform>(c, cnt, a, direct_end, row);
            cnt = 0;
        }
        // The springs are the largest stream of the loop (12 B per list entry, read and written
        // each step): ask for those ahead_entries on while this group is worked on.
        if (e + ahead_entries + lanes <= e_last) {
            const char* sp =
                reinterpret_cast<const char*>(a.spring + 3 * std::size_t{e + ahead_entries});
            _mm_prefetch(sp, _MM_HINT_T0);
            _mm_prefetch(sp + 95, _MM_HINT_T0);
            // And the list's other per-entry streams: the partner indices, the owners and the
            // touching flags. In order, yet the hardware did not keep up with them beside the
            // springs (the load of the indices held 12 % of this loop's samples): asked for
            // here, the whole step went 1.05x faster on the A bed, 1.02x on the B bed (session 34).
            const std::uint32_t f = e + ahead_entries;
            _mm_prefetch(reinterpret_cast<const char*>(a.neighbor + f), _MM_HINT_T0);
            _mm_prefetch(reinterpret_cast<const char*>(a.row_of + f), _MM_HINT_T0);
            _mm_prefetch(reinterpret_cast<const char*>(a.touching + f), _MM_HINT_T0);
        }
        const std::uint32_t left = e_last - e;
        const __mmask8 m = left >= lanes ? __mmask8(0xff) : __mmask8((1u << left) - 1);
        // Lane k's row, from the per-entry owners (no search over the row ends: its branches
        // mispredicted about once a group and threw away the gathers in flight).
        const std::uint32_t i0 = a.row_of[e];
        const std::uint32_t i_last = a.row_of[e + (left >= lanes ? lanes : left) - 1];
        Owners own;
        own.i0 = i0;
        own.index = _mm256_mask_loadu_epi32(_mm256_set1_epi32(int(i0)), m, a.row_of + e);
        own.r = _mm512_cvtepu32_epi64(_mm256_sub_epi32(own.index, _mm256_set1_epi32(int(i0))));
        const std::uint32_t span = i_last - i0;
        own.wide = span >= lanes;
        own.rows = own.wide ? __mmask8(0) : __mmask8((2u << span) - 1);
        const __m512d xi0 = owner_values(own, m, a.x0), xi1 = owner_values(own, m, a.x1),
                      xi2 = owner_values(own, m, a.x2);
        const __m512d ri = Uniform ? r_all : _mm512_mul_pd(half, owner_values(own, m, a.dia));
        const __m256i jv = _mm256_maskz_loadu_epi32(m, a.neighbor + e);
        const Idx8 jx = spill(jv);
        const __m512d dx0 = _mm512_sub_pd(gather(m, jx, a.x0), xi0); // x_j - x_i
        const __m512d dx1 = _mm512_sub_pd(gather(m, jx, a.x1), xi1);
        const __m512d dx2 = _mm512_sub_pd(gather(m, jx, a.x2), xi2);
        const __m512d rj = Uniform ? r_all : _mm512_mul_pd(half, gather(m, jx, a.dia));
        const __m512d rsum = _mm512_add_pd(ri, rj);
        const __m512d d2 = dot(dx0, dx1, dx2, dx0, dx1, dx2);
        // touching = !(d2 >= rsum^2 || d2 == 0), NaN counted as touching like the scalar test
        const __mmask8 touch =
            _mm512_mask_cmp_pd_mask(m, d2, _mm512_mul_pd(rsum, rsum), _CMP_NGE_UQ)
            & _mm512_cmp_pd_mask(d2, zero, _CMP_NEQ_UQ);
        const __m128i was = _mm_maskz_loadu_epi8(m, a.touching + e);
        unsigned ended = unsigned(_mm_test_epi8_mask(was, was)) & unsigned(m) & ~unsigned(touch);
        while (ended) { // the contact ended: its spring resets
            const int k = std::countr_zero(ended);
            const std::uint32_t q = e + std::uint32_t(k);
            ended &= ended - 1;
            a.spring[3 * std::size_t{q}] = a.spring[3 * std::size_t{q} + 1] =
                a.spring[3 * std::size_t{q} + 2] = 0.0f;
            // A pair past direct_end, and only such a pair, has a crossing slot (accumulate()
            // writes it on the same test): the slot index, a load from a row nothing else reads,
            // only for those. In the bed at rest contacts at the edge of touching end every step,
            // and testing the index of every one of them missed.
            if (jx.k[k] >= direct_end)
                std::fill(a.crossing + 6 * std::size_t{a.slot[q]},
                          a.crossing + 6 * std::size_t{a.slot[q]} + 6,
                          0.0);
        }
        _mm_mask_storeu_epi8(a.touching + e, m, _mm_maskz_set1_epi8(touch, 1));
        if (!touch)
            continue;
        const __m256i ev = _mm256_add_epi32(_mm256_set1_epi32(int(e)), iota);
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(c.e + cnt),
                            _mm256_maskz_compress_epi32(touch, ev));
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(c.j + cnt),
                            _mm256_maskz_compress_epi32(touch, jv));
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(c.i + cnt),
                            _mm256_maskz_compress_epi32(touch, own.index));
        _mm512_storeu_pd(c.dx0 + cnt, _mm512_maskz_compress_pd(touch, dx0));
        _mm512_storeu_pd(c.dx1 + cnt, _mm512_maskz_compress_pd(touch, dx1));
        _mm512_storeu_pd(c.dx2 + cnt, _mm512_maskz_compress_pd(touch, dx2));
        if constexpr (!Uniform) {
            _mm512_storeu_pd(c.ri + cnt, _mm512_maskz_compress_pd(touch, ri));
            _mm512_storeu_pd(c.rj + cnt, _mm512_maskz_compress_pd(touch, rj));
        }
        _mm512_storeu_pd(c.vi0 + cnt, _mm512_maskz_compress_pd(touch, owner_values(own, m, a.u0)));
        _mm512_storeu_pd(c.vi1 + cnt, _mm512_maskz_compress_pd(touch, owner_values(own, m, a.u1)));
        _mm512_storeu_pd(c.vi2 + cnt, _mm512_maskz_compress_pd(touch, owner_values(own, m, a.u2)));
        _mm512_storeu_pd(c.wi0 + cnt, _mm512_maskz_compress_pd(touch, owner_values(own, m, a.w0)));
        _mm512_storeu_pd(c.wi1 + cnt, _mm512_maskz_compress_pd(touch, owner_values(own, m, a.w1)));
        _mm512_storeu_pd(c.wi2 + cnt, _mm512_maskz_compress_pd(touch, owner_values(own, m, a.w2)));
        if constexpr (!Uniform)
            _mm512_storeu_pd(c.imi + cnt,
                             _mm512_maskz_compress_pd(touch, owner_values(own, m, a.inv_mass)));
        // The springs of entries e..e+7 lie contiguous, x y z per entry: three loads and
        // a deinterleave instead of three gathers.
        const unsigned m24 = left >= lanes ? 0xffffffu : (1u << (3 * left)) - 1;
        const float* sp = a.spring + 3 * std::size_t{e};
        const __m512d l0 = _mm512_cvtps_pd(_mm256_maskz_loadu_ps(__mmask8(m24), sp));
        const __m512d l1 = _mm512_cvtps_pd(_mm256_maskz_loadu_ps(__mmask8(m24 >> 8), sp + 8));
        const __m512d l2 = _mm512_cvtps_pd(_mm256_maskz_loadu_ps(__mmask8(m24 >> 16), sp + 16));
        const __m512d sx = _mm512_permutex2var_pd(
            _mm512_permutex2var_pd(l0, _mm512_setr_epi64(0, 3, 6, 9, 12, 15, 0, 0), l1),
            _mm512_setr_epi64(0, 1, 2, 3, 4, 5, 10, 13),
            l2);
        const __m512d sy = _mm512_permutex2var_pd(
            _mm512_permutex2var_pd(l0, _mm512_setr_epi64(1, 4, 7, 10, 13, 0, 0, 0), l1),
            _mm512_setr_epi64(0, 1, 2, 3, 4, 8, 11, 14),
            l2);
        const __m512d sz = _mm512_permutex2var_pd(
            _mm512_permutex2var_pd(l0, _mm512_setr_epi64(2, 5, 8, 11, 14, 0, 0, 0), l1),
            _mm512_setr_epi64(0, 1, 2, 3, 4, 9, 12, 15),
            l2);
        _mm512_storeu_pd(c.s0 + cnt, _mm512_maskz_compress_pd(touch, sx));
        _mm512_storeu_pd(c.s1 + cnt, _mm512_maskz_compress_pd(touch, sy));
        _mm512_storeu_pd(c.s2 + cnt, _mm512_maskz_compress_pd(touch, sz));
        cnt += std::popcount(static_cast<unsigned>(touch));
    }
    if (cnt > 0) {
        evaluate<Uniform>(c, cnt, a, law, dt, acc);
        clear_lines(c, cnt, a.acc, zero_end, zeroed);
        c.i[cnt] = ~std::uint32_t{0};
        accumulate<Uniform>(c, cnt, a, direct_end, row);
    }
    // The block's own rows end cleared or summed, with contacts or without (the kicks and the
    // checkpoints read every line).
    clear_up_to(a.acc, end, zeroed);
    zeroed_io = zeroed;
    return acc;
}

} // namespace

FB_AVX512 ContactStats lsd_block_avx512(const BlockArrays& a,
                                        const LsdConstants& law,
                                        double dt,
                                        std::size_t begin,
                                        std::size_t end,
                                        std::size_t direct_end,
                                        std::size_t zero_end,
                                        std::size_t& zeroed,
                                        ContactStats acc) {
    if (begin == end)
        return acc;
    return a.uniform ? block_loop<true>(a, law, dt, begin, end, direct_end, zero_end, zeroed, acc)
                     : block_loop<false>(a, law, dt, begin, end, direct_end, zero_end, zeroed, acc);
}

namespace {

// Wall contacts of a run of near-wall particles, compacted, and their results.
struct WallChunk {
    alignas(64) std::uint32_t i[chunk_cap + lanes];
    alignas(64) std::uint32_t q[chunk_cap + lanes]; // the particle's near-wall entry (output)
    alignas(64) std::uint8_t wall[chunk_cap + lanes];
    alignas(64) double delta[chunk_cap + lanes], d[chunk_cap + lanes], m[chunk_cap + lanes];
    alignas(64) double mu[chunk_cap + lanes];
    alignas(64) double n0[chunk_cap + lanes], n1[chunk_cap + lanes], n2[chunk_cap + lanes];
    alignas(64) double v0[chunk_cap + lanes], v1[chunk_cap + lanes], v2[chunk_cap + lanes];
    alignas(64) double s0[chunk_cap + lanes], s1[chunk_cap + lanes], s2[chunk_cap + lanes];
    alignas(64) double F0[chunk_cap + lanes], F1[chunk_cap + lanes], F2[chunk_cap + lanes];
    alignas(64) double T0[chunk_cap + lanes], T1[chunk_cap + lanes], T2[chunk_cap + lanes];
};

FB_AVX512_STAGE void
evaluate_walls(WallChunk& c, int n, const LsdConstants& law, double dt, ContactStats& acc) {
    double max_ratio = acc.max_overlap_ratio;
    for (int k = 0; k < n; k += lanes) {
        const __mmask8 m = n - k >= lanes ? __mmask8(0xff) : __mmask8((1u << (n - k)) - 1);
        const __m512d delta = _mm512_maskz_loadu_pd(m, c.delta + k);
        const __m512d n0 = _mm512_maskz_loadu_pd(m, c.n0 + k),
                      n1 = _mm512_maskz_loadu_pd(m, c.n1 + k),
                      n2 = _mm512_maskz_loadu_pd(m, c.n2 + k);
        __m512d s0 = _mm512_maskz_loadu_pd(m, c.s0 + k), s1 = _mm512_maskz_loadu_pd(m, c.s1 + k),
                s2 = _mm512_maskz_loadu_pd(m, c.s2 + k);
        __m512d ft0, ft1, ft2, f_n;
        const __mmask8 slide = lsd_lanes(law,
                                         dt,
                                         m,
                                         _mm512_maskz_loadu_pd(m, c.mu + k),
                                         n0,
                                         n1,
                                         n2,
                                         _mm512_maskz_loadu_pd(m, c.v0 + k),
                                         _mm512_maskz_loadu_pd(m, c.v1 + k),
                                         _mm512_maskz_loadu_pd(m, c.v2 + k),
                                         delta,
                                         _mm512_maskz_loadu_pd(m, c.m + k),
                                         s0,
                                         s1,
                                         s2,
                                         ft0,
                                         ft1,
                                         ft2,
                                         f_n);
        _mm512_storeu_pd(c.s0 + k, s0);
        _mm512_storeu_pd(c.s1 + k, s1);
        _mm512_storeu_pd(c.s2 + k, s2);
        _mm512_storeu_pd(c.F0 + k, sub(ft0, mul(f_n, n0)));
        _mm512_storeu_pd(c.F1 + k, sub(ft1, mul(f_n, n1)));
        _mm512_storeu_pd(c.F2 + k, sub(ft2, mul(f_n, n2)));
        _mm512_storeu_pd(c.T0 + k, ft0);
        _mm512_storeu_pd(c.T1 + k, ft1);
        _mm512_storeu_pd(c.T2 + k, ft2);
        const __m512d ratio =
            _mm512_div_pd(delta, _mm512_maskz_loadu_pd(m, c.d + k)); // delta / d_i
        max_ratio = std::max(max_ratio, _mm512_mask_reduce_max_pd(m, ratio));
        acc.contacts += std::popcount(static_cast<unsigned>(m));
        acc.sliding += std::popcount(static_cast<unsigned>(slide));
    }
    acc.max_overlap_ratio = max_ratio;
}

// The results in the scalar loop's order: per particle its walls in increasing order, summed
// into accumulators that phase 1 set to zero.
FB_AVX512_STAGE void accumulate_walls(const WallChunk& c, int n, const WallArrays& in) {
    const WallArrays a = in;
    for (int q = 0; q < n; ++q) {
        const std::uint32_t i = c.i[q];
        const int w = c.wall[q];
        a.spring[3 * w][i] = c.s0[q];
        a.spring[3 * w + 1][i] = c.s1[q];
        a.spring[3 * w + 2][i] = c.s2[q];
        double* const out = a.ft + 6 * std::size_t{c.q[q]};
        out[0] += c.F0[q];
        out[1] += c.F1[q];
        out[2] += c.F2[q];
        // cross(ri * nrm, F_t), as Vec3 computes it
        const double ri = 0.5 * c.d[q];
        const double r0 = ri * c.n0[q], r1 = ri * c.n1[q], r2 = ri * c.n2[q];
        out[3] += r1 * c.T2[q] - r2 * c.T1[q];
        out[4] += r2 * c.T0[q] - r0 * c.T2[q];
        out[5] += r0 * c.T1[q] - r1 * c.T0[q];
    }
}

} // namespace

FB_AVX512 ContactStats lsd_walls_avx512(const WallArrays& in,
                                        const LsdConstants& law,
                                        double dt,
                                        const std::uint32_t* near,
                                        const std::uint8_t* near_walls,
                                        std::size_t begin,
                                        std::size_t end,
                                        ContactStats acc) {
    const WallArrays a = in; // a local copy: the stores below cannot alias its pointers
    WallChunk c;
    int cnt = 0;
    for (std::size_t q = begin; q != end; ++q) {
        if (cnt > chunk_cap - 6) {
            evaluate_walls(c, cnt, law, dt, acc);
            accumulate_walls(c, cnt, a);
            cnt = 0;
        }
        // The springs and masses are read by this loop alone, so they come from memory: fetch
        // those of the walls a particle ahead can reach (near_walls, read in order: most of
        // them it touches, and a contact lasts many steps), and its contact bits.
        if (q + wall_ahead < end) {
            const std::size_t ia = near[q + wall_ahead];
            _mm_prefetch(reinterpret_cast<const char*>(a.mask + ia), _MM_HINT_T0);
            for (unsigned bits_a = near_walls[q + wall_ahead]; bits_a != 0; bits_a &= bits_a - 1) {
                const int w = std::countr_zero(bits_a);
                _mm_prefetch(reinterpret_cast<const char*>(a.spring[3 * w] + ia), _MM_HINT_T0);
                _mm_prefetch(reinterpret_cast<const char*>(a.spring[3 * w + 1] + ia), _MM_HINT_T0);
                _mm_prefetch(reinterpret_cast<const char*>(a.spring[3 * w + 2] + ia), _MM_HINT_T0);
            }
            _mm_prefetch(reinterpret_cast<const char*>(a.mass + ia), _MM_HINT_T0);
        }
        const std::size_t i = near[q];
        const double ri = 0.5 * a.dia[i];
        std::uint8_t bits = a.mask[i];
        std::fill(a.ft + 6 * q, a.ft + 6 * q + 6, 0.0); // the scalar loop's fi, ti start at zero
        for (unsigned nw = near_walls[q]; nw != 0; nw &= nw - 1) { // increasing wall order
            const int wall = std::countr_zero(nw);
            double delta = 0;
            if (!touches_wall(a, wall, i, ri, bits, delta))
                continue;
            const double* s0 = a.spring[3 * wall];
            const double* s1 = a.spring[3 * wall + 1];
            const double* s2 = a.spring[3 * wall + 2];
            const Vec3 nrm = wall_normal(wall);
            const Vec3 vi{a.u0[i], a.u1[i], a.u2[i]};
            const Vec3 wi{a.w0[i], a.w1[i], a.w2[i]};
            const Vec3 v = vi + cross(wi, ri * nrm);
            c.i[cnt] = static_cast<std::uint32_t>(i);
            c.q[cnt] = static_cast<std::uint32_t>(q);
            c.wall[cnt] = static_cast<std::uint8_t>(wall);
            c.delta[cnt] = delta;
            c.d[cnt] = a.dia[i];
            c.m[cnt] = a.mass[i];
            c.mu[cnt] = a.frictionless[wall] ? 0.0 : law.mu_f;
            c.n0[cnt] = nrm.x;
            c.n1[cnt] = nrm.y;
            c.n2[cnt] = nrm.z;
            c.v0[cnt] = v.x;
            c.v1[cnt] = v.y;
            c.v2[cnt] = v.z;
            c.s0[cnt] = s0[i];
            c.s1[cnt] = s1[i];
            c.s2[cnt] = s2[i];
            ++cnt;
        }
        a.mask[i] = bits;
    }
    if (cnt > 0) {
        evaluate_walls(c, cnt, law, dt, acc);
        accumulate_walls(c, cnt, a);
    }
    return acc;
}

#else
ContactStats lsd_block_avx512(const BlockArrays&,
                              const LsdConstants&,
                              double,
                              std::size_t,
                              std::size_t,
                              std::size_t,
                              std::size_t,
                              std::size_t&,
                              ContactStats acc) {
    return acc; // never called: avx512_supported() is false off x86-64
}

ContactStats lsd_walls_avx512(const WallArrays&,
                              const LsdConstants&,
                              double,
                              const std::uint32_t*,
                              const std::uint8_t*,
                              std::size_t,
                              std::size_t,
                              ContactStats acc) {
    return acc; // never called
}
#endif

} // namespace fb::dem::simd
