#pragma once
// Gas-particle coupling (SPEC.md §2): porosity mapping, interpolation of gas quantities to the
// particles, drag and pressure-gradient forces, and the drag reaction mapped back to the cells.
//
// Weights: trilinear ("cloud in cell") on the cell centres. Particle a at x has, per axis,
//   s = (x - lo)/h - 1/2,  b = floor(s),  f = s - b,  weight 1 - f to cell b and f to cell b + 1,
// and w_{a,c} is the product over the three axes. A cell index outside the grid is clamped onto the
// boundary cell (the weight folds back), so sum_c w_{a,c} = 1 exactly for every particle: solid
// volume is conserved, and the weights are continuous in x, so eps does not jump when a particle
// crosses a face. The kernel's support is two cells per axis, fine for cells of 2-4 d_p and for a
// depth of only 2-5 cells.
//
//   eps_c = 1 - (1/V) sum_a w_{a,c} V_a
//   u(x_a) = sum_c w_{a,c} u_c,   grad P(x_a) = sum_c w_{a,c} grad P_c,   eps(x_a) likewise
//   F_a = K_a (u(x_a) - v_a),  K_a = V_a beta/(1-eps)(x_a)   -> particle::DragForce
//   F_p,a = -V_a grad P(x_a)                                  -> particle::PressureForce
//   reaction: SolidDragForce_c = (1/V) sum_a w_{a,c} <F_a>, SolidDragCoef_c = (1/V) sum_a w_{a,c} <K_a>
// with < > the mean over the particle sub-steps of the gas step. Since the weights of each
// particle sum to one, sum_c V SolidDragForce_c = sum_a <F_a> to round-off (exact balance).
//
// Centroid scheme (coupling.mapping = centroid, the particle centroid method of Hoomans et al.
// 1996 and of CFDEM's "centre" void fraction model): the whole particle goes to the cell that holds
// its centre, w_{a,c} = 1 for that cell and 0 elsewhere, and the particle sees that cell's gas. It
// is the trilinear stencil with b = floor((x - lo)/h) (clamped into the grid) and f = 0, so the
// same code maps, interpolates and conserves; what it gives up is continuity: eps_c jumps by
// V_a/V when a particle crosses a face, which is why trilinear is the default. A fidelity knob,
// not a speed one: the cost is the same here (bench/README.md, speed against error).
//
// Clamp: if a cell's solid fraction exceeds 1 - eps_min (PorosityLimits, default eps_min = 0.25;
// random close packing is 0.36, so this only triggers for overlapping or squeezed particles), the
// excess over 1 - eps_min - 0.02 is handed in equal parts to the cell's face neighbours, repeated
// (Jacobi sweeps) until no cell is above 1 - eps_min, at most max_sweeps; this conserves solid volume exactly and keeps 0 < eps <= 1. If sweeps run out,
// the mapping throws PhysicsError.
//
// Determinism: particles are binned by their stencil base cell with a stable counting sort (in
// particle order), and each cell gathers from the 8 bins that can reach it in a fixed order, so the
// sums are bit-identical for any thread count.
//
// Where the time goes (Geldart-B packed bed, 72 000 particles, bench/README.md "Gas and
// coupling"): the scalar drag loop is ~38 ns per particle and sub-step on one core, arithmetic
// bound (Stencil::at's three divisions and floors, the law's divisions and square root, the
// interpolation on SSE2 pairs). Where the CPU has AVX-512 the default setting (trilinear,
// interval 1) runs drag_avx512.hpp's loop instead, eight particles at a time and bit-identical:
// ~18 ns (0.49 of the scalar loop; 0.82 of that since its sums are transposed in registers and
// its corners run outside its particles, bench/README.md session 20). The porosity map keeps its scratch between calls
// (MappingWorkspace) and gathers from particle data copied into bin order. Not done: the drag
// could hold the stencil of each particle for the sub-cycle only if particles moved less than
// the interpolation error allows, which is a fidelity option to measure, not a default.
#include "components/coupling_fields.hpp"
#include "components/gas_boundary.hpp"
#include "components/gas_fields.hpp"
#include "components/grid.hpp"
#include "components/particle_fields.hpp"
#include "engine/access.hpp"
#include "engine/errors.hpp"
#include "engine/parallel.hpp"
#include "engine/step_context.hpp"
#include "engine/view.hpp"
#include "engine/world.hpp"
#include "systems/coupling/drag_avx512.hpp"
#include "systems/coupling/drag_laws.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace fb::coupling {

