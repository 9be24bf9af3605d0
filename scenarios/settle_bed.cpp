// settle-bed: a soft-sphere bed poured layer by layer settles to rest under gravity (no gas).
//
// The particle side of the study (SPEC.md §2 "Particles", §3): the bed every fluidization case of
// a class starts from. Particles are placed on a loose lattice at the bottom of the box with small
// random velocities and spins (bed_builder), then fall and pack under the linear spring-dashpot
// contact model with tangential springs and Coulomb friction (Cundall & Strack 1979) against each
// other and the floor and side walls (the top is open).
//
// Rest criterion: the mean kinetic energy per particle (translation + rotation) is below
// settle.ke_ratio x m g d of the mean particle - the energy of lifting it by one diameter - at a
// check after settle.min_time; the run then stops, writes its checkpoint
// (checkpoints/latest.ckpt) and reports the packed bed height and porosity (log and bed.txt).
//
// Operator splitting, per particle step:
//   verlet_kick_drift -> dem_neighbor_search -> dem_contacts
//   -> verlet_kick -> dem_overlap_guard -> particle_guard
// and between steps (sync point) every dem.sort_interval steps the spatial sort.
#include "scenarios/settle_bed.hpp"

#include "components/dem_fields.hpp"
#include "components/particle_fields.hpp"
#include "components/world_params.hpp"
#include "engine/parallel.hpp"
#include "scenarios/bed_builder.hpp"
#include "systems/dem/contact_laws.hpp"
#include "systems/dem/dem_step.hpp"
#include "systems/dem/lammps_data.hpp"
#include "systems/dem/safety.hpp"
#include "systems/dem/setup.hpp"
#include "systems/health/particle_guard.hpp"
#include "systems/integration/velocity_verlet.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>

