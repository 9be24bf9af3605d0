#pragma once
// The DEM part of one particle step, registered in its order (velocity Verlet, STYLE.md §9):
//   half kick + drift (VerletKickDrift) -> neighbour search -> contacts (particle pairs and
//   walls, block by block) -> [more force systems] -> half kick (VerletKick) -> overlap guard.
// F and T are the ForceSum / TorqueSum the kicks integrate; `more` adds the force systems a scene
// has beyond contacts (drag and pressure force in the coupled beds), between the contacts and
// the closing kick, so that the kick sees every force of the step. Every DEM scene and test rig
// builds its particle step through this one function, so a change to the order is made once.
// The contact system leaves every contact force and torque, the walls' included, in
// particle::ContactLoad: F and T name it (ForceSum<ContactLoad, ...>, TorqueSum<ContactLoad>).
#include "engine/schedule.hpp"
#include "systems/dem/neighbor_search.hpp"
#include "systems/dem/overlap_guard.hpp"
#include "systems/dem/particle_contacts.hpp"
#include "systems/dem/setup.hpp"
#include "systems/dem/wall_contacts.hpp"
#include "systems/integration/velocity_verlet.hpp"

namespace fb::dem {

struct NoMoreForces {
    void operator()(Schedule&) const noexcept {}
};

template <class Law, class F, class T, class MoreForces = NoMoreForces>
void add_dem_step(Schedule& sch, const MaterialTable& mt, MoreForces&& more = {}) {
    sch.add<VerletKickDrift<F, T>>();
    sch.add<NeighborSearch>();
    sch.add<ParticleContacts<Law>>(mt);
    more(sch);
    sch.add<VerletKick<F, T>>();
    sch.add<OverlapGuard>();
}

} // namespace fb::dem
