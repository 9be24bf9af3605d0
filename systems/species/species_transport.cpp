#include "systems/species/species_transport.hpp"

#include "engine/parallel.hpp"
#include "systems/species/face_row.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

// Implementation notes (performance; the numerics are those of the header).
// - Every loop walks the grid in rows of x with flat indices: for cell c = i + nx (j + ny k) the
//   low faces are x: c + (j + ny k), y: c + nx k, z: c (grid.hpp layouts), so no loop divides.
// - The arithmetic of each face value, cell update and CG step is written exactly as in the first
//   (per-cell generic) version, so the fractions are bit-identical to it; only the number of passes
//   over memory, the index work and the branches changed. Measured on the Geldart-B grid (30 000
//   cells, bench/species): the per-cell i, j, k divisions and data-dependent neighbour branches of
//   the diffusion operator were most of the cost; the 40 % of cells on the y walls of a 5-cell
//   deep bed take the branch-free path too (zero face coefficients, see Stencil::row).
// - A face with zero mass flux carries nothing; its limiter is skipped.
// - Reductions that feed the solution (CG dot products) go through one deterministic reduce per
//   pass with the grain of deterministic_sum, so the summation tree is the same for any thread
//   count; maxima are exact in any order.

namespace fb::species {

namespace {

using Fractions = std::array<const double*, max_transported>;

// van Leer (1974) limiter as a function of the upwind difference a = y_C - y_U and the downwind
// difference b = y_D - y_C (r = a / b): psi = 2 r / (1 + r) = 2 a / (a + b) for r > 0, else 0.
// Written without the division a / b so that b = 0 needs no special case.
[[nodiscard]] inline double van_leer(double a, double b) noexcept {
    return a * b > 0.0 ? 2.0 * a / (a + b) : 0.0;
}

// The cell masses at sub-step boundary k of n (linear in time between M_old and M_new): the
// field itself at the ends, else written into `scratch`.
inline const double* lerp_mass(const double* m_old, const double* m_new, std::size_t nc, int k,
                               int n, std::vector<double>& scratch) {
    if (k == 0)
        return m_old;
    if (k == n)
        return m_new;
    scratch.resize(nc);
    const double w = double(k) / double(n);
    parallel_for_blocks(nc, [&](std::size_t b, std::size_t e) {
        for (std::size_t c = b; c < e; ++c)
            scratch[c] = m_old[c] + w * (m_new[c] - m_old[c]);
    });
    return scratch.data();
}

// Species face fluxes g[s] = F y_f,s of one interior face between cells `left` (-) and `right` (+)
// cs apart; hu_pos / hu_neg: whether the upwind-of-upwind cell exists for F >= 0 / F < 0.
template <int NT>
inline void interior_face(double F, const Fractions& y, int nt_rt, std::size_t left,
                          std::size_t right, std::size_t cs, bool hu_pos, bool hu_neg,
                          double* g_face) noexcept {
    const int nt = NT > 0 ? NT : nt_rt;
    if (F == 0.0) { // no flow: the face carries nothing (skips the limiter)
        for (int s = 0; s < nt; ++s)
            g_face[s] = 0.0;
        return;
    }
    const bool pos = F >= 0.0;
    const std::size_t C = pos ? left : right;
    const std::size_t D = pos ? right : left;
    const bool has_u = pos ? hu_pos : hu_neg;
    // One limiter for all species: the smallest psi of any species (the closing one included)
    // whose downwind difference is non-zero.
    double psi = 0.0;
    if (has_u) {
        const std::size_t U = pos ? left - cs : right + cs;
        psi = 2.0;
        double sa = 0, sb = 0;
        for (int s = 0; s < nt; ++s) {
            const double ua = y[s][C] - y[s][U];
            const double ub = y[s][D] - y[s][C];
            sa += ua;
            sb += ub;
            if (ub != 0.0)
                psi = std::min(psi, van_leer(ua, ub));
        }
        if (nt >= 2 && sb != 0.0)
            psi = std::min(psi, van_leer(-sa, -sb));
    }
    const double w = 0.5 * psi;
    for (int s = 0; s < nt; ++s)
        g_face[s] = F * (y[s][C] + w * (y[s][D] - y[s][C]));
}

// A boundary face of cell `cell`: an inflowing inlet face carries the inlet composition, every
// other one the cell's own fractions.
template <int NT>
inline void boundary_face(double F, bool lo, const double* inlet, const Fractions& y, int nt_rt,
                          std::size_t cell, double* g_face) noexcept {
    const int nt = NT > 0 ? NT : nt_rt;
    const bool inflow = lo ? F > 0.0 : F < 0.0;
    const double* yin = inflow ? inlet : nullptr;
    if (yin)
        for (int s = 0; s < nt; ++s)
            g_face[s] = F * yin[s + 1];
    else
        for (int s = 0; s < nt; ++s)
            g_face[s] = F * y[s][cell];
}

template <int NT, bool Average>
inline void store(const double* g_face, int nt_rt, double* out, std::size_t nf, std::size_t f) {
    const int nt = NT > 0 ? NT : nt_rt;
    if constexpr (Average)
        for (int s = 0; s < nt; ++s)
            out[s * nf + f] = 0.5 * (out[s * nf + f] + g_face[s]);
    else
        for (int s = 0; s < nt; ++s)
            out[s * nf + f] = g_face[s];
}

// Species face fluxes G_s = F y_f,s on every face of axis d, from the fractions y, species-major
// in `out`. Average: out = (out + G) / 2 (the Heun average) instead of out = G.
template <int NT, bool Average>
void face_fluxes_axis(const Grid& g, int d, const double* flux, int nt, const Fractions& y,
                      const std::vector<const double*>& inlet_lo,
                      const std::vector<const double*>& inlet_hi, double* out) {
    const std::size_t nx = g.n[0], ny = g.n[1], nz = g.n[2];
    const std::size_t nf = g.faces(d);
    std::array<std::size_t, 3> m{nx, ny, nz};
    m[d] += 1;
    const std::size_t nrows = m[1] * m[2];
    // One transported species: the interior faces by rows (face_row.hpp), vectorised where the
    // CPU has AVX-512; several: face by face.
    const bool vector_rows = species_kernel() == simd::Kernel::avx512;
    auto rows = [&](const FaceRow& r, std::size_t n) {
        if (vector_rows)
            face_row_avx512(Average, r, n);
        else
            face_row<Average>(r, n);
    };
    parallel_for_blocks(
        nrows,
        [&](std::size_t rb, std::size_t re) {
            std::array<double, max_transported> gf{};
            for (std::size_t row = rb; row < re; ++row) {
                const std::size_t c1 = row % m[1], c2 = row / m[1];
                const std::size_t fb = m[0] * row;      // first face of the row
                const std::size_t cb = nx * (c1 + ny * c2); // + side cell of the row's first face
                if (d == 0) {
                    const std::size_t t = c1 + ny * c2;
                    boundary_face<NT>(flux[fb], true, inlet_lo[t], y, nt, cb, gf.data());
                    store<NT, Average>(gf.data(), nt, out, nf, fb);
                    if (NT == 1) {
                        // Runs of faces i in [1, nx) with the same far-cell flags (i >= 2,
                        // i + 2 <= nx): [1], [2, nx - 2], [nx - 1] on a row of 4 or more.
                        for (std::size_t i = 1; i < nx;) {
                            const bool lo = i >= 2, hi = i + 2 <= nx;
                            std::size_t e = i + 1;
                            while (e < nx && (e >= 2) == lo && (e + 2 <= nx) == hi)
                                ++e;
                            rows(FaceRow{flux + fb + i, y[0] + cb + i - 1, out + fb + i, 1, lo, hi}, e - i);
                            i = e;
                        }
                    } else {
                        for (std::size_t i = 1; i < nx; ++i) {
                            interior_face<NT>(flux[fb + i], y, nt, cb + i - 1, cb + i, 1, i >= 2,
                                              i + 2 <= nx, gf.data());
                            store<NT, Average>(gf.data(), nt, out, nf, fb + i);
                        }
                    }
                    boundary_face<NT>(flux[fb + nx], false, inlet_hi[t], y, nt, cb + nx - 1,
                                      gf.data());
                    store<NT, Average>(gf.data(), nt, out, nf, fb + nx);
                    continue;
                }
                const std::size_t a = d == 1 ? c1 : c2;
                const std::size_t nd = d == 1 ? ny : nz;
                const std::size_t cs = d == 1 ? nx : nx * ny;
                if (a == 0 || a == nd) {
                    const bool lo = a == 0;
                    const std::size_t tb = nx * (d == 1 ? c2 : c1);
                    const auto& tab = lo ? inlet_lo : inlet_hi;
                    const std::size_t cell0 = lo ? cb : cb - cs;
                    for (std::size_t i = 0; i < nx; ++i) {
                        boundary_face<NT>(flux[fb + i], lo, tab[tb + i], y, nt, cell0 + i,
                                          gf.data());
                        store<NT, Average>(gf.data(), nt, out, nf, fb + i);
                    }
                    continue;
                }
                const bool hu_pos = a >= 2, hu_neg = a + 2 <= nd;
                if (NT == 1) {
                    rows(FaceRow{flux + fb, y[0] + cb - cs, out + fb, std::ptrdiff_t(cs), hu_pos, hu_neg}, nx);
                    continue;
                }
                for (std::size_t i = 0; i < nx; ++i) {
                    interior_face<NT>(flux[fb + i], y, nt, cb + i - cs, cb + i, cs, hu_pos, hu_neg,
                                      gf.data());
                    store<NT, Average>(gf.data(), nt, out, nf, fb + i);
                }
            }
        },
        16);
}

template <bool Average>
void face_fluxes(const Grid& g, int d, const double* flux, int nt, const Fractions& y,
                 const std::vector<const double*>& lo, const std::vector<const double*>& hi,
                 double* out) {
    switch (nt) {
    case 1: face_fluxes_axis<1, Average>(g, d, flux, nt, y, lo, hi, out); break;
    case 2: face_fluxes_axis<2, Average>(g, d, flux, nt, y, lo, hi, out); break;
    case 3: face_fluxes_axis<3, Average>(g, d, flux, nt, y, lo, hi, out); break;
    default: face_fluxes_axis<0, Average>(g, d, flux, nt, y, lo, hi, out); break;
    }
}

// y_out = (M_a y_in - (h / V) sum_faces G) / M_b, cell by cell (in place allowed).
void cell_update(const Grid& g, const std::array<std::vector<double>, 3>& G, int nt,
                 const Fractions& y_in, const std::array<double*, max_transported>& y_out,
                 const double* m_a, const double* m_b, double h) {
    const std::size_t nx = g.n[0], ny = g.n[1], nz = g.n[2];
    const std::size_t nxy = nx * ny;
    const std::array<std::size_t, 3> nf{g.faces(0), g.faces(1), g.faces(2)};
    const double hv = h / g.volume();
    parallel_for_blocks(
        ny * nz,
        [&](std::size_t rb, std::size_t re) {
            for (std::size_t row = rb; row < re; ++row) {
                const std::size_t kk = row / ny;
                const std::size_t cb = nx * row;
                const std::size_t fxb = cb + row, fyb = cb + nx * kk;
                for (int s = 0; s < nt; ++s) {
                    const double* gx = G[0].data() + s * nf[0] + fxb;
                    const double* gy = G[1].data() + s * nf[1] + fyb;
                    const double* gz = G[2].data() + s * nf[2] + cb;
                    const double* yi = y_in[s] + cb;
                    const double* ma = m_a + cb;
                    const double* mb = m_b + cb;
                    double* yo = y_out[s] + cb;
                    for (std::size_t i = 0; i < nx; ++i) {
                        double net = 0;
                        net += gx[i + 1] - gx[i];
                        net += gy[i + nx] - gy[i];
                        net += gz[i + nxy] - gz[i];
                        yo[i] = (ma[i] * yi[i] - hv * net) / mb[i];
                    }
                }
            }
        },
        16);
}

// fn(c, i, j, k) for the cells c in [b, e) in index order.
template <class Fn>
inline void for_cells(const Grid& g, std::size_t b, std::size_t e, Fn&& fn) {
    const std::size_t nx = g.n[0], ny = g.n[1];
    std::size_t i = b % nx, j = (b / nx) % ny, k = b / (nx * ny);
    for (std::size_t c = b; c < e; ++c) {
        fn(c, i, j, k);
        if (++i == nx) {
            i = 0;
            if (++j == ny) {
                j = 0;
                ++k;
            }
        }
    }
}

// fn(cb, i0, i1, j, k) for the cells [b, e) in index order, split into pieces of x rows:
// cells cb + i0 .. cb + i1 - 1 of row (j, k), cb the row's first cell.
template <class Fn>
inline void for_row_pieces(const Grid& g, std::size_t b, std::size_t e, Fn&& fn) {
    const std::size_t nx = g.n[0], ny = g.n[1];
    std::size_t row = b / nx, i0 = b % nx;
    while (b < e) {
        const std::size_t i1 = std::min(nx, i0 + (e - b));
        fn(nx * row, i0, i1, row % ny, row / ny);
        b += i1 - i0;
        i0 = 0;
        ++row;
    }
}

// The diffusion operator's face coefficients K_f (stored at each face's index; boundary faces
// unused) and lap(x)_c = sum over the face neighbours nb of K_f (x_c - x_nb), summed in the order
// x-, x+, y-, y+, z-, z+ (the order fixes the rounding).
struct Stencil {
    std::size_t nx, ny, nz, nxy;
    const double* kx;
    const double* ky;
    const double* kz;