enum class MappingScheme { trilinear, centroid };

// coupling.mapping names: "trilinear" (default) and "centroid"; throws ConfigError otherwise.
[[nodiscard]] std::vector<std::string> mapping_scheme_names();
[[nodiscard]] MappingScheme mapping_scheme(const std::string& name);

struct Stencil {
    std::array<int, 3> b{};     // base cell per axis, in [-1, n-1]
    std::array<double, 3> f{};  // weight of b+1 per axis

    [[nodiscard]] static Stencil at(const Grid& g, double x, double y, double z,
                                    MappingScheme scheme = MappingScheme::trilinear) noexcept {
        Stencil s;
        const double p[3] = {x, y, z};
        if (scheme == MappingScheme::centroid) {
            for (int e = 0; e < 3; ++e) {
                // The cell holding the centre, clamped into the grid (NaN -> 0, as below); a
                // centre exactly on a face belongs to the cell above it.
                const double q = std::max(0.0, std::min((p[e] - g.lo[e]) / g.h[e], g.n[e] - 0.5));
                s.b[e] = static_cast<int>(q); // q >= 0: truncation is floor
                s.f[e] = 0.0;
            }
            return s;
        }
        for (int e = 0; e < 3; ++e) {
            // Positions are clamped to the grid so a particle outside still maps into it.
            // Written as max(lo, min(q, hi)) so that a NaN position becomes lo (std::clamp
            // passes NaN through, and int(NaN) would index far outside the grid).
            const double q = std::max(-0.5, std::min((p[e] - g.lo[e]) / g.h[e] - 0.5, g.n[e] - 0.5));
            // floor(q) by truncation (q >= -0.5): exact, and no libm call on a baseline x86-64 build.
            const int t = static_cast<int>(q);
            const int fl = t - (q < double(t) ? 1 : 0);
            s.b[e] = fl;
            s.f[e] = q - double(fl);
        }
        return s;
    }

    // Visits the 8 (cell, weight) pairs; a clamped index may repeat (its weights add).
    template <class Fn>
    void for_each(const Grid& g, Fn&& fn) const {
        for (int c = 0; c < 8; ++c) {
            std::array<int, 3> ix;
            double w = 1.0;
            for (int e = 0; e < 3; ++e) {
                const int o = (c >> e) & 1;
                ix[e] = std::clamp(b[e] + o, 0, g.n[e] - 1);
                w *= o ? f[e] : 1.0 - f[e];
            }
            fn(g.cell(ix[0], ix[1], ix[2]), w);
        }
    }

    // Weight of cell (i, j, k) in this stencil (0 when it is not reached).
    [[nodiscard]] double weight(const Grid& g, const std::array<int, 3>& c) const noexcept {
        double w = 1.0;
        for (int e = 0; e < 3; ++e) {
            double we = 0.0;
            if (std::clamp(b[e], 0, g.n[e] - 1) == c[e])
                we += 1.0 - f[e];
            if (std::clamp(b[e] + 1, 0, g.n[e] - 1) == c[e])
                we += f[e];
            w *= we;
        }
        return w;
    }
};

struct MappingInput {
    const double* x[3];
    const double* d;
    const double* force[3];  // sub-step mean drag force per particle, may be null
    const double* coef;      // may be null
    std::size_t n;
    MappingScheme scheme = MappingScheme::trilinear;
};

struct MappingOutput {
    double* eps;
    double* force[3];
    double* coef;
};

// Scratch of the mapping, kept between calls so that a gas step allocates nothing.
struct MappingWorkspace {
    // bin per particle; start per bin; fill: the sort's prefix sums per range of bins; order:
    // the particles in bin order.
    std::vector<std::uint32_t> bin, start, fill, order;
    std::vector<std::vector<std::uint32_t>> count; // per piece of the particles, per bin
    std::vector<double> sorted; // per particle in bin order: f[3], d (and K, F[3] with drag)
    std::array<std::vector<double>, 3> f; // the stencil weights per particle (vector loop only)
    std::vector<double> phi, ex, nn, next;
};

