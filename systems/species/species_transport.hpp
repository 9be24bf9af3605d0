#pragma once
// SpeciesTransport: convection and diffusion of the transported mass fractions y_s (s = 1..N-1)
// through the gas fluxes of the continuity equation (SPEC.md §2, "species"):
//
//   d(eps rho y)/dt + div(eps rho y u) = div(eps rho D grad y)
//
// discretised on the gas grid with exactly the gas step's cell masses and face fluxes
// (components/gas_fields.hpp):
//   (M_new y_new - M_old y_old) V / dt + sum_f F_f y_f = sum_f K_f (y_nb - y_P),
//   M = eps rho [kg/m^3], F = (eps rho)_f u A [kg/s] (+ along +axis), K_f = (eps rho D)_f A / h.
//
// Convection: flux-limited upwind (van Leer 1974 limiter, psi(r) = (r + |r|) / (1 + |r|)),
// y_f = y_C + psi(r)/2 (y_D - y_C), r = (y_C - y_U)/(y_D - y_C), C the upwind cell, D the downwind,
// U the upwind of C along the same axis; psi = 0 where U would lie outside the box. One limiter per
// face, the smallest over all species including the closing one, so the face values of all N
// species sum to 1 and every species' face value is in its own TVD region. Time: SSP-RK2 (Heun,
// Shu & Osher 1988) in conservative mass-weighted form,
//   M_new y1 = M_old y^n - (dt/V) sum F y_f(y^n),
//   M_new y^{n+1} = M_old y^n - (dt/V) sum F [y_f(y^n) + y_f(y1)] / 2.
// With continuity (M_new - M_old) V/dt + sum F = 0 each forward-Euler stage writes y_new as
// y_P + sum_k c_k (y_k - y_P), c_k >= 0 over face neighbours (the van Leer psi <= 2 and psi/r <= 2
// make the inflow coefficients |F|(1 - psi/2) and outflow ones F psi/(2r) non-negative), and
// sum_k c_k <= 1 iff
//   (outflow mass per step) sum_{F out} F dt  <=  (1/2) (cell mass) M V        (Courant <= 1/2)
// with M the smaller of M_old, M_new. Then no new extrema appear and 0 <= y <= 1. When a gas step
// exceeds this the species step sub-cycles: n = ceil(C / 0.5) sub-steps with M interpolated
// linearly between M_old and M_new (each sub-step is continuity-consistent with the same F).
// A uniform composition gives y_f = y exactly, so it stays uniform to round-off.
//
// Diffusion: theta-scheme after the convection (Lie splitting), solved by Jacobi-preconditioned CG
// (face coefficients K_f built once per gas step and diffusivity, deterministic reductions; each
// iteration is two fused passes plus the direction update, x0 = y*). theta = 1/2 (Crank-Nicolson, second order) where it
// keeps the maximum principle, i.e. where (1 - theta) dt sum_f K_f / (M V) <= 1 in every cell;
// otherwise theta = 1 - 1/lambda_max, up to backward Euler (unconditionally bounded), so a larger D
// never cuts the time step. (eps rho)_f is the mean of the two cells' M_new. D_s is species s's
// diffusivity in the carrier (Fick with the carrier; exact for a binary mixture).
//
// Boundaries (components/gas_boundary.hpp): a velocity-inlet face with inflow carries the patch's
// composition at the start of the step (schedule at ctx.time); every other boundary face carries
// the cell's own y (zero gradient; outlet backflow takes the cell composition). No diffusive flux
// crosses the boundary (Danckwerts inlet: the injected tracer is exactly F y_in dt, where the gas
// step gives an inlet face the inlet gas's density, F = p M_in / (R T) U A). The boundary
// fluxes of every step go into the TracerBudget, so initial + injected = inside + out.
//
// Subnormal fractions: not flushed, by measurement (issue #5). Ahead of a plume the implicit
// diffusion leaves a shell of cells a few cells thick whose y has decayed to subnormal values
// (< 2.2e-308), which x86 arithmetic handles slowly. Measured on the Geldart-B grid (30 000
// cells, 1 thread, the bench_species flow with its 4 x 5 CO2 nozzle, 300 gas steps): 900 cells
// (3 %) are subnormal on average, 1 140 at most, and the step costs 7.19 / 7.06 ms with them
// against 7.39 / 7.18 ms with flush-to-zero and denormals-are-zero set (two repetitions): no
// measurable difference. Only a field that is subnormal almost everywhere costs more (+33 %,
// 5.05 -> 6.72 ms per step), which a run does not produce. Flushing would also have to be done
// in a mass-conserving way (the flushed mass moved to the carrier) to keep the tracer budget
// exact, so it is not worth its complexity.
#include "components/gas_boundary.hpp"
#include "components/gas_fields.hpp"
#include "components/grid.hpp"
#include "components/species_fields.hpp"
#include "engine/access.hpp"
#include "engine/errors.hpp"
#include "engine/step_context.hpp"
#include "systems/species/species_fractions.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace fb::species {

