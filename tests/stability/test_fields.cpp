// Numerical stability on hard cases (issue #8 item 5), on small programmatic scenes that run in
// a fraction of a second: cells that empty completely and pack to the densest state, particles
// exactly on cell faces and in corners, the 6 m/s jet through a frozen packed bed, a gas step at
// and past its Courant limit, and stiff contacts near the time-step limit. Each case must stay
// bounded and conservative, or stop with a PhysicsError naming the step, the system and the field.
#include "stability_util.hpp"

#include "components/coupling_fields.hpp"
#include "components/dem_fields.hpp"
#include "components/gas_boundary.hpp"
#include "components/grid.hpp"
#include "components/world_params.hpp"
#include "engine/errors.hpp"
#include "engine/schedule.hpp"
#include "systems/coupling/coupling.hpp"
#include "systems/dem/dem_step.hpp"
#include "systems/dem/linear_spring_dashpot.hpp"
#include "systems/dem/safety.hpp"
#include "systems/dem/setup.hpp"
#include "systems/gas/gas_step.hpp"
#include "systems/integration/velocity_verlet.hpp"
#include "tests/gas/gas_test_util.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <cstdlib>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

using namespace fb;
using gas::BoundaryFace;
using gas::BoundaryType;

namespace {

constexpr double p_atm = 101325.0, m_n2 = 0.0280134, mu_n2 = 1.76e-5;

double sphere_volume(double d) { return std::numbers::pi / 6 * d * d * d; }

Grid make_grid(std::array<int, 3> n, std::array<double, 3> h) {
    Grid g;
    g.n = n;
    g.h = h;
    return g;
}

// A gas world with the coupling fields and particle columns for frozen particles.
std::unique_ptr<World> gas_world(const Grid& g) {
    auto w = std::make_unique<World>();
    install_integrator(*w, {0, 0, -9.81});
    w->emplace<Domain>().hi = {g.n[0] * g.h[0], g.n[1] * g.h[1], g.n[2] * g.h[2]};
    gas::setup_gas(*w, g, p_atm, m_n2, mu_n2);
    coupling::setup_coupling(*w);
    w->add_fields<particle::Position, particle::Velocity, particle::Diameter>();
    return w;
}

void add_particle(World& w, std::array<double, 3> x, double d) {
    const std::size_t i = w.particles().size();
    w.particles().resize(i + 1);
    w.span<particle::Position>().set(i, x);
    w.span<particle::Diameter>()[i] = d;
}

// Face-centred cubic packing (the densest packing of equal spheres, solid fraction
// pi / (3 sqrt 2) = 0.7405) of spheres of diameter d in [0, X) x [0, Y) x [z0, z1).
void fcc_block(World& w, double d, double X, double Y, double z0, double z1) {
    const double a = d * std::sqrt(2.0); // cubic cell edge: 4 spheres per a^3
    const int nx = int(std::floor(X / a + 1e-9)), ny = int(std::floor(Y / a + 1e-9));
    const int nz = int(std::floor((z1 - z0) / a + 1e-9));
    const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i)
                for (const auto& b : basis)
                    add_particle(w,
                                 {(i + b[0] + 0.25) * a, (j + b[1] + 0.25) * a,
                                  z0 + (k + b[2] + 0.25) * a},
                                 d);
}

double solid_volume_cells(World& w) {
    const Grid& g = w.get<Grid>();
    auto eps = w.span<gas::VolumeFraction>();
    double s = 0;
    for (std::size_t c = 0; c < g.cells(); ++c)
        s += (1 - eps[c]) * g.volume();
    return s;
}

double solid_volume_particles(World& w) {
    auto d = w.span<particle::Diameter>();
    double s = 0;
    for (std::size_t i = 0; i < d.size(); ++i)
        s += sphere_volume(d[i]);
    return s;
}