// Particle -> cell mapping (porosity and drag reaction); returns false if the clamp could not
// remove all excess solid within max_sweeps, or if a particle position is not finite
// (lim.non_finite > 0; such a particle is mapped onto the low corner cell, never outside).
bool map_particles_to_cells(const Grid& g, const MappingInput& in, const MappingOutput& out,
                            PorosityLimits& lim, MappingWorkspace& ws);
bool map_particles_to_cells(const Grid& g, const MappingInput& in, const MappingOutput& out,
                            PorosityLimits& lim);

// Porosity and drag reaction, once per gas step before the gas solve.
class PorosityMap {
public:
    static constexpr std::string_view name = "porosity_map";
    using reads = Reads<Grid, particle::Position, particle::Diameter, DragForceMean, DragCoefMean>;
    using writes = Writes<PorosityLimits>;
    using overwrites = Overwrites<gas::VolumeFraction, SolidDragForce, SolidDragCoef>;

    explicit PorosityMap(MappingScheme scheme = MappingScheme::trilinear) : scheme_(scheme) {}

    template <class V>
    void run(const StepContext& ctx, V& v) {
        auto x = v.template get<particle::Position>();
        auto fm = v.template get<DragForceMean>();
        MappingInput in{{x.comp(0), x.comp(1), x.comp(2)},
                        v.template get<particle::Diameter>().comp(0),
                        {fm.comp(0), fm.comp(1), fm.comp(2)},
                        v.template get<DragCoefMean>().comp(0),
                        x.size(),
                        scheme_};
        auto sf = v.template get<SolidDragForce>();
        MappingOutput out{v.template get<gas::VolumeFraction>().comp(0),
                          {sf.comp(0), sf.comp(1), sf.comp(2)},
                          v.template get<SolidDragCoef>().comp(0)};
        auto& lim = v.template get<PorosityLimits>();
        if (!map_particles_to_cells(v.template get<Grid>(), in, out, lim, ws_))
            throw_overpacked(ctx.step, lim);
    }

private:
    [[noreturn]] static void throw_overpacked(std::int64_t step, const PorosityLimits& lim);
    MappingScheme scheme_;
    MappingWorkspace ws_;
};

// Cell-centred gas velocity and pressure gradient, once per gas step after the gas solve.
// Velocity: mean of the two face values. Gradient: mean of the two face gradients, where a
// pressure outlet face uses its Dirichlet value half a cell away and a wall or inlet face is left
// out (one-sided); a direction with one cell between walls has zero gradient.
class GasToCells {
public:
    static constexpr std::string_view name = "gas_to_cells";
    using reads = Reads<Grid, gas::GasBoundary, gas::Pressure, gas::VelocityX, gas::VelocityY,
                        gas::VelocityZ>;
    using writes = Writes<>;
    using overwrites = Overwrites<CellVelocity, PressureGradient>;

    template <class V>
    void run(const StepContext&, V& v) {
        const std::array<const double*, 3> u{v.template get<gas::VelocityX>().comp(0),
                                             v.template get<gas::VelocityY>().comp(0),
                                             v.template get<gas::VelocityZ>().comp(0)};
        auto cu = v.template get<CellVelocity>();
        auto gp = v.template get<PressureGradient>();
        gas_to_cells(v.template get<Grid>(), v.template get<gas::GasBoundary>(),
                     v.template get<gas::Pressure>().comp(0), u, {cu.comp(0), cu.comp(1), cu.comp(2)},
                     {gp.comp(0), gp.comp(1), gp.comp(2)});
    }

    static void gas_to_cells(const Grid& g, const gas::GasBoundary& bc, const double* p,
                             const std::array<const double*, 3>& u, const std::array<double*, 3>& cu,
                             const std::array<double*, 3>& gp);
};

