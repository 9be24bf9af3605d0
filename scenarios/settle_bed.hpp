#pragma once
#include "scenarios/scenario.hpp"

#include "engine/world.hpp"

namespace fb {

[[nodiscard]] Scenario settle_bed_scenario();

// Packed-bed measures of the particles in a box with its floor at dom.lo[2].
struct BedStats {
    double height = 0;         // mean over lateral columns (side 2 d_mean) of the highest top [m]
    double porosity = 0;       // 1 - V_solid / (W D H), the whole bed, wall layers included [-]
    double core_porosity = 0;  // centres in x in [lo+3d, hi-3d], z in [0.2 H, 0.8 H] [-]
    double ke_per_particle = 0; // translational + rotational [J]
};

[[nodiscard]] BedStats bed_stats(World& w);

// The rest criterion's threshold: a bed is at rest when its kinetic energy per particle is below
// ke_ratio x m g d of the mean particle (the energy of lifting it by one diameter) [J].
[[nodiscard]] double rest_kinetic_energy(double ke_ratio, double density, double d_mean, double g);

} // namespace fb
