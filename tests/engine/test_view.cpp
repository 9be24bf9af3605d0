// A view exposes exactly what the system declared, read-only where it only reads. Undeclared
// access must not compile; that is checked here with requires-expressions.
#include "components/particle_fields.hpp"
#include "components/world_params.hpp"
#include "engine/view.hpp"

#include <doctest/doctest.h>

#include <type_traits>

using namespace fb;
using namespace fb::particle;

namespace {
using V = View<Reads<Position, Gravity>, Writes<Velocity>, Overwrites<DragForce>>;

template <class View_, class T>
concept CanGet = requires(const View_& v) { v.template get<T>(); };
} // namespace

static_assert(CanGet<V, Position>);
static_assert(CanGet<V, Velocity>);
static_assert(CanGet<V, DragForce>);
static_assert(CanGet<V, Gravity>);
static_assert(!CanGet<V, Diameter>, "undeclared field must not be reachable");
static_assert(!CanGet<V, Domain>, "undeclared resource must not be reachable");

TEST_CASE("read-declared fields are const, write-declared are mutable") {
    World w;
    w.add_fields<Position, Velocity, DragForce>();
    w.emplace<Gravity>();
    w.particles().resize(3);
    V v(w);
    auto x = v.get<Position>();
    auto u = v.get<Velocity>();
    static_assert(std::is_const_v<std::remove_reference_t<decltype(x(0, 0))>>);
    static_assert(!std::is_const_v<std::remove_reference_t<decltype(u(0, 0))>>);
    static_assert(std::is_const_v<std::remove_reference_t<decltype(v.get<Gravity>())>>);
    u(2, 1) = 4.0;
    CHECK(w.span<Velocity>()(2, 1) == 4.0);
    CHECK(v.get<Gravity>().g[2] == doctest::Approx(-9.81));
    CHECK(x.size() == 3);
}
