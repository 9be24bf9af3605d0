// free-fall: particles falling under gravity in a box, no contacts, no gas.
//
// The first scene end to end. Each particle starts on a lattice in the upper half of the box with
// a small seeded random velocity; with gravity alone every trajectory is a parabola,
//   x(t) = x0 + v0 t + g t^2 / 2,
// which velocity Verlet reproduces exactly (constant acceleration), so the scene checks the
// integrator, output, checkpoint and restart against a closed form.
//
// Operator splitting, per step: verlet_kick_drift -> verlet_kick -> particle_guard.
#include "scenarios/free_fall.hpp"

#include "components/particle_fields.hpp"
#include "components/world_params.hpp"
#include "systems/health/particle_guard.hpp"
#include "systems/integration/velocity_verlet.hpp"

#include <cmath>
#include <numbers>
#include <random>

namespace fb {

namespace {
std::vector<ParamSpec> free_fall_params() {
    std::vector<ParamSpec> p{
        int_param("particles.count", 1000, 1, 100'000'000, "number of particles"),
        real_param("particles.diameter", 5e-4, "m", 1e-6, 1e-1, "particle diameter"),
        real_param("particles.density", 2525, "kg/m^3", 1, 1e5, "particle density"),
        real_param("particles.speed", 0.005, "m/s", 0, 10,
                   "magnitude scale of the random initial velocity (uniform in each component)"),
        int_param("particles.seed", 1, 0, 1'000'000'000, "seed of the initial velocities"),
        real_param("box.width", 0.04, "m", 1e-4, 10, "box size in x"),
        real_param("box.depth", 0.005, "m", 1e-4, 10, "box size in y"),
        real_param("box.height", 0.15, "m", 1e-4, 100, "box size in z (up)"),
        real_param("gravity", 9.81, "m/s^2", 0, 100, "gravitational acceleration, along -z"),
    };
    auto r = run_params(0.1, 1e-4, 1e-3, 0.02, 0.05);
    p.insert(p.end(), r.begin(), r.end());
    return p;
}

std::unique_ptr<Simulation> build_free_fall(const ParamSet& p) {
    auto sim = std::make_unique<Simulation>("free-fall", p);
    apply_run_params(*sim, p);
    World& w = sim->world();
    using namespace particle;
    w.add_fields<Id, Position, Velocity, AngularVelocity, Diameter, Mass, InvMass, InvInertia>();
    auto& dom = w.emplace<Domain>();
    dom.hi = {p.real("box.width"), p.real("box.depth"), p.real("box.height")};
    install_integrator(w, {0, 0, -p.real("gravity")});

    const auto n = static_cast<std::size_t>(p.integer("particles.count"));
    const double d = p.real("particles.diameter");
    const double rho = p.real("particles.density");
    const double m = rho * std::numbers::pi / 6 * d * d * d;
    const FreeFallLattice lat = free_fall_lattice(dom, d, n);
    if (lat.capacity < n)
        throw ConfigError("particles.count", std::to_string(n),
                          "at most " + std::to_string(lat.capacity) +
                              " for this box and diameter (upper half, spacing 1.5 d)");
    w.particles().resize(n);
    auto id = w.span<Id>();
    auto x = w.span<Position>();
    auto v = w.span<Velocity>();
    std::mt19937_64 rng(static_cast<std::uint64_t>(p.integer("particles.seed")));
    std::uniform_real_distribution<double> U(-1.0, 1.0);
    const double s = p.real("particles.speed");
    for (std::size_t i = 0; i < n; ++i) {
        const auto pos = lat.position(i);
        id[i] = i;
        for (int k = 0; k < 3; ++k) {
            x(i, k) = pos[k];
            v(i, k) = s * U(rng);
        }
        w.span<Diameter>()[i] = d;
        w.span<Mass>()[i] = m;
        w.span<InvMass>()[i] = 1.0 / m;
        w.span<InvInertia>()[i] = 10.0 / (m * d * d);
    }

    auto& sch = sim->schedule();
    sch.add<VerletKickDrift<ForceSum<>>>();
    sch.add<VerletKick<ForceSum<>>>();
    sch.add<ParticleGuard>(100);
    sim->set_particle_updates_per_step([](World& wd) { return double(wd.particles().size()); });

    sim->add_probe({"z_mean [m]", [](World& wd) {
                        auto z = wd.particles().cspan<Position>();
                        double s_ = 0;
                        for (std::size_t i = 0; i < z.size(); ++i)
                            s_ += z(i, 2);
                        return s_ / double(z.size());
                    }});
    sim->add_probe({"kinetic_energy [J]", [](World& wd) {
                        auto u = wd.particles().cspan<Velocity>();
                        auto mm = wd.particles().cspan<Mass>();
                        double e = 0;
                        for (std::size_t i = 0; i < u.size(); ++i)
                            e += 0.5 * mm[i] *
                                 (u(i, 0) * u(i, 0) + u(i, 1) * u(i, 1) + u(i, 2) * u(i, 2));
                        return e;
                    }});
    return sim;
}
} // namespace

FreeFallLattice free_fall_lattice(const Domain& dom, double d, std::size_t n) {
    FreeFallLattice l;
    l.spacing = 1.5 * d;
    l.lo = {dom.lo[0] + 2 * d, dom.lo[1] + 2 * d, 0.5 * (dom.lo[2] + dom.hi[2])};
    for (int k = 0; k < 3; ++k) {
        const double hi = dom.hi[k] - 2 * d;
        l.count[k] = std::max<std::size_t>(1, static_cast<std::size_t>((hi - l.lo[k]) / l.spacing));
    }
    l.capacity = l.count[0] * l.count[1] * l.count[2];
    (void)n;
    return l;
}

std::array<double, 3> FreeFallLattice::position(std::size_t i) const {
    const std::size_t a = i % count[0], b = (i / count[0]) % count[1], c = i / (count[0] * count[1]);
    return {lo[0] + double(a) * spacing, lo[1] + double(b) * spacing, lo[2] + double(c) * spacing};
}

Scenario free_fall_scenario() {
    return Scenario{
        "free-fall",
        "particles falling under gravity in a box, no contacts (integrator, I/O and restart check)",
        "verlet_kick_drift -> verlet_kick -> particle_guard",
        free_fall_params,
        {{"smoke", {"particles.count=200", "run.end_time=0.02", "output.vtk_interval=0.01"}}},
        build_free_fall,
    };
}

} // namespace fb