void run_gas(Schedule& s, int steps, double dt, std::int64_t& k, const std::function<void()>& after) {
    for (int i = 0; i < steps; ++i) {
        StepContext ctx;
        ctx.step = k;
        ctx.time = double(k) * dt;
        ctx.dt = dt;
        s.run_step(ctx);
        ++k;
        if (after)
            after();
    }
}

// Gas mass in the box and the net inflow of one step through the z faces (the only open ones).
double gas_mass(World& w) {
    auto m = w.span<gas::CellMass>();
    double s = 0;
    for (std::size_t c = 0; c < m.size(); ++c)
        s += m[c];
    return s * w.get<Grid>().volume();
}

double z_inflow(World& w, double dt) {
    const Grid& g = w.get<Grid>();
    auto f = w.span<gas::MassFluxZ>();
    const std::size_t layer = std::size_t(g.n[0]) * g.n[1], top = layer * g.n[2];
    double in = 0;
    for (std::size_t q = 0; q < layer; ++q)
        in += f[q] - f[top + q];
    return dt * in;
}

gas::BoundaryPatch patch(const Grid& g, BoundaryFace f, BoundaryType t) {
    return gas::whole_face_patch(g.n, f, t);
}

} // namespace

// Why: the porosity of a cell must stay in (0, 1] when cells empty completely (eps = 1 exactly,
// not 1 - 1e-17) and when they pack to the densest state (FCC, solid fraction 0.7405, just inside
// the clamp at 1 - eps_min = 0.75), and squeezing beyond that must be relieved conservatively by
// the clamp or, when the grid cannot hold the solid at all, stop with a PhysicsError naming the
// step, porosity_map and eps_g. Solid volume is conserved to round-off (a sum of ~1e3 terms:
// 1e-13 relative).
TEST_CASE("empty cells, densest packing and over-packing: 0 < eps <= 1, solid conserved") {
    const Grid g = make_grid({4, 4, 8}, {1e-3, 1e-3, 1e-3});
    auto w = gas_world(g);
    const double d = 5e-4;
    fcc_block(*w, d, 4e-3, 4e-3, 0.0, 2.9e-3); // bottom ~3 cells FCC, top 5 cells empty
    Schedule s(*w);
    s.add<coupling::PorosityMap>();
    s.build();
    std::int64_t k = 0;
    run_gas(s, 1, 1e-5, k, {});
    auto eps = w->span<gas::VolumeFraction>();
    double eps_min = 1, empty_max = 0;
    for (std::size_t c = 0; c < g.cells(); ++c) {
        eps_min = std::min(eps_min, eps[c]);
        if (c >= g.cell(0, 0, 4))
            empty_max = std::max(empty_max, 1 - eps[c]);
    }
    MESSAGE("FCC block: " << w->particles().size() << " particles, eps_min = " << eps_min
                          << ", clamp sweeps " << w->get<coupling::PorosityLimits>().sweeps);
    CHECK(empty_max == 0.0); // cells no particle reaches: eps exactly 1
    CHECK(eps_min > 0.25);
    CHECK(eps_min < 0.30); // the packing is really dense (FCC: 0.2595 in the bulk)
    CHECK(std::abs(solid_volume_cells(*w) / solid_volume_particles(*w) - 1) < 1e-13);

    // Squeezed: the same particles compressed by 1.25 in z (solid fraction 0.93 in the bulk,
    // overlapping spheres): the clamp must move the excess up into the empty cells.
    auto x = w->span<particle::Position>();
    for (std::size_t i = 0; i < x.size(); ++i)
        x(i, 2) /= 1.25;
    run_gas(s, 1, 1e-5, k, {});
    const auto& lim = w->get<coupling::PorosityLimits>();
    double lo = 1, hi = 0;
    for (std::size_t c = 0; c < g.cells(); ++c) {
        lo = std::min(lo, eps[c]);
        hi = std::max(hi, eps[c]);
    }
    MESSAGE("squeezed: eps in [" << lo << ", " << hi << "], sweeps " << lim.sweeps << ", moved "
                                 << lim.moved << " m^3");
    CHECK(lim.sweeps > 0);
    CHECK(lo >= 0.25);
    CHECK(hi <= 1.0);
    CHECK(std::abs(solid_volume_cells(*w) / solid_volume_particles(*w) - 1) < 1e-13);

    // Impossible: all the solid into the bottom layer of cells, more solid than 1 - eps_min of the
    // whole grid can hold (1.5 x the grid volume): the clamp runs out of sweeps and says so.
    const double v_grid = double(g.cells()) * g.volume();
    while (solid_volume_particles(*w) < 1.5 * v_grid)
        add_particle(*w, {2e-3, 2e-3, 1e-4}, 1e-3);
    auto x2 = w->span<particle::Position>();
    for (std::size_t i = 0; i < x2.size(); ++i)
        x2(i, 2) = 1e-4;
    try {
        run_gas(s, 1, 1e-5, k, {});
        FAIL("over-packed grid accepted");
    } catch (const PhysicsError& e) {
        MESSAGE(std::string(e.what()));
        CHECK(e.step() == 2);
        CHECK(e.system() == "porosity_map");
        CHECK(e.field() == "eps_g");
    }
}

