#pragma once
// The box walls of the Domain as the wall loops see them (wall_contacts.hpp and its AVX-512 form):
// wall w = 2 a + h is the plane x_a = lo_a (h = 0) or x_a = hi_a (h = 1).
#include "systems/dem/vec3.hpp"

namespace fb::dem {

// Overlap of a sphere of radius r whose centre has coordinate x_a with wall w [m]:
//   delta = r - gap,  gap = x_a - lo_a (low wall) or hi_a - x_a (high wall)
[[nodiscard]] inline double wall_overlap(int wall, double x_a, double lo_a, double hi_a,
                                         double r) noexcept {
    const double gap = (wall % 2) == 1 ? hi_a - x_a : x_a - lo_a;
    return r - gap;
}

// The outward normal of wall w seen from the particle: +e_a for a high wall, -e_a for a low one.
[[nodiscard]] inline Vec3 wall_normal(int wall) noexcept {
    Vec3 n{};
    const int a = wall / 2;
    (a == 0 ? n.x : a == 1 ? n.y : n.z) = (wall % 2) == 1 ? 1.0 : -1.0;
    return n;
}

} // namespace fb::dem
