// geldart-b-bubble, geldart-a-bubble: the single-bubble study cases (SPEC.md §3, §4).
//
// Stages, all in one `fluidbed run`:
//   prepare   - the bed is poured and settled without gas, or loaded from the settled-bed cache
//               (prepare.cache), see fluidized_bed.hpp; t = 0 is when the gas comes on;
//   fluidize  - N2 through the whole bottom at the background velocity (U_mf for B, U_mb for A)
//               for fluidize.time (1 s in the paper). Criterion: a fixed time, as in the paper;
//               at its end the log reports how steady the bed is (relative change of the pressure
//               drop and of the bed height over the last fluidize.check_time) and whether it
//               meets the steadiness criterion (fluidize.steady_*, scenarios/steadiness.hpp; a
//               warning when not); the report states when the bed first met it;
//   inject    - the nozzle cells (nozzle.nx x nozzle.ny bottom cells, centred) blow CO2 at
//               inject.velocity for inject.duration, then N2 at the background velocity again;
//   rise      - until rise.after_eruption seconds after the main bubble (the most tracer)
//               erupts at the surface after the end of the injection (rise.stop_on_eruption),
//               or rise.time after the end of the injection;
//   analyse   - the bubble analysis every bubbles.interval (centre slice for B, depth average for
//               A); the bubble files at the end (systems/bubbles/bubble_io.hpp). The report is
//               `fluidbed report <run-dir>` (the command is logged at the end: the report code is
//               part of the CLI executable, not a library a scenario can link).
//
// Operator splitting, per gas step: porosity_map -> gas_step -> species_transport ->
// mixture_properties -> gas_to_cells -> particles x N (verlet_kick_drift -> dem_neighbor_search
// -> {dem_contacts | drag_forces} -> verlet_kick -> dem_overlap_guard
// -> particle_guard) -> bubble_analysis; sync: spatial sort, gas mass budget, stage log, stop.
#include "scenarios/bubble_study.hpp"

#include "components/bubble_fields.hpp"
#include "components/gas_boundary.hpp"
#include "components/species_fields.hpp"
#include "engine/errors.hpp"
#include "scenarios/fluidized_bed.hpp"
#include "scenarios/settle_bed.hpp"
#include "scenarios/steadiness.hpp"
#include "systems/bubbles/bubble_analysis.hpp"
#include "systems/species/species_setup.hpp"

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <vector>

