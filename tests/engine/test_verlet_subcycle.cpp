// The velocity Verlet pair inside a sub-cycle: VerletKick leaves its closing half kick to the
// next sub-step's VerletKickDrift (velocity_verlet.hpp), which must give exactly the state of the
// pair run as separate steps. A force that depends on position (a spring to the origin) and a
// torque that depends on the spin (a rotational dashpot) make every half kick different, so a
// lost, doubled or misplaced half changes the bits. (Between outer steps: test_deferred_kick.cpp.)
#include "components/particle_fields.hpp"
#include "components/world_params.hpp"
#include "engine/schedule.hpp"
#include "engine/world.hpp"
#include "systems/integration/velocity_verlet.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <memory>

using namespace fb;

namespace {
constexpr double k_spring = 4.0; // [N/m]: with m = 1e-3 kg, omega = sqrt(k/m) = 63.2 rad/s
constexpr double c_spin = 2e-6;  // [N m s]

struct TestSpring {
    static constexpr std::string_view name = "test_spring";
    using reads = Reads<particle::Position, particle::AngularVelocity>;
    using writes = Writes<particle::ContactLoad>;
    template <class V>
    void run(const StepContext&, V& v) {
        auto x = v.template get<particle::Position>();
        auto om = v.template get<particle::AngularVelocity>();
        auto f = v.template get<particle::ContactLoad>(); // force, then torque
        for (std::size_t i = 0; i < x.size(); ++i)
            for (int k = 0; k < 3; ++k) {
                f(i, k) = -k_spring * x(i, k);
                f(i, 3 + k) = -c_spin * om(i, k);
            }
    }
};

using F = ForceSum<particle::ContactLoad>;
using T = TorqueSum<particle::ContactLoad>;

std::unique_ptr<World> oscillators() {
    auto w = std::make_unique<World>();
    w->add_fields<particle::Position,
                  particle::Velocity,
                  particle::AngularVelocity,
                  particle::InvMass,
                  particle::InvInertia,
                  particle::ContactLoad>();
    install_integrator(*w, {0, 0, -9.81});
    w->particles().resize(5);
    auto x = w->span<particle::Position>();
    auto v = w->span<particle::Velocity>();
    auto om = w->span<particle::AngularVelocity>();
    for (std::size_t i = 0; i < 5; ++i) {
        for (int k = 0; k < 3; ++k) {
            x(i, k) = 1e-3 * double(i + 1) * (k + 1);
            v(i, k) = 0.01 * double(k) - 0.003 * double(i);
            om(i, k) = 10.0 * double(i + k);
        }
        w->span<particle::InvMass>()[i] = 1e3;
        w->span<particle::InvInertia>()[i] = 1e5;
    }
    // The first half kick uses the accumulators as they stand: the forces at t = 0.
    StepContext c0;
    auto view = View<Reads<particle::Position, particle::AngularVelocity>,
                     Writes<particle::ContactLoad>,
                     Overwrites<>>(*w);
    TestSpring{}.run(c0, view);
    return w;
}

void add_pair(Schedule& s) {
    s.add<VerletKickDrift<F, T>>();
    s.add<TestSpring>();
    s.add<VerletKick<F, T>>();
}
} // namespace

TEST_CASE("a sub-cycle's deferred half kicks give the same bits as separate steps") {
    const double dt = 1e-4;
    const int sub = 10, outer = 7;
    auto a = oscillators();
    Schedule sa(*a);
    add_pair(sa);
    sa.build();
    for (int n = 0; n < sub * outer; ++n) {
        StepContext c;
        c.step = n;
        c.time = n * dt;
        c.dt = dt;
        sa.run_step(c);
    }
    auto b = oscillators();
    Schedule sb(*b);
    Schedule inner(*b, "particles");
    add_pair(inner);
    sb.add_subcycle("particles", std::move(inner), sub);
    sb.build();
    for (int n = 0; n < outer; ++n) {
        StepContext c;
        c.step = n;
        c.time = n * sub * dt;
        c.dt = sub * dt;
        sb.run_step(c);
    }
    const double t = sub * outer * dt;
    const double w0 = std::sqrt(k_spring * 1e3);
    auto xa = a->span<particle::Position>(), xb = b->span<particle::Position>();
    auto va = a->span<particle::Velocity>(), vb = b->span<particle::Velocity>();
    auto oa = a->span<particle::AngularVelocity>(), ob = b->span<particle::AngularVelocity>();
    for (std::size_t i = 0; i < 5; ++i)
        for (int k = 0; k < 3; ++k) {
            CHECK(xa(i, k) == xb(i, k));
            CHECK(va(i, k) == vb(i, k));
            CHECK(oa(i, k) == ob(i, k));
        }
    // And it is the oscillator: the x component (no gravity) against x0 cos(w t) + v0/w sin(w t).
    // Velocity Verlet's errors are O((w dt)^2), (w dt)^2 = 4e-5: an amplitude error bounded by
    // (w dt)^2 / 8 = 5e-6 and a phase error (w dt)^2 w t / 24 = 7e-7 over w t = 0.44 rad.
    auto w = oscillators();
    auto v0 = w->span<particle::Velocity>();
    auto xi = w->span<particle::Position>();
    for (std::size_t i = 0; i < 5; ++i) {
        const double amp = std::hypot(xi(i, 0), v0(i, 0) / w0);
        const double xe = xi(i, 0) * std::cos(w0 * t) + v0(i, 0) / w0 * std::sin(w0 * t);
        CHECK(std::abs(xb(i, 0) - xe) < 2e-5 * amp);
    }
}
