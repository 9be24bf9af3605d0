// The gas step's numerics; the scheme is stated in gas_step.hpp.
#include "engine/errors.hpp"
#include "engine/parallel.hpp"
#include "systems/gas/gas_step.hpp"
#include "systems/gas/gas_rows.hpp"
#include "systems/gas/predictor_row.hpp"

#include <spdlog/spdlog.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace fb::gas {

namespace {

constexpr int pad = 2; // ghost layers: the TVD stencil reaches two nodes upwind

// A padded array over a (face or cell) lattice of extent N = {N0, N1, N2}.
struct Lattice {
    std::array<int, 3> N{};
    std::array<int, 3> m{};
    void init(std::array<int, 3> n) {
        N = n;
        for (int e = 0; e < 3; ++e)
            m[e] = n[e] + 2 * pad;
    }
    [[nodiscard]] std::size_t size() const noexcept { return std::size_t(m[0]) * m[1] * m[2]; }
    [[nodiscard]] std::size_t at(int i, int j, int k) const noexcept {
        return std::size_t(i + pad) + std::size_t(m[0]) * (std::size_t(j + pad) + std::size_t(m[1]) * std::size_t(k + pad));
    }
    [[nodiscard]] std::size_t at(const std::array<int, 3>& c) const noexcept { return at(c[0], c[1], c[2]); }
    [[nodiscard]] std::array<std::ptrdiff_t, 3> strides() const noexcept {
        return {1, std::ptrdiff_t(m[0]), std::ptrdiff_t(m[0]) * std::ptrdiff_t(m[1])};
    }
    [[nodiscard]] std::size_t raw(const std::array<int, 3>& c) const noexcept {
        return std::size_t(c[0]) + std::size_t(N[0]) * (std::size_t(c[1]) + std::size_t(N[1]) * std::size_t(c[2]));
    }
};

// %g-style text of a number (std::to_string prints 1e-10 as 0.000000).
std::string num(double v, int digits = 4) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    return buf;
}

// The face Courant number the health check compares with GasParams::max_courant. The van Leer
// scheme is first-order upwind at extrema; with the drag implicit, the upwind step of a grid-scale
// perturbation is delta' = f (1 - C (1 - e^{-ikh})) delta, C = |u| dt / h, f = eps rho / (eps rho +
// dt K) <= 1 (the predictor's relaxation), so |g|max = f |1 - 2C|. That equals |1 - 2 C_e| for
// C_e = 1/2 + f (C - 1/2): the Courant number of a drag-free upwind step as close to unstable.
// Without drag (f = 1) C_e = C; in a packed bed the drag lets C exceed 1 (the 6 m/s jet into an
// FCC bed, tests/stability, at dt = 1e-5 s: C = 1.17 gives C_e = 1.06). f is this step's (the
// drag coefficient lags one step, zero at a run's first step: hence C is taken of the velocity
// the step convected, u^n, which is the pair the step's stability depends on). NaN stays NaN.
inline double effective_courant(double C, double f) noexcept {
    return C > 0.5 ? 0.5 + f * (C - 0.5) : C;
}

BoundaryFace face_of(int d, bool hi) { return static_cast<BoundaryFace>(2 * d + (hi ? 1 : 0)); }

// Tangential indices (in increasing axis order) of a cell on the boundary normal to d.
std::array<int, 2> tangential(int d, const std::array<int, 3>& c) {
    std::array<int, 2> t{};
    int q = 0;
    for (int e = 0; e < 3; ++e)
        if (e != d)
            t[q++] = c[e];
    return t;
}

// The pressure-correction operator on the 7-point stencil, stored by diagonals:
//   (A x)_c = diag_c x_c - sum_d [ off_d[c - s_d] x_{c - s_d} + off_d[c] x_{c + s_d} ],
// off_d[c] the coupling of c with its upper neighbour in d (0 on the last layer). Solved by
// preconditioned conjugate gradients. The work is split into fixed blocks of whole x rows (about
// `block_cells` cells each, a number set by the grid alone, not by the thread count): every
// reduction sums the blocks' partial sums in block order, and the block incomplete Cholesky factor
// (IC(0) inside a block, couplings across blocks dropped) depends on the blocks only, so the solve
// is bit-identical for any number of threads. (The blocks used to be slabs of 8 z planes: one
// block, hence one thread, on both study grids, whose depth is 2 and 5 cells.)
struct PressureOperator {
    static constexpr std::size_t block_cells = 4096;
    std::array<int, 3> n{};
    std::size_t nc = 0, sy = 0, sz = 0;
    std::size_t nblocks = 0;
    std::vector<std::size_t> bound;  // block b is cells [bound[b], bound[b+1]), whole rows
    std::vector<double> diag, ox, oy, oz, inv_d, lx, ux;
    std::vector<double> r, z, p, q, part, zero_row;
    // The rows of each block in wavefront order, for the forward and the backward sweep of the
    // factor: groups of rows none of which depends on another of its group (a row's forward
    // sweep needs the rows below it in j and k within the block, the backward sweep those
    // above). The recursion along x is one multiply and one add per cell, a chain of ~7 cycles
    // per cell when the rows go one after another; the rows of a group go in lockstep, so that
    // their chains overlap. Each cell's arithmetic and the order of its operands are those of
    // the row-by-row sweep, so the bits are too. Per sweep: rows (cell index of the row's first
    // cell) in processing order, group boundaries into them, and each block's first group.
    struct Sweep {
        std::vector<std::size_t> rows, group, block;
    };
    Sweep fw, bw;

