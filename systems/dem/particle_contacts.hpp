#pragma once
// Contact forces and torques, for any ContactLaw: the particle pairs over the half Verlet list,
// and the box walls (WallLoop, wall_contacts.hpp) of each contact block right after its pairs, in
// the same task: the wall loop finds the block's positions and velocities in cache, and the wall
// contacts are no node of their own sharing the two threads with this one (on the 72 500-particle
// B bed the whole step is 1.11x faster so on 2 threads, 1.03x on 1; session 15, bench/README.md).
//
// Each pair is evaluated once, by its owner (the smaller index), in passes that are all
// race-free and independent of the thread count (STYLE.md §11: no atomics, fixed order). The
// sums go into particle::ContactLoad, one 64-byte line per particle (F x y z, T x y z, two of
// padding), which the kicks read as it is. The owners are cut into contact blocks of
// NeighborList::block consecutive rows (a function of the particle count alone), and block b may
// write the lines of its own rows and of block b + 1's. So the even blocks run first (in
// parallel: block b clears the lines of b and b + 1, then works its rows), then the odd ones
// (they clear nothing):
//   1. rows i of a block in order: for each list entry e = (i, j) evaluate the law, keep the
//      spring of entry e in place (ContactHistory is aligned with the list), add the pair's
//      force F_e and c_e = n x F_t,e to i's row sums and the reactions -F_e and r_j c_e to j's
//      line when j is in this block or the next; a pair whose partner lies further on stores
//      F_e and r_j c_e in slot rev_pos[e] of a buffer grouped by partner instead; at the row's
//      end its line gets (sum F_e, r_i sum c_e). Then the wall contacts of the block's near-wall
//      rows (WallLoop), added into their lines;
//   2. over the partners j with crossing slots only (parallel; after the spatial sort they are
//      few): add the reactions of j's slots, in increasing e (the transpose of the crossing
//      entries).
// So every line is summed in one fixed order: for a particle of an odd block, the reactions from
// the even block before it, then from the earlier rows of its own block, then its own pairs, its
// walls, then the crossing slots; for a particle of an even block, the reactions from the
// earlier rows of its block, its own pairs, its walls, the reactions from the odd block before
// it, then the crossing slots. (Without the pass that copied the lines into six force and torque
// columns for the kicks, the whole step went 1.04-1.10x faster on the A bed at rest, 1.02x on
// the B bed, 2 threads: session 35, bench/README.md.) After the spatial sort a block is a run of
// bin layers and nearly every pair lies within it or the next (reactions straight into the
// partner, not a slot for every pair: 0.82 of the contact time on the 72 500-particle B bed; the
// next block's pairs straight in as well, instead of through slots: session 14,
// bench/README.md). A slot holds zeros while its pair does not touch (zeroed at each list build
// and when a contact ends), so pass 2 sums its slots without a test. Newton's third law holds
// exactly for the force (the reaction is the negated value). The torque on a from a contact is
// (r_a n_a) x F_t,a; seen from b, n_b = -n and F_t,b = -F_t, so both are r c_e:
//   T_i = r_i sum over contacts of n x F_t                                         [N m]
// (the owner's contacts scaled once per row, each reaction by its partner's radius).
// History: entry e keeps the spring of pair e while it touches; a pair whose overlap has ended
// gets a zero spring (the reset), so a contact that starts again starts from zero. After a list
// rebuild, a reorder or a restart ContactHistory::align() maps the touching pairs onto the new
// list by partner before the first pass.
#include "components/dem_fields.hpp"
#include "components/particle_fields.hpp"
#include "engine/access.hpp"
#include "engine/parallel.hpp"
#include "engine/step_context.hpp"
#include "systems/dem/contact_law.hpp"
#include "systems/dem/contacts_avx512.hpp"
#include "systems/dem/linear_spring_dashpot.hpp"
#include "systems/dem/wall_contacts.hpp"

#include <algorithm>
#include <cmath>
#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>
#include <type_traits>
#include <vector>

namespace fb::dem {

template <contact::ContactLaw Law>
class ParticleContacts {
public:
    static constexpr std::string_view name = "dem_contacts";
    using reads = Reads<particle::Position,
                        particle::Velocity,
                        particle::AngularVelocity,
                        particle::Diameter,
                        particle::InvMass,
                        particle::Mass,
                        particle::Material,
                        Domain,
                        Walls,
                        NeighborList>;
    using writes = Writes<ContactHistory,
                          ParticleContactStats,
                          WallSpring,
                          WallContactMask,
                          WallContactStats>;
    using overwrites = Overwrites<particle::ContactLoad>;

