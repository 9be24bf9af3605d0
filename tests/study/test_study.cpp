// Physical sanity of the coupled study scenes on their smoke presets (SPEC.md §3, §4, §8), and the
// helpers they are built from. Each check says what a broken scene would do.
#include "components/bubble_fields.hpp"
#include "components/dem_fields.hpp"
#include "components/gas_fields.hpp"
#include "components/particle_fields.hpp"
#include "components/species_fields.hpp"
#include "components/world_params.hpp"
#include "engine/errors.hpp"
#include "scenarios/fluidized_bed.hpp"
#include "scenarios/scenario.hpp"
#include "scenarios/umf.hpp"
#include "systems/species/species_setup.hpp"

#include <doctest/doctest.h>
#include <spdlog/spdlog.h>

#include <array>
#include <cmath>
#include <map>

using namespace fb;

namespace {
std::unique_ptr<Simulation> run_smoke(const std::string& name,
                                      std::vector<std::string> sets = {}) {
    spdlog::set_level(spdlog::level::warn);
    const Scenario& s = find_scenario(name);
    ParamSources src;
    src.preset = "smoke";
    src.sets = std::move(sets);
    auto sim = s.build(resolve_params(s, src));
    RunOptions opt;
    opt.quiet = true;
    opt.threads = 2;
    REQUIRE(sim->run(opt) == RunStatus::finished);
    return sim;
}

// The bed does not explode: every particle inside the box and the largest overlap of the run
// below 5 % of d_p (the stiffness is chosen for < 1 %; 5 % is the guard's limit).
void check_bed_sane(World& w) {
    const auto& dom = w.get<Domain>();
    auto x = w.particles().cspan<particle::Position>();
    std::size_t outside = 0;
    for (std::size_t i = 0; i < x.size(); ++i)
        for (int k = 0; k < 3; ++k)
            if (!(x(i, k) >= dom.lo[k] && x(i, k) <= dom.hi[k]))
                ++outside;
    CHECK(outside == 0);
    CHECK(fluidized::max_overlap_ratio(w) < 0.05);
}

// Tracer: initial + injected = inside + out. The transport is conservative to the solver
// tolerance (1e-13 per step), so after ~3000 steps 1e-10 of the injected mass is a bound.
void check_tracer(World& w) {
    const auto& b = w.get<species::TracerBudget>();
    const double inside = species::tracer_inside(w, 1);
    REQUIRE(b.injected[0] > 0);
    CHECK(std::abs(b.initial[0] + b.injected[0] - inside - b.out[0]) / b.injected[0] < 1e-10);
}

// Gas mass: initial + in - out = now (the published state is exactly conservative).
void check_gas_mass(World& w) { CHECK(std::abs(fluidized::gas_mass_balance(w)) < 1e-10); }
} // namespace

TEST_CASE("geldart-b-bubble smoke: bed stays sane, tracer and gas mass conserved, a CO2 bubble forms") {
    // Two thresholds at once, and pictures only at two chosen times.
    auto sim = run_smoke("geldart-b-bubble",
                         {"bubbles.thresholds=0.85,0.7", "bubbles.snapshot_times=0.012,0.02",
                          "bubbles.cloud_fractions=0.5,0.625,0.73"});
    World& w = sim->world();
    check_bed_sane(w);
    check_tracer(w);
    check_gas_mass(w);
    // A bubble (eps > 0.85 region) carrying tracer after the injection started: its mean
    // concentration above a tenth of pure CO2 at the outlet pressure, C = P/(R T)/1000 mol/L.
    const ParamSet& p = sim->params();
    const double t_inj = p.real("fluidize.time");
    const double c_pure = p.real("gas.outlet_pressure") / (8.314462618 * 293.15) / 1000.0;
    const auto& rec = w.get<bubbles::BubbleRecords>();
    int tracer_bubbles = 0;
    double d_max = 0;
    for (const auto& r : rec.records)
        if (r.threshold == 0.85 && r.time > t_inj && r.c_b > 0.1 * c_pure) {
            ++tracer_bubbles;
            d_max = std::max(d_max, r.d_b);
        }
    CHECK(tracer_bubbles > 0);
    // At least two cells (1 mm): a single loose cell is not a bubble.
    CHECK(d_max > std::sqrt(4 * 2e-6 / 3.14159265358979));

    // Both thresholds labelled at every analysis. A cell above 0.85 is above 0.7, so at each
    // time the bubble area at 0.7 is at least that at 0.85.
    REQUIRE(rec.thresholds == std::vector<double>{0.85, 0.7});
    // Three cloud definitions, each a superset of the next (C > 0.5 C_b holds where C > 0.625 C_b
    // does), so the cloud cell counts do not increase with the fraction.
    CHECK(rec.cloud_fractions == std::vector<double>{0.5, 0.625, 0.73});
    for (const auto& r : rec.records) {
        REQUIRE(r.cloud_cells.size() == 3);
        CHECK(r.cloud_cells[0] >= r.cloud_cells[1]);
        CHECK(r.cloud_cells[1] >= r.cloud_cells[2]);
    }
    std::map<double, std::array<double, 2>> area;
    std::map<double, std::array<int, 2>> steps;
    for (const auto& r : rec.records)
        area[r.time][r.threshold == 0.85 ? 0 : 1] += r.area;
    for (const auto& st : rec.steps)
        ++steps[st.time][st.threshold == 0.85 ? 0 : 1];
    CHECK(!steps.empty());
    int lower_bigger = 0;
    for (const auto& [t, n] : steps) {
        CHECK(n[0] == 1);
        CHECK(n[1] == 1);
        const auto a = area[t];
        CHECK(a[1] >= a[0]);
        lower_bigger += a[1] > a[0];
    }
    CHECK(lower_bigger > 0); // the two labellings really differ
    // One picture at the first analysis at or after each listed time (both hold tracer).
    REQUIRE(rec.snapshots.size() == 2);
    CHECK(rec.snapshots[0].time == doctest::Approx(0.012).epsilon(1e-9));
    CHECK(rec.snapshots[1].time == doctest::Approx(0.02).epsilon(1e-9));
}

