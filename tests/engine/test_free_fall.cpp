// The free-fall scene against the closed form x(t) = x0 + v0 t + g t^2/2. Velocity Verlet is exact
// for constant acceleration, so the only error is round-off: each step adds O(eps |x|) with
// eps = 2.2e-16 and |x| <= 0.15 m; after N = 1000 steps that is ~1e-13 m. The tolerance 1e-11 m
// leaves two orders for accumulation; any O(dt) or O(dt^2) scheme error (g dt^2 ~ 1e-7 m here)
// would fail it by four orders.
#include "components/particle_fields.hpp"
#include "components/world_params.hpp"
#include "engine/simulation.hpp"
#include "scene_util.hpp"

#include <doctest/doctest.h>

#include <cmath>

using namespace fb;
using namespace fb::particle;

TEST_CASE("free fall matches the analytical parabola to round-off") {
    auto sim = test::build("free-fall", "smoke", {"run.dt=1e-4"});
    RunOptions opt;
    opt.quiet = true;
    sim->prepare(opt);
    World& w = sim->world();
    const std::size_t n = w.particles().size();
    std::vector<std::array<double, 3>> x0(n), v0(n);
    for (std::size_t i = 0; i < n; ++i) {
        x0[i] = w.span<Position>().get(i);
        v0[i] = w.span<Velocity>().get(i);
    }
    const int steps = 1000;
    for (int s = 0; s < steps; ++s)
        sim->step();
    const double t = sim->time();
    CHECK(t == doctest::Approx(0.1).scale(0).epsilon(1e-15));
    const auto g = w.get<Gravity>().g;
    double err_x = 0, err_v = 0;
    for (std::size_t i = 0; i < n; ++i)
        for (int k = 0; k < 3; ++k) {
            const double xe = x0[i][k] + v0[i][k] * t + 0.5 * g[k] * t * t;
            const double ve = v0[i][k] + g[k] * t;
            err_x = std::max(err_x, std::abs(w.span<Position>()(i, k) - xe));
            err_v = std::max(err_v, std::abs(w.span<Velocity>()(i, k) - ve));
        }
    MESSAGE("max position error " << err_x << " m, velocity error " << err_v << " m/s");
    CHECK(err_x < 1e-11);
    CHECK(err_v < 1e-11);
}

TEST_CASE("a particle leaving the box stops the run with step, system and field") {
    auto sim = test::build("free-fall", "smoke", {"particles.speed=5", "run.end_time=0.05"});
    RunOptions opt;
    opt.quiet = true;
    try {
        sim->run(opt);
        FAIL("expected a PhysicsError");
    } catch (const PhysicsError& e) {
        CHECK(e.system() == "particle_guard");
        CHECK(e.field() == "position");
        CHECK(e.step() > 0);
    }
}