    void init(const std::array<int, 3>& nn) {
        n = nn;
        sy = std::size_t(n[0]);
        sz = sy * std::size_t(n[1]);
        nc = sz * std::size_t(n[2]);
        const std::size_t rows = std::size_t(n[1]) * std::size_t(n[2]);
        nblocks = std::clamp<std::size_t>(nc / block_cells, 1, rows);
        bound.resize(nblocks + 1);
        for (std::size_t b = 0; b <= nblocks; ++b)
            bound[b] = sy * (rows * b / nblocks);
        for (auto* v : {&diag, &ox, &oy, &oz, &inv_d, &lx, &ux, &r, &z, &p, &q})
            v->assign(nc, 0.0);
        zero_row.assign(sy, 0.0);
        part.assign(2 * nblocks, 0.0);
        plan(fw, false);
        plan(bw, true);
    }
    // Wavefront levels of the rows of every block: the level of a row is one more than the
    // largest level of the rows it depends on (0 for none); the groups are the levels in order,
    // each level's rows in storage order.
    void plan(Sweep& sw, bool backward) {
        sw.rows.clear();
        sw.group.assign(1, 0);
        sw.block.assign(1, 0);
        for (std::size_t s = 0; s < nblocks; ++s) {
            const std::size_t b = bound[s], e = bound[s + 1], nr = (e - b) / sy;
            std::vector<std::size_t> level(nr, 0);
            std::size_t top = 0;
            for (std::size_t t = 0; t < nr; ++t) {
                const std::size_t u = backward ? nr - 1 - t : t, row = b + u * sy;
                const std::size_t j = (row / sy) % std::size_t(n[1]);
                std::size_t lv = 0;
                if (!backward) {
                    if (j > 0 && row >= b + sy) lv = std::max(lv, level[u - 1] + 1);
                    if (row >= b + sz) lv = std::max(lv, level[u - sz / sy] + 1);
                } else {
                    if (j + 1 < std::size_t(n[1]) && row + sy < e) lv = std::max(lv, level[u + 1] + 1);
                    if (row + sz < e) lv = std::max(lv, level[u + sz / sy] + 1);
                }
                level[u] = lv;
                top = std::max(top, lv);
            }
            for (std::size_t lv = 0; lv <= top; ++lv) {
                for (std::size_t u = 0; u < nr; ++u)
                    if (level[u] == lv)
                        sw.rows.push_back(b + u * sy);
                sw.group.push_back(sw.rows.size());
            }
            sw.block.push_back(sw.group.size() - 1);
        }
    }
    // fn(rows, m) for the groups of block s in order, each cut into pieces of at most 8 rows.
    template <class Fn>
    static void for_groups(const Sweep& sw, std::size_t s, Fn&& fn) {
        for (std::size_t g = sw.block[s]; g < sw.block[s + 1]; ++g)
            for (std::size_t a = sw.group[g]; a < sw.group[g + 1]; a += 8)
                fn(sw.rows.data() + a, std::min<std::size_t>(8, sw.group[g + 1] - a));
    }
    // Calls body.template operator()<G>() for G = m (1 <= m <= 8): the lockstep loops over a
    // group's rows with a fixed count, so that the compiler keeps each row's chain in registers.
    template <class Body>
    static void with_count(std::size_t m, Body&& body) {
        switch (m) {
        case 1: body.template operator()<1>(); break;
        case 2: body.template operator()<2>(); break;
        case 3: body.template operator()<3>(); break;
        case 4: body.template operator()<4>(); break;
        case 5: body.template operator()<5>(); break;
        case 6: body.template operator()<6>(); break;
        case 7: body.template operator()<7>(); break;
        default: body.template operator()<8>(); break;
        }
    }
    template <class Fn> // fn(block, begin, end): one task per block
    void for_blocks(Fn&& fn) {
        parallel_for_blocks(nblocks, [&](std::size_t b, std::size_t e) {
            for (std::size_t s = b; s < e; ++s)
                fn(s, bound[s], bound[s + 1]);
        }, 1);
    }
    // Sum over blocks of part[2 s + k], in block order.
    [[nodiscard]] double total(int k) const noexcept {
        double t = 0;
        for (std::size_t s = 0; s < nblocks; ++s)
            t += part[2 * s + std::size_t(k)];
        return t;
    }
    // y = A x on the rows of [lo, hi), handed to out(c, y). Per row: the neighbour rows in j and
    // k (a row of zeros where there is none), the first and last cell peeled, so that the inner
    // loop has no branches. Raw local pointers, so that the compiler need not reload the vectors'
    // data pointers after each store.
    template <class Out>
    void apply_rows(const double* __restrict x, std::size_t lo, std::size_t hi, Out&& out) const {
        const double* __restrict D = diag.data();
        const double* __restrict X = ox.data();
        const double* __restrict Z0 = zero_row.data();
        for (std::size_t row = lo; row < hi; row += sy) {
            const std::size_t j = (row / sy) % std::size_t(n[1]);
            const bool jlo = j > 0, jhi = j + 1 < std::size_t(n[1]);
            const bool klo = row >= sz, khi = row + sz < nc;
            const double* __restrict ym = jlo ? oy.data() + row - sy : Z0;
            const double* __restrict xym = jlo ? x + row - sy : Z0;
            const double* __restrict yp = jhi ? oy.data() + row : Z0;
            const double* __restrict xyp = jhi ? x + row + sy : Z0;
            const double* __restrict zm = klo ? oz.data() + row - sz : Z0;
            const double* __restrict xzm = klo ? x + row - sz : Z0;
            const double* __restrict zp = khi ? oz.data() + row : Z0;
            const double* __restrict xzp = khi ? x + row + sz : Z0;
            const double* __restrict xr = x + row;
            const double* __restrict Dr = D + row;
            const double* __restrict Xr = X + row;
            auto cell = [&](std::size_t i, double y) {
                y -= ym[i] * xym[i];
                y -= yp[i] * xyp[i];
                y -= zm[i] * xzm[i];
                y -= zp[i] * xzp[i];
                out(row + i, y);
            };
            if (sy == 1) {
                cell(0, Dr[0] * xr[0]);
                continue;
            }
            cell(0, Dr[0] * xr[0] - Xr[0] * xr[1]);
            for (std::size_t i = 1; i + 1 < sy; ++i)
                cell(i, Dr[i] * xr[i] - Xr[i - 1] * xr[i - 1] - Xr[i] * xr[i + 1]);
            cell(sy - 1, Dr[sy - 1] * xr[sy - 1] - Xr[sy - 2] * xr[sy - 2]);
        }
    }
    // Block IC(0) factor: inv_d = 1 / (a_cc - sum over lower neighbours in the block of
    // a^2 d_nb^-1); lx, ux: the x couplings scaled by inv_d, so that the triangular sweeps carry
    // one multiply-add along x from cell to cell.
    void factor(bool ic) {
        for_blocks([&](std::size_t s, std::size_t b, std::size_t e) {
            if (!ic) {
                for (std::size_t c = b; c < e; ++c) {
                    inv_d[c] = 1.0 / diag[c];
                    lx[c] = c % sy > 0 ? ox[c - 1] * inv_d[c] : 0.0;
                    ux[c] = inv_d[c] * ox[c];
                }
                return;
            }
            for_groups(fw, s, [&](const std::size_t* rows, std::size_t m) {
                with_count(m, [&]<int G>() {
                    bool jlo[G], klo[G];
                    for (int g = 0; g < G; ++g) {
                        const std::size_t row = rows[g];
                        const std::size_t j = (row / sy) % std::size_t(n[1]);
                        jlo[g] = j > 0 && row >= b + sy;
                        klo[g] = row >= b + sz;
                    }
                    for (std::size_t i = 0; i < sy; ++i)
                        for (int g = 0; g < G; ++g) {
                            const std::size_t c = rows[g] + i;
                            double d = diag[c];
                            if (i > 0) d -= ox[c - 1] * ox[c - 1] * inv_d[c - 1];
                            if (jlo[g]) d -= oy[c - sy] * oy[c - sy] * inv_d[c - sy];
                            if (klo[g]) d -= oz[c - sz] * oz[c - sz] * inv_d[c - sz];
                            inv_d[c] = 1.0 / d;
                            lx[c] = i > 0 ? ox[c - 1] * inv_d[c] : 0.0;
                            ux[c] = inv_d[c] * ox[c];
                        }
                });
            });
            (void)e;
        });
    }
    // z = M^-1 r on one block: (D~ - O_lower) D~^-1 (D~ - O_upper) z = r, or Jacobi.
    void precondition(bool ic, std::size_t s, std::size_t b, std::size_t e) noexcept {
        double* __restrict Zv = z.data();
        const double* __restrict R = r.data();
        const double* __restrict I = inv_d.data();
        if (!ic) {
            for (std::size_t c = b; c < e; ++c)
                Zv[c] = R[c] * I[c];
            return;
        }
        const double* __restrict OY = oy.data();
        const double* __restrict OZ = oz.data();
        const double* __restrict LX = lx.data();
        const double* __restrict UX = ux.data();
        const double* __restrict Z0 = zero_row.data();
        // Forward: z_c = I_c (r_c + oy z_{c-sy} + oz z_{c-sz}) + lx_c z_{c-1}; the j and k terms
        // of a row first (independent, vectorisable), then the recursion along x, in lockstep
        // over the rows of a wavefront group.
        for_groups(fw, s, [&](const std::size_t* rows, std::size_t m) {
            for (std::size_t g = 0; g < m; ++g) {
                const std::size_t row = rows[g];
                const std::size_t j = (row / sy) % std::size_t(n[1]);
                const bool jlo = j > 0 && row >= b + sy, klo = row >= b + sz;
                const double* __restrict ym = jlo ? OY + row - sy : Z0;
                const double* __restrict zym = jlo ? Zv + row - sy : Z0;
                const double* __restrict zm = klo ? OZ + row - sz : Z0;
                const double* __restrict zzm = klo ? Zv + row - sz : Z0;
                double* __restrict zr = Zv + row;
                for (std::size_t i = 0; i < sy; ++i)
                    zr[i] = (R[row + i] + ym[i] * zym[i] + zm[i] * zzm[i]) * I[row + i];
            }
            with_count(m, [&]<int G>() {
                double* zr[G];
                const double* lx_r[G];
                double prev[G];
                for (int g = 0; g < G; ++g) {
                    zr[g] = Zv + rows[g];
                    lx_r[g] = LX + rows[g];
                    prev[g] = zr[g][0];
                }
                for (std::size_t i = 1; i < sy; ++i)
                    for (int g = 0; g < G; ++g) {
                        prev[g] = zr[g][i] + lx_r[g][i] * prev[g];
                        zr[g][i] = prev[g];
                    }
            });
        });
        // Backward: z_c += I_c (oy z_{c+sy} + oz z_{c+sz}) + ux_c z_{c+1}.
        for_groups(bw, s, [&](const std::size_t* rows, std::size_t m) {
            for (std::size_t g = 0; g < m; ++g) {
                const std::size_t row = rows[g];
                const std::size_t j = (row / sy) % std::size_t(n[1]);
                const bool jhi = j + 1 < std::size_t(n[1]) && row + sy < e, khi = row + sz < e;
                const double* __restrict yp = jhi ? OY + row : Z0;
                const double* __restrict zyp = jhi ? Zv + row + sy : Z0;
                const double* __restrict zp = khi ? OZ + row : Z0;
                const double* __restrict zzp = khi ? Zv + row + sz : Z0;
                double* __restrict zr = Zv + row;
                for (std::size_t i = 0; i < sy; ++i)
                    zr[i] += I[row + i] * (yp[i] * zyp[i] + zp[i] * zzp[i]);
            }
            with_count(m, [&]<int G>() {
                double* zr[G];
                const double* ux_r[G];
                double next[G];
                for (int g = 0; g < G; ++g) {
                    zr[g] = Zv + rows[g];
                    ux_r[g] = UX + rows[g];
                    next[g] = zr[g][sy - 1];
                }
                for (std::size_t i = sy - 1; i-- > 0;)
                    for (int g = 0; g < G; ++g) {
                        next[g] = zr[g][i] + ux_r[g][i] * next[g];
                        zr[g][i] = next[g];
                    }
            });
        });
    }
    // Preconditioned CG from the guess in x, the loop of Eigen's ConjugateGradient (same stopping
    // rule |r| <= rel |b|), with q = A p carried by recurrence (q = A z + beta q) so that each
    // iteration is two passes over the blocks. Returns the iterations; err = |r|/|b|.
    int solve(const double* b, double* x, double rel, int max_iter, bool ic, double& err) {
        factor(ic);
        const double bb = [&] {
            for_blocks([&](std::size_t s, std::size_t lo, std::size_t hi) {
                double a = 0;
                for (std::size_t c = lo; c < hi; ++c)
                    a += b[c] * b[c];
                part[2 * std::size_t(s)] = a;
            });
            return total(0);
        }();
        if (bb == 0) {
            std::fill(x, x + nc, 0.0);
            err = 0;
            return 0;
        }
        const double threshold = std::max(rel * rel * bb, std::numeric_limits<double>::min());
        // r = b - A x, z = M^-1 r, p = z.
        for_blocks([&](std::size_t s, std::size_t lo, std::size_t hi) {
            double rr = 0;
            apply_rows(x, lo, hi, [&](std::size_t c, double ax) {
                r[c] = b[c] - ax;
                rr += r[c] * r[c];
            });
            part[2 * std::size_t(s)] = rr;
        });
        double rr = total(0);
        int it = 0;
        if (rr >= threshold) {
            double rz = 0;
            for_blocks([&](std::size_t s, std::size_t lo, std::size_t hi) {
                precondition(ic, s, lo, hi);
                double a = 0;
                for (std::size_t c = lo; c < hi; ++c)
                    a += r[c] * z[c];
                part[2 * std::size_t(s)] = a;
            });
            rz = total(0);
            double beta = 0;
            std::fill(p.begin(), p.end(), 0.0);
            std::fill(q.begin(), q.end(), 0.0);
            while (it < max_iter) {
                // p = z + beta p, q = A z + beta q, and p.q.
                for_blocks([&](std::size_t s, std::size_t lo, std::size_t hi) {
                    double pq = 0;
                    double* __restrict P = p.data();
                    double* __restrict Q = q.data();
                    const double* __restrict Zv = z.data();
                    apply_rows(Zv, lo, hi, [&](std::size_t c, double az) {
                        P[c] = Zv[c] + beta * P[c]; // p, q are zero on the first pass (beta = 0)
                        Q[c] = az + beta * Q[c];
                        pq += P[c] * Q[c];
                    });
                    part[2 * std::size_t(s)] = pq;
                });
                const double alpha = rz / total(0);
                // x += alpha p, r -= alpha q, |r|^2, z = M^-1 r, r.z.
                for_blocks([&](std::size_t s, std::size_t lo, std::size_t hi) {
                    double a = 0, g = 0;
                    {
                        double* __restrict X = x;
                        double* __restrict R = r.data();
                        const double* __restrict P = p.data();
                        const double* __restrict Q = q.data();
                        for (std::size_t c = lo; c < hi; ++c) {
                            X[c] += alpha * P[c];
                            R[c] -= alpha * Q[c];
                            a += R[c] * R[c];
                        }
                    }
                    precondition(ic, s, lo, hi);
                    for (std::size_t c = lo; c < hi; ++c)
                        g += r[c] * z[c];
                    part[2 * std::size_t(s)] = a;
                    part[2 * std::size_t(s) + 1] = g;
                });
                rr = total(0);
                ++it;
                if (rr < threshold)
                    break;
                const double rz_new = total(1);
                beta = rz_new / rz;
                rz = rz_new;
            }
        }
        err = std::sqrt(rr / bb);
        return it;
    }
};

} // namespace

