#include "scenarios/scenario.hpp"

#include "engine/checkpoint.hpp"
#include "engine/errors.hpp"

namespace fb {

const Scenario& find_scenario(const std::string& name) {
    std::string names;
    for (const auto& s : scenarios()) {
        if (s.name == name)
            return s;
        names += (names.empty() ? "" : ", ") + s.name;
    }
    throw ConfigError("scenario", name, "one of {" + names + "}");
}

ParamSet resolve_params(const Scenario& s, const ParamSources& src) {
    ParamSet p(s.params());
    if (!src.preset.empty()) {
        auto it = s.presets.find(src.preset);
        if (it == s.presets.end()) {
            std::string names;
            for (const auto& [k, v] : s.presets)
                names += (names.empty() ? "" : ", ") + k;
            throw ConfigError("--preset", src.preset, "one of {" + names + "}");
        }
        apply_overrides(p, it->second);
    }
    if (!src.file.empty())
        apply_file(p, src.file);
    apply_overrides(p, src.sets);
    return p;
}

ParamSet restart_params(const Scenario& s, const ParamSources& src, const std::string& checkpoint) {
    ParamSet p(s.params());
    const CheckpointHeader h = read_checkpoint_header(checkpoint);
    if (h.scenario != s.name)
        throw CheckpointError("checkpoint '" + checkpoint + "' belongs to scenario '" + h.scenario +
                              "', not '" + s.name + "'");
    apply_toml_text(p, h.params_toml, checkpoint);
    apply_overrides(p, src.sets);
    return p;
}

std::vector<ParamSpec> run_params(double end_time, double dt, double output_interval,
                                  double vtk_interval, double checkpoint_interval) {
    return {
        real_param("run.end_time", end_time, "s", 0, 1e3, "simulated time at which the run stops"),
        real_param("run.dt", dt, "s", 1e-9, 1e-2, "outer time step"),
        real_param("output.interval", output_interval, "s", 0, 1e3,
                   "interval of the CSV time series (0: none)"),
        real_param("output.vtk_interval", vtk_interval, "s", 0, 1e3,
                   "interval of VTK snapshots (0: none)"),
        real_param("output.checkpoint_interval", checkpoint_interval, "s", 0, 1e3,
                   "interval of checkpoints (0: only at the end)"),
    };
}

void apply_run_params(Simulation& sim, const ParamSet& p) {
    sim.set_end_time(p.real("run.end_time"));
    sim.set_time_step(p.real("run.dt"));
    sim.set_output_interval(p.real("output.interval"));
    sim.set_vtk_interval(p.real("output.vtk_interval"));
    sim.set_checkpoint_interval(p.real("output.checkpoint_interval"));
}

} // namespace fb
