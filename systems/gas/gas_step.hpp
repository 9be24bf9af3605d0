#pragma once
// One gas time step: compressible, isothermal, volume-averaged Navier-Stokes on the staggered
// (MAC) grid, by a pressure-correction scheme implicit in pressure and in the drag coupling.
//
//   continuity:  d(eps rho)/dt + div(eps rho u) = 0
//   momentum:    d(eps rho u)/dt + div(eps rho u u) = -eps grad P - S_p + div(eps mu (grad u +
//                grad u^T - (2/3) div u I)) + eps rho g
//   state:       rho = P M / (R T)                                          (SPEC.md §2)
//
// Discretisation (finite volumes, uniform Cartesian cells; u_d on the faces normal to d, scalars at
// cell centres):
//  - convection in advective-conservative form, (1/V) sum_s m_s (u_s - u_f) over the momentum
//    control volume's faces s, with the mass fluxes m_s of the previous step and u_s from the
//    van Leer TVD limiter psi(r) = (r + |r|)/(1 + |r|) (second order where smooth, bounded);
//    a uniform velocity gives exactly zero;
//  - the full viscous stress (normal stresses at cell centres, shear stresses on cell edges, eps mu
//    averaged over the four cells around an edge), explicit: stable for mu dt/(rho h^2) < 1/6;
//  - drag semi-implicit: the gas receives -F - K (u^{n+1} - u^n), with F, K the force density on
//    the particles and its coefficient (components/coupling_fields.hpp), so stiff beds are stable
//    and the exchange is exact in steady state;
//  - predictor  (eps rho_f + dt K) (u* - u^n) = dt [-conv - eps grad P^n + visc + eps rho g - F],
//    then one pressure correction P' from the linearised continuity equation
//      V eps psi P'/dt + sum_f (eps rho)_f A D_f (P'_c - P'_nb)/dx
//          = -[V (eps rho^n - M_old)/dt + sum_f F*_f],   psi = M/(R T),  D_f = dt eps_f / a_f,
//    symmetric positive definite (compressibility makes it so even without an outlet), stored by
//    diagonals and solved by preconditioned conjugate gradients warm-started from the previous
//    correction: Jacobi, or (GasParams::ic_preconditioner) IC(0) per fixed block of whole x rows
//    (~4096 cells), which cuts the iterations ~2.5x on the study grids. Work and reductions go by
//    block, not by thread, so the result is bit-identical for any thread count;
//  - the published state is exactly mass conservative: F_f = (eps rho)_f u_f A,
//    CellMass = CellMassOld - dt/V sum F, rho = CellMass/eps, P = rho R T / M. The pressure thus
//    differs from the linear solve by the solver residual only (tolerance `GasParams::tolerance`,
//    relative to the cell mass rate V M/dt).
// Boundary conditions per patch (components/gas_boundary.hpp) through two ghost layers.
//
// Health check after every step (STYLE.md §10), fused into the velocity correction and the cell
// update (one compare per face and per cell, per-plane maxima reduced in plane order, so it is
// deterministic): every u finite, and the face Courant number |u| dt / h of the velocity the step
// convected (u^n; relaxed by this step's implicit drag: C_e = 1/2 + f (C - 1/2), f = eps rho /
// (eps rho + dt K), so the pair is consistent even at a run's first step, whose drag is still
// zero) at most GasParams::max_courant
// (default 1: the limiter is first-order upwind at extrema, unstable past 1; TVD is guaranteed up
// to 1/2), every P and rho finite and positive. A violation throws
// PhysicsError(step, "gas_step", "u_x" | "u_y" | "u_z" | "pressure" | "rho_g") naming the face or
// cell (i, j, k), the value, the Courant number and the limit, before a checkpoint can be written
// from the state (a run past the limit publishes at most one state convected within it) (which the run loop then discards, keeping the last good checkpoint). Without it
// a run at Courant 1.1 stayed "bounded" for ~140 steps, then published |u| of 400 m/s and
// negative pressures for ~8 steps before the pressure solve finally failed on NaN.
//
// Where the time goes (6 cm B grid, 60x5x150 cells, 2 threads, bench/README.md): the momentum
// predictor was ~1300 instructions per face with every index decoded per face; interior faces
// now run a row kernel with fixed offsets (predictor_row.hpp, same arithmetic, bit-identical),
// which vectorises with AVX-512: 2.8 -> 0.8 ms per gas step. Boundary faces keep the general
// code. The loops around it (cell products, assembly, correction, cell update) are row kernels
// too (gas_rows.hpp), their divisions 8 wide. The pressure CG is the largest part (1.5 ms,
// ~7.5 iterations with IC(0)), each iteration one operator application and one pair of
// triangular sweeps; the sweeps' recursion along x runs the rows of a wavefront in lockstep.
#include "components/coupling_fields.hpp"
#include "components/gas_boundary.hpp"
#include "components/gas_fields.hpp"
#include "components/grid.hpp"
#include "components/world_params.hpp"
#include "engine/access.hpp"
#include "engine/step_context.hpp"
#include "engine/view.hpp"
#include "engine/world.hpp"

