#pragma once
// Setup API of the species family, for scenes with more than one gas species (a pure-N2 scene
// composes none of this: gas::MolarMass and gas::Viscosity are then constants set by the gas scene).
//
//   auto set = species::make_species_set(species::species_config(params));  // ConfigError
//   species::install_species(world, set, {1.0, 0.0});   // fields, resources, initial y, M, mu
//   species::validate_inlet_compositions(world.get<gas::GasBoundary>(), set);
//   ... gas solver systems (write CellMass, MassFlux*) ...
//   species::add_species_systems(schedule);  // species_transport -> mixture_properties
//   species::add_tracer_probes(sim);         // tracer budget columns in the CSV time series
#include "components/gas_boundary.hpp"
#include "components/species_fields.hpp"
#include "engine/params.hpp"
#include "engine/schedule.hpp"
#include "engine/simulation.hpp"
#include "engine/world.hpp"
#include "systems/species/mixture_properties.hpp"
#include "systems/species/species_data.hpp"
#include "systems/species/species_transport.hpp"

#include <span>
#include <string>
#include <vector>

namespace fb::species {

struct SpeciesConfig {
    std::vector<std::string> names{"N2", "CO2"}; // carrier first (it closes), then transported
    std::string table_file;                      // optional TOML rows added to the built-in table
    double temperature = reference_temperature;  // [K]
    double diffusivity_factor = 1.0;             // scales every D (the A case runs D and 3 D)
};

// Parameters a scene can expose: species.list, species.table, species.diffusivity_factor.
[[nodiscard]] std::vector<ParamSpec> species_params();
[[nodiscard]] SpeciesConfig species_config(const ParamSet& p,
                                           double temperature = reference_temperature);

// Looks every species up in the table (built-in plus the optional file) and evaluates its
// viscosity at the temperature; D_i is the pair (i, carrier). Throws ConfigError for an unknown
// species (listing the known ones), a missing pair, fewer than 2 or more than 8 species.
[[nodiscard]] SpeciesSet make_species_set(const SpeciesConfig& cfg);

// Adds MassFraction<1..N-1>, gas::MolarMass, gas::Viscosity (cell set already sized), the
// SpeciesSet and a fresh TracerBudget; sets y to `composition` (N mass fractions, default pure
// carrier) and M, mu to match. Throws ConfigError for a composition that is not N values in
// [0, 1] summing to 1 (within 1e-12).
void install_species(World& w, const SpeciesSet& set, std::span<const double> composition = {});

// Every velocity-inlet schedule entry must give N mass fractions in [0, 1] summing to 1.
void validate_inlet_compositions(const gas::GasBoundary& b, const SpeciesSet& set);

// Validates the inlet compositions (above) and gives the boundary the species' molar masses, so
// that each inlet face carries the density of the gas it blows in (GasBoundary::inlet_molar_mass).
void describe_inlet_gas(gas::GasBoundary& b, const SpeciesSet& set);

// species_transport then mixture_properties, in that order (after the gas step's continuity).
SpeciesTransport& add_species_systems(Schedule& s, TransportOptions opt = {});

// Tracer mass of species s (1..N-1) in the domain now: sum_cells CellMass y_s V [kg].
[[nodiscard]] double tracer_inside(World& w, int s);

// Per transported species: "<name>_injected [kg]", "<name>_inside [kg]", "<name>_out [kg]" and
// "<name>_balance [-]" = (initial + injected - inside - out) / max(initial + injected, tiny).
void add_tracer_probes(Simulation& sim);

} // namespace fb::species
