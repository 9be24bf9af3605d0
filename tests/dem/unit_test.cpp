// Unit tests of the DEM building blocks: neighbour list against brute force, history through a
// permutation, the time-step refusal, the law's symmetry.
#include "engine/errors.hpp"
#include "systems/dem/contacts_avx512.hpp"
#include "systems/dem/safety.hpp"
#include "tests/dem/rig.hpp"

#include <doctest/doctest.h>

#include <sstream>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <numeric>
#include <random>
#include <set>

using namespace fb;
using namespace fb::test;

namespace {
// A dense cubic lattice of nearly touching spheres with random jitter, sizes, velocities and
// spins: a contact-rich state for comparing contact loops.
struct Jitter {
    std::uint64_t seed;
    double position;  // uniform in +-position [m]
    double velocity;  // each component uniform in +-velocity [m/s]
    double spin;      // each component uniform in +-spin [rad/s]
    double size;      // d = d0 (1 + size u), u uniform in [-1, 1]
};

// Lattice site k gets particle order[k] (particle k without an order).
void jittered_lattice(Rig& r, std::array<std::size_t, 3> cells, double d, double pitch,
                      const Jitter& j, const std::vector<std::size_t>* order = nullptr) {
    std::mt19937_64 g(j.seed);
    std::uniform_real_distribution<double> jit(-j.position, j.position),
        vel(-j.velocity, j.velocity), spin(-j.spin, j.spin);
    std::size_t i = 0;
    for (std::size_t kz = 0; kz < cells[2]; ++kz)
        for (std::size_t ky = 0; ky < cells[1]; ++ky)
            for (std::size_t kx = 0; kx < cells[0]; ++kx, ++i)
                r.set(order ? (*order)[i] : i, {double(kx) * pitch + jit(g), double(ky) * pitch + jit(g),
                          double(kz) * pitch + jit(g)},
                      {vel(g), vel(g), vel(g)}, d * (1 + j.size * jit(g) / j.position), 2525,
                      {spin(g), spin(g), spin(g)});
}

// (largest |want_q|, largest |got_q - want_q|) over the particles, got a 3-component column.
template <class Span>
std::pair<double, double> largest(const std::vector<dem::Vec3>& want, Span got) {
    double big = 0, diff = 0;
    for (std::size_t q = 0; q < want.size(); ++q) {
        const dem::Vec3 e = dem::Vec3{got(q, 0), got(q, 1), got(q, 2)} - want[q];
        big = std::max(big, std::sqrt(dot(want[q], want[q])));
        diff = std::max(diff, std::sqrt(dot(e, e)));
    }
    return {big, diff};
}

// The velocities and spins the contact loop sees in the rig's first step, which it then runs. With
// no force yet and no gravity the half kick is zero, so they are the initial ones, and the
// positions it sees are those after the step (the drift moves them by v dt, the kick not at all).
struct FirstStep {
    std::vector<dem::Vec3> v, w;
};
FirstStep first_step(Rig& r, std::size_t n) {
    FirstStep s{std::vector<dem::Vec3>(n), std::vector<dem::Vec3>(n)};
    for (std::size_t q = 0; q < n; ++q) {
        const auto vq = r.v(q), wq = r.om(q);
        s.v[q] = {vq[0], vq[1], vq[2]};
        s.w[q] = {wq[0], wq[1], wq[2]};
    }
    r.step();
    return s;
}

// A jittered lattice in shuffled particle order (so that neighbours in space are far apart in
// index and pairs cross the contact blocks), built, with its first step run.
FirstStep shuffled_lattice_first_step(Rig& r, std::array<std::size_t, 3> cells, double d,
                                      double pitch, std::uint64_t seed) {
    const std::size_t n = cells[0] * cells[1] * cells[2];
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::shuffle(order.begin(), order.end(), std::mt19937_64(seed));
    jittered_lattice(r, cells, d, pitch, {3, 1e-6, 0.02, 50, 0.02}, &order);
    r.build();
    return first_step(r, n);
}
} // namespace

