// Porosity mapping and the interphase momentum balance.
#include "gas_test_util.hpp"

#include <doctest/doctest.h>

#include <numbers>
#include <random>
#include <vector>

using namespace fb;

namespace {
struct Bed {
    std::vector<double> x[3], d, f[3], k;
    std::size_t n() const { return d.size(); }
    coupling::MappingInput in() const {
        return {{x[0].data(), x[1].data(), x[2].data()}, d.data(), {f[0].data(), f[1].data(), f[2].data()}, k.data(), d.size()};
    }
};
struct Out {
    std::vector<double> eps, f[3], k;
    explicit Out(std::size_t nc) : eps(nc), k(nc) { for (auto& v : f) v.assign(nc, 0); }
    coupling::MappingOutput out() { return {eps.data(), {f[0].data(), f[1].data(), f[2].data()}, k.data()}; }
};
double vol(double d) { return std::numbers::pi / 6 * d * d * d; }

Bed random_bed(const Grid& g, std::size_t n, double d, unsigned seed) {
    Bed b;
    std::mt19937 rng(seed);
    for (int e = 0; e < 3; ++e) {
        std::uniform_real_distribution<double> U(0.0, g.n[e] * g.h[e]);
        for (std::size_t a = 0; a < n; ++a)
            b.x[e].push_back(U(rng));
    }
    std::uniform_real_distribution<double> F(-1e-6, 1e-6);
    for (std::size_t a = 0; a < n; ++a) {
        b.d.push_back(d);
        b.k.push_back(1e-5 * (1 + F(rng) * 1e5));
        for (int e = 0; e < 3; ++e)
            b.f[e].push_back(F(rng));
    }
    return b;
}
} // namespace

// Why: SPEC §2 requires the mapping to conserve solid volume exactly; the weights of each particle
// sum to one by construction (folded at walls), so the only error is round-off: 1e-12 relative.
TEST_CASE("porosity mapping conserves solid volume, walls and corners included") {
    const Grid g = gas_test::make_grid({6, 3, 8}, {1e-3, 1e-3, 1e-3});
    Bed b = random_bed(g, 400, 5e-4, 3);
    b.x[0][0] = 0; b.x[1][0] = 0; b.x[2][0] = 0;          // a corner
    b.x[0][1] = 6e-3; b.x[1][1] = 3e-3; b.x[2][1] = 8e-3; // the opposite corner
    Out o(g.cells());
    coupling::PorosityLimits lim;
    REQUIRE(coupling::map_particles_to_cells(g, b.in(), o.out(), lim));
    double solid = 0, ref = 0;
    for (double e : o.eps) {
        solid += (1 - e) * g.volume();
        CHECK(e <= 1.0);
        CHECK(e > 0.0);
    }
    for (double d : b.d)
        ref += vol(d);
    CHECK(solid == doctest::Approx(ref).scale(0).epsilon(1e-12));
}

// Why: a particle crossing a cell face must not make eps jump. The trilinear weights are
// Lipschitz with constant 1/h per axis, so a step dx changes any eps_c by at most
// (V_a/V)(|dx| + |dz|)/h for a step (dx, 0, dz); we step a particle diagonally through faces
// and check that bound.
TEST_CASE("porosity is continuous when a particle crosses faces") {
    const Grid g = gas_test::make_grid({4, 2, 4}, {1e-3, 1e-3, 1e-3});
    Bed b;
    for (int e = 0; e < 3; ++e) { b.x[e] = {1.3e-3}; b.f[e] = {0}; }
    b.d = {5e-4};
    b.k = {0};
    Out prev(g.cells()), cur(g.cells());
    coupling::PorosityLimits lim;
    coupling::map_particles_to_cells(g, b.in(), prev.out(), lim);
    const double dx = 1e-5, bound = vol(5e-4) / g.volume() * 1.7 * dx / 1e-3 * (1 + 1e-9);
    double worst = 0;
    for (int s = 0; s < 200; ++s) {
        b.x[0][0] += dx;
        b.x[2][0] += 0.7 * dx;
        coupling::map_particles_to_cells(g, b.in(), cur.out(), lim);
        for (std::size_t c = 0; c < g.cells(); ++c)
            worst = std::max(worst, std::abs(cur.eps[c] - prev.eps[c]));
        prev.eps = cur.eps;
    }
    CHECK(worst <= bound);
    CHECK(worst > 0.3 * bound); // the bound is attained, i.e. the test measures something
}

