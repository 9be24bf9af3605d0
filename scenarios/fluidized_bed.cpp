#include "scenarios/fluidized_bed.hpp"

#include "components/coupling_fields.hpp"
#include "components/dem_fields.hpp"
#include "components/gas_fields.hpp"
#include "components/particle_fields.hpp"
#include "components/world_params.hpp"
#include "engine/checkpoint.hpp"
#include "engine/errors.hpp"
#include "engine/parallel.hpp"
#include "scenarios/scenario.hpp"
#include "scenarios/settle_bed.hpp"
#include "systems/coupling/coupling.hpp"
#include "systems/dem/contact_laws.hpp"
#include "systems/dem/dem_step.hpp"
#include "systems/dem/safety.hpp"
#include "systems/dem/setup.hpp"
#include "systems/gas/gas_step.hpp"
#include "systems/health/particle_guard.hpp"
#include "systems/integration/velocity_verlet.hpp"
#include "systems/species/species_setup.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <numbers>
#include <sstream>

namespace fb::fluidized {

namespace fs = std::filesystem;

namespace {
// SPEC.md §3 (Table 3 of Tan et al. 2017); the same values as settle-bed's class table.
const ParticleClass geldart_b{"geldart-b", 5e-4, 5e-5, 4e-4, 6e-4, 2525, 0.97, 0.33, 0.1,
                              3500,        1000, 72500, 0.04, 0.005};
const ParticleClass geldart_a{"geldart-a", 1e-4, 0, 1e-4, 1e-4, 1500, 0.95, 0.95, 0.3,
                              28,          8,    279000, 0.0232, 0.0006};

constexpr double molar_mass_n2 = 0.0280134; // [kg/mol]
constexpr double viscosity_n2 = 1.76e-5;    // at 293 K [Pa s]

std::uint64_t fnv1a(const std::string& s) {
    std::uint64_t h = 1469598103934665603ull;
    for (unsigned char c : s) {
        h ^= c;
        h *= 1099511628211ull;
    }
    return h;
}

std::size_t bed_count(const ParamSet& p, const ParticleClass& c, const Grid& g) {
    const auto n = p.integer("particles.count");
    if (n > 0)
        return static_cast<std::size_t>(n);
    // Keep the bed height of the reference bed: count scales with the cross-section.
    return static_cast<std::size_t>(std::llround(double(c.count) * (g.n[0] * g.h[0]) *
                                                 (g.n[1] * g.h[1]) / (c.ref_width * c.ref_depth)));
}

// Whether the prepare stage settles the poured bed with mu_f = 0: prepare.friction =
// frictionless, or auto for the Geldart-A class (its friction-settled bed is far looser than the
// paper's, whose U_mf is Ergun's at eps_mf = 0.40; VALIDATION.md 1c, 1d).
bool settles_frictionless(const ParamSet& p, const ParticleClass& c) {
    const std::string f = p.text("prepare.friction");
    return f == "frictionless" || (f == "auto" && c.name == "geldart-a");
}

} // namespace

ParamSet settle_params(const ParamSet& p, const ParticleClass& c, const Grid& g) {
    const Scenario& settle = find_scenario("settle-bed");
    const double dt_p = p.real("run.dt") / double(p.integer("coupling.substeps"));
    auto real = [](double v) {
        char b[40];
        std::snprintf(b, sizeof b, "%.17g", v);
        return std::string(b);
    };
    ParamSources src;
    src.sets = {"class=" + c.name,
                "particles.count=" + std::to_string(bed_count(p, c, g)),
                "box.width=" + real(g.n[0] * g.h[0]),
                "box.depth=" + real(g.n[1] * g.h[1]),
                "box.height=" + real(g.n[2] * g.h[2]),
                "gravity=" + real(p.real("gravity")),
                "bed.seed=" + std::to_string(p.integer("bed.seed")),
                "dem.skin=" + real(p.real("dem.skin")),
                "dem.overlap_limit=" + real(p.real("dem.overlap_limit")),
                "run.dt=" + real(dt_p),
                "run.end_time=" + real(p.real("prepare.max_time")),
                "settle.min_time=" + real(p.real("prepare.min_time")),
                "settle.ke_ratio=" + real(p.real("prepare.ke_ratio")),
                "output.interval=0",
                "output.checkpoint_interval=0"};
    const std::string cls = c.name == "geldart-a" ? "geldart_a." : "geldart_b.";
    // Both only when not the default, so that the default bed's cache key is the one it always
    // had.
    if (const double k = p.real("dem.stiffness_scale"); k != 1) {
        src.sets.push_back(cls + "k_n=" + real(c.k_n * k));
        src.sets.push_back(cls + "k_t=" + real(c.k_t * k));
    }
    if (settles_frictionless(p, c))
        src.sets.push_back(cls + "mu_f=0");
    return resolve_params(settle, src);
}

namespace {

// prepare: a settle-bed run of the same particles in the same box, or its cached checkpoint.
void prepare_bed(World& w, const ParamSet& p, const ParticleClass& c, const Grid& g) {
    const Scenario& settle = find_scenario("settle-bed");
    const ParamSet sp = settle_params(p, c, g);
    auto sim = settle.build(sp);
    const std::string cache = cache_dir(p);
    fs::path file;
    if (!cache.empty()) {
        char key[32];
        std::snprintf(key, sizeof key, "%016llx",
                      static_cast<unsigned long long>(fnv1a(build_stamp(p) + sp.to_toml())));
        file = fs::path(cache) / (c.name + "-" + key + ".ckpt");
    }
    bool loaded = false;
    if (!file.empty() && fs::exists(file)) {
        try {
            sim->load_checkpoint(file.string());
            loaded = true;
            spdlog::info("prepare: settled bed loaded from {} ({} particles)", file.string(),
                         sim->world().particles().size());
        } catch (const CheckpointError& e) {
            // Only with prepare.reuse=any-build can a cached bed be of another layout.
            spdlog::warn("prepare: the cached bed {} cannot be read by this build ({}); "
                         "settling anew, and the cache entry is replaced",
                         file.string(), e.what());
            sim = settle.build(sp);
        }
    }
    if (!loaded) {
        // A large bed settles for an hour: its progress is kept beside the cache entry, so an
        // interrupted or killed prepare continues where it was. Restarts are bit-exact, so the
        // cached bed is the one a straight settle gives.
        RunOptions opt;
        opt.progress_seconds = 30; // a large bed settles for minutes: show that it is moving
        const fs::path partial = file.empty() ? fs::path{} : fs::path(file.string() + ".partial");
        if (!partial.empty()) {
            fs::create_directories(partial.parent_path());
            opt.resume_file = partial.string();
            opt.resume_interval = p.real("prepare.checkpoint_interval");
        }
        if (!partial.empty() && fs::exists(partial)) {
            try {
                sim->load_checkpoint(partial.string());
                spdlog::info("prepare: continuing the settling of {} particles from t = {:.4f} s "
                             "({})",
                             sim->world().particles().size(), sim->time(), partial.string());
            } catch (const CheckpointError& e) {
                spdlog::warn("prepare: the unfinished settling {} cannot be read ({}); settling "
                             "anew",
                             partial.string(), e.what());
                sim = settle.build(sp);
            }
        }
        if (sim->time() == 0)
            spdlog::info("prepare: settling {} particles without gas, at most {} s of simulated "
                         "time (earlier when at rest){}",
                         sim->world().particles().size(), p.real("prepare.max_time"),
                         file.empty() ? "" : "; cached for the next run as " + file.string());
        if (sim->run(opt) == RunStatus::interrupted)
            throw Interrupted(partial.empty()
                                  ? "interrupted while settling the bed (prepare): nothing was "
                                    "cached (prepare.cache=none); run again to start over"
                                  : fmt::format("interrupted while settling the bed (prepare) "
                                                "at t = {:.4f} s; run the same command again "
                                                "to continue from {}",
                                                sim->time(), partial.string()));
        const BedStats b = bed_stats(sim->world());
        spdlog::info("prepare: bed of {} particles after {:.4f} s of settling: height {:.5f} m, porosity "
                     "{:.4f}, kinetic energy per particle {:.3e} J (translation {:.3e} J)",
                     sim->world().particles().size(), sim->time(), b.height, b.porosity,
                     b.ke_per_particle, b.ke_translation);
        // The settling ends at rest or at prepare.max_time; say which, since a bed still moving
        // (its top still falling: a higher porosity than its core) is what the next stage gets.
        const double ke_rest = rest_kinetic_energy(p.real("prepare.ke_ratio"), c.density,
                                                   c.d_mean, p.real("gravity"));
        if (!(b.ke_rest_measure < ke_rest))
            spdlog::warn("prepare: the bed is not at rest at prepare.max_time = {} s (kinetic "
                         "energy per particle {:.3e} J{}, at rest below {:.3e} J = "
                         "prepare.ke_ratio x m g d): it is used as it is; raise "
                         "prepare.max_time for a bed at rest",
                         p.real("prepare.max_time"), b.ke_rest_measure,
                         friction_acts(sim->world()) ? "" : " of translation (settled without friction)",
                         ke_rest);
        if (!file.empty()) {
            fs::create_directories(file.parent_path());
            sim->write_checkpoint(file.string());
            spdlog::info("prepare: settled bed cached as {}", file.string());
            fs::remove(partial);
        }
    }
    copy_particle_state(sim->world(), w);
}

template <class Law>
Schedule particle_schedule(World& w, const dem::MaterialTable& mt, const drag::DragModel& drag,
                           int drag_interval, coupling::MappingScheme scheme) {
    using F = ForceSum<particle::ContactLoad, particle::DragForce, particle::PressureForce>;
    using T = TorqueSum<particle::ContactLoad>;
    Schedule inner(w, "particles");
    dem::add_dem_step<Law, F, T>(inner, mt,
                                 [&](Schedule& s) { s.add<coupling::DragForces>(drag, drag_interval, scheme); });
    inner.add<ParticleGuard>(100);
    return inner;
}

double row_mean(const Grid& g, const double* f, int k) {
    double s = 0;
    for (int j = 0; j < g.n[1]; ++j)
        for (int i = 0; i < g.n[0]; ++i)
            s += f[g.cell(i, j, k)];
    return s / double(g.n[0] * g.n[1]);
}
} // namespace

std::string cache_dir(const ParamSet& p) {
    const std::string v = p.text("prepare.cache");
    if (v == "none" || v.empty())
        return {};
    if (v != "auto")
        return v;
    auto env = [](const char* k) {
        const char* e = std::getenv(k);
        return std::string(e ? e : "");
    };
    if (!env("FLUIDBED_CACHE").empty())
        return env("FLUIDBED_CACHE");
    if (!env("XDG_CACHE_HOME").empty())
        return (fs::path(env("XDG_CACHE_HOME")) / "fluidbed").string();
    if (!env("HOME").empty())
        return (fs::path(env("HOME")) / ".cache" / "fluidbed").string();
    return {};
}

std::uint64_t hash_text(const std::string& s) { return fnv1a(s); }

std::string build_stamp(const ParamSet& p) {
    // prepare.reuse=any-build: the checkpoint format only; a cached bed of another layout is
    // refused at load (CheckpointError) and prepared anew.
    if (p.text("prepare.reuse") == "any-build")
        return "any-build, checkpoint format " + std::to_string(checkpoint_format_version);
    // The program's own bytes: a bed prepared by another build (another DEM or gas code, or a
    // changed checkpoint layout) is never reused. Read once per process (a few MB).
    static const std::string stamp = [] {
        std::ifstream in("/proc/self/exe", std::ios::binary);
        std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        char b[32];
        std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(fnv1a(bytes)));
        return std::string(b);
    }();
    return stamp;
}

