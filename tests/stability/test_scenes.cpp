// Numerical stability of the registered scenarios on hard settings (issue #8 item 5), built with
// --set-style overrides on their smoke presets: the 6 m/s CO2 jet into the packed (not yet
// fluidized) Geldart-B bed, the nozzle switching on and off within one gas step, the particle step
// refused just above t_c/10 and run just below it, and a run that stops keeping its last good
// checkpoint. Each run must stay bounded and conservative, or stop with a clear error.
#include "stability_util.hpp"

#include "components/dem_fields.hpp"
#include "components/species_fields.hpp"
#include "components/world_params.hpp"
#include "engine/errors.hpp"
#include "scenarios/fluidized_bed.hpp"
#include "scenarios/scenario.hpp"
#include "scenarios/settle_bed.hpp"
#include "systems/dem/safety.hpp"
#include "systems/species/species_setup.hpp"

#include <doctest/doctest.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>

using namespace fb;
namespace fs = std::filesystem;

namespace {

std::unique_ptr<Simulation> build(const std::string& name, const std::string& preset,
                                  std::vector<std::string> sets) {
    spdlog::set_level(spdlog::level::warn);
    const Scenario& s = find_scenario(name);
    ParamSources src;
    src.preset = preset;
    src.sets = std::move(sets);
    return s.build(resolve_params(s, src));
}

RunOptions quiet(const std::string& out = {}) {
    RunOptions o;
    o.quiet = true;
    o.threads = 2;
    o.out_dir = out;
    return o;
}

struct CoupledCheck {
    stability::Bounds bounds;
    double gas_balance = 0, tracer_balance = 0, injected = 0, overlap = 0;
    std::size_t particles = 0, outside = 0;
};

CoupledCheck check_coupled(World& w) {
    CoupledCheck c;
    c.bounds = stability::bounds(w);
    c.gas_balance = fluidized::gas_mass_balance(w);
    const auto& b = w.get<species::TracerBudget>();
    c.injected = b.injected[0];
    c.tracer_balance = (b.initial[0] + b.injected[0] - species::tracer_inside(w, 1) - b.out[0]) /
                       std::max(b.injected[0], 1e-300);
    c.overlap = fluidized::max_overlap_ratio(w);
    c.particles = w.particles().size();
    const auto& dom = w.get<Domain>();
    auto x = w.particles().cspan<particle::Position>();
    for (std::size_t i = 0; i < x.size(); ++i)
        for (int k = 0; k < 3; ++k)
            c.outside += !(x(i, k) >= dom.lo[k] && x(i, k) <= dom.hi[k]);
    return c;
}

void report(const char* what, const CoupledCheck& c) {
    MESSAGE(std::string(what) << ": " << c.bounds.str() << " | gas mass balance " << c.gas_balance
                 << " | tracer injected " << c.injected << " kg, balance " << c.tracer_balance
                 << " | particles " << c.particles << " (outside " << c.outside
                 << "), largest overlap/d_p " << c.overlap);
}

} // namespace

// Why: SPEC.md §3's strongest case, CO2 at 6 m/s through the nozzle, here switched on at t = 0
// into the settled, packed bed with the gas at rest (fluidize.time = 0: no fluidization first),
// on the smoke bed (8 x 2 x 30 cells, 1100 particles). Must hold: every field finite, 0 < eps
// <= 1, 0 <= y <= 1, particles all kept and inside, gas mass balance to round-off (the published
// gas state is exactly conservative: 1e-10 over ~800 steps, as tests/study), the tracer budget
// injected = inside + out to 1e-10 (the diffusion solve's tolerance summed over the steps), and
// the overlap below the guard's 5 %.
TEST_CASE("6 m/s CO2 jet switched on into the packed Geldart-B bed") {
    auto sim = build("geldart-b-bubble", "smoke",
                     {"fluidize.time=0", "inject.velocity=6", "inject.duration=0.005",
                      "rise.time=0.003"});
    const std::size_t n0 = std::size_t(sim->params().integer("particles.count"));
    REQUIRE(sim->run(quiet()) == RunStatus::finished);
    const auto c = check_coupled(sim->world());
    report("6 m/s jet, 5 ms on, 3 ms off", c);
    CHECK(stability::is_bounded(c.bounds));
    CHECK(c.particles == n0);
    CHECK(c.outside == 0);
    CHECK(std::abs(c.gas_balance) < 1e-10);
    CHECK(c.injected > 0);
    CHECK(std::abs(c.tracer_balance) < 1e-10);
    CHECK(c.overlap < 0.05);
}