TEST_CASE("geldart-a-bubble smoke: bed stays sane, tracer and gas mass conserved") {
    auto sim = run_smoke("geldart-a-bubble");
    World& w = sim->world();
    check_bed_sane(w);
    check_tracer(w);
    check_gas_mass(w);
    // The class default field is the depth average (SPEC.md §4: the A bed is 2 cells deep).
    CHECK(sim->params().text("bubbles.field") == "depth-average");
}

// Why: bubbles.field selects where bubbles are found. In 3-D a record has a volume and no area, and
// D_b is the volume-equivalent diameter (6 V / pi)^(1/3) (components/bubble_fields.hpp).
TEST_CASE("geldart-b-bubble smoke with the 3-D bubble field") {
    auto sim = run_smoke("geldart-b-bubble", {"bubbles.field=full-3d"});
    const auto& rec = sim->world().get<bubbles::BubbleRecords>();
    REQUIRE(!rec.records.empty());
    for (const auto& r : rec.records) {
        CHECK(r.area == 0);
        CHECK(r.volume > 0);
        CHECK(r.d_b == doctest::Approx(std::cbrt(6 * r.volume / 3.14159265358979323846)).epsilon(1e-12));
    }
}

TEST_CASE("umf smoke: below the plateau the pressure drop rises with the velocity") {
    auto sim = run_smoke("umf");
    World& w = sim->world();
    check_bed_sane(w);
    check_gas_mass(w);
    const auto& s = w.get<umf::LevelSums>();
    const auto levels = umf::parse_levels(sim->params().text("umf.levels"), "umf.levels");
    const double wa = fluidized::bed_weight_per_area(w);
    double last = 0;
    for (std::size_t i = 0; i < levels.size(); ++i) { // the increasing branch
        REQUIRE(s.samples[i] > 0);
        const double dp = s.dp[i] / double(s.samples[i]);
        CAPTURE(i);
        CAPTURE(dp);
        CHECK(dp > last);
        CHECK(dp < wa); // all smoke levels are below U_mf = 0.22 m/s
        last = dp;
    }
}

TEST_CASE("estimate_umf: the fixed-bed line meets the plateau where it should") {
    // dp = 500 u below U_mf = 0.2, W/A = 100 above: the rule must return 0.2 exactly.
    std::vector<umf::Level> lv;
    for (double u : {0.05, 0.1, 0.15, 0.3, 0.4})
        lv.push_back({u, true, std::min(500 * u, 100.0), 0, 0, 5});
    for (double u : {0.3, 0.15, 0.1, 0.05})
        lv.push_back({u, false, std::min(450 * u, 100.0), 0, 0, 5});
    const auto up = umf::estimate_umf(lv, 100.0, 0.85, false);
    const auto dn = umf::estimate_umf(lv, 100.0, 0.85, true);
    CHECK(up.fit_points == 3);
    CHECK(up.u_mf == doctest::Approx(0.2).epsilon(1e-12));
    CHECK(dn.u_mf == doctest::Approx(100.0 / 450).epsilon(1e-12));
    CHECK(dn.plateau == doctest::Approx(100.0).scale(0));
    CHECK_THROWS_AS((void)umf::parse_levels("0.1,0.05", "umf.levels"), ConfigError);
    CHECK_THROWS_AS((void)umf::parse_levels("0.1,x", "umf.levels"), ConfigError);
    CHECK(umf::parse_levels("0.1, 0.2 ,0.3", "k").size() == 3);
}

