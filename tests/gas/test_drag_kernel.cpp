// The AVX-512 drag loop (systems/coupling/drag_avx512.hpp) against the scalar loop of DragForces.
#include "gas_test_util.hpp"

#include <doctest/doctest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>
#include <random>
#include <vector>

using namespace fb;

namespace {

struct DragResult {
    std::vector<double> fd, fp, fm, km;
};

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// A 7 x 3 x 9 grid with random frozen gas fields (eps from 0.36 to 1, so that Gidaspow's
// combination takes both branches) and 5003 particles: most inside, some outside the grid on
// every side (the stencil clamps), some exactly on cell centres (f = 0) and faces, three sub-steps
// (the first restarts the means, the others add to them). 5003 is not a multiple of 8, and the
// blocks of 2 threads leave remainders: the scalar tail runs too.
DragResult run_drag(const drag::DragModel& law, simd::Kernel kernel) {
    coupling::simd::set_drag_kernel(kernel);
    const Grid g = gas_test::make_grid({7, 3, 9}, {1.1e-3, 0.9e-3, 1.3e-3});
    auto w = gas_test::gas_world(g);
    const std::size_t n = 5003;
    w->add_fields<particle::Position, particle::Velocity, particle::Diameter>();
    w->particles().resize(n);
    std::mt19937 rng(2026);
    std::uniform_real_distribution<double> U(-0.5, 0.5), E(0.36, 1.0), D(4e-4, 6e-4);
    auto x = w->span<particle::Position>();
    auto v = w->span<particle::Velocity>();
    auto dp = w->span<particle::Diameter>();
    for (std::size_t a = 0; a < n; ++a) {
        for (int e = 0; e < 3; ++e) {
            const double L = g.n[e] * g.h[e];
            std::uniform_real_distribution<double> X(-0.1 * L, 1.1 * L);
            x(a, e) = X(rng);
            if (a % 7 == 0) // a cell centre
                x(a, e) = (double(a % std::size_t(g.n[e])) + 0.5) * g.h[e];
            if (a % 11 == 0) // a face
                x(a, e) = double(a % std::size_t(g.n[e] + 1)) * g.h[e];
            v(a, e) = U(rng);
        }
        dp[a] = D(rng);
    }
    auto eps = w->span<gas::VolumeFraction>();
    auto rho = w->span<gas::Density>();
    auto mu = w->span<gas::Viscosity>();
    auto cu = w->span<coupling::CellVelocity>();
    auto gp = w->span<coupling::PressureGradient>();
    for (std::size_t c = 0; c < g.cells(); ++c) {
        eps[c] = c % 5 == 0 ? 1.0 : E(rng);
        rho[c] = 1.2 * (1 + 0.2 * U(rng));
        mu[c] = 1.8e-5 * (1 + 0.2 * U(rng));
        for (int e = 0; e < 3; ++e) {
            cu(c, e) = 2 * U(rng);
            gp(c, e) = 1e4 * U(rng);
        }
    }
    Schedule s(*w);
    Schedule inner(*w, "particles");
    inner.add<coupling::DragForces>(law);
    s.add_subcycle("particles", std::move(inner), 3);
    s.build();
    StepContext ctx;
    ctx.dt = 1e-5;
    s.run_step(ctx);

    DragResult r;
    auto fd = w->span<particle::DragForce>();
    auto fp = w->span<particle::PressureForce>();
    auto fm = w->span<coupling::DragForceMean>();
    auto km = w->span<coupling::DragCoefMean>();
    for (std::size_t a = 0; a < n; ++a) {
        r.km.push_back(km[a]);
        for (int e = 0; e < 3; ++e) {
            r.fd.push_back(fd(a, e));
            r.fp.push_back(fp(a, e));
            r.fm.push_back(fm(a, e));
        }
    }
    return r;
}

} // namespace

// Why: the vector loop is a speed switch (engine/simd_kernel.hpp), so it must give the scalar
// loop's bits for every law: Ergun and Gidaspow's Ergun branch in vectors, Wen-Yu, Beetstra and
// Gidaspow's dilute branch through the law's scalar coefficient per lane. Any reordered operation
// changes the last bits of some of the 5003 x 10 numbers; a wrong lane or a missed tail changes
// far more.
TEST_CASE("AVX-512 and scalar drag loops agree bit for bit for every law") {
    if (!simd::avx512_supported()) {
        MESSAGE("this CPU has no AVX-512: only the scalar drag loop exists here");
        return;
    }
    const simd::Kernel before = coupling::simd::drag_kernel();
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
    for (const auto& name : drag::drag_model_names()) {
        CAPTURE(name);
        const drag::DragModel law = drag::make_drag_model(name);
        const DragResult a = run_drag(law, simd::Kernel::scalar);
        const DragResult b = run_drag(law, simd::Kernel::avx512);
        double scale = 0;
        for (double f : a.fd)
            scale += std::abs(f);
        REQUIRE(scale > 0); // the forces are not all zero
        CHECK(same_bits(a.fd, b.fd));
        CHECK(same_bits(a.fp, b.fp));
        CHECK(same_bits(a.fm, b.fm));
        CHECK(same_bits(a.km, b.km));
    }
    coupling::simd::set_drag_kernel(before);
}