// Why: the nozzle switches 0.22 -> 6 -> 0.22 m/s within one gas step (inject.duration = run.dt
// = 1e-5 s): the schedule is sampled at the start of each step, so exactly one step of CO2 must
// enter, i.e. injected = rho_in U_inj A_nozzle dt with rho_in between the N2 and the CO2
// density at ~1 atm (1.16-1.83 kg/m^3): 0 steps or 2 steps (a round-off slip of the switch
// times) would fall outside [0.9, 1.7] of the N2 value. Then the bed must stay bounded and
// conservative with the tiny puff of tracer (y ~ 1e-3 .. 1e-300 after diffusion).
TEST_CASE("nozzle on and off within one gas step") {
    auto sim = build("geldart-b-bubble", "smoke",
                     {"fluidize.time=0.002", "inject.velocity=6", "inject.duration=1e-5",
                      "rise.time=0.003"});
    REQUIRE(sim->run(quiet()) == RunStatus::finished);
    const auto c = check_coupled(sim->world());
    report("one-step pulse", c);
    const ParamSet& p = sim->params();
    const double area = double(p.integer("nozzle.nx")) * p.real("grid.hx") *
                        double(p.integer("nozzle.ny")) * p.real("grid.hy");
    const double rho_n2 = 101325.0 * 0.0280134 / (8.314462618 * 293.15);
    const double one_step = rho_n2 * 6.0 * area * p.real("run.dt");
    MESSAGE("tracer injected " << c.injected << " kg = " << c.injected / one_step
                               << " x rho_N2 U A dt");
    CHECK(c.injected / one_step > 0.9);
    CHECK(c.injected / one_step < 1.7);
    CHECK(stability::is_bounded(c.bounds));
    CHECK(c.outside == 0);
    CHECK(std::abs(c.gas_balance) < 1e-10);
    CHECK(std::abs(c.tracer_balance) < 1e-10);
}

// Why: STYLE.md §10, a user mistake is refused at setup with the key, the value and the allowed
// range: a particle step just above t_c/10 must be refused, and the message must give both the
// step and t_c/10 (and t_c) as numbers a user can act on. Checked for settle-bed (key run.dt) and
// for a coupled scene, where the particle step is run.dt / coupling.substeps.
TEST_CASE("particle step just above t_c/10 is refused with both values in the message") {
    // Geldart B, lightest particle d_min = 400 um.
    const dem::ContactMaterial mat{3500, 1000, 0.97, 0.33, 0.1};
    const double m_min = 2525 * std::numbers::pi / 6 * std::pow(4e-4, 3);
    const double t_c = dem::collision_time(mat, 0.5 * m_min);
    auto number_after = [](const std::string& s, const std::string& tag) {
        const auto at = s.find(tag);
        REQUIRE(at != std::string::npos);
        return std::stod(s.substr(at + tag.size()));
    };
    {
        const double dt = 1.01 * t_c / 10;
        char v[32];
        std::snprintf(v, sizeof v, "run.dt=%.17g", dt);
        try {
            (void)build("settle-bed", "smoke", {v});
            FAIL("dt = 1.01 t_c/10 accepted");
        } catch (const ConfigError& e) {
            MESSAGE(std::string(e.what()));
            CHECK(e.key() == "run.dt");
            CHECK(std::stod(e.value()) == doctest::Approx(dt).scale(0).epsilon(1e-5));
            CHECK(number_after(e.allowed(), "t_c/10 = ") == doctest::Approx(t_c / 10).scale(0).epsilon(1e-3));
            CHECK(number_after(e.allowed(), "t_c = ") == doctest::Approx(t_c).scale(0).epsilon(1e-3));
        }
    }
    {
        // 9 sub-steps of 1e-5 s: 1.11e-6 s > t_c/10 = 1.09e-6 s.
        try {
            (void)build("geldart-b-bubble", "smoke", {"coupling.substeps=9"});
            FAIL("particle step 1.11e-6 s accepted");
        } catch (const ConfigError& e) {
            MESSAGE(std::string(e.what()));
            CHECK(e.key() == "coupling.substeps");
            const std::string what = e.what();
            // The value the user gave, and the smallest count that would be accepted.
            CHECK(what.find("'coupling.substeps' = '9'") != std::string::npos);
            CHECK(what.find("at least 10 with run.dt = 1e-05 s") != std::string::npos);
            CHECK(number_after(e.allowed(), "t_c/10 = ") == doctest::Approx(t_c / 10).scale(0).epsilon(1e-3));
        }
    }
}