// Why: a missing pair is a missed contact; the per-pair cutoff r_i + r_j + skin must be honoured
// for a polydisperse bed. Each row lists the pairs touching at the build first. Both candidate
// loops (scalar and AVX-512, neighbor_avx512.hpp) are checked, and they must give the same list
// entry for entry: the order of the list is the order of the force sums.
static void check_brute_force_list(dem::NeighborList* out) {
    const Domain dom{{0, 0, 0}, {0.004, 0.003, 0.005}};
    const std::size_t n = 600;
    Rig r(geldart_b_material(), n, 1e-6, {true, true, true, true, true, false}, {0, 0, -9.81}, dom,
          1.2e-4);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(0, 1);
    for (std::size_t i = 0; i < n; ++i)
        r.set(i, {0.004 * u(rng), 0.003 * u(rng), 0.005 * u(rng)}, {0, 0, 0},
              4e-4 + 2e-4 * u(rng), 2525);
    auto& nl = r.w.get<dem::NeighborList>();
    nl.skin = 1.2e-4;
    dem::build_neighbor_list(nl, r.w.particles().cspan<particle::Position>(),
                             r.w.particles().cspan<particle::Diameter>(), dom);
    std::size_t expected = 0, touching_rows = 0;
    auto x = r.w.particles().cspan<particle::Position>();
    auto d = r.w.particles().cspan<particle::Diameter>();
    for (std::size_t i = 0; i < n; ++i) {
        std::set<std::uint32_t> want, got(nl.index.begin() + nl.offset[i],
                                          nl.index.begin() + nl.offset[i + 1]);
        for (std::size_t j = i + 1; j < n; ++j) { // half list: the row of the smaller index
            double s = 0;
            for (int k = 0; k < 3; ++k)
                s += (x(i, k) - x(j, k)) * (x(i, k) - x(j, k));
            const double c = 0.5 * (d[i] + d[j]) + nl.skin;
            if (s < c * c)
                want.insert(static_cast<std::uint32_t>(j));
        }
        expected += want.size();
        CHECK(got == want);
        // The row's pairs touching at the build come first (the contact loop's branch order).
        bool seen_apart = false;
        for (std::uint32_t e = nl.offset[i]; e != nl.offset[i + 1]; ++e) {
            const std::uint32_t j = nl.index[e];
            double s = 0;
            for (int k = 0; k < 3; ++k)
                s += (x(i, k) - x(j, k)) * (x(i, k) - x(j, k));
            const bool touching = s < 0.25 * (d[i] + d[j]) * (d[i] + d[j]);
            CHECK_FALSE((touching && seen_apart));
            seen_apart = seen_apart || !touching;
            touching_rows += touching ? 1 : 0;
        }
    }
    CHECK(nl.pairs() == expected);
    CHECK(expected > n);        // dense enough to mean something
    CHECK(touching_rows > n / 4); // and with touching pairs to order
    *out = nl;
}

TEST_CASE("neighbour list equals the brute-force pair set (polydisperse)") {
    const dem::simd::Kernel before = dem::simd::contact_kernel();
    dem::NeighborList scalar, vector;
    dem::simd::set_contact_kernel(dem::simd::Kernel::scalar);
    check_brute_force_list(&scalar);
    if (dem::simd::avx512_supported()) {
        dem::simd::set_contact_kernel(dem::simd::Kernel::avx512);
        check_brute_force_list(&vector);
        CHECK(vector.offset == scalar.offset);
        CHECK(vector.index == scalar.index);
    } else {
        MESSAGE("this CPU has no AVX-512: only the scalar candidate loop exists here");
    }
    dem::simd::set_contact_kernel(before);
}

// Why: the tangential spring must follow its contact when the particle arrays are reordered, and
// change sign when the pair changes owner (the smaller index, seen from the other side).
// Why: the neighbour search reads the positions only when its bound on the displacement (the
// sum of the drifts' dt max|v|, LastDrift) nears half the skin; the rebuilds must still come at
// exactly the steps where the displacement passes skin/2. Three free spheres at 0.9, 0.3 and
// 0 m/s, dt 1e-6 s, skin 1e-4 m: the fast one moves 9e-7 m a step, so after the first build
// (step 0, after its drift) the list is rebuilt when k x 9e-7 > 5e-5 m, k = 56 steps later:
// steps 0, 56, 112, 168 in 200. In between, the bound is the sum of the drifts.
TEST_CASE("the list is rebuilt exactly when the displacement passes half the skin") {
    test::Rig r(test::geldart_b_material(), 3, 1e-6, {true, true, true, true, true, true},
                {0, 0, 0}, Domain{{0, 0, 0}, {0.02, 0.02, 0.02}}, 1e-4);
    r.set(0, {0.005, 0.005, 0.01}, {0.9, 0, 0}, 5e-4, 2525);
    r.set(1, {0.01, 0.01, 0.01}, {0, 0.3, 0}, 5e-4, 2525);
    r.set(2, {0.015, 0.015, 0.01}, {0, 0, 0}, 5e-4, 2525);
    r.build();
    const auto& nl = r.w.get<dem::NeighborList>();
    std::vector<int> at;
    std::int64_t seen = 0;
    for (int k = 0; k < 200; ++k) {
        r.step();
        if (nl.rebuilds != seen) {
            at.push_back(k);
            seen = nl.rebuilds;
        }
        if (k == 10)
            CHECK(nl.drift_bound == doctest::Approx(10 * 9e-7).epsilon(1e-9));
    }
    CHECK(at == std::vector<int>{0, 56, 112, 168});
}