// Why: a particle exactly on a cell face, edge or corner, or exactly on the domain boundary
// (x = lo or x = hi, where the stencil index is clamped) is where floor() and the clamp meet;
// the weights must still sum to one (solid conserved to round-off), the porosity must not jump
// when the particle moves by 1e-9 h across the face (the weight is linear in x: the change is
// (V_a/V) 1e-9 at most), and the drag on it must be finite.
TEST_CASE("particles exactly on cell faces, edges, corners and the domain boundary") {
    const Grid g = make_grid({3, 3, 3}, {1e-3, 1e-3, 1e-3});
    const double L = 3e-3, d = 4e-4;
    std::vector<std::array<double, 3>> at;
    for (double a : {0.0, 1e-3, 1.5e-3, 2e-3, L}) // domain faces, cell faces, a cell centre
        for (double b : {0.0, 1e-3, L})
            for (double c : {0.0, 2e-3, L})
                at.push_back({a, b, c});
    auto w = gas_world(g);
    for (const auto& x : at)
        add_particle(*w, x, d);
    auto& bc = w->get<gas::GasBoundary>();
    auto in = patch(g, BoundaryFace::z_lo, BoundaryType::velocity_inlet);
    in.schedule = {{0.0, 0.5, {1.0}}};
    bc.patches = {in, patch(g, BoundaryFace::z_hi, BoundaryType::pressure_outlet)};
    Schedule s(*w);
    gas_test::add_frozen_bed_step(s);
    s.build();
    std::int64_t k = 0;
    run_gas(s, 20, 1e-5, k, {});
    const auto b = stability::bounds(*w);
    MESSAGE(at.size() << " particles on faces/corners: " << b.str());
    CHECK(stability::is_bounded(b));
    CHECK(std::abs(solid_volume_cells(*w) / solid_volume_particles(*w) - 1) < 1e-13);
    auto fd = w->span<particle::DragForce>();
    std::size_t finite = 0;
    for (std::size_t i = 0; i < fd.size(); ++i)
        finite += std::isfinite(fd(i, 0)) && std::isfinite(fd(i, 1)) && std::isfinite(fd(i, 2));
    CHECK(finite == at.size());

    // Continuity across a face: one particle on the interior face x = 1e-3, then 1e-9 h either
    // side of it (the coupling maps positions as given: no particle step in between).
    std::vector<double> ref;
    auto eps_for = [&](double x0) {
        auto w1 = gas_world(g);
        add_particle(*w1, {x0, 1.5e-3, 1.5e-3}, d);
        Schedule s1(*w1);
        s1.add<coupling::PorosityMap>();
        s1.build();
        std::int64_t k1 = 0;
        run_gas(s1, 1, 1e-5, k1, {});
        auto e = w1->span<gas::VolumeFraction>();
        return std::vector<double>(&e[0], &e[0] + g.cells());
    };
    const auto on = eps_for(1e-3), left = eps_for(1e-3 * (1 - 1e-9)), right = eps_for(1e-3 * (1 + 1e-9));
    double jump = 0;
    for (std::size_t c = 0; c < g.cells(); ++c)
        jump = std::max({jump, std::abs(on[c] - left[c]), std::abs(on[c] - right[c])});
    const double bound = sphere_volume(d) / g.volume() * 1e-9 * 1.01 + 1e-16;
    MESSAGE("largest eps change for a 1e-9 h move across a face: " << jump << " (bound " << bound << ")");
    CHECK(jump <= bound);
}

