#pragma once
// What a scene calls once to give its world the DEM state: the fields and resources of
// components/dem_fields.hpp, and the permute listeners that keep the contact history and the
// neighbour list consistent with reordering. Also the spatial sort a scene runs in a sync hook.
#include "components/dem_fields.hpp"
#include "engine/world.hpp"

namespace fb::dem {

struct DemSetup {
    MaterialTable materials;
    Walls walls;
    double skin = 0;            // Verlet skin [m]
    double overlap_limit = 0.05; // PhysicsError past this overlap / d_p [-]
};

// Adds particle::{ContactLoad, Material}, ReferencePosition,
// WallSpring and the DEM resources, and attaches the permute listeners. Call once, before the
// particles are created or after (columns are sized to the set).
void install(World& w, const DemSetup& s);

// Reorders the particles by bin (z, then y, then x; bins of side d_max + skin), stable in the
// current order, through EntitySet::permute. A structural change: call only between steps.
// Neighbours then sit close in memory, so the contact loop's gathers hit cache.
void sort_particles(World& w);

} // namespace fb::dem
