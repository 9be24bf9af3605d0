#pragma once
// The species face fluxes of species_transport.cpp (interior_face, one transported species) on a
// row of interior faces whose cells are a fixed stride apart: the loop the transport spends most
// of its convection in (0.58 of its 0.94 ms per gas step on the 6 cm B grid, 2 threads, two
// Heun stages x three axes). Branch-free, so that it is written once, here, and compiled twice:
// for baseline x86-64 (species_transport.cpp) and with AVX-512 (face_row_avx512.cpp), where
// GCC vectorises it 8 faces wide. Each face's operations and their order are those of
// interior_face (the divisions IEEE, no fused multiply-add: -ffp-contract=off), and a value
// interior_face would not compute (the limiter of a face without flow or without its far
// upwind cell) is computed and dropped, so both give interior_face's bits.
// FLUIDBED_SPECIES_KERNEL = auto | scalar | avx512 chooses (engine/simd_kernel.hpp).
//
// Per face (F the mass flux, C, D the upwind and downwind cell, U the one beyond C):
//   g = F (y_C + psi/2 (y_D - y_C)),  psi = min(2, vanLeer(y_C - y_U, y_D - y_C)) where there is
//   a U and y_D != y_C, psi = 2 where there is a U and y_D = y_C, else 0; g = 0 where F = 0.
#include "engine/simd_kernel.hpp"

#include <cstddef>

namespace fb::species {

struct FaceRow {
    const double* flux; // mass flux of the row's first face
    const double* y;    // fractions, at the cell on the face's low side (left)
    double* out;        // the face fluxes, at the row's first face
    std::ptrdiff_t cs;  // the cell stride across the faces
    // Whether the cell beyond the upwind one exists for F >= 0 (left - cs) and F < 0 (right +
    // cs); where not, the loop reads the left (right) cell instead and drops the value.
    bool far_lo, far_hi;
};

template <bool Average>
[[gnu::always_inline]] inline void face_row(const FaceRow& r, std::size_t n) {
    const double* __restrict F = r.flux;
    const double* __restrict Y = r.y;
    double* __restrict out = r.out;
    const std::ptrdiff_t cs = r.cs;
    const std::ptrdiff_t ulo = r.far_lo ? -cs : 0, uhi = r.far_hi ? 2 * cs : cs;
    // As 1 or 0 in doubles: a bool in the loop makes GCC look for byte vectors and give up.
    const double far_lo = r.far_lo ? 1.0 : 0.0, far_hi = r.far_hi ? 1.0 : 0.0;
#pragma GCC ivdep
    for (std::size_t i = 0; i < n; ++i) {
        const std::ptrdiff_t o = std::ptrdiff_t(i);
        const double f = F[o];
        const double yl = Y[o], yr = Y[o + cs], yul = Y[o + ulo], yur = Y[o + uhi];
        const bool pos = f >= 0.0;
        const double C = pos ? yl : yr, D = pos ? yr : yl, U = pos ? yul : yur;
        const double has_u = pos ? far_lo : far_hi;
        const double ua = C - U, ub = D - C;
        const double vl = ua * ub > 0.0 ? 2.0 * ua / (ua + ub) : 0.0; // van_leer(ua, ub)
        const double lim = vl < 2.0 ? vl : 2.0;                        // std::min(2.0, vl)
        const double psi = has_u == 0.0 ? 0.0 : ub != 0.0 ? lim : 2.0;
        const double w = 0.5 * psi;
        const double g = f == 0.0 ? 0.0 : f * (C + w * (D - C));
        if constexpr (Average)
            out[o] = 0.5 * (out[o] + g);
        else
            out[o] = g;
    }
}

// Which loop the rows run (FLUIDBED_SPECIES_KERNEL, engine/simd_kernel.hpp).
[[nodiscard]] simd::Kernel species_kernel();
void set_species_kernel(simd::Kernel k); // tests and the bench; ConfigError for avx512 without it

// face_row compiled for AVX-512 (face_row_avx512.cpp); only where species_kernel() says so.
void face_row_avx512(bool average, const FaceRow& r, std::size_t n);

} // namespace fb::species