    // Any cell (boundary faces skipped).
    [[nodiscard]] double lap(const double* x, std::size_t c, std::size_t i, std::size_t j,
                             std::size_t k) const noexcept {
        const std::size_t ix = c + j + ny * k, iy = c + nx * k;
        double l = 0;
        if (i > 0)
            l += kx[ix] * (x[c] - x[c - 1]);
        if (i + 1 < nx)
            l += kx[ix + 1] * (x[c] - x[c + 1]);
        if (j > 0)
            l += ky[iy] * (x[c] - x[c - nx]);
        if (j + 1 < ny)
            l += ky[iy + nx] * (x[c] - x[c + nx]);
        if (k > 0)
            l += kz[c] * (x[c] - x[c - nxy]);
        if (k + 1 < nz)
            l += kz[c + nxy] * (x[c] - x[c + nxy]);
        return l;
    }

    // out(c, lap) for the cells cb + [i0, i1) of row (j, k). Away from the x ends the terms are
    // summed without branches: a missing y or z neighbour reads the cell itself through a face
    // coefficient of 0 (the term is +0, and the running sum, never -0, is unchanged exactly).
    template <class Out>
    void row(const double* x, const double* zeros, std::size_t cb, std::size_t i0, std::size_t i1,
             std::size_t j, std::size_t k, Out&& out) const {
        if (nx < 3) {
            for (std::size_t i = i0; i < i1; ++i)
                out(cb + i, lap(x, cb + i, i, j, k));
            return;
        }
        std::size_t a = i0, e = i1;
        if (a == 0) {
            out(cb, lap(x, cb, 0, j, k));
            a = 1;
        }
        const bool last = e == nx;
        if (last)
            e = nx - 1;
        const std::size_t ix0 = cb + j + ny * k, iy0 = cb + nx * k;
        const double* kxr = kx + ix0;
        const double* kym = j > 0 ? ky + iy0 : zeros;
        const double* kyp = j + 1 < ny ? ky + iy0 + nx : zeros;
        const double* kzm = k > 0 ? kz + cb : zeros;
        const double* kzp = k + 1 < nz ? kz + cb + nxy : zeros;
        const double* xr = x + cb;
        const double* xym = j > 0 ? xr - nx : xr;
        const double* xyp = j + 1 < ny ? xr + nx : xr;
        const double* xzm = k > 0 ? xr - nxy : xr;
        const double* xzp = k + 1 < nz ? xr + nxy : xr;
        for (std::size_t i = a; i < e; ++i) {
            const double xc = xr[i];
            double l = 0;
            l += kxr[i] * (xc - xr[i - 1]);
            l += kxr[i + 1] * (xc - xr[i + 1]);
            l += kym[i] * (xc - xym[i]);
            l += kyp[i] * (xc - xyp[i]);
            l += kzm[i] * (xc - xzm[i]);
            l += kzp[i] * (xc - xzp[i]);
            out(cb + i, l);
        }
        if (last && i0 < nx)
            out(cb + nx - 1, lap(x, cb + nx - 1, nx - 1, j, k));
    }
};

} // namespace

void SpeciesTransport::advance(const TransportFields& f, TracerBudget& budget, double time,
                               double dt) {
    const Grid& g = *f.grid;
    const int nt = f.transported;
    const std::size_t nc = g.cells();
    const double V = g.volume();
    diag_ = {};
    if (nt <= 0)
        return;

    if (!budget.initialized) {
        for (int s = 0; s < nt; ++s)
            budget.initial[s] = V * deterministic_sum<double>(
                                        nc, [&](std::size_t c) { return f.m_old[c] * f.y[s][c]; });
        budget.initialized = true;
    }

    // Courant number (outflow mass per step over the smaller cell mass), continuity residual and
    // positivity, cell by cell; max is exact, so the reduction is deterministic.
    struct Stat {
        double courant = 0, residual = 0;
        bool positive = true;
    };
    const std::size_t nx = g.n[0], ny = g.n[1], nxy = nx * ny;
    const double* fx = f.flux[0];
    const double* fy = f.flux[1];
    const double* fz = f.flux[2];
    const Stat st = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, nc, default_grain), Stat{},
        [&](const tbb::blocked_range<std::size_t>& r, Stat acc) {
            for_cells(g, r.begin(), r.end(), [&](std::size_t c, std::size_t, std::size_t j,
                                                 std::size_t k) {
                const std::size_t ix = c + j + ny * k, iy = c + nx * k;
                const double lo[3] = {fx[ix], fy[iy], fz[c]};
                const double hi[3] = {fx[ix + 1], fy[iy + nx], fz[c + nxy]};
                double out = 0, net = 0;
                for (int d = 0; d < 3; ++d) {
                    out += std::max(0.0, -lo[d]) + std::max(0.0, hi[d]);
                    net += hi[d] - lo[d];
                }
                const double m_min = std::min(f.m_old[c], f.m_new[c]);
                if (!(m_min > 0.0)) {
                    acc.positive = false;
                    return;
                }
                acc.courant = std::max(acc.courant, out * dt / (m_min * V));
                const double res = (f.m_new[c] - f.m_old[c]) * V / dt + net;
                acc.residual = std::max(acc.residual, std::abs(res) * dt / (f.m_new[c] * V));
            });
            return acc;
        },
        [](Stat a, const Stat& b) {
            a.courant = std::max(a.courant, b.courant);
            a.residual = std::max(a.residual, b.residual);
            a.positive = a.positive && b.positive;
            return a;
        });
    diag_.courant = st.courant;
    diag_.continuity_residual = st.residual;
    diag_.mass_positive = st.positive;
    if (!st.positive || !std::isfinite(st.courant))
        return; // check() reports it; the fractions are left untouched

    // Inlet composition of each boundary face at the start of the step: the owning patch of each
    // face (later patches override earlier ones, as GasBoundary::find), then its composition.
    for (int side = 0; side < 6; ++side) {
        const int d = side / 2;
        const auto face = static_cast<gas::BoundaryFace>(side);
        const std::size_t na = d == 0 ? g.n[1] : g.n[0];
        const std::size_t nb = d == 2 ? g.n[1] : g.n[2];
        auto& owner = owner_[side];
        f.boundary->owners(face, int(na), int(nb), owner);
        auto& tab = inlet_[side];
        tab.assign(na * nb, nullptr);
        const gas::BoundaryPatch* last = nullptr;
        const double* comp = nullptr;
        for (std::size_t t = 0; t < tab.size(); ++t) {
            const gas::BoundaryPatch* p = owner[t];
            if (!p || p->type != gas::BoundaryType::velocity_inlet)
                continue;
            if (p != last) { // a patch's composition once per run of its faces
                last = p;
                const auto& c = p->inlet_composition(time);
                comp = c.data();
                if (static_cast<int>(c.size()) != f.set->count()) {
                    diag_.bad_inlet = p->name; // check() reports it; the face acts as a wall
                    comp = nullptr;
                }
            }
            tab[t] = comp;
        }
    }

    // Sub-cycles so that each sub-step satisfies the Courant condition C <= 1/2.
    const int n = std::max(1, static_cast<int>(std::ceil(st.courant / 0.5 - 1e-12)));
    diag_.substeps = n;
    for (int d = 0; d < 3; ++d)
        face_flux_[d].resize(g.faces(d) * nt);
    y1_.resize(nc * nt);
    for (int k = 0; k < n; ++k)
        convect(f, budget, dt / n, k, n);
    if (opt_.diffusion)
        diffuse(f, dt);
}

