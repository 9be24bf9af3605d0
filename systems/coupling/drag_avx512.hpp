#pragma once
// The particle loop of DragForces (coupling.hpp), eight particles at a time with AVX-512, for the
// default setting: trilinear weights, drag evaluated on every sub-step. Why: the scalar loop
// spends most of its ~60 ns per particle on the stencil's three divisions and floors, the law's
// divisions and square root, and the 8-cell interpolation done on pairs. Here:
//   1. the stencil (base cells, weights, the 8 cell indices and weights) of 8 particles at once;
//   2. per particle, the interpolation of the cell's nine quantities as one 8-wide multiply-add
//      on its aligned 64-byte line and one scalar one for gp_z, per cell, instead of five pairs;
//   3. the slip, the law and the forces of 8 particles at once. Ergun (and Ergun's branch of
//      Gidaspow's combination) are vectorised; a lane that needs another law's powers (Wen-Yu,
//      Beetstra) calls the law's scalar coefficient() with that lane's inputs.
// Every operation is the scalar loop's, in its order (no fused multiply-add: -ffp-contract=off),
// so the forces, means and coefficients are bit-identical to the scalar loop's
// (tests/gas/test_mapping.cpp checks it for every law). Chosen once per process:
//   FLUIDBED_DRAG_KERNEL = auto (default) | scalar | avx512        (engine/simd_kernel.hpp)
// (the same switch chooses the porosity map's stencil pass, stencil_bins_avx512 below).
#include "components/grid.hpp"
#include "engine/simd_kernel.hpp"

#include <cstddef>
#include <cstdint>

namespace fb::coupling::simd {

[[nodiscard]] fb::simd::Kernel drag_kernel();
void set_drag_kernel(fb::simd::Kernel k); // tests and the bench; ConfigError for avx512 without it

// How the vector loop evaluates the law's coefficient beta/(1 - eps).
struct LawLanes {
    enum class Kind { ergun, gidaspow, scalar } kind = Kind::scalar;
    double eps_switch = 0.8; // gidaspow: Ergun below, the scalar law (Wen-Yu) at and above
    // The law's own coefficient(eps, rho, mu, d, slip), for lanes the vector code does not cover.
    double (*coefficient)(const void* law, double eps, double rho, double mu, double d,
                          double slip) = nullptr;
    const void* law = nullptr;
};

struct DragArrays {
    const double *x0, *x1, *x2, *v0, *v1, *v2, *d;
    // Per cell, 64-byte aligned: eps, rho, mu, u_x, u_y, u_z, gp_x, gp_y (one cache line each);
    // and gp_z in an array of its own.
    const double* cell;
    const double* cell_gp_z;
    double *fd0, *fd1, *fd2, *fp0, *fp1, *fp2, *fm0, *fm1, *fm2, *km;
};

// Particles [begin, begin + 8 m) for the largest m with begin + 8 m <= end; returns the first
// particle not done (the caller's scalar loop takes the rest). first: sub-step 0 of the gas step
// (the means restart); inv_n = 1 / sub-steps.
[[nodiscard]] std::size_t drag_rows_avx512(const DragArrays& a, const Grid& g, const LawLanes& law,
                                           bool first, double inv_n, std::size_t begin,
                                           std::size_t end);

// The counting-sort key of map_particles_to_cells for particles [begin, begin + 8 m): the bin
// (b_x + 1) + (n_x + 1) ((b_y + 1) + (n_y + 1) (b_z + 1)) of each trilinear stencil's base cell,
// and its weights f[e][a], from the same per-axis arithmetic as Stencil::at (so the same bits);
// returns the first particle not done. (The bins were 0.26 ms of the porosity map's 2.2 ms per
// gas step on the 6 cm B bed, and the weights' second evaluation in the sorted copy 0.2 ms.)
[[nodiscard]] std::size_t stencil_bins_avx512(const Grid& g, const double* const x[3],
                                              std::uint32_t* bin, double* const f[3],
                                              std::size_t begin, std::size_t end);

} // namespace fb::coupling::simd
