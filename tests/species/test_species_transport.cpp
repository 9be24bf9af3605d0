// Species transport driven by prescribed gas fields (SPEC.md §2 "species", §8 "convection-
// diffusion of a tracer pulse", "exact conservation of tracer mass").
#include "species_harness.hpp"

#include "systems/species/face_row.hpp"

#include <doctest/doctest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>

using namespace fb;
using namespace fb::species;
using namespace fb::species::test;

namespace {

SpeciesSet binary(double D) {
    auto set = make_species_set({});
    set.diffusivity[1] = D;
    return set;
}

// 1D plug flow u = 1 m/s, eps rho = 1 kg/m^3, on [0, 1] m with N cells; inlet x- with y_in, outlet
// x+. Starts from exact(x, t0), runs to t1 at Courant number C; returns the L1 error at t1.
double run_1d(int N, double C, double D, double t0, double t1, double y_in,
              const std::function<double(double, double)>& exact, double* y_min = nullptr,
              double* y_max = nullptr) {
    const double L = 1.0, u = 1.0, A = 1e-4;
    const double h = L / N;
    Harness hs({N, 1, 1}, {h, 0.01, 0.01}, binary(D), {1.0, 0.0});
    auto& g = hs.grid();
    hs.boundary().patches = {
        whole_face(g, gas::BoundaryFace::x_lo, gas::BoundaryType::velocity_inlet,
                   {1.0 - y_in, y_in}),
        whole_face(g, gas::BoundaryFace::x_hi, gas::BoundaryType::pressure_outlet)};
    for (int f = 0; f <= N; ++f)
        hs.flux(0)[f] = u * 1.0 * A;
    for (int c = 0; c < N; ++c) {
        hs.m_old()[c] = hs.m_new()[c] = 1.0;
        hs.y<1>()[c] = exact((c + 0.5) * h, t0);
    }
    const auto steps = static_cast<int>(std::lround((t1 - t0) / (C * h / u)));
    const double dt = (t1 - t0) / steps;
    double lo = 1, hi = 0;
    for (int n = 0; n < steps; ++n) {
        hs.step(t0 + n * dt, dt, n);
        for (int c = 0; c < N; ++c) {
            lo = std::min(lo, hs.y<1>()[c]);
            hi = std::max(hi, hs.y<1>()[c]);
        }
    }
    if (y_min)
        *y_min = lo;
    if (y_max)
        *y_max = hi;
    double err = 0;
    for (int c = 0; c < N; ++c)
        err += h * std::abs(hs.y<1>()[c] - exact((c + 0.5) * h, t1));
    return err;
}

// Random, continuity-consistent gas step on a box with walls at x, y, an inlet at z- and an outlet
// at z+ (with backflow): eps rho in [0.4, 1.6] kg/m^3, interior fluxes of both signs, scaled so that
// the Courant number (outflow mass per step over the smaller cell mass) is `target`.
double random_step(Harness& hs, std::mt19937_64& rng, double dt, double target,
                   bool keep_old_mass = false) {
    const Grid& g = hs.grid();
    std::uniform_real_distribution<double> U(0.0, 1.0);
    if (!keep_old_mass)
        for (std::size_t c = 0; c < g.cells(); ++c)
            hs.m_old()[c] = 0.4 + 1.2 * U(rng);
    for (int d = 0; d < 3; ++d) {
        std::array<int, 3> m = g.n;
        m[d] += 1;
        for (int c2 = 0; c2 < m[2]; ++c2)
            for (int c1 = 0; c1 < m[1]; ++c1)
                for (int c0 = 0; c0 < m[0]; ++c0) {
                    const int a = d == 0 ? c0 : d == 1 ? c1 : c2;
                    double F = 2 * U(rng) - 1;
                    if (a == 0 || a == g.n[d])
                        F = d < 2 ? 0.0 : (a == 0 ? U(rng) : 1.3 * U(rng) - 0.3);
                    hs.flux(d)[c0 + m[0] * (c1 + m[1] * c2)] = F;
                }
    }
    auto courant = [&] {
        hs.close_continuity(dt);
        double C = 0;
        const std::size_t nx = g.n[0], ny = g.n[1];
        for (std::size_t c = 0; c < g.cells(); ++c) {
            const std::size_t i = c % nx, j = (c / nx) % ny, k = c / (nx * ny);
            const double out = std::max(0.0, -hs.flux(0)[i + (nx + 1) * (j + ny * k)]) +
                               std::max(0.0, hs.flux(0)[i + 1 + (nx + 1) * (j + ny * k)]) +
                               std::max(0.0, -hs.flux(1)[i + nx * (j + (ny + 1) * k)]) +
                               std::max(0.0, hs.flux(1)[i + nx * (j + 1 + (ny + 1) * k)]) +
                               std::max(0.0, -hs.flux(2)[c]) +
                               std::max(0.0, hs.flux(2)[c + nx * ny]);
            C = std::max(C, out * dt / (std::min(hs.m_old()[c], hs.m_new()[c]) * g.volume()));
        }
        return C;
    };
    auto scale = [&](double s) {
        for (int d = 0; d < 3; ++d)
            for (std::size_t f = 0; f < g.faces(d); ++f)
                hs.flux(d)[f] *= s;
    };
    double C = courant();
    for (int it = 0; it < 30; ++it) { // fixed point: scale F until C = target
        scale(target / C);
        C = courant();
    }
    while (C > target) { // end on the safe side of the target
        scale(1 - 1e-12);
        C = courant();
    }
    hs.close_continuity(dt);
    return C;
}

void print_orders(const char* what, const double* e) {
    std::printf("%s: L1 errors %.3e %.3e %.3e, orders %.3f %.3f\n", what, e[0], e[1], e[2],
                std::log2(e[0] / e[1]), std::log2(e[1] / e[2]));
}

} // namespace