// Why: the study's 6 m/s CO2 jet enters a packed bed (eps ~ 0.26-0.4) from a nozzle of a few
// bottom cells. Here the bed is frozen FCC (the densest state, the stiffest drag), the nozzle is
// switched on at t = 0 into gas at rest (a jump from 0 to 6 m/s in one step), with U_mf = 0.22
// m/s through the rest of the bottom, and off again after 2 ms. The published gas state is
// exactly conservative (CellMass = CellMassOld - dt/V sum F), so initial + in - out = now to
// round-off (1e-13 of the mass: 600 steps of ~1e2 additions). Nothing may turn NaN, eps stays in
// (0, 1]. The impulsive start drives a short compressible transient: ~120 m/s for ~0.1 ms at the
// top of the loosely packed wall column (x = 7.8-8 mm, where the FCC block ends), 5x the
// interstitial jet speed of 23 m/s. It is the model's answer, not an instability: its peak
// changes by < 10 % when dt is halved (measured 121.7 -> 124.6 m/s), where a numerical
// instability would grow; that is what is asserted. Run at dt = 5e-6 s (peak face Courant number
// 0.58): the earlier dt = 1e-5 s put that transient at the gas step's Courant limit (step 4:
// 100.8 m/s convected above the bed, where the drag hardly relaxes it, C_e = 1.003), which the gas
// step's health check stops; the peak is asserted below the limit too.
TEST_CASE("6 m/s jet switched on at once into a frozen densest-packed bed") {
    struct Result {
        bool bounded = true;
        double balance = 0, u_peak = 0, c_peak = 0;
        stability::Bounds last;
    };
    auto run = [](double dt, int steps) {
        const Grid g = make_grid({8, 2, 16}, {1e-3, 1e-3, 1e-3});
        auto w = gas_world(g);
        fcc_block(*w, 5e-4, 8e-3, 2e-3, 0.0, 8e-3);
        auto& bc = w->get<gas::GasBoundary>();
        auto bottom = patch(g, BoundaryFace::z_lo, BoundaryType::velocity_inlet);
        bottom.schedule = {{0.0, 0.22, {1.0}}};
        auto nozzle = bottom;
        nozzle.a = {3, 5};
        nozzle.schedule = {{0.0, 6.0, {1.0}}, {2e-3, 0.22, {1.0}}}; // on at once, off after 2 ms
        bc.patches = {bottom, nozzle, patch(g, BoundaryFace::z_hi, BoundaryType::pressure_outlet)};
        Schedule s(*w);
        gas_test::add_frozen_bed_step(s);
        s.build();
        std::int64_t k = 0;
        Result r;
        run_gas(s, 1, dt, k, {});
        const double m0 = gas_mass(*w) - z_inflow(*w, dt); // the mass before the first step
        double in = z_inflow(*w, dt);
        run_gas(s, steps - 1, dt, k, [&] {
            in += z_inflow(*w, dt);
            r.balance = std::max(r.balance, std::abs(gas_mass(*w) - (m0 + in)) / m0);
            const auto b = stability::bounds(*w);
            r.bounded = r.bounded && stability::is_bounded(b);
            r.u_peak = std::max(r.u_peak, b.u_max);
            r.c_peak = std::max(r.c_peak, w->get<gas::PressureSolverStats>().max_courant);
        });
        r.last = stability::bounds(*w);
        return r;
    };
    const Result full = run(5e-6, 600);
    MESSAGE("jet into FCC bed after 3 ms (on 2 ms, off 1 ms): " << full.last.str()
            << "; gas mass balance " << full.balance << ", peak |u| " << full.u_peak << " m/s");
    CHECK(full.bounded);
    CHECK(full.balance < 1e-13);
    const Result half = run(2.5e-6, 80); // the transient's first 0.2 ms at dt / 2
    MESSAGE("peak |u| of the start-up transient: " << full.u_peak << " m/s (dt = 5e-6 s), "
            << half.u_peak << " m/s (dt = 2.5e-6 s); peak face Courant numbers " << full.c_peak
            << ", " << half.c_peak);
    CHECK(half.bounded);
    CHECK(std::abs(full.u_peak / half.u_peak - 1) < 0.1);
    CHECK(full.c_peak < 1.0);
}

