// packed-bed-ergun: N2 blown upward through a frozen bed of touching spheres (simple cubic,
// eps = 1 - pi/6) on the study grids; the pressure gradient in the bed is compared with Ergun at the
// bed's own porosity (tests/gas checks the same at 3 %). With the default sizes (grid B of the study,
// 150 x 40 x 5 cells of 1 mm, 72 000 particles of 500 um) it is also the gas + coupling benchmark:
// each gas step runs the drag on all particles for 10 particle sub-steps, as a coupled run does.
//
// Operator splitting, per gas step: porosity_map -> gas_step -> gas_to_cells ->
// particles x N (drag_forces).

#include "scenarios/gas_scenes.hpp"
#include "scenarios/fluidized_bed.hpp"

#include "components/coupling_fields.hpp"
#include "components/gas_boundary.hpp"
#include "components/gas_fields.hpp"
#include "components/grid.hpp"
#include "components/particle_fields.hpp"
#include "components/world_params.hpp"
#include "systems/coupling/coupling.hpp"
#include "systems/gas/gas_step.hpp"

#include <cmath>

namespace fb {

namespace {
std::vector<ParamSpec> packed_bed_params() {
    std::vector<ParamSpec> p{
        int_param("grid.nx", 40, 1, 10000, "cells across the bed width (x)"),
        int_param("grid.ny", 5, 1, 10000, "cells across the depth (y)"),
        int_param("grid.nz", 150, 1, 10000, "cells in height (z)"),
        real_param("grid.hx", 1e-3, "m", 1e-6, 1, "cell size in x"),
        real_param("grid.hy", 1e-3, "m", 1e-6, 1, "cell size in y"),
        real_param("grid.hz", 1e-3, "m", 1e-6, 1, "cell size in z"),
        real_param("bed.diameter", 5e-4, "m", 1e-6, 1e-1, "particle diameter (lattice spacing)"),
        real_param("bed.height", 0.045, "m", 0, 100, "bed height (from z = 0)"),
        real_param("gas.velocity", 0.1, "m/s", 0, 100, "superficial inlet velocity (below U_mf)"),
        real_param("gas.viscosity", 1.76e-5, "Pa s", 1e-7, 1, "N2 viscosity"),
        real_param("gas.tolerance", 1e-9, "-", 1e-16, 1e-2, "pressure solve tolerance"),
        real_param("gas.max_courant", 1.0, "-", 1e-3, 1.0,
                   "stop when a gas face Courant number (with the implicit drag's damping) exceeds this; "
                   "1 is where the explicit van Leer convection can no longer stay bounded"),
        choice_param("gas.preconditioner", "block-ic", {"block-ic", "jacobi"},
                     "pressure CG preconditioner (IC(0) per slab of z planes, or diagonal)"),
        choice_param("coupling.drag", "gidaspow", drag::drag_model_names(), "drag law"),
        int_param("coupling.substeps", 10, 1, 1000, "particle sub-steps per gas step"),
    };
    auto r = run_params(0.01, 1e-5, 1e-3, 0, 0);
    p.insert(p.end(), r.begin(), r.end());
    return p;
}

std::unique_ptr<Simulation> build_packed_bed(const ParamSet& p) {
    auto sim = std::make_unique<Simulation>("packed-bed-ergun", p);
    apply_run_params(*sim, p);
    World& w = sim->world();
    Grid g;
    g.n = {int(p.integer("grid.nx")), int(p.integer("grid.ny")), int(p.integer("grid.nz"))};
    g.h = {p.real("grid.hx"), p.real("grid.hy"), p.real("grid.hz")};
    auto& dom = w.emplace<Domain>();
    dom.hi = {g.n[0] * g.h[0], g.n[1] * g.h[1], g.n[2] * g.h[2]};
    w.emplace<Gravity>().g = {0, 0, 0}; // bed is frozen: gas gravity would only add hydrostatics
    gas::setup_gas(w, g, 101325.0, 0.0280134, p.real("gas.viscosity"));
    w.get<gas::GasParams>().tolerance = p.real("gas.tolerance");
    w.get<gas::GasParams>().max_courant = p.real("gas.max_courant");
    w.get<gas::GasParams>().ic_preconditioner = p.text("gas.preconditioner") == "block-ic";
    coupling::setup_coupling(w);
    auto& bc = w.get<gas::GasBoundary>();
    auto whole = [&](gas::BoundaryFace f, gas::BoundaryType t) {
        return gas::whole_face_patch(g.n, f, t);
    };
    auto in = whole(gas::BoundaryFace::z_lo, gas::BoundaryType::velocity_inlet);
    in.schedule = {{0.0, p.real("gas.velocity"), {1.0}}};
    bc.patches = {in, whole(gas::BoundaryFace::z_hi, gas::BoundaryType::pressure_outlet)};

    const double d = p.real("bed.diameter");
    const int nx = int(dom.hi[0] / d), ny = int(dom.hi[1] / d), nz = int(p.real("bed.height") / d);
    w.add_fields<particle::Position, particle::Velocity, particle::Diameter>();
    w.particles().resize(std::size_t(nx) * ny * nz);
    auto x = w.span<particle::Position>();
    std::size_t a = 0;
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i, ++a) {
                x(a, 0) = (i + 0.5) * d;
                x(a, 1) = (j + 0.5) * d;
                x(a, 2) = (k + 0.5) * d;
                w.span<particle::Diameter>()[a] = d;
            }
    // The bed's porosity before the first step, and the gas mass to match it (see
    // map_bed_and_sync_gas: without it the A bed's first gas step passes the Courant limit).
    fluidized::map_bed_and_sync_gas(w, coupling::MappingScheme::trilinear, "setup");
    drag::DragModel law;
    try {
        law = drag::make_drag_model(p.text("coupling.drag"));
    } catch (const std::invalid_argument&) {
        throw ConfigError("coupling.drag", p.text("coupling.drag"), "one of the drag laws");
    }
    auto& sch = sim->schedule();
    sch.add<coupling::PorosityMap>();
    sch.add<gas::GasStep>();
    sch.add<coupling::GasToCells>();
    Schedule inner(w, "particles");
    inner.add<coupling::DragForces>(law);
    const int sub = int(p.integer("coupling.substeps"));
    sch.add_subcycle("particles", std::move(inner), sub);
    sim->set_particle_updates_per_step([sub](World& wd) { return double(wd.particles().size()) * sub; });
    sim->add_probe({"dp_dz_bed [Pa/m]", [](World& wd) {
                        const auto& gr = wd.get<Grid>();
                        auto pr = wd.cells().cspan<gas::Pressure>();
                        const int k0 = gr.n[2] / 10, k1 = gr.n[2] / 4;
                        const int i = gr.n[0] / 2, j = gr.n[1] / 2;
                        return (pr[gr.cell(i, j, k0)] - pr[gr.cell(i, j, k1)]) / ((k1 - k0) * gr.h[2]);
                    }});
    sim->add_probe({"cg_iterations", [](World& wd) {
                        return double(wd.get<gas::PressureSolverStats>().last_iterations);
                    }});
    return sim;
}
} // namespace

Scenario packed_bed_ergun_scenario() {
    return Scenario{
        "packed-bed-ergun",
        "gas through a frozen packed bed on the study grid: Ergun check and gas+coupling benchmark",
        "porosity_map -> gas_step -> gas_to_cells -> particles x N (drag_forces)",
        packed_bed_params,
        {{"smoke", {"grid.nx=8", "grid.ny=4", "grid.nz=20", "bed.height=0.008", "run.end_time=2e-4"}},
         {"grid-a", {"grid.nx=58", "grid.ny=2", "grid.nz=90", "grid.hx=4e-4", "grid.hy=3e-4",
                     "grid.hz=4e-4", "bed.diameter=1e-4", "bed.height=0.0153", "gas.velocity=0.005"}}},
        build_packed_bed,
    };
}

} // namespace fb