// Drag and pressure-gradient force on every particle against the frozen gas field, on every
// particle sub-step; accumulates the sub-step means for the reaction. The law is chosen once (by
// name, at setup); std::visit happens once per run, outside the particle loop.
//
// Update interval (coupling.drag_interval, a fidelity knob; 1 = every sub-step, the default):
// with interval N the interpolation and the law run on sub-steps 0, N, 2N, ... of each gas step.
// On the sub-steps between, each particle keeps its coefficient K_a, its interpolated gas velocity
// u(x_a) and its pressure force from the last evaluation, and only the slip is renewed:
//   F_a = K_a (u(x_a) - v_a)   with the current particle velocity v_a,
// so the drag still damps the particle's velocity on every sub-step (a held force would not).
// What is dropped: the change of u(x_a), eps(x_a) and grad P(x_a) as the particle moves within
// N sub-steps (|v| dt_p N, ~1e-5 m against 1e-3 m cells), and the dependence of K on |slip|
// through Re. The reaction means <F_a>, <K_a> still sum every sub-step, so the exchange with the
// gas balances exactly as before. The held state never outlives a gas step (sub-step 0 always
// evaluates), so checkpoints and reorders, which fall between gas steps, do not see it.
class DragForces {
public:
    static constexpr std::string_view name = "drag_forces";
    using reads = Reads<Grid, particle::Position, particle::Velocity, particle::Diameter,
                        gas::VolumeFraction, gas::Density, gas::Viscosity, CellVelocity,
                        PressureGradient>;
    // DragForce and PressureForce are written in full on every call; with an interval above 1 a
    // held sub-step keeps PressureForce, so both are declared read-write.
    using writes = Writes<DragForceMean, DragCoefMean, particle::DragForce, particle::PressureForce>;

    explicit DragForces(drag::DragModel law = drag::GidaspowCombined{}, int interval = 1,
                        MappingScheme scheme = MappingScheme::trilinear)
        : law_(law), interval_(interval), scheme_(scheme) {
        if (interval_ < 1)
            throw ConfigError("coupling.drag_interval", std::to_string(interval_),
                              "an integer >= 1 (particle sub-steps between drag evaluations)");
        // The vector loop (drag_avx512.hpp) covers the default setting; it gives the scalar
        // loop's bits, so the choice only changes the speed.
        avx512_ = interval_ == 1 && scheme_ == MappingScheme::trilinear &&
                  simd::drag_kernel() == fb::simd::Kernel::avx512;
    }

    template <class V>
    void run(const StepContext& ctx, V& v) {
        if (interval_ > 1 && ctx.substep % interval_ != 0) {
            held(ctx, v);
            return;
        }
        std::visit([&](const auto& law) { kernel(law, ctx, v); }, law_);
    }

private:
    // The gas side is frozen during the particle sub-cycle, so on its first sub-step the nine cell
    // quantities the kernel interpolates are packed per cell into one 80-byte record of five
    // pairs (eps, rho), (mu, u_x), (u_y, u_z), (gp_x, gp_y), (gp_z, 0): the 8 cells of a stencil
    // then touch ~16 cache lines instead of ~50, and the interpolation runs on pairs (SSE2, part
    // of the x86-64 baseline: 80 instead of 144 arithmetic instructions per particle). Each lane
    // does the multiplications and additions of Stencil::for_each in its order, so the result is
    // unchanged bit for bit.
    using Pair = double __attribute__((vector_size(16)));
    struct alignas(16) CellRecord {
        Pair q[5];
    };

