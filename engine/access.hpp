#pragma once
// What a system touches, and how. Declared as type lists on the system:
//   using reads      = Reads<particle::Position, Domain>;
//   using writes     = Writes<particle::Velocity>;      // read-modify-write
//   using overwrites = Overwrites<particle::DragForce>; // old value is dead (poisoned in debug)
// The scheduler turns these into dependency edges; the View exposes exactly these fields.
#include "components/field.hpp"
#include "engine/resource_id.hpp"

#include <cstdint>
#include <string_view>
#include <type_traits>
#include <vector>

namespace fb {

template <Declarable... Ts>
struct Reads {};

template <Declarable... Ts>
struct Writes {};

template <Declarable... Ts>
struct Overwrites {};

enum class Mode : std::uint8_t { read, write, overwrite };

struct Access {
    ResourceId id;
    Mode mode;
    std::string_view name;
    friend bool operator==(const Access&, const Access&) = default;
};

template <class T, class List>
struct contains;

template <class T, template <class...> class L, class... Ts>
struct contains<T, L<Ts...>> : std::bool_constant<(std::is_same_v<T, Ts> || ...)> {};

template <class T, class List>
inline constexpr bool contains_v = contains<T, List>::value;

namespace detail {
template <class S>
concept HasOverwrites = requires { typename S::overwrites; };

template <class S>
struct overwrites_of {
    using type = Overwrites<>;
};

template <HasOverwrites S>
struct overwrites_of<S> {
    using type = typename S::overwrites;
};

template <template <class...> class L, class... Ts>
void append([[maybe_unused]] std::vector<Access>& out, [[maybe_unused]] Mode m, L<Ts...>*) {
    (out.push_back(Access{resource_id<Ts>(), m, Ts::name}), ...);
}
} // namespace detail

template <class S>
using overwrites_of_t = typename detail::overwrites_of<S>::type;

// The declared accesses of system type S, one entry per declared type.
template <class S>
[[nodiscard]] std::vector<Access> accesses_of() {
    std::vector<Access> out;
    detail::append(out, Mode::read, static_cast<typename S::reads*>(nullptr));
    detail::append(out, Mode::write, static_cast<typename S::writes*>(nullptr));
    detail::append(out, Mode::overwrite, static_cast<overwrites_of_t<S>*>(nullptr));
    return out;
}

} // namespace fb
