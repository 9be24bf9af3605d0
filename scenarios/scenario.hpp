#pragma once
// A named scenario: its parameters (self-describing), its presets, and how it composes a
// Simulation from exactly the systems it needs. All scenarios are listed once, in registry.cpp.
#include "engine/params.hpp"
#include "engine/simulation.hpp"

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace fb {

struct Scenario {
    std::string name;      // kebab-case CLI name
    std::string summary;   // one line for `fluidbed list`
    std::string splitting; // the operator-splitting order, which is the scheme
    std::function<std::vector<ParamSpec>()> params;
    // Named presets ("smoke" for the tests, "quick" for a first look): key=value overrides.
    std::map<std::string, std::vector<std::string>> presets;
    std::function<std::unique_ptr<Simulation>(const ParamSet&)> build;
};

[[nodiscard]] const std::vector<Scenario>& scenarios();

// Throws ConfigError listing the valid names.
[[nodiscard]] const Scenario& find_scenario(const std::string& name);

struct ParamSources {
    std::string preset;            // empty: none
    std::string file;              // TOML scenario file, empty: none
    std::vector<std::string> sets; // key=value, applied last
};

// defaults < preset < file < --set; every problem is a ConfigError, before anything is written.
[[nodiscard]] ParamSet resolve_params(const Scenario& s, const ParamSources& src);

// A restart's parameters: those saved in the checkpoint, then src.sets (preset and file are not
// applied: the run already resolved them). Throws CheckpointError if the checkpoint is of another
// scenario.
[[nodiscard]] ParamSet restart_params(const Scenario& s, const ParamSources& src,
                                      const std::string& checkpoint);

// Parameters every time-stepping scenario has (run.*, output.*).
[[nodiscard]] std::vector<ParamSpec> run_params(double end_time, double dt, double output_interval,
                                                double vtk_interval, double checkpoint_interval);
// Applies run.* and output.* to the simulation.
void apply_run_params(Simulation& sim, const ParamSet& p);

} // namespace fb
