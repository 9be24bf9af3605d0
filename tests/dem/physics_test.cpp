// Verification of the soft-sphere contact model against the closed-form answers of THIS model,
// the linear spring-dashpot with tangential spring and Coulomb friction (SPEC.md §2, §8).
//
// Error budget used for the tolerances: velocity Verlet is second order for the spring and first
// order in the dashpot (it sees the half-step velocity), and the start and end of a contact are
// resolved to one step. With dt = t_c/N the relative error of a restitution is O(1/N) and of a
// contact duration at most 2 dt / t_c.
#include "systems/dem/safety.hpp"
#include "tests/dem/rig.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <random>

using namespace fb;
using namespace fb::test;

namespace {
constexpr std::array<bool, 6> no_walls{false, false, false, false, false, false};
constexpr std::array<bool, 6> floor_only{false, false, false, false, true, false};
const Domain big{{-0.05, -0.05, 0}, {0.05, 0.05, 0.1}};

struct Impact {
    double e;        // measured restitution
    double duration; // measured contact time [s]
};

// Two equal spheres approach head-on at +-v0 along x, no gravity.
Impact binary_head_on(const dem::ContactMaterial& m, double d, double rho, double dt) {
    Rig r(m, 2, dt, no_walls, {0, 0, 0}, big, 0.2 * d);
    const double v0 = 0.1;
    r.set(0, {-0.5 * d - 1e-6, 0, 0.05}, {v0, 0, 0}, d, rho);
    r.set(1, {0.5 * d + 1e-6, 0, 0.05}, {-v0, 0, 0}, d, rho);
    r.build();
    bool touched = false;
    int steps_in_contact = 0;
    for (int s = 0; s < 100000; ++s) {
        r.step();
        if (r.pp_contacts() > 0) {
            touched = true;
            ++steps_in_contact;
        } else if (touched) {
            break;
        }
    }
    const double e = (r.v(1)[0] - r.v(0)[0]) / (2 * v0);
    return {e, steps_in_contact * dt};
}

// A sphere hits the floor at v0, no gravity.
Impact wall_impact(const dem::ContactMaterial& m, double d, double rho, double dt) {
    Rig r(m, 1, dt, floor_only, {0, 0, 0}, big, 0.2 * d);
    const double v0 = 0.1;
    r.set(0, {0, 0, 0.5 * d + 1e-6}, {0, 0, -v0}, d, rho);
    r.build();
    bool touched = false;
    int steps_in_contact = 0;
    for (int s = 0; s < 100000; ++s) {
        r.step();
        if (r.wall_contacts() > 0) {
            touched = true;
            ++steps_in_contact;
        } else if (touched) {
            break;
        }
    }
    return {r.v(0)[2] / v0, steps_in_contact * dt};
}
} // namespace

// Why: e_n is the model's central parameter; the damping formula of SPEC §2 must give back the
// restitution it was built from, and t_c is what the time-step limit is based on.
TEST_CASE("binary head-on and wall impacts recover e_n and t_c for both parameter sets") {
    struct Set {
        const char* name;
        dem::ContactMaterial m;
        double d, rho;
    };
    for (const Set& s : {Set{"geldart-b", geldart_b_material(), 5e-4, 2525},
                         Set{"geldart-a", geldart_a_material(), 1e-4, 1500}}) {
        const double mass = sphere_mass(s.d, s.rho);
        for (bool wall : {false, true}) {
            const double m_ab = wall ? mass : 0.5 * mass;
            const double t_c = dem::collision_time(s.m, m_ab);
            // Check the closed form itself against pi / sqrt(k/m - (eta/2m)^2) written out.
            const double eta = -2 * std::log(s.m.e_n) * std::sqrt(m_ab * s.m.k_n) /
                               std::sqrt(std::numbers::pi * std::numbers::pi +
                                         std::log(s.m.e_n) * std::log(s.m.e_n));
            CHECK(t_c == doctest::Approx(std::numbers::pi /
                                         std::sqrt(s.m.k_n / m_ab - std::pow(eta / (2 * m_ab), 2)))
                             .scale(0).epsilon(1e-12));
            const double dt = t_c / 200; // O(1/200) = 0.5 % error budget, inside the 1 % asked
            const Impact im = wall ? wall_impact(s.m, s.d, s.rho, dt)
                                   : binary_head_on(s.m, s.d, s.rho, dt);
            MESSAGE(std::string(s.name) << std::string(wall ? " wall" : " binary") << ": e = " << im.e << " (e_n "
                        << s.m.e_n << "), duration " << im.duration << " s (t_c " << t_c << ")");
            CHECK(im.e == doctest::Approx(s.m.e_n).epsilon(0.01));
            CHECK(std::abs(im.duration - t_c) <= 2 * dt);
        }
    }
}