void SpeciesTransport::convect(const TransportFields& f, TracerBudget& budget, double h, int k,
                               int n) {
    const Grid& g = *f.grid;
    const int nt = f.transported;
    const std::size_t nc = g.cells();
    Fractions y_now{}, y_one{};
    std::array<double*, max_transported> y1w{};
    for (int s = 0; s < nt; ++s) {
        y_now[s] = f.y[s];
        y1w[s] = y1_.data() + s * nc;
        y_one[s] = y1w[s];
    }
    const double* m_a = lerp_mass(f.m_old, f.m_new, nc, k, n, m_sub_[0]);
    const double* m_b = lerp_mass(f.m_old, f.m_new, nc, k + 1, n, m_sub_[1]);
    // Stage 1: forward Euler from y^n.
    for (int d = 0; d < 3; ++d)
        face_fluxes<false>(g, d, f.flux[d], nt, y_now, inlet_[2 * d], inlet_[2 * d + 1],
                           face_flux_[d].data());
    cell_update(g, face_flux_, nt, y_now, y1w, m_a, m_b, h);
    // Stage 2: average of the stage fluxes, applied to y^n (Heun).
    for (int d = 0; d < 3; ++d)
        face_fluxes<true>(g, d, f.flux[d], nt, y_one, inlet_[2 * d], inlet_[2 * d + 1],
                          face_flux_[d].data());
    cell_update(g, face_flux_, nt, y_now, f.y, m_a, m_b, h);

    // Budget: the same boundary fluxes the cells saw, summed serially in face order.
    const std::size_t nx = g.n[0], ny = g.n[1], nz = g.n[2];
    auto add = [&](int d, std::size_t fi, bool lo, std::size_t t) {
        const std::size_t nf = g.faces(d);
        const bool is_inlet = (lo ? inlet_[2 * d] : inlet_[2 * d + 1])[t] != nullptr;
        for (int s = 0; s < nt; ++s) {
            const double inward = (lo ? h : -h) * face_flux_[d][s * nf + fi];
            if (is_inlet)
                budget.injected[s] += inward;
            else
                budget.out[s] -= inward;
        }
    };
    for (std::size_t row = 0; row < ny * nz; ++row) { // x faces: i = 0 and i = nx of each row
        add(0, (nx + 1) * row, true, row);
        add(0, (nx + 1) * row + nx, false, row);
    }
    for (std::size_t kk = 0; kk < nz; ++kk) { // y faces: j = 0 and j = ny of each plane
        for (std::size_t i = 0; i < nx; ++i)
            add(1, i + nx * (ny + 1) * kk, true, i + nx * kk);
        for (std::size_t i = 0; i < nx; ++i)
            add(1, i + nx * (ny + (ny + 1) * kk), false, i + nx * kk);
    }
    for (std::size_t t = 0; t < nx * ny; ++t) // z faces: k = 0 and k = nz
        add(2, t, true, t);
    for (std::size_t t = 0; t < nx * ny; ++t)
        add(2, t + nx * ny * nz, false, t);
}