// Why: the clamp (eps >= eps_min by conservative redistribution) is the fallback for squeezed
// particles; it must keep 0 < eps <= 1 and still conserve solid volume exactly.
TEST_CASE("clamp keeps eps >= eps_min and conserves volume") {
    const Grid g = gas_test::make_grid({6, 4, 6}, {1e-3, 1e-3, 1e-3});
    Bed b;
    for (int a = 0; a < 40; ++a) { // 40 particles of 0.8 mm piled on one point: ~10 cells of solid
        for (int e = 0; e < 3; ++e) { b.x[e].push_back(3e-3 + 1e-5 * a); b.f[e].push_back(0); }
        b.d.push_back(8e-4);
        b.k.push_back(0);
    }
    Out o(g.cells());
    coupling::PorosityLimits lim;
    lim.eps_min = 0.3;
    const bool ok = coupling::map_particles_to_cells(g, b.in(), o.out(), lim);
    MESSAGE("sweeps " << lim.sweeps << " min eps " << *std::min_element(o.eps.begin(), o.eps.end()));
    REQUIRE(ok);
    CHECK(lim.sweeps > 0);
    double solid = 0;
    for (double e : o.eps) {
        CHECK(e >= 0.3 - 1e-12);
        CHECK(e <= 1.0);
        solid += (1 - e) * g.volume();
    }
    CHECK(solid == doctest::Approx(40 * vol(8e-4)).scale(0).epsilon(1e-12));
    lim.max_sweeps = 1;
    CHECK_FALSE(coupling::map_particles_to_cells(g, b.in(), o.out(), lim));
}

// Why: the drag reaction is spread with the porosity weights, whose sum per particle is one, so
// the gas receives exactly minus the total drag on the particles (round-off: 1e-12 relative).
// The drag itself is evaluated over 10 sub-steps with particle velocities that change. It must
// balance as well when the drag is evaluated only every 3rd or 10th sub-step
// (coupling.drag_interval), and since nothing moves here, the held sub-steps must then give the
// very same means, bit for bit (the held slip is the evaluated one).
namespace {
struct Exchange {
    std::vector<double> fm, km, sf;
};
Exchange exchange(int interval);
} // namespace

TEST_CASE("interphase momentum exchange balances exactly") {
    const Exchange every = exchange(1);
    for (int interval : {3, 10}) {
        CAPTURE(interval);
        const Exchange held = exchange(interval);
        CHECK(held.fm == every.fm);
        CHECK(held.km == every.km);
        CHECK(held.sf == every.sf);
    }
}

namespace {
Exchange exchange(int interval) {
    const Grid g = gas_test::make_grid({5, 3, 6}, {1e-3, 1e-3, 1e-3});
    auto w = gas_test::gas_world(g);
    const std::size_t n = 300;
    w->add_fields<particle::Position, particle::Velocity, particle::Diameter>();
    w->particles().resize(n);
    Bed b = random_bed(g, n, 4e-4, 11);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> U(-0.5, 0.5);
    auto x = w->span<particle::Position>();
    auto v = w->span<particle::Velocity>();
    for (std::size_t a = 0; a < n; ++a) {
        for (int e = 0; e < 3; ++e) { x(a, e) = b.x[e][a]; v(a, e) = U(rng); }
        w->span<particle::Diameter>()[a] = 4e-4;
    }
    for (auto* s : {&w->set(EntityKind::face_x), &w->set(EntityKind::face_y), &w->set(EntityKind::face_z)})
        (void)s;
    for (std::size_t f = 0; f < g.faces(0); ++f) w->span<gas::VelocityX>()[f] = U(rng);
    for (std::size_t f = 0; f < g.faces(1); ++f) w->span<gas::VelocityY>()[f] = U(rng);
    for (std::size_t f = 0; f < g.faces(2); ++f) w->span<gas::VelocityZ>()[f] = U(rng);
    Schedule s(*w);
    s.add<coupling::PorosityMap>();
    s.add<coupling::GasToCells>();
    Schedule inner(*w, "particles");
    inner.add<coupling::DragForces>(drag::GidaspowCombined{}, interval);
    s.add_subcycle("particles", std::move(inner), 10);
    s.add<coupling::PorosityMap>();
    s.build();
    StepContext ctx;
    ctx.dt = 1e-5;
    s.run_step(ctx);
    std::array<double, 3> fp{0, 0, 0}, fg{0, 0, 0};
    auto fm = w->span<coupling::DragForceMean>();
    auto sf = w->span<coupling::SolidDragForce>();
    double scale = 0;
    for (std::size_t a = 0; a < n; ++a)
        for (int e = 0; e < 3; ++e) { fp[e] += fm(a, e); scale += std::abs(fm(a, e)); }
    for (std::size_t c = 0; c < g.cells(); ++c)
        for (int e = 0; e < 3; ++e)
            fg[e] += sf(c, e) * g.volume();
    REQUIRE(scale > 0);
    for (int e = 0; e < 3; ++e)
        CHECK(std::abs(fp[e] - fg[e]) <= 1e-13 * scale);
    Exchange out;
    auto km = w->span<coupling::DragCoefMean>();
    for (std::size_t a = 0; a < n; ++a) {
        out.km.push_back(km[a]);
        for (int e = 0; e < 3; ++e)
            out.fm.push_back(fm(a, e));
    }
    for (std::size_t c = 0; c < g.cells(); ++c)
        for (int e = 0; e < 3; ++e)
            out.sf.push_back(sf(c, e));
    return out;
}
} // namespace