// Why: the porosity map's sort key (drag_avx512.hpp, stencil_bins_avx512) must be Stencil::at's
// bin for every particle, inside, outside on every side, on cell centres and faces, and at a
// non-finite position (-0.5 per axis, the low corner): a wrong bin puts a particle's volume in
// the wrong cells or changes the order of the sums, and then the porosity differs in its bits.
TEST_CASE("AVX-512 and scalar porosity mapping agree bit for bit") {
    if (!simd::avx512_supported()) {
        MESSAGE("this CPU has no AVX-512: only the scalar mapping exists here");
        return;
    }
    const simd::Kernel before = coupling::simd::drag_kernel();
    const Grid g = gas_test::make_grid({7, 3, 9}, {1.1e-3, 0.9e-3, 1.3e-3});
    const std::size_t n = 5003, nc = g.cells();
    std::vector<double> x[3], d(n), f[3], k(n);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> D(4e-4, 6e-4), F(-1e-6, 1e-6);
    for (int e = 0; e < 3; ++e) {
        const double L = g.n[e] * g.h[e];
        std::uniform_real_distribution<double> X(-0.1 * L, 1.1 * L);
        for (std::size_t a = 0; a < n; ++a) {
            double v = X(rng);
            if (a % 7 == 0)
                v = (double(a % std::size_t(g.n[e])) + 0.5) * g.h[e];
            if (a % 11 == 0)
                v = double(a % std::size_t(g.n[e] + 1)) * g.h[e];
            x[e].push_back(v);
            f[e].push_back(F(rng));
        }
    }
    for (std::size_t a = 0; a < n; ++a) {
        d[a] = 0.3 * D(rng); // small spheres: no cell overfills, the clamp stays out of it
        k[a] = 1e-5 * (1 + 1e5 * F(rng));
    }
    x[1][13] = std::numeric_limits<double>::quiet_NaN();
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
    auto map = [&](simd::Kernel kernel) {
        coupling::simd::set_drag_kernel(kernel);
        std::vector<double> eps(nc), fo[3], ko(nc);
        for (auto& v : fo)
            v.assign(nc, 0.0);
        coupling::PorosityLimits lim;
        coupling::MappingWorkspace ws;
        coupling::map_particles_to_cells(
            g, {{x[0].data(), x[1].data(), x[2].data()}, d.data(), {f[0].data(), f[1].data(), f[2].data()}, k.data(), n},
            {eps.data(), {fo[0].data(), fo[1].data(), fo[2].data()}, ko.data()}, lim, ws);
        return std::pair{ws.bin, ws.sorted};
    };
    const auto a = map(simd::Kernel::scalar);
    const auto b = map(simd::Kernel::avx512);
    coupling::simd::set_drag_kernel(before);
    CHECK(a.first == b.first);
    CHECK(same_bits(a.second, b.second));
    // The NaN particle's bin is the low corner's (base -1 on the axis of the NaN, as Stencil::at).
    const coupling::Stencil s = coupling::Stencil::at(g, x[0][13], x[1][13], x[2][13]);
    CHECK(s.b[1] == -1);
}

// Why: GasToCells' rows (systems/coupling/cell_rows.hpp) run 8 wide with AVX-512 where the drag
// loop does; they must give the baseline rows' bits, and the rows next to a pressure outlet (the
// general loop) must be untouched by the choice. A 13-cell row (pieces of 1, 11 and 1 cells),
// walls, a wider inlet, an outlet on part of the top.
TEST_CASE("AVX-512 and scalar cell velocity and pressure gradient agree bit for bit") {
    if (!simd::avx512_supported()) {
        MESSAGE("this CPU has no AVX-512: only the scalar rows exist here");
        return;
    }
    const Grid g = gas_test::make_grid({13, 5, 6}, {1.1e-3, 0.9e-3, 1.3e-3});
    gas::GasBoundary bc;
    auto top = gas_test::outlet(g, gas::BoundaryFace::z_hi);
    top.a = {3, 10};
    bc.patches = {gas_test::inlet(g, gas::BoundaryFace::z_lo, 0.2), top};
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> U(-1.0, 1.0);
    std::vector<double> p(g.cells()), u[3];
    for (double& v : p)
        v = 101325.0 + 50.0 * U(rng);
    for (int d = 0; d < 3; ++d) {
        u[d].resize(g.faces(d));
        for (double& v : u[d])
            v = U(rng);
    }
    const simd::Kernel before = coupling::simd::drag_kernel();
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
    auto cells = [&](simd::Kernel kernel) {
        coupling::simd::set_drag_kernel(kernel);
        std::vector<double> cu[3], gp[3];
        for (int d = 0; d < 3; ++d) {
            cu[d].assign(g.cells(), -1.0);
            gp[d].assign(g.cells(), -1.0);
        }
        coupling::GasToCells::gas_to_cells(g, bc, p.data(), {u[0].data(), u[1].data(), u[2].data()},
                                           {cu[0].data(), cu[1].data(), cu[2].data()},
                                           {gp[0].data(), gp[1].data(), gp[2].data()});
        std::vector<double> all;
        for (int d = 0; d < 3; ++d) {
            all.insert(all.end(), cu[d].begin(), cu[d].end());
            all.insert(all.end(), gp[d].begin(), gp[d].end());
        }
        return all;
    };
    const auto a = cells(simd::Kernel::scalar);
    const auto b = cells(simd::Kernel::avx512);
    coupling::simd::set_drag_kernel(before);
    CHECK(same_bits(a, b));
    // Every cell written (none left at the -1 the arrays started with) and the gradients not all 0.
    CHECK(std::find(a.begin(), a.end(), -1.0) == a.end());
    double gmax = 0;
    for (std::size_t c = 3 * g.cells(); c < a.size(); ++c)
        gmax = std::max(gmax, std::abs(a[c]));
    CHECK(gmax > 0);
}
