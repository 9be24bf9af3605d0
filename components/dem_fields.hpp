#pragma once
// Soft-sphere DEM state (SPEC.md §2 "Particles"): contact materials, the per-contact tangential
// spring history, the wall-contact history, the Verlet neighbour list and the contact statistics
// the health check reads. Data only; the laws and loops live in systems/dem/.
//
// Contact history survives the two structural changes of a run:
//  - neighbour-list rebuilds: the history is keyed by the partner particle, not by list entry;
//  - reordering (spatial sorting, removal): ContactHistory::permute() is attached to the particle
//    set's permute listener and remaps both the owner rows and the partner indices.
// Both it and the wall springs (a particle column) are written into every checkpoint, so a restart
// continues every contact with its accumulated tangential displacement.
#include "components/field.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <istream>
#include <limits>
#include <numbers>
#include <ostream>
#include <span>
#include <string_view>
#include <vector>

namespace fb::dem {

using K = EntityKind;

// Parameters of one contact pair type (SI). Damping is derived once from the restitution
// coefficients, eta = 2 zeta sqrt(m_ab k) with
//   zeta = -ln e / sqrt(pi^2 + ln^2 e)                                        [-]
// so that eta_n = -2 ln(e_n) sqrt(m_ab k_n) / sqrt(pi^2 + ln^2 e_n) (SPEC.md §2) and, with the
// tangential effective mass (2/7) m_ab of a solid sphere, eta_t = 2 zeta_t sqrt((2/7) m_ab k_t).
struct ContactMaterial {
    double k_n = 0;  // normal stiffness [N/m]
    double k_t = 0;  // tangential stiffness [N/m]
    double e_n = 1;  // normal restitution [-]
    double e_t = 1;  // tangential restitution [-]
    double mu_f = 0; // Coulomb friction coefficient [-]

    [[nodiscard]] static double damping_ratio(double e) noexcept {
        const double l = std::log(e);
        return -l / std::sqrt(std::numbers::pi * std::numbers::pi + l * l);
    }

    [[nodiscard]] double zeta_n() const noexcept { return damping_ratio(e_n); }

    [[nodiscard]] double zeta_t() const noexcept { return damping_ratio(e_t); }
};

// Materials by index (particle::Material), the pair table and the wall table.
struct MaterialTable {
    static constexpr std::string_view name = "dem_materials";
    std::size_t count = 1;
    std::vector<ContactMaterial> pair; // count x count, symmetric
    std::vector<ContactMaterial> wall; // per particle material

    [[nodiscard]] const ContactMaterial& between(std::size_t a, std::size_t b) const noexcept {
        return pair[a * count + b];
    }