// Why: coupling.mapping = centroid (coupling.hpp) puts each particle wholly into the cell that
// holds its centre. Checked against that definition computed independently (floor of x/h per
// axis): eps_c = 1 - sum_{a in c} V_a / V and the drag reaction sum_{a in c} F_a / V in every cell
// to round-off (1e-12), a centre exactly on an inner face in the cell above, and one on the top
// wall in the last cell; the total solid volume and drag are then conserved as for trilinear.
TEST_CASE("centroid mapping: each particle in the cell that holds its centre") {
    const Grid g = gas_test::make_grid({6, 3, 8}, {1e-3, 1e-3, 1e-3});
    Bed b = random_bed(g, 300, 4e-4, 11);
    b.x[0][0] = 2e-3; b.x[1][0] = 1.5e-3; b.x[2][0] = 4e-3; // on the x face between i = 1 and 2
    b.x[0][1] = 6e-3; b.x[1][1] = 3e-3; b.x[2][1] = 8e-3;   // the top corner
    coupling::MappingInput in = b.in();
    in.scheme = coupling::MappingScheme::centroid;
    Out o(g.cells());
    coupling::PorosityLimits lim;
    lim.eps_min = 0.0; // no clamp: compare the raw deposit
    REQUIRE(coupling::map_particles_to_cells(g, in, o.out(), lim));
    std::vector<double> solid(g.cells(), 0.0), fx(g.cells(), 0.0);
    for (std::size_t a = 0; a < b.n(); ++a) {
        int ix[3];
        for (int e = 0; e < 3; ++e)
            ix[e] = std::min(int(std::floor(b.x[e][a] / g.h[e])), g.n[e] - 1);
        const std::size_t c = g.cell(ix[0], ix[1], ix[2]);
        solid[c] += vol(b.d[a]);
        fx[c] += b.f[0][a];
        if (a == 0)
            CHECK(c == g.cell(2, 1, 4));
        if (a == 1)
            CHECK(c == g.cell(5, 2, 7));
    }
    for (std::size_t c = 0; c < g.cells(); ++c) {
        CHECK(o.eps[c] == doctest::Approx(1 - solid[c] / g.volume()).epsilon(1e-12));
        CHECK(o.f[0][c] * g.volume() == doctest::Approx(fx[c]).scale(1e-6).epsilon(1e-12));
    }
    // The stencil itself: weight 1 on that cell, 0 on its neighbours.
    const auto s = coupling::Stencil::at(g, 2e-3, 1.5e-3, 4e-3, coupling::MappingScheme::centroid);
    CHECK(s.weight(g, {2, 1, 4}) == 1.0);
    CHECK(s.weight(g, {1, 1, 4}) == 0.0);
    CHECK(s.weight(g, {3, 1, 4}) == 0.0);
    CHECK_THROWS_AS((void)coupling::mapping_scheme("nearest"), ConfigError);
}

// Why: the mapping sorts the particles by stencil base in pieces (several above 16384
// particles); the sums it gathers are in that order, so the order must be the one stable
// order by bin whatever the pieces: every particle once, bins ascending, and within a bin the
// particles in their own order, with each bin's start where its particles begin.
TEST_CASE("porosity mapping sorts the particles stably by stencil base") {
    const Grid g = gas_test::make_grid({9, 4, 11}, {1e-3, 1e-3, 1e-3});
    const Bed b = random_bed(g, 70001, 1e-4, 11);
    Out o(g.cells());
    coupling::PorosityLimits lim;
    coupling::MappingWorkspace ws;
    REQUIRE(coupling::map_particles_to_cells(g, b.in(), o.out(), lim, ws));
    const std::size_t n = b.n();
    REQUIRE(ws.order.size() == n);
    std::vector<char> seen(n, 0);
    bool stable = true, once = true;
    for (std::size_t r = 0; r < n; ++r) {
        const std::uint32_t a = ws.order[r];
        once = once && a < n && !seen[a];
        if (a < n)
            seen[a] = 1;
        if (r > 0) {
            const std::uint32_t p = ws.order[r - 1];
            stable = stable && (ws.bin[p] < ws.bin[a] || (ws.bin[p] == ws.bin[a] && p < a));
        }
    }
    CHECK(once);
    CHECK(stable);
    bool starts = true;
    for (std::size_t r = 0; r < n; ++r) {
        const std::uint32_t q = ws.bin[ws.order[r]];
        starts = starts && ws.start[q] <= r && r < ws.start[q + 1];
    }
    CHECK(starts);
    CHECK(ws.start.back() == n);
}