TEST_CASE("contact history survives a permutation of the particles") {
    dem::ContactHistory h;
    // Pairs (0, 2) spring 1 and (1, 2) spring 2, both touching; (0, 1) listed but not touching.
    h.offset = {0, 2, 3, 3};
    h.partner = {2, 1, 2};
    h.spring = {1.0, 0.5, 0, 9.0, 9.0, 9.0, 2.0, 0, 0};
    h.touching = {1, 0, 1};
    h.aligned_to = 7;
    const std::vector<std::uint32_t> new_to_old{2, 0, 1}; // new 0 = old 2, new 1 = old 0, ...
    h.permute(new_to_old);
    CHECK(h.aligned_to == dem::ContactHistory::unaligned);
    // Old (0, 2) is new (1, 0): owner 0, partner 1, spring negated; old (1, 2) is new (2, 0).
    REQUIRE(h.offset == std::vector<std::uint32_t>{0, 2, 2, 2});
    CHECK(h.partner[0] == 1);
    CHECK(h.spring[0] == -1.0);
    CHECK(h.spring[1] == -0.5);
    CHECK(h.partner[1] == 2);
    CHECK(h.spring[3] == -2.0);
    // Aligning onto a list in another order finds the springs by partner.
    h.align({0, 2, 2, 2}, {2, 1}, 8);
    CHECK(h.aligned_to == 8);
    CHECK(h.spring[0] == -2.0);
    CHECK(h.spring[3] == -1.0);
    CHECK(h.touching == std::vector<std::uint8_t>{1, 1});
    // A pair that is not in the new list has separated: dropped.
    h.align({0, 1, 1, 1}, {1}, 9);
    CHECK(h.spring[0] == -1.0);
    CHECK(h.contacts() == 1);
}

// Why: the checkpoint keeps only the touching pairs and a restart aligns them with the rebuilt
// list; the round trip must keep every spring bit for bit.
TEST_CASE("contact history save and load keep the touching pairs") {
    dem::ContactHistory h;
    h.offset = {0, 2, 3, 3};
    h.partner = {2, 1, 2};
    h.spring = {1.0, 0.5, 0, 0, 0, 0, 2.0, 0, 0.25};
    h.touching = {1, 0, 1};
    std::stringstream ss;
    h.save(ss);
    dem::ContactHistory g;
    g.load(ss);
    REQUIRE(ss.good());
    CHECK(g.offset == std::vector<std::uint32_t>{0, 1, 2, 2});
    g.align(h.offset, h.partner, 3);
    CHECK(g.touching == h.touching);
    CHECK(g.spring == h.spring);
}

// Why: a step above t_c/10 under-resolves every collision; the user must hear it at setup, with
// both numbers.
TEST_CASE("a particle step above t_c / 10 is refused with a ConfigError giving both") {
    const auto t = dem::MaterialTable::single(geldart_b_material());
    const double m_min = sphere_mass(4e-4, 2525);
    const double t_c = dem::check_particle_step(t, m_min, 1e-6, "run.dt");
    // Binary contact of two 400 um spheres: pi sqrt(m_ab / k_n) (1 + O(zeta^2)) = 1.092e-5 s.
    CHECK(t_c == doctest::Approx(std::numbers::pi * std::sqrt(0.5 * m_min / 3500)).scale(0).epsilon(1e-4));
    try {
        (void)dem::check_particle_step(t, m_min, 2e-6, "run.dt");
        FAIL("no error");
    } catch (const ConfigError& e) {
        const std::string msg = e.what();
        CHECK(e.key() == "run.dt");
        CHECK(msg.find("1.092e-05") != std::string::npos);
        CHECK(msg.find("1.092e-06") != std::string::npos);
    }
}

