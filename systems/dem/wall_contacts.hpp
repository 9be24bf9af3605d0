#pragma once
// Particle-wall contacts with the box walls the scene chose (Walls), for any ContactLaw: the wall
// part of the contact pass. It is not a system of its own: ParticleContacts runs it on each
// contact block right after the block's particle pairs, in the same task, while the block's
// positions, velocities and spins are still in cache (particle_contacts.hpp gives what that
// bought). Its AVX-512 form fetches ahead the springs and masses, which only this loop reads.
// A wall is the plane x_a = lo_a or x_a = hi_a of the Domain, with infinite mass and at rest:
//   delta = r - |x_a - plane|,  n = the outward wall normal seen from the particle,
//   v_rel = v + w x (r n),  m_ab = m.
// Each particle keeps one tangential spring per wall (WallSpring, a particle column, so sorting
// and checkpoints carry it); it is zeroed when the particle leaves the wall.
// A wall marked Walls::frictionless uses the particle's wall law with mu_f = 0.
// Only the particles of NeighborList::near_wall are visited (those that can reach a wall before
// the next list build). Their wall force and torque go into a buffer by near-wall entry, which
// the contact pass adds into the contact load's lines (add_to) right after the block's pairs:
// the integrator reads one load for every contact. (Wall columns per particle, read by the
// kicks, cost 48 of the kick-drift's ~256 bytes per particle, and the loop here wrote them at
// scattered rows: with a fifth of the B bed's particles near a wall, nearly every cache line.)
// With the linear spring-dashpot and one material the loop runs in AVX-512 where the CPU has it
// (contacts_avx512.hpp), with the same bits.
#include "components/dem_fields.hpp"
#include "components/particle_fields.hpp"
#include "components/world_params.hpp"
#include "systems/dem/contact_law.hpp"
#include "systems/dem/contacts_avx512.hpp"
#include "systems/dem/linear_spring_dashpot.hpp"
#include "systems/dem/wall_geometry.hpp"

#include <algorithm>
#include <bit>
#include <type_traits>
#include <vector>

