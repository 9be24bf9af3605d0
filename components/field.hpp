#pragma once
// Field tags and resource tags: the vocabulary systems use to declare what they touch.
//
// A *field* is a per-entity quantity stored as a structure-of-arrays column in one entity set
// (particles, gas cells, or the x/y/z faces of the staggered grid). Its tag is an empty struct
// carrying the value type, the rank (number of components, 3 for a vector) and a name used for I/O.
// A *resource* is a singleton object (neighbour list, grid geometry, solver state) whose type is
// its own tag. Both are data only: no behaviour lives in components/.
#include <concepts>
#include <cstdint>
#include <string_view>

namespace fb {

enum class EntityKind : std::uint8_t { particle = 0, cell = 1, face_x = 2, face_y = 3, face_z = 4 };
inline constexpr int entity_kind_count = 5;

[[nodiscard]] constexpr std::string_view entity_kind_name(EntityKind k) noexcept {
    switch (k) {
    case EntityKind::particle: return "particle";
    case EntityKind::cell: return "cell";
    case EntityKind::face_x: return "face_x";
    case EntityKind::face_y: return "face_y";
    case EntityKind::face_z: return "face_z";
    }
    return "?";
}

template <class F>
concept FieldTag = requires {
    typename F::value_type;
    { F::rank } -> std::convertible_to<int>;
    { F::name } -> std::convertible_to<std::string_view>;
    { F::entity } -> std::convertible_to<EntityKind>;
};

template <class R>
concept ResourceTag = (!FieldTag<R>) && requires {
    { R::name } -> std::convertible_to<std::string_view>;
};

template <class T>
concept Declarable = FieldTag<T> || ResourceTag<T>;

// Shorthand for declaring a field tag: FB_ macros are avoided by using small base templates.
// Stride 1 stores each component as an array of its own (structure of arrays); Stride S >= Rank
// stores the Rank components of an entity together, S values per entity (engine/column.hpp).
template <class T, int Rank, EntityKind Kind, int Stride = 1>
struct FieldOf {
    using value_type = T;
    static constexpr int rank = Rank;
    static constexpr int stride = Stride;
    static constexpr EntityKind entity = Kind;
    static_assert(Stride == 1 || Stride >= Rank);
};

// A field's layout; a tag not built on FieldOf is structure of arrays.
template <class F>
inline constexpr int field_stride_v = [] {
    if constexpr (requires { F::stride; })
        return int{F::stride};
    else
        return 1;
}();

} // namespace fb