// Why: the owner-computes loop relies on the pair force seen from b being exactly -F seen from a.
TEST_CASE("the law gives exactly opposite forces from the two sides of a contact") {
    const contact::LinearSpringDashpot law(geldart_b_material());
    dem::Vec3 n{0.6, 0.0, 0.8}, v{0.03, -0.02, -0.05};
    dem::Vec3 s_a{1e-7, 2e-7, -0.75e-7}, s_b = -s_a;
    const auto ra = law.evaluate({1e-6, n, v, 1e-7}, s_a, 1e-6);
    const auto rb = law.evaluate({1e-6, -n, -v, 1e-7}, s_b, 1e-6);
    CHECK(ra.force.x == -rb.force.x);
    CHECK(ra.force.y == -rb.force.y);
    CHECK(ra.force.z == -rb.force.z);
    CHECK(s_a.x == -s_b.x);
    CHECK(s_a.z == -s_b.z);
}

// Why: the stored spring is turned into the new tangent plane with its length kept (a rigid
// rotation of the pair stores no energy). The law uses a series for the small turns of one step
// and the root beyond: both branches must keep |s| to round-off and leave s in the plane. The
// normal turns by theta from the spring's plane, x = sin^2 theta on both sides of 1e-4.
TEST_CASE("the law turns the spring into the tangent plane and keeps its length") {
    const contact::LinearSpringDashpot law(geldart_b_material());
    // 9.9e-3: the series (x = 9.8e-5); 1.01e-2 and beyond: the root.
    for (double theta : {1e-7, 1e-4, 3e-3, 9.9e-3, 1.01e-2, 0.3, 1.2}) {
        CAPTURE(theta);
        const dem::Vec3 n{std::sin(theta), 0.0, std::cos(theta)};
        dem::Vec3 s{1e-7, 0.0, 0.0}; // in the plane normal to (0, 0, 1): x = sin^2 theta
        const double len = std::sqrt(dot(s, s));
        // No relative motion, and an overlap deep enough that the contact sticks.
        (void)law.evaluate({1e-5, n, {0, 0, 0}, 1e-7}, s, 1e-6);
        CHECK(std::abs(std::sqrt(dot(s, s)) / len - 1) < 4e-16);
        CHECK(std::abs(dot(n, s)) < 4e-16 * len);
    }
}

// The brute-force O(N^2) pair sum of the rig's first step, from zero springs: every touching
// pair's force and torque added into f and t (the convention of particle_contacts.hpp). Returns
// the number of touching pairs.
std::int64_t add_pair_contacts(Rig& r, const FirstStep& seen, double dt, std::vector<dem::Vec3>& f,
                               std::vector<dem::Vec3>& t) {
    const contact::LinearSpringDashpot law(geldart_b_material());
    auto dia = r.w.span<particle::Diameter>();
    auto mass = r.w.span<particle::Mass>();
    const std::size_t n = f.size();
    std::int64_t touching = 0;
    for (std::size_t a = 0; a < n; ++a)
        for (std::size_t b = a + 1; b < n; ++b) {
            const auto xa = r.x(a), xb = r.x(b);
            const dem::Vec3 dx{xb[0] - xa[0], xb[1] - xa[1], xb[2] - xa[2]};
            const double ra = 0.5 * dia[a], rb = 0.5 * dia[b], dist = std::sqrt(dot(dx, dx));
            if (dist >= ra + rb)
                continue;
            ++touching;
            const dem::Vec3 nrm = (1 / dist) * dx;
            const dem::Vec3 va = seen.v[a], vb = seen.v[b], wa = seen.w[a], wb = seen.w[b];
            dem::Vec3 s{};
            const auto res = law.evaluate(
                {ra + rb - dist, nrm, (va - vb) + cross(ra * wa + rb * wb, nrm),
                 1 / (1 / mass[a] + 1 / mass[b])},
                s, dt);
            const dem::Vec3 c = cross(nrm, res.tangential);
            f[a] += res.force;
            f[b] -= res.force;
            t[a] += ra * c;
            t[b] += rb * c;
        }
    return touching;
}

