#pragma once
// Gas-particle coupling fields (SI units): what the porosity / drag mapping hands from the
// particles to the gas and back. The same trilinear weights w_{a,c} (particle a, cell c) are used
// for the porosity, for interpolating gas quantities to the particle and for spreading the drag
// reaction back, so the interphase momentum exchange balances exactly (SPEC.md §2).
#include "components/field.hpp"

#include <cstdint>
#include <string_view>

namespace fb::coupling {

using K = EntityKind;
// clang-format off
// Per particle, accumulated over the particle sub-steps of one gas step and divided by their
// number (so they are sub-step averages): the drag force F_a = K_a (u - v_a) [N] and its
// coefficient K_a = V_a beta / (1 - eps) [kg/s], the gas-side implicit part.
struct DragForceMean   : FieldOf<double, 3, K::particle> { static constexpr std::string_view name = "drag_force_mean"; };
struct DragCoefMean    : FieldOf<double, 1, K::particle> { static constexpr std::string_view name = "drag_coef_mean"; };
// Per cell: sum_a w_{a,c} F_a / V_cell [N/m^3] (force density on the particles in the cell) and
// sum_a w_{a,c} K_a / V_cell [kg/(m^3 s)]. The gas receives -F - K (u^{n+1} - u^n).
struct SolidDragForce  : FieldOf<double, 3, K::cell> { static constexpr std::string_view name = "solid_drag_force"; };
struct SolidDragCoef   : FieldOf<double, 1, K::cell> { static constexpr std::string_view name = "solid_drag_coef"; };
// Cell-centred gas velocity (mean of the two face values) and pressure gradient, refreshed once per
// gas step and frozen during the particle sub-steps [m/s], [Pa/m].
struct CellVelocity    : FieldOf<double, 3, K::cell> { static constexpr std::string_view name = "gas_cell_velocity"; };
struct PressureGradient: FieldOf<double, 3, K::cell> { static constexpr std::string_view name = "grad_p"; };
// clang-format on

// Porosity clamp: the solid fraction of a cell may not exceed 1 - eps_min. Excess solid volume is
// passed to face neighbours (conservative); `moved` records how much had to be moved [m^3].
struct PorosityLimits {
    static constexpr std::string_view name = "porosity_limits";
    double eps_min = 0.25;
    int max_sweeps = 50;
    double moved = 0.0;  // last mapping
    int sweeps = 0;      // last mapping
    std::size_t non_finite = 0; // particles with a non-finite position in the last mapping
};

} // namespace fb::coupling