namespace {
// A 6 m/s jet from a 2-cell nozzle (0.5 m/s through the rest of the bottom) into an empty box of
// 8 x 2 x 16 cells of 1 mm, at a given Courant number 6 dt / h. Calls `each` after every step.
// max_courant: the gas step's health-check limit (GasParams::max_courant), if given.
void empty_box_jet(double courant, int steps, const std::function<void(World&, double)>& each,
                   double max_courant = -1) {
    const Grid g = make_grid({8, 2, 16}, {1e-3, 1e-3, 1e-3});
    auto w = gas_world(g);
    if (max_courant > 0)
        w->get<gas::GasParams>().max_courant = max_courant;
    auto& bc = w->get<gas::GasBoundary>();
    auto bottom = patch(g, BoundaryFace::z_lo, BoundaryType::velocity_inlet);
    bottom.schedule = {{0.0, 0.5, {1.0}}};
    auto nozzle = bottom;
    nozzle.a = {3, 5};
    nozzle.schedule = {{0.0, 6.0, {1.0}}};
    bc.patches = {bottom, nozzle, patch(g, BoundaryFace::z_hi, BoundaryType::pressure_outlet)};
    Schedule s(*w);
    s.add<gas::GasStep>();
    s.build();
    const double dt = courant * g.h[2] / 6.0;
    std::int64_t k = 0;
    run_gas(s, steps, dt, k, [&] { each(*w, dt); });
}
} // namespace

// Why: the gas convection is explicit (van Leer TVD, Euler in time), so the gas step has a
// Courant limit 6 dt / h of order one; the pressure and the drag are implicit. At a Courant
// number of 0.9 (dt = 1.5e-4 s for the 6 m/s jet in 1 mm cells) an empty box with the jet must
// stay bounded (|u| within the start-up overshoot of the inlet speed: measured 6.3 m/s) and
// exactly conservative (1e-13 of the mass over 400 steps), and the gas step's health check must
// let it run: the Courant number it reports each step (PressureSolverStats::max_courant) is the
// largest |u| dt / h of the velocities that step convected, those published by the step before
// (no drag here: the same product, equal to round-off), and stays below its limit of 1.
TEST_CASE("gas step at 0.9 of its Courant limit: jet into an empty box stays bounded") {
    double m0 = -1, in = 0, balance = 0, u_peak = 0, c_peak = 0, c_mismatch = 0, u_prev = -1;
    bool ok = true;
    CHECK_NOTHROW(empty_box_jet(0.9, 400, [&](World& w, double dt) {
        in += z_inflow(w, dt);
        if (m0 < 0)
            m0 = gas_mass(w) - in;
        balance = std::max(balance, std::abs(gas_mass(w) - (m0 + in)) / m0);
        const auto b = stability::bounds(w);
        ok = ok && stability::is_bounded(b);
        u_peak = std::max(u_peak, b.u_max);
        const double c = w.get<gas::PressureSolverStats>().max_courant; // of the velocity convected
        c_peak = std::max(c_peak, c);
        if (u_prev > 0)
            c_mismatch = std::max(c_mismatch, std::abs(c / (u_prev * dt / 1e-3) - 1));
        u_prev = b.u_max;
    }));
    MESSAGE("Courant 0.9, 400 steps: peak |u| " << u_peak << " m/s, peak face Courant number "
            << c_peak << ", mass balance " << balance);
    CHECK(ok);
    CHECK(balance < 1e-13);
    CHECK(u_peak < 2 * 6.0);
    CHECK(c_mismatch < 1e-14);
    CHECK(c_peak < 1.0);
    CHECK(c_peak > 0.9); // the start-up overshoot above the inlet's 0.9
}