namespace fb {

namespace {

namespace fs = std::filesystem;

struct CaseDefaults {
    const char* scenario;
    const char* cls;
    Grid grid;
    int nozzle_nx, nozzle_ny;
    double u_background, u_mf, u_inj, t_inj, rise_time, interval;
    bubbles::SliceMode mode;
    bool free_slip_front_back;
    // Windows of fluidize.check_time the steadiness criterion asks for: the A bed at U_mb keeps
    // expanding slowly, by less than the criterion in some single windows (VALIDATION.md 2h).
    int steady_windows;
};

Grid make_grid(int nx, int ny, int nz, double hx, double hy, double hz) {
    Grid g;
    g.n = {nx, ny, nz};
    g.h = {hx, hy, hz};
    return g;
}

// SPEC.md §3: B - 5 cm wide, 150 x 50 x 5 cells, nozzle 4 x 5, N2 at U_mf = 0.22 m/s, CO2 at
// 5 m/s for 0.070 s. A - 2.32 cm wide, 90 x 58 x 2 cells, nozzle 4 x 2, N2 at U_mb = 9.0e-3 m/s,
// CO2 at 0.1 m/s for 0.035 s, free-slip front and back.
const CaseDefaults case_b{"geldart-b-bubble", "geldart-b", make_grid(50, 5, 150, 1e-3, 1e-3, 1e-3),
                          4, 5, 0.22, 0.22, 5.0, 0.070, 0.3, 1e-3,
                          bubbles::SliceMode::centre_slice, false, 1};
const CaseDefaults case_a{"geldart-a-bubble", "geldart-a",
                          make_grid(58, 2, 90, 0.0232 / 58, 0.0006 / 2, 0.036 / 90), 4, 2, 9.0e-3,
                          5.9e-3, 0.1, 0.035, 0.3, 1e-3, bubbles::SliceMode::depth_average, true,
                          2};

std::vector<ParamSpec> case_params(const CaseDefaults& c) {
    std::vector<ParamSpec> p{
        real_param("gas.background_velocity", c.u_background, "m/s", 0, 100,
                   "superficial N2 velocity through the whole bottom (U_mf for B, U_mb for A)"),
        real_param("fluidize.time", 1.0, "s", 0, 100,
                   "background fluidization before the injection (fixed time, as in the paper)"),
        real_param("fluidize.check_time", 0.05, "s", 1e-5, 100,
                   "window over which the steadiness of dp and bed height is reported (0.05 s: "
                   "the windows of the criterion VALIDATION.md states and its runs used)"),
        real_param("fluidize.steady_dp", 0.003, "-", 0, 1,
                   "steadiness criterion (stage log at t0, report): |relative change of dp| over "
                   "a window of fluidize.check_time at most this"),
        real_param("fluidize.steady_height", 0.002, "-", 0, 1,
                   "steadiness criterion (stage log, report): |relative change of the bed height| "
                   "over a window at most this"),
        int_param("fluidize.steady_windows", c.steady_windows, 1, 1000,
                  "steadiness criterion (stage log, report): consecutive windows (ending at t0, "
                  "t0 - check_time, ...) that must hold"),
        int_param("nozzle.nx", c.nozzle_nx, 1, 10000, "nozzle width in bottom cells (x), centred"),
        int_param("nozzle.ny", c.nozzle_ny, 1, 10000, "nozzle depth in bottom cells (y), centred"),
        real_param("inject.velocity", c.u_inj, "m/s", 0, 1000, "CO2 injection velocity U_inj"),
        real_param("inject.duration", c.t_inj, "s", 0, 100, "injection time dt_inj"),
        real_param("rise.time", c.rise_time, "s", 0, 100,
                   "longest simulated time after the end of the injection"),
        bool_param("rise.stop_on_eruption", true,
                   "stop rise.after_eruption seconds after the main bubble (the one with the most "
                   "tracer) erupts at the surface after the end of the injection"),
        real_param("rise.after_eruption", 0.02, "s", 0, 100, "see rise.stop_on_eruption"),
        real_param("bubbles.interval", c.interval, "s", 1e-6, 100, "bubble analysis interval"),
        real_list_param("bubbles.thresholds", "0.85", "-", 0.5, 0.999,
                        "eps above which a cell is bubble; several (\"0.8,0.85,0.9\") label and "
                        "report at each, the first drives the stop on eruption"),
        choice_param("bubbles.field", bubbles::mode_name(c.mode),
                     {"centre-slice", "depth-average", "full-3d"},
                     "field the bubbles are found in: the centre slice (y = depth/2), the "
                     "depth-averaged field, or the 3-D cells (D_b from the volume)"),
        real_list_param("bubbles.cloud_fractions", "0.625,0.73", "-", 1e-3, 0.999,
                        "cloud definitions: emulsion cells next to a bubble with C > f C_b, "
                        "one cloud concentration per f"),
        real_list_param("bubbles.snapshot_times", "", "s", 0, 1000,
                        "times of the PNG snapshots (first analysis at or after each); empty: "
                        "every analysis that holds tracer, at most 200"),
        real_param("bubbles.u_mf", c.u_mf, "m/s", 0, 100,
                   "U_mf handed to the correlations of the report (SPEC.md §6)"),
        real_param("bubbles.eps_mf", 0.4, "-", 0.2, 0.9, "eps_mf of the correlations"),
    };
    auto b = fluidized::bed_params(fluidized::particle_class(c.cls), c.grid);
    p.insert(p.end(), b.begin(), b.end());
    auto s = species::species_params();
    p.insert(p.end(), s.begin(), s.end());
    auto r = run_params(0, 1e-5, 1e-3, 0.01, 0.05);
    for (auto& q : r)
        if (q.key == "run.end_time")
            q.help = "0: fluidize.time + inject.duration + rise.time; else stop there";
    p.insert(p.end(), r.begin(), r.end());
    return p;
}

// Parameters that act only from t0 on (or not on the state at all): cases that differ only in
// these share the fluidized bed at t0.
bool acts_after_t0(const std::string& key) {
    for (const char* k : {"inject.velocity", "inject.duration", "run.end_time", "prepare.cache",
                          "prepare.reuse", "prepare.checkpoint_interval",
                          "species.diffusivity_factor", "bubbles.u_mf", "bubbles.eps_mf",
                          "fluidize.check_time", "fluidize.steady_dp", "fluidize.steady_height",
                          "fluidize.steady_windows", "bubbles.snapshot_times"})
        if (key == k)
            return true;
    return key.starts_with("rise.") || key.starts_with("output.");
}

// The fluidized bed at t0 = fluidize.time, cached beside the settled beds (prepare.cache): the
// first run of a class writes it when it reaches t0, every later case with the same bed, gas and
// analysis parameters loads it and starts there. The nozzle schedule of the running case replaces
// the cached one (it is the same up to t0; it differs after). A run from the cache is
// bit-identical to one that fluidized itself (tests/scenarios checks it), as a restart is.
void cache_fluidized_bed(Simulation& sim, const CaseDefaults& c, const ParamSet& p, double t0,
                         double dt) {
    const std::string dir = fluidized::cache_dir(p);
    if (dir.empty() || !(t0 > 0))
        return;
    std::string key = fluidized::build_stamp(p) + "\n" + c.scenario + "\n";
    for (const auto& spec : p.specs())
        if (!acts_after_t0(spec.key))
            key += spec.key + "=" + p.str(spec.key) + "\n";
    const fs::path file = fs::path(dir) / fmt::format("{}-fluidized-{:016x}.ckpt", c.scenario,
                                                      fluidized::hash_text(key));
    auto make = sim.initial_state();
    sim.set_initial_state([make, file](Simulation& s) {
        if (!fs::exists(file)) {
            make(s);
            return;
        }
        World& wd = s.world();
        std::stringstream keep;
        wd.get<gas::GasBoundary>().save(keep);
        try {
            s.load_checkpoint(file.string());
        } catch (const CheckpointError& e) {
            // Only with prepare.reuse=any-build can the entry be of another layout. The load
            // has written part of the world, so it cannot fall back to fluidizing here.
            throw CheckpointError(std::string(e.what()) + "; the cached fluidized bed " +
                                  file.string() +
                                  " is of another build: delete it, or run with "
                                  "prepare.reuse=same-build");
        }
        wd.get<gas::GasBoundary>().load(keep);
        spdlog::info("prepare: fluidized bed loaded from {} (t = {:.4f} s, {} particles)",
                     file.string(), s.time(), wd.particles().size());
    });
    const std::int64_t n0 = steps_for(t0, dt);
    Simulation* sp = &sim;
    // Added last, so every other sync hook of the step has run: the state written is the state
    // the straight run continues from.
    sim.add_sync_hook([sp, file, n0](World&, std::int64_t) {
        if (sp->step_index() != n0 || fs::exists(file))
            return;
        fs::create_directories(file.parent_path());
        sp->write_checkpoint(file.string());
        spdlog::info("fluidize: fluidized bed cached as {}", file.string());
    });
}

// The nozzle schedule is in the checkpoint (the boundary state is), so a restart's --set of
// inject.velocity, inject.duration or fluidize.time would otherwise be written to params.toml and
// ignored by the run. From a checkpoint at or before t0 that has injected nothing yet the cases
// are the same up to there, so the schedule of the restart's parameters replaces the
// checkpoint's (as a run from the cached fluidized bed does); past t0, or once the checkpoint's
// own injection has begun (a later fluidize.time would inject a second time), a different
// schedule is refused.
void carry_nozzle_schedule_on_restart(Simulation& sim, const ParamSet& p, double t0, double dt) {
    auto built = std::make_shared<std::string>();
    // The parameters the inlet patches are built from (besides the grid, which a checkpoint of
    // another grid could not be loaded into).
    const std::string values = "fluidize.time = " + p.str("fluidize.time") +
                               ", inject.velocity = " + p.str("inject.velocity") +
                               ", inject.duration = " + p.str("inject.duration") +
                               ", gas.background_velocity = " + p.str("gas.background_velocity") +
                               ", nozzle.nx = " + p.str("nozzle.nx") +
                               ", nozzle.ny = " + p.str("nozzle.ny");
    sim.add_restart_hook(
        {[built](Simulation& s) {
             std::ostringstream os;
             s.world().get<gas::GasBoundary>().save(os);
             *built = os.str();
         },
         [built, values, t0, dt](Simulation& s) {
             auto& bc = s.world().get<gas::GasBoundary>();
             std::ostringstream os;
             bc.save(os);
             if (os.str() == *built)
                 return;
             double injected = 0; // tracer that has come in through the inlets [kg]
             if (s.world().has<species::TracerBudget>())
                 for (double m : s.world().get<species::TracerBudget>().injected)
                     injected += m;
             if (s.time() <= t0 + 0.5 * dt && injected == 0) {
                 std::istringstream is(*built);
                 bc.load(is);
                 spdlog::info("restart at t = {:.4f} s, not past t0 = {} s: the nozzle schedule of "
                              "this run's parameters ({}) replaces the checkpoint's",
                              s.time(), t0, values);
                 return;
             }
             const std::string why =
                 injected > 0 ? fmt::format("it is at t = {} s and has already injected {:.6e} kg "
                                            "of tracer",
                                            s.time(), injected)
                              : fmt::format("it is at t = {} s, past t0 = {} s", s.time(), t0);
             throw ConfigError("fluidize.time, inject.velocity, inject.duration, "
                               "gas.background_velocity, nozzle.nx, nozzle.ny",
                               values,
                               "the checkpoint's values: " + why +
                                   ", so its inlet schedules are kept. Another injection starts "
                                   "from a checkpoint at or before t0 that has injected nothing, "
                                   "or as a new run (which loads the cached fluidized bed)");
         }});
}

std::unique_ptr<Simulation> build_case(const CaseDefaults& c, const ParamSet& p) {
    const Grid g = fluidized::grid_from(p);
    const int nnx = int(p.integer("nozzle.nx")), nny = int(p.integer("nozzle.ny"));
    if (nnx > g.n[0])
        throw ConfigError("nozzle.nx", p.str("nozzle.nx"), "at most grid.nx = " + p.str("grid.nx"));
    if (nny > g.n[1])
        throw ConfigError("nozzle.ny", p.str("nozzle.ny"), "at most grid.ny = " + p.str("grid.ny"));
    const double u_bg = p.real("gas.background_velocity");
    const double t0 = p.real("fluidize.time"), t_inj = p.real("inject.duration");
    const std::vector<double> n2{1.0, 0.0}, co2{0.0, 1.0};

    auto bottom = fluidized::whole_face(g, gas::BoundaryFace::z_lo, gas::BoundaryType::velocity_inlet);
    bottom.name = "bottom";
    bottom.schedule = {{0.0, u_bg, n2}};
    gas::BoundaryPatch nozzle = bottom;
    nozzle.name = "nozzle";
    nozzle.a = {(g.n[0] - nnx) / 2, (g.n[0] - nnx) / 2 + nnx};
    nozzle.b = {(g.n[1] - nny) / 2, (g.n[1] - nny) / 2 + nny};
    nozzle.schedule = {{0.0, u_bg, n2},
                       {t0, p.real("inject.velocity"), co2},
                       {t0 + t_inj, u_bg, n2}};
    fluidized::CoupledOptions o;
    o.scenario = c.scenario;
    o.particle_class = c.cls;
    o.inlets = {bottom, nozzle};
    o.free_slip_front_back = c.free_slip_front_back;
    o.species = true;
    auto sim = fluidized::build_coupled(p, o);
    World& w = sim->world();
    const double t_end = t0 + t_inj + p.real("rise.time");
    if (p.real("run.end_time") <= 0)
        sim->set_end_time(t_end);
    species::add_tracer_probes(*sim);

    bubbles::BubbleAnalysisConfig cfg;
    const std::string field = p.text("bubbles.field");
    cfg.mode = field == "full-3d"         ? bubbles::SliceMode::full_3d
               : field == "depth-average" ? bubbles::SliceMode::depth_average
                                          : bubbles::SliceMode::centre_slice;
    cfg.settings.label.cloud_fractions = p.reals("bubbles.cloud_fractions");
    cfg.interval = p.real("bubbles.interval");
    cfg.settings.thresholds = p.reals("bubbles.thresholds");
    if (cfg.settings.thresholds.empty())
        throw ConfigError("bubbles.thresholds", "(empty)", "at least one value in [0.5, 0.999]");
    cfg.settings.snapshot_times = p.reals("bubbles.snapshot_times");
    const auto& set = w.get<species::SpeciesSet>();
    cfg.tracer_molar_mass = set.molar_mass[1];
    sim->schedule().add<bubbles::BubbleAnalysis<species::MassFraction<1>>>(cfg);
    bubbles::AnalysisMeta meta;
    meta.u_mf = p.real("bubbles.u_mf");
    meta.diffusivity = set.diffusivity[1];
    meta.eps_mf = p.real("bubbles.eps_mf");
    meta.gravity = p.real("gravity");
    bubbles::install_bubble_output(*sim, cfg, meta);
    // The probes and the stop on eruption follow the first threshold (the others are reported).
    const double thr0 = cfg.settings.thresholds.front();
    sim->add_probe({"bubbles [-]", [thr0](World& wd) {
                        const auto& r = wd.get<bubbles::BubbleRecords>();
                        for (auto it = r.steps.rbegin(); it != r.steps.rend(); ++it)
                            if (it->threshold == thr0)
                                return double(it->bubbles);
                        return 0.0;
                    }});
    sim->add_probe({"bubble_d_b_max [m]", [thr0](World& wd) {
                        const auto& r = wd.get<bubbles::BubbleRecords>();
                        if (r.steps.empty())
                            return 0.0;
                        const double t_last = r.steps.back().time;
                        double d = 0;
                        for (auto it = r.records.rbegin();
                             it != r.records.rend() && it->time == t_last; ++it)
                            if (it->threshold == thr0)
                                d = std::max(d, it->d_b);
                        return d;
                    }});

    // Stage log and the stop after eruption (sync point, after the analysis of the step).
    // The steadiness criterion's samples: dp and bed height at t0 - k check, k = 0 .. windows,
    // taken by the run that was running then (a run started later has not measured them).
    const fluidized::SteadyCriterion crit{p.real("fluidize.steady_dp"),
                                          p.real("fluidize.steady_height"),
                                          int(p.integer("fluidize.steady_windows"))};
    struct StageState {
        bool started = false, fluidized = false, injected = false;
        double stop_at = -1;
        std::vector<double> dp, h; // at t0 - k check; NaN until measured
        std::size_t events_seen = 0; // bubble events already checked for the main eruption
    };
    auto st = std::make_shared<StageState>();
    st->dp.assign(std::size_t(crit.windows) + 1, std::numeric_limits<double>::quiet_NaN());
    st->h = st->dp;
    Simulation* s = sim.get();
    const double check = std::min(p.real("fluidize.check_time"), t0);
    const bool stop_on = p.flag("rise.stop_on_eruption");
    const double after = p.real("rise.after_eruption");
    const double dt = p.real("run.dt");
    sim->add_sync_hook([s, st, t0, t_inj, check, crit, stop_on, after, dt, thr0](World& wd,
                                                                                 std::int64_t) {
        const double t = s->time();
        if (!st->started) { // the first step of this process: a fresh run, a restart or the cache
            st->started = true;
            const double t_start = t - dt;
            st->fluidized = t_start >= t0 - 0.5 * dt; // logged by the run that reached t0
            st->injected = t_start >= t0 + t_inj - 0.5 * dt;
        }
        if (!st->fluidized && t0 > 0 && check > 0) {
            // The window ends t0 - k check this step is at (within half a step), if any.
            const double k = std::round((t0 - t) / check);
            if (k >= 0 && k < double(st->dp.size()) && std::abs(t0 - k * check - t) <= 0.5 * dt) {
                st->dp[std::size_t(k)] = fluidized::bed_pressure_drop(wd);
                st->h[std::size_t(k)] = bed_stats(wd).height;
            }
        }
        if (!st->fluidized && t >= t0 - 0.5 * dt) {
            st->fluidized = true;
            const double dp = fluidized::bed_pressure_drop(wd), h = bed_stats(wd).height,
                         wa = fluidized::bed_weight_per_area(wd);
            // The windows (t0 - k check, t0 - (k - 1) check], newest first, as the report has
            // them; none measured when the run started after t0 - check (restart, cache).
            std::string change = "change: not measured (this run started after t0 - "
                                 "fluidize.check_time)";
            // Whether each holds: all of them measured, or no verdict.
            const std::size_t nw = st->dp.size() - 1;
            std::vector<char> hold(nw, 0);
            bool measured = true;
            for (std::size_t k = 1; k <= nw; ++k) {
                const double dp_a = st->dp[k], h_a = st->h[k];
                const double dp_b = st->dp[k - 1], h_b = st->h[k - 1];
                measured = std::isfinite(dp_a) && std::isfinite(dp_b);
                if (!measured)
                    break;
                const double dp_change = fluidized::dp_change(dp_a, dp_b, wa);
                const double h_change = (h_b - h_a) / h_a;
                hold[k - 1] = fluidized::holds(dp_change, h_change, crit) ? 1 : 0;
                if (k == 1)
                    change = fmt::format("change over the last {:.4f} s: dp {}, height {:+.2f} %",
                                         check,
                                         std::isfinite(dp_change)
                                             ? fmt::format("{:+.2f} %", 100 * dp_change)
                                             : std::string("n/a (below W/A / 2 at its start)"),
                                         100 * h_change);
            }
            // Counted oldest first, as the report counts every window of the series.
            fluidized::SteadyRun run(crit);
            for (std::size_t k = nw; measured && k >= 1; --k)
                run.add(hold[k - 1] != 0);
            const bool steady = run.steady();
            const std::string rule =
                fmt::format("dp within {:.2f} %, height within {:.2f} % over {} window(s) of "
                            "{:.4f} s",
                            100 * crit.dp, 100 * crit.height, crit.windows, check);
            const std::string verdict =
                !measured ? "steadiness criterion (" + rule + "): not measured by this run"
                : steady  ? "steady by the criterion (" + rule + ")"
                          : "NOT steady by the criterion (" + rule +
                                "): injected at the fixed fluidize.time all the same (the "
                                "report lists the windows)";
            const std::string line = fmt::format(
                "fluidize: t = {:.4f} s | dp {:.2f} Pa (W/A {:.2f} Pa) | bed height {:.5f} m | "
                "{} | {} | inject: nozzle to CO2",
                t, dp, wa, h, change, verdict);
            if (measured && !steady)
                spdlog::warn("{}", line);
            else
                spdlog::info("{}", line);
        }
        if (!st->injected && t >= t0 + t_inj - 0.5 * dt) {
            st->injected = true;
            spdlog::info("inject: t = {:.4f} s, nozzle back to N2 | rise", t);
        }
        if (!stop_on || !st->injected)
            return;
        // The eruption that ends the rise is the main bubble's: the one with the most tracer at
        // its last analysis before the eruption. At U_mf small voids at the surface "erupt" all
        // the time (87 events in the 5 cm bed's first 0.09 s), and the nozzle's jet can break
        // through during the injection, so neither counts.
        const auto& rec = wd.get<bubbles::BubbleRecords>();
        for (; st->stop_at < 0 && st->events_seen < rec.events.size(); ++st->events_seen) {
            const auto& e = rec.events[st->events_seen];
            if (e.kind != "erupted" || e.time <= t0 + t_inj || e.threshold != thr0)
                continue;
            double t_last = -1, content = 0;
            for (const auto& r : rec.records)
                if (r.threshold == thr0 && r.id == e.id && r.time <= e.time && r.time > t_last) {
                    t_last = r.time;
                    content = r.content;
                }
            double most = 0;
            for (const auto& r : rec.records)
                if (r.threshold == thr0 && r.time == t_last)
                    most = std::max(most, r.content);
            if (t_last < 0 || !(content > 0) || content < most)
                continue;
            st->stop_at = e.time + after;
            spdlog::info("rise: the main bubble ({}, {:.3e} mol of tracer) erupted at t = {:.4f} "
                         "s; stopping at {:.4f} s",
                         e.id, content, e.time, st->stop_at);
        }
        if (st->stop_at >= 0 && t >= st->stop_at - 0.5 * dt)
            s->request_stop();
    });
    sim->add_finish_hook([](Simulation& sm, const std::string& dir) {
        World& wd = sm.world();
        const auto& b = wd.get<species::TracerBudget>();
        const double inside = species::tracer_inside(wd, 1);
        spdlog::info("tracer: injected {:.6e} kg | inside {:.6e} kg | out {:.6e} kg | balance "
                     "{:.3e} | gas mass balance {:.3e} | largest overlap/d_p {:.4f}",
                     b.injected[0], inside, b.out[0],
                     (b.initial[0] + b.injected[0] - inside - b.out[0]) /
                         std::max(b.initial[0] + b.injected[0], 1e-300),
                     fluidized::gas_mass_balance(wd), fluidized::max_overlap_ratio(wd));
        if (!dir.empty())
            spdlog::info("analyse: bubble files written to {} (`fluidbed run` ends with the "
                         "report; `fluidbed report {}` remakes it)",
                         dir, dir);
    });
    cache_fluidized_bed(*sim, c, p, t0, dt);
    carry_nozzle_schedule_on_restart(*sim, p, t0, dt);
    return sim;
}

// Presets that are NOT the study: smoke (tests) and quick (a first look).
std::map<std::string, std::vector<std::string>> b_presets() {
    return {
        // 8 x 2 x 30 cells of 1 mm, 1100 particles (bed ~1 cm), nozzle 2 x 2 cells, 10 ms of
        // fluidization, 4 ms of CO2 at 3 m/s (a bubble of ~3 mm), 15 ms rise.
        {"smoke",
         {"grid.nx=8", "grid.ny=2", "grid.nz=30", "particles.count=1100", "nozzle.nx=2",
          "nozzle.ny=2", "prepare.max_time=0.03", "prepare.min_time=0.01", "fluidize.time=0.01",
          "fluidize.check_time=0.005", "inject.velocity=3", "inject.duration=0.004",
          "rise.time=0.015", "rise.stop_on_eruption=false", "output.interval=1e-3",
          "output.vtk_interval=0", "output.checkpoint_interval=0"}},
        // 2 cm wide (20 cells), 0.5 cm deep, 8 cm high domain; 27 000 particles (bed ~3 cm
        // instead of ~4 cm); 0.1 s fluidization instead of 1 s. The pulse is scaled to the
        // narrower bed: the study's nozzle at 2 m/s for 0.02 s, so that the nozzle flow per bed
        // cross-section is the study's (5 m/s x 20 mm^2 over 5 cm x 0.5 cm) and the bubble
        // (~1 cm) detaches and rises. At the study's pulse (5 m/s for 0.07 s) this bed is lifted
        // as a plug and there is no bubble to analyse (VALIDATION.md 2a).
        {"quick",
         {"grid.nx=20", "grid.nz=80", "particles.count=27000", "prepare.max_time=0.25",
          "fluidize.time=0.1", "fluidize.check_time=0.05", "inject.velocity=2",
          "inject.duration=0.02", "rise.time=0.15", "output.interval=2e-3",
          "output.vtk_interval=0.01"}},
    };
}

std::map<std::string, std::vector<std::string>> a_presets() {
    return {
        // 6 x 2 x 12 cells (2.4 x 0.6 x 4.8 mm), 2000 particles (bed ~1.4 mm), 5 ms each stage.
        {"smoke",
         {"grid.nx=6", "grid.nz=12", "particles.count=2000", "prepare.max_time=0.02",
          "prepare.min_time=0.005", "fluidize.time=0.005", "fluidize.check_time=0.002",
          "inject.duration=0.005", "rise.time=0.005", "rise.stop_on_eruption=false",
          "output.interval=1e-3", "output.vtk_interval=0", "output.checkpoint_interval=0"}},
        // 6 mm wide (15 cells), 1.2 cm high domain, 30 000 particles (bed ~5 mm instead of
        // ~1.5 cm), 0.1 s fluidization.
        {"quick",
         {"grid.nx=15", "grid.nz=30", "particles.count=30000", "prepare.max_time=0.1",
          "fluidize.time=0.1", "rise.time=0.1", "output.interval=2e-3",
          "output.vtk_interval=0.01"}},
    };
}

const char* const case_splitting =
    "porosity_map -> gas_step -> species_transport -> mixture_properties -> gas_to_cells -> "
    "particles x N (verlet_kick_drift -> dem_neighbor_search -> {dem_contacts | "
    "drag_forces} -> verlet_kick -> dem_overlap_guard -> particle_guard) -> "
    "bubble_analysis; sync: sort, gas mass budget, stages";

} // namespace

Scenario geldart_b_bubble_scenario() {
    return Scenario{
        "geldart-b-bubble",
        "single CO2 bubble in a Geldart B bed at U_mf (SPEC.md §3): rise, D_b, C_b, K_be; 6 cm "
        "case: --set grid.nx=60 inject.velocity=6 inject.duration=0.075",
        case_splitting,
        [] { return case_params(case_b); },
        b_presets(),
        [](const ParamSet& p) { return build_case(case_b, p); },
    };
}

Scenario geldart_a_bubble_scenario() {
    return Scenario{
        "geldart-a-bubble",
        "single CO2 bubble in a Geldart A bed at U_mb (SPEC.md §3); cases: inject.velocity 0.1 "
        "or 0.2 (inject.duration 0.036), species.diffusivity_factor 1 or 3",
        case_splitting,
        [] { return case_params(case_a); },
        a_presets(),
        [](const ParamSet& p) { return build_case(case_a, p); },
    };
}

} // namespace fb