    // One material for everything (particle-particle and particle-wall alike).
    static MaterialTable single(const ContactMaterial& m) {
        MaterialTable t;
        t.count = 1;
        t.pair = {m};
        t.wall = {m};
        return t;
    }
};

// Which of the six box walls exist; the planes are the Domain faces. Order: -x, +x, -y, +y, -z, +z.
// A frictionless wall takes its particle contacts with mu_f = 0 (normal spring and dashpot only,
// no tangential force): the particle counterpart of a free-slip gas wall.
struct Walls {
    static constexpr std::string_view name = "dem_walls";
    std::array<bool, 6> present{true, true, true, true, true, false};
    std::array<bool, 6> frictionless{};
};

// Half Verlet list in CSR form: each pair is listed once, in the row of its smaller index. The
// partners of i are index[offset[i] .. offset[i+1]), all j > i with |x_i - x_j| < r_i + r_j + skin
// at the last build. Rebuilt when the largest displacement since the build exceeds skin/2, which
// keeps every pair that can touch in the list (each partner moved less than skin/2). Positions at
// the last build are the particle column ReferencePosition; a list is always built from it, so a
// restart or a re-sort rebuilds exactly the list the uninterrupted run holds.
//
// The rows are cut into contact blocks of `block` consecutive owners (a function of the particle
// count alone, so the same for any thread count): the contact loop writes the reaction of a pair
// whose partner lies in the owner's block or the next one straight into the partner's
// accumulator (even blocks first, then odd ones: particle_contacts.hpp), and only the pairs that
// cross past the next block go through a buffer. rev_offset / rev_pos is the transpose of those
// crossing entries: the ones whose partner is j get the slots rev_offset[j] .. rev_offset[j+1]
// (in increasing e), rev_pos[e] is the slot of entry e (no_slot for an entry that does not
// cross), so a particle gathers the reactions of the crossing pairs from consecutive slots, in a
// fixed order.
// near_wall lists (in increasing order) the particles whose centre was within r + skin of a
// present wall at the build, or that touched a wall: only they can touch a wall before the next
// build (each moves less than skin/2). near_walls[q] holds which walls: the wall loops test only
// those (a particle of the 6-diameter-deep Geldart-A bed is near one wall, not six).
struct NeighborList {
    static constexpr std::string_view name = "dem_neighbor_list";
    double skin = 0;                    // [m]
    std::vector<std::uint32_t> offset;  // n + 1
    std::vector<std::uint32_t> index;   // partner of entry e (> its owner)
    static constexpr std::uint32_t no_slot = 0xffffffffu;
    std::uint32_t block = 1;               // owners per contact block
    std::vector<std::uint32_t> rev_offset; // n + 1, crossing entries only
    std::vector<std::uint32_t> rev_pos;    // slot of a crossing entry e in partner order, or no_slot
    std::vector<std::uint32_t> near_wall;  // particles that may touch a wall
    std::vector<std::uint8_t> near_walls;  // per near_wall entry: bit w set if it may touch wall w
    std::uint64_t generation = 0;  // builds so far in this process (aligns the contact history)
    bool valid = false;          // list matches ReferencePosition and the particle order
    bool reference_valid = false; // ReferencePosition holds the positions of a build
    std::int64_t rebuilds = 0;   // builds triggered by displacement (statistics)
    std::int64_t resorts = 0;    // builds after a reorder or restart (same reference)
    // A bound on every particle's displacement since the reference: the exact displacement
    // when it was last computed (zero at a build), plus dt max_i |v_i| of each drift since,
    // kept by NeighborSearch while it sees every step (bound_step: the last one). Not saved: a
    // load or a step it did not see leaves it unknown, and the exact displacement decides.
    double drift_bound = 0;        // [m]
    std::int64_t bound_step = -2;  // -2: unknown

    [[nodiscard]] std::size_t pairs() const noexcept { return index.size(); }

    [[nodiscard]] std::size_t bytes() const noexcept {
        return (offset.capacity() + index.capacity() + rev_offset.capacity() +
                rev_pos.capacity() + near_wall.capacity()) *
                   sizeof(std::uint32_t) +
               near_walls.capacity();
    }

    void save(std::ostream& os) const {
        const std::uint8_t r = reference_valid ? 1 : 0;
        os.write(reinterpret_cast<const char*>(&r), 1);
        os.write(reinterpret_cast<const char*>(&rebuilds), sizeof rebuilds);
        os.write(reinterpret_cast<const char*>(&resorts), sizeof resorts);
    }