const ParticleClass& particle_class(const std::string& name) {
    if (name == geldart_b.name)
        return geldart_b;
    if (name == geldart_a.name)
        return geldart_a;
    throw ConfigError("class", name, "one of {geldart-b, geldart-a}");
}

std::vector<ParamSpec> bed_params(const ParticleClass& cls, const Grid& g) {
    std::vector<ParamSpec> p{
        int_param("grid.nx", g.n[0], 1, 10000, "cells across the bed width (x)"),
        int_param("grid.ny", g.n[1], 1, 10000, "cells across the depth (y)"),
        int_param("grid.nz", g.n[2], 1, 10000, "cells in height (z); the domain is the grid"),
        real_param("grid.hx", g.h[0], "m", 1e-6, 1, "cell size in x"),
        real_param("grid.hy", g.h[1], "m", 1e-6, 1, "cell size in y"),
        real_param("grid.hz", g.h[2], "m", 1e-6, 1, "cell size in z"),
        int_param("particles.count", 0, 0, 100'000'000,
                  "particles; 0: " + std::to_string(cls.count) + " x (width x depth) / (" +
                      std::to_string(cls.ref_width) + " m x " + std::to_string(cls.ref_depth) +
                      " m), which keeps the bed height of the study"),
        int_param("bed.seed", 1, 0, 1'000'000'000, "seed of sizes, placement and velocities"),
        real_param("gravity", 9.81, "m/s^2", 0, 100, "gravitational acceleration, along -z"),
        real_param("prepare.max_time", 0.3, "s", 1e-4, 100,
                   "longest DEM-only settling of the poured bed (stops earlier at rest)"),
        real_param("prepare.min_time", 0.03, "s", 0, 100, "no rest check before this time"),
        real_param("prepare.ke_ratio", 1e-6, "-", 0, 1,
                   "at rest when kinetic energy per particle < ke_ratio x m g d"),
        choice_param("prepare.friction", "auto", {"auto", "class", "frictionless"},
                     "Coulomb friction while the poured bed settles. class: the class's mu_f "
                     "(SPEC.md §3); frictionless: mu_f = 0 (particles and walls) while settling "
                     "only, which packs the bed denser (the usual DEM way to a packing near "
                     "random close packing); auto: frictionless for geldart-a (with mu_f = 0.3 "
                     "it settles to porosity 0.45 and U_mf +42 %; without, 0.39 and -2.5 %: "
                     "VALIDATION.md 1c, 1d), class for geldart-b (0.397 with its mu_f = 0.1). "
                     "The coupled stages always use the class's mu_f"),
        text_param("prepare.cache", "auto",
                   "folder of prepared-bed checkpoints (settled; fluidized for the bubble cases) "
                   "keyed by a hash of the parameters that make them: reused when present, "
                   "written when not. auto: $FLUIDBED_CACHE, else $XDG_CACHE_HOME/fluidbed, else "
                   "~/.cache/fluidbed; none: prepare every time"),
        real_param("prepare.checkpoint_interval", 0.01, "s", 1e-5, 100,
                   "simulated time between checkpoints of an unfinished settling (kept beside the "
                   "cache entry as <entry>.partial; the next run continues from it; it is also "
                   "written on Ctrl-C)"),
        choice_param("prepare.reuse", "same-build", {"same-build", "any-build"},
                     "which builds may reuse a cached bed. same-build: only the executable that "
                     "made it (its hash is in the key). any-build: any build that can read the "
                     "checkpoint. Use it to keep an expensive bed across rebuilds that do not "
                     "change how a bed is settled or fluidized; that judgement is yours"),
        real_param("dem.skin", 0.2, "-", 0.01, 2, "Verlet skin as a multiple of d_max"),
        int_param("dem.sort_interval", 200, 0, 100'000'000,
                  "gas steps between spatial sorts of the particles (0: never)"),
        real_param("dem.overlap_limit", 0.05, "-", 1e-4, 0.5,
                   "stop with a PhysicsError when overlap / d_p exceeds this"),
        choice_param("dem.front_back_walls", "auto", {"auto", "friction", "frictionless"},
                     "particle contacts with the front and back walls (y) in the coupled stages. "
                     "friction: the class's mu_f, as every wall; frictionless: mu_f = 0 there, "
                     "the particle counterpart of free-slip gas walls; auto: as the gas walls "
                     "there, frictionless where the scene's gas has free-slip front and back "
                     "walls (the Geldart-A bubble cases, SPEC.md §3), friction elsewhere. A bed "
                     "6 particles deep (Geldart A) with friction there is held by it at U_mb "
                     "(dp 1.58 W/A, not fluidized; VALIDATION.md 2d)"),
        real_param("dem.stiffness_scale", 1, "-", 1e-4, 100,
                   "factor on the class's spring stiffnesses k_n and k_t (restitution and friction "
                   "kept). Below 1 it is the soft-particle approximation: the collision time grows "
                   "as scale^-1/2, so the particle step may grow by as much; the error it costs is "
                   "in bench/README.md. The settled bed is made with the same springs"),
        choice_param("coupling.drag", "gidaspow", drag::drag_model_names(),
                     "drag law (gidaspow: Ergun below eps 0.8, Wen-Yu above, SPEC.md §2)"),
        choice_param("coupling.mapping", "trilinear", coupling::mapping_scheme_names(),
                     "particle <-> cell weights of the porosity, the gas seen by a particle and "
                     "the drag reaction (trilinear: on the cell centres, continuous in x; "
                     "centroid: the cell holding the particle's centre, eps jumps at faces)"),
        int_param("coupling.drag_interval", 1, 1, 1000,
                  "particle sub-steps between drag evaluations; between them each particle keeps "
                  "its drag coefficient, gas velocity and pressure force and only its slip is "
                  "renewed (1: every sub-step; coupling.substeps: once per gas step)"),
        int_param("coupling.substeps", 10, 1, 1000,
                  "particle steps per gas step (particle step = run.dt / substeps)"),
        real_param("gas.outlet_pressure", 101325, "Pa", 1e3, 1e7, "pressure at the top outlet"),
        real_param("gas.tolerance", 1e-10, "-", 1e-16, 1e-2, "pressure solve tolerance"),
        real_param("gas.max_courant", 1.0, "-", 1e-3, 1.0,
                   "stop when a gas face Courant number (with the implicit drag's damping) exceeds this; "
                   "1 is where the explicit van Leer convection can no longer stay bounded"),
    };
    return p;
}

Grid grid_from(const ParamSet& p) {
    Grid g;
    g.n = {int(p.integer("grid.nx")), int(p.integer("grid.ny")), int(p.integer("grid.nz"))};
    g.h = {p.real("grid.hx"), p.real("grid.hy"), p.real("grid.hz")};
    return g;
}

gas::BoundaryPatch whole_face(const Grid& g, gas::BoundaryFace f, gas::BoundaryType t) {
    return gas::whole_face_patch(g.n, f, t);
}

std::size_t copy_particle_state(World& from, World& to) {
    EntitySet& a = from.particles();
    EntitySet& b = to.particles();
    b.resize(a.size());
    std::map<std::string, ColumnBase*, std::less<>> target;
    b.for_each_column([&](ColumnBase& c) { target.emplace(std::string(c.name()), &c); });
    std::size_t copied = 0;
    a.for_each_column([&](ColumnBase& c) {
        auto it = target.find(c.name());
        if (it == target.end() || it->second->rank() != c.rank() ||
            it->second->value_bytes() != c.value_bytes())
            return;
        std::vector<char> comp(a.size() * c.value_bytes());
        for (int r = 0; r < c.rank(); ++r) {
            c.copy_out(r, comp.data());
            it->second->copy_in(r, comp.data());
        }
        ++copied;
    });
    if (from.has<dem::ContactHistory>() && to.has<dem::ContactHistory>()) {
        std::stringstream s;
        from.get<dem::ContactHistory>().save(s);
        to.get<dem::ContactHistory>().load(s);
    }
    if (to.has<dem::NeighborList>())
        to.get<dem::NeighborList>().valid = false;
    return copied;
}

void map_bed_and_sync_gas(World& w, coupling::MappingScheme scheme, const std::string& stage) {
    auto x = w.particles().cspan<particle::Position>();
    auto sf = w.span<coupling::SolidDragForce>();
    const coupling::MappingInput in{{x.comp(0), x.comp(1), x.comp(2)},
                                    w.particles().cspan<particle::Diameter>().comp(0),
                                    {nullptr, nullptr, nullptr},
                                    nullptr,
                                    x.size(),
                                    scheme};
    const coupling::MappingOutput out{w.span<gas::VolumeFraction>().comp(0),
                                      {sf.comp(0), sf.comp(1), sf.comp(2)},
                                      w.span<coupling::SolidDragCoef>().comp(0)};
    if (!coupling::map_particles_to_cells(w.get<Grid>(), in, out, w.get<coupling::PorosityLimits>()))
        throw PhysicsError(0, stage, "eps_g", "the bed is over-packed (porosity clamp failed)");
    gas::sync_gas_state(w);
}

double bed_pressure_drop(World& w) {
    const Grid& g = w.get<Grid>();
    const double H = bed_stats(w).height;
    const int k_top = std::min(g.n[2] - 1, static_cast<int>(H / g.h[2]) + 2);
    auto p = w.cells().cspan<gas::Pressure>();
    auto rho = w.cells().cspan<gas::Density>();
    const double* pc = &p[0];
    const double* rc = &rho[0];
    const double g_z = -w.get<Gravity>().g[2];
    // grad P = rho g - S_p / eps: the gas's own weight is taken out, the rest is the bed's.
    double rho_mean = 0;
    for (int k = 0; k <= k_top; ++k)
        rho_mean += row_mean(g, rc, k);
    rho_mean /= double(k_top + 1);
    // The bottom row's centre is h/2 above the floor: extrapolate linearly to the floor, or the
    // bed below it (a tenth of a shallow bed) would be missed.
    const double p_floor = g.n[2] > 1 ? 1.5 * row_mean(g, pc, 0) - 0.5 * row_mean(g, pc, 1)
                                      : row_mean(g, pc, 0);
    return p_floor - row_mean(g, pc, k_top) - rho_mean * g_z * (k_top + 0.5) * g.h[2];
}

double bed_weight_per_area(World& w) {
    auto m = w.particles().cspan<particle::Mass>();
    auto d = w.particles().cspan<particle::Diameter>();
    const Grid& g = w.get<Grid>();
    auto rho = w.cells().cspan<gas::Density>();
    const double rho_g = g.cells() ? rho[g.cells() - 1] : 0.0; // top cell: outlet gas
    double W = 0;
    for (std::size_t i = 0; i < m.size(); ++i) {
        const double V = std::numbers::pi / 6 * d[i] * d[i] * d[i];
        W += (m[i] - rho_g * V) * (-w.get<Gravity>().g[2]);
    }
    return W / (g.n[0] * g.h[0] * g.n[1] * g.h[1]);
}

double max_overlap_ratio(World& w) { return w.get<dem::OverlapRecord>().max_overlap_ratio; }

double gas_mass(World& w) {
    auto m = w.cells().cspan<gas::CellMass>();
    const double V = w.get<Grid>().volume();
    return deterministic_sum<double>(m.size(), [&](std::size_t c) { return m[c]; }) * V;
}

double gas_mass_balance(World& w) {
    const auto& b = w.get<GasMassBudget>();
    return (b.initial + b.in - b.out - gas_mass(w)) / b.initial;
}

std::unique_ptr<Simulation> build_coupled(const ParamSet& p, const CoupledOptions& o) {
    const ParticleClass& c = particle_class(o.particle_class);
    auto sim = std::make_unique<Simulation>(o.scenario, p);
    apply_run_params(*sim, p);
    World& w = sim->world();
    const Grid g = grid_from(p);
    const int sub = int(p.integer("coupling.substeps"));
    const double dt_p = p.real("run.dt") / sub;

    // Particles and DEM state.
    using namespace particle;
    w.add_fields<Id, Position, Velocity, AngularVelocity, Diameter, Mass, InvMass, InvInertia>();
    auto& dom = w.emplace<Domain>();
    dom.hi = {g.n[0] * g.h[0], g.n[1] * g.h[1], g.n[2] * g.h[2]};
    install_integrator(w, {0, 0, -p.real("gravity")});
    dem::ContactMaterial mat;
    mat.k_n = c.k_n * p.real("dem.stiffness_scale");
    mat.k_t = c.k_t * p.real("dem.stiffness_scale");
    mat.e_n = c.e_n;
    mat.e_t = c.e_t;
    mat.mu_f = c.mu_f;
    dem::DemSetup ds;
    ds.materials = dem::MaterialTable::single(mat);
    ds.walls.present = {true, true, true, true, true, false}; // open top (the gas outlet)
    const std::string fb_walls = p.str("dem.front_back_walls");
    if (fb_walls == "frictionless" || (fb_walls == "auto" && o.free_slip_front_back))
        ds.walls.frictionless[2] = ds.walls.frictionless[3] = true;
    ds.skin = p.real("dem.skin") * c.d_max;
    ds.overlap_limit = p.real("dem.overlap_limit");
    const double d_min = c.d_sigma > 0 ? c.d_min : c.d_mean;
    const double m_min = c.density * std::numbers::pi / 6 * std::pow(d_min, 3);
    try {
        dem::check_particle_step(ds.materials, m_min, dt_p, "coupling.substeps");
    } catch (const ConfigError&) {
        // Say it in the user's terms: how many sub-steps this gas step needs.
        const double t_c = dem::check_particle_step(ds.materials, m_min, 1e-300, "coupling.substeps");
        const double need = std::ceil(p.real("run.dt") / (t_c / 10) * (1 - 1e-12));
        char allowed[256];
        std::snprintf(allowed, sizeof allowed,
                      "at least %.0f with run.dt = %s s: the particle step run.dt / "
                      "coupling.substeps must be at most t_c/10 = %.4g s (collision time t_c = "
                      "%.4g s of the lightest pair)",
                      need, p.str("run.dt").c_str(), t_c / 10, t_c);
        throw ConfigError("coupling.substeps", p.str("coupling.substeps"), allowed);
    }
    dem::install(w, ds);
    coupling::setup_coupling(w);

    // Gas (N2 unless species are installed, which then set M and mu per cell).
    gas::setup_gas(w, g, p.real("gas.outlet_pressure"), molar_mass_n2, viscosity_n2);
    w.get<gas::GasParams>().tolerance = p.real("gas.tolerance");
    w.get<gas::GasParams>().max_courant = p.real("gas.max_courant");
    if (o.species) {
        auto set = species::make_species_set(species::species_config(p));
        species::install_species(w, set);
    }
    auto& bc = w.get<gas::GasBoundary>();
    bc.patches = o.inlets;
    auto outlet = whole_face(g, gas::BoundaryFace::z_hi, gas::BoundaryType::pressure_outlet);
    outlet.pressure = p.real("gas.outlet_pressure");
    bc.patches.push_back(outlet);
    if (o.free_slip_front_back) {
        bc.patches.push_back(whole_face(g, gas::BoundaryFace::y_lo, gas::BoundaryType::free_slip_wall));
        bc.patches.push_back(whole_face(g, gas::BoundaryFace::y_hi, gas::BoundaryType::free_slip_wall));
    }
    if (o.species)
        species::describe_inlet_gas(bc, w.get<species::SpeciesSet>());

    drag::DragModel law;
    try {
        law = drag::make_drag_model(p.text("coupling.drag"));
    } catch (const std::invalid_argument&) {
        throw ConfigError("coupling.drag", p.text("coupling.drag"), "one of the drag laws");
    }
    const auto contact = dem::contact_law_by_name("cundall-strack-1979", "contact.law");
    const int drag_interval = int(p.integer("coupling.drag_interval"));
    const coupling::MappingScheme scheme = coupling::mapping_scheme(p.text("coupling.mapping"));

    w.emplace<GasMassBudget>();
    // prepare: the settled bed, then the gas switched on over it. It runs on first use (run(),
    // bench, step()), not here: `graph` needs only the composition, and a restart loads the
    // state instead of making it (see Simulation::set_initial_state).
    sim->set_initial_state([p, &c, g, scheme](Simulation& s) {
        World& wd = s.world();
        prepare_bed(wd, p, c, g);
        // Gas on: porosity of the settled bed, gas at rest at the outlet pressure.
        map_bed_and_sync_gas(wd, scheme, "prepare");
        auto& budget = wd.get<GasMassBudget>();
        budget.initial = gas_mass(wd);
        budget.initialized = true;
    });

    auto& sch = sim->schedule();
    sch.add<coupling::PorosityMap>(scheme);
    sch.add<gas::GasStep>();
    if (o.species)
        species::add_species_systems(sch);
    sch.add<coupling::GasToCells>();
    std::visit(
        [&](auto tag) {
            using Law = typename decltype(tag)::type;
            sch.add_subcycle("particles",
                             particle_schedule<Law>(w, ds.materials, law, drag_interval, scheme), sub);
        },
        contact);
    sim->set_particle_updates_per_step(
        [sub](World& wd) { return double(wd.particles().size()) * sub; });

    const auto sort_every = p.integer("dem.sort_interval");
    if (sort_every > 0)
        sim->add_sync_hook([sort_every](World& wd, std::int64_t step) {
            if (step % sort_every == 0)
                dem::sort_particles(wd);
        });
    // Gas mass budget: the boundary fluxes of the step just taken (only z faces are open).
    const double dt = p.real("run.dt");
    sim->add_sync_hook([dt](World& wd, std::int64_t) {
        const Grid& gr = wd.get<Grid>();
        auto f = wd.set(EntityKind::face_z).cspan<gas::MassFluxZ>();
        const std::size_t layer = static_cast<std::size_t>(gr.n[0]) * gr.n[1];
        const std::size_t top = layer * static_cast<std::size_t>(gr.n[2]);
        double in = 0, out = 0;
        for (std::size_t q = 0; q < layer; ++q) {
            in += f[q];
            out += f[top + q];
        }
        auto& b = wd.get<GasMassBudget>();
        b.in += dt * in;
        b.out += dt * out;
    });

    sim->add_probe({"pressure_drop [Pa]", [](World& wd) { return bed_pressure_drop(wd); }});
    sim->add_probe({"bed_weight_per_area [Pa]", [](World& wd) { return bed_weight_per_area(wd); }});
    sim->add_probe({"bed_height [m]", [](World& wd) { return bed_stats(wd).height; }});
    sim->add_probe({"max_overlap_ratio_run [-]", [](World& wd) { return max_overlap_ratio(wd); }});
    sim->add_probe({"gas_mass [kg]", [](World& wd) { return gas_mass(wd); }});
    sim->add_probe({"gas_mass_balance [-]", [](World& wd) { return gas_mass_balance(wd); }});
    sim->add_probe({"cg_iterations", [](World& wd) {
                        return double(wd.get<gas::PressureSolverStats>().last_iterations);
                    }});
    // Builds triggered by displacement since the bed was made (kept by checkpoints), as
    // settle-bed reports them: a bubbling bed rebuilds far more often than a settled one, and
    // each build costs several particle steps (bench/README.md, "The neighbour list in a
    // bubbling bed").
    sim->add_probe({"neighbor_rebuilds [-]",
                    [](World& wd) { return double(wd.get<dem::NeighborList>().rebuilds); }});
    return sim;
}

} // namespace fb::fluidized