// Why: past the Courant limit the explicit convection is unstable; the run must then stop with a
// PhysicsError naming the step, gas_step and the velocity field before it publishes an
// unphysical state (negative pressure, |u| far above the inlet speed), so that no checkpoint of a
// blown-up state is written. Without the gas step's health check (before this test passed) a
// run at Courant 1.1 was bounded for ~140 steps, then published 433 m/s and negative pressures
// until the pressure solve failed on NaN at step 149 ("relative residual -nan"); at Courant 3:
// 192 m/s at step 5, stop at step 13. Checked at Courant 1.1 and 3: every published state must
// have P > 0, eps rho > 0, all fields finite and |u| < 60 m/s (10x the inlet speed; the stable
// run peaks at 6.3 m/s), and the run must stop with the Courant error on a velocity field at the
// step after the last published state. The check takes the velocity each step convected; the
// inlet itself is past the limit, so the stop comes at step 1, the first to convect the inlet
// velocity (step 0 starts from rest).
TEST_CASE("gas step past its Courant limit stops before publishing an unphysical state") {
    for (double courant : {1.1, 3.0}) {
        CAPTURE(courant);
        std::int64_t step = 0, first_bad = -1;
        double u_peak = 0;
        stability::Bounds bad;
        bool stopped = false;
        try {
            empty_box_jet(courant, 200, [&](World& w, double) {
                ++step;
                const auto b = stability::bounds(w);
                u_peak = std::max(u_peak, b.u_max);
                if (first_bad < 0 && !(stability::is_bounded(b) && b.u_max < 10 * 6.0)) {
                    first_bad = step;
                    bad = b;
                }
            });
        } catch (const PhysicsError& e) {
            stopped = true;
            const std::string what = e.what();
            MESSAGE("Courant " << courant << ": stop after " << step << " published steps, peak |u| "
                               << u_peak << " m/s: " << what);
            CHECK(e.step() == step); // the step that would have published the bad state
            CHECK(e.system() == "gas_step");
            CHECK((e.field() == "u_x" || e.field() == "u_y" || e.field() == "u_z"));
            CHECK(what.find("Courant number") != std::string::npos);
            CHECK(what.find("run.dt") != std::string::npos);
        }
        CHECK(stopped);
        CHECK(first_bad == -1);
        if (first_bad >= 0)
            MESSAGE("first unphysical published state at step " << first_bad << ": " << bad.str());
    }
}