// Why: the tangential spring, its damping (2/7 effective mass) and the Coulomb limit decide the
// spin and the rebound angle of every oblique collision.
TEST_CASE("oblique wall impact: rebound tangential velocity and spin, sticking and sliding") {
    const double d = 5e-4, rho = 2525, r_p = 0.5 * d;
    const double mass = sphere_mass(d, rho);
    const double inertia = 0.1 * mass * d * d;
    const double v_n = 0.1;
    auto run = [&](dem::ContactMaterial m, double v_t, double dt) {
        Rig r(m, 1, dt, floor_only, {0, 0, 0}, big, 0.2 * d);
        r.set(0, {0, 0, r_p + 1e-7}, {v_t, 0, -v_n}, d, rho);
        r.build();
        bool touched = false;
        for (int s = 0; s < 200000; ++s) {
            r.step();
            if (r.wall_contacts() > 0)
                touched = true;
            else if (touched)
                break;
        }
        return std::pair{r.v(0), r.om(0)};
    };
    SUBCASE("sticking: the tangential damped oscillator over the normal contact time") {
        dem::ContactMaterial m = geldart_b_material();
        m.mu_f = 100; // never reaches the Coulomb limit
        const double t_c = dem::collision_time(m, mass);
        const double dt = t_c / 400;
        const double v_t = 0.05;
        // Contact-point velocity c = v_x - r w_y obeys m_t c'' + eta_t c' + k_t c = 0 with
        // m_t = (2/7) m, c(0) = v_t; the impulse m_t (c(t_c) - v_t) acts on v_x and w_y.
        const double m_t = 2.0 / 7.0 * mass;
        const Oscillator osc(m.k_t, m_t, m.zeta_t());
        const double c_end = v_t * osc.velocity(t_c);
        const double j_t = m_t * (c_end - v_t);
        const double vx_expected = v_t + j_t / mass;
        const double wy_expected = -r_p * j_t / inertia;
        const auto [v, om] = run(m, v_t, dt);
        MESSAGE("v_x " << v[0] << " vs " << vx_expected << ", w_y " << om[1] << " vs " << wy_expected);
        // Tolerance: the impulse is an integral over ~400 steps of a smooth force; first-order
        // dashpot error ~ gamma dt and the end-of-contact timing 1 step: 1 % of the impulse.
        CHECK(std::abs(v[0] - vx_expected) <= 0.01 * std::abs(j_t / mass));
        CHECK(std::abs(om[1] - wy_expected) <= 0.01 * std::abs(wy_expected));
        CHECK(std::abs(om[0]) + std::abs(om[2]) == 0.0);
    }
    SUBCASE("sliding: Coulomb impulse mu_f J_n") {
        const dem::ContactMaterial m = geldart_b_material(); // mu_f = 0.1
        const double t_c = dem::collision_time(m, mass);
        const double dt = t_c / 400;
        const double v_t = 1.0; // 10 v_n: the contact slides from start to end
        const auto [v, om] = run(m, v_t, dt);
        const double j_n = mass * (1 + m.e_n) * v_n;
        // The normal force changes sign only in the last instant (dashpot tail, relative size
        // zeta_n^2 ~ 1e-4), so the friction impulse is mu_f J_n.
        const double j_t = -m.mu_f * j_n;
        MESSAGE("v_x " << v[0] << " vs " << v_t + j_t / mass << ", w_y " << om[1] << " vs "
                    << -r_p * j_t / inertia);
        CHECK((v[0] - v_t) == doctest::Approx(j_t / mass).scale(0).epsilon(0.01));
        CHECK(om[1] == doctest::Approx(-r_p * j_t / inertia).scale(0).epsilon(0.01));
    }
}

