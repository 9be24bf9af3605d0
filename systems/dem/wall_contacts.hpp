#pragma once
// Particle-wall contacts with the box walls the scene chose (Walls), for any ContactLaw.
// A wall is the plane x_a = lo_a or x_a = hi_a of the Domain, with infinite mass and at rest:
//   delta = r - |x_a - plane|,  n = the outward wall normal seen from the particle,
//   v_rel = v + w x (r n),  m_ab = m.
// Each particle keeps one tangential spring per wall (WallSpring, a particle column, so sorting
// and checkpoints carry it); it is zeroed when the particle leaves the wall.
// A wall marked Walls::frictionless uses the particle's wall law with mu_f = 0.
// Only the particles of NeighborList::near_wall are visited (those that can reach a wall before
// the next list build); the others hold a zero wall force and torque, set once per list build.
// With the linear spring-dashpot and one material the loop runs in AVX-512 where the CPU has it
// (contacts_avx512.hpp), with the same bits.
#include "components/dem_fields.hpp"
#include "components/particle_fields.hpp"
#include "components/world_params.hpp"
#include "engine/access.hpp"
#include "engine/step_context.hpp"
#include "systems/dem/contact_law.hpp"
#include "systems/dem/contacts_avx512.hpp"
#include "systems/dem/linear_spring_dashpot.hpp"
#include "systems/dem/wall_geometry.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <type_traits>
#include <vector>

namespace fb::dem {

template <contact::ContactLaw Law>
class WallContacts {
public:
    static constexpr std::string_view name = "dem_wall_contacts";
    using reads = Reads<particle::Position, particle::Velocity, particle::AngularVelocity,
                        particle::Diameter, particle::Mass, particle::Material, Domain, Walls,
                        NeighborList>;
    using writes = Writes<WallSpring, WallContactMask, WallContactStats, particle::WallForce,
                          particle::WallTorque>;

    explicit WallContacts(const MaterialTable& t) {
        for (const auto& m : t.wall) {
            laws_.emplace_back(m);
            ContactMaterial slip = m;
            slip.mu_f = 0;
            slip_laws_.emplace_back(slip);
        }
        // As for the particle pairs: a vector form of this loop for this law and one material,
        // bit-identical to the loop below (contacts_avx512.hpp).
        if constexpr (std::is_same_v<Law, contact::LinearSpringDashpot>)
            avx512_ = laws_.size() == 1 && simd::contact_kernel() == simd::Kernel::avx512;
    }

