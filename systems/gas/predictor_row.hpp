#pragma once
// The momentum predictor of the gas step (gas_step.hpp) on one x row of interior faces: the
// loop that was the largest part of the gas step (2.8 of 6.2 ms per gas step on the 6 cm B grid,
// 2 threads). Every neighbour is a fixed offset from the face along the row, so the loop body is
// branch-free arithmetic on contiguous loads; it is written once, here, and compiled twice:
// for baseline x86-64 (gas_solver.cpp) and with AVX-512 (rows_avx512.cpp), where GCC
// vectorises it 8 faces wide. Vectorising does each face's operations in the same order with
// IEEE divisions and without fused multiply-adds (-ffp-contract=off), so both give the same
// bits; FLUIDBED_GAS_KERNEL = auto | scalar | avx512 chooses (engine/simd_kernel.hpp).
//
// Per face (d the face direction, e1 < e2 the other two, u = u_d):
//   conv = (1/V) sum_{e, side} (side ? m_s : -m_s) (u_s - u_f),   u_s = tvd(m_s, four nodes in e)
//   visc = [eps mu (2 du/dx_d - 2/3 div u)]_cm^cp / h_d + sum_{e != d} [tau_de]_lo^hi / h_e
//   u* = u_f + dt/(er_f + dt K) (-conv - eps_f dP/dx_d + visc + er_f g_d - F)
//   dcoef = dt eps_f/(er_f + dt K),  relax = er_f/(er_f + dt K)
// with the drag reaction F, K of the two cells shared to the face by the weights wb, wa.
#include "engine/simd_kernel.hpp"

#include <cstddef>

