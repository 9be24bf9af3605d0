// The gas predictor's AVX-512 rows (systems/gas/predictor_row.hpp) against its baseline rows.
#include "gas_test_util.hpp"

#include "systems/gas/predictor_row.hpp"

#include <doctest/doctest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

using namespace fb;
using namespace fb::gas_test;
using gas::BoundaryFace;
using gas::BoundaryType;

namespace {

struct GasResult {
    std::vector<double> p, rho, mass, u[3], flux[3];
};

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

template <class C>
std::vector<double> copy_of(World& w) {
    auto s = w.span<C>().span();
    return {s.begin(), s.end()};
}

template <class C>
void randomise(World& w, std::mt19937& rng, double lo, double hi) {
    std::uniform_real_distribution<double> R(lo, hi);
    for (double& v : w.span<C>().span())
        v += R(rng);
}

// A 13 x 4 x 11 grid (rows of 11 interior x faces and 12 cells: neither a multiple of 8, so the
// vector rows' remainder runs) with every kind of boundary: a nozzle patch inside a wider inlet
// below, an outlet above, no-slip walls in x, free-slip walls in y. Random porosity 0.36-1, a
// random velocity field with both signs everywhere (so the limiter takes every branch), random
// drag reaction; five gas steps.
GasResult run_gas(simd::Kernel kernel) {
    gas::set_gas_kernel(kernel);
    const Grid g = make_grid({12, 4, 11}, {1e-3, 1.2e-3, 0.9e-3});
    auto w = gas_world(g, mu_n2, {0, 0, -9.81});
    auto& bc = w->get<gas::GasBoundary>();
    auto nozzle = inlet(g, BoundaryFace::z_lo, 0.6);
    nozzle.a = {4, 8};
    nozzle.b = {1, 3};
    bc.patches = {inlet(g, BoundaryFace::z_lo, 0.1), nozzle, outlet(g, BoundaryFace::z_hi),
                  whole_face(g, BoundaryFace::x_lo, BoundaryType::no_slip_wall),
                  whole_face(g, BoundaryFace::x_hi, BoundaryType::no_slip_wall),
                  whole_face(g, BoundaryFace::y_lo, BoundaryType::free_slip_wall),
                  whole_face(g, BoundaryFace::y_hi, BoundaryType::free_slip_wall)};
    std::mt19937 rng(2026);
    std::uniform_real_distribution<double> E(0.36, 1.0);
    for (double& e : w->span<gas::VolumeFraction>().span())
        e = E(rng);
    gas::sync_gas_state(*w);
    gas::set_uniform_velocity(*w, {0, 0, 0.1});
    randomise<gas::VelocityX>(*w, rng, -0.2, 0.2);
    randomise<gas::VelocityY>(*w, rng, -0.2, 0.2);
    randomise<gas::VelocityZ>(*w, rng, -0.2, 0.2);
    randomise<gas::MassFluxX>(*w, rng, -2e-7, 2e-7);
    randomise<gas::MassFluxY>(*w, rng, -2e-7, 2e-7);
    randomise<gas::MassFluxZ>(*w, rng, -2e-7, 2e-7);
    randomise<coupling::SolidDragForce>(*w, rng, -5e3, 5e3);
    randomise<coupling::SolidDragCoef>(*w, rng, 0, 2e5);
    Schedule s(*w);
    s.add<gas::GasStep>();
    s.build();
    double t = 0;
    std::int64_t k = 0;
    run_steps(s, 5, 1e-5, t, k);
    GasResult r;
    r.p = copy_of<gas::Pressure>(*w);
    r.rho = copy_of<gas::Density>(*w);
    r.mass = copy_of<gas::CellMass>(*w);
    r.u[0] = copy_of<gas::VelocityX>(*w);
    r.u[1] = copy_of<gas::VelocityY>(*w);
    r.u[2] = copy_of<gas::VelocityZ>(*w);
    r.flux[0] = copy_of<gas::MassFluxX>(*w);
    r.flux[1] = copy_of<gas::MassFluxY>(*w);
    r.flux[2] = copy_of<gas::MassFluxZ>(*w);
    return r;
}

} // namespace

// Why: the vector rows are a speed switch (engine/simd_kernel.hpp), so they must give the
// baseline rows' bits: a reordered operation, a contracted multiply-add or a wrong offset changes
// the last bits of some of the velocities after five steps (and the pressure through them); a
// missed remainder changes whole faces.
TEST_CASE("AVX-512 and baseline gas predictor rows agree bit for bit") {
    if (!simd::avx512_supported()) {
        MESSAGE("this CPU has no AVX-512: only the baseline predictor rows exist here");
        return;
    }
    const simd::Kernel before = gas::gas_kernel();
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
    const GasResult a = run_gas(simd::Kernel::scalar);
    const GasResult b = run_gas(simd::Kernel::avx512);
    gas::set_gas_kernel(before);
    double du = 0;
    for (double u : a.u[0])
        du = std::max(du, std::abs(u));
    REQUIRE(du > 0.05); // the field is not at rest
    CHECK(same_bits(a.p, b.p));
    CHECK(same_bits(a.rho, b.rho));
    CHECK(same_bits(a.mass, b.mass));
    for (int d = 0; d < 3; ++d) {
        CAPTURE(d);
        CHECK(same_bits(a.u[d], b.u[d]));
        CHECK(same_bits(a.flux[d], b.flux[d]));
    }
}