struct GasSolver::Impl {
    Grid grid;
    bool ready = false;
    std::array<Lattice, 3> fl;      // face lattices
    Lattice cl;                     // cell lattice
    std::array<std::vector<double>, 3> up, fp, ustar, dcoef, erf, relax;
    std::vector<double> er, emu, divu, pcorr;
    // Boundary type per boundary face, [d][hi][tangential raw index]; with the patch pointer.
    std::array<std::array<std::vector<const BoundaryPatch*>, 2>, 3> bpatch;
    PressureOperator A;
    std::vector<double> b, x, plane_sum;
    // Health check, per plane of constant k (fused into the correction and the cell update): the
    // largest face Courant number per direction (NaN if a velocity is NaN), the number of cells
    // with a non-finite or non-positive pressure or density.
    std::array<std::vector<double>, 3> plane_courant;
    std::vector<std::size_t> plane_bad;

    void init(const Grid& g) {
        grid = g;
        for (int d = 0; d < 3; ++d) {
            std::array<int, 3> n = g.n;
            n[d] += 1;
            fl[d].init(n);
            up[d].assign(fl[d].size(), 0.0);
            fp[d].assign(fl[d].size(), 0.0);
            ustar[d].assign(g.faces(d), 0.0);
            dcoef[d].assign(g.faces(d), 0.0);
            erf[d].assign(g.faces(d), 0.0);
            relax[d].assign(g.faces(d), 1.0);
        }
        cl.init(g.n);
        er.assign(cl.size(), 0.0);
        emu.assign(cl.size(), 0.0);
        divu.assign(cl.size(), 0.0);
        A.init(g.n);
        b.assign(g.cells(), 0.0);
        x.assign(g.cells(), 0.0);
        plane_sum.assign(std::size_t(g.n[2]), 0.0);
        for (int d = 0; d < 3; ++d)
            plane_courant[d].assign(std::size_t(fl[d].N[2]), 0.0);
        plane_bad.assign(std::size_t(g.n[2]), 0);
        ready = true;
    }

    // Patch of every boundary face (nullptr: no-slip wall), per step: a scene may change them.
    void map_boundary(const GasBoundary& bc) {
        for (int d = 0; d < 3; ++d) {
            const int e0 = d == 0 ? 1 : 0, e1 = d == 2 ? 1 : 2;
            for (int h = 0; h < 2; ++h)
                bc.owners(face_of(d, h == 1), grid.n[e0], grid.n[e1], bpatch[d][h]);
        }
    }

    [[nodiscard]] const BoundaryPatch* patch_at(int d, bool hi, const std::array<int, 3>& c) const {
        const int e0 = d == 0 ? 1 : 0;
        const auto t = tangential(d, c);
        return bpatch[d][hi ? 1 : 0][t[0] + std::size_t(grid.n[e0]) * t[1]];
    }

    [[nodiscard]] BoundaryType type_at(int d, bool hi, const std::array<int, 3>& c) const {
        const auto* p = patch_at(d, hi, c);
        return p ? p->type : BoundaryType::no_slip_wall;
    }

    // Whether face f (lattice index along d = fi) carries a momentum unknown.
    [[nodiscard]] bool solved(int d, const std::array<int, 3>& f) const {
        if (f[d] > 0 && f[d] < grid.n[d])
            return true;
        auto c = f;
        const bool hi = f[d] == grid.n[d];
        if (hi)
            c[d] -= 1;
        return type_at(d, hi, c) == BoundaryType::pressure_outlet;
    }