// Why: the contact loop adds a pair's reaction straight into the partner when the partner is in
// the owner's contact block or the next one (the even blocks run before the odd ones), and
// through the slot buffer when it lies further on; a reaction lost or counted twice on any path
// breaks Newton's third law. The particles are shuffled over the lattice so that every path has
// many pairs. Against a brute-force O(N^2) evaluation of the same law for every touching pair,
// on a bed of three blocks, after one step from zero springs: forces and torques per particle
// agree to round-off (the two sum in different orders: ~10 terms of |F| each, 1e-15 relative
// apiece; bound 1e-12 of the largest).
TEST_CASE("contact forces over several contact blocks equal a brute-force pair sum") {
    const std::size_t nx = 18, ny = 18, nz = 16, n = nx * ny * nz; // 5184: blocks of 2048
    const double d = 5e-4, pitch = 0.9985 * d, dt = 1e-6;
    Domain dom;
    dom.lo = {-0.05, -0.05, -0.05};
    dom.hi = {0.05, 0.05, 0.05};
    Rig r(geldart_b_material(), n, dt, {false, false, false, false, false, false}, {0, 0, 0}, dom,
          1e-4);
    const FirstStep seen = shuffled_lattice_first_step(r, {nx, ny, nz}, d, pitch, 11);
    const auto& nl = r.w.get<dem::NeighborList>();
    REQUIRE(nl.block == 2048);
    std::size_t own = 0, next = 0; // pairs within a block, and into the next one
    for (std::size_t a = 0; a < n; ++a)
        for (std::uint32_t e = nl.offset[a]; e != nl.offset[a + 1]; ++e) {
            const std::size_t bj = nl.index[e] / nl.block, ba = a / nl.block;
            own += bj == ba ? 1 : 0;
            next += bj == ba + 1 ? 1 : 0;
        }
    REQUIRE(own > 1000);
    REQUIRE(next > 1000);
    REQUIRE(nl.rev_offset.back() > 1000); // pairs past the next block: through the slots
    std::vector<dem::Vec3> f(n), t(n);
    const std::int64_t touching = add_pair_contacts(r, seen, dt, f, t);
    CHECK(touching == r.pp_contacts());
    CHECK(touching > std::int64_t(n)); // a dense bed: ~1.6 contacts per particle
    const auto [f_max, df] = largest(f, force_of(r.w.span<particle::ContactLoad>()));
    const auto [t_max, dtq] = largest(t, torque_of(r.w.span<particle::ContactLoad>()));
    MESSAGE("largest difference: force " << df / f_max << ", torque " << dtq / t_max
                                         << " of the largest; " << touching << " contacts, "
                                         << own << " pairs within a block, " << next << " into the next, "
                                         << nl.rev_offset.back() << " through the slots");
    CHECK(t_max > 0);
    CHECK(df <= 1e-12 * f_max);
    CHECK(dtq <= 1e-12 * t_max);
}

