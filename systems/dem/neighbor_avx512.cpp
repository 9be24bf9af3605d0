// AVX-512 candidate loop of the neighbour build; see neighbor_avx512.hpp for what it computes
// and why its list is the scalar loop's (neighbor_search.cpp, scalar_candidates): keep them in
// step.
#include "systems/dem/neighbor_avx512.hpp"

// GCC 12 warns inside its own AVX-512 headers (_mm512_undefined_pd in the masked intrinsics).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <bit>
#include <immintrin.h>

namespace fb::dem::simd {

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx512f,avx512vl,avx512bw,avx512dq"))) std::uint64_t
candidates_avx512(const CandidateProbe& p,
                  const std::uint32_t* q0,
                  const std::uint32_t* q1,
                  int ranges,
                  std::uint32_t* touch,
                  std::uint32_t* apart) {
    const __m512d xi = _mm512_set1_pd(p.x), yi = _mm512_set1_pd(p.y), zi = _mm512_set1_pd(p.z);
    const __m512d ri = _mm512_set1_pd(p.r), skin = _mm512_set1_pd(p.skin);
    const __m512d half = _mm512_set1_pd(0.5);
    const __m256i self = _mm256_set1_epi32(static_cast<int>(p.i));
    std::uint32_t nt = 0, na = 0;
    for (int k = 0; k < ranges; ++k)
        for (std::uint32_t q = q0[k]; q < q1[k]; q += 8) {
            const std::uint32_t left = q1[k] - q;
            __mmask8 m = left >= 8 ? __mmask8(0xff) : __mmask8((1u << left) - 1u);
            const __m256i j = _mm256_maskz_loadu_epi32(m, p.sorted + q);
            m = _mm256_mask_cmpgt_epu32_mask(m, j, self); // half list: j > i
            if (m == 0)
                continue;
            const __m512d xj = _mm512_maskz_loadu_pd(m, p.b0 + q);
            const __m512d yj = _mm512_maskz_loadu_pd(m, p.b1 + q);
            const __m512d zj = _mm512_maskz_loadu_pd(m, p.b2 + q);
            const __m512d dj = _mm512_maskz_loadu_pd(m, p.bdia + q);
            // dx = x0[j] - xi, ...; touch = ri + 0.5 dia[j]; cut = touch + skin;
            // d2 = dx dx + dy dy + dz dz (left to right)
            const __m512d dx = _mm512_sub_pd(xj, xi), dy = _mm512_sub_pd(yj, yi),
                          dz = _mm512_sub_pd(zj, zi);
            const __m512d tch = _mm512_add_pd(ri, _mm512_mul_pd(half, dj));
            const __m512d cut = _mm512_add_pd(tch, skin);
            const __m512d d2 = _mm512_add_pd(
                _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
            const __mmask8 near =
                _mm512_mask_cmp_pd_mask(m, d2, _mm512_mul_pd(cut, cut), _CMP_LT_OQ);
            const __mmask8 t =
                _mm512_mask_cmp_pd_mask(near, d2, _mm512_mul_pd(tch, tch), _CMP_LT_OQ);
            const __mmask8 a = near & static_cast<__mmask8>(~t);
            // Compacted in a register and stored whole (a compressing store to memory is
            // microcoded and slow on AMD's AVX-512 cores); the buffers have 8 spare slots.
            _mm256_storeu_si256(reinterpret_cast<__m256i*>(touch + nt),
                                _mm256_maskz_compress_epi32(t, j));
            _mm256_storeu_si256(reinterpret_cast<__m256i*>(apart + na),
                                _mm256_maskz_compress_epi32(a, j));
            nt += static_cast<std::uint32_t>(std::popcount(static_cast<unsigned>(t)));
            na += static_cast<std::uint32_t>(std::popcount(static_cast<unsigned>(a)));
        }
    return std::uint64_t{nt} | (std::uint64_t{na} << 32);
}
#else
std::uint64_t candidates_avx512(const CandidateProbe&,
                                const std::uint32_t*,
                                const std::uint32_t*,
                                int,
                                std::uint32_t*,
                                std::uint32_t*) {
    return 0; // never called: avx512_supported() is false off x86-64
}
#endif

} // namespace fb::dem::simd