// Why: rolling friction-free transition from sliding to rolling is the textbook check of the
// torque from the tangential force and of the stick-slip switch.
TEST_CASE("a sphere released sliding on a plane rolls without slip at t = 2 v0 / (7 mu_f g)") {
    const double d = 5e-4, rho = 2525, r_p = 0.5 * d, g = 9.81;
    dem::ContactMaterial m = geldart_b_material();
    m.mu_f = 0.3;
    const double mass = sphere_mass(d, rho);
    const double dt = 1e-6;
    Rig r(m, 1, dt, floor_only, {0, 0, -g}, big, 0.2 * d);
    const double v0 = 0.1;
    r.set(0, {0, 0, r_p - mass * g / m.k_n}, {v0, 0, 0}, d, rho); // static overlap under weight
    r.build();
    double t_roll = -1;
    for (int s = 0; s < 50000; ++s) {
        r.step();
        if (r.w.get<dem::WallContactStats>().sliding == 0) {
            t_roll = double(s + 1) * dt;
            break;
        }
    }
    const double t_expected = 2 * v0 / (7 * m.mu_f * g);
    for (int s = 0; s < 2000; ++s)
        r.step(); // let the tangential spring's oscillation decay
    MESSAGE("t_roll " << t_roll << " s vs " << t_expected << " s; v " << r.v(0)[0] << " vs "
                   << 5.0 / 7.0 * v0);
    // Tolerance: the switch is resolved to one step (1e-6 s = 0.01 %) and the spring's response
    // time pi/Omega_t ~ 2e-5 s (0.2 %): 0.5 %.
    CHECK(t_roll == doctest::Approx(t_expected).scale(0).epsilon(0.005));
    // Rolling speed 5/7 v0 (angular momentum about the contact point is conserved).
    CHECK(r.v(0)[0] == doctest::Approx(5.0 / 7.0 * v0).scale(0).epsilon(0.005));
    CHECK(r.v(0)[0] - r_p * r.om(0)[1] == doctest::Approx(0).epsilon(1e-3 * v0));
}

// Why: a frictionless wall (Walls::frictionless, dem.front_back_walls=frictionless) takes no
// tangential force: the sphere of the test above keeps sliding at v0 without spinning up, while the
// same plane with friction has brought it to rolling at 5/7 v0 by then.
TEST_CASE("a sphere sliding on a frictionless wall keeps its speed and does not spin") {
    const double d = 5e-4, rho = 2525, r_p = 0.5 * d, g = 9.81;
    dem::ContactMaterial m = geldart_b_material();
    m.mu_f = 0.3;
    const double mass = sphere_mass(d, rho);
    Rig r(m, 1, 1e-6, floor_only, {0, 0, -g}, big, 0.2 * d);
    r.w.get<dem::Walls>().frictionless[4] = true;
    const double v0 = 0.1;
    r.set(0, {0, 0, r_p - mass * g / m.k_n}, {v0, 0, 0}, d, rho);
    r.build();
    std::int64_t touching = 0;
    for (int s = 0; s < 6000; ++s) { // 6 ms: past t_roll = 4.9 ms of the plane with friction
        r.step();
        touching += r.wall_contacts();
    }
    CHECK(touching == 6000); // in contact with the plane throughout
    // No tangential force at all: the x velocity and the spin are untouched (exactly: the normal
    // force has no x component and the torque is r n x 0).
    CHECK(r.v(0)[0] == v0);
    CHECK(r.om(0)[1] == 0);
}

// Why: the static overlap under load is what the stiffness choice (overlap < 1 % d_p) is about;
// the column carries the weight of the particles above each contact.
TEST_CASE("static column: overlaps equal the accumulated load j m g / k_n") {
    const double d = 5e-4, rho = 2525, g = 9.81;
    dem::ContactMaterial m = geldart_b_material();
    m.e_n = 0.3; // strong damping: the column comes to rest quickly (the statics do not depend on it)
    m.mu_f = 0.5;
    const int n = 10;
    Rig r(m, n, 1e-6, floor_only, {0, 0, -g}, big, 0.2 * d);
    for (int i = 0; i < n; ++i)
        r.set(static_cast<std::size_t>(i), {0, 0, 0.5 * d + i * d}, {0, 0, 0}, d, rho);
    r.build();
    for (int s = 0; s < 40000; ++s)
        r.step();
    const double w = sphere_mass(d, rho) * g;
    // Floor contact carries n weights, the contact between i and i+1 carries n - 1 - i.
    const double floor_overlap = 0.5 * d - r.x(0)[2];
    CHECK(floor_overlap == doctest::Approx(n * w / m.k_n).scale(0).epsilon(1e-6));
    for (int i = 0; i + 1 < n; ++i) {
        const double overlap = d - (r.x(static_cast<std::size_t>(i + 1))[2] - r.x(static_cast<std::size_t>(i))[2]);
        const double expected = (n - 1 - i) * w / m.k_n;
        MESSAGE("contact " << i << ": " << overlap << " vs " << expected);
        // Tolerance: damped residual motion after 0.04 s (e^-300) is nil; round-off of positions
        // ~1e-19 m against overlaps ~5e-10 m: 1e-6 relative.
        CHECK(overlap == doctest::Approx(expected).scale(0).epsilon(1e-6));
    }
}