    void load(std::istream& is) {
        std::uint8_t r = 0;
        is.read(reinterpret_cast<char*>(&r), 1);
        is.read(reinterpret_cast<char*>(&rebuilds), sizeof rebuilds);
        is.read(reinterpret_cast<char*>(&resorts), sizeof resorts);
        reference_valid = r != 0;
        valid = false; // the list itself is derived: rebuilt from ReferencePosition
        bound_step = -2;
    }
};

// Per-contact tangential spring history of particle-particle contacts, one entry per pair, held
// by the pair's owner (its smaller index): partner j > i and the spring delta_t [m] as seen from
// the owner. While `aligned_to` equals the list's generation the entries are exactly the list's
// (offset, partner as NeighborList offset, index), so the contact kernel reads and writes entry e
// in place with no lookup; `touching` marks the pairs in contact (the others hold a zero spring).
// After a rebuild, a permutation or a load the rows hold only the touching pairs, in any order,
// and align() maps them onto the new list by partner (a pair not found has separated: it is
// dropped, which is how its spring resets).
//
// The spring is stored in single precision: the kernels compute in double and round the new
// spring to float once per step when they store it. It is the largest stream of the contact
// loop (read for every list entry, written for every touching one), and half the bytes made the
// settled B bed's step 1.04 times faster on 1 and on 2 threads (bench/README.md,
// "Which choices bought what"). The rounding is 6e-8 of the spring per step, unbiased; a spring
// of a settled contact (~1e-9 m) changes by ~1e-12 m per step, far above it. Checkpoints keep
// the doubles of before, so either layout reads the other's.
struct ContactHistory {
    static constexpr std::string_view name = "dem_contact_history";
    static constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
    static constexpr std::uint64_t unaligned = std::numeric_limits<std::uint64_t>::max();

    std::vector<std::uint32_t> offset{0}; // n + 1
    std::vector<std::uint32_t> partner;   // per entry
    std::vector<float> spring;            // [3 e + c]
    std::vector<std::uint8_t> touching;   // per entry: 1 while in contact
    std::uint64_t aligned_to = unaligned; // NeighborList::generation of the layout
    std::vector<float> spare_spring;          // align()'s next layout (no state between calls)
    std::vector<std::uint8_t> spare_touching; // likewise

    [[nodiscard]] std::size_t size() const noexcept { return offset.size() - 1; }

    [[nodiscard]] std::size_t bytes() const noexcept {
        return offset.capacity() * 4 + partner.capacity() * 4 +
               (spring.capacity() + spare_spring.capacity()) * sizeof(float) +
               touching.capacity() + spare_touching.capacity();
    }

    // An empty history for n particles.
    void resize(std::size_t n) {
        offset.assign(n + 1, 0);
        partner.clear();
        spring.clear();
        touching.clear();
        aligned_to = unaligned;
    }

    [[nodiscard]] std::size_t contacts() const noexcept {
        std::size_t c = 0;
        for (auto t : touching)
            c += t;
        return c;
    }

    // Maps the touching pairs onto the layout of the list (offset, index) of `generation`.
    // for_rows(n, body) runs body(begin, end) over the rows [0, n), in any split (each row is
    // independent): ParticleContacts passes its parallel loop. The new layout is built in the
    // spare buffers (kept between builds: no allocation, no page faults, and the zeroing is done
    // by the row loop), which then change places with the current ones.
    template <class ForRows>
    void align(const std::vector<std::uint32_t>& l_offset,
               const std::vector<std::uint32_t>& l_index, std::uint64_t generation,
               ForRows&& for_rows) {
        const std::size_t n = l_offset.size() - 1;
        const bool had = size() == n;
        spare_spring.resize(3 * l_index.size());
        spare_touching.resize(l_index.size());
        float* const s = spare_spring.data();
        std::uint8_t* const t = spare_touching.data();
        for_rows(n, [&](std::size_t begin, std::size_t end) {
            for (std::size_t i = begin; i < end; ++i) {
                const std::uint32_t lo = l_offset[i], hi = l_offset[i + 1];
                std::fill(s + 3 * std::size_t{lo}, s + 3 * std::size_t{hi}, 0.0f);
                std::fill(t + lo, t + hi, std::uint8_t{0});
                if (!had)
                    continue;
                for (std::uint32_t q = offset[i]; q != offset[i + 1]; ++q) {
                    if (!touching[q])
                        continue;
                    for (std::uint32_t e = lo; e != hi; ++e)
                        if (l_index[e] == partner[q]) {
                            t[e] = 1;
                            for (int k = 0; k < 3; ++k)
                                s[3 * e + k] = spring[3 * q + k];
                            break;
                        }
                }
            }
        });
        offset = l_offset;
        partner.resize(l_index.size());
        for_rows(n, [&](std::size_t begin, std::size_t end) {
            std::copy(l_index.begin() + l_offset[begin], l_index.begin() + l_offset[end],
                      partner.begin() + l_offset[begin]);
        });
        spring.swap(spare_spring);
        touching.swap(spare_touching);
        aligned_to = generation;
    }

