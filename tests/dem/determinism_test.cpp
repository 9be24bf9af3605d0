// Determinism of the DEM (STYLE.md §11) and exact restarts, on the settle-bed scene itself.
#include "components/dem_fields.hpp"
#include "components/particle_fields.hpp"
#include "scenarios/scenario.hpp"
#include "systems/dem/contacts_avx512.hpp"

#include <doctest/doctest.h>
#include <tbb/global_control.h>

#include <cstring>
#include <filesystem>
#include <vector>

using namespace fb;

namespace {
// Enough particles that every parallel loop splits into several blocks (the contact loop into
// three contact blocks of 2048 rows, so that its two even blocks run side by side on 2 threads);
// sorting and rebuilds happen inside the run.
std::unique_ptr<Simulation> small_bed(std::vector<std::string> extra = {}) {
    const Scenario& s = find_scenario("settle-bed");
    ParamSources src;
    src.sets = {"particles.count=5000", "box.width=0.033",   "box.depth=0.005",
                "box.height=0.02",      "dem.sort_interval=300", "bed.speed=0.05",
                "bed.gap=0.001", "geldart_b.d_sigma=0"}; // touching layers: contacts at once
    src.sets.insert(src.sets.end(), extra.begin(), extra.end());
    auto sim = s.build(resolve_params(s, src));
    return sim;
}

template <class F>
std::vector<double> column(World& w) {
    auto& c = w.particles().column<F>();
    std::vector<double> out(c.size() * static_cast<std::size_t>(c.rank()));
    for (int k = 0; k < c.rank(); ++k)
        c.copy_out(k, out.data() + c.size() * static_cast<std::size_t>(k));
    return out;
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

struct State {
    std::vector<double> x, v, w, ws;
    dem::ContactHistory h;
};

State state(Simulation& sim) {
    World& w = sim.world();
    return {column<particle::Position>(w), column<particle::Velocity>(w),
            column<particle::AngularVelocity>(w), column<dem::WallSpring>(w),
            w.get<dem::ContactHistory>()};
}

// Returns the contacts summed over the steps (how much contact history was exercised).
std::int64_t run(Simulation& sim, int threads, std::int64_t steps) {
    RunOptions o;
    o.threads = threads;
    o.quiet = true;
    sim.prepare(o);
    std::int64_t c = 0;
    for (std::int64_t i = 0; i < steps; ++i) {
        sim.step();
        c += sim.world().get<dem::ParticleContactStats>().contacts;
    }
    return c;
}

void check_same(const State& a, const State& b) {
    CHECK(same_bits(a.x, b.x));
    CHECK(same_bits(a.v, b.v));
    CHECK(same_bits(a.w, b.w));
    CHECK(same_bits(a.ws, b.ws));
    CHECK(a.h.offset == b.h.offset);
    CHECK(a.h.partner == b.h.partner);
    CHECK(a.h.touching == b.h.touching);
    CHECK(same_bits(a.h.spring, b.h.spring));
}
} // namespace

// Why: results must not depend on the thread count (no floating-point atomics, owner computes).
TEST_CASE("a settling bed gives bit-identical states with 1 and 2 threads") {
    auto a = small_bed();
    auto b = small_bed();
    std::int64_t contacts = 0;
    {
        tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
        contacts = run(*a, 1, 1500);
    }
    {
        tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
        run(*b, 2, 1500);
    }
    MESSAGE("contact evaluations " << contacts << ", list rebuilds "
                                   << a->world().get<dem::NeighborList>().rebuilds << ", re-sorts "
                                   << a->world().get<dem::NeighborList>().resorts);
    CHECK(contacts > 10000);
    CHECK(a->world().get<dem::NeighborList>().rebuilds > 1);
    check_same(state(*a), state(*b));
}

// Why: a restart must continue the run exactly, contact history and neighbour order included,
// even when the restart falls between sorts and between list rebuilds.
TEST_CASE("N + N steps with a restart in between equal 2N steps bit for bit") {
    const std::int64_t n = 700; // restart off the sort grid (300)
    auto whole = small_bed();
    run(*whole, 2, 2 * n);
    const auto path = (std::filesystem::temp_directory_path() / "fb_dem_restart.ckpt").string();
    {
        auto first = small_bed();
        run(*first, 2, n);
        first->write_checkpoint(path);
    }
    auto second = small_bed();
    second->load_checkpoint(path);
    CHECK(second->step_index() == n);
    run(*second, 2, n);
    std::filesystem::remove(path);
    CHECK(second->world().get<dem::ContactHistory>().size() == 5000);
    check_same(state(*whole), state(*second));
}

// Why: the AVX-512 contact loop is claimed to do the scalar loop's arithmetic in the scalar
// loop's order (contacts_avx512.hpp), so that the kernel a CPU picks never changes a result.
// A polydisperse settling bed exercises the compaction, sliding, ended contacts and crossing
// slots; a monodisperse one the loop's uniform path (one radius and mass: no gathers of them);
// every bit of state must agree after 1500 steps.
TEST_CASE("the AVX-512 contact loop gives the scalar loop's bits") {
    if (!dem::simd::avx512_supported()) {
        MESSAGE("this CPU has no AVX-512: only the scalar loop exists here");
        return;
    }
    const dem::simd::Kernel before = dem::simd::contact_kernel();
    std::vector<std::string> poly = {"geldart_b.d_sigma=3e-5"};
    SUBCASE("polydisperse") {}
    SUBCASE("monodisperse") { poly.clear(); }
    dem::simd::set_contact_kernel(dem::simd::Kernel::scalar);
    auto a = small_bed(poly);
    dem::simd::set_contact_kernel(dem::simd::Kernel::avx512);
    auto b = small_bed(poly);
    dem::simd::set_contact_kernel(before);
    std::int64_t ca = 0, cb = 0, slide_a = 0, slide_b = 0;
    RunOptions o;
    o.threads = 2;
    o.quiet = true;
    a->prepare(o);
    b->prepare(o);
    for (int s = 0; s < 1500; ++s) {
        a->step();
        b->step();
        const auto& sa = a->world().get<dem::ParticleContactStats>();
        const auto& sb = b->world().get<dem::ParticleContactStats>();
        ca += sa.contacts;
        cb += sb.contacts;
        slide_a += sa.sliding;
        slide_b += sb.sliding;
        REQUIRE(sa.max_overlap_ratio == sb.max_overlap_ratio);
    }
    MESSAGE("contact evaluations " << ca << ", of which sliding " << slide_a);
    CHECK(ca == cb);
    CHECK(slide_a == slide_b);
    CHECK(slide_a > 100);
    CHECK(ca > 10000);
    check_same(state(*a), state(*b));
    CHECK(same_bits(column<particle::ContactLoad>(a->world()),
                    column<particle::ContactLoad>(b->world())));
}