struct TransportOptions {
    double solver_tolerance = 1e-13;     // max |residual / diagonal| of the diffusion solve [-]
    int solver_max_iterations = 1000;
    double continuity_tolerance = 1e-9;  // max |continuity residual| dt / (M_new V) accepted [-]
    bool diffusion = true;
};

// What the last step did (for health checks, logs and tests).
struct TransportDiagnostics {
    double courant = 0;              // max over cells of outflow mass per step / cell mass
    int substeps = 1;
    double continuity_residual = 0;  // max |(M_new - M_old) V/dt + sum F| dt / (M_new V)
    double theta = 0.5;              // smallest theta used by the diffusion solves
    int solver_iterations = 0;       // largest over species
    bool solver_converged = true;
    bool mass_positive = true;
    std::string bad_inlet;           // an inlet patch whose composition has the wrong length
};

// Raw view of the fields one step needs (filled by SpeciesTransport::run).
struct TransportFields {
    const Grid* grid = nullptr;
    const gas::GasBoundary* boundary = nullptr;
    const SpeciesSet* set = nullptr;
    const double* m_old = nullptr;
    const double* m_new = nullptr;
    std::array<const double*, 3> flux{};
    std::array<double*, max_transported> y{};
    int transported = 0;
};

class SpeciesTransport {
public:
    static constexpr std::string_view name = "species_transport";
    using reads = Reads<Grid, gas::GasBoundary, SpeciesSet, gas::CellMassOld, gas::CellMass,
                        gas::MassFluxX, gas::MassFluxY, gas::MassFluxZ>;
    using writes = Writes<TracerBudget, MassFraction<1>, MassFraction<2>, MassFraction<3>,
                          MassFraction<4>, MassFraction<5>, MassFraction<6>, MassFraction<7>>;

    explicit SpeciesTransport(TransportOptions opt = {}) : opt_(opt) {}

    template <class V>
    void run(const StepContext& ctx, V& v) {
        TransportFields f;
        f.grid = &v.template get<Grid>();
        f.boundary = &v.template get<gas::GasBoundary>();
        f.set = &v.template get<SpeciesSet>();
        f.m_old = v.template get<gas::CellMassOld>().comp(0);
        f.m_new = v.template get<gas::CellMass>().comp(0);
        f.flux = {v.template get<gas::MassFluxX>().comp(0), v.template get<gas::MassFluxY>().comp(0),
                  v.template get<gas::MassFluxZ>().comp(0)};
        f.transported = f.set->transported();
        f.y = fraction_pointers<double>(v, f.transported);
        advance(f, v.template get<TracerBudget>(), ctx.time, ctx.dt);
        check(ctx.step);
    }

    // One gas step of length dt starting at `time` (the kernel; never throws).
    void advance(const TransportFields& f, TracerBudget& budget, double time, double dt);

    [[nodiscard]] const TransportDiagnostics& diagnostics() const noexcept { return diag_; }

    [[nodiscard]] const TransportOptions& options() const noexcept { return opt_; }

private:
    // Health check after the kernel: PhysicsError naming the step and the field.
    void check(std::int64_t step) const;

    void convect(const TransportFields& f, TracerBudget& budget, double dt, int k, int n);
    void diffuse(const TransportFields& f, double dt);

    TransportOptions opt_;
    TransportDiagnostics diag_;
    // Scratch, reused between steps (not state: rebuilt from the fields every step).
    std::array<std::vector<double>, 3> face_flux_;      // species-major, per axis [kg/s]
    std::vector<double> y1_;                            // stage-1 fractions, species-major
    std::array<std::vector<double>, 2> m_sub_;          // cell masses at sub-step ends [kg/m^3]
    std::array<std::vector<const double*>, 6> inlet_;   // inlet composition per boundary face
    std::array<std::vector<const gas::BoundaryPatch*>, 6> owner_; // owning patch per boundary face
    std::vector<double> r_, z_, p_, q_, diag_m_;        // CG vectors
    std::array<std::vector<double>, 3> k_face_;         // diffusion K_f per face [kg/s]
    std::vector<double> sk_, mvdt_;                     // sum_f K_f and M V / dt per cell [kg/s]
    std::vector<double> zeros_;                         // one x row of zero coefficients
};

} // namespace fb::species