namespace {
// A cluster of overlapping, spinning, frictional spheres in free space.
void fill_cluster(Rig& r, int n, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    const double d0 = 5e-4;
    int k = 0;
    for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b)
            for (int c = 0; c < 4 && k < n; ++c, ++k) {
                const double d = d0 * (1 + 0.05 * u(rng));
                r.set(static_cast<std::size_t>(k),
                      {a * 0.95 * d0 + 1e-5 * u(rng), b * 0.95 * d0 + 1e-5 * u(rng),
                       0.05 + c * 0.95 * d0 + 1e-5 * u(rng)},
                      {0.05 * u(rng), 0.05 * u(rng), 0.05 * u(rng)}, d, 2525,
                      {100 * u(rng), 100 * u(rng), 100 * u(rng)});
            }
}
} // namespace

// Why: F_ab = -F_ba is what lets the owner-computes loop evaluate each pair twice; any asymmetry
// shows as a drift of the total momentum.
TEST_CASE("an isolated cluster conserves total momentum to round-off") {
    Rig r(geldart_b_material(), 64, 1e-6, no_walls, {0, 0, 0}, big, 1e-4);
    fill_cluster(r, 64, 7);
    r.build();
    auto momentum = [&] {
        std::array<double, 3> p{0, 0, 0};
        double scale = 0;
        auto mm = r.w.span<particle::Mass>();
        for (std::size_t i = 0; i < 64; ++i)
            for (int k = 0; k < 3; ++k) {
                p[k] += mm[i] * r.v(i)[k];
                scale += mm[i] * std::abs(r.v(i)[k]);
            }
        return std::pair{p, scale};
    };
    const auto [p0, scale] = momentum();
    std::int64_t contacts = 0;
    for (int s = 0; s < 3000; ++s) {
        r.step();
        contacts += r.pp_contacts();
    }
    CHECK(contacts > 1000); // the cluster is interacting
    const auto [p1, unused] = momentum();
    MESSAGE("momentum drift / sum m|v|: " << std::abs(p1[0] - p0[0]) / scale << ", "
                                          << std::abs(p1[1] - p0[1]) / scale << ", "
                                          << std::abs(p1[2] - p0[2]) / scale << " after "
                                          << contacts << " contact evaluations");
    // Round-off: each velocity update rounds at ~1.1e-16 relative; over 3000 steps x 64 particles
    // as a random walk ~ sqrt(2e5) x 1e-16 ~ 5e-14 of sum m|v|. Bound 1e-12.
    for (int k = 0; k < 3; ++k)
        CHECK(std::abs(p1[k] - p0[k]) <= 1e-12 * scale);
}

// Why: with e_n = e_t = 1 and mu_f = 0 the model is conservative; velocity Verlet must then
// conserve energy to second order in dt, which shows that nothing in the loop is first order.
TEST_CASE("elastic frictionless collisions conserve energy to second order in dt") {
    const dem::ContactMaterial m{3500, 1000, 1.0, 1.0, 0.0};
    auto energy_error = [&](double dt) {
        // Head-on plus offset collisions: a small cluster, fixed physical time 2e-4 s.
        Rig r(m, 27, dt, no_walls, {0, 0, 0}, big, 1e-4);
        fill_cluster(r, 27, 11);
        r.build();
        auto energy = [&] {
            double e = 0;
            auto mm = r.w.span<particle::Mass>();
            auto dd = r.w.span<particle::Diameter>();
            for (std::size_t i = 0; i < 27; ++i) {
                const auto v = r.v(i);
                e += 0.5 * mm[i] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
                for (std::size_t j = i + 1; j < 27; ++j) {
                    const auto a = r.x(i), b = r.x(j);
                    const double dist = std::sqrt((a[0] - b[0]) * (a[0] - b[0]) +
                                                  (a[1] - b[1]) * (a[1] - b[1]) +
                                                  (a[2] - b[2]) * (a[2] - b[2]));
                    const double ov = 0.5 * (dd[i] + dd[j]) - dist;
                    if (ov > 0)
                        e += 0.5 * m.k_n * ov * ov;
                }
            }
            return e;
        };
        const double e0 = energy();
        const int steps = static_cast<int>(std::llround(2e-4 / dt));
        double worst = 0;
        for (int s = 0; s < steps; ++s) {
            r.step();
            worst = std::max(worst, std::abs(energy() - e0));
        }
        return worst / e0;
    };
    const double e1 = energy_error(1e-7), e2 = energy_error(5e-8), e3 = energy_error(2.5e-8);
    const double p1 = std::log2(e1 / e2), p2 = std::log2(e2 / e3);
    MESSAGE("max |dE|/E: " << e1 << ", " << e2 << ", " << e3 << "; observed orders " << p1 << ", "
                        << p2);
    // Second order: halving dt divides the error by 4; the contact switches (force continuous,
    // its derivative not) perturb the ratio, so accept orders 1.6 to 2.4.
    CHECK(p1 == doctest::Approx(2).epsilon(0.2));
    CHECK(p2 == doctest::Approx(2).epsilon(0.2));
    CHECK(e1 < 1e-3);
}