    // Ghost layers of the padded velocity of component d. Walks the boundary layers with the
    // lattice strides; the fills and their order are those of the per-face form this replaced
    // (normal direction first, then the tangential ones in axis order), so the same numbers land.
    void fill_velocity_ghosts(int d) {
        double* u = up[d].data();
        const Lattice& L = fl[d];
        const std::array<std::ptrdiff_t, 3> st = L.strides();
        // Normal direction: reflect oddly about the boundary value (walls, inlets), or copy it
        // (outlets, zero gradient). The boundary faces' cells share the faces' tangential indices.
        {
            const int p = d == 0 ? 1 : 0, q = d == 2 ? 1 : 2; // tangential axes, increasing
            for (int side = 0; side < 2; ++side) {
                const auto& patches = bpatch[d][side];
                const std::ptrdiff_t fd = side ? L.N[d] - 1 : 0, dir = side ? 1 : -1;
                for (int t1 = 0; t1 < L.N[q]; ++t1)
                    for (int t0 = 0; t0 < L.N[p]; ++t0) {
                        const auto* pt = patches[std::size_t(t0) + std::size_t(grid.n[p]) * std::size_t(t1)];
                        const bool out = pt && pt->type == BoundaryType::pressure_outlet;
                        const std::ptrdiff_t f = (fd + pad) * st[d] + (t0 + pad) * st[p] + (t1 + pad) * st[q];
                        const double ub = u[f];
                        for (int gl = 1; gl <= pad; ++gl)
                            u[f + dir * gl * st[d]] = out ? ub : 2 * ub - u[f - dir * gl * st[d]];
                    }
            }
        }
        // Tangential directions, in axis order (edges and corners take the later fill). The
        // patch is that of the boundary cell the face is clamped onto.
        for (int e = 0; e < 3; ++e) {
            if (e == d)
                continue;
            const int p = e == 0 ? 1 : 0, q = e == 2 ? 1 : 2; // the other axes, increasing
            for (int side = 0; side < 2; ++side) {
                const auto& patches = bpatch[e][side];
                const std::ptrdiff_t fe = side ? L.N[e] - 1 : 0, dir = side ? 1 : -1;
                for (int t1 = -pad; t1 < L.N[q] + pad; ++t1) {
                    const int c1 = std::clamp(t1, 0, grid.n[q] - 1);
                    for (int t0 = -pad; t0 < L.N[p] + pad; ++t0) {
                        const int c0 = std::clamp(t0, 0, grid.n[p] - 1);
                        const auto* pt = patches[std::size_t(c0) + std::size_t(grid.n[p]) * std::size_t(c1)];
                        const BoundaryType t = pt ? pt->type : BoundaryType::no_slip_wall;
                        const double sg = (t == BoundaryType::free_slip_wall ||
                                           t == BoundaryType::pressure_outlet) ? 1.0 : -1.0;
                        const std::ptrdiff_t f = (fe + pad) * st[e] + (t0 + pad) * st[p] + (t1 + pad) * st[q];
                        for (int gl = 1; gl <= pad; ++gl)
                            u[f + dir * gl * st[e]] = sg * u[f - dir * (gl - 1) * st[e]];
                    }
                }
            }
        }
    }

    // Zero-gradient ghosts of a padded lattice array (mass fluxes, cell scalars), axis by axis.
    static void fill_copy_ghosts(std::vector<double>& arr, const Lattice& L) {
        double* v = arr.data();
        const std::array<std::ptrdiff_t, 3> st = L.strides();
        for (int e = 0; e < 3; ++e) {
            const int p = e == 0 ? 1 : 0, q = e == 2 ? 1 : 2;
            for (int side = 0; side < 2; ++side) {
                const std::ptrdiff_t fe = side ? L.N[e] - 1 : 0, dir = side ? 1 : -1;
                for (int t1 = -pad; t1 < L.N[q] + pad; ++t1)
                    for (int t0 = -pad; t0 < L.N[p] + pad; ++t0) {
                        const std::ptrdiff_t f = (fe + pad) * st[e] + (t0 + pad) * st[p] + (t1 + pad) * st[q];
                        for (int gl = 1; gl <= pad; ++gl)
                            v[f + dir * gl * st[e]] = v[f];
                    }
            }
        }
    }
};

GasSolver::GasSolver() : impl_(std::make_unique<Impl>()) {}
GasSolver::~GasSolver() = default;
GasSolver::GasSolver(GasSolver&&) noexcept = default;
GasSolver& GasSolver::operator=(GasSolver&&) noexcept = default;

namespace {

const char* const velocity_name[3] = {"u_x", "u_y", "u_z"};

// The per-step health check (STYLE.md §10), on the reductions the correction and the cell update
// left per plane: every velocity finite, the face Courant number of the velocity the step convected
// (effective_courant) <= par.max_courant,
// every pressure and density finite and positive. On a violation the offending face or cell is
// found by a serial scan in storage order (only then: the check itself costs one compare per
// face and cell), so the report is the same for any thread count. The velocity comes first: past
// the Courant limit it is the cause, the pressure and density follow it.
void health_check(const std::array<std::vector<double>, 3>& plane_courant,
                  const std::array<std::vector<double>, 3>& relax,
                  const std::array<Lattice, 3>& fl, const std::array<std::vector<double>, 3>& up,
                  const std::vector<std::size_t>& plane_bad, const Grid& grid, const GasParams& par,
                  double dt, std::int64_t step_index, const GasState& s, PressureSolverStats& stats) {
    double courant = 0;
    bool nan_u = false;
    for (int d = 0; d < 3; ++d)
        for (double c : plane_courant[d]) {
            nan_u = nan_u || std::isnan(c);
            courant = std::max(courant, c);
        }
    stats.max_courant = nan_u ? std::numeric_limits<double>::quiet_NaN() : courant;
    const auto& h = grid.h;
    // Appended piece by piece: GCC 12 warns (-Wrestrict, a false positive) on the chain of
    // operator+ once it is inlined here.
    auto where = [](const std::array<int, 3>& f) {
        std::string w = "(";
        for (int e = 0; e < 3; ++e) {
            w += std::to_string(f[std::size_t(e)]);
            w += e < 2 ? ", " : ")";
        }
        return w;
    };
    if (nan_u || !(courant <= par.max_courant)) {
        // The first non-finite face, else the face with the largest Courant number.
        int bd = -1;
        std::size_t bf = 0;
        double best = -1;
        for (int d = 0; d < 3 && !(bd >= 0 && !std::isfinite(best)); ++d) {
            std::array<int, 3> N = grid.n;
            N[d] += 1;
            std::size_t f = 0;
            for (int k = 0; k < N[2] && !(bd >= 0 && !std::isfinite(best)); ++k)
                for (int j = 0; j < N[1] && !(bd >= 0 && !std::isfinite(best)); ++j)
                    for (int i = 0; i < N[0]; ++i, ++f) {
                        const double cf = effective_courant(std::abs(up[d][fl[d].at(i, j, k)]) * (dt / h[d]),
                                                            relax[d][f]) + (s.u[d][f] - s.u[d][f]);
                        if (!std::isfinite(cf)) {
                            bd = d;
                            bf = f;
                            best = cf;
                            break;
                        }
                        if (cf > best) {
                            bd = d;
                            bf = f;
                            best = cf;
                        }
                    }
        }
        std::array<std::size_t, 3> N{std::size_t(grid.n[0]), std::size_t(grid.n[1]), std::size_t(grid.n[2])};
        N[std::size_t(bd)] += 1; // the face lattice of direction bd
        const std::array<int, 3> fi{int(bf % N[0]), int(bf / N[0] % N[1]), int(bf / (N[0] * N[1]))};
        const double u = s.u[bd][bf], u_old = up[bd][fl[bd].at(fi)];
        const std::string at = "face " + where(fi) + " of " + velocity_name[bd] + " (" +
                               velocity_name[bd] + " = " + num(u_old) + " m/s convected this step, " +
                               num(u) + " m/s after it; dt = " + num(dt) + " s, h = " + num(h[bd]) + " m)";
        if (!std::isfinite(u) || !std::isfinite(u_old))
            throw PhysicsError(step_index, "gas_step", velocity_name[bd],
                               "non-finite gas velocity at " + at +
                                   " (a NaN or Inf upstream: drag force, porosity or the state)");
        const double C = std::abs(u_old) * (dt / h[bd]), f = relax[bd][bf];
        throw PhysicsError(
            step_index, "gas_step", velocity_name[bd],
            "Courant number " + num(best) + " at " + at + " exceeds the limit " +
                num(par.max_courant) + " (gas.max_courant): |u| dt / h = " + num(C) +
                (f < 1 ? ", relaxed by the implicit drag (f = " + num(f) + ") to 1/2 + f (C - 1/2)" : std::string()) +
                "; past 1 the explicit van Leer convection cannot stay bounded. Reduce run.dt to "
                "about " + num(dt * par.max_courant / best, 3) + " s or less" +
                (par.max_courant < 1 ? std::string(", or raise gas.max_courant (at most 1)")
                                     : std::string()));
    }
    std::size_t bad = 0;
    for (std::size_t b : plane_bad)
        bad += b;
    if (bad == 0)
        return;
    const std::size_t nc = grid.cells();
    std::size_t c = 0;
    while (c < nc && s.p[c] > 0 && std::isfinite(s.p[c]) && s.rho[c] > 0 && std::isfinite(s.rho[c]))
        ++c;
    const bool p_bad = !(s.p[c] > 0 && std::isfinite(s.p[c]));
    const std::array<int, 3> ci{int(c % std::size_t(grid.n[0])),
                                int(c / std::size_t(grid.n[0]) % std::size_t(grid.n[1])),
                                int(c / (std::size_t(grid.n[0]) * std::size_t(grid.n[1])))};
    throw PhysicsError(step_index, "gas_step", p_bad ? "pressure" : "rho_g",
                       std::string(p_bad ? "pressure" : "density") + " not finite and positive at cell " +
                           where(ci) + ": P = " + num(s.p[c]) + " Pa, rho_g = " + num(s.rho[c]) +
                           " kg/m^3, eps_g = " + num(s.eps[c]) + " (" + std::to_string(bad) +
                           " such cells; largest face Courant number " + num(courant) + ", limit " +
                           num(par.max_courant) + "). Reduce run.dt");
}

} // namespace

