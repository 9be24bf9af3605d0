#pragma once
// Small builders shared by the gas tests: a gas world on a grid, patches, and a stepping loop.
#include "components/coupling_fields.hpp"
#include "components/gas_boundary.hpp"
#include "components/gas_fields.hpp"
#include "components/grid.hpp"
#include "components/particle_fields.hpp"
#include "components/world_params.hpp"
#include "engine/schedule.hpp"
#include "engine/world.hpp"
#include "systems/coupling/coupling.hpp"
#include "systems/gas/gas_step.hpp"
#include "systems/integration/velocity_verlet.hpp"

#include <memory>

namespace fb::gas_test {

inline constexpr double p_atm = 101325.0;
inline constexpr double m_n2 = 0.0280134;  // kg/mol
inline constexpr double mu_n2 = 1.76e-5;   // Pa s at 293 K

inline Grid make_grid(std::array<int, 3> n, std::array<double, 3> h) {
    Grid g;
    g.n = n;
    g.h = h;
    return g;
}

// A whole face as one patch.
inline gas::BoundaryPatch whole_face(const Grid& g, gas::BoundaryFace f, gas::BoundaryType t) {
    return gas::whole_face_patch(g.n, f, t);
}

inline gas::BoundaryPatch inlet(const Grid& g, gas::BoundaryFace f, double u) {
    auto p = whole_face(g, f, gas::BoundaryType::velocity_inlet);
    p.schedule = {{0.0, u, {1.0}}};
    return p;
}

inline gas::BoundaryPatch outlet(const Grid& g, gas::BoundaryFace f, double pressure = p_atm) {
    auto p = whole_face(g, f, gas::BoundaryType::pressure_outlet);
    p.pressure = pressure;
    return p;
}

inline std::unique_ptr<World> gas_world(const Grid& g, double mu = mu_n2,
                                        std::array<double, 3> gravity = {0, 0, 0}) {
    auto w = std::make_unique<World>();
    install_integrator(*w, gravity);
    gas::setup_gas(*w, g, p_atm, m_n2, mu);
    coupling::setup_coupling(*w);
    return w;
}

inline void run_steps(Schedule& s, int steps, double dt, double& t, std::int64_t& k) {
    for (int i = 0; i < steps; ++i) {
        StepContext ctx;
        ctx.step = k++;
        ctx.time = t;
        ctx.dt = dt;
        s.run_step(ctx);
        t += dt;
    }
}

// The gas step over a frozen bed, in the scenes' order: porosity map, gas step, cell values for
// the particles, drag (Gidaspow) on the particles as they stand.
inline void add_frozen_bed_step(Schedule& s) {
    s.add<coupling::PorosityMap>();
    s.add<gas::GasStep>();
    s.add<coupling::GasToCells>();
    s.add<coupling::DragForces>(drag::GidaspowCombined{});
}

} // namespace fb::gas_test
