// The settle-bed scene end to end: smoke preset through the run loop (files, checkpoint, report),
// and the rest criterion stopping the run.
#include "components/dem_fields.hpp"
#include "components/particle_fields.hpp"
#include "components/world_params.hpp"
#include "engine/errors.hpp"
#include "scenarios/scenario.hpp"
#include "scenarios/settle_bed.hpp"

#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <numbers>

using namespace fb;
namespace fs = std::filesystem;

namespace {
std::unique_ptr<Simulation> build(std::vector<std::string> sets) {
    const Scenario& s = find_scenario("settle-bed");
    ParamSources src;
    src.preset = "smoke";
    src.sets = std::move(sets);
    return s.build(resolve_params(s, src));
}
} // namespace

// Why: every scenario's smoke preset must run through the real loop and leave its outputs.
TEST_CASE("settle-bed smoke preset runs, checkpoints and reports the bed") {
    const fs::path dir = fs::temp_directory_path() / "fb_settle_bed_smoke";
    fs::remove_all(dir);
    auto sim = build({});
    RunOptions o;
    o.out_dir = dir.string();
    o.quiet = true;
    CHECK(sim->run(o) == RunStatus::finished);
    CHECK(fs::exists(dir / "checkpoints" / "latest.ckpt"));
    CHECK(fs::exists(dir / "bed.txt"));
    CHECK(fs::exists(dir / "series.csv"));
    // The stiffness of SPEC §3 keeps overlaps below 1 % of d_p (SPEC §2).
    CHECK(sim->world().get<dem::OverlapRecord>().max_overlap_ratio < 0.01);
    CHECK(sim->world().get<dem::OverlapRecord>().max_overlap_ratio > 0);
    fs::remove_all(dir);
}

// Why: the rest criterion ends the run through the loop (checkpoint and report, exit status
// "finished"), not by running to end_time. A threshold of 1 m g d is met at the first check.
TEST_CASE("the rest criterion stops the run at the first check once met") {
    auto sim = build({"settle.ke_ratio=1", "settle.min_time=0.001", "settle.check_interval=0.001",
                      "run.end_time=0.01"});
    RunOptions o;
    o.quiet = true;
    CHECK(sim->run(o) == RunStatus::finished);
    CHECK(sim->step_index() == 1000);
}

// Why: without friction no contact exerts a torque, so a particle keeps its placement spin for
// ever and that spin moves nothing; the rest criterion must not wait for it (a frictionless
// Geldart-A pour kept 1.6e-14 J of spin per particle, 2e4 x its threshold, and never came to
// rest). With friction the spin can still become motion, and counts. At 1 ms of free fall the
// translation is 0.5 v^2 / (g d) = 0.0098 m g d and a spin of up to 1000 rad/s per axis
// 0.05 d <w^2> / g = 2.5 m g d, against a threshold of 0.1 m g d.
TEST_CASE("a spin counts towards rest only where friction can turn it into motion") {
    for (const bool friction : {false, true}) {
        CAPTURE(friction);
        auto sim = build({friction ? "geldart_b.mu_f=0.1" : "geldart_b.mu_f=0", "bed.speed=0",
                          "bed.spin=1000", "settle.ke_ratio=0.1", "settle.min_time=0.001",
                          "settle.check_interval=0.001", "run.end_time=0.002"});
        RunOptions o;
        o.quiet = true;
        CHECK(sim->run(o) == RunStatus::finished);
        const BedStats b = bed_stats(sim->world());
        const double mgd = 2525 * std::numbers::pi / 6 * 1.25e-10 * 9.81 * 5e-4; // d_mean 0.5 mm
        CHECK(b.ke_rotation > 0.5 * mgd);
        CHECK(b.ke_per_particle == b.ke_translation + b.ke_rotation);
        if (friction) {
            CHECK(sim->step_index() == 2000); // never at rest: the spins count
            CHECK(b.ke_rest_measure == b.ke_per_particle);
        } else {
            CHECK(sim->step_index() == 1000); // at rest at the first check
            CHECK(b.ke_rest_measure == b.ke_translation);
        }
    }
}

// Why: settle-bed has no gas and no outlet, so its box is closed. A pour that fills a short box,
// started at 0.5 m/s (its top layer reaches the lid within 1 ms), keeps every particle inside
// and ends as a bed, where an open top lost the fastest ones (a PhysicsError from the guard).
TEST_CASE("a pour that fills its box stays inside: the settling box has a lid") {
    auto sim = build({"particles.count=80", "box.width=0.004", "box.depth=0.002",
                      "box.height=0.0035", "bed.speed=0.5", "settle.min_time=1000",
                      "run.end_time=0.02"});
    RunOptions o;
    o.quiet = true;
    CHECK(sim->run(o) == RunStatus::finished);
    const auto x = sim->world().span<particle::Position>();
    const auto& dom = sim->world().get<Domain>();
    double top = 0;
    for (std::size_t i = 0; i < x.size(); ++i)
        top = std::max(top, x(i, 2));
    CHECK(x.size() == 80);
    CHECK(top < dom.hi[2]);
}