    explicit ParticleContacts(const MaterialTable& t) : count_(t.count), walls_(t) {
        for (const auto& m : t.pair)
            laws_.emplace_back(m);
        // The vector loop exists for this law with one material (contacts_avx512.hpp); it gives
        // the scalar loop's bits, so the choice only changes the speed.
        if constexpr (std::is_same_v<Law, contact::LinearSpringDashpot>)
            avx512_ = count_ == 1 && simd::contact_kernel() == simd::Kernel::avx512;
    }

    template <class V>
    void run(const StepContext& ctx, V& v) {
        auto x = v.template get<particle::Position>();
        auto u = v.template get<particle::Velocity>();
        auto w = v.template get<particle::AngularVelocity>();
        auto d = v.template get<particle::Diameter>();
        auto inv_m = v.template get<particle::InvMass>();
        auto mat = v.template get<particle::Material>();
        const auto& nl = v.template get<NeighborList>();
        auto& hist = v.template get<ContactHistory>();
        auto load = v.template get<particle::ContactLoad>();
        static_assert(decltype(load)::stride == simd::acc_stride);
        const std::size_t n = x.size();
        if (hist.aligned_to != nl.generation) {
            if (hist.size() != n)
                hist.resize(n);
            hist.align(nl.offset, nl.index, nl.generation, [](std::size_t rows, auto&& body) {
                parallel_for_blocks(rows, body);
            });
        }
        if (pair_generation_ != nl.generation) { // a new list: every slot starts untouched
            pair_.assign(6 * std::size_t{nl.rev_offset.back()}, 0.0);
            pair_generation_ = nl.generation;
            // The partners with crossing slots, the only rows the second pass visits.
            slot_rows_.clear();
            for (std::size_t j = 0; j < n; ++j)
                if (nl.rev_offset[j] != nl.rev_offset[j + 1])
                    slot_rows_.push_back(static_cast<std::uint32_t>(j));
            if (avx512_) {
                // One diameter and one inverse mass for all: the vector loop's uniform path.
                // Both are fixed between list builds (a changed particle set rebuilds the list).
                const double* const dia = d.comp(0);
                const double* const im = inv_m.comp(0);
                uniform_ = n > 0 && std::all_of(dia, dia + n, [&](double q) { return q == dia[0]; })
                           && std::all_of(im, im + n, [&](double q) { return q == im[0]; });
                // The owner of every entry, so the vector loop needs no row search.
                row_of_.resize(nl.index.size());
                parallel_for_blocks(n, [&](std::size_t b, std::size_t e) {
                    for (std::size_t i = b; i < e; ++i)
                        std::fill(row_of_.begin() + nl.offset[i],
                                  row_of_.begin() + nl.offset[i + 1],
                                  static_cast<std::uint32_t>(i));
                });
            }
        }
        const double dt = ctx.dt;
        const double* xp[3] = {x.comp(0), x.comp(1), x.comp(2)};
        const double* up[3] = {u.comp(0), u.comp(1), u.comp(2)};
        const double* wp[3] = {w.comp(0), w.comp(1), w.comp(2)};
        const double* dp = d.comp(0);
        const double* imp = inv_m.comp(0);
        const std::uint8_t* matp = mat.comp(0);
        const std::uint32_t* off = nl.offset.data();
        const std::uint32_t* nb = nl.index.data();
        const std::uint32_t* slot = nl.rev_pos.data();
        float* spring = hist.spring.data();
        std::uint8_t* touching = hist.touching.data();
        double* pf = pair_.data();
        // The contact load: one line per particle, F x y z, T x y z, two of padding.
        double* const acc_lines = load.comp(0);
        constexpr std::size_t L = simd::acc_stride;

        const Law* const laws = laws_.data();
        const std::size_t count = count_;
        // One contact block, rows [begin, end): the partners below direct_end (this block and the
        // next) take their reactions straight into their accumulators, the others into slots.
        auto owners = [&](std::size_t begin,
                          std::size_t end,
                          std::size_t direct_end,
                          std::size_t zero_end,
                          std::size_t& zeroed,
                          ContactStats acc) {
            // Every pointer the loop uses is a local of this call. Captured by reference, each
            // was reloaded from memory after every store through `touching` (a uint8_t store may
            // alias anything): several dependent loads per list entry. (A/B on the 72 500-particle
            // B bed, 1 thread, with -fno-math-errno: 0.97 of the CPU time. Splitting each chunk
            // of rows into "find the touching entries" and "evaluate them" was tried again,
            // over chunks of 512 entries instead of single rows: 1.4-1.8x slower.)
            const double *const x0 = xp[0], *const x1 = xp[1], *const x2 = xp[2];
            const double *const u0 = up[0], *const u1 = up[1], *const u2 = up[2];
            const double *const w0 = wp[0], *const w1 = wp[1], *const w2 = wp[2];
            const double* const dia = dp;
            const double* const im = imp;
            const std::uint8_t* const mt = matp;
            const std::uint32_t* const o = off;
            const std::uint32_t* const nbr = nb;
            const std::uint32_t* const sl = slot;
            float* const spr = spring;
            std::uint8_t* const tch = touching;
            double* const buf = pf;
            double* const lines = acc_lines;
            const double h = dt;
            if constexpr (std::is_same_v<Law, contact::LinearSpringDashpot>) {
                if (avx512_) {
                    const simd::BlockArrays a{x0,  x1,  x2,  u0,    u1,
                                              u2,  w0,  w1,  w2,    dia,
                                              im,  o,   nbr, sl,    row_of_.data(),
                                              spr, tch, buf, lines, uniform_};
                    const Law& l = laws[0];
                    return simd::lsd_block_avx512(a,
                                                  {l.k_n(), l.k_t(), l.mu_f(), l.c_n(), l.c_t()},
                                                  h,
                                                  begin,
                                                  end,
                                                  direct_end,
                                                  zero_end,
                                                  zeroed,
                                                  acc);
                }
            }
            for (std::size_t i = begin; i != end; ++i) {
                const Vec3 xi{x0[i], x1[i], x2[i]};
                const Vec3 vi{u0[i], u1[i], u2[i]};
                const Vec3 wi{w0[i], w1[i], w2[i]};
                const double ri = 0.5 * dia[i];
                const double inv_mi = im[i];
                const Law* law_row = laws + static_cast<std::size_t>(mt[i]) * count;
                Vec3 fi{}, ci{};
                for (std::uint32_t e = o[i]; e != o[i + 1]; ++e) {
                    const std::uint32_t j = nbr[e];
                    const Vec3 dx{x0[j] - xi.x, x1[j] - xi.y, x2[j] - xi.z};
                    const double rj = 0.5 * dia[j];
                    const double rsum = ri + rj;
                    const double d2 = dot(dx, dx);
                    float* s_e = spr + 3 * e;
                    if (d2 >= rsum * rsum || d2 == 0.0) {
                        if (tch[e]) { // the contact ended: its spring resets
                            s_e[0] = s_e[1] = s_e[2] = 0.0f;
                            tch[e] = 0;
                            if (sl[e] != NeighborList::no_slot)
                                std::fill(buf + 6 * sl[e], buf + 6 * sl[e] + 6, 0.0);
                        }
                        continue;
                    }
                    // 1/|dx| = |dx| / |dx|^2: the root and the division run side by side
                    // instead of one after the other (both are on the way to the normal).
                    const double dist = std::sqrt(d2);
                    const double inv_d2 = 1.0 / d2;
                    const Vec3 nrm = (dist * inv_d2) * dx;
                    const Vec3 vj{u0[j], u1[j], u2[j]};
                    const Vec3 wj{w0[j], w1[j], w2[j]};
                    // v_rel = (v_i + w_i x r_i n) - (v_j + w_j x (-r_j n))
                    const Vec3 v_rel = (vi - vj) + cross(ri * wi + rj * wj, nrm);
                    contact::Pair p{rsum - dist, nrm, v_rel, 1.0 / (inv_mi + im[j])};
                    Vec3 s{s_e[0], s_e[1], s_e[2]};
                    const contact::Result res = law_row[mt[j]].evaluate(p, s, h);
                    s_e[0] = static_cast<float>(s.x);
                    s_e[1] = static_cast<float>(s.y);
                    s_e[2] = static_cast<float>(s.z);
                    tch[e] = 1;
                    const Vec3 c = cross(nrm, res.tangential);
                    if (j < direct_end) { // partner in this block or the next: straight in
                        double* lj = lines + L * j;
                        lj[0] -= res.force.x;
                        lj[1] -= res.force.y;
                        lj[2] -= res.force.z;
                        lj[3] += rj * c.x;
                        lj[4] += rj * c.y;
                        lj[5] += rj * c.z;
                    } else {
                        double* q = buf + 6 * sl[e];
                        q[0] = res.force.x;
                        q[1] = res.force.y;
                        q[2] = res.force.z;
                        q[3] = rj * c.x;
                        q[4] = rj * c.y;
                        q[5] = rj * c.z;
                    }
                    fi += res.force;
                    ci += c;
                    acc.max_overlap_ratio =
                        std::max(acc.max_overlap_ratio, p.delta / std::min(dia[i], dia[j]));
                    ++acc.contacts;
                    acc.sliding += res.sliding ? 1 : 0;
                }
                // Row i already holds the reactions of the earlier rows of its block (and, in an
                // odd block, of the even block before it).
                double* li = lines + L * i;
                li[0] += fi.x;
                li[1] += fi.y;
                li[2] += fi.z;
                li[3] += ri * ci.x;
                li[4] += ri * ci.y;
                li[5] += ri * ci.z;
            }
            return acc;
        };
        const std::uint32_t* roff = nl.rev_offset.data();
        // Pass 2: the crossing slots into their partners' lines, in increasing slot order.
        const std::uint32_t* const slot_rows = slot_rows_.data();
        auto partners = [&](std::size_t b, std::size_t end) {
            for (std::size_t r = b; r != end; ++r) {
                const std::uint32_t j = slot_rows[r];
                double* lj = acc_lines + L * j;
                for (std::uint32_t k = roff[j]; k != roff[j + 1]; ++k) {
                    const double* q = pf + 6 * k;
                    lj[0] -= q[0];
                    lj[1] -= q[1];
                    lj[2] -= q[2];
                    lj[3] += q[3];
                    lj[4] += q[4];
                    lj[5] += q[5];
                }
            }
        };
        // The wall contacts of a block's near-wall rows run right after its pairs
        // (wall_contacts.hpp): they write only their own buffer, so the order of blocks does not
        // matter to them.
        walls_.prepare(v);

        // Maxima and integer counts: the reduction order cannot change the result.
        struct Acc {
            ContactStats pairs, walls;
        };

        auto merge_acc = [](Acc lhs, const Acc& rhs) {
            return Acc{merge(lhs.pairs, rhs.pairs), merge(lhs.walls, rhs.walls)};
        };
        auto& stats = v.template get<ParticleContactStats>();
        auto& wall_stats = v.template get<WallContactStats>();
        const std::size_t block = nl.block;
        const std::size_t blocks = (n + block - 1) / block;
        zeroed_.resize(blocks);
        auto zero = [&](std::size_t begin, std::size_t end) {
            std::fill(acc_lines + L * begin, acc_lines + L * end, 0.0);
        };
        auto block_range = [&](std::size_t b, Acc acc) {
            const std::size_t begin = b * block, end = std::min(n, (b + 1) * block);
            const std::size_t next_end = std::min(n, (b + 2) * block);
            // The scalar loop's lines are cleared here; the vector loop clears them as it
            // reaches them (lsd_block_avx512), an odd block from where the even block before it
            // stopped, and never into the even block after it (already summed).
            if (b % 2 == 0 && !avx512_)
                zero(begin, next_end);
            std::size_t zeroed = b % 2 == 0 ? begin : std::max(begin, zeroed_[b - 1]);
            acc.pairs = owners(begin, end, next_end, b % 2 == 0 ? next_end : end, zeroed, acc.pairs);
            zeroed_[b] = zeroed;
            // The block's wall contacts, added into its rows' lines (no other task writes those
            // now: the blocks before and after it run in the other phase).
            const auto [q_begin, q_end] = walls_.rows(begin, end);
            acc.walls = walls_.run(dt, q_begin, q_end, acc.walls);
            walls_.add_to(q_begin, q_end, acc_lines);
            return acc;
        };
        if (blocks <= 1) { // one block: skip the task machinery (tests, tiny scenes)
            const Acc acc = block_range(0, Acc{});
            static_cast<ContactStats&>(stats) = acc.pairs;
            static_cast<ContactStats&>(wall_stats) = acc.walls;
            partners(0, slot_rows_.size());
            return;
        }
        // Blocks 2k + parity, k in [0, in_phase): the even ones, then the odd ones.
        auto phase = [&](std::size_t parity) {
            const std::size_t in_phase = (blocks - parity + 1) / 2;
            return tbb::parallel_reduce(
                tbb::blocked_range<std::size_t>(0, in_phase, 1),
                Acc{},
                [&](const tbb::blocked_range<std::size_t>& r, Acc acc) {
                    for (std::size_t k = r.begin(); k != r.end(); ++k)
                        acc = block_range(2 * k + parity, acc);
                    return acc;
                },
                merge_acc);
        };
        const Acc even = phase(0);
        const Acc all = merge_acc(even, phase(1));
        static_cast<ContactStats&>(stats) = all.pairs;
        static_cast<ContactStats&>(wall_stats) = all.walls;
        parallel_for_blocks(slot_rows_.size(), partners); // the few partners with slots
    }

private:
    std::size_t count_;
    std::vector<Law> laws_;
    bool avx512_ = false;
    bool uniform_ = false; // one diameter and inverse mass for all (set at each list build)
    WallLoop<Law> walls_;
    std::vector<std::uint32_t> row_of_; // owner row per list entry (the vector loop's)
    std::vector<std::uint32_t> slot_rows_; // the partners with crossing slots, increasing
    std::vector<double> pair_; // per crossing slot: F on the owner (3), n x F_t (3)
    std::vector<std::size_t> zeroed_; // per block: the vector loop's lines cleared below this
    std::uint64_t pair_generation_ = ~std::uint64_t{0}; // list build pair_ is laid out for
};

} // namespace fb::dem