void GasSolver::step(const Grid& grid, const GasBoundary& bc, const GasParams& par,
                     const std::array<double, 3>& g, double t, double dt, std::int64_t step_index,
                     GasState& s, PressureSolverStats& stats) {
    Impl& m = *impl_;
    if (!m.ready || m.grid.n != grid.n || m.grid.h != grid.h)
        m.init(grid);
    m.map_boundary(bc);
    const auto& n = grid.n;
    const auto& h = grid.h;
    const double V = grid.volume();
    // Reciprocals of the spacings and the cell volume: the predictor multiplies by them (a
    // division per use cost the loop more than anything else in it).
    const double ih[3] = {1.0 / h[0], 1.0 / h[1], 1.0 / h[2]};
    const double inv_V = 1.0 / V;
    const std::array<double, 3> area{h[1] * h[2], h[0] * h[2], h[0] * h[1]};
    const std::size_t nc = grid.cells();
    const double RT = par.gas_constant * par.temperature;
    const Lattice& CL = m.cl;
    constexpr double max_finite = std::numeric_limits<double>::max();
    // The row loops 8 wide with AVX-512 (gas_rows.hpp, predictor_row.hpp; the same bits).
    const bool vector_rows = gas_kernel() == simd::Kernel::avx512;

    // 0. Old mass; padded copies of the state; div u. The interior row by row, the planes in
    //    parallel: every element is written once, from inputs this part does not write, so the
    //    values are those of any order and thread count. div u reads the face velocities of
    //    the state (its faces are interior ones of the face lattices, whose padded copy holds
    //    the same numbers). Then the ghost layers, one array per task (each fill is sequential in
    //    itself: a later axis copies the ghosts of an earlier one into the edges and corners).
    {
        const std::size_t planes = std::size_t(std::max({m.fl[0].N[2], m.fl[1].N[2], m.fl[2].N[2]}));
        parallel_for_blocks(planes, [&](std::size_t kb, std::size_t ke) {
            for (int k = int(kb); k < int(ke); ++k) {
                if (k < n[2])
                    for (int j = 0; j < n[1]; ++j) {
                        const std::size_t c0 = grid.cell(0, j, k), p0 = CL.at(0, j, k);
                        std::copy(s.mass + c0, s.mass + c0 + std::size_t(n[0]), s.mass_old + c0);
                        // Face (i, j, k) and its upper neighbour in d, in the raw face arrays.
                        const CellProductsRow r{s.eps + c0, s.rho + c0, s.mu + c0,
                                                s.u[0] + m.fl[0].raw({0, j, k}),
                                                s.u[1] + m.fl[1].raw({0, j, k}),
                                                s.u[1] + m.fl[1].raw({0, j + 1, k}),
                                                s.u[2] + m.fl[2].raw({0, j, k}),
                                                s.u[2] + m.fl[2].raw({0, j, k + 1}),
                                                m.er.data() + p0, m.emu.data() + p0,
                                                m.divu.data() + p0, {h[0], h[1], h[2]}};
                        if (vector_rows)
                            cell_products_row_avx512(r, std::size_t(n[0]));
                        else
                            cell_products_row(r, std::size_t(n[0]));
                    }
                for (int d = 0; d < 3; ++d) {
                    const Lattice& L = m.fl[d];
                    if (k >= L.N[2])
                        continue;
                    for (int j = 0; j < L.N[1]; ++j) {
                        const std::size_t r = L.raw({0, j, k}), a = L.at(0, j, k);
                        const auto len = std::ptrdiff_t(L.N[0]);
                        std::copy(s.u[d] + r, s.u[d] + r + len, m.up[d].data() + a);
                        std::copy(s.flux[d] + r, s.flux[d] + r + len, m.fp[d].data() + a);
                    }
                }
            }
        }, 1);
        // Nine fills of similar size (30-50 us each on the 6 cm B grid), so that two threads
        // share them evenly (the three flux fills as one task left one thread ~0.1 ms alone).
        tbb::parallel_invoke([&] { Impl::fill_copy_ghosts(m.er, CL); },
                             [&] { Impl::fill_copy_ghosts(m.emu, CL); },
                             [&] { Impl::fill_copy_ghosts(m.divu, CL); },
                             [&] { m.fill_velocity_ghosts(0); }, [&] { m.fill_velocity_ghosts(1); },
                             [&] { m.fill_velocity_ghosts(2); },
                             [&] { Impl::fill_copy_ghosts(m.fp[0], m.fl[0]); },
                             [&] { Impl::fill_copy_ghosts(m.fp[1], m.fl[1]); },
                             [&] { Impl::fill_copy_ghosts(m.fp[2], m.fl[2]); });
    }

    // Share of a cell's drag reaction that goes to its lower / upper face in d: half each, or all
    // to the one face that carries a momentum unknown, so that no reaction is lost at walls.
    auto share = [&](int d, std::array<int, 3> c, bool upper) {
        auto flo = c, fhi = c;
        fhi[d] += 1;
        const bool slo = m.solved(d, flo), shi = m.solved(d, fhi);
        if (slo && shi)
            return 0.5;
        if (upper)
            return shi ? 1.0 : 0.0;
        return slo ? 1.0 : 0.0;
    };

    // 1. Momentum predictor on every face that carries an unknown; prescribed faces set directly.
    // d is a template parameter so that the index arithmetic on f[d] is resolved at compile time.
    auto predict = [&]<int d>() {
        const Lattice& L = m.fl[d];
        const auto& U = m.up[d];
        // The general face (boundaries, prescribed faces): indices decoded per face.
        auto general = [&](int i, int j, int k) {
            const std::array<int, 3> f{i, j, k};
            const std::size_t fr = L.raw(f);
            auto cm = f; // cell below (in d)
            cm[d] -= 1;
            const auto& cp = f; // cell above
            const bool below_in = f[d] > 0, above_in = f[d] < n[d];
            const double er_f = below_in && above_in
                                    ? 0.5 * (m.er[CL.at(cm)] + m.er[CL.at(cp)])
                                    : m.er[CL.at(below_in ? cm : cp)];
            const auto ce = [&](const std::array<int, 3>& c) { return grid.cell(c[0], c[1], c[2]); };
            const double eps_f = below_in && above_in
                                     ? 0.5 * (s.eps[ce(cm)] + s.eps[ce(cp)])
                                     : s.eps[ce(below_in ? cm : cp)];
            m.erf[d][fr] = er_f;
            if (!m.solved(d, f)) {
                // Wall or inlet: prescribed normal velocity (inlet: superficial U/eps).
                const bool hi = !above_in;
                const auto* p = m.patch_at(d, hi, below_in ? cm : cp);
                double un = 0;
                if (p && p->type == BoundaryType::velocity_inlet) {
                    un = (hi ? -1.0 : 1.0) * p->inlet_velocity(t) / eps_f;
                    // The gas that enters is the inlet's, at the cell's pressure: with the
                    // cell's density instead, a nozzle blowing CO2 into N2 injected 28/44 of its
                    // mass at first, and less the faster the tracer diffused away from it.
                    const double m_in = bc.inlet_molar_mass(*p, t);
                    if (m_in > 0)
                        m.erf[d][fr] = eps_f * s.p[ce(below_in ? cm : cp)] * m_in / RT;
                }
                m.ustar[d][fr] = un;
                m.dcoef[d][fr] = 0;
                m.relax[d][fr] = 1;
                return;
            }
            const double uf = U[L.at(f)];
            // Convection: sum over the six faces of the momentum control volume.
            double conv = 0;
            for (int e = 0; e < 3; ++e) {
                for (int side = 0; side < 2; ++side) {
                    double ms;
                    std::array<int, 3> lo = f; // node below the CV face (in e)
                    if (e == d) {
                        lo[d] += side - 1;
                        auto a1 = lo, a2 = lo;
                        a2[d] += 1;
                        ms = 0.5 * (m.fp[d][L.at(a1)] + m.fp[d][L.at(a2)]);
                    } else {
                        lo[e] += side - 1;
                        const Lattice& Le = m.fl[e];
                        std::array<int, 3> q1 = f, q2 = f;
                        q1[d] -= 1;
                        q1[e] += side;
                        q2[e] += side;
                        ms = 0.5 * (m.fp[e][Le.at(q1)] + m.fp[e][Le.at(q2)]);
                    }
                    auto a = lo, b2 = lo, c2 = lo;
                    a[e] -= 1;
                    b2[e] += 1;
                    c2[e] += 2;
                    const double us = tvd(ms, U[L.at(a)], U[L.at(lo)], U[L.at(b2)], U[L.at(c2)]);
                    conv += (side ? ms : -ms) * (us - uf);
                }
            }
            conv *= inv_V;
            // Viscous stress divergence.
            double visc = 0;
            {
                // Normal stress at the cell centres above and below.
                auto f1 = f;
                f1[d] += 1;
                auto f0 = f;
                f0[d] -= 1;
                const double tp = m.emu[CL.at(cp)] * (2 * (U[L.at(f1)] - uf) * ih[d] - (2.0 / 3.0) * m.divu[CL.at(cp)]);
                const double tm = m.emu[CL.at(cm)] * (2 * (uf - U[L.at(f0)]) * ih[d] - (2.0 / 3.0) * m.divu[CL.at(cm)]);
                visc += (tp - tm) * ih[d];
            }
            for (int e = 0; e < 3; ++e) {
                if (e == d)
                    continue;
                const Lattice& Le = m.fl[e];
                double tau[2];
                for (int side = 0; side < 2; ++side) {
                    auto fa = f, fb = f;
                    if (side) fb[e] += 1; else fa[e] -= 1;
                    const double dud = (U[L.at(fb)] - U[L.at(fa)]) * ih[e];
                    std::array<int, 3> q1 = f, q2 = f; // u_e at the edge, either side in d
                    q1[e] += side;
                    q2[e] += side;
                    q1[d] -= 1;
                    const double due = (m.up[e][Le.at(q2)] - m.up[e][Le.at(q1)]) * ih[d];
                    // eps mu on the edge: mean of the four cells around it.
                    auto c1 = cm, c2 = cp, c3 = cm, c4 = cp;
                    c3[e] += side ? 1 : -1;
                    c4[e] += side ? 1 : -1;
                    const double emu_e = 0.25 * (m.emu[CL.at(c1)] + m.emu[CL.at(c2)] + m.emu[CL.at(c3)] + m.emu[CL.at(c4)]);
                    tau[side] = emu_e * (dud + due);
                }
                visc += (tau[1] - tau[0]) * ih[e];
            }
            // Pressure gradient (outlet: Dirichlet value on the face, half a cell away).
            double dpdx;
            if (below_in && above_in)
                dpdx = (s.p[ce(cp)] - s.p[ce(cm)]) * ih[d];
            else if (above_in)
                dpdx = (s.p[ce(cp)] - m.patch_at(d, false, cp)->pressure) / (0.5 * h[d]);
            else
                dpdx = (m.patch_at(d, true, cm)->pressure - s.p[ce(cm)]) / (0.5 * h[d]);
            // Drag reaction: the cells' force density and coefficient, shared to faces.
            double Fs = 0, Ks = 0;
            if (below_in) {
                const double w = share(d, cm, true);
                Fs += w * s.solid_force[d][ce(cm)];
                Ks += w * s.solid_coef[ce(cm)];
            }
            if (above_in) {
                const double w = share(d, cp, false);
                Fs += w * s.solid_force[d][ce(cp)];
                Ks += w * s.solid_coef[ce(cp)];
            }
            const double ia = 1.0 / (er_f + dt * Ks);
            m.ustar[d][fr] = uf + dt * ia * (-conv - eps_f * dpdx + visc + er_f * g[d] - Fs);
            m.dcoef[d][fr] = dt * eps_f * ia;
            m.relax[d][fr] = er_f * ia;
        };
        // Interior faces (0 < f_d < n_d): the same arithmetic in the same order as `general`,
        // one x row at a time (predictor_row.hpp), with the neighbours as fixed offsets along
        // the row, so that no index is decoded per face (this loop was ~1300 instructions per
        // face) and the row vectorises.
        constexpr int e1 = d == 0 ? 1 : 0, e2 = d == 2 ? 1 : 2;
        const Lattice& L1 = m.fl[e1];
        const Lattice& L2 = m.fl[e2];
        PredictorRow base{};
        {
            const auto ls = L.strides(), l1s = L1.strides(), l2s = L2.strides(), cs = CL.strides();
            for (int e = 0; e < 3; ++e) {
                base.ls[e] = ls[std::size_t(e)];
                base.l1s[e] = l1s[std::size_t(e)];
                base.l2s[e] = l2s[std::size_t(e)];
                base.cs[e] = cs[std::size_t(e)];
                base.ih[e] = ih[e];
            }
            const std::array<std::ptrdiff_t, 3> rs{1, n[0], std::ptrdiff_t(n[0]) * n[1]};
            base.rd = rs[std::size_t(d)];
            base.inv_v = inv_V;
            base.dt = dt;
            base.g = g[std::size_t(d)];
        }
        // Owner computes: each face writes only its own ustar, dcoef, erf. One task per few rows.
        const std::size_t rows = std::size_t(L.N[1]) * std::size_t(L.N[2]);
        parallel_for_blocks(rows, [&](std::size_t rb, std::size_t re) {
            // The drag-reaction shares of a row's faces (see `share`): half, unless the far face
            // of the cell is a wall or inlet, which only happens next to the boundary.
            std::vector<double> wb(std::size_t(L.N[0])), wa(std::size_t(L.N[0]));
            for (std::size_t row = rb; row < re; ++row) {
                const int j = int(row % std::size_t(L.N[1])), k = int(row / std::size_t(L.N[1]));
                if constexpr (d != 0) {
                    const int fd = d == 1 ? j : k;
                    if (fd == 0 || fd == n[d]) {
                        // A wall face (no patch, or a wall patch) takes the one-sided eps rho of
                        // its cell and no velocity, as `general` would give it; inlets and
                        // outlets go through `general`. (The walls of a 5-cell deep bed are
                        // 13 % of all faces; `general` cost them 0.15 ms per gas step.)
                        const bool hi = fd == n[d];
                        const auto& patches = m.bpatch[d][hi ? 1 : 0];
                        const int c_d = hi ? n[d] - 1 : 0; // the cell layer next to the face
                        for (int i = 0; i < L.N[0]; ++i) {
                            const std::size_t tix = std::size_t(i) + std::size_t(n[0]) * std::size_t(d == 1 ? k : j);
                            const BoundaryPatch* p = patches[tix];
                            if (p && (p->type == BoundaryType::velocity_inlet || p->type == BoundaryType::pressure_outlet)) {
                                general(i, j, k);
                                continue;
                            }
                            const std::size_t fr = L.raw({i, j, k});
                            m.erf[d][fr] = m.er[d == 1 ? CL.at(i, c_d, k) : CL.at(i, j, c_d)];
                            m.ustar[d][fr] = 0;
                            m.dcoef[d][fr] = 0;
                            m.relax[d][fr] = 1;
                        }
                        continue;
                    }
                }
                int i0 = 0, i1 = L.N[0];
                if constexpr (d == 0) {
                    general(0, j, k);
                    general(n[0], j, k);
                    i0 = 1;
                    i1 = n[0];
                }
                const auto cnt = std::size_t(i1 - i0);
                for (int i = i0; i < i1; ++i) {
                    std::array<int, 3> f{i, j, k};
                    auto cm = f;
                    cm[d] -= 1;
                    wb[std::size_t(i - i0)] = f[d] > 1 ? 0.5 : share(d, cm, true);
                    wa[std::size_t(i - i0)] = f[d] + 1 < n[d] ? 0.5 : share(d, f, false);
                }
                PredictorRow r = base;
                const std::size_t iU = L.at(i0, j, k), iC = CL.at(i0, j, k), rc = grid.cell(i0, j, k);
                const std::size_t fr = L.raw({i0, j, k});
                r.u = U.data() + iU;
                r.fd = m.fp[d].data() + iU;
                r.f1 = m.fp[e1].data() + L1.at(i0, j, k);
                r.f2 = m.fp[e2].data() + L2.at(i0, j, k);
                r.u1 = m.up[e1].data() + L1.at(i0, j, k);
                r.u2 = m.up[e2].data() + L2.at(i0, j, k);
                r.er = m.er.data() + iC;
                r.emu = m.emu.data() + iC;
                r.divu = m.divu.data() + iC;
                r.eps = s.eps + rc;
                r.p = s.p + rc;
                r.sf = s.solid_force[std::size_t(d)] + rc;
                r.sc = s.solid_coef + rc;
                r.wb = wb.data();
                r.wa = wa.data();
                r.erf = m.erf[d].data() + fr;
                r.ustar = m.ustar[d].data() + fr;
                r.dcoef = m.dcoef[d].data() + fr;
                r.relax = m.relax[d].data() + fr;
                if (vector_rows)
                    predictor_row_avx512(d, r, cnt);
                else
                    predictor_row<d>(r, cnt);
            }
        }, 4);
    };
    predict.template operator()<0>();
    predict.template operator()<1>();
    predict.template operator()<2>();

    // 2. Pressure-correction system, assembled straight into the diagonals (owner computes: each
    //    cell writes its diagonal, right-hand side and its couplings to the upper neighbours).
    {
        // Row by row (gas_rows.hpp): the faces of cell (i, j, k) are those of cell (0, j, k) plus
        // i (the upper x face one further, the upper y and z faces a row and a plane further).
        // A row's first and last cells go alone where their x face is on the boundary.
        parallel_for_blocks(std::size_t(n[2]), [&](std::size_t kb, std::size_t kend) {
            std::vector<double> bterm(static_cast<std::size_t>(n[0]));
            for (int k = int(kb); k < int(kend); ++k) {
                double bsum = 0;
                for (int j = 0; j < n[1]; ++j) {
                    const std::size_t c0 = grid.cell(0, j, k);
                    AssemblyRow r{};
                    r.mm = s.molar_mass + c0;
                    r.eps = s.eps + c0;
                    r.mold = s.mass_old + c0;
                    r.er = m.er.data() + CL.at(0, j, k);
                    const std::size_t lo[3] = {m.fl[0].raw({0, j, k}), m.fl[1].raw({0, j, k}), m.fl[2].raw({0, j, k})};
                    const std::size_t hi[3] = {lo[0] + 1, m.fl[1].raw({0, j + 1, k}), m.fl[2].raw({0, j, k + 1})};
                    for (int d = 0; d < 3; ++d)
                        for (int side = 0; side < 2; ++side) {
                            const std::size_t f = side ? hi[d] : lo[d];
                            r.erf[d][side] = m.erf[d].data() + f;
                            r.ust[d][side] = m.ustar[d].data() + f;
                            r.dco[d][side] = m.dcoef[d].data() + f;
                        }
                    r.diag = m.A.diag.data() + c0;
                    r.ox = m.A.ox.data() + c0;
                    r.oy = m.A.oy.data() + c0;
                    r.oz = m.A.oz.data() + c0;
                    r.b = m.b.data() + c0;
                    r.bterm = bterm.data();
                    for (int d = 0; d < 3; ++d) {
                        r.area[d] = area[d];
                        const int at = d == 1 ? j : k; // the cell's index in d (y and z)
                        r.dx[d][0] = d > 0 && at == 0 ? 0.5 * h[d] : h[d];
                        r.dx[d][1] = d > 0 && at == n[d] - 1 ? 0.5 * h[d] : h[d];
                        r.up_ok[d] = d > 0 && at == n[d] - 1 ? 0.0 : 1.0;
                    }
                    r.V = V;
                    r.dt = dt;
                    r.RT = RT;
                    // Cells [i0, i1) of the row, the x boundary flags of the cells at its ends.
                    auto piece = [&](int i0, int i1) {
                        AssemblyRow q = r;
                        const auto o = std::size_t(i0);
                        for (auto* p : {&q.mm, &q.eps, &q.mold, &q.er})
                            *p += o;
                        for (int d = 0; d < 3; ++d)
                            for (int side = 0; side < 2; ++side) {
                                q.erf[d][side] += o;
                                q.ust[d][side] += o;
                                q.dco[d][side] += o;
                            }
                        for (auto* p : {&q.diag, &q.ox, &q.oy, &q.oz, &q.b, &q.bterm})
                            *p += o;
                        if (i0 == 0)
                            q.dx[0][0] = 0.5 * h[0];
                        if (i1 == n[0]) {
                            q.dx[0][1] = 0.5 * h[0];
                            q.up_ok[0] = 0.0;
                        }
                        if (vector_rows)
                            assembly_row_avx512(q, std::size_t(i1 - i0));
                        else
                            assembly_row(q, std::size_t(i1 - i0));
                    };
                    if (n[0] <= 2) {
                        for (int i = 0; i < n[0]; ++i)
                            piece(i, i + 1);
                    } else {
                        piece(0, 1);
                        piece(1, n[0] - 1);
                        piece(n[0] - 1, n[0]);
                    }
                    for (int i = 0; i < n[0]; ++i) // the plane's sum in cell order
                        bsum += bterm[std::size_t(i)];
                }
                m.plane_sum[std::size_t(k)] = bsum;
            }
        }, 1);
        double bref = 0;
        for (double v : m.plane_sum)
            bref += v;
        bref = std::sqrt(bref);
        double bn = 0;
        for (std::size_t c = 0; c < nc; ++c)
            bn += m.b[c] * m.b[c];
        bn = std::sqrt(bn);
        int iters = 0;
        double err = 0;
        if (bn > par.tolerance * bref) {
            const double rel = std::min(0.5, par.tolerance * bref / bn);
            auto fail = [&](const char* what) {
                throw PhysicsError(step_index, "gas_step", "pressure",
                                   std::string("pressure solve ") + what + " after " + std::to_string(iters) +
                                       " iterations, relative residual " + num(err) +
                                       " (tolerance " + num(rel) + ", cells " + std::to_string(nc) + ")");
            };
            std::copy(s.guess, s.guess + nc, m.x.begin());
            iters = m.A.solve(m.b.data(), m.x.data(), rel, par.max_iterations, par.ic_preconditioner, err);
            if (!(err <= rel))
                fail(std::isfinite(err) ? "did not converge" : "gave a non-finite correction");
            for (std::size_t c = 0; c < nc; ++c)
                if (!std::isfinite(m.x[c]))
                    fail("gave a non-finite correction");
            err *= bn / bref;
        } else {
            std::fill(m.x.begin(), m.x.end(), 0.0);
        }
        std::copy(m.x.begin(), m.x.end(), s.guess);
        stats.solves += 1;
        stats.last_iterations = iters;
        stats.last_error = err;
        stats.total_iterations += iters;
        stats.max_iterations = std::max<std::int64_t>(stats.max_iterations, iters);
        spdlog::debug("gas_step {}: pressure CG {} iterations, residual {:.3e} (x mass rate)",
                      step_index, iters, err);
    }

    // 3. Correct the face velocities, publish fluxes, then the conservative cell state.
    auto correct = [&]<int d>() {
        const Lattice& L = m.fl[d];
        const double c_per_u = dt / h[d]; // Courant number per m/s
        // Row by row (gas_rows.hpp): a row of faces along x has its cells below and above in d
        // at fixed offsets; for x the row's first face has no cell below, its last none above.
        parallel_for_blocks(std::size_t(L.N[2]), [&](std::size_t kb, std::size_t kend) {
        std::vector<double> cf(static_cast<std::size_t>(L.N[0]));
        for (int k = int(kb); k < int(kend); ++k) {
            double worst = 0; // largest |u| dt / h in the plane; NaN sticks once seen
            for (int j = 0; j < L.N[1]; ++j) {
                const std::size_t fr0 = L.raw({0, j, k});
                CorrectionRow r{};
                r.ust = m.ustar[d].data() + fr0;
                r.dc = m.dcoef[d].data() + fr0;
                r.erf = m.erf[d].data() + fr0;
                r.relax = m.relax[d].data() + fr0;
                r.up = m.up[d].data() + L.at(0, j, k);
                r.u = s.u[d] + fr0;
                r.flux = s.flux[d] + fr0;
                r.cf = cf.data();
                r.area = area[d];
                r.c_per_u = c_per_u;
                // Face (i, j, k) lies between cells (i, j, k) - e_d (below) and (i, j, k) (above):
                // cell indices base + i - s_d and base + i, base = cell(0, j, k) (as arithmetic:
                // on the last layer of y or z faces only the cell below exists).
                const int at = d == 1 ? j : k;
                const bool below = d == 0 || at > 0, above = d == 0 || at < n[d];
                const std::size_t sd = d == 0 ? 1 : d == 1 ? std::size_t(n[0]) : std::size_t(n[0]) * std::size_t(n[1]);
                const std::size_t base = grid.cell(0, j, k);
                auto piece = [&](int i0, int i1, bool b, bool a) {
                    CorrectionRow q = r;
                    const auto o = std::size_t(i0);
                    for (auto* p : {&q.ust, &q.dc, &q.erf, &q.relax, &q.up})
                        *p += o;
                    for (auto* p : {&q.u, &q.flux, &q.cf})
                        *p += o;
                    // A missing neighbour's slot reads the other one (a valid address; dropped).
                    q.xm = m.x.data() + (b ? base + o - sd : base + o);
                    q.xp = m.x.data() + (a ? base + o : base + o - sd);
                    q.below = b ? 1.0 : 0.0;
                    q.above = a ? 1.0 : 0.0;
                    q.dx = b && a ? h[d] : 0.5 * h[d];
                    if (vector_rows)
                        correction_row_avx512(q, std::size_t(i1 - i0));
                    else
                        correction_row(q, std::size_t(i1 - i0));
                };
                if (d == 0) {
                    piece(0, 1, false, true);
                    if (n[0] > 1)
                        piece(1, n[0], true, true);
                    piece(n[0], n[0] + 1, true, false);
                } else {
                    piece(0, L.N[0], below, above);
                }
                for (int i = 0; i < L.N[0]; ++i) { // the plane's largest, in face order
                    const double c = cf[std::size_t(i)];
                    if (c > worst || std::isnan(c))
                        worst = c;
                }
            }
            m.plane_courant[d][std::size_t(k)] = worst;
        }
        }, 1);
    };
    correct.template operator()<0>();
    correct.template operator()<1>();
    correct.template operator()<2>();
    parallel_for_blocks(std::size_t(n[2]), [&](std::size_t kb, std::size_t kend) {
    std::vector<double> res(static_cast<std::size_t>(n[0]));
    for (int k = int(kb); k < int(kend); ++k) {
        double worst = 0;
        std::size_t bad = 0;
        for (int j = 0; j < n[1]; ++j) {
            const std::size_t c0 = grid.cell(0, j, k);
            // The faces of cell (i, j, k): those of cell (0, j, k) plus i (see the assembly).
            const CellUpdateRow r{s.flux[0] + m.fl[0].raw({0, j, k}),
                                  s.flux[1] + m.fl[1].raw({0, j, k}),
                                  s.flux[1] + m.fl[1].raw({0, j + 1, k}),
                                  s.flux[2] + m.fl[2].raw({0, j, k}),
                                  s.flux[2] + m.fl[2].raw({0, j, k + 1}),
                                  s.mass_old + c0, s.eps + c0, s.molar_mass + c0,
                                  s.mass + c0, s.rho + c0, s.p + c0, res.data(), V, dt, RT};
            if (vector_rows)
                cell_update_row_avx512(r, std::size_t(n[0]));
            else
                cell_update_row(r, std::size_t(n[0]));
            for (int i = 0; i < n[0]; ++i) {
                const std::size_t c = c0 + std::size_t(i);
                worst = std::max(worst, res[std::size_t(i)]);
                // Positive and finite (false for NaN): the health check's cell part.
                bad += !(s.p[c] > 0 && s.p[c] <= max_finite && s.rho[c] > 0 && s.rho[c] <= max_finite);
            }
        }
        m.plane_sum[std::size_t(k)] = worst;
        m.plane_bad[std::size_t(k)] = bad;
    }
    }, 1);
    stats.max_continuity_residual = *std::max_element(m.plane_sum.begin(), m.plane_sum.end());
    health_check(m.plane_courant, m.relax, m.fl, m.up, m.plane_bad, grid, par, dt, step_index, s, stats);
}