// Why: the erfc front is the exact solution of 1D convection-diffusion from a step; refining dx and
// dt together at fixed Courant number 0.4 measures the space-time order of the whole step
// (van Leer TVD + SSP-RK2 + Crank-Nicolson; the Lie splitting is exact here because constant-
// coefficient convection and diffusion commute). Expected order 2; the next error term is
// O(h^3) / O(h^2) ~ h / width (width 2 sqrt(D t0) = 0.02 m = 8 cells at the coarsest level), which
// moves the measured order by less than log2(1 + 1/8) ~ 0.17, so each order must be in [1.8, 2.3].
// The diffusion number 2 D dt / h^2 stays <= 1.3 < 2, so theta = 1/2 at every level.
TEST_CASE("erfc tracer front in plug flow: second order at fixed Courant number") {
    const double D = 1e-3, x0 = 0.25, t0 = 0.1, t1 = 0.5;
    auto exact = [&](double x, double t) {
        return 0.5 * std::erfc((x - x0 - t) / (2 * std::sqrt(D * t)));
    };
    double e[3];
    for (int l = 0; l < 3; ++l)
        e[l] = run_1d(400 << l, 0.4, D, t0, t1, 1.0, exact);
    print_orders("erfc front (N = 400, 800, 1600, C = 0.4)", e);
    CHECK(std::log2(e[0] / e[1]) > 1.8);
    CHECK(std::log2(e[1] / e[2]) > 1.8);
    CHECK(std::log2(e[1] / e[2]) < 2.3);
}

// Why: a Gaussian pulse keeps its mass while spreading, sigma^2 = sigma0^2 + 2 D (t - t0), peak
// a0 sigma0 / sigma. Its maximum is a smooth extremum, where every TVD limiter clips to first order
// in a region O(h) wide (LeVeque 2002, §6.12): the L1 order lies between 1.5 and 2, so each
// measured order must exceed 1.5; the error must also shrink at every level.
TEST_CASE("Gaussian pulse in plug flow against the analytical solution") {
    const double D = 1e-3, x0 = 0.3, t0 = 0.1, t1 = 0.5, s0 = 0.03, a0 = 0.5;
    auto exact = [&](double x, double t) {
        const double s2 = s0 * s0 + 2 * D * (t - t0);
        const double xi = x - x0 - (t - t0);
        return a0 * s0 / std::sqrt(s2) * std::exp(-xi * xi / (2 * s2));
    };
    double e[3];
    for (int l = 0; l < 3; ++l)
        e[l] = run_1d(400 << l, 0.4, D, t0, t1, 0.0, exact);
    print_orders("Gaussian pulse (N = 400, 800, 1600, C = 0.4)", e);
    CHECK(std::log2(e[0] / e[1]) > 1.5);
    CHECK(std::log2(e[1] / e[2]) > 1.5);
}