// Why: the wall contacts run inside the contact pass, block by block, each block over its share
// of the near-wall list (WallLoop::rows); a wrong cut would skip or repeat a block's wall
// contacts, and the contact pass adds each block's wall contacts into the contact columns after
// the pairs (WallLoop::add_to). A shuffled lattice pressed against all six walls puts wall
// contacts in every block; the contact force and torque of every particle must equal a direct
// evaluation of each wall plus the brute-force pair sum.
TEST_CASE("wall contacts over several contact blocks equal a direct evaluation per wall") {
    const std::size_t nx = 18, ny = 18, nz = 16, n = nx * ny * nz; // 5184: blocks of 2048
    const double d = 5e-4, pitch = 0.9985 * d, dt = 1e-6, press = 2e-6;
    Domain dom; // the outer lattice sites overlap their walls by ~press
    dom.lo = {-0.5 * d + press, -0.5 * d + press, -0.5 * d + press};
    dom.hi = {double(nx - 1) * pitch + 0.5 * d - press, double(ny - 1) * pitch + 0.5 * d - press,
              double(nz - 1) * pitch + 0.5 * d - press};
    Rig r(geldart_b_material(), n, dt, {true, true, true, true, true, true}, {0, 0, 0}, dom, 1e-4);
    const FirstStep seen = shuffled_lattice_first_step(r, {nx, ny, nz}, d, pitch, 5);
    const auto& nl = r.w.get<dem::NeighborList>();
    REQUIRE(nl.block == 2048);
    const contact::LinearSpringDashpot law(geldart_b_material());
    auto dia = r.w.span<particle::Diameter>();
    auto mass = r.w.span<particle::Mass>();
    std::vector<dem::Vec3> f(n), t(n);
    std::array<std::int64_t, 3> per_block{};
    std::int64_t touching = 0;
    for (std::size_t q = 0; q < n; ++q) {
        const auto xq = r.x(q);
        const double rq = 0.5 * dia[q];
        for (int wall = 0; wall < 6; ++wall) {
            const int a = wall / 2;
            const double gap = wall % 2 ? dom.hi[a] - xq[a] : xq[a] - dom.lo[a];
            if (rq - gap <= 0)
                continue;
            ++touching;
            ++per_block[q / nl.block];
            dem::Vec3 nrm{};
            (a == 0 ? nrm.x : a == 1 ? nrm.y : nrm.z) = wall % 2 ? 1.0 : -1.0;
            const dem::Vec3 vq = seen.v[q], wq = seen.w[q];
            dem::Vec3 s{};
            const auto res = law.evaluate({rq - gap, nrm, vq + cross(wq, rq * nrm), mass[q]}, s, dt);
            f[q] += res.force;
            t[q] += cross(rq * nrm, res.tangential);
        }
    }
    CHECK(touching == r.wall_contacts());
    for (const auto c : per_block)
        CHECK(c > 200); // every block has wall contacts of its own
    // The contact columns, which the kicks integrate, hold every contact: the walls' above and
    // the particle pairs' (the lattice's neighbours overlap too), each once. The wall part
    // alone is as large as the whole (a particle pressed against a wall by its neighbours), so
    // a wall contact lost, repeated or misplaced would show far above the bound.
    double wall_max = 0;
    for (const auto& q : f)
        wall_max = std::max(wall_max, std::sqrt(dot(q, q)));
    const std::int64_t pairs = add_pair_contacts(r, seen, dt, f, t);
    CHECK(pairs == r.pp_contacts());
    CHECK(pairs > std::int64_t(n));
    const auto [f_max, df] = largest(f, force_of(r.w.span<particle::ContactLoad>()));
    const auto [t_max, dtq] = largest(t, torque_of(r.w.span<particle::ContactLoad>()));
    MESSAGE("wall contacts " << touching << " (blocks: " << per_block[0] << ", " << per_block[1]
                             << ", " << per_block[2] << "), pair contacts " << pairs
                             << "; largest wall force " << wall_max / f_max
                             << " of the largest contact force; largest difference: force "
                             << df / f_max << ", torque " << dtq / t_max << " of the largest");
    CHECK(t_max > 0);
    CHECK(wall_max > 0.1 * f_max);
    CHECK(df <= 1e-12 * f_max);
    CHECK(dtq <= 1e-12 * t_max);
}