// Why: the health check's cell part (P and rho finite and positive) must stop a run on its own
// when the Courant part is switched off (limit 1e300): at Courant 3 the state then blows up as it
// did before the check (negative pressure a few steps before the pressure solve failed on NaN at
// step 13), and the stop must name 'pressure' or 'rho_g' with the cell, before any non-finite or
// non-positive state is published and before the pressure solve sees it.
TEST_CASE("gas step with the Courant limit off: non-positive pressure or density stops it") {
    std::int64_t step = 0, first_bad = -1;
    bool stopped = false;
    try {
        empty_box_jet(3.0, 200, [&](World& w, double) {
            ++step;
            const auto b = stability::bounds(w);
            if (first_bad < 0 && !stability::is_bounded(b))
                first_bad = step;
        }, 1e300);
    } catch (const PhysicsError& e) {
        stopped = true;
        const std::string what = e.what();
        MESSAGE("Courant 3, limit off: stop after " << step << " published steps: " << what);
        CHECK(e.step() == step);
        CHECK(e.system() == "gas_step");
        CHECK((e.field() == "pressure" || e.field() == "rho_g"));
        CHECK(what.find("not finite and positive at cell (") != std::string::npos);
        CHECK(what.find("pressure solve") == std::string::npos);
    }
    CHECK(stopped);
    CHECK(first_bad == -1);
}

namespace {
// Two particles (or one and a wall) with the settle-bed step order, run serially.
struct Pair {
    World w;
    std::unique_ptr<Schedule> sch;
    double dt;

    Pair(const dem::ContactMaterial& m, double dt_) : dt(dt_) {
        using namespace particle;
        w.add_fields<Id, Position, Velocity, AngularVelocity, Diameter, Mass, InvMass, InvInertia>();
        w.emplace<Domain>().hi = {4e-3, 4e-3, 4e-3};
        install_integrator(w, {0, 0, 0});
        dem::DemSetup s;
        s.materials = dem::MaterialTable::single(m);
        s.walls.present = {true, true, true, true, true, true};
        s.skin = 1e-4;
        s.overlap_limit = 0.05;
        dem::install(w, s);
        sch = std::make_unique<Schedule>(w);
        using F = ForceSum<ContactLoad>;
        using T = TorqueSum<ContactLoad>;
        using Law = contact::LinearSpringDashpot;
        const auto& mt = w.get<dem::MaterialTable>();
        dem::add_dem_step<Law, F, T>(*sch, mt);
    }

    void add(std::array<double, 3> x, std::array<double, 3> v, double d, double rho) {
        using namespace particle;
        const std::size_t i = w.particles().size();
        w.particles().resize(i + 1);
        w.span<Id>()[i] = i;
        w.span<Position>().set(i, x);
        w.span<Velocity>().set(i, v);
        w.span<Diameter>()[i] = d;
        const double m = rho * sphere_volume(d);
        w.span<Mass>()[i] = m;
        w.span<InvMass>()[i] = 1 / m;
        w.span<InvInertia>()[i] = 10 / (m * d * d);
    }

    void run(int steps) {
        sch->build();
        for (int n = 0; n < steps; ++n) {
            StepContext c;
            c.step = n;
            c.time = n * dt;
            c.dt = dt;
            sch->run_step_serial(c);
        }
    }
};
} // namespace

