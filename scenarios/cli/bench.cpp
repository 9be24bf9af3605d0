#include "scenarios/cli/bench.hpp"

#include "components/dem_fields.hpp"
#include "components/gas_fields.hpp"
#include "systems/coupling/drag_avx512.hpp"
#include "systems/dem/contacts_avx512.hpp"
#include "systems/gas/predictor_row.hpp"
#include "systems/species/face_row.hpp"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <tbb/info.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sys/resource.h>
#include <unistd.h>

#include "git_commit.hpp" // FB_GIT_COMMIT, generated in the build folder at every build

namespace fb {

namespace {
std::string cpu_model() {
    std::ifstream in("/proc/cpuinfo");
    std::string line;
    while (std::getline(in, line))
        if (line.rfind("model name", 0) == 0)
            return line.substr(line.find(':') + 2);
    return "unknown";
}

std::string host() {
    char b[256] = {};
    gethostname(b, sizeof b - 1);
    return b;
}

// The process's own peak: VmHWM of /proc/self/status, which exec resets. getrusage's ru_maxrss
// is kept across exec on Linux, so a bench started by a large parent (bench/scaling.py after
// tiling a 10^6-sphere bed) reported the parent's peak (266 MiB for a 10 000-particle bed).
double peak_rss_mib() {
    std::ifstream f("/proc/self/status");
    for (std::string line; std::getline(f, line);)
        if (line.rfind("VmHWM:", 0) == 0)
            return std::stod(line.substr(6)) / 1024.0; // "VmHWM:   12345 kB"
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_maxrss) / 1024.0;
}
} // namespace