namespace fb::gas {

// TVD value at a face between nodes lo (index 0) and hi (1), given the four nodes
// lo-1, lo, hi, hi+1 and the flux sign: van Leer's limiter psi(r) = (r + |r|)/(1 + |r|) on the
// ratio r = q/D of the upwind difference q = U - UU to the downwind one D = D_node - U,
//   u_face = U + psi(r) D / 2,
// evaluated as the harmonic form it reduces to, with one division instead of two:
//   r <= 0 (q D <= 0, an extremum or a flat side): psi = 0, u_face = U (first-order upwind);
//   r > 0: psi = 2r/(1 + r), so psi D / 2 = q D/(q + D), where q and D have one sign and
//   q + D cannot vanish. (The division is done in every case and its value dropped where
//   q D <= 0, so that the vector loop needs no branch; a 0/0 there is a NaN nobody reads.)
[[gnu::always_inline]] inline double tvd(double m, double a, double b, double c, double d) noexcept {
    // m >= 0: upwind b, downwind c, far upwind a; else upwind c, downwind b, far upwind d.
    const double U = m >= 0 ? b : c, D = m >= 0 ? c : b, UU = m >= 0 ? a : d;
    const double den = D - U, q = U - UU;
    const double qd = q * den;
    const double lim = qd / (q + den);
    return qd > 0 ? U + lim : U;
}

// One row of interior faces of direction d. Every pointer is at the row's first face (or that
// face's cell above, in d); the strides are those of the arrays' lattices.
struct PredictorRow {
    const double* u;    // u_d, padded face lattice of d (strides ls)
    const double* fd;   // mass flux of d, same lattice
    const double* f1;   // mass flux of e1 at the face's position (strides l1s)
    const double* f2;   // mass flux of e2 (strides l2s)
    const double* u1;   // u_e1, padded (strides l1s)
    const double* u2;   // u_e2, padded (strides l2s)
    const double* er;   // eps rho, padded cell lattice (strides cs)
    const double* emu;  // eps mu, padded cell lattice
    const double* divu; // div u, padded cell lattice
    const double* eps;  // raw cells (stride rd in d)
    const double* p;
    const double* sf;   // drag force density on the solid, component d
    const double* sc;   // drag coefficient
    const double* wb;   // share of the lower cell's reaction, per face
    const double* wa;   // share of the upper cell's reaction, per face
    double* erf;        // outputs, raw face lattice of d
    double* ustar;
    double* dcoef;
    double* relax;
    std::ptrdiff_t ls[3], l1s[3], l2s[3], cs[3], rd;
    double ih[3], inv_v, dt, g;
};

template <int d>
[[gnu::always_inline]] inline void predictor_row(const PredictorRow& r, std::size_t n) {
    constexpr int e1 = d == 0 ? 1 : 0, e2 = d == 2 ? 1 : 2;
    const double* __restrict U = r.u;
    const double* __restrict FD = r.fd;
    const double* __restrict F1 = r.f1;
    const double* __restrict F2 = r.f2;
    const double* __restrict U1 = r.u1;
    const double* __restrict U2 = r.u2;
    const double* __restrict ER = r.er;
    const double* __restrict EMU = r.emu;
    const double* __restrict DIV = r.divu;
    const double* __restrict EPS = r.eps;
    const double* __restrict P = r.p;
    const double* __restrict SF = r.sf;
    const double* __restrict SC = r.sc;
    const double* __restrict WB = r.wb;
    const double* __restrict WA = r.wa;
    double* __restrict ERF = r.erf;
    double* __restrict UST = r.ustar;
    double* __restrict DC = r.dcoef;
    double* __restrict RLX = r.relax;
    const std::ptrdiff_t sd = r.ls[d], cd = r.cs[d], rd = r.rd;
    const std::ptrdiff_t s1 = r.ls[e1], s2 = r.ls[e2], c1 = r.cs[e1], c2 = r.cs[e2];
    const std::ptrdiff_t m1d = r.l1s[d], m1e = r.l1s[e1], m2d = r.l2s[d], m2e = r.l2s[e2];
    const double ihd = r.ih[d], ih1 = r.ih[e1], ih2 = r.ih[e2], inv_v = r.inv_v, dt = r.dt, gd = r.g;
#pragma GCC ivdep
    for (std::size_t i = 0; i < n; ++i) {
        const std::ptrdiff_t o = std::ptrdiff_t(i);
        const double er_f = 0.5 * (ER[o - cd] + ER[o]);
        const double eps_f = 0.5 * (EPS[o - rd] + EPS[o]);
        ERF[o] = er_f;
        const double uf = U[o];
        // Convection, the axes in order 0, 1, 2 (as the general face code sums them).
        double conv = 0;
        auto axis = [&](std::ptrdiff_t se, double ms0, double ms1) {
            const double us0 = tvd(ms0, U[o - 2 * se], U[o - se], U[o], U[o + se]);
            conv += -ms0 * (us0 - uf);
            const double us1 = tvd(ms1, U[o - se], U[o], U[o + se], U[o + 2 * se]);
            conv += ms1 * (us1 - uf);
        };
        const double md0 = 0.5 * (FD[o - sd] + FD[o]), md1 = 0.5 * (FD[o] + FD[o + sd]);
        const double ma0 = 0.5 * (F1[o - m1d] + F1[o]), ma1 = 0.5 * (F1[o + m1e - m1d] + F1[o + m1e]);
        const double mb0 = 0.5 * (F2[o - m2d] + F2[o]), mb1 = 0.5 * (F2[o + m2e - m2d] + F2[o + m2e]);
        if constexpr (d == 0) {
            axis(sd, md0, md1);
            axis(s1, ma0, ma1);
            axis(s2, mb0, mb1);
        } else if constexpr (d == 1) {
            axis(s1, ma0, ma1);
            axis(sd, md0, md1);
            axis(s2, mb0, mb1);
        } else {
            axis(s1, ma0, ma1);
            axis(s2, mb0, mb1);
            axis(sd, md0, md1);
        }
        conv *= inv_v;
        // Viscous stress: normal stress at the cell centres above (o) and below (o - cd) ...
        double visc = 0;
        {
            const double tp = EMU[o] * (2 * (U[o + sd] - uf) * ihd - (2.0 / 3.0) * DIV[o]);
            const double tm = EMU[o - cd] * (2 * (uf - U[o - sd]) * ihd - (2.0 / 3.0) * DIV[o - cd]);
            visc += (tp - tm) * ihd;
        }
        // ... and shear stress on the edges either side in e, eps mu the mean of the four cells.
        auto shear = [&](std::ptrdiff_t se, std::ptrdiff_t ce, const double* __restrict UE,
                         std::ptrdiff_t med, std::ptrdiff_t mee, double ihe) {
            const double dud0 = (U[o] - U[o - se]) * ihe;
            const double due0 = (UE[o] - UE[o - med]) * ihd;
            const double emu0 = 0.25 * (EMU[o - cd] + EMU[o] + EMU[o - cd - ce] + EMU[o - ce]);
            const double tau0 = emu0 * (dud0 + due0);
            const double dud1 = (U[o + se] - U[o]) * ihe;
            const double due1 = (UE[o + mee] - UE[o + mee - med]) * ihd;
            const double emu1 = 0.25 * (EMU[o - cd] + EMU[o] + EMU[o - cd + ce] + EMU[o + ce]);
            const double tau1 = emu1 * (dud1 + due1);
            visc += (tau1 - tau0) * ihe;
        };
        shear(s1, c1, U1, m1d, m1e, ih1);
        shear(s2, c2, U2, m2d, m2e, ih2);
        const double dpdx = (P[o] - P[o - rd]) * ihd;
        double Fs = 0, Ks = 0;
        Fs += WB[o] * SF[o - rd];
        Ks += WB[o] * SC[o - rd];
        Fs += WA[o] * SF[o];
        Ks += WA[o] * SC[o];
        const double ia = 1.0 / (er_f + dt * Ks);
        UST[o] = uf + dt * ia * (-conv - eps_f * dpdx + visc + er_f * gd - Fs);
        DC[o] = dt * eps_f * ia;
        RLX[o] = er_f * ia;
    }
}

// Which loop the predictor's rows run (FLUIDBED_GAS_KERNEL, engine/simd_kernel.hpp).
[[nodiscard]] simd::Kernel gas_kernel();
void set_gas_kernel(simd::Kernel k); // tests and the bench; ConfigError for avx512 without it

// predictor_row<d> compiled for AVX-512 (rows_avx512.cpp); only where gas_kernel() says so.
void predictor_row_avx512(int d, const PredictorRow& r, std::size_t n);

} // namespace fb::gas
