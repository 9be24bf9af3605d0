// Every registered scenario must run its smoke preset end to end with full output: the run
// directory gets the resolved parameters, the CSV series, VTK files and a final checkpoint that
// reads back. Physical sanity per scene is checked in the scene's own tests.
#include "components/dem_fields.hpp"
#include "engine/checkpoint.hpp"
#include "scenarios/scenario.hpp"

#include <doctest/doctest.h>
#include <spdlog/spdlog.h>

#include <filesystem>

using namespace fb;
namespace fs = std::filesystem;

TEST_CASE("every scenario's smoke preset runs with output") {
    spdlog::set_level(spdlog::level::warn);
    for (const auto& s : scenarios()) {
        CAPTURE(s.name);
        REQUIRE_MESSAGE(s.presets.count("smoke"), "scenario has no smoke preset");
        ParamSources src;
        src.preset = "smoke";
        auto sim = s.build(resolve_params(s, src));
        const fs::path dir = fs::path("smoke_runs") / s.name;
        fs::remove_all(dir);
        RunOptions opt;
        opt.out_dir = dir.string();
        opt.quiet = true;
        CHECK(sim->run(opt) == RunStatus::finished);
        CHECK(fs::exists(dir / "params.toml"));
        CHECK(fs::file_size(dir / "series.csv") > 0);
        CHECK(fs::exists(dir / "checkpoints" / "latest.ckpt"));
        CHECK(read_checkpoint_header((dir / "checkpoints" / "latest.ckpt").string()).scenario ==
              s.name);
    }
}

// Why: dem.front_back_walls=auto follows the gas walls: the Geldart-A bubble cases have free-slip
// gas walls front and back (SPEC.md §3) and get frictionless particle walls there; the Geldart-B
// cases (no-slip gas walls) keep the class's friction; an explicit choice overrides either.
TEST_CASE("dem.front_back_walls: auto follows the scene's gas walls") {
    spdlog::set_level(spdlog::level::warn);
    auto walls = [](const char* scenario, std::vector<std::string> sets) {
        const Scenario& s = find_scenario(scenario);
        ParamSources src;
        src.preset = "smoke";
        src.sets = std::move(sets);
        auto sim = s.build(resolve_params(s, src));
        return sim->world().get<dem::Walls>();
    };
    const auto a = walls("geldart-a-bubble", {});
    CHECK(a.frictionless[2]);
    CHECK(a.frictionless[3]);
    CHECK(!a.frictionless[0]);
    CHECK(!a.frictionless[4]);
    const auto b = walls("geldart-b-bubble", {});
    CHECK(!b.frictionless[2]);
    CHECK(!b.frictionless[3]);
    CHECK(!walls("geldart-a-bubble", {"dem.front_back_walls=friction"}).frictionless[2]);
    CHECK(walls("geldart-b-bubble", {"dem.front_back_walls=frictionless"}).frictionless[3]);
}
