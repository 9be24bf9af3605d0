#pragma once
// A minimal DEM world for the tests: a handful of particles, the contact systems and the
// integrator in the settle-bed order, run serially step by step.
#include "components/dem_fields.hpp"
#include "components/particle_fields.hpp"
#include "components/world_params.hpp"
#include "engine/schedule.hpp"
#include "engine/world.hpp"
#include "systems/dem/dem_step.hpp"
#include "systems/dem/linear_spring_dashpot.hpp"
#include "systems/dem/setup.hpp"
#include "systems/integration/velocity_verlet.hpp"

#include <cmath>
#include <memory>
#include <numbers>

namespace fb::test {

// SPEC.md §3 parameter sets.
inline dem::ContactMaterial geldart_b_material() { return {3500, 1000, 0.97, 0.33, 0.1}; }
inline dem::ContactMaterial geldart_a_material() { return {28, 8, 0.95, 0.95, 0.3}; }

inline double sphere_mass(double d, double rho) { return rho * std::numbers::pi / 6 * d * d * d; }

// The force (components 0-2) or the torque (3-5) of a load span (particle::ContactLoad), read as
// a 3-vector column: part(i, k).
template <class Span>
struct LoadPart {
    Span s;
    int first;

    [[nodiscard]] std::size_t size() const { return s.size(); }

    [[nodiscard]] double operator()(std::size_t i, int k) const { return s(i, first + k); }
};

template <class Span>
LoadPart<Span> force_of(Span s) {
    return {s, 0};
}

template <class Span>
LoadPart<Span> torque_of(Span s) {
    return {s, 3};
}

struct Rig {
    World w;
    std::unique_ptr<Schedule> sch;
    double dt;
    std::int64_t step_ = 0;

    Rig(const dem::ContactMaterial& m, std::size_t n, double dt_, std::array<bool, 6> walls,
        std::array<double, 3> g, Domain dom, double skin)
        : dt(dt_) {
        using namespace particle;
        w.add_fields<Id, Position, Velocity, AngularVelocity, Diameter, Mass, InvMass, InvInertia>();
        w.emplace<Domain>(dom);
        install_integrator(w, g);
        dem::DemSetup s;
        s.materials = dem::MaterialTable::single(m);
        s.walls.present = walls;
        s.skin = skin;
        s.overlap_limit = 0.5;
        dem::install(w, s);
        w.particles().resize(n);
        sch = std::make_unique<Schedule>(w);
        using F = ForceSum<ContactLoad>;
        using T = TorqueSum<ContactLoad>;
        using Law = contact::LinearSpringDashpot;
        const auto& mt = w.get<dem::MaterialTable>();
        dem::add_dem_step<Law, F, T>(*sch, mt);
    }

    void set(std::size_t i, std::array<double, 3> x, std::array<double, 3> v, double d, double rho,
             std::array<double, 3> om = {0, 0, 0}) {
        using namespace particle;
        w.span<Id>()[i] = i;
        w.span<Position>().set(i, x);
        w.span<Velocity>().set(i, v);
        w.span<AngularVelocity>().set(i, om);
        w.span<Diameter>()[i] = d;
        const double m = sphere_mass(d, rho);
        w.span<Mass>()[i] = m;
        w.span<InvMass>()[i] = 1 / m;
        w.span<InvInertia>()[i] = 10 / (m * d * d);
    }

    void build() { sch->build(); }

    void step(bool parallel = false) {
        StepContext c;
        c.step = step_;
        c.time = double(step_) * dt;
        c.dt = dt;
        if (parallel)
            sch->run_step(c);
        else
            sch->run_step_serial(c);
        ++step_;
    }

    [[nodiscard]] std::array<double, 3> x(std::size_t i) {
        return w.span<particle::Position>().get(i);
    }

    [[nodiscard]] std::array<double, 3> v(std::size_t i) {
        return w.span<particle::Velocity>().get(i);
    }

    [[nodiscard]] std::array<double, 3> om(std::size_t i) {
        return w.span<particle::AngularVelocity>().get(i);
    }

    [[nodiscard]] std::int64_t pp_contacts() { return w.get<dem::ParticleContactStats>().contacts; }

    [[nodiscard]] std::int64_t wall_contacts() { return w.get<dem::WallContactStats>().contacts; }
};

// Closed forms of the linear spring-dashpot contact (SPEC.md §2) for effective mass m and
// stiffness k with damping ratio zeta: omega_0^2 = k/m, gamma = zeta omega_0.
struct Oscillator {
    double gamma, omega; // decay rate [1/s], damped angular frequency [rad/s]

    Oscillator(double k, double m, double zeta) {
        const double w0 = std::sqrt(k / m);
        gamma = zeta * w0;
        omega = std::sqrt(w0 * w0 - gamma * gamma);
    }

    // x'' + 2 gamma x' + w0^2 x = 0, x(0) = 0, x'(0) = 1: velocity at t.
    [[nodiscard]] double velocity(double t) const {
        return std::exp(-gamma * t) * (std::cos(omega * t) - gamma / omega * std::sin(omega * t));
    }

    [[nodiscard]] double half_period() const { return std::numbers::pi / omega; }
};

} // namespace fb::test