#include <array>
#include <memory>

namespace fb::gas {

// Raw column pointers for one step (fetched from the view each run, never stored).
struct GasState {
    const double* eps = nullptr;
    const double* molar_mass = nullptr;
    const double* mu = nullptr;
    std::array<const double*, 3> solid_force{};
    const double* solid_coef = nullptr;
    double* p = nullptr;
    double* rho = nullptr;
    std::array<double*, 3> u{};
    std::array<double*, 3> flux{};
    double* mass_old = nullptr;
    double* mass = nullptr;
    double* guess = nullptr; // warm start of the pressure solve, updated in place
};

class GasSolver {
public:
    GasSolver();
    ~GasSolver();
    GasSolver(GasSolver&&) noexcept;
    GasSolver& operator=(GasSolver&&) noexcept;

    // Advances the gas by dt from time t. Throws PhysicsError when the pressure solve fails or the
    // health check (above) finds a non-finite or non-positive state or a Courant number past
    // par.max_courant; stats.max_courant is the step's largest face Courant number.
    void step(const Grid& grid, const GasBoundary& bc, const GasParams& par,
              const std::array<double, 3>& g, double t, double dt, std::int64_t step_index,
              GasState& s, PressureSolverStats& stats);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

class GasStep {
public:
    static constexpr std::string_view name = "gas_step";
    using reads = Reads<Grid, GasBoundary, GasParams, Gravity, VolumeFraction, MolarMass, Viscosity,
                        coupling::SolidDragForce, coupling::SolidDragCoef>;
    using writes = Writes<Pressure, Density, VelocityX, VelocityY, VelocityZ, MassFluxX, MassFluxY,
                          MassFluxZ, CellMassOld, CellMass, PressureCorrection, PressureSolverStats>;

    template <class V>
    void run(const StepContext& ctx, V& v) {
        GasState s;
        s.eps = v.template get<VolumeFraction>().comp(0);
        s.molar_mass = v.template get<MolarMass>().comp(0);
        s.mu = v.template get<Viscosity>().comp(0);
        auto f = v.template get<coupling::SolidDragForce>();
        for (int k = 0; k < 3; ++k)
            s.solid_force[k] = f.comp(k);
        s.solid_coef = v.template get<coupling::SolidDragCoef>().comp(0);
        s.p = v.template get<Pressure>().comp(0);
        s.rho = v.template get<Density>().comp(0);
        s.u = {v.template get<VelocityX>().comp(0), v.template get<VelocityY>().comp(0),
               v.template get<VelocityZ>().comp(0)};
        s.flux = {v.template get<MassFluxX>().comp(0), v.template get<MassFluxY>().comp(0),
                  v.template get<MassFluxZ>().comp(0)};
        s.mass_old = v.template get<CellMassOld>().comp(0);
        s.mass = v.template get<CellMass>().comp(0);
        s.guess = v.template get<PressureCorrection>().comp(0);
        solver_->step(v.template get<Grid>(), v.template get<GasBoundary>(),
                      v.template get<GasParams>(), v.template get<Gravity>().g, ctx.time, ctx.dt,
                      ctx.step, s, v.template get<PressureSolverStats>());
    }

private:
    std::shared_ptr<GasSolver> solver_ = std::make_shared<GasSolver>();
};

// Adds the gas fields and resources to a world and sizes the cell and face sets for `grid`.
// Every cell starts at pressure p0, molar mass m0, viscosity mu0, eps = 1 and rest.
void setup_gas(World& w, const Grid& grid, double p0, double molar_mass, double mu);
// Recomputes rho = P M/(R T) and CellMass = eps rho from the current fields (after a scene has
// set the porosity or a pressure profile), so that the first step starts consistent.
void sync_gas_state(World& w);
// Sets every face velocity to u (interstitial) and the mass fluxes to match.
void set_uniform_velocity(World& w, const std::array<double, 3>& u);

} // namespace fb::gas