// Why: dem.stiffness_scale is the soft-particle knob of the speed-against-error table: it must
// reach the springs of the coupled scene (k_n, k_t times the scale) and, since t_c ~ k^-1/2, let
// the particle step grow by scale^-1/2: 5 sub-steps of 1e-5 s (2e-6 s) are refused at the
// class's springs (t_c/10 = 1.09e-6 s) and accepted at a quarter of them (t_c/10 = 2.18e-6 s).
TEST_CASE("dem.stiffness_scale scales the springs and the allowed particle step") {
    CHECK_THROWS_AS((void)build("geldart-b-bubble", "smoke", {"coupling.substeps=5"}), ConfigError);
    auto sim = build("geldart-b-bubble", "smoke", {"coupling.substeps=5", "dem.stiffness_scale=0.25"});
    const auto& m = sim->world().get<dem::MaterialTable>().pair.at(0);
    CHECK(m.k_n == 3500 * 0.25);
    CHECK(m.k_t == 1000 * 0.25);
    CHECK(m.e_n == 0.97);
}

// Why: prepare.friction=frictionless is the denser-packing preparation of the Geldart-A U_mf
// (VALIDATION.md 1d: 12 000 particles settle to porosity 0.392 without friction, 0.4475 with
// it). It must reach the settling (mu_f = 0 in the settle-bed parameters, so also a bed cache
// key of its own) and nothing else: the coupled stages keep the class's mu_f. The default, auto,
// is frictionless for Geldart A and the class's mu_f for Geldart B, whose settle parameters
// (and cached beds) stay as they were.
TEST_CASE("prepare.friction=frictionless reaches the settling only") {
    for (const std::string cls : {"geldart-b", "geldart-a"}) {
        const Scenario& umf = find_scenario("umf");
        ParamSources src;
        src.preset = "smoke";
        src.sets = {"class=" + cls, "prepare.friction=class"};
        const ParamSet normal = resolve_params(umf, src);
        src.sets.back() = "prepare.friction=frictionless";
        const ParamSet frictionless = resolve_params(umf, src);
        src.sets.pop_back();
        const ParamSet automatic = resolve_params(umf, src);
        CHECK(automatic.text("prepare.friction") == "auto");
        const auto& c = fluidized::particle_class(cls);
        const Grid g = fluidized::grid_from(normal);
        const std::string key = cls == "geldart-a" ? "geldart_a.mu_f" : "geldart_b.mu_f";
        const ParamSet a = fluidized::settle_params(normal, c, g);
        const ParamSet b = fluidized::settle_params(frictionless, c, g);
        const ParamSet d = fluidized::settle_params(automatic, c, g);
        CHECK(a.real(key) == c.mu_f);
        CHECK(b.real(key) == 0);
        CHECK(a.to_toml() != b.to_toml());
        // auto (the default): Geldart A settles without friction, Geldart B with its own; the
        // settle parameters (and so the cache key) are exactly those of the explicit choice.
        CHECK(d.to_toml() == (cls == "geldart-a" ? b : a).to_toml());
    }
    auto sim = build("umf", "smoke", {"prepare.friction=frictionless"});
    const auto& m = sim->world().get<dem::MaterialTable>();
    CHECK(m.pair.at(0).mu_f == 0.1);
    CHECK(m.wall.at(0).mu_f == 0.1);
}