// Why: the boundedness proof (header of species_transport.hpp) allows outflow mass per step up to
// half the cell mass. A discontinuous front with no diffusion at exactly C = 0.5 must stay in
// [0, 1]; the only tolerance is round-off of the update (a few ulps of 1).
TEST_CASE("sharp front at the largest allowed Courant number stays in [0, 1]") {
    double lo = 0, hi = 0;
    auto step_profile = [](double x, double) { return x < 0.2 ? 1.0 : 0.0; };
    run_1d(200, 0.5, 0.0, 0.0, 0.5, 1.0, step_profile, &lo, &hi);
    std::printf("sharp front at C = 0.5: min %.3e, max - 1 %.3e\n", lo, hi - 1.0);
    CHECK(lo >= -1e-15);
    CHECK(hi <= 1.0 + 1e-15);
}

// Why: 3D, compressible, porosity-varying random flow at C = 0.5 with a random composition of
// three species: each new value is a convex combination of old neighbour values, so no value may
// leave the initial [min, max] of any species, including the closing one (up to round-off).
TEST_CASE("random compressible flow at C = 0.5: no new extrema for any species") {
    auto set = make_species_set(config_of({"N2", "CO2", "O2"}));
    Harness hs({8, 6, 5}, {1e-3, 1e-3, 1e-3}, set, {0.5, 0.3, 0.2});
    auto& g = hs.grid();
    hs.boundary().patches = {
        whole_face(g, gas::BoundaryFace::z_lo, gas::BoundaryType::velocity_inlet, {0.6, 0.25, 0.15}),
        whole_face(g, gas::BoundaryFace::z_hi, gas::BoundaryType::pressure_outlet)};
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    for (std::size_t c = 0; c < g.cells(); ++c) {
        hs.y<1>()[c] = 0.1 + 0.2 * U(rng);
        hs.y<2>()[c] = 0.1 + 0.3 * U(rng);
    }
    // Bounds: y1 in [0.1, 0.3], y2 in [0.1, 0.4], y0 in [0.3, 0.8]; the inlet (0.6, 0.25, 0.15)
    // lies inside them.
    double worst = 0;
    for (int n = 0; n < 30; ++n) {
        const double C = random_step(hs, rng, 1e-5, 0.5 * (1 - 1e-9));
        REQUIRE(C > 0.4999);
        hs.step(n * 1e-5, 1e-5, n);
        REQUIRE(hs.transport.diagnostics().substeps == 1);
        for (std::size_t c = 0; c < g.cells(); ++c) {
            const double y1 = hs.y<1>()[c], y2 = hs.y<2>()[c], y0 = 1 - y1 - y2;
            worst = std::max({worst, 0.1 - y1, y1 - 0.3, 0.1 - y2, y2 - 0.4, 0.3 - y0, y0 - 0.8});
        }
    }
    std::printf("random flow C = 0.5: largest excursion beyond the initial bounds %.3e\n", worst);
    CHECK(worst <= 1e-15);
}

// Why: uniform composition must stay uniform in any continuity-consistent flow (SPEC.md §2): the
// discrete update reproduces continuity times y. Error budget: 20 steps x 2 stages x ~10 roundings
// of 1.1e-16 relative -> 4.4e-14; tolerance 1e-13. Diffusion is on (uniform => zero residual).
TEST_CASE("uniform composition stays uniform in random compressible flow with varying eps rho") {
    auto set = make_species_set(config_of({"N2", "CO2", "O2"}));
    Harness hs({8, 6, 5}, {1e-3, 1e-3, 1e-3}, set, {0.5, 0.3, 0.2});
    auto& g = hs.grid();
    hs.boundary().patches = {
        whole_face(g, gas::BoundaryFace::z_lo, gas::BoundaryType::velocity_inlet, {0.5, 0.3, 0.2}),
        whole_face(g, gas::BoundaryFace::z_hi, gas::BoundaryType::pressure_outlet)};
    std::mt19937_64 rng(11);
    double dev = 0;
    int substeps = 0;
    for (int n = 0; n < 20; ++n) {
        random_step(hs, rng, 1e-5, n % 2 ? 0.45 : 0.9); // even steps sub-cycle (C = 0.9 -> 2)
        hs.step(n * 1e-5, 1e-5, n);
        substeps = std::max(substeps, hs.transport.diagnostics().substeps);
        for (std::size_t c = 0; c < g.cells(); ++c)
            dev = std::max({dev, std::abs(hs.y<1>()[c] - 0.3), std::abs(hs.y<2>()[c] - 0.2)});
    }
    std::printf("uniform composition: max deviation %.3e after 20 steps (max sub-steps %d)\n", dev,
                substeps);
    CHECK(substeps >= 2);
    CHECK(dev <= 1e-13);
}