void SpeciesTransport::diffuse(const TransportFields& f, double dt) {
    const Grid& g = *f.grid;
    const std::size_t nc = g.cells();
    const std::size_t nx = g.n[0], ny = g.n[1], nz = g.n[2], nxy = nx * ny;
    const double V = g.volume();
    const double* m = f.m_new;
    for (auto* v : {&r_, &z_, &p_, &q_, &diag_m_, &sk_, &mvdt_})
        v->resize(nc);
    for (int d = 0; d < 3; ++d)
        k_face_[d].resize(g.faces(d));
    double* kx = k_face_[0].data();
    double* ky = k_face_[1].data();
    double* kz = k_face_[2].data();
    double* mvdt = mvdt_.data();
    double* sk_c = sk_.data();
    double* r = r_.data();
    double* z = z_.data();
    double* p = p_.data();
    double* q = q_.data();
    double* dm = diag_m_.data();
    diag_.theta = 1.0;
    bool any = false;
    double D_done = -1.0; // the diffusivity the face coefficients were last built for
    double lambda = 0.0;
    const Stencil st{nx, ny, nz, nxy, kx, ky, kz};
    zeros_.assign(nx, 0.0);
    const double* zeros = zeros_.data();
    struct MaxSum {
        double max = 0, sum = 0;
    };
    for (int s = 0; s < f.transported; ++s) {
        const double D = f.set->diffusivity[s + 1];
        if (!(D > 0.0))
            continue;
        if (D != D_done) {
            // K_f = D (eps rho)_f A / h = D M_f V / h^2 with M_f the mean of the two cells' M_new;
            // each cell stores its low faces, sums all of its faces into sk and divides for lambda.
            std::array<double, 3> hk{};
            for (int d = 0; d < 3; ++d)
                hk[d] = 0.5 * (D * V / (g.h[d] * g.h[d]));
            // Face coefficients, 0 on the boundary faces (no diffusive flux crosses them).
            parallel_for_blocks(ny * nz, [&](std::size_t rb, std::size_t re) {
                for (std::size_t row = rb; row < re; ++row) {
                    const std::size_t cb = nx * row, fb = (nx + 1) * row;
                    kx[fb] = kx[fb + nx] = 0.0;
                    for (std::size_t i = 1; i < nx; ++i)
                        kx[fb + i] = hk[0] * (m[cb + i] + m[cb + i - 1]);
                }
            }, 16);
            parallel_for_blocks((ny + 1) * nz, [&](std::size_t rb, std::size_t re) {
                for (std::size_t row = rb; row < re; ++row) {
                    const std::size_t jf = row % (ny + 1), k = row / (ny + 1);
                    double* kr = ky + nx * row;
                    if (jf == 0 || jf == ny) {
                        std::fill(kr, kr + nx, 0.0);
                        continue;
                    }
                    const double* mr = m + nx * (jf + ny * k);
                    for (std::size_t i = 0; i < nx; ++i)
                        kr[i] = hk[1] * (mr[i] + mr[i - nx]);
                }
            }, 16);
            parallel_for_blocks(ny * (nz + 1), [&](std::size_t rb, std::size_t re) {
                for (std::size_t row = rb; row < re; ++row) {
                    double* kr = kz + nx * row;
                    if (row < ny || row >= ny * nz) {
                        std::fill(kr, kr + nx, 0.0);
                        continue;
                    }
                    const double* mr = m + nx * row;
                    for (std::size_t i = 0; i < nx; ++i)
                        kr[i] = hk[2] * (mr[i] + mr[i - nxy]);
                }
            }, 16);
            // sum_f K_f per cell (the boundary zeros change no sum), M V / dt, and
            // lambda = max dt sum_f K_f / (M V).
            lambda = tbb::parallel_reduce(
                tbb::blocked_range<std::size_t>(0, nc, default_grain), 0.0,
                [&](const tbb::blocked_range<std::size_t>& rg, double acc) {
                    for_row_pieces(g, rg.begin(), rg.end(), [&](std::size_t cb, std::size_t i0,
                                                                std::size_t i1, std::size_t j,
                                                                std::size_t k) {
                        const std::size_t ix0 = cb + j + ny * k, iy0 = cb + nx * k;
                        for (std::size_t i = i0; i < i1; ++i) {
                            const std::size_t c = cb + i;
                            double sk = 0;
                            sk += kx[ix0 + i];
                            sk += kx[ix0 + i + 1];
                            sk += ky[iy0 + i];
                            sk += ky[iy0 + i + nx];
                            sk += kz[c];
                            sk += kz[c + nxy];
                            sk_c[c] = sk;
                            mvdt[c] = m[c] * V / dt;
                            acc = std::max(acc, sk * dt / (m[c] * V));
                        }
                    });
                    return acc;
                },
                [](double a, double b) { return std::max(a, b); });
            D_done = D;
        }
        // theta: Crank-Nicolson unless its explicit half would break the maximum principle.
        const double theta = std::max(0.5, 1.0 - 1.0 / std::max(lambda, 1e-300));
        diag_.theta = std::min(diag_.theta, theta);
        any = true;
        double* y = f.y[s];
        // One pass: right-hand side q = M V/dt y* - (1 - theta) lap(y*), diagonal, and with
        // x0 = y* (a uniform y* has residual exactly 0 and is kept as is) the residual
        // r = q - A y*, z = r / diag, p = z, max |z| and r.z.
        const MaxSum r0 = tbb::parallel_deterministic_reduce(
            tbb::blocked_range<std::size_t>(0, nc, default_grain), MaxSum{},
            [&](const tbb::blocked_range<std::size_t>& rg, MaxSum acc) {
                for_row_pieces(g, rg.begin(), rg.end(), [&](std::size_t cb, std::size_t i0,
                                                            std::size_t i1, std::size_t j,
                                                            std::size_t k) {
                    st.row(y, zeros, cb, i0, i1, j, k, [&](std::size_t c, double lap) {
                        const double rhs = mvdt[c] * y[c] - (1.0 - theta) * lap;
                        dm[c] = mvdt[c] + theta * sk_c[c];
                        r[c] = rhs - (mvdt[c] * y[c] + theta * lap);
                        z[c] = r[c] / dm[c];
                        p[c] = z[c];
                    });
                    for (std::size_t c = cb + i0; c < cb + i1; ++c) {
                        acc.max = std::max(acc.max, std::abs(z[c]));
                        acc.sum += r[c] * z[c];
                    }
                });
                return acc;
            },
            [](MaxSum a, const MaxSum& b) { return MaxSum{std::max(a.max, b.max), a.sum + b.sum}; });
        int it = 0;
        bool converged = r0.max <= opt_.solver_tolerance;
        if (!converged) {
            double rz = r0.sum;
            while (it < opt_.solver_max_iterations) {
                ++it;
                // q = A p and p.q in one pass.
                const double pq = tbb::parallel_deterministic_reduce(
                    tbb::blocked_range<std::size_t>(0, nc, default_grain), 0.0,
                    [&](const tbb::blocked_range<std::size_t>& rg, double acc) {
                        for_row_pieces(g, rg.begin(), rg.end(),
                                       [&](std::size_t cb, std::size_t i0, std::size_t i1,
                                           std::size_t j, std::size_t k) {
                                           st.row(p, zeros, cb, i0, i1, j, k,
                                                  [&](std::size_t c, double lap) {
                                                      q[c] = mvdt[c] * p[c] + theta * lap;
                                                  });
                                           for (std::size_t c = cb + i0; c < cb + i1; ++c)
                                               acc += p[c] * q[c];
                                       });
                        return acc;
                    },
                    [](double a, double b) { return a + b; });
                const double alpha = rz / pq;
                // Update, max |z| and r.z in one pass.
                const MaxSum u = tbb::parallel_deterministic_reduce(
                    tbb::blocked_range<std::size_t>(0, nc, default_grain), MaxSum{},
                    [&](const tbb::blocked_range<std::size_t>& rg, MaxSum acc) {
                        for (std::size_t c = rg.begin(); c != rg.end(); ++c) {
                            y[c] += alpha * p[c];
                            r[c] -= alpha * q[c];
                            z[c] = r[c] / dm[c];
                            acc.max = std::max(acc.max, std::abs(z[c]));
                            acc.sum += r[c] * z[c];
                        }
                        return acc;
                    },
                    [](MaxSum a, const MaxSum& b) {
                        return MaxSum{std::max(a.max, b.max), a.sum + b.sum};
                    });
                if (u.max <= opt_.solver_tolerance) {
                    converged = true;
                    break;
                }
                const double beta = u.sum / rz;
                rz = u.sum;
                parallel_for_blocks(nc, [&](std::size_t b, std::size_t e) {
                    for (std::size_t c = b; c < e; ++c)
                        p[c] = z[c] + beta * p[c];
                });
            }
        }
        diag_.solver_iterations = std::max(diag_.solver_iterations, it);
        diag_.solver_converged = diag_.solver_converged && converged;
    }
    if (!any)
        diag_.theta = 0.5;
}

void SpeciesTransport::check(std::int64_t step) const {
    const std::string sys(name);
    if (!diag_.bad_inlet.empty())
        throw ConfigError("boundary." + diag_.bad_inlet + ".composition", "wrong length",
                          "one mass fraction per species of the run");
    if (!diag_.mass_positive || !std::isfinite(diag_.courant))
        throw PhysicsError(step, sys, "eps_rho",
                           "cell mass eps*rho is not positive and finite in some cell");
    if (diag_.continuity_residual > opt_.continuity_tolerance) {
        std::ostringstream os;
        os << "gas fluxes and cell masses break continuity by " << diag_.continuity_residual
           << " of the cell mass per step (accepted " << opt_.continuity_tolerance
           << "); species transport needs (M_new - M_old) V/dt + sum F = 0";
        throw PhysicsError(step, sys, "mass_flux", os.str());
    }
    if (!diag_.solver_converged)
        throw PhysicsError(step, sys, "y",
                           "diffusion solve did not converge in " +
                               std::to_string(opt_.solver_max_iterations) + " iterations");
}

} // namespace fb::species
