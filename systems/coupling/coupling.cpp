// Particle <-> cell mapping of the coupling family; the method is stated in coupling.hpp.
#include "systems/coupling/coupling.hpp"

#include "engine/errors.hpp"
#include "systems/coupling/cell_rows.hpp"
#include "systems/coupling/drag_avx512.hpp"

#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <string>
#include <utility>

namespace fb::coupling {

std::vector<std::string> mapping_scheme_names() { return {"trilinear", "centroid"}; }

MappingScheme mapping_scheme(const std::string& name) {
    const auto names = mapping_scheme_names();
    if (name == names[0])
        return MappingScheme::trilinear;
    if (name == names[1])
        return MappingScheme::centroid;
    throw ConfigError("coupling.mapping", name, "one of {" + names[0] + ", " + names[1] + "}");
}

namespace {
// The per-axis trilinear weight of a cell for the picks of map_particles_to_cells' gather.
template <int T>
[[gnu::always_inline]] inline double weight(double p) noexcept {
    if constexpr (T == 0)
        return p;
    else if constexpr (T == 1)
        return 1.0 - p;
    else
        return (1.0 - p) + p;
}

// run.template operator()<t0, t1, t2>() for picks in {0, 1, 2}.
template <class Run>
void dispatch_picks(int t0, int t1, int t2, Run&& run) {
    auto in1 = [&]<int A>() {
        auto in2 = [&]<int B>() {
            switch (t2) {
            case 0: run.template operator()<A, B, 0>(); break;
            case 1: run.template operator()<A, B, 1>(); break;
            default: run.template operator()<A, B, 2>(); break;
            }
        };
        switch (t1) {
        case 0: in2.template operator()<0>(); break;
        case 1: in2.template operator()<1>(); break;
        default: in2.template operator()<2>(); break;
        }
    };
    switch (t0) {
    case 0: in1.template operator()<0>(); break;
    case 1: in1.template operator()<1>(); break;
    default: in1.template operator()<2>(); break;
    }
}
} // namespace

bool map_particles_to_cells(const Grid& g, const MappingInput& in, const MappingOutput& out,
                            PorosityLimits& lim) {
    MappingWorkspace ws;
    return map_particles_to_cells(g, in, out, lim, ws);
}

bool map_particles_to_cells(const Grid& g, const MappingInput& in, const MappingOutput& out,
                            PorosityLimits& lim, MappingWorkspace& ws) {
    const std::size_t nc = g.cells();
    const std::array<int, 3> nb{g.n[0] + 1, g.n[1] + 1, g.n[2] + 1}; // bins: base b in [-1, n-1]
    const std::size_t nbins = std::size_t(nb[0]) * nb[1] * nb[2];
    const bool drag = in.coef != nullptr;
    // Stable counting sort of the particles by stencil base.
    ws.bin.resize(in.n);
    ws.order.resize(in.n);
    ws.start.assign(nbins + 1, 0);
    std::uint32_t* __restrict bin = ws.bin.data();
    // Trilinear stencils eight at a time with AVX-512 where the drag loop runs so (the same
    // arithmetic as Stencil::at, drag_avx512.hpp), keeping their weights for the sorted copy
    // below; the rest one at a time (and the baseline loop evaluates the stencil again there).
    const bool vector_bins = in.scheme == MappingScheme::trilinear && simd::drag_kernel() == fb::simd::Kernel::avx512;
    for (auto& v : ws.f)
        v.resize(vector_bins ? in.n : 0);
    double* const wf[3] = {ws.f[0].data(), ws.f[1].data(), ws.f[2].data()};
    parallel_for_blocks(in.n, [&](std::size_t b, std::size_t e) {
        if (vector_bins)
            b = simd::stencil_bins_avx512(g, in.x, bin, wf, b, e);
        for (std::size_t a = b; a < e; ++a) {
            const Stencil s = Stencil::at(g, in.x[0][a], in.x[1][a], in.x[2][a], in.scheme);
            bin[a] = std::uint32_t((s.b[0] + 1) + std::size_t(nb[0]) * ((s.b[1] + 1) + std::size_t(nb[1]) * (s.b[2] + 1)));
            if (vector_bins)
                for (int k = 0; k < 3; ++k)
                    wf[k][a] = s.f[std::size_t(k)];
        }
    });
    // The stable order by bin, in `parts` contiguous pieces of the particles at once: each
    // piece counts its particles per bin; then, bin by bin, each piece's first slot is the bin's
    // start plus the counts of the pieces before it; then each piece places its particles in its
    // slots in order. The stable order is unique, so it is the same for any number of pieces
    // (the serial count and placement this replaced were ~0.24 ms per gas step on the 6 cm B bed,
    // one core working). One piece per thread: each piece's counts are a pass over all bins, so
    // more pieces than threads cost more than they split (6 pieces on 2 threads were slower).
    const std::size_t threads = std::size_t(std::max(1, tbb::this_task_arena::max_concurrency()));
    const std::size_t parts = std::clamp<std::size_t>(in.n / 16384, 1, std::min<std::size_t>(threads, 8));
    ws.count.resize(parts);
    std::array<std::size_t, 8> non_finite{};
    auto piece = [&](std::size_t p) { return std::pair{in.n * p / parts, in.n * (p + 1) / parts}; };
    parallel_for_blocks(parts, [&](std::size_t pb, std::size_t pe) {
        for (std::size_t p = pb; p < pe; ++p) {
            auto& cnt = ws.count[p];
            cnt.assign(nbins, 0);
            const auto [a0, a1] = piece(p);
            std::size_t bad = 0;
            for (std::size_t a = a0; a < a1; ++a) {
                ++cnt[bin[a]];
                bad += !(std::isfinite(in.x[0][a]) && std::isfinite(in.x[1][a]) && std::isfinite(in.x[2][a]));
            }
            non_finite[p] = bad;
        }
    }, 1);
    lim.non_finite = 0;
    for (std::size_t p = 0; p < parts; ++p)
        lim.non_finite += non_finite[p];
    // Bin starts by a two-level prefix sum over fixed ranges of bins (integers: exact in any
    // order), the pieces' counts turned into their first slots in place.
    constexpr std::size_t range = 4096;
    const std::size_t nranges = (nbins + range - 1) / range;
    ws.fill.assign(nranges + 1, 0);
    parallel_for_blocks(nranges, [&](std::size_t rb, std::size_t re) {
        for (std::size_t r = rb; r < re; ++r) {
            std::uint32_t t = 0;
            for (std::size_t q = r * range; q < std::min(nbins, (r + 1) * range); ++q)
                for (std::size_t p = 0; p < parts; ++p)
                    t += ws.count[p][q];
            ws.fill[r + 1] = t;
        }
    }, 1);
    for (std::size_t r = 0; r < nranges; ++r)
        ws.fill[r + 1] += ws.fill[r];
    parallel_for_blocks(nranges, [&](std::size_t rb, std::size_t re) {
        for (std::size_t r = rb; r < re; ++r) {
            std::uint32_t run = ws.fill[r];
            for (std::size_t q = r * range; q < std::min(nbins, (r + 1) * range); ++q) {
                ws.start[q] = run;
                for (std::size_t p = 0; p < parts; ++p) {
                    const std::uint32_t c = ws.count[p][q];
                    ws.count[p][q] = run;
                    run += c;
                }
            }
        }
    }, 1);
    ws.start[nbins] = std::uint32_t(in.n);
    parallel_for_blocks(parts, [&](std::size_t pb, std::size_t pe) {
        for (std::size_t p = pb; p < pe; ++p) {
            std::uint32_t* __restrict slot = ws.count[p].data();
            const auto [a0, a1] = piece(p);
            for (std::size_t a = a0; a < a1; ++a)
                ws.order[slot[bin[a]]++] = std::uint32_t(a);
        }
    }, 1);
    // The particles' weights and data in bin order (contiguous for the gather below).
    const std::size_t ncol = drag ? 8 : 4;
    ws.sorted.resize(ncol * in.n);
    double* __restrict S = ws.sorted.data();
    const std::uint32_t* __restrict order = ws.order.data();
    parallel_for_blocks(in.n, [&](std::size_t b, std::size_t e) {
        for (std::size_t r = b; r < e; ++r) {
            const std::uint32_t a = order[r];
            double* __restrict o = S + ncol * r;
            if (vector_bins) {
                o[0] = wf[0][a];
                o[1] = wf[1][a];
                o[2] = wf[2][a];
            } else {
                const Stencil s = Stencil::at(g, in.x[0][a], in.x[1][a], in.x[2][a], in.scheme);
                o[0] = s.f[0];
                o[1] = s.f[1];
                o[2] = s.f[2];
            }
            const double d = in.d[a];
            o[3] = (std::numbers::pi / 6.0) * d * d * d; // V_a, once per particle
            if (drag) {
                o[4] = in.coef[a];
                o[5] = in.force[0][a];
                o[6] = in.force[1][a];
                o[7] = in.force[2][a];
            }
        }
    });
    const double inv_v = 1.0 / g.volume();
    ws.phi.resize(nc);
    double* __restrict phi = ws.phi.data();
    const std::uint32_t* __restrict start = ws.start.data();
    // Gather: cell (i,j,k) is reached by the bases i-1..i per axis, visited in a fixed order; the
    // per-axis weight is that of Stencil::weight (which of the two clamped stencil cells of the
    // base are this cell is fixed per base, so it is decided once per bin, not per particle).
    const std::size_t rows = std::size_t(g.n[1]) * std::size_t(g.n[2]);
    parallel_for_blocks(rows, [&](std::size_t rb, std::size_t re) {
        for (std::size_t row = rb; row < re; ++row) {
            const int cj = int(row % std::size_t(g.n[1])), ck = int(row / std::size_t(g.n[1]));
            for (int ci0 = 0; ci0 < g.n[0]; ++ci0) {
                const std::array<int, 3> ci{ci0, cj, ck};
                const std::size_t c = g.cell(ci0, cj, ck);
                // The sums as SSE2 pairs (part of the x86-64 baseline): (V_s, K), (F_x, F_y), F_z.
                using Pair = double __attribute__((vector_size(16)));
                Pair acc_vk = {0, 0}, acc_f = {0, 0};
                double fz = 0;
                // The bins of bases (i-1, b1, b2) and (i, b1, b2) are neighbours in bin order, so
                // the corners o and o + 1 (o even) are one contiguous run of particles, visited in
                // the order of the 8-corner loop; a particle's x weight is that of its half.
                // Per axis, the weight of this cell in a stencil of base b is
                //   we = t0 (1 - p) + t1 p,  t0 = [clamp(b) == i],  t1 = [clamp(b + 1) == i],
                // and t0, t1 are never both 0: we is p (t0 = 0), 1 - p (t1 = 0) or, where the
                // stencil is clamped at the domain's edge, (1 - p) + p, the same bits as adding
                // (1 - p) and p to 0 when they apply. Which one is fixed per bin (per half in x),
                // so it is picked once per run, not per particle: Pick 0: p, 1: 1 - p, 2: the sum.
                auto pick_of = [&](int e, int be) {
                    const bool t0 = std::clamp(be, 0, g.n[e] - 1) == ci[e];
                    const bool t1 = std::clamp(be + 1, 0, g.n[e] - 1) == ci[e];
                    return !t0 ? 0 : !t1 ? 1 : 2;
                };
                for (int oyz = 0; oyz < 4; ++oyz) {
                    int bq[3];
                    for (int e = 0; e < 3; ++e)
                        bq[e] = ci[e] - 1 + (e == 0 ? 0 : (oyz >> (e - 1)) & 1);
                    const std::size_t q = (bq[0] + 1) + std::size_t(nb[0]) * ((bq[1] + 1) + std::size_t(nb[1]) * (bq[2] + 1));
                    // No particle in either bin: nothing to add (most cells of the freeboard).
                    if (start[q] == start[q + 2])
                        continue;
                    const int t1 = pick_of(1, bq[1]), t2 = pick_of(2, bq[2]);
                    for (int hx = 0; hx < 2; ++hx) {
                        const std::uint32_t r0 = start[q + std::size_t(hx)], r1 = start[q + std::size_t(hx) + 1];
                        if (r0 == r1)
                            continue;
                        const int t0 = pick_of(0, bq[0] + hx);
                        // The run with its three picks fixed: the compiler sees constants.
                        auto run = [&]<int T0, int T1, int T2>() {
                            for (std::uint32_t r = r0; r < r1; ++r) {
                                const double* __restrict p = S + ncol * r;
                                const double w0 = weight<T0>(p[0]);
                                const double w1 = weight<T1>(p[1]);
                                const double w2 = weight<T2>(p[2]);
                                const double w = (w0 * w1) * w2;
                                const Pair wp = {w, w};
                                if (drag) {
                                    Pair vk, fxy;
                                    std::memcpy(&vk, p + 3, sizeof vk);
                                    std::memcpy(&fxy, p + 5, sizeof fxy);
                                    acc_vk += wp * vk;
                                    acc_f += wp * fxy;
                                    fz += w * p[7];
                                } else {
                                    acc_vk[0] += w * p[3];
                                }
                            }
                        };
                        dispatch_picks(t0, t1, t2, run);
                    }
                }
                phi[c] = acc_vk[0] * inv_v;
                out.coef[c] = acc_vk[1] * inv_v;
                out.force[0][c] = acc_f[0] * inv_v;
                out.force[1][c] = acc_f[1] * inv_v;
                out.force[2][c] = fz * inv_v;
            }
        }
    }, 2);
    if (lim.non_finite > 0) {
        lim.moved = 0;
        lim.sweeps = 0;
        return false;
    }
    // Clamp by conservative redistribution of the excess (Jacobi sweeps, owner computes).
    const double phi_max = 1.0 - lim.eps_min;
    // Cells are relieved down to a little below the limit, so the sweeps end after finitely many
    // steps instead of approaching the limit geometrically.
    const double phi_target = phi_max - 0.02;
    lim.moved = 0;
    lim.sweeps = 0;
    bool ok = true;
    auto over = [&]() {
        for (std::size_t c = 0; c < nc; ++c)
            if (phi[c] > phi_max)
                return true;
        return false;
    };
    if (over()) {
        auto& ex = ws.ex;
        auto& nn = ws.nn;
        auto& next = ws.next;
        ex.assign(nc, 0.0);
        nn.assign(nc, 0.0);
        next.assign(nc, 0.0);
        for (std::size_t c = 0; c < nc; ++c) {
            const std::array<int, 3> ci{int(c % g.n[0]), int((c / g.n[0]) % g.n[1]), int(c / (std::size_t(g.n[0]) * g.n[1]))};
            int cnt = 0;
            for (int e = 0; e < 3; ++e)
                cnt += (ci[e] > 0) + (ci[e] < g.n[e] - 1);
            nn[c] = cnt;
        }
        ok = false;
        while (lim.sweeps < lim.max_sweeps) {
            ++lim.sweeps;
            for (std::size_t c = 0; c < nc; ++c) {
                ex[c] = nn[c] > 0 ? std::max(0.0, phi[c] - phi_target) : 0.0;
                lim.moved += ex[c] * g.volume();
            }
            for (std::size_t c = 0; c < nc; ++c) {
                const std::array<int, 3> ci{int(c % g.n[0]), int((c / g.n[0]) % g.n[1]), int(c / (std::size_t(g.n[0]) * g.n[1]))};
                double v = phi[c] - ex[c];
                for (int e = 0; e < 3; ++e)
                    for (int side = -1; side <= 1; side += 2) {
                        auto q = ci;
                        q[e] += side;
                        if (q[e] < 0 || q[e] >= g.n[e])
                            continue;
                        const std::size_t cq = g.cell(q[0], q[1], q[2]);
                        v += ex[cq] / nn[cq];
                    }
                next[c] = v;
            }
            ws.phi.swap(next);
            phi = ws.phi.data();
            if (!over()) {
                ok = true;
                break;
            }
        }
    }
    for (std::size_t c = 0; c < nc; ++c)
        out.eps[c] = 1.0 - phi[c];
    return ok;
}

void PorosityMap::throw_overpacked(std::int64_t step, const PorosityLimits& lim) {
    if (lim.non_finite > 0)
        throw PhysicsError(step, std::string(name), "position",
                           std::to_string(lim.non_finite) +
                               " particle(s) with a non-finite position reached the porosity mapping");
    throw PhysicsError(step, std::string(name), "eps_g",
                       "solid fraction above 1 - eps_min = " + std::to_string(1 - lim.eps_min) +
                           " remains after " + std::to_string(lim.sweeps) +
                           " redistribution sweeps (particles overlapping or packed too densely)");
}

void GasToCells::gas_to_cells(const Grid& g, const gas::GasBoundary& bc, const double* p,
                              const std::array<const double*, 3>& u, const std::array<double*, 3>& cu,
                              const std::array<double*, 3>& gp) {
    // Row by row (x rows of cells, the rows in parallel): per cell and direction d the faces below
    // and above are f and f + s_d on the face lattice of d, and the neighbour cells c -/+ t_d.
    const int n0 = g.n[0], n1 = g.n[1], n2 = g.n[2];
    // The patch of every boundary face, [2 d + side][a + n_a b] (GasBoundary::find for them all).
    std::array<std::vector<const gas::BoundaryPatch*>, 6> owner;
    for (int side = 0; side < 6; ++side) {
        const int d = side / 2;
        bc.owners(static_cast<gas::BoundaryFace>(side), d == 0 ? n1 : n0, d == 2 ? n1 : n2, owner[std::size_t(side)]);
    }
    const std::size_t rows = std::size_t(n1) * std::size_t(n2);
    const bool vector_rows = simd::drag_kernel() == fb::simd::Kernel::avx512;
    auto outlet = [&](int side, std::size_t t) {
        const auto* patch = owner[std::size_t(side)][t];
        return patch && patch->type == gas::BoundaryType::pressure_outlet;
    };
    parallel_for_blocks(rows, [&](std::size_t rb, std::size_t re) {
        for (std::size_t row = rb; row < re; ++row) {
            const int j = int(row % std::size_t(n1)), k = int(row / std::size_t(n1));
            const std::size_t c0 = g.cell(0, j, k);
            // Lattice index of face (0, j, k) and the stride to the face above, per direction.
            const std::size_t f0[3] = {std::size_t(n0 + 1) * (std::size_t(j) + std::size_t(n1) * std::size_t(k)),
                                       std::size_t(n0) * (std::size_t(j) + std::size_t(n1 + 1) * std::size_t(k)),
                                       c0};
            const std::size_t fs[3] = {1, std::size_t(n0), std::size_t(n0) * std::size_t(n1)};
            const std::size_t cs[3] = {1, std::size_t(n0), std::size_t(n0) * std::size_t(n1)};
            // A row with no pressure outlet on its boundary faces: by pieces (cell_rows.hpp),
            // the row's first and last cells alone (their x neighbours), the rest together.
            bool clean = !outlet(0, std::size_t(j) + std::size_t(n1) * std::size_t(k)) &&
                         !outlet(1, std::size_t(j) + std::size_t(n1) * std::size_t(k));
            for (int i = 0; i < n0 && clean; ++i)
                clean = !(j == 0 && outlet(2, std::size_t(i) + std::size_t(n0) * std::size_t(k))) &&
                        !(j == n1 - 1 && outlet(3, std::size_t(i) + std::size_t(n0) * std::size_t(k))) &&
                        !(k == 0 && outlet(4, std::size_t(i) + std::size_t(n0) * std::size_t(j))) &&
                        !(k == n2 - 1 && outlet(5, std::size_t(i) + std::size_t(n0) * std::size_t(j)));
            if (clean) {
                CellRow r{};
                r.p = p + c0;
                const int at[3] = {0, j, k};
                for (int d = 0; d < 3; ++d) {
                    r.u[d] = u[std::size_t(d)] + f0[d];
                    r.cu[d] = cu[std::size_t(d)] + c0;
                    r.gp[d] = gp[std::size_t(d)] + c0;
                    r.fs[d] = std::ptrdiff_t(fs[d]);
                    r.cs[d] = std::ptrdiff_t(cs[d]);
                    r.lo[d] = d == 0 || at[d] > 0 ? 1.0 : 0.0;
                    r.hi[d] = d == 0 || at[d] < g.n[d] - 1 ? 1.0 : 0.0;
                    r.h[d] = g.h[d];
                }
                auto piece = [&](int i0, int i1) {
                    CellRow q = r;
                    const auto o = std::size_t(i0);
                    q.p += o;
                    for (int d = 0; d < 3; ++d) {
                        q.u[d] += o;
                        q.cu[d] += o;
                        q.gp[d] += o;
                    }
                    if (i0 == 0)
                        q.lo[0] = 0.0;
                    if (i1 == n0)
                        q.hi[0] = 0.0;
                    for (int d = 0; d < 3; ++d)
                        q.count[d] = q.lo[d] + q.hi[d];
                    if (vector_rows)
                        simd::cell_row_avx512(q, std::size_t(i1 - i0));
                    else
                        cell_row(q, std::size_t(i1 - i0));
                };
                if (n0 <= 2) {
                    for (int i = 0; i < n0; ++i)
                        piece(i, i + 1);
                } else {
                    piece(0, 1);
                    piece(1, n0 - 1);
                    piece(n0 - 1, n0);
                }
                continue;
            }
            for (int i = 0; i < n0; ++i) {
                const std::size_t c = c0 + std::size_t(i);
                const int ci[3] = {i, j, k};
                for (int d = 0; d < 3; ++d) {
                    const std::size_t f = f0[d] + std::size_t(i);
                    cu[d][c] = 0.5 * (u[d][f] + u[d][f + fs[d]]);
                    double sum = 0;
                    int cnt = 0;
                    for (int side = 0; side < 2; ++side) {
                        const int q = ci[d] + (side ? 1 : -1);
                        if (q >= 0 && q < g.n[d]) {
                            const double dp = p[side ? c + cs[d] : c - cs[d]] - p[c];
                            sum += (side ? dp : -dp) / g.h[d];
                            ++cnt;
                            continue;
                        }
                        const int a0 = d == 0 ? j : i, b0 = d == 2 ? j : k;
                        const auto* patch = owner[std::size_t(2 * d + side)][std::size_t(a0) + std::size_t(d == 0 ? n1 : n0) * std::size_t(b0)];
                        if (patch && patch->type == gas::BoundaryType::pressure_outlet) {
                            const double dp = patch->pressure - p[c];
                            sum += (side ? dp : -dp) / (0.5 * g.h[d]);
                            ++cnt;
                        }
                    }
                    gp[d][c] = cnt ? sum / cnt : 0.0;
                }
            }
        }
    }, 8);
}

} // namespace fb::coupling