// Why: the safety check allows any dt <= t_c/10; at the limit a contact lasts only ~10 steps, and
// the explicit Verlet scheme must still be stable and dissipative: the rebound speed of a
// head-on collision is e_n v within the scheme's error, which shrinks as dt is refined
// (measured: 2.4e-3, 2.1e-3, 1.2e-3 at dt = 0.099, 0.050, 0.025 t_c: the discrete start and end
// of the contact, not the O(dt^2) integration error, dominate), and never above the impact speed. Geldart-B
// stiffness k_n = 3500 N/m on the lightest particle (d_min = 400 um): t_c = 1.09e-5 s, so the
// study's 1e-6 s particle step is already at 0.92 of the limit.
TEST_CASE("stiff contact at 0.99 of the time-step limit: bounded and dissipative") {
    const dem::ContactMaterial mat{3500, 1000, 0.97, 0.33, 0.1};
    const double d = 4e-4, rho = 2525, v0 = 0.5;
    const double m = rho * sphere_volume(d);
    const double t_c = dem::collision_time(mat, 0.5 * m);
    auto rebound = [&](double dt) {
        Pair p(mat, dt);
        const double gap = 0.5 * v0 * dt; // contact starts within the first step
        p.add({2e-3 - 0.5 * d - gap, 2e-3, 2e-3}, {v0 / 2, 0, 0}, d, rho);
        p.add({2e-3 + 0.5 * d + gap, 2e-3, 2e-3}, {-v0 / 2, 0, 0}, d, rho);
        p.run(int(std::ceil(3 * t_c / dt)));
        auto v = p.w.span<particle::Velocity>();
        return (v(1, 0) - v(0, 0)) / v0; // separation speed / approach speed
    };
    const double dt1 = 0.99 * t_c / 10;
    CHECK_NOTHROW((void)dem::check_particle_step(dem::MaterialTable::single(mat), m, dt1, "run.dt"));
    const double e1 = rebound(dt1), e2 = rebound(dt1 / 2), e4 = rebound(dt1 / 4);
    const double err1 = std::abs(e1 - mat.e_n), err2 = std::abs(e2 - mat.e_n), err4 = std::abs(e4 - mat.e_n);
    MESSAGE("t_c = " << t_c << " s; e_n measured " << e1 << " (dt = 0.099 t_c), " << e2 << ", " << e4
                     << "; errors " << err1 << ", " << err2 << ", " << err4);
    CHECK(e1 > 0);
    CHECK(e1 <= 1.0); // no energy created at the limit
    CHECK(err1 < 0.01); // 1 % of e_n: 4x the measured error at the limit
    CHECK(err2 < err1);
    CHECK(err4 < err2);
}

// Why: a particle whose position has become NaN (a blow-up upstream, between two particle_guard
// checks, which run every 100 steps) reaches the porosity mapping at the next gas step. The
// mapping must not turn that into an out-of-bounds access: it must report it with a PhysicsError
// naming the step, porosity_map and the position, never crash or write outside its arrays.
// (It used to crash: Stencil::at passed NaN through std::clamp, static_cast<int>(NaN) gave a bin
// index ~2^31 and the counting sort wrote outside its arrays. The mapping now bins non-finite
// positions safely, counts them and throws.)
TEST_CASE("a NaN particle position reaching the porosity mapping") {
    const Grid g = make_grid({4, 4, 4}, {1e-3, 1e-3, 1e-3});
    auto w = gas_world(g);
    add_particle(*w, {2e-3, 2e-3, 2e-3}, 5e-4);
    add_particle(*w, {std::nan(""), 2e-3, 2e-3}, 5e-4);
    Schedule s(*w);
    s.add<coupling::PorosityMap>();
    s.build();
    std::int64_t k = 0;
    bool stopped = false;
    try {
        run_gas(s, 1, 1e-5, k, {});
    } catch (const PhysicsError& e) {
        stopped = true;
        const std::string what = e.what();
        MESSAGE(what);
        CHECK(e.step() == 0);
        CHECK(e.system() == "porosity_map");
        CHECK(e.field() == "position");
        CHECK(what.find("1 particle(s) with a non-finite position") != std::string::npos);
    }
    CHECK(stopped);
}

// Why: the same for the DEM neighbour search: a NaN position must not index outside the bins
// (it used to: static_cast<int>(floor(NaN)) became the bin) and must stop the run by name.
TEST_CASE("a NaN particle position reaching the neighbour search") {
    const dem::ContactMaterial mat{3500, 1000, 0.97, 0.33, 0.1};
    Pair p(mat, 1e-6);
    p.add({1e-3, 1e-3, 1e-3}, {0, 0, 0}, 4e-4, 2525);
    p.add({std::nan(""), 2e-3, 2e-3}, {0, 0, 0}, 4e-4, 2525);
    try {
        p.run(2);
        FAIL("a NaN position was accepted by the neighbour search");
    } catch (const PhysicsError& e) {
        MESSAGE(std::string(e.what()));
        CHECK(e.system() == "dem_neighbor_search");
        CHECK(e.field() == "position");
        CHECK(std::string(e.what()).find("particle row 1") != std::string::npos);
    }
}