    template <drag::DragLaw Law, class V>
    void kernel(const Law& law, const StepContext& ctx, V& v) {
        const Grid& g = v.template get<Grid>();
        auto x = v.template get<particle::Position>();
        auto up = v.template get<particle::Velocity>();
        auto dp = v.template get<particle::Diameter>();
        auto fd = v.template get<particle::DragForce>();
        auto fp = v.template get<particle::PressureForce>();
        auto fm = v.template get<DragForceMean>();
        auto km = v.template get<DragCoefMean>();
        const bool first = ctx.substep == 0;
        const double inv_n = 1.0 / ctx.substeps;
        const std::size_t nc = g.cells();
        if (first || (avx512_ ? lines_.size() : cells_.size()) != nc) {
            auto eps = v.template get<gas::VolumeFraction>();
            auto rho = v.template get<gas::Density>();
            auto mu = v.template get<gas::Viscosity>();
            auto cu = v.template get<CellVelocity>();
            auto gp = v.template get<PressureGradient>();
            // One layout per process: the vector loop's lines (its scalar tail reads them as
            // records), else the records.
            if (avx512_) {
                lines_.resize(nc);
                gp_z_.resize(nc);
                parallel_for_blocks(nc, [&](std::size_t b, std::size_t e) {
                    for (std::size_t c = b; c < e; ++c) {
                        lines_[c] = {{eps[c], rho[c], mu[c], cu(c, 0), cu(c, 1), cu(c, 2),
                                      gp(c, 0), gp(c, 1)}};
                        gp_z_[c] = gp(c, 2);
                    }
                });
            } else {
                cells_.resize(nc);
                parallel_for_blocks(nc, [&](std::size_t b, std::size_t e) {
                    for (std::size_t c = b; c < e; ++c)
                        cells_[c] = {{Pair{eps[c], rho[c]}, Pair{mu[c], cu(c, 0)},
                                      Pair{cu(c, 1), cu(c, 2)}, Pair{gp(c, 0), gp(c, 1)},
                                      Pair{gp(c, 2), 0.0}}};
                });
            }
        }
        const CellRecord* __restrict cell = cells_.data();
        const CellLine* __restrict line = lines_.data();
        const double* __restrict gp_z = gp_z_.data();
        // Cell q's record from whichever layout this process keeps (the same values).
        auto record = [&](std::size_t q) -> CellRecord {
            if (!avx512_)
                return cell[q];
            const double* l = line[q].v;
            return {{Pair{l[0], l[1]}, Pair{l[2], l[3]}, Pair{l[4], l[5]}, Pair{l[6], l[7]},
                     Pair{gp_z[q], 0.0}}};
        };
        const std::size_t sy = std::size_t(g.n[0]), sz = sy * std::size_t(g.n[1]);
        // Raw column pointers, so that the stores below do not force reloads of the spans.
        const double* __restrict X[3] = {x.comp(0), x.comp(1), x.comp(2)};
        const double* __restrict Vp[3] = {up.comp(0), up.comp(1), up.comp(2)};
        const double* __restrict D = dp.comp(0);
        double* __restrict FD[3] = {fd.comp(0), fd.comp(1), fd.comp(2)};
        double* __restrict FP[3] = {fp.comp(0), fp.comp(1), fp.comp(2)};
        double* __restrict FM[3] = {fm.comp(0), fm.comp(1), fm.comp(2)};
        double* __restrict KM = km.comp(0);
        const bool hold = interval_ > 1;
        if (hold) {
            held_k_.resize(x.size());
            held_u_.resize(3 * x.size());
        }
        double* __restrict HK = held_k_.data();
        double* __restrict HU = held_u_.data();
        simd::LawLanes lanes;
        simd::DragArrays arrays{};
        if (avx512_) {
            if constexpr (std::is_same_v<Law, drag::Ergun1952>)
                lanes.kind = simd::LawLanes::Kind::ergun;
            if constexpr (std::is_same_v<Law, drag::GidaspowCombined>) {
                lanes.kind = simd::LawLanes::Kind::gidaspow;
                lanes.eps_switch = law.eps_switch;
            }
            lanes.law = &law;
            lanes.coefficient = [](const void* l, double e, double r, double m, double d,
                                   double sl) { return static_cast<const Law*>(l)->coefficient(e, r, m, d, sl); };
            arrays = {X[0], X[1], X[2], Vp[0], Vp[1], Vp[2], D,
                      reinterpret_cast<const double*>(line), gp_z, FD[0], FD[1], FD[2], FP[0], FP[1], FP[2],
                      FM[0], FM[1], FM[2], KM};
        }
        parallel_for_blocks(x.size(), [&](std::size_t b, std::size_t e) {
            if (avx512_)
                b = simd::drag_rows_avx512(arrays, g, lanes, first, inv_n, b, e);
            for (std::size_t a = b; a < e; ++a) {
                const Stencil s = Stencil::at(g, X[0][a], X[1][a], X[2][a], scheme_);
                // Per axis: the two (clamped) cell indices and their weights, as in for_each.
                std::size_t ix[2], iy[2], iz[2];
                double wx[2], wy[2], wz[2];
                for (int o = 0; o < 2; ++o) {
                    ix[o] = std::size_t(std::clamp(s.b[0] + o, 0, g.n[0] - 1));
                    iy[o] = sy * std::size_t(std::clamp(s.b[1] + o, 0, g.n[1] - 1));
                    iz[o] = sz * std::size_t(std::clamp(s.b[2] + o, 0, g.n[2] - 1));
                    wx[o] = o ? s.f[0] : 1.0 - s.f[0];
                    wy[o] = o ? s.f[1] : 1.0 - s.f[1];
                    wz[o] = o ? s.f[2] : 1.0 - s.f[2];
                }
                Pair acc[5] = {};
#pragma GCC unroll 8
                for (int c = 0; c < 8; ++c) {
                    const int o0 = c & 1, o1 = (c >> 1) & 1, o2 = (c >> 2) & 1;
                    const double w = wx[o0] * wy[o1] * wz[o2];
                    const Pair wp = {w, w};
                    const CellRecord r = record(ix[o0] + iy[o1] + iz[o2]);
                    for (int k = 0; k < 5; ++k)
                        acc[k] += wp * r.q[k];
                }
                const double ea = acc[0][0], ra = acc[0][1], ma = acc[1][0];
                const double ua[3] = {acc[1][1], acc[2][0], acc[2][1]};
                const double ga[3] = {acc[3][0], acc[3][1], acc[4][0]};
                const double d = D[a];
                const double Va = std::numbers::pi / 6.0 * d * d * d;
                double slip[3], slip2 = 0;
                for (int k = 0; k < 3; ++k) {
                    slip[k] = ua[k] - Vp[k][a];
                    slip2 += slip[k] * slip[k];
                }
                const double Ka = Va * law.coefficient(ea, ra, ma, d, std::sqrt(slip2));
                if (hold) {
                    HK[a] = Ka;
                    for (int k = 0; k < 3; ++k)
                        HU[3 * a + std::size_t(k)] = ua[k];
                }
                KM[a] = first ? inv_n * Ka : KM[a] + inv_n * Ka;
                for (int k = 0; k < 3; ++k) {
                    const double F = Ka * slip[k];
                    FD[k][a] = F;
                    FM[k][a] = first ? inv_n * F : FM[k][a] + inv_n * F;
                    FP[k][a] = -Va * ga[k];
                }
            }
        });
    }