// Why: tracer bookkeeping (SPEC.md §4): injected = inside + out. The inside is an independent sum
// over cells; injected and out come from the boundary fluxes. The scheme is in flux form, so they
// agree to round-off of O(1e-16 x steps) relative, plus the diffusion solve's residual
// (tolerance 1e-13); the required 1e-10 leaves three orders of margin.
TEST_CASE("tracer mass conservation: injected = inside + out") {
    auto set = binary(1.65e-5 * 1e3); // a large D so that the diffusion solve does real work
    Harness hs({8, 6, 5}, {1e-3, 1e-3, 1e-3}, set, {1.0, 0.0});
    auto& g = hs.grid();
    hs.boundary().patches = {
        whole_face(g, gas::BoundaryFace::z_lo, gas::BoundaryType::velocity_inlet, {0.0, 1.0}),
        whole_face(g, gas::BoundaryFace::z_hi, gas::BoundaryType::pressure_outlet)};
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    for (std::size_t c = 0; c < g.cells(); ++c)
        hs.m_old()[c] = 0.4 + 1.2 * U(rng);
    for (int n = 0; n < 40; ++n) {
        if (n > 0)
            for (std::size_t c = 0; c < g.cells(); ++c)
                hs.m_old()[c] = hs.m_new()[c]; // the next gas step starts where this one ended
        random_step(hs, rng, 1e-5, 0.3, true);
        hs.step(n * 1e-5, 1e-5, n);
    }
    const auto& b = hs.w->get<TracerBudget>();
    const double inside = tracer_inside(*hs.w, 1);
    const double rel = (b.initial[0] + b.injected[0] - inside - b.out[0]) / b.injected[0];
    std::printf("tracer budget: injected %.6e kg, inside %.6e kg, out %.6e kg, rel. error %.2e, "
                "CG iterations %d\n",
                b.injected[0], inside, b.out[0], rel, hs.transport.diagnostics().solver_iterations);
    CHECK(b.initial[0] == 0.0);
    CHECK(b.injected[0] > 0.0);
    CHECK(b.out[0] != 0.0);
    CHECK(std::abs(rel) <= 1e-10);
}

// Why: D three times larger must not cut the time step: the implicit solve stays bounded and
// converges at a diffusion number (dt sum K / (M V) = 60) far beyond any explicit limit (theta moves toward 1).
TEST_CASE("implicit diffusion at diffusion number 60 stays bounded") {
    auto set = binary(1.0); // D dt / h^2 = 1 * 1e-5 / 1e-6 = 10 per direction
    Harness hs({8, 6, 5}, {1e-3, 1e-3, 1e-3}, set, {1.0, 0.0});
    for (std::size_t c = 0; c < hs.grid().cells(); ++c) {
        hs.m_old()[c] = hs.m_new()[c] = 1.0;
        hs.y<1>()[c] = c % 7 == 0 ? 1.0 : 0.0;
    }
    hs.step(0, 1e-5);
    const auto& dg = hs.transport.diagnostics();
    double lo = 1, hi = 0;
    for (std::size_t c = 0; c < hs.grid().cells(); ++c) {
        lo = std::min(lo, hs.y<1>()[c]);
        hi = std::max(hi, hs.y<1>()[c]);
    }
    std::printf("diffusion number 60: theta %.4f, CG iterations %d, y in [%.3e, %.6f]\n", dg.theta,
                dg.solver_iterations, lo, hi);
    CHECK(dg.solver_converged);
    CHECK(dg.theta > 0.98); // 1 - 1/lambda with lambda = 60
    CHECK(lo >= -1e-12);    // the solve's tolerance, 1e-13 on y, scaled by the condition number
    CHECK(hi <= 1.0);
}

