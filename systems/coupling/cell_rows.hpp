#pragma once
// The cell-centred gas velocity and pressure gradient of GasToCells (coupling.hpp) on a piece of
// an x row of cells whose neighbours in each direction are there or not alike (no pressure
// outlet on its boundary faces; those rows take the general loop). Nine divisions per cell were
// the cost of the general loop (0.27 ms per gas step on the 6 cm B grid, 2 threads); like the
// gas step's rows (systems/gas/gas_rows.hpp) this loop is branch-free and compiled twice, for
// baseline x86-64 and with AVX-512 (drag_avx512.cpp, the drag's switch), with the operations of
// the general loop in its order, so both give its bits. Per cell and direction d:
//   u_c = (u_lo + u_hi)/2,   grad P = (sum over the neighbours there of (+/-)(P_nb - P)/h) / count
// (0 with no neighbour in d).
#include <cstddef>

namespace fb::coupling {

struct CellRow {
    const double* p;     // pressure at the piece's first cell
    const double* u[3];  // face velocity at the first cell's lower face, per direction
    double* cu[3];
    double* gp[3];
    std::ptrdiff_t fs[3], cs[3]; // face stride to the upper face, cell stride to the neighbour
    // Per direction: 1 where the neighbour below / above exists (0: a wall or inlet face; its
    // slot then reads the cell itself, a valid address, and the value is dropped), their count.
    double lo[3], hi[3], count[3];
    double h[3];
};

[[gnu::always_inline]] inline void cell_row(const CellRow& r, std::size_t n) {
    const double* __restrict P = r.p;
    const double* __restrict U0 = r.u[0];
    const double* __restrict U1 = r.u[1];
    const double* __restrict U2 = r.u[2];
    double* __restrict C0 = r.cu[0];
    double* __restrict C1 = r.cu[1];
    double* __restrict C2 = r.cu[2];
    double* __restrict G0 = r.gp[0];
    double* __restrict G1 = r.gp[1];
    double* __restrict G2 = r.gp[2];
    const std::ptrdiff_t f0 = r.fs[0], f1 = r.fs[1], f2 = r.fs[2];
    // The neighbour offsets, 0 where there is none (the cell itself).
    const std::ptrdiff_t l0 = r.lo[0] != 0 ? -r.cs[0] : 0, l1 = r.lo[1] != 0 ? -r.cs[1] : 0,
                         l2 = r.lo[2] != 0 ? -r.cs[2] : 0;
    const std::ptrdiff_t u0 = r.hi[0] != 0 ? r.cs[0] : 0, u1 = r.hi[1] != 0 ? r.cs[1] : 0,
                         u2 = r.hi[2] != 0 ? r.cs[2] : 0;
    const double lo0 = r.lo[0], lo1 = r.lo[1], lo2 = r.lo[2];
    const double hi0 = r.hi[0], hi1 = r.hi[1], hi2 = r.hi[2];
    const double n0 = r.count[0], n1 = r.count[1], n2 = r.count[2];
    const double h0 = r.h[0], h1 = r.h[1], h2 = r.h[2];
    // One direction: sum += (side ? dp : -dp) / h over the sides there, then sum / count.
    auto grad = [](double pc, double pl, double ph, double lo, double hi, double cnt, double h) {
        double sum = 0;
        const double dl = pl - pc, dh = ph - pc;
        sum = lo != 0 ? sum + -dl / h : sum;
        sum = hi != 0 ? sum + dh / h : sum;
        return cnt != 0 ? sum / cnt : 0.0;
    };
#pragma GCC ivdep
    for (std::size_t i = 0; i < n; ++i) {
        const std::ptrdiff_t o = std::ptrdiff_t(i);
        const double pc = P[o];
        C0[o] = 0.5 * (U0[o] + U0[o + f0]);
        G0[o] = grad(pc, P[o + l0], P[o + u0], lo0, hi0, n0, h0);
        C1[o] = 0.5 * (U1[o] + U1[o + f1]);
        G1[o] = grad(pc, P[o + l1], P[o + u1], lo1, hi1, n1, h1);
        C2[o] = 0.5 * (U2[o] + U2[o + f2]);
        G2[o] = grad(pc, P[o + l2], P[o + u2], lo2, hi2, n2, h2);
    }
}

namespace simd {
// cell_row compiled for AVX-512 (drag_avx512.cpp); only where drag_kernel() is avx512.
void cell_row_avx512(const CellRow& r, std::size_t n);
} // namespace simd

} // namespace fb::coupling