    template <class V>
    void run(const StepContext& ctx, V& v) {
        auto x = v.template get<particle::Position>();
        auto u = v.template get<particle::Velocity>();
        auto w = v.template get<particle::AngularVelocity>();
        auto d = v.template get<particle::Diameter>();
        auto m = v.template get<particle::Mass>();
        auto mat = v.template get<particle::Material>();
        const auto& dom = v.template get<Domain>();
        const auto& walls = v.template get<Walls>();
        auto spr = v.template get<WallSpring>();
        auto mask = v.template get<WallContactMask>();
        const double* xc[3] = {x.comp(0), x.comp(1), x.comp(2)};
        auto f = v.template get<particle::WallForce>();
        auto t = v.template get<particle::WallTorque>();
        const double dt = ctx.dt;
        const auto& nl = v.template get<NeighborList>();
        if (nl.generation != generation_ || f.size() != size_) {
            // A new list (or a reorder): particles that left the near-wall list keep no force.
            for (int k = 0; k < 3; ++k) {
                std::fill(f.comp(k), f.comp(k) + f.size(), 0.0);
                std::fill(t.comp(k), t.comp(k) + t.size(), 0.0);
            }
            generation_ = nl.generation;
            size_ = f.size();
        }
        const std::uint32_t* near = nl.near_wall.data();
        simd::WallArrays wa{};
        if constexpr (std::is_same_v<Law, contact::LinearSpringDashpot>) {
            if (avx512_) {
                wa = {x.comp(0), x.comp(1), x.comp(2), u.comp(0), u.comp(1), u.comp(2),
                      w.comp(0), w.comp(1), w.comp(2), d.comp(0), m.comp(0), {}, mask.comp(0),
                      f.comp(0), f.comp(1), f.comp(2), t.comp(0), t.comp(1), t.comp(2), {}, {},
                      {}, {}};
                for (int k = 0; k < 18; ++k)
                    wa.spring[k] = spr.comp(k);
                for (int k = 0; k < 3; ++k) {
                    wa.lo[k] = dom.lo[k];
                    wa.hi[k] = dom.hi[k];
                }
                for (int k = 0; k < 6; ++k) {
                    wa.present[k] = walls.present[k];
                    wa.frictionless[k] = walls.frictionless[k];
                }
            }
        }
        auto body = [&](const tbb::blocked_range<std::size_t>& r, ContactStats acc) {
            if constexpr (std::is_same_v<Law, contact::LinearSpringDashpot>) {
                if (avx512_) {
                    const Law& l = laws_[0];
                    return simd::lsd_walls_avx512(wa, {l.k_n(), l.k_t(), l.mu_f(), l.c_n(), l.c_t()},
                                                  dt, near, r.begin(), r.end(), acc);
                }
            }
            for (std::size_t q = r.begin(); q != r.end(); ++q) {
                const std::size_t i = near[q];
                const double ri = 0.5 * d[i];
                Vec3 fi{}, ti{};
                std::uint8_t bits = mask[i];
                for (int wall = 0; wall < 6; ++wall) {
                    if (!walls.present[wall])
                        continue;
                    const int a = wall / 2;
                    const double delta = wall_overlap(wall, xc[a][i], dom.lo[a], dom.hi[a], ri);
                    const auto bit = static_cast<std::uint8_t>(1u << wall);
                    if (delta <= 0 && !(bits & bit))
                        continue; // the common case: away from this wall, spring already zero
                    double* s0 = spr.comp(3 * wall);
                    double* s1 = spr.comp(3 * wall + 1);
                    double* s2 = spr.comp(3 * wall + 2);
                    if (delta <= 0) { // contact ended: the spring resets
                        s0[i] = s1[i] = s2[i] = 0.0;
                        bits = static_cast<std::uint8_t>(bits & ~bit);
                        continue;
                    }
                    bits = static_cast<std::uint8_t>(bits | bit);
                    const Vec3 nrm = wall_normal(wall);
                    const Vec3 vi{u(i, 0), u(i, 1), u(i, 2)};
                    const Vec3 wi{w(i, 0), w(i, 1), w(i, 2)};
                    contact::Pair p{delta, nrm, vi + cross(wi, ri * nrm), m[i]};
                    Vec3 s{s0[i], s1[i], s2[i]};
                    const Law& law = (walls.frictionless[wall] ? slip_laws_ : laws_)[mat[i]];
                    const contact::Result res = law.evaluate(p, s, dt);
                    s0[i] = s.x;
                    s1[i] = s.y;
                    s2[i] = s.z;
                    fi += res.force;
                    ti += cross(ri * nrm, res.tangential);
                    acc.max_overlap_ratio = std::max(acc.max_overlap_ratio, delta / d[i]);
                    ++acc.contacts;
                    acc.sliding += res.sliding ? 1 : 0;
                }
                mask[i] = bits;
                f(i, 0) = fi.x;
                f(i, 1) = fi.y;
                f(i, 2) = fi.z;
                t(i, 0) = ti.x;
                t(i, 1) = ti.y;
                t(i, 2) = ti.z;
            }
            return acc;
        };
        auto& stats = v.template get<WallContactStats>();
        constexpr std::size_t grain = 2048;
        const std::size_t n_near = nl.near_wall.size();
        if (n_near <= grain) { // one block: skip the task machinery (tests, tiny scenes)
            static_cast<ContactStats&>(stats) =
                body(tbb::blocked_range<std::size_t>(0, n_near, grain), ContactStats{});
            return;
        }
        static_cast<ContactStats&>(stats) = tbb::parallel_reduce(
            tbb::blocked_range<std::size_t>(0, n_near, grain), ContactStats{}, body,
            [](ContactStats a, const ContactStats& b) { return merge(a, b); });
    }

private:
    std::vector<Law> laws_;
    std::vector<Law> slip_laws_; // the same with mu_f = 0, for Walls::frictionless
    bool avx512_ = false;
    std::uint64_t generation_ = ~std::uint64_t{0}; // list build the zeroed columns belong to
    std::size_t size_ = 0;
};

} // namespace fb::dem