namespace fb::dem {

template <contact::ContactLaw Law>
class WallLoop {
public:
    explicit WallLoop(const MaterialTable& t) {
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

    // Takes this step's columns from the contact system's view (which declares them), and sizes
    // the wall force buffer for this list's near-wall particles.
    template <class V>
    void prepare(V& v) {
        auto x = v.template get<particle::Position>();
        auto u = v.template get<particle::Velocity>();
        auto w = v.template get<particle::AngularVelocity>();
        auto spr = v.template get<WallSpring>();
        const auto& dom = v.template get<Domain>();
        const auto& walls = v.template get<Walls>();
        const auto& nl = v.template get<NeighborList>();
        ft_.resize(6 * nl.near_wall.size());
        a_ = {x.comp(0), x.comp(1), x.comp(2), u.comp(0), u.comp(1), u.comp(2),
              w.comp(0), w.comp(1), w.comp(2), v.template get<particle::Diameter>().comp(0),
              v.template get<particle::Mass>().comp(0), {},
              v.template get<WallContactMask>().comp(0), ft_.data(), {}, {}, {}, {}};
        for (int k = 0; k < 18; ++k)
            a_.spring[k] = spr.comp(k);
        for (int k = 0; k < 3; ++k) {
            a_.lo[k] = dom.lo[k];
            a_.hi[k] = dom.hi[k];
        }
        for (int k = 0; k < 6; ++k) {
            a_.present[k] = walls.present[k];
            a_.frictionless[k] = walls.frictionless[k];
        }
        material_ = v.template get<particle::Material>().comp(0);
        near_ = nl.near_wall.data();
        near_end_ = near_ + nl.near_wall.size();
        near_walls_ = nl.near_walls.data();
    }

    // The near-wall particles among the rows [begin, end), as positions in near_wall (the list is
    // in increasing order).
    [[nodiscard]] std::pair<std::size_t, std::size_t> rows(std::size_t begin,
                                                           std::size_t end) const noexcept {
        const auto lo = std::lower_bound(near_, near_end_, begin);
        const auto hi = std::lower_bound(lo, near_end_, end);
        return {static_cast<std::size_t>(lo - near_), static_cast<std::size_t>(hi - near_)};
    }

    // The wall contacts of near_wall[q_begin, q_end): their springs, the wall force and torque of
    // each (written into the buffer, by near-wall entry), and the statistics added to acc.
    ContactStats run(double dt, std::size_t q_begin, std::size_t q_end, ContactStats acc) {
        const simd::WallArrays& a = a_;
        const std::uint32_t* const near = near_;
        if constexpr (std::is_same_v<Law, contact::LinearSpringDashpot>) {
            if (avx512_) {
                const Law& l = laws_[0];
                return simd::lsd_walls_avx512(a, {l.k_n(), l.k_t(), l.mu_f(), l.c_n(), l.c_t()}, dt,
                                              near, near_walls_, q_begin, q_end, acc);
            }
        }
        for (std::size_t q = q_begin; q != q_end; ++q) {
            const std::size_t i = near[q];
            const double ri = 0.5 * a.dia[i];
            Vec3 fi{}, ti{};
            std::uint8_t bits = a.mask[i];
            for (unsigned nw = near_walls_[q]; nw != 0; nw &= nw - 1) { // increasing wall order
                const int wall = std::countr_zero(nw);
                double delta = 0;
                if (!simd::touches_wall(a, wall, i, ri, bits, delta))
                    continue;
                double* s0 = a.spring[3 * wall];
                double* s1 = a.spring[3 * wall + 1];
                double* s2 = a.spring[3 * wall + 2];
                const Vec3 nrm = wall_normal(wall);
                const Vec3 vi{a.u0[i], a.u1[i], a.u2[i]};
                const Vec3 wi{a.w0[i], a.w1[i], a.w2[i]};
                contact::Pair p{delta, nrm, vi + cross(wi, ri * nrm), a.mass[i]};
                Vec3 s{s0[i], s1[i], s2[i]};
                const Law& law = (a.frictionless[wall] ? slip_laws_ : laws_)[material_[i]];
                const contact::Result res = law.evaluate(p, s, dt);
                s0[i] = s.x;
                s1[i] = s.y;
                s2[i] = s.z;
                fi += res.force;
                ti += cross(ri * nrm, res.tangential);
                acc.max_overlap_ratio = std::max(acc.max_overlap_ratio, delta / a.dia[i]);
                ++acc.contacts;
                acc.sliding += res.sliding ? 1 : 0;
            }
            a.mask[i] = bits;
            double* const out = a.ft + 6 * q;
            out[0] = fi.x;
            out[1] = fi.y;
            out[2] = fi.z;
            out[3] = ti.x;
            out[4] = ti.y;
            out[5] = ti.z;
        }
        return acc;
    }

    // The wall force and torque of near_wall[q_begin, q_end) (this step's run) added into their
    // particles' lines of the contact load (F x y z, T x y z, simd::acc_stride apart).
    void add_to(std::size_t q_begin, std::size_t q_end, double* lines) const {
        const double* in = ft_.data() + 6 * q_begin;
        for (std::size_t q = q_begin; q != q_end; ++q, in += 6) {
            double* const l = lines + simd::acc_stride * near_[q];
            for (int k = 0; k < 6; ++k)
                l[k] += in[k];
        }
    }

private:
    std::vector<Law> laws_;
    std::vector<Law> slip_laws_; // the same with mu_f = 0, for Walls::frictionless
    bool avx512_ = false;
    simd::WallArrays a_{};
    const std::uint8_t* material_ = nullptr;
    const std::uint32_t* near_ = nullptr;
    const std::uint32_t* near_end_ = nullptr;
    const std::uint8_t* near_walls_ = nullptr;
    std::vector<double> ft_; // per near_wall entry: this step's wall force (3), torque (3)
};

} // namespace fb::dem
