#pragma once
// Per-particle fields (SI units). Vectors are rank 3 with components x, y, z.
#include "components/field.hpp"

#include <cstdint>

namespace fb::particle {

using K = EntityKind;
// clang-format off
struct Id              : FieldOf<std::uint64_t, 1, K::particle> { static constexpr std::string_view name = "id"; };              // stable global id
struct Position        : FieldOf<double, 3, K::particle> { static constexpr std::string_view name = "position"; };               // [m]
struct Velocity        : FieldOf<double, 3, K::particle> { static constexpr std::string_view name = "velocity"; };               // [m/s]
struct AngularVelocity : FieldOf<double, 3, K::particle> { static constexpr std::string_view name = "angular_velocity"; };       // [rad/s]
struct Diameter        : FieldOf<double, 1, K::particle> { static constexpr std::string_view name = "diameter"; };               // [m]
struct Mass            : FieldOf<double, 1, K::particle> { static constexpr std::string_view name = "mass"; };                   // [kg]
struct InvMass         : FieldOf<double, 1, K::particle> { static constexpr std::string_view name = "inv_mass"; };               // [1/kg]
struct InvInertia      : FieldOf<double, 1, K::particle> { static constexpr std::string_view name = "inv_inertia"; };            // [1/(kg m^2)], sphere I = m d^2/10
struct Material        : FieldOf<std::uint8_t, 1, K::particle> { static constexpr std::string_view name = "material"; };         // index into the material table
// One accumulator per force producer, so producers can run side by side; the integrator sums them.
// A *load* (rank 6, named <x>_load) is a producer's force and torque together: F x y z [N], then
// T x y z [N m]. The contact load holds the particle pairs and the walls; it is interleaved, one
// 64-byte line per particle (6 values and 2 of padding), because the contact loop sums each
// contact into it as one vector and the integrator reads it as it is (particle_contacts.hpp).
// (Checkpoint formats 1 and 2 had the contact force and torque in columns of their own:
// engine/checkpoint.hpp.)
struct ContactLoad     : FieldOf<double, 6, K::particle, 8> { static constexpr std::string_view name = "contact_load"; };        // [N], [N m]
struct DragForce       : FieldOf<double, 3, K::particle> { static constexpr std::string_view name = "drag_force"; };             // [N]
struct PressureForce   : FieldOf<double, 3, K::particle> { static constexpr std::string_view name = "pressure_force"; };         // [N]
// clang-format on

} // namespace fb::particle