TEST_CASE("estimate_umb: the fluctuation threshold is crossed where it should, on the rising branch") {
    // W/A = 100 Pa; std(dp) 0.1, 0.2, 0.5, 3, 6 Pa on the way up: s = 0.001 .. 0.06. A threshold
    // of 0.01 lies between the levels 0.006 (s = 0.005) and 0.008 m/s (s = 0.03), at a fifth of
    // the way: U_mb = 0.006 + (0.01 - 0.005) / (0.03 - 0.005) x 0.002 = 0.0064 m/s. The
    // decreasing branch (large std everywhere) must not count.
    std::vector<umf::Level> lv;
    const double us[] = {0.002, 0.004, 0.006, 0.008, 0.010};
    const double sd[] = {0.1, 0.2, 0.5, 3.0, 6.0};
    for (int i = 0; i < 5; ++i)
        lv.push_back({us[i], true, 90, sd[i], 0, 5});
    for (int i = 3; i >= 0; --i)
        lv.push_back({us[i], false, 90, 50.0, 0, 5});
    const auto b = umf::estimate_umb(lv, 100.0, 0.01);
    CHECK(b.u_below == 0.006);
    CHECK(b.u_above == 0.008);
    CHECK(b.u_mb == doctest::Approx(0.0064).epsilon(1e-12));
    // Reached at the first level: no level below, U_mb is that level; never reached: NaN.
    const auto first = umf::estimate_umb(lv, 100.0, 1e-4);
    CHECK(first.u_mb == 0.002);
    CHECK(std::isnan(first.u_below));
    const auto never = umf::estimate_umb(lv, 100.0, 0.5);
    CHECK(std::isnan(never.u_mb));
    CHECK(std::isnan(never.u_above));
}

TEST_CASE("copy_particle_state copies the shared particle columns and the contact history") {
    World a, b;
    a.add_fields<particle::Id, particle::Position, particle::Velocity, particle::Diameter>();
    b.add_fields<particle::Position, particle::Diameter, particle::Mass>();
    a.emplace<dem::ContactHistory>();
    a.particles().resize(3);
    for (std::size_t i = 0; i < 3; ++i) {
        a.span<particle::Position>()(i, 2) = 0.1 * double(i + 1);
        a.span<particle::Diameter>()[i] = 1e-3 * double(i + 1);
    }
    // Position and Diameter are shared; Id and Velocity are not in b; Mass stays b's own.
    CHECK(fluidized::copy_particle_state(a, b) == 2);
    REQUIRE(b.particles().size() == 3);
    CHECK(b.particles().cspan<particle::Position>()(2, 2) == 0.30000000000000004);
    CHECK(b.particles().cspan<particle::Diameter>()[1] == 2e-3);
}

// Why: gas.max_courant reaches the gas step's health check. The smoke bed's gas moves at ~0.2 m/s
// (face Courant number ~2e-3 at dt = 1e-5 s, h = 1 mm), so a limit of 1e-3 must stop the run in
// the first steps, by name (gas_step, a velocity field, the parameter), and the default limit 1
// must not (the smoke test above runs to the end with it).
TEST_CASE("gas.max_courant is the limit the gas step checks") {
    spdlog::set_level(spdlog::level::warn);
    const Scenario& s = find_scenario("geldart-b-bubble");
    ParamSources src;
    src.preset = "smoke";
    src.sets = {"gas.max_courant=1e-3"};
    auto sim = s.build(resolve_params(s, src));
    RunOptions opt;
    opt.quiet = true;
    bool stopped = false;
    try {
        (void)sim->run(opt);
    } catch (const PhysicsError& e) {
        stopped = true;
        const std::string what = e.what();
        CHECK(e.system() == "gas_step");
        CHECK((e.field() == "u_x" || e.field() == "u_y" || e.field() == "u_z"));
        CHECK(what.find("gas.max_courant") != std::string::npos);
        CHECK(what.find("exceeds the limit 0.001") != std::string::npos);
    }
    CHECK(stopped);
}

TEST_CASE("coupled scenes refuse bad settings before anything runs") {
    const Scenario& s = find_scenario("geldart-b-bubble");
    ParamSources src;
    src.preset = "smoke";
    src.sets = {"nozzle.nx=99"};
    CHECK_THROWS_AS((void)s.build(resolve_params(s, src)), ConfigError);
    src.sets = {"bubbles.thresholds="}; // parses (an empty list), refused by the build
    CHECK_THROWS_AS((void)s.build(resolve_params(s, src)), ConfigError);
    src.sets = {"bubbles.thresholds=0.85,1.5"};
    CHECK_THROWS_AS((void)resolve_params(s, src), ConfigError);
    src.sets = {"gas.max_courant=2"}; // past 1 the explicit convection cannot stay bounded
    CHECK_THROWS_AS((void)resolve_params(s, src), ConfigError);
    const Scenario& u = find_scenario("umf");
    ParamSources su;
    su.preset = "smoke";
    su.sets = {"umf.levels=0.2,0.1"};
    CHECK_THROWS_AS((void)u.build(resolve_params(u, su)), ConfigError);
    su.sets = {"coupling.substeps=1"}; // particle step 1e-5 > t_c/10
    CHECK_THROWS_AS((void)u.build(resolve_params(u, su)), ConfigError);
}
