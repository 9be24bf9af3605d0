// fluidbed: the command line.
//   fluidbed list
//   fluidbed show <scenario>
//   fluidbed run <scenario> [--preset P] [--file F.toml] [--set key=value ...] [--out DIR]
//                           [--threads N] [--restart FILE] [--serial] [--overwrite]
//   fluidbed graph <scenario>
//   fluidbed bench <scenario> [--steps N] [--warmup N] [--threads N] [--json FILE]
//   fluidbed export <checkpoint> --lammps FILE
//   fluidbed report <run-dir>
#include "engine/checkpoint.hpp"
#include "engine/errors.hpp"
#include "scenarios/cli/bench.hpp"
#include "scenarios/cli/export.hpp"
#include "scenarios/cli/report.hpp"
#include "scenarios/scenario.hpp"

#include <CLI/CLI.hpp>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <iostream>

namespace fs = std::filesystem;
using namespace fb;

namespace {

void cmd_list() {
    std::size_t w = 0;
    for (const auto& s : scenarios())
        w = std::max(w, s.name.size());
    for (const auto& s : scenarios())
        std::cout << s.name << std::string(w + 2 - s.name.size(), ' ') << s.summary << '\n';
}

void cmd_show(const std::string& name) {
    const Scenario& s = find_scenario(name);
    const ParamSet p(s.params());
    std::cout << s.name << ": " << s.summary << "\n"
              << "splitting: " << s.splitting << "\n";
    if (!s.presets.empty()) {
        std::cout << "presets:\n";
        for (const auto& [k, v] : s.presets) {
            std::cout << "  " << k << ":";
            for (const auto& kv : v)
                std::cout << ' ' << kv;
            std::cout << '\n';
        }
    }
    std::cout << "parameters (key = default [unit] allowed: help):\n";
    for (const auto& spec : p.specs())
        std::cout << "  " << spec.key << " = " << p.str(spec.key)
                  << (spec.unit.empty() || spec.unit == "-" ? "" : " [" + spec.unit + "]")
                  << "  (" << spec.allowed() << ")\n      " << spec.help << '\n';
}

void cmd_graph(const std::string& name, const ParamSources& src) {
    const Scenario& s = find_scenario(name);
    auto sim = s.build(resolve_params(s, src));
    sim->schedule().build();
    sim->schedule().write_dot(std::cout);
}

int cmd_run(const std::string& name, ParamSources src, RunOptions opt, bool overwrite) {
    const Scenario& s = find_scenario(name);
    // Parameters first, all of them checked before anything is written.
    const ParamSet p = opt.restart.empty() ? resolve_params(s, src) : restart_params(s, src, opt.restart);
    if (opt.out_dir.empty())
        opt.out_dir = "runs/" + s.name;
    const fs::path dir = opt.out_dir;
    if (opt.restart.empty() && fs::exists(dir / "series.csv") && !overwrite)
        throw ConfigError("--out", opt.out_dir,
                          "a directory without an earlier run (pass --overwrite to replace it, or "
                          "--restart to continue it)");
    auto sim = s.build(p);
    fs::create_directories(dir);
    auto file_sink =
        std::make_shared<spdlog::sinks::basic_file_sink_mt>((dir / "log.txt").string(), false);
    spdlog::default_logger()->sinks().push_back(file_sink);
    spdlog::info("scenario {} -> {}", s.name, dir.string());
    const RunStatus st = sim->run(opt);
    spdlog::info("{} at step {}, t = {} s; checkpoint {}",
                 st == RunStatus::finished ? "finished" : "interrupted", sim->step_index(),
                 sim->time(), (dir / "checkpoints" / "latest.ckpt").string());
    // analyse: a scene with the bubble analysis ends with its report (also `fluidbed report`).
    if (st == RunStatus::finished && fs::exists(dir / "bubble_analysis.toml")) {
        const auto r = cli::write_report(dir.string());
        spdlog::info("report: {} and {}", r.markdown, r.html);
    } else if (fs::exists(dir / "bubble_analysis.toml")) {
        spdlog::info("the bubble files hold the run up to t = {} s: `fluidbed report {}` reports "
                     "it so far; --restart continues it and rewrites them",
                     sim->time(), dir.string());
    }
    return st == RunStatus::finished ? 0 : 130;
}

} // namespace

