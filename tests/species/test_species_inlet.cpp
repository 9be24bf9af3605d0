// The inlet of the coupled gas and species steps: what a velocity inlet injects.
#include "systems/species/species_setup.hpp"
#include "tests/gas/gas_test_util.hpp"
#include "tests/species/species_harness.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <utility>

using namespace fb;
using namespace fb::species;

// Why: an inlet blows in its own gas. The mass that crosses an inlet face is the inlet gas's
// density at the cell's pressure times U A; with the cell's density instead, a CO2 nozzle blowing
// into N2 injected 28/44 of its CO2 at first, and the amount depended on how fast the tracer
// diffused away from the nozzle (-5.9 % with 3 D in the Geldart-A bubble case, VALIDATION 2d).
// Pure CO2 at 0.05 m/s into an N2 column, 200 gas steps: the injected CO2 is
// sum over steps and faces of p_cell M_CO2 / (R T) U A dt (the pressure at the start of each
// step) to round-off (1e-12: ~800 terms, one rounding each), with D and with 10 D.
TEST_CASE("an inlet injects rho_in U A of its own gas, whatever the diffusivity") {
    constexpr double u = 0.05, dt = 1e-4, h = 1e-3;
    auto run = [&](double factor) {
        const Grid g = gas_test::make_grid({2, 2, 10}, {h, h, h});
        auto w = gas_test::gas_world(g);
        auto cfg = test::config_of({"N2", "CO2"});
        cfg.diffusivity_factor = factor;
        const auto set = make_species_set(cfg);
        install_species(*w, set);
        auto& bc = w->get<gas::GasBoundary>();
        auto in = gas_test::inlet(g, gas::BoundaryFace::z_lo, u);
        in.schedule = {{0.0, u, {0.0, 1.0}}};
        bc.patches = {in, gas_test::outlet(g, gas::BoundaryFace::z_hi)};
        describe_inlet_gas(bc, set);
        Schedule s(*w);
        s.add<gas::GasStep>();
        add_species_systems(s);
        s.build();
        const auto& par = w->get<gas::GasParams>();
        const double rt = par.gas_constant * par.temperature;
        double expected = 0, t = 0;
        std::int64_t k = 0;
        for (int step = 0; step < 200; ++step) {
            auto p = w->span<gas::Pressure>();
            for (std::size_t c = 0; c < 4; ++c) // the bottom layer's cells
                expected += p[c] * set.molar_mass[1] / rt * u * (h * h) * dt;
            gas_test::run_steps(s, 1, dt, t, k);
        }
        // The tracer has left the bottom cells by diffusion (more with 10 D), so their own
        // density is below the inlet gas's: the test tells the two apart.
        const double y_bottom = w->span<MassFraction<1>>()[0];
        return std::pair{expected, std::pair{w->get<TracerBudget>().injected[0], y_bottom}};
    };
    const auto [e1, r1] = run(1.0);
    const auto [e10, r10] = run(10.0);
    MESSAGE("injected CO2 " << r1.first << " kg (D), " << r10.first << " kg (10 D); expected "
                            << e1 << ", " << e10 << "; bottom-cell y_CO2 " << r1.second << ", "
                            << r10.second);
    CHECK(r1.second < 0.99);
    CHECK(r10.second < r1.second);
    CHECK(std::abs(r1.first / e1 - 1) < 1e-12);
    CHECK(std::abs(r10.first / e10 - 1) < 1e-12);
    // The two runs differ only through their cell pressures (4e-4). With the cell's density the
    // inlet injected 27 % and 30 % less than this, and 10 D 4.1 % less than D (checked).
    CHECK(std::abs(r10.first / r1.first - 1) < 2e-3);
}