void setup_gas(World& w, const Grid& grid, double p0, double molar_mass, double mu) {
    w.add_fields<VolumeFraction, Pressure, Density, MolarMass, Viscosity, CellMassOld, CellMass,
                 PressureCorrection>();
    w.add_fields<coupling::SolidDragForce, coupling::SolidDragCoef, coupling::CellVelocity,
                 coupling::PressureGradient>();
    w.add_fields<VelocityX, MassFluxX>();
    w.add_fields<VelocityY, MassFluxY>();
    w.add_fields<VelocityZ, MassFluxZ>();
    w.cells().resize(grid.cells());
    w.set(EntityKind::face_x).resize(grid.faces(0));
    w.set(EntityKind::face_y).resize(grid.faces(1));
    w.set(EntityKind::face_z).resize(grid.faces(2));
    w.emplace<Grid>(grid);
    if (!w.has<GasBoundary>())
        w.emplace<GasBoundary>();
    if (!w.has<GasParams>())
        w.emplace<GasParams>();
    w.emplace<PressureSolverStats>();
    auto eps = w.span<VolumeFraction>();
    auto p = w.span<Pressure>();
    auto mm = w.span<MolarMass>();
    auto visc = w.span<Viscosity>();
    for (std::size_t c = 0; c < grid.cells(); ++c) {
        eps[c] = 1.0;
        p[c] = p0;
        mm[c] = molar_mass;
        visc[c] = mu;
    }
    sync_gas_state(w);
}