int run_bench(const std::string& name, const ParamSources& src, const BenchOptions& opt) {
    const Scenario& s = find_scenario(name);
    const ParamSet p = opt.restart.empty() ? resolve_params(s, src) : restart_params(s, src, opt.restart);
    auto sim = s.build(p);
    RunOptions ro;
    ro.threads = opt.threads;
    ro.serial = opt.serial;
    ro.quiet = true;
    sim->prepare(ro);
    if (opt.restart.empty())
        sim->initialize(); // the scene's prepare stage (a settled bed, maybe cached): not timed
    else
        sim->restart_from(opt.restart);
    // Nothing looks at the state between the steps of a loop (only after its last one).
    for (std::int64_t i = 0; i < opt.warmup; ++i)
        sim->step(i + 1 == opt.warmup);
    sim->schedule().reset_timings();
    const bool gas = sim->world().has<gas::PressureSolverStats>();
    const auto cg0 = gas ? sim->world().get<gas::PressureSolverStats>() : gas::PressureSolverStats{};
    // Neighbour-list rebuilds over the timed steps (issue 3 asks for them beside the speed: in a
    // bubbling bed they, not the displacement check, are most of dem_neighbor_search).
    const bool dem = sim->world().has<dem::NeighborList>();
    const std::int64_t rebuilds0 = dem ? sim->world().get<dem::NeighborList>().rebuilds : 0;
    const double u0 = sim->particle_updates_done();
    const std::int64_t step0 = sim->step_index();
    const double time0 = sim->time();
    const auto t0 = std::chrono::steady_clock::now();
    for (std::int64_t i = 0; i < opt.steps; ++i)
        sim->step(i + 1 == opt.steps);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double updates = sim->particle_updates_done() - u0;
    const std::size_t np = sim->world().particles().size();
    const std::size_t nc = sim->world().cells().size();
    const int threads = opt.threads > 0 ? opt.threads : tbb::info::default_concurrency();

    const auto timings = sim->schedule().timings();
    // The contact, drag, gas predictor and species loops this process uses
    // (FLUIDBED_CONTACT_KERNEL, FLUIDBED_DRAG_KERNEL, FLUIDBED_GAS_KERNEL,
    // FLUIDBED_SPECIES_KERNEL; same results, other speed).
    const std::string kernel(fb::simd::kernel_name(dem::simd::contact_kernel()));
    const std::string drag_kernel(fb::simd::kernel_name(coupling::simd::drag_kernel()));
    const std::string gas_kernel(fb::simd::kernel_name(gas::gas_kernel()));
    const std::string species_kernel(fb::simd::kernel_name(species::species_kernel()));
    std::printf("scenario %s | commit %s | threads %d | particles %zu | cells %zu | %s | "
                "contact kernel %s | drag kernel %s | gas kernel %s | species kernel %s\n",
                name.c_str(), FB_GIT_COMMIT, threads, np, nc, cpu_model().c_str(), kernel.c_str(),
                drag_kernel.c_str(), gas_kernel.c_str(), species_kernel.c_str());
    std::printf("%-40s %10s %12s %12s %8s\n", "system", "calls", "total [s]", "mean [us]",
                "share");
    for (const auto& t : timings) {
        // Nested entries are already inside their parent's time: share is of the wall step.
        std::printf("%-40s %10lld %12.4f %12.2f %7.1f%%\n", t.name.c_str(),
                    static_cast<long long>(t.calls), t.total,
                    t.calls ? 1e6 * t.total / double(t.calls) : 0.0, 100.0 * t.total / wall);
    }
    if (gas) { // pressure-solve iterations per gas step over the timed steps, gas_step cost per cell
        const auto& cg = sim->world().get<gas::PressureSolverStats>();
        const auto ns = cg.solves - cg0.solves;
        double gas_s = 0;
        for (const auto& t : timings)
            gas_s += t.name == "gas_step" ? t.total : 0.0;
        std::printf("pressure CG: %.1f iterations per gas step (max %lld) | gas_step %.3f us per cell\n",
                    ns ? double(cg.total_iterations - cg0.total_iterations) / double(ns) : 0.0,
                    static_cast<long long>(cg.max_iterations), ns ? 1e6 * gas_s / double(ns * nc) : 0.0);
    }
    std::int64_t rebuilds = 0;
    double entries = 0, contacts = 0, wall_contacts = 0;
    if (dem) { // the list and contacts of the last step, per particle
        auto& w = sim->world();
        rebuilds = w.get<dem::NeighborList>().rebuilds - rebuilds0;
        const double n = np ? double(np) : 1.0;
        entries = double(w.get<dem::NeighborList>().pairs()) / n;
        if (w.has<dem::ParticleContactStats>())
            contacts = double(w.get<dem::ParticleContactStats>().contacts) / n;
        if (w.has<dem::WallContactStats>())
            wall_contacts = double(w.get<dem::WallContactStats>().contacts) / n;
        std::printf("neighbour list: %lld rebuilds in %.0f particle steps | %.2f entries, %.2f "
                    "particle contacts, %.3f wall contacts per particle (last step)\n",
                    static_cast<long long>(rebuilds), np ? updates / double(np) : 0.0, entries,
                    contacts, wall_contacts);
    }
    const double pps = updates / wall;
    const double cps = double(nc) * double(opt.steps) / wall;
    std::printf("wall %.4f s for %lld steps | particle_steps_per_s: %.4g | cells_per_s: %.4g | "
                "peak RSS %.1f MiB\n",
                wall, static_cast<long long>(opt.steps), pps, cps, peak_rss_mib());

    nlohmann::json j;
    j["scenario"] = name;
    j["commit"] = FB_GIT_COMMIT;
    j["threads"] = threads;
    j["particles"] = np;
    j["cells"] = nc;
    j["steps"] = opt.steps;
    j["warmup"] = opt.warmup;
    j["restart"] = opt.restart;
    j["start_step"] = step0; // of the timed steps
    j["start_time"] = time0;
    j["wall_s"] = wall;
    j["particle_steps_per_s"] = pps;
    j["cells_per_s"] = cps;
    j["peak_rss_mib"] = peak_rss_mib();
    j["machine"] = {{"host", host()}, {"cpu", cpu_model()}};
    j["contact_kernel"] = kernel;
    j["drag_kernel"] = drag_kernel;
    j["gas_kernel"] = gas_kernel;
    j["species_kernel"] = species_kernel;
    if (dem)
        j["neighbor_list"] = {{"rebuilds", rebuilds},
                              {"entries_per_particle", entries},
                              {"contacts_per_particle", contacts},
                              {"wall_contacts_per_particle", wall_contacts}};
    for (const auto& spec : p.specs())
        j["params"][spec.key] = p.str(spec.key);
    for (const auto& t : timings)
        j["systems"].push_back(
            {{"name", t.name}, {"calls", t.calls}, {"total_s", t.total}, {"min_s", t.min},
             {"max_s", t.max}, {"share", t.total / wall}});
    if (!opt.json.empty())
        std::ofstream(opt.json) << j.dump(2) << '\n';
    if (!opt.csv.empty()) {
        std::ofstream c(opt.csv);
        c << "system,calls,total_s,mean_s,min_s,max_s,share\n";
        for (const auto& t : timings)
            c << t.name << ',' << t.calls << ',' << t.total << ','
              << (t.calls ? t.total / double(t.calls) : 0.0) << ',' << t.min << ',' << t.max << ','
              << t.total / wall << '\n';
    }
    return 0;
}

} // namespace fb