// Why: a particle step just under the limit is allowed, so it must be stable in a real bed: the
// settle-bed smoke (300 Geldart-B particles poured and settling) with a 10x stiffer spring
// (k_n = 35 000 N/m, t_c = 3.4e-6 s) at dt = 0.99 t_c/10. Bounded: all particles finite and
// inside, the largest overlap below the 5 % guard (k_n is 10x the study's, so it is smaller
// still), and no energy created: kinetic + potential energy at the end at most the initial
// (contacts only dissipate; the stored spring energy is >= 0).
TEST_CASE("stiff bed at 0.99 t_c/10 settles without blowing up") {
    const dem::ContactMaterial mat{35000, 10000, 0.97, 0.33, 0.1};
    const double m_min = 2525 * std::numbers::pi / 6 * std::pow(4e-4, 3);
    const double t_c = dem::collision_time(mat, 0.5 * m_min);
    char v[40];
    std::snprintf(v, sizeof v, "run.dt=%.17g", 0.99 * t_c / 10);
    auto sim = build("settle-bed", "smoke",
                     {v, "geldart_b.k_n=35000", "geldart_b.k_t=10000", "run.end_time=0.006"});
    World& w = sim->world();
    auto energy = [&] {
        auto x = w.particles().cspan<particle::Position>();
        auto u = w.particles().cspan<particle::Velocity>();
        auto m = w.particles().cspan<particle::Mass>();
        const double g = -w.get<Gravity>().g[2];
        double e = 0;
        for (std::size_t i = 0; i < x.size(); ++i)
            e += m[i] * (0.5 * (u(i, 0) * u(i, 0) + u(i, 1) * u(i, 1) + u(i, 2) * u(i, 2)) +
                         g * x(i, 2));
        return e; // rotation starts at 0 and is dissipated too; left out (a lower bound)
    };
    const double e0 = energy();
    const std::size_t n0 = w.particles().size();
    REQUIRE(sim->run(quiet()) == RunStatus::finished);
    const double e1 = energy();
    const auto b = stability::bounds(w);
    std::size_t outside = 0;
    const auto& dom = w.get<Domain>();
    auto x = w.particles().cspan<particle::Position>();
    for (std::size_t i = 0; i < x.size(); ++i)
        for (int k = 0; k < 3; ++k)
            outside += !(x(i, k) >= dom.lo[k] && x(i, k) <= dom.hi[k]);
    const double ov = w.get<dem::OverlapRecord>().max_overlap_ratio;
    MESSAGE("t_c = " << t_c << " s, dt = " << 0.99 * t_c / 10 << " s: " << b.str() << ", overlap "
                     << ov << ", energy " << e0 << " -> " << e1 << " J");
    CHECK(stability::is_bounded(b, false));
    CHECK(w.particles().size() == n0);
    CHECK(outside == 0);
    CHECK(ov < 0.05);
    CHECK(e1 <= e0);
}

// Why: STYLE.md §10 and README: a run that becomes unphysical stops with the step, the system and
// the field, and the last good checkpoint is kept and loads. Forced here by an overlap limit of
// 1e-4 d_p in the settle-bed smoke (any real contact exceeds it once the poured particles land),
// with a checkpoint every 1e-4 s.
TEST_CASE("a run that stops on a physics error keeps its last good checkpoint") {
    const fs::path dir = fs::temp_directory_path() / "fb_stability_stop_run";
    fs::remove_all(dir);
    const std::vector<std::string> sets{"dem.overlap_limit=1e-4", "output.checkpoint_interval=1e-4",
                                        "output.interval=1e-4"};
    auto sim = build("settle-bed", "smoke", sets);
    std::int64_t failed_at = -1;
    try {
        (void)sim->run(quiet(dir.string()));
        FAIL("overlap limit 1e-4 never triggered");
    } catch (const PhysicsError& e) {
        MESSAGE(std::string(e.what()));
        failed_at = e.step();
        CHECK(e.system() == "dem_overlap_guard");
        CHECK(e.field() == "overlap");
        CHECK(std::string(e.what()).find("step " + std::to_string(e.step())) == 0);
    }
    REQUIRE(failed_at > 0);
    const fs::path latest = dir / "checkpoints" / "latest.ckpt";
    REQUIRE(fs::exists(latest));
    auto again = build("settle-bed", "smoke", sets);
    again->load_checkpoint(latest.string());
    MESSAGE("failed at step " << failed_at << ", last checkpoint at step " << again->step_index());
    CHECK(again->step_index() > 0);
    CHECK(again->step_index() < failed_at);
    CHECK(again->step_index() % 100 == 0); // a checkpoint step, not a partial one
    CHECK(stability::is_bounded(stability::bounds(again->world()), false));
    fs::remove_all(dir);
}
