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
    double ke_translation = 0;  // translational part, per particle [J]
    double ke_rotation = 0;     // rotational part, per particle [J]
    // What the rest criterion compares: the translational part, plus the rotational part when
    // some contact has friction (mu_f > 0). Without friction no contact exerts a torque, so a
    // particle keeps the spin it was placed with for ever; that spin moves nothing, and counting
    // it would keep a frictionless bed from ever being at rest (the placement's spin of
    // speed / (d/2) is 1.6e-14 J per Geldart-A particle, 2e4 x the default threshold).
    double ke_rest_measure = 0; // [J]
};

[[nodiscard]] BedStats bed_stats(World& w);

// Mean kinetic energy per particle, its translational and rotational parts [J].
struct KineticEnergy {
    double translation = 0;
    double rotation = 0;
};
[[nodiscard]] KineticEnergy mean_kinetic_energy(World& w);

// Whether some contact can exert a torque: a material of the world's dem::MaterialTable (pair or
// wall) with mu_f > 0.
[[nodiscard]] bool friction_acts(World& w);

// BedStats::ke_rest_measure: e.translation, plus e.rotation when friction_acts(w).
[[nodiscard]] double rest_measure(World& w, const KineticEnergy& e);

// The rest criterion's threshold: a bed is at rest when its kinetic energy per particle is below
// ke_ratio x m g d of the mean particle (the energy of lifting it by one diameter) [J].
[[nodiscard]] double rest_kinetic_energy(double ke_ratio, double density, double d_mean, double g);

} // namespace fb
