#pragma once
// The interface between a contact law and the loops that evaluate it (STYLE.md §5): a law is a
// small value type built once from a ContactMaterial; the particle-particle and particle-wall
// loops are written once (particle_contacts.hpp, wall_contacts.hpp) and call evaluate() per
// contact. A new law (Hertz-Mindlin, ...) is one header that satisfies ContactLaw plus one line in
// contact_laws.hpp. (The linear spring-dashpot also has an AVX-512 form of the particle loop,
// contacts_avx512.cpp, bit-identical to the scalar one; a new law runs the scalar loop until it
// gets one, and the vector form must then be kept in step with its evaluate().)
//
// Conventions, for a contact between a and b seen from a:
//   n      unit normal from the centre of a towards b (towards the wall for a wall contact)
//   delta  overlap r_a + r_b - |x_b - x_a| > 0                                            [m]
//   v_rel  velocity of a's contact point relative to b's,
//          (v_a + w_a x r_a n) - (v_b + w_b x (-r_b n))                                   [m/s]
//   m_ab   effective mass (1/m_a + 1/m_b)^-1, m_a for a wall                             [kg]
//   spring tangential displacement delta_t of the contact as seen from a, accumulated over the
//          contact's life (in/out)                                                        [m]
// The law returns the force on a; the torque on a is r_a n x tangential.
#include "components/dem_fields.hpp"
#include "systems/dem/vec3.hpp"

#include <concepts>
#include <string_view>

namespace fb::contact {

using dem::Vec3;

struct Pair {
    double delta;
    Vec3 n;
    Vec3 v_rel;
    double m_ab;
};

struct Result {
    Vec3 force;      // total contact force on a [N]
    Vec3 tangential; // its tangential part, for the torque [N]
    bool sliding;    // Coulomb limit reached
};

template <class L>
concept ContactLaw = std::constructible_from<L, const dem::ContactMaterial&> &&
    requires(const L& law, const Pair& p, Vec3& spring, double dt) {
        { L::name } -> std::convertible_to<std::string_view>;
        { law.evaluate(p, spring, dt) } noexcept -> std::same_as<Result>;
    };

} // namespace fb::contact
