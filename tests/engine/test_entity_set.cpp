// Structural changes keep every column consistent: reorder by a permutation (spatial sorting),
// removal and append move all fields of an entity together and notify listeners.
#include "components/particle_fields.hpp"
#include "engine/entity_set.hpp"
#include "engine/world.hpp"

#include <doctest/doctest.h>

using namespace fb;
using namespace fb::particle;

namespace {
void fill(World& w, std::size_t n) {
    w.add_fields<Id, Position, Diameter>();
    w.particles().resize(n);
    auto id = w.span<Id>();
    auto x = w.span<Position>();
    auto d = w.span<Diameter>();
    for (std::size_t i = 0; i < n; ++i) {
        id[i] = 100 + i;
        x(i, 0) = double(i);
        x(i, 1) = 10.0 * double(i);
        x(i, 2) = 100.0 * double(i);
        d[i] = 0.001 * double(i);
    }
}
} // namespace

TEST_CASE("permute moves every column of an entity together") {
    World w;
    fill(w, 5);
    std::vector<std::uint32_t> perm{4, 2, 0, 3, 1};
    std::vector<std::uint32_t> seen;
    w.particles().on_permute([&](std::span<const std::uint32_t> p) { seen.assign(p.begin(), p.end()); });
    w.particles().permute(perm);
    auto id = w.span<Id>();
    auto x = w.span<Position>();
    auto d = w.span<Diameter>();
    for (std::size_t i = 0; i < 5; ++i) {
        const double o = perm[i];
        CHECK(id[i] == 100 + perm[i]);
        CHECK(x(i, 0) == o);
        CHECK(x(i, 1) == 10 * o);
        CHECK(x(i, 2) == 100 * o);
        CHECK(d[i] == 0.001 * o);
    }
    CHECK(seen == perm);
}

TEST_CASE("a non-permutation is refused") {
    World w;
    fill(w, 3);
    std::vector<std::uint32_t> bad{0, 0, 1};
    CHECK_THROWS_AS(w.particles().permute(bad), std::logic_error);
    std::vector<std::uint32_t> short_{0, 1};
    CHECK_THROWS_AS(w.particles().permute(short_), std::logic_error);
}

TEST_CASE("keep_if removes entities from all columns and append adds default ones") {
    World w;
    fill(w, 4);
    bool keep[4] = {true, false, true, false};
    w.particles().keep_if(std::span<const bool>(keep, 4));
    REQUIRE(w.particles().size() == 2);
    CHECK(w.span<Id>()[1] == 102);
    CHECK(w.span<Position>()(1, 2) == 200.0);
    const auto first = w.particles().append(3);
    CHECK(first == 2);
    CHECK(w.particles().size() == 5);
    CHECK(w.span<Diameter>()[4] == 0.0);
}

namespace {
struct CellThing : FieldOf<double, 1, EntityKind::cell> {
    static constexpr std::string_view name = "test_cell_thing";
};
} // namespace

TEST_CASE("a field is refused in the wrong entity set") {
    EntitySet particles(EntityKind::particle);
    CHECK_THROWS_AS(particles.add_field<CellThing>(), std::logic_error);
}

TEST_CASE("columns are cache-line aligned for vector loads") {
    World w;
    fill(w, 1000);
    for (int k = 0; k < 3; ++k)
        CHECK(reinterpret_cast<std::uintptr_t>(w.span<Position>().comp(k)) % 64 == 0);
}

// Why: the contact load is interleaved (8 values per particle, components/particle_fields.hpp);
// removal, append and resize must move or create whole lines, and copy_out / copy_in must give
// the components as contiguous arrays, as checkpoints and output write them.
TEST_CASE("an interleaved column keeps each entity's line together") {
    World w;
    fill(w, 6);
    w.add_fields<ContactLoad>();
    auto l = w.span<ContactLoad>();
    static_assert(decltype(l)::stride == 8);
    for (std::size_t i = 0; i < 6; ++i)
        for (int k = 0; k < 6; ++k)
            l(i, k) = double(10 * i + k);
    CHECK(reinterpret_cast<std::uintptr_t>(l.comp(0)) % 64 == 0);
    const std::vector<bool> keep{true, false, true, true, false, true};
    bool flags[6];
    for (std::size_t i = 0; i < 6; ++i)
        flags[i] = keep[i];
    w.particles().keep_if(std::span<const bool>(flags, 6));
    w.particles().append(1);
    auto& col = w.particles().column<ContactLoad>();
    CHECK(col.size() == 5);
    CHECK(col.stride() == 8);
    const std::vector<std::size_t> from{0, 2, 3, 5};
    std::vector<double> comp(5);
    for (int k = 0; k < 6; ++k) {
        col.copy_out(k, comp.data());
        for (std::size_t i = 0; i < 4; ++i)
            CHECK(comp[i] == double(10 * from[i] + k));
        CHECK(comp[4] == 0.0); // the appended entity starts at zero
        comp[4] = -1.0 - k;
        col.copy_in(k, comp.data());
    }
    auto l2 = w.span<ContactLoad>();
    for (int k = 0; k < 6; ++k)
        CHECK(l2(4, k) == -1.0 - k);
    CHECK(w.span<Id>()[3] == 105);
}
