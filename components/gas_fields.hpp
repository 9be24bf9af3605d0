#pragma once
// Gas-phase fields on the staggered (MAC) grid (SI units). Cell-centred scalars live in the cell
// set; the normal velocity and the mass flux of each face live in the face set of its direction.
// The species transport reads exactly the mass fluxes the continuity equation used, so a uniform
// composition stays uniform (SPEC.md §2).
#include "components/field.hpp"

namespace fb::gas {

using K = EntityKind;
// clang-format off
struct VolumeFraction : FieldOf<double, 1, K::cell>   { static constexpr std::string_view name = "eps_g"; };        // porosity eps [-]
struct Pressure       : FieldOf<double, 1, K::cell>   { static constexpr std::string_view name = "pressure"; };     // P [Pa]
struct Density        : FieldOf<double, 1, K::cell>   { static constexpr std::string_view name = "rho_g"; };        // rho = P M / (R T) [kg/m^3]
struct MolarMass      : FieldOf<double, 1, K::cell>   { static constexpr std::string_view name = "molar_mass"; };   // mixture M [kg/mol]
struct Viscosity      : FieldOf<double, 1, K::cell>   { static constexpr std::string_view name = "mu_g"; };         // mixture mu [Pa s]
// eps*rho at the start and at the end of the current gas step [kg/m^3]: continuity reads
//   (M_new - M_old) V / dt + sum_faces F = 0,
// and species transport uses the same M_old, M_new and F.
struct CellMassOld    : FieldOf<double, 1, K::cell>   { static constexpr std::string_view name = "eps_rho_old"; };
struct CellMass       : FieldOf<double, 1, K::cell>   { static constexpr std::string_view name = "eps_rho"; };
// The last pressure correction P' [Pa]: the warm start of the next pressure solve. A field (not
// solver scratch) so that checkpoints carry it and a restart continues bit-identically.
struct PressureCorrection : FieldOf<double, 1, K::cell> { static constexpr std::string_view name = "pressure_correction"; };
struct VelocityX      : FieldOf<double, 1, K::face_x> { static constexpr std::string_view name = "u_x"; };          // [m/s]
struct VelocityY      : FieldOf<double, 1, K::face_y> { static constexpr std::string_view name = "u_y"; };
struct VelocityZ      : FieldOf<double, 1, K::face_z> { static constexpr std::string_view name = "u_z"; };
struct MassFluxX      : FieldOf<double, 1, K::face_x> { static constexpr std::string_view name = "mass_flux_x"; };  // (eps rho)_f u A [kg/s], + along +x
struct MassFluxY      : FieldOf<double, 1, K::face_y> { static constexpr std::string_view name = "mass_flux_y"; };
struct MassFluxZ      : FieldOf<double, 1, K::face_z> { static constexpr std::string_view name = "mass_flux_z"; };
// clang-format on

} // namespace fb::gas

#include <cstdint>
#include <vector>

namespace fb::gas {

// Gas constants and solver settings (a resource; SI units).
struct GasParams {
    static constexpr std::string_view name = "gas_params";
    double temperature = 293.15;          // T [K]
    double gas_constant = 8.314462618;    // R [J/(mol K)]
    double tolerance = 1e-10;             // pressure solve: relative residual |r|/|b|
    int max_iterations = 1000;
    bool ic_preconditioner = true;        // block incomplete Cholesky (29 vs 78 CG iterations on the B grid); false: Jacobi
    // Health check after every gas step (gas_step.hpp): the largest face Courant number
    // |u| dt / h must stay at or below this, or the step throws PhysicsError. The convection is
    // explicit (Euler in time) with the van Leer limiter, which falls back to first-order upwind
    // at every extremum; upwind is unstable for a Courant number above 1, so 1 is the bound past
    // which a run cannot stay bounded (the scheme is provably TVD only up to 1/2: Sweby 1984,
    // psi <= 2 and psi(r)/r <= 2). A stop, not an accuracy target: choose dt for <= 0.5. With
    // drag, the number compared is C_e = 1/2 + f (C - 1/2) for C > 1/2, f = eps rho/(eps rho +
    // dt K) the implicit drag's relaxation (gas_solver.cpp, effective_courant).
    double max_courant = 1.0;
};

// Statistics of the pressure solve, per gas step.
struct PressureSolverStats {
    static constexpr std::string_view name = "pressure_solver_stats";
    std::int64_t solves = 0;
    std::int64_t last_iterations = 0;
    double last_error = 0.0;              // relative residual reached
    std::int64_t total_iterations = 0;
    std::int64_t max_iterations = 0;
    double max_continuity_residual = 0.0; // max_c |(M-M_old)V/dt + sum F| / (M V/dt), last step
    double max_courant = 0.0;             // largest face Courant number C_e (max_courant above), last step
};

} // namespace fb::gas