// Why: the AVX-512 loop has its own code for the rare branches of the law: the exact root for a
// spring far out of the tangent plane (x = (n.s)^2/|s|^2 >= 1e-4), Coulomb sliding, contacts
// that end, and pairs whose reaction crosses into another block. A settling bed hardly reaches
// the first, so here the springs are set by hand, with large normal components and lengths on
// both sides of the Coulomb limit, and the two loops must agree to the bit.
TEST_CASE("AVX-512 and scalar loops agree bit for bit on springs out of the plane and sliding") {
    if (!dem::simd::avx512_supported()) {
        MESSAGE("this CPU has no AVX-512: only the scalar loop exists here");
        return;
    }
    const std::size_t nx = 18, ny = 18, nz = 16, n = nx * ny * nz; // blocks of 2048
    const double d = 5e-4, pitch = 0.9985 * d, dt = 1e-6;
    auto make = [&](dem::simd::Kernel k) {
        dem::simd::set_contact_kernel(k);
        Domain dom;
        dom.lo = {-0.05, -0.05, -0.05};
        dom.hi = {0.05, 0.05, 0.05};
        auto r = std::make_unique<Rig>(geldart_b_material(), n, dt,
                                       std::array<bool, 6>{false, false, false, false, false, false},
                                       std::array<double, 3>{0, 0, -9.81}, dom, 1e-4);
        jittered_lattice(*r, {nx, ny, nz}, d, pitch, {7, 2e-6, 0.05, 80, 0.04});
        r->build();
        r->step(true);
        return r;
    };
    const dem::simd::Kernel before = dem::simd::contact_kernel();
    auto a = make(dem::simd::Kernel::scalar);
    auto b = make(dem::simd::Kernel::avx512);
    dem::simd::set_contact_kernel(before);
    // The same hand-set springs in both: a tangential part of log-uniform length (1e-8 to 3e-6 m
    // around the sliding threshold mu_f delta k_n/k_t ~ 1e-6 m) plus a normal part that puts x
    // anywhere in [0, 0.8).
    std::int64_t out_of_plane = 0, in_plane = 0, touching = 0;
    for (auto* r : {a.get(), b.get()}) {
        auto& h = r->w.get<dem::ContactHistory>();
        const auto& nl = r->w.get<dem::NeighborList>();
        REQUIRE(h.aligned_to == nl.generation);
        std::mt19937_64 g(11);
        std::uniform_real_distribution<double> u(0, 1);
        out_of_plane = in_plane = touching = 0;
        for (std::size_t i = 0; i < n; ++i)
            for (std::uint32_t e = nl.offset[i]; e != nl.offset[i + 1]; ++e) {
                if (!h.touching[e])
                    continue;
                const auto xi = r->x(i), xj = r->x(nl.index[e]);
                dem::Vec3 nrm{xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]};
                nrm = (1 / std::sqrt(dot(nrm, nrm))) * nrm;
                const dem::Vec3 any{u(g) - 0.5, u(g) - 0.5, u(g) - 0.5};
                dem::Vec3 t = any - dot(any, nrm) * nrm;
                const double len = 1e-8 * std::pow(300.0, u(g));
                t = (len / std::sqrt(dot(t, t))) * t;
                // (n.s)^2 / |s|^2: a third by the series branch (< 1e-4), the rest by the root
                const double x = u(g) < 0.3 ? 9e-5 * u(g) : 0.8 * u(g);
                const dem::Vec3 s = t + (len * std::sqrt(x / (1 - x))) * nrm;
                for (int k = 0; k < 3; ++k)
                    h.spring[3 * e + k] = static_cast<float>(k == 0 ? s.x : k == 1 ? s.y : s.z);
                out_of_plane += x >= 1e-4 ? 1 : 0;
                in_plane += x < 1e-4 ? 1 : 0;
                ++touching;
            }
    }
    std::int64_t sliding = 0, contacts = 0;
    for (int step = 0; step < 4; ++step) {
        a->step(true);
        b->step(true);
        const auto& sa = a->w.get<dem::ParticleContactStats>();
        const auto& sb = b->w.get<dem::ParticleContactStats>();
        CHECK(sa.contacts == sb.contacts);
        CHECK(sa.sliding == sb.sliding);
        CHECK(sa.max_overlap_ratio == sb.max_overlap_ratio);
        sliding += sa.sliding;
        contacts += sa.contacts;
    }
    MESSAGE(touching << " contacts with hand-set springs, " << out_of_plane
                     << " of them out of the plane, " << in_plane << " nearly in it; over 4 steps "
                     << contacts
                     << " evaluations, " << sliding << " sliding");
    CHECK(out_of_plane > 1000);
    CHECK(in_plane > 1000);
    CHECK(sliding > 1000);
    CHECK(contacts - sliding > 1000);
    auto same = [](auto sa, auto sb) {
        for (std::size_t q = 0; q < sa.size(); ++q)
            for (int k = 0; k < decltype(sa)::rank; ++k)
                if (std::memcmp(&sa(q, k), &sb(q, k), sizeof(double)) != 0)
                    return false;
        return true;
    };
    CHECK(same(a->w.span<particle::ContactLoad>(), b->w.span<particle::ContactLoad>()));
    CHECK(same(a->w.span<particle::Position>(), b->w.span<particle::Position>()));
    CHECK(same(a->w.span<particle::AngularVelocity>(), b->w.span<particle::AngularVelocity>()));
    const auto& ha = a->w.get<dem::ContactHistory>();
    const auto& hb = b->w.get<dem::ContactHistory>();
    CHECK(ha.touching == hb.touching);
    CHECK(std::memcmp(ha.spring.data(), hb.spring.data(), ha.spring.size() * sizeof(float)) == 0);
}