namespace fb {

namespace {

struct ClassDefaults {
    const char* key;
    double d_mean, d_sigma, d_min, d_max, density, e_n, e_t, mu_f, k_n, k_t;
    std::int64_t count;
    double width, depth, height;
};

// SPEC.md §3 (Table 3 of Tan et al. 2017).
constexpr ClassDefaults geldart_b{"geldart_b", 5e-4, 5e-5, 4e-4, 6e-4, 2525, 0.97, 0.33, 0.1,
                                  3500, 1000, 72500, 0.04, 0.005, 0.15};
constexpr ClassDefaults geldart_a{"geldart_a", 1e-4, 0, 1e-4, 1e-4, 1500, 0.95, 0.95, 0.3,
                                  28, 8, 279000, 0.0232, 0.0006, 0.036};

void class_params(std::vector<ParamSpec>& p, const ClassDefaults& c, const std::string& label) {
    const std::string k = std::string(c.key) + ".";
    p.push_back(real_param(k + "d_mean", c.d_mean, "m", 1e-6, 1e-1, label + ": mean diameter"));
    p.push_back(real_param(k + "d_sigma", c.d_sigma, "m", 0, 1e-1,
                           label + ": standard deviation of the Gaussian diameter (0: monodisperse)"));
    p.push_back(real_param(k + "d_min", c.d_min, "m", 1e-6, 1e-1, label + ": smallest diameter (clip)"));
    p.push_back(real_param(k + "d_max", c.d_max, "m", 1e-6, 1e-1, label + ": largest diameter (clip)"));
    p.push_back(real_param(k + "density", c.density, "kg/m^3", 1, 1e5, label + ": particle density"));
    p.push_back(real_param(k + "e_n", c.e_n, "-", 1e-3, 1, label + ": normal restitution"));
    p.push_back(real_param(k + "e_t", c.e_t, "-", 1e-3, 1, label + ": tangential restitution"));
    p.push_back(real_param(k + "mu_f", c.mu_f, "-", 0, 10, label + ": Coulomb friction coefficient"));
    p.push_back(real_param(k + "k_n", c.k_n, "N/m", 1e-6, 1e9, label + ": normal stiffness"));
    p.push_back(real_param(k + "k_t", c.k_t, "N/m", 1e-6, 1e9, label + ": tangential stiffness"));
    p.push_back(int_param(k + "count", c.count, 1, 100'000'000,
                          label + ": particles in the reference box (width x depth below)"));
    p.push_back(real_param(k + "width", c.width, "m", 1e-4, 10, label + ": reference box width (x)"));
    p.push_back(real_param(k + "depth", c.depth, "m", 1e-5, 10, label + ": reference box depth (y)"));
    p.push_back(real_param(k + "height", c.height, "m", 1e-4, 100, label + ": box height (z)"));
}

std::vector<ParamSpec> settle_bed_params() {
    std::vector<ParamSpec> p{
        choice_param("class", "geldart-b", {"geldart-b", "geldart-a"},
                     "particle class: selects the geldart_b.* or geldart_a.* values below"),
        choice_param("contact.law", "cundall-strack-1979", dem::contact_law_names(),
                     "contact law (linear spring-dashpot with tangential spring and Coulomb friction)"),
        int_param("particles.count", 0, 0, 100'000'000,
                  "number of particles; 0: the class count scaled by (width x depth) / reference, "
                  "which keeps the bed height"),
        real_param("box.width", 0, "m", 0, 10, "box width (x); 0: the class value"),
        real_param("box.depth", 0, "m", 0, 10, "box depth (y); 0: the class value"),
        real_param("box.height", 0, "m", 0, 100, "box height (z, up); 0: the class value"),
        real_param("gravity", 9.81, "m/s^2", 0, 100, "gravitational acceleration, along -z"),
        real_param("bed.speed", 0.01, "m/s", 0, 10,
                   "initial random velocity, uniform in [-speed, speed] per axis"),
        real_param("bed.spin", 0, "rad/s", 0, 1e6,
                   "initial random angular velocity per axis; 0: speed / (d_mean / 2)"),
        real_param("bed.gap", 0.05, "-", 0.001, 2, "placement lattice spacing is (1 + gap) d_max"),
        int_param("bed.seed", 1, 0, 1'000'000'000, "seed of sizes, offsets and velocities"),
        real_param("dem.skin", 0.2, "-", 0.01, 2, "Verlet skin as a multiple of d_max"),
        int_param("dem.sort_interval", 1000, 0, 100'000'000,
                  "particle steps between spatial sorts (0: never)"),
        real_param("dem.overlap_limit", 0.05, "-", 1e-4, 0.5,
                   "stop with a PhysicsError when overlap / d_p exceeds this"),
        real_param("settle.ke_ratio", 1e-5, "-", 0, 1,
                   "at rest when kinetic energy per particle < ke_ratio x m g d (mean particle)"),
        real_param("settle.min_time", 0.02, "s", 0, 1e3, "no rest check before this time"),
        real_param("settle.check_interval", 1e-3, "s", 1e-6, 1e3, "interval of the rest check"),
        text_param("init.checkpoint", "",
                   "start from this settle-bed checkpoint (e.g. a settled bed, for bench) instead "
                   "of a new bed"),
        text_param("init.lammps_data", "",
                   "start from this LAMMPS data file of spheres (atom_style sphere: box, "
                   "diameter, density, position, velocities if present) instead of a new bed; "
                   "the box and the particles come from the file, the contact model from the "
                   "class (e.g. the peers' settled bed, bench/peers)"),
        int_param("report.stats_every", 0, 0, 100'000'000,
                  "log neighbour rebuilds, list pairs, contacts and bytes per particle every this "
                  "many steps (0: never; for bench)"),
    };
    class_params(p, geldart_b, "Geldart B");
    class_params(p, geldart_a, "Geldart A");
    auto r = run_params(1.0, 1e-6, 1e-3, 0.0, 0.05);
    p.insert(p.end(), r.begin(), r.end());
    return p;
}

} // namespace

KineticEnergy mean_kinetic_energy(World& w) {
    using namespace particle;
    auto& s = w.particles();
    const std::size_t n = s.size();
    if (n == 0)
        return {};
    auto u = s.cspan<Velocity>();
    auto om = s.cspan<AngularVelocity>();
    auto m = s.cspan<Mass>();
    auto ii = s.cspan<InvInertia>();
    const double et = deterministic_sum<double>(n, [&](std::size_t i) {
        return 0.5 * m[i] * (u(i, 0) * u(i, 0) + u(i, 1) * u(i, 1) + u(i, 2) * u(i, 2));
    });
    const double er = deterministic_sum<double>(n, [&](std::size_t i) {
        return 0.5 * (om(i, 0) * om(i, 0) + om(i, 1) * om(i, 1) + om(i, 2) * om(i, 2)) / ii[i];
    });
    return {et / double(n), er / double(n)};
}

bool friction_acts(World& w) {
    bool friction = false;
    if (w.has<dem::MaterialTable>()) {
        const auto& t = w.get<dem::MaterialTable>();
        for (const auto& m : t.pair)
            friction = friction || m.mu_f > 0;
        for (const auto& m : t.wall)
            friction = friction || m.mu_f > 0;
    }
    return friction;
}

double rest_measure(World& w, const KineticEnergy& e) {
    return friction_acts(w) ? e.translation + e.rotation : e.translation;
}

namespace {

std::size_t bytes_per_particle(World& w) {
    std::size_t b = 0;
    w.particles().for_each_column(
        [&](ColumnBase& c) { // an interleaved column holds `stride` values per particle
            b += c.value_bytes() * static_cast<std::size_t>(std::max(c.rank(), c.stride()));
        });
    const std::size_t n = std::max<std::size_t>(1, w.particles().size());
    const auto& nl = w.get<dem::NeighborList>();
    const auto& h = w.get<dem::ContactHistory>();
    b += (nl.bytes() + h.bytes()) / n;
    return b;
}

// The particles of a LAMMPS data file (sorted by id), as the bed: Id is the file's id - 1.
void import_lammps_bed(World& w, const dem::LammpsData& data) {
    using namespace particle;
    const std::size_t n = data.atoms.size();
    w.particles().resize(n);
    BedColumns c(w);
    auto mat = w.span<Material>();
    for (std::size_t i = 0; i < n; ++i) {
        const auto& a = data.atoms[i];
        c.id[i] = static_cast<std::uint64_t>(a.id - 1);
        c.x.set(i, a.x);
        c.v.set(i, a.v);
        c.omega.set(i, a.omega);
        c.set_sphere(i, a.diameter, a.density);
        mat[i] = 0;
    }
}

template <class Law>
void add_step_systems(Schedule& sch, const dem::MaterialTable& mt) {
    using F = ForceSum<particle::ContactLoad>;
    using T = TorqueSum<particle::ContactLoad>;
    dem::add_dem_step<Law, F, T>(sch, mt);
    sch.add<ParticleGuard>(100);
}

std::unique_ptr<Simulation> build_settle_bed(const ParamSet& p) {
    const ClassDefaults& c = p.text("class") == "geldart-a" ? geldart_a : geldart_b;
    const std::string k = std::string(c.key) + ".";
    auto sim = std::make_unique<Simulation>("settle-bed", p);
    apply_run_params(*sim, p);
    World& w = sim->world();
    using namespace particle;
    w.add_fields<Id, Position, Velocity, AngularVelocity, Diameter, Mass, InvMass, InvInertia>();

    auto& dom = w.emplace<Domain>();
    const double width = p.real("box.width") > 0 ? p.real("box.width") : p.real(k + "width");
    const double depth = p.real("box.depth") > 0 ? p.real("box.depth") : p.real(k + "depth");
    const double height = p.real("box.height") > 0 ? p.real("box.height") : p.real(k + "height");
    dom.hi = {width, depth, height};
    const std::string lammps_file = p.text("init.lammps_data");
    dem::LammpsData imported;
    if (!lammps_file.empty()) {
        if (!p.text("init.checkpoint").empty())
            throw ConfigError("init.lammps_data", lammps_file,
                              "empty when init.checkpoint is set (one initial bed)");
        imported = dem::read_lammps_data(lammps_file, "init.lammps_data");
        dom.lo = imported.lo;
        dom.hi = imported.hi;
    }
    install_integrator(w, {0, 0, -p.real("gravity")});

    BedSpec bed;
    bed.d_mean = p.real(k + "d_mean");
    bed.d_sigma = p.real(k + "d_sigma");
    bed.d_min = p.real(k + "d_min");
    bed.d_max = p.real(k + "d_max");
    if (!(bed.d_min <= bed.d_mean && bed.d_mean <= bed.d_max))
        throw ConfigError(k + "d_mean", p.str(k + "d_mean"),
                          "within [" + p.str(k + "d_min") + ", " + p.str(k + "d_max") + "] m");
    if (bed.d_sigma == 0 && bed.d_min != bed.d_max)
        bed.d_min = bed.d_max = bed.d_mean; // monodisperse: the clip range is irrelevant
    bed.density = p.real(k + "density");
    bed.speed = p.real("bed.speed");
    bed.spin = p.real("bed.spin");
    bed.gap = p.real("bed.gap");
    bed.seed = static_cast<std::uint64_t>(p.integer("bed.seed"));
    const auto n_param = p.integer("particles.count");
    bed.count = n_param > 0
                    ? static_cast<std::size_t>(n_param)
                    : static_cast<std::size_t>(std::llround(
                          double(p.integer(k + "count")) * (width * depth) /
                          (p.real(k + "width") * p.real(k + "depth"))));

    dem::ContactMaterial mat;
    mat.k_n = p.real(k + "k_n");
    mat.k_t = p.real(k + "k_t");
    mat.e_n = p.real(k + "e_n");
    mat.e_t = p.real(k + "e_t");
    mat.mu_f = p.real(k + "mu_f");
    dem::DemSetup ds;
    ds.materials = dem::MaterialTable::single(mat);
    // A closed box: there is no gas and no outlet here, and a pour that nearly fills the box (a
    // short domain, as in a quick preset) kicks some of its top layer upwards while it packs
    // (e_n 0.95 for Geldart A: 45 000 particles poured to 1.4 mm below the top of an 18 mm box
    // lost one through the open top at t = 0.064 s). The lid touches nothing once the bed is down.
    ds.walls.present = {true, true, true, true, true, true};
    ds.overlap_limit = p.real("dem.overlap_limit");
    if (lammps_file.empty()) {
        ds.skin = p.real("dem.skin") * bed.d_max;
        dem::install(w, ds);
        build_layered_bed(w, dom, bed, n_param > 0 ? "particles.count" : k + "count");
    } else {
        // The file's own sizes replace the class's: the skin, the safety check and the rest
        // criterion use them. The scene's walls stay those of the box (all six).
        bed.d_min = 1e300;
        bed.d_max = 0;
        double d_sum = 0, rho_min = 1e300;
        for (const auto& a : imported.atoms) {
            bed.d_min = std::min(bed.d_min, a.diameter);
            bed.d_max = std::max(bed.d_max, a.diameter);
            d_sum += a.diameter;
            rho_min = std::min(rho_min, a.density);
        }
        bed.d_mean = d_sum / double(imported.atoms.size());
        bed.density = rho_min;
        ds.skin = p.real("dem.skin") * bed.d_max;
        dem::install(w, ds);
        import_lammps_bed(w, imported);
        imported = {}; // the file's copy is no longer needed
        spdlog::info("settle-bed: {} particles from {} (d {:.4g}..{:.4g} m, box {:.4g} x {:.4g} x "
                     "{:.4g} m)",
                     w.particles().size(), lammps_file, bed.d_min, bed.d_max, dom.hi[0] - dom.lo[0],
                     dom.hi[1] - dom.lo[1], dom.hi[2] - dom.lo[2]);
    }

    // Safety: the lightest possible particle (d_min) sets the shortest contact.
    const double m_min = bed.density * std::numbers::pi / 6 * std::pow(bed.d_min, 3);
    const double t_c = dem::check_particle_step(ds.materials, m_min, p.real("run.dt"), "run.dt");

    const auto law = dem::contact_law_by_name(p.text("contact.law"), "contact.law");
    std::visit(
        [&](auto tag) {
            using Law = typename decltype(tag)::type;
            add_step_systems<Law>(sim->schedule(), ds.materials);
        },
        law);
    sim->set_particle_updates_per_step([](World& wd) { return double(wd.particles().size()); });

    const auto sort_every = p.integer("dem.sort_interval");
    if (sort_every > 0)
        sim->add_sync_hook([](World& wd, std::int64_t) { dem::sort_particles(wd); }, sort_every);
    const auto stats_every = p.integer("report.stats_every");
    if (stats_every > 0)
        sim->add_sync_hook([](World& wd, std::int64_t step) {
            const auto& nl = wd.get<dem::NeighborList>();
            spdlog::info("dem: step {} | neighbour rebuilds {} (+{} after sort/restart) | list "
                         "pairs {} (half list) | near-wall {} | contacts pp {} wall {} | {} "
                         "bytes/particle",
                         step, nl.rebuilds, nl.resorts, nl.pairs(), nl.near_wall.size(),
                         wd.get<dem::ParticleContactStats>().contacts,
                         wd.get<dem::WallContactStats>().contacts, bytes_per_particle(wd));
        }, stats_every);

    // Rest check at the sync point; stopping goes through the run loop, which checkpoints.
    const double g = p.real("gravity");
    const double ke_rest = rest_kinetic_energy(p.real("settle.ke_ratio"), bed.density, bed.d_mean, g);
    const double dt = p.real("run.dt");
    const std::int64_t check_every = std::max<std::int64_t>(1, steps_for(p.real("settle.check_interval"), dt));
    const std::int64_t min_steps = steps_for(p.real("settle.min_time"), dt);
    Simulation* s = sim.get();
    sim->add_sync_hook([s, ke_rest, min_steps](World& wd, std::int64_t step) {
        if (step < min_steps)
            return;
        const double ke = rest_measure(wd, mean_kinetic_energy(wd));
        if (ke < ke_rest) {
            spdlog::info("settle-bed: at rest at t = {:.4f} s (kinetic energy per particle {:.3e} J "
                         "< {:.3e} J{})",
                         s->time(), ke, ke_rest,
                         friction_acts(wd)
                             ? ""
                             : "; translation only: without friction a spin moves nothing");
            s->request_stop();
        }
    }, check_every);

    sim->add_probe({"ke_per_particle [J]", [](World& wd) {
                        const KineticEnergy e = mean_kinetic_energy(wd);
                        return e.translation + e.rotation;
                    }});
    sim->add_probe({"max_overlap_ratio_step [-]", [](World& wd) {
                        return std::max(wd.get<dem::ParticleContactStats>().max_overlap_ratio,
                                        wd.get<dem::WallContactStats>().max_overlap_ratio);
                    }});
    sim->add_probe({"max_overlap_ratio_run [-]", [](World& wd) {
                        return wd.get<dem::OverlapRecord>().max_overlap_ratio;
                    }});
    sim->add_probe({"contacts [-]", [](World& wd) {
                        return double(wd.get<dem::ParticleContactStats>().contacts +
                                      wd.get<dem::WallContactStats>().contacts);
                    }});
    sim->add_probe({"neighbor_rebuilds [-]",
                    [](World& wd) { return double(wd.get<dem::NeighborList>().rebuilds); }});
    sim->add_probe({"bed_height [m]", [](World& wd) { return bed_stats(wd).height; }});
    sim->add_probe({"porosity [-]", [](World& wd) { return bed_stats(wd).porosity; }});
    sim->add_probe({"ke_translation [J]",
                    [](World& wd) { return mean_kinetic_energy(wd).translation; }});
    sim->add_probe({"ke_rotation [J]", [](World& wd) { return mean_kinetic_energy(wd).rotation; }});

    sim->add_finish_hook([t_c](Simulation& sm, const std::string& out_dir) {
        World& wd = sm.world();
        const BedStats b = bed_stats(wd);
        const auto& nl = wd.get<dem::NeighborList>();
        const double ovl = wd.get<dem::OverlapRecord>().max_overlap_ratio;
        spdlog::info("settle-bed: t = {:.4f} s | bed height {:.5f} m | porosity {:.4f} (core {:.4f}) "
                     "| kinetic energy per particle {:.3e} J | largest overlap/d_p {:.3e} | "
                     "neighbour rebuilds {} | t_c {:.3e} s",
                     sm.time(), b.height, b.porosity, b.core_porosity, b.ke_per_particle, ovl,
                     nl.rebuilds, t_c);
        if (out_dir.empty())
            return;
        std::ofstream f(std::filesystem::path(out_dir) / "bed.txt");
        f << "time_s " << sm.time() << "\nparticles " << wd.particles().size()
          << "\nbed_height_m " << b.height << "\nporosity " << b.porosity
          << "\ncore_porosity " << b.core_porosity << "\nke_per_particle_J "
          << b.ke_per_particle << "\nke_translation_J " << b.ke_translation
          << "\nke_rotation_J " << b.ke_rotation << "\nke_rest_measure_J " << b.ke_rest_measure
          << "\nmax_overlap_ratio " << ovl << "\nneighbor_rebuilds "
          << nl.rebuilds << "\ncollision_time_s " << t_c << '\n';
    });

    const std::string init = p.text("init.checkpoint");
    if (!init.empty())
        sim->load_checkpoint(init);
    return sim;
}

} // namespace

BedStats bed_stats(World& w) {
    using namespace particle;
    BedStats b;
    auto& s = w.particles();
    const std::size_t n = s.size();
    if (n == 0)
        return b;
    const auto& dom = w.get<Domain>();
    auto x = s.cspan<Position>();
    auto d = s.cspan<Diameter>();
    double d_sum = 0, v_s = 0;
    for (std::size_t i = 0; i < n; ++i) {
        d_sum += d[i];
        v_s += std::numbers::pi / 6 * d[i] * d[i] * d[i];
    }
    const double d_mean = d_sum / double(n);
    // Surface: highest top in lateral columns of side ~2 d_mean, averaged over the columns.
    const double W = dom.hi[0] - dom.lo[0], D = dom.hi[1] - dom.lo[1];
    const int cx = std::max(1, static_cast<int>(W / (2 * d_mean)));
    const int cy = std::max(1, static_cast<int>(D / (2 * d_mean)));
    std::vector<double> top(static_cast<std::size_t>(cx) * cy, -1e300);
    for (std::size_t i = 0; i < n; ++i) {
        const int a = std::clamp(static_cast<int>((x(i, 0) - dom.lo[0]) / W * cx), 0, cx - 1);
        const int c = std::clamp(static_cast<int>((x(i, 1) - dom.lo[1]) / D * cy), 0, cy - 1);
        auto& t = top[static_cast<std::size_t>(a + cx * c)];
        t = std::max(t, x(i, 2) + 0.5 * d[i]);
    }
    double h = 0;
    int used = 0;
    for (double t : top)
        if (t > -1e300) {
            h += t - dom.lo[2];
            ++used;
        }
    b.height = used ? h / used : 0;
    b.porosity = b.height > 0 ? 1 - v_s / (W * D * b.height) : 1;
    // Core: away from the floor, the surface and the side walls (x); all of y (pseudo-2D beds).
    const double xl = dom.lo[0] + 3 * d_mean, xh = dom.hi[0] - 3 * d_mean;
    const double zl = dom.lo[2] + 0.2 * b.height, zh = dom.lo[2] + 0.8 * b.height;
    double v_core = 0;
    for (std::size_t i = 0; i < n; ++i)
        if (x(i, 0) >= xl && x(i, 0) < xh && x(i, 2) >= zl && x(i, 2) < zh)
            v_core += std::numbers::pi / 6 * d[i] * d[i] * d[i];
    const double vol_core = (xh - xl) * D * (zh - zl);
    b.core_porosity = vol_core > 0 ? 1 - v_core / vol_core : 1;
    const KineticEnergy e = mean_kinetic_energy(w);
    b.ke_translation = e.translation;
    b.ke_rotation = e.rotation;
    b.ke_per_particle = e.translation + e.rotation;
    b.ke_rest_measure = rest_measure(w, e);
    return b;
}

Scenario settle_bed_scenario() {
    return Scenario{
        "settle-bed",
        "soft-sphere bed poured layer by layer settles to rest (DEM only): packed height, porosity",
        "verlet_kick_drift -> dem_neighbor_search -> dem_contacts "
        "-> verlet_kick -> dem_overlap_guard -> particle_guard; sync: spatial sort every "
        "dem.sort_interval steps, rest check every settle.check_interval",
        settle_bed_params,
        {{"smoke",
          {"particles.count=300", "box.width=0.006", "box.depth=0.005", "box.height=0.01",
           "run.end_time=0.01", "settle.min_time=0.002", "output.checkpoint_interval=0"}},
         {"quick",
          {"particles.count=4000", "box.width=0.02", "box.depth=0.005", "box.height=0.03",
           "run.end_time=0.3", "settle.min_time=0.03"}}},
        build_settle_bed,
    };
}

double rest_kinetic_energy(double ke_ratio, double density, double d_mean, double g) {
    const double m_mean = density * std::numbers::pi / 6 * std::pow(d_mean, 3);
    return ke_ratio * m_mean * g * d_mean;
}

} // namespace fb