    void align(const std::vector<std::uint32_t>& l_offset,
               const std::vector<std::uint32_t>& l_index, std::uint64_t generation) {
        align(l_offset, l_index, generation,
              [](std::size_t n, auto&& body) { body(std::size_t{0}, n); });
    }

    // Applies a particle permutation or removal: new_to_old[i] is the old index of new i. Partners
    // that no longer exist lose their contact; a pair whose order flips changes owner and its
    // spring changes sign (it is seen from the other side).
    void permute(std::span<const std::uint32_t> new_to_old) {
        const std::size_t n_old = size();
        std::vector<std::uint32_t> old_to_new(n_old, none);
        for (std::size_t i = 0; i < new_to_old.size(); ++i)
            old_to_new[new_to_old[i]] = static_cast<std::uint32_t>(i);
        const std::size_t n = new_to_old.size();
        auto each = [&](auto&& f) { // visits (new owner, new partner, sign) of each touching pair
            for (std::size_t i = 0; i < n; ++i) {
                const std::size_t o = new_to_old[i];
                for (std::uint32_t q = offset[o]; q != offset[o + 1]; ++q) {
                    const std::uint32_t p = partner[q] < n_old ? old_to_new[partner[q]] : none;
                    if (!touching[q] || p == none)
                        continue;
                    const auto a = static_cast<std::uint32_t>(i);
                    if (a < p)
                        f(a, p, 1.0, q);
                    else
                        f(p, a, -1.0, q);
                }
            }
        };
        ContactHistory out;
        out.offset.assign(n + 1, 0);
        each([&](std::uint32_t a, std::uint32_t, double, std::uint32_t) { ++out.offset[a + 1]; });
        for (std::size_t i = 0; i < n; ++i)
            out.offset[i + 1] += out.offset[i];
        const std::size_t m = out.offset[n];
        out.partner.resize(m);
        out.spring.resize(3 * m);
        out.touching.assign(m, 1);
        std::vector<std::uint32_t> fill(out.offset.begin(), out.offset.end() - 1);
        each([&](std::uint32_t a, std::uint32_t b, double sign, std::uint32_t q) {
            const std::uint32_t e = fill[a]++;
            out.partner[e] = b;
            for (int k = 0; k < 3; ++k)
                out.spring[3 * e + k] = sign < 0 ? -spring[3 * q + k] : spring[3 * q + k];
        });
        *this = std::move(out);
    }

    // Only the touching pairs are written: n, then per particle its count, partners and springs.
    void save(std::ostream& os) const {
        const std::uint64_t n = size();
        os.write(reinterpret_cast<const char*>(&n), sizeof n);
        std::vector<std::uint32_t> cnt(n, 0), p;
        std::vector<double> s;
        for (std::size_t i = 0; i < n; ++i)
            for (std::uint32_t q = offset[i]; q != offset[i + 1]; ++q)
                if (touching[q]) {
                    ++cnt[i];
                    p.push_back(partner[q]);
                    s.insert(s.end(), &spring[3 * q], &spring[3 * q] + 3);
                }
        const std::uint64_t m = p.size();
        os.write(reinterpret_cast<const char*>(&m), sizeof m);
        os.write(reinterpret_cast<const char*>(cnt.data()),
                 static_cast<std::streamsize>(n * sizeof(std::uint32_t)));
        os.write(reinterpret_cast<const char*>(p.data()),
                 static_cast<std::streamsize>(m * sizeof(std::uint32_t)));
        os.write(reinterpret_cast<const char*>(s.data()),
                 static_cast<std::streamsize>(3 * m * sizeof(double)));
    }

