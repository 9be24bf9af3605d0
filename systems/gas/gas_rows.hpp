#pragma once
// The cell and face loops of the gas step (gas_solver.cpp) around the predictor and the
// pressure solve, one x row at a time: the cell products of part 0, the assembly of the
// pressure-correction system, the velocity correction and the conservative cell update. Each
// does a few divisions per cell or face (the assembly eight), which is what their time was
// (1.2 ms of the 3.6 ms gas step on the 6 cm B grid, 2 threads, with the divisions one at a
// time). Like the predictor's rows (predictor_row.hpp) they are written once, branch-free, and
// compiled twice: for baseline x86-64 and with AVX-512 (rows_avx512.cpp), where GCC vectorises
// them 8 cells wide. Each cell's operations and their order are those of the per-cell code they
// replaced (IEEE divisions, no fused multiply-add), and a value that code would not compute
// (a face coefficient where the face carries no unknown, a neighbour that is not there) is
// computed from a valid address and dropped, so both give the same bits. The reductions (a
// plane's sums and maxima) stay scalar loops in cell order over what the rows store.
#include <cstddef>

namespace fb::gas {

// Part 0: eps rho, eps mu and div u of a row of cells (pointers at the row's first cell).
struct CellProductsRow {
    const double *eps, *rho, *mu;
    const double *u0;        // u_x at the cell's lower x face (upper: +1)
    const double *u1, *u1p;  // u_y at the lower / upper y face
    const double *u2, *u2p;  // u_z at the lower / upper z face
    double *er, *emu, *divu;
    double h[3];
};

[[gnu::always_inline]] inline void cell_products_row(const CellProductsRow& r, std::size_t n) {
    const double* __restrict eps = r.eps;
    const double* __restrict rho = r.rho;
    const double* __restrict mu = r.mu;
    const double* __restrict u0 = r.u0;
    const double* __restrict u1 = r.u1;
    const double* __restrict u1p = r.u1p;
    const double* __restrict u2 = r.u2;
    const double* __restrict u2p = r.u2p;
    double* __restrict er = r.er;
    double* __restrict emu = r.emu;
    double* __restrict dv = r.divu;
    const double h0 = r.h[0], h1 = r.h[1], h2 = r.h[2];
#pragma GCC ivdep
    for (std::size_t i = 0; i < n; ++i) {
        er[i] = eps[i] * rho[i];
        emu[i] = eps[i] * mu[i];
        double d = 0;
        d += (u0[i + 1] - u0[i]) / h0;
        d += (u1p[i] - u1[i]) / h1;
        d += (u2p[i] - u2[i]) / h2;
        dv[i] = d;
    }
}

// The pressure-correction system of a row of cells: per cell the diagonal, the couplings to the
// upper neighbours and the right-hand side
//   diag = V eps psi/dt + sum_f (eps rho)_f A_f D_f / dx_f,  psi = M/(R T),
//   rhs = -V/dt ((eps rho) - M_old) - sum_f (+/-) (eps rho)_f u*_f A_f,
// a face with D_f = 0 (no unknown) adding nothing to diag and coupling nothing.
struct AssemblyRow {
    const double *mm, *eps, *mold; // raw cells
    const double* er;              // eps rho, padded cell lattice
    // Per direction d and side (0 lower, 1 upper face of the cell), raw face lattices.
    const double *erf[3][2], *ust[3][2], *dco[3][2];
    double *diag, *ox, *oy, *oz, *b;
    double* bterm;   // (V/dt M_old)^2, for the plane's sum in cell order
    double dx[3][2]; // h, or h/2 on the boundary
    double up_ok[3]; // 1 where the upper face couples to a neighbour, 0 on the boundary
    double area[3], V, dt, RT;
};

[[gnu::always_inline]] inline void assembly_row(const AssemblyRow& r, std::size_t n) {
    const double* __restrict mm = r.mm;
    const double* __restrict eps = r.eps;
    const double* __restrict mold = r.mold;
    const double* __restrict er = r.er;
    const double* __restrict E00 = r.erf[0][0];
    const double* __restrict E01 = r.erf[0][1];
    const double* __restrict E10 = r.erf[1][0];
    const double* __restrict E11 = r.erf[1][1];
    const double* __restrict E20 = r.erf[2][0];
    const double* __restrict E21 = r.erf[2][1];
    const double* __restrict S00 = r.ust[0][0];
    const double* __restrict S01 = r.ust[0][1];
    const double* __restrict S10 = r.ust[1][0];
    const double* __restrict S11 = r.ust[1][1];
    const double* __restrict S20 = r.ust[2][0];
    const double* __restrict S21 = r.ust[2][1];
    const double* __restrict D00 = r.dco[0][0];
    const double* __restrict D01 = r.dco[0][1];
    const double* __restrict D10 = r.dco[1][0];
    const double* __restrict D11 = r.dco[1][1];
    const double* __restrict D20 = r.dco[2][0];
    const double* __restrict D21 = r.dco[2][1];
    double* __restrict DG = r.diag;
    double* __restrict OX = r.ox;
    double* __restrict OY = r.oy;
    double* __restrict OZ = r.oz;
    double* __restrict B = r.b;
    double* __restrict BT = r.bterm;
    const double V = r.V, dt = r.dt, RT = r.RT;
    const double a0 = r.area[0], a1 = r.area[1], a2 = r.area[2];
    const double x00 = r.dx[0][0], x01 = r.dx[0][1], x10 = r.dx[1][0], x11 = r.dx[1][1];
    const double x20 = r.dx[2][0], x21 = r.dx[2][1];
    const double ok0 = r.up_ok[0], ok1 = r.up_ok[1], ok2 = r.up_ok[2];
#pragma GCC ivdep
    for (std::size_t i = 0; i < n; ++i) {
        const double psi = mm[i] / RT;
        double diag = V * eps[i] * psi / dt;
        double rhs = -V / dt * (er[i] - mold[i]);
        BT[i] = (V / dt * mold[i]) * (V / dt * mold[i]);
        // One face: its mass flux into rhs, its coefficient into diag where it has an unknown.
        auto face = [&](const double* __restrict E, const double* __restrict S,
                        const double* __restrict D, double a, double dx, bool upper) {
            const double F = E[i] * S[i] * a;
            rhs -= upper ? F : -F;
            const double coef = E[i] * a * D[i] / dx;
            const bool unknown = D[i] != 0;
            diag = unknown ? diag + coef : diag;
            return unknown ? coef : 0.0;
        };
        face(E00, S00, D00, a0, x00, false);
        const double c0 = face(E01, S01, D01, a0, x01, true);
        face(E10, S10, D10, a1, x10, false);
        const double c1 = face(E11, S11, D11, a1, x11, true);
        face(E20, S20, D20, a2, x20, false);
        const double c2 = face(E21, S21, D21, a2, x21, true);
        DG[i] = diag;
        OX[i] = ok0 != 0 ? c0 : 0.0;
        OY[i] = ok1 != 0 ? c1 : 0.0;
        OZ[i] = ok2 != 0 ? c2 : 0.0;
        B[i] = rhs;
    }
}

// The velocity correction of a row of faces of one direction,
//   u = u* - D_f (P'_above - P'_below)/dx   (faces with an unknown, D_f != 0; else u = u*),
// the published mass flux (eps rho)_f u A, and the face's Courant number for the health check,
// effective_courant(|u^n| dt/h, relax) + (u - u) (NaN where u is not finite).
struct CorrectionRow {
    const double *ust, *dc, *erf, *relax; // raw face lattice
    const double* up;                     // u^n, padded face lattice
    const double *xm, *xp;                // P' of the cells below / above (a valid dummy if none)
    double *u, *flux, *cf;
    double below, above; // 1 where the cell below / above exists, else 0 (its P' counts 0)
    double dx, area, c_per_u;
};

[[gnu::always_inline]] inline void correction_row(const CorrectionRow& r, std::size_t n) {
    const double* __restrict ust = r.ust;
    const double* __restrict dc = r.dc;
    const double* __restrict erf = r.erf;
    const double* __restrict relax = r.relax;
    const double* __restrict up = r.up;
    const double* __restrict xm = r.xm;
    const double* __restrict xp = r.xp;
    double* __restrict uo = r.u;
    double* __restrict fo = r.flux;
    double* __restrict cf = r.cf;
    const double below = r.below, above = r.above, dx = r.dx, area = r.area, cpu = r.c_per_u;
#pragma GCC ivdep
    for (std::size_t i = 0; i < n; ++i) {
        double u = ust[i];
        const double pm = below != 0 ? xm[i] : 0.0;
        const double pp = above != 0 ? xp[i] : 0.0;
        const double uc = u - dc[i] * (pp - pm) / dx;
        u = dc[i] != 0 ? uc : u;
        uo[i] = u;
        fo[i] = erf[i] * u * area;
        const double C = __builtin_fabs(up[i]) * cpu, f = relax[i]; // std::abs
        const double ce = C > 0.5 ? 0.5 + f * (C - 0.5) : C; // effective_courant
        cf[i] = ce + (u - u);
    }
}

// The conservative cell update of a row of cells: M = M_old - dt/V sum_f (outward) F_f,
// rho = M/eps, P = rho R T/M_mol, and the continuity residual of the cell relative to its mass
// rate, |(M - M_old) V/dt + sum F| / (M V/dt).
struct CellUpdateRow {
    const double *fx;         // x flux at the cell's lower face (upper: +1)
    const double *fy0, *fy1;  // y flux at the lower / upper face
    const double *fz0, *fz1;  // z flux at the lower / upper face
    const double *mold, *eps, *mm;
    double *mass, *rho, *p, *res;
    double V, dt, RT;
};

[[gnu::always_inline]] inline void cell_update_row(const CellUpdateRow& r, std::size_t n) {
    const double* __restrict fx = r.fx;
    const double* __restrict fy0 = r.fy0;
    const double* __restrict fy1 = r.fy1;
    const double* __restrict fz0 = r.fz0;
    const double* __restrict fz1 = r.fz1;
    const double* __restrict mold = r.mold;
    const double* __restrict eps = r.eps;
    const double* __restrict mm = r.mm;
    double* __restrict M = r.mass;
    double* __restrict RH = r.rho;
    double* __restrict P = r.p;
    double* __restrict RS = r.res;
    const double V = r.V, dt = r.dt, RT = r.RT;
#pragma GCC ivdep
    for (std::size_t i = 0; i < n; ++i) {
        double out = 0;
        out -= fx[i];
        out += fx[i + 1];
        out -= fy0[i];
        out += fy1[i];
        out -= fz0[i];
        out += fz1[i];
        const double mass = mold[i] - dt / V * out;
        const double rho = mass / eps[i];
        M[i] = mass;
        RH[i] = rho;
        P[i] = rho * RT / mm[i];
        const double res = (mass - mold[i]) * V / dt + out;
        RS[i] = __builtin_fabs(res) / (mass * V / dt); // std::abs
    }
}

// The four loops compiled for AVX-512 (rows_avx512.cpp); only where gas_kernel() says so.
void cell_products_row_avx512(const CellProductsRow& r, std::size_t n);
void assembly_row_avx512(const AssemblyRow& r, std::size_t n);
void correction_row_avx512(const CorrectionRow& r, std::size_t n);
void cell_update_row_avx512(const CellUpdateRow& r, std::size_t n);

} // namespace fb::gas