int main(int argc, char** argv) {
    CLI::App app{"fluidbed: CFD-DEM simulation of gas-solid fluidized beds with gas species"};
    app.require_subcommand(1);
    std::string level = "info";
    app.add_option("--log-level", level, "trace, debug, info, warn, error")
        ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));

    std::string scenario;
    ParamSources src;
    auto add_param_options = [&](CLI::App* c) {
        c->add_option("scenario", scenario, "scenario name (see `fluidbed list`)")->required();
        c->add_option("--preset", src.preset, "named preset of the scenario (smoke, quick, ...)");
        c->add_option("--file", src.file, "TOML file of parameter values");
        c->add_option("--set", src.sets, "key=value override, repeatable");
    };

    auto* list = app.add_subcommand("list", "list the scenarios");
    auto* show = app.add_subcommand("show", "show every parameter of a scenario");
    show->add_option("scenario", scenario)->required();
    auto* graph = app.add_subcommand("graph", "print the step's system graph as DOT");
    add_param_options(graph);

    RunOptions opt;
    bool overwrite = false;
    auto* run = app.add_subcommand("run", "run a scenario");
    add_param_options(run);
    run->add_option("--out", opt.out_dir, "run directory (default runs/<scenario>)");
    run->add_option("--threads", opt.threads, "worker threads (0: all cores)")
        ->check(CLI::Range(0, 1024));
    run->add_option("--restart", opt.restart, "continue from this checkpoint");
    run->add_flag("--serial", opt.serial, "run systems one at a time, in order");
    run->add_flag("--overwrite", overwrite, "replace an earlier run in --out");
    run->add_option("--progress", opt.progress_seconds, "seconds between progress lines");

    BenchOptions bopt;
    auto* bench = app.add_subcommand("bench", "time a scenario per system");
    add_param_options(bench);
    bench->add_option("--steps", bopt.steps, "timed outer steps")->check(CLI::Range(1, 100000000));
    bench->add_option("--warmup", bopt.warmup, "untimed steps first")->check(CLI::Range(0, 100000000));
    bench->add_option("--threads", bopt.threads, "worker threads (0: all cores)");
    bench->add_flag("--serial", bopt.serial,
                    "one system at a time (each system's own loops still use every thread)");
    bench->add_option("--json", bopt.json, "also write the result as JSON");
    bench->add_option("--csv", bopt.csv, "also write the per-system table as CSV");
    bench->add_option("--restart", bopt.restart,
                      "time from this checkpoint of a run (its parameters, then --set) instead of "
                      "the scenario's initial state, e.g. a bubble case mid-rise");

    std::string ckpt, lammps_out;
    auto* exp = app.add_subcommand("export", "write a checkpoint's particles for other codes");
    exp->add_option("checkpoint", ckpt, "checkpoint file")->required()->check(CLI::ExistingFile);
    exp->add_option("--lammps", lammps_out, "LAMMPS/LIGGGHTS data file (atom_style sphere)")
        ->required();

    std::string run_dir;
    auto* report = app.add_subcommand("report", "write report.md and report.html of a run");
    report->add_option("run-dir", run_dir, "run directory")->required()->check(CLI::ExistingDirectory);
    int report_track = 0;
    report->add_option("--track", report_track,
                       "report this bubble track (an id of bubbles.csv) instead of the main bubble, "
                       "into report-track<N>.md and kbe-track<N>.csv")
        ->check(CLI::Range(1, 1'000'000'000));

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    // Log to stderr so that stdout carries only results (`fluidbed graph s | dot -Tsvg`).
    spdlog::set_default_logger(spdlog::stderr_color_mt("fluidbed"));
    spdlog::set_level(spdlog::level::from_str(level));
    spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
    try {
        if (*list)
            cmd_list();
        else if (*show)
            cmd_show(scenario);
        else if (*graph)
            cmd_graph(scenario, src);
        else if (*run)
            return cmd_run(scenario, src, opt, overwrite);
        else if (*bench)
            return run_bench(scenario, src, bopt);
        else if (*exp)
            return export_lammps(ckpt, lammps_out);
        else if (*report) {
            const auto r = cli::write_report(run_dir, report_track);
            std::cout << r.markdown << "\n" << r.html << "\n";
        }
    } catch (const ConfigError& e) {
        spdlog::error("{}", e.what());
        return 2;
    } catch (const CheckpointError& e) {
        spdlog::error("{}", e.what());
        return 3;
    } catch (const Interrupted& e) {
        spdlog::warn("{}", e.what());
        return 130;
    } catch (const PhysicsError& e) {
        // Already logged by the run loop with the checkpoint kept.
        std::cerr << "fluidbed: unstable run: " << e.what() << '\n';
        return 4;
    }
    return 0;
}