// Why: determinism (STYLE.md §11): 1 and 2 threads must give bit-identical fractions; the grid
// has more cells than one block so the loops really split.
TEST_CASE("bit-identical with 1 and 2 threads") {
    auto run = [](int threads) {
        tbb::global_control gc(tbb::global_control::max_allowed_parallelism, threads);
        auto set = make_species_set(config_of({"N2", "CO2", "O2"}));
        set.diffusivity[1] *= 100;
        Harness hs({16, 16, 16}, {1e-3, 1e-3, 1e-3}, set, {1.0, 0.0, 0.0});
        auto& g = hs.grid();
        hs.boundary().patches = {
            whole_face(g, gas::BoundaryFace::z_lo, gas::BoundaryType::velocity_inlet, {0.2, 0.5, 0.3}),
            whole_face(g, gas::BoundaryFace::z_hi, gas::BoundaryType::pressure_outlet)};
        std::mt19937_64 rng(5);
        for (int n = 0; n < 5; ++n) {
            random_step(hs, rng, 1e-5, 0.4);
            hs.step(n * 1e-5, 1e-5, n);
        }
        std::vector<double> out(hs.y<1>(), hs.y<1>() + g.cells());
        out.insert(out.end(), hs.y<2>(), hs.y<2>() + g.cells());
        out.push_back(hs.w->get<TracerBudget>().injected[0]);
        return out;
    };
    const auto a = run(1), b = run(2);
    CHECK(a == b);
}

// Why: the vector face rows (systems/species/face_row.hpp) are a speed switch, so they must give
// the face-by-face loop's bits: a reordered operation, a wrong far-upwind cell or a missed
// remainder changes the fractions. One transported species (the rows' case), a row of 13 cells
// (runs of 1, 9 and 1 interior x faces, remainders of the 8-wide loop), 5 and 6 cells in y and z
// (rows with and without the far cell on either side), fluxes of both signs and some exactly 0,
// a nozzle inside a wider inlet, and diffusion on.
TEST_CASE("AVX-512 and baseline species face rows agree bit for bit") {
    if (!simd::avx512_supported()) {
        MESSAGE("this CPU has no AVX-512: only the baseline rows exist here");
        return;
    }
    const simd::Kernel before = species_kernel();
    auto run = [](simd::Kernel kernel) {
        set_species_kernel(kernel);
        tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
        auto set = make_species_set(config_of({"N2", "CO2"}));
        set.diffusivity[1] *= 10;
        Harness hs({13, 5, 6}, {1e-3, 1e-3, 1e-3}, set, {0.7, 0.3});
        auto& g = hs.grid();
        auto nozzle = whole_face(g, gas::BoundaryFace::z_lo, gas::BoundaryType::velocity_inlet, {0.0, 1.0});
        nozzle.a = {4, 9};
        nozzle.b = {1, 4};
        hs.boundary().patches = {
            whole_face(g, gas::BoundaryFace::z_lo, gas::BoundaryType::velocity_inlet, {1.0, 0.0}),
            nozzle, whole_face(g, gas::BoundaryFace::z_hi, gas::BoundaryType::pressure_outlet)};
        std::mt19937_64 rng(11);
        std::uniform_real_distribution<double> U(0.0, 1.0);
        for (std::size_t c = 0; c < g.cells(); ++c)
            hs.y<1>()[c] = 0.5 * U(rng) * U(rng);
        for (int n = 0; n < 5; ++n) {
            random_step(hs, rng, 1e-5, 0.45);
            for (int d = 0; d < 3; ++d) // some faces without flow
                for (std::size_t f = 7; f < g.faces(d); f += 17)
                    hs.flux(d)[f] = 0.0;
            hs.close_continuity(1e-5);
            hs.step(n * 1e-5, 1e-5, n);
        }
        std::vector<double> out(hs.y<1>(), hs.y<1>() + g.cells());
        out.push_back(hs.w->get<TracerBudget>().injected[0]);
        out.push_back(hs.w->get<TracerBudget>().out[0]);
        return out;
    };
    const auto a = run(simd::Kernel::scalar);
    const auto b = run(simd::Kernel::avx512);
    set_species_kernel(before);
    REQUIRE(a.size() == b.size());
    CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

// Why: a gas step that breaks continuity would silently destroy uniformity; it must stop the run.
TEST_CASE("inconsistent gas fields raise a PhysicsError") {
    Harness hs({4, 4, 4}, {1e-3, 1e-3, 1e-3}, binary(1e-5), {1.0, 0.0});
    for (std::size_t c = 0; c < hs.grid().cells(); ++c) {
        hs.m_old()[c] = 1.0;
        hs.m_new()[c] = 1.001;
    }
    CHECK_THROWS_AS(hs.step(0, 1e-5), PhysicsError);
}
