#pragma once
// Shared composition of the coupled CFD-DEM scenes (umf, geldart-b-bubble, geldart-a-bubble):
// a settled bed of one particle class (SPEC.md §3) on the gas grid, gas + coupling, optionally the
// species (N2 carrier, CO2 tracer) and the bubble analysis.
//
// Stages of every coupled scene:
//   prepare  - the bed is poured layer by layer (bed_builder) and settled without gas by an
//              in-process settle-bed simulation (same particles, materials, seed, particle step),
//              or loaded from a cached settle-bed checkpoint keyed by a hash of those parameters
//              (prepare.cache, on by default); its particle state (every particle column and the
//              contact history) is copied into the coupled world by copy_particle_state(). This
//              is the simulation's initial state (Simulation::set_initial_state): it is made on
//              first use, so `graph` never settles a bed and a restart never makes one;
//   gas on   - t = 0 of the coupled run: eps from the particles, uniform outlet pressure, gas at
//              rest, then the inlet schedule of the scene (background, levels or nozzle pulse).
//
// Operator splitting, per gas step (dt_gas = run.dt):
//   porosity_map -> gas_step -> [species_transport -> mixture_properties] -> gas_to_cells
//   -> particles x N (verlet_kick_drift -> dem_neighbor_search -> {dem_contacts |
//      drag_forces} -> verlet_kick -> dem_overlap_guard -> particle_guard)
//   -> [bubble_analysis]
// with the particle step dt_gas / N (coupling.substeps); between gas steps (sync point) the
// spatial sort every dem.sort_interval gas steps and the gas mass budget.
#include "components/gas_boundary.hpp"
#include "components/grid.hpp"
#include "engine/params.hpp"
#include "engine/simulation.hpp"
#include "engine/world.hpp"

#include <array>
#include <cstdint>
#include <istream>
#include <ostream>
#include <string>
#include <vector>

namespace fb::coupling {
enum class MappingScheme;
}

namespace fb::fluidized {

// Table 3 of Tan et al. (2017), SPEC.md §3.
struct ParticleClass {
    std::string name; // "geldart-b", "geldart-a"
    double d_mean, d_sigma, d_min, d_max, density, e_n, e_t, mu_f, k_n, k_t;
    std::int64_t count; // particles in the reference bed (ref_width x ref_depth)
    double ref_width, ref_depth;
};

[[nodiscard]] const ParticleClass& particle_class(const std::string& name);

// The folder of prepared-bed checkpoints named by prepare.cache ("auto": $FLUIDBED_CACHE, else
// $XDG_CACHE_HOME/fluidbed, else ~/.cache/fluidbed); empty when caching is off ("none").
[[nodiscard]] std::string cache_dir(const ParamSet& p);

// FNV-1a of a text: the cache key of a prepared state is the hash of the parameters that make it.
[[nodiscard]] std::uint64_t hash_text(const std::string& s);

// The build part of every cache key: a hash of the running executable (prepare.reuse =
// same-build, the default: a prepared bed is reused only by the build that made it), or only the
// checkpoint format (any-build).
[[nodiscard]] std::string build_stamp(const ParamSet& p);

// Parameters shared by the coupled scenes (grid, particles, prepare, DEM, coupling, gas). The
// defaults are those of `cls` on `grid`.
[[nodiscard]] std::vector<ParamSpec> bed_params(const ParticleClass& cls, const Grid& grid);

// Gas mass bookkeeping (checkpointed): net inflow through the inlet faces and outflow through the
// outlet faces, integrated over the gas steps, and the mass at t = 0.
struct GasMassBudget {
    static constexpr std::string_view name = "gas_mass_budget";
    bool initialized = false;
    double initial = 0, in = 0, out = 0; // [kg]

    void save(std::ostream& os) const {
        const std::uint8_t f = initialized ? 1 : 0;
        os.write(reinterpret_cast<const char*>(&f), 1);
        for (const double* v : {&initial, &in, &out})
            os.write(reinterpret_cast<const char*>(v), sizeof(double));
    }

    void load(std::istream& is) {
        std::uint8_t f = 0;
        is.read(reinterpret_cast<char*>(&f), 1);
        initialized = f != 0;
        for (double* v : {&initial, &in, &out})
            is.read(reinterpret_cast<char*>(v), sizeof(double));
    }
};

struct CoupledOptions {
    std::string scenario;                   // name of the composed scene
    std::string particle_class;             // "geldart-b" or "geldart-a"
    std::vector<gas::BoundaryPatch> inlets; // inlet patches (whole-bottom first, nozzle after)
    bool free_slip_front_back = false;      // y- and y+ free-slip (Geldart A); else no-slip walls
    bool species = false;                   // N2 + CO2 transport (species.* params)
};

// Composes the coupled scene: prepare (settle or cache), gas + coupling (+ species), DEM
// sub-cycle, health, probes (pressure drop, bed height, overlap, gas mass and tracer budgets).
// The scene adds its own stage hooks, analysis and end time afterwards.
[[nodiscard]] std::unique_ptr<Simulation> build_coupled(const ParamSet& p, const CoupledOptions& o);

// The grid of a coupled scene from its grid.* parameters.
[[nodiscard]] Grid grid_from(const ParamSet& p);

// The settle-bed parameters of the prepare stage: the same particles in the same box, at the
// particle step, with the prepare.* limits, dem.stiffness_scale and prepare.friction applied.
[[nodiscard]] ParamSet settle_params(const ParamSet& p, const ParticleClass& c, const Grid& g);

// A whole-face patch of the grid's face f.
[[nodiscard]] gas::BoundaryPatch whole_face(const Grid& g, gas::BoundaryFace f, gas::BoundaryType t);

// Copies into `to` every particle column of `from` that `to` also has (same name, rank and value
// size), after resizing `to`'s particle set, and the contact history when both worlds hold one.
// Returns the number of columns copied. The neighbour list of `to` is invalidated.
std::size_t copy_particle_state(World& from, World& to);

// Gas on over a bed at rest: maps the particles' porosity onto the cells of w's Grid with
// `scheme` and recomputes the gas density and cell mass from it (gas::sync_gas_state), so that
// the first gas step starts consistent. Without it the first porosity map takes eps from 1 to
// the bed's ~0.4 within one gas step, and the continuity equation expels most of the bed's gas
// at once (tens of m/s above an A bed, past the Courant limit). Throws PhysicsError (step 0,
// system `stage`) when the bed is over-packed beyond what the porosity clamp can spread.
void map_bed_and_sync_gas(World& w, coupling::MappingScheme scheme, const std::string& stage);

// Measures of the bed in a coupled world.
// Pressure drop over the bed: mean P at the floor (the bottom two cell rows extrapolated) minus
// mean P of the row two cells above the bed surface, less the gas hydrostatic head [Pa].
[[nodiscard]] double bed_pressure_drop(World& w);
// Weight of the particles less their buoyancy, per bed cross-section W x D [Pa].
[[nodiscard]] double bed_weight_per_area(World& w);
// Largest overlap / d_p seen in the run so far [-].
[[nodiscard]] double max_overlap_ratio(World& w);
// Gas mass now, sum CellMass V [kg], and (initial + in - out - now) / initial [-].
[[nodiscard]] double gas_mass(World& w);
[[nodiscard]] double gas_mass_balance(World& w);

} // namespace fb::fluidized