    void load(std::istream& is) {
        std::uint64_t n = 0, m = 0;
        is.read(reinterpret_cast<char*>(&n), sizeof n);
        is.read(reinterpret_cast<char*>(&m), sizeof m);
        if (!is || n > (1ull << 32) || m > (1ull << 36)) {
            is.setstate(std::ios::failbit);
            return;
        }
        std::vector<std::uint32_t> cnt(n);
        is.read(reinterpret_cast<char*>(cnt.data()),
                static_cast<std::streamsize>(n * sizeof(std::uint32_t)));
        offset.assign(n + 1, 0);
        for (std::size_t i = 0; i < n; ++i)
            offset[i + 1] = offset[i] + cnt[i];
        if (offset[n] != m) {
            is.setstate(std::ios::failbit);
            return;
        }
        partner.resize(m);
        spring.resize(3 * m);
        touching.assign(m, 1);
        is.read(reinterpret_cast<char*>(partner.data()),
                static_cast<std::streamsize>(m * sizeof(std::uint32_t)));
        std::vector<double> s(3 * m);
        is.read(reinterpret_cast<char*>(s.data()),
                static_cast<std::streamsize>(3 * m * sizeof(double)));
        // Exact for a checkpoint of this layout (its doubles were floats); a spring of the
        // double layout before rounds to the nearest float.
        std::transform(s.begin(), s.end(), spring.begin(),
                       [](double v) { return static_cast<float>(v); });
        aligned_to = unaligned;
    }
};

// Statistics of the last evaluation of one contact family (written by its kernel, read by the
// overlap guard and the probes). Maxima and integer counts: independent of the summation order.
struct ContactStats {
    double max_overlap_ratio = 0;  // max delta_n / d_p over contacts this step [-]
    std::int64_t contacts = 0;     // contacts (overlap > 0) this step, each pair once
    std::int64_t sliding = 0;      // of which sliding
};

// Two blocks' statistics together: a maximum and integer counts, so the reduction order cannot
// change the result.
[[nodiscard]] inline ContactStats merge(ContactStats a, const ContactStats& b) noexcept {
    a.max_overlap_ratio = std::max(a.max_overlap_ratio, b.max_overlap_ratio);
    a.contacts += b.contacts;
    a.sliding += b.sliding;
    return a;
}

struct ParticleContactStats : ContactStats {
    static constexpr std::string_view name = "dem_particle_contact_stats";
};

struct WallContactStats : ContactStats {
    static constexpr std::string_view name = "dem_wall_contact_stats";
};

// Largest overlap ratio seen since the start of the run (or restart), for the report.
struct OverlapRecord {
    static constexpr std::string_view name = "dem_overlap_record";
    double max_overlap_ratio = 0; // [-]
    double limit = 0.05;          // PhysicsError past this [-]
};

// clang-format off
// Positions at the last neighbour-list build [m].
struct ReferencePosition : FieldOf<double, 3, K::particle> { static constexpr std::string_view name = "dem_reference_position"; };
// Tangential spring of the contact with each wall (-x, +x, -y, +y, -z, +z), components 3w..3w+2 [m].
struct WallSpring        : FieldOf<double, 18, K::particle> { static constexpr std::string_view name = "dem_wall_spring"; };
// Bit w set while the particle touches wall w: lets the wall loop skip the 18 spring columns of
// the (many) particles that touch no wall.
struct WallContactMask   : FieldOf<std::uint8_t, 1, K::particle> { static constexpr std::string_view name = "dem_wall_contact_mask"; };
// clang-format on

} // namespace fb::dem