// Why: bed height and porosity of a known arrangement: a simple-cubic lattice of touching spheres
// has porosity 1 - pi/6 = 0.4764 and height = layers x d.
TEST_CASE("bed_stats of a cubic lattice") {
    auto sim = build({"particles.count=300", "box.width=0.005", "box.depth=0.005", "bed.gap=0.001",
                      "geldart_b.d_sigma=0", "bed.speed=0"});
    World& w = sim->world();
    auto x = w.span<particle::Position>();
    auto d = w.span<particle::Diameter>();
    // 10 x 10 sites of 0.5 mm in a 5 mm box; 3 layers.
    for (std::size_t i = 0; i < 300; ++i) {
        d[i] = 5e-4;
        x(i, 0) = 2.5e-4 + 5e-4 * double(i % 10);
        x(i, 1) = 2.5e-4 + 5e-4 * double((i / 10) % 10);
        x(i, 2) = 2.5e-4 + 5e-4 * double(i / 100);
    }
    const BedStats b = bed_stats(w);
    CHECK(b.height == doctest::Approx(1.5e-3).scale(0).epsilon(1e-12));
    CHECK(b.porosity == doctest::Approx(1 - std::numbers::pi / 6).epsilon(1e-12));
}

// Why: bench/peers times our DEM on the peers' own settled bed; the import must give exactly the
// positions, diameters, densities and velocities of the file (ids sorted), and the file's box.
TEST_CASE("settle-bed starts from a LAMMPS data file exactly") {
    const fs::path f = fs::temp_directory_path() / "fb_lammps_import.data";
    {
        std::ofstream o(f);
        o << "LAMMPS data file via write_data, test\n\n3 atoms\n2 atom types\n\n"
             "0 0.004 xlo xhi\n0 0.003 ylo yhi\n0 0.01 zlo zhi\n\nAtoms # sphere\n\n"
             "3 1 0.00055 2525 0.0031 0.0012 0.0004 0 0 0\n"
             "1 1 0.0005 2525 0.00025 0.00026 0.00027\n"
             "2 1 4.5e-4 2000 0.001 0.002 0.003 # a comment\n\n"
             "Velocities\n\n2 0.1 0.2 0.3 1 2 3\n1 -0.1 0 0 0 0 0\n3 0 0 -0.01 0 0 5\n";
    }
    auto sim = build({"init.lammps_data=" + f.string()});
    World& w = sim->world();
    REQUIRE(w.particles().size() == 3);
    auto x = w.span<particle::Position>();
    auto v = w.span<particle::Velocity>();
    auto om = w.span<particle::AngularVelocity>();
    auto d = w.span<particle::Diameter>();
    auto m = w.span<particle::Mass>();
    auto id = w.span<particle::Id>();
    // Sorted by id; every number read back exactly (the same decimal -> double conversion).
    CHECK(id[0] == 0);
    CHECK(id[2] == 2);
    CHECK(x(0, 0) == 0.00025);
    CHECK(x(0, 2) == 0.00027);
    CHECK(x(1, 1) == 0.002);
    CHECK(x(2, 0) == 0.0031);
    CHECK(d[0] == 0.0005);
    CHECK(d[1] == 4.5e-4);
    CHECK(d[2] == 0.00055);
    CHECK(v(1, 2) == 0.3);
    CHECK(om(1, 0) == 1.0);
    CHECK(om(2, 2) == 5.0);
    CHECK(m[1] == doctest::Approx(2000 * std::numbers::pi / 6 * 4.5e-4 * 4.5e-4 * 4.5e-4).scale(0).epsilon(1e-15));
    const auto& dom = w.get<Domain>();
    CHECK(dom.hi[0] == 0.004);
    CHECK(dom.hi[1] == 0.003);
    CHECK(dom.hi[2] == 0.01);
    // It runs from there.
    RunOptions o;
    o.quiet = true;
    CHECK(sim->run(o) == RunStatus::finished);
    fs::remove(f);
}

// Why: a bad data file is a user mistake: a ConfigError naming the parameter, before any step.
TEST_CASE("a LAMMPS data file whose atom count disagrees is a ConfigError on init.lammps_data") {
    const fs::path f = fs::temp_directory_path() / "fb_lammps_bad.data";
    {
        std::ofstream o(f);
        o << "title\n\n2 atoms\n\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\nAtoms # sphere\n\n"
             "1 1 0.0005 2525 0.1 0.1 0.1\n";
    }
    try {
        (void)build({"init.lammps_data=" + f.string()});
        FAIL("no error");
    } catch (const ConfigError& e) {
        CHECK(e.key() == "init.lammps_data");
        CHECK(std::string(e.what()).find("the Atoms section has 1") != std::string::npos);
    }
    try {
        (void)build({"init.lammps_data=/nonexistent/bed.data"});
        FAIL("no error");
    } catch (const ConfigError& e) {
        CHECK(e.key() == "init.lammps_data");
    }
    fs::remove(f);
}