void sync_gas_state(World& w) {
    const auto& par = w.get<GasParams>();
    const double RT = par.gas_constant * par.temperature;
    auto eps = w.span<VolumeFraction>();
    auto p = w.span<Pressure>();
    auto mm = w.span<MolarMass>();
    auto rho = w.span<Density>();
    auto mass = w.span<CellMass>();
    auto mold = w.span<CellMassOld>();
    for (std::size_t c = 0; c < eps.size(); ++c) {
        rho[c] = p[c] * mm[c] / RT;
        mass[c] = eps[c] * rho[c];
        mold[c] = mass[c];
    }
}

void set_uniform_velocity(World& w, const std::array<double, 3>& u) {
    const auto& grid = w.get<Grid>();
    auto eps = w.span<VolumeFraction>();
    auto rho = w.span<Density>();
    const std::array<double, 3> area{grid.h[1] * grid.h[2], grid.h[0] * grid.h[2], grid.h[0] * grid.h[1]};
    auto fill = [&](auto vel, auto flux, int d) {
        std::array<int, 3> N = grid.n;
        N[d] += 1;
        for (int k = 0; k < N[2]; ++k)
            for (int j = 0; j < N[1]; ++j)
                for (int i = 0; i < N[0]; ++i) {
                    std::array<int, 3> f{i, j, k}, a = f, b = f;
                    a[d] = std::max(0, f[d] - 1);
                    b[d] = std::min(grid.n[d] - 1, f[d]);
                    const std::size_t ca = grid.cell(a[0], a[1], a[2]), cb = grid.cell(b[0], b[1], b[2]);
                    const std::size_t fr = std::size_t(i) + std::size_t(N[0]) * (j + std::size_t(N[1]) * k);
                    vel[fr] = u[d];
                    flux[fr] = 0.5 * (eps[ca] * rho[ca] + eps[cb] * rho[cb]) * u[d] * area[d];
                }
    };
    fill(w.span<VelocityX>(), w.span<MassFluxX>(), 0);
    fill(w.span<VelocityY>(), w.span<MassFluxY>(), 1);
    fill(w.span<VelocityZ>(), w.span<MassFluxZ>(), 2);
}

} // namespace fb::gas