    // A sub-step between evaluations: the slip against the held u(x_a), times the held K_a.
    template <class V>
    void held(const StepContext& ctx, V& v) {
        auto up = v.template get<particle::Velocity>();
        auto fd = v.template get<particle::DragForce>();
        auto fm = v.template get<DragForceMean>();
        auto km = v.template get<DragCoefMean>();
        const std::size_t n = up.size();
        if (held_k_.size() != n) // cannot happen: sub-step 0 evaluates and sizes them
            throw std::logic_error("drag_forces: held state of another particle count");
        const double inv_n = 1.0 / ctx.substeps;
        const double* __restrict Vp[3] = {up.comp(0), up.comp(1), up.comp(2)};
        double* __restrict FD[3] = {fd.comp(0), fd.comp(1), fd.comp(2)};
        double* __restrict FM[3] = {fm.comp(0), fm.comp(1), fm.comp(2)};
        double* __restrict KM = km.comp(0);
        const double* __restrict HK = held_k_.data();
        const double* __restrict HU = held_u_.data();
        parallel_for_blocks(n, [&](std::size_t b, std::size_t e) {
            for (std::size_t a = b; a < e; ++a) {
                const double Ka = HK[a];
                KM[a] += inv_n * Ka;
                for (int k = 0; k < 3; ++k) {
                    const double F = Ka * (HU[3 * a + std::size_t(k)] - Vp[k][a]);
                    FD[k][a] = F;
                    FM[k][a] += inv_n * F;
                }
            }
        });
    }

    std::vector<CellRecord> cells_; // per gas step, rebuilt on sub-step 0 (the scalar loop's)
    // The vector loop's layout of the same values (drag_avx512.hpp), instead of cells_: the
    // first eight per cell as one 64-byte line, gp_z apart (the record's 64-byte load split a
    // cache line for three cells in four; drag 0.95, bench/README.md session 22).
    struct alignas(64) CellLine {
        double v[8];
    };
    std::vector<CellLine> lines_;
    std::vector<double> gp_z_;
    drag::DragModel law_;
    int interval_ = 1;
    MappingScheme scheme_ = MappingScheme::trilinear;
    bool avx512_ = false;
    std::vector<double> held_k_, held_u_; // per particle: K_a and u(x_a) of the last evaluation
};

// Adds the coupling fields (particle accumulators, PorosityLimits) to a world with gas.
inline void setup_coupling(World& w) {
    w.add_fields<particle::DragForce, particle::PressureForce, DragForceMean, DragCoefMean>();
    if (!w.has<PorosityLimits>())
        w.emplace<PorosityLimits>();
}

} // namespace fb::coupling
