#include "systems/dem/neighbor_search.hpp"

#include "engine/parallel.hpp"
#include "systems/dem/contacts_avx512.hpp"
#include "systems/dem/neighbor_avx512.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace fb::dem {

BinGrid::BinGrid(const Domain& dom, double min_side, std::size_t max_bins) {
    // A sparse scene in a large box would get more bins than particles: widen the bins (still
    // >= min_side, so the search stays correct) until there are at most max_bins.
    double side = min_side;
    for (;;) {
        std::size_t total = 1;
        for (int k = 0; k < 3; ++k) {
            const double len = dom.hi[k] - dom.lo[k];
            n[k] = std::max(1, static_cast<int>(std::floor(len / side)));
            lo[k] = dom.lo[k];
            inv_h[k] = static_cast<double>(n[k]) / len;
            total *= static_cast<std::size_t>(n[k]);
        }
        if (total <= max_bins)
            return;
        side *= 1.25;
    }
}

std::array<int, 3> BinGrid::bin3(double x, double y, double z) const noexcept {
    const double p[3] = {x, y, z};
    std::array<int, 3> b{};
    for (int k = 0; k < 3; ++k) {
        // Clamped: a particle slightly outside the box (a wall overlap) bins with the edge.
        const double c = std::floor((p[k] - lo[k]) * inv_h[k]);
        // !(c >= 0) also sends NaN to bin 0 (the caller refuses non-finite positions; this only
        // keeps a bad value from indexing outside the bins).
        b[k] = !(c >= 0) ? 0 : (c >= n[k] ? n[k] - 1 : static_cast<int>(c));
    }
    return b;
}

std::uint32_t contact_block(std::size_t n) noexcept {
    const std::size_t b = std::max<std::size_t>(2048, (n + 15) / 16);
    return static_cast<std::uint32_t>(std::min<std::size_t>(b, 0x7fffffff));
}

double max_displacement2(FieldSpan<const double, 3> x, FieldSpan<const double, 3> ref) {
    const std::size_t n = x.size();
    auto block = [&](const tbb::blocked_range<std::size_t>& r, double m) {
        const double *x0 = x.comp(0), *x1 = x.comp(1), *x2 = x.comp(2);
        const double *r0 = ref.comp(0), *r1 = ref.comp(1), *r2 = ref.comp(2);
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
            const double a = x0[i] - r0[i], b = x1[i] - r1[i], c = x2[i] - r2[i];
            const double q = a * a + b * b + c * c;
            m = max_keeping_nan(m, q);
        }
        return m;
    };
    const tbb::blocked_range<std::size_t> all(0, n, default_grain);
    if (n <= default_grain)
        return block(all, 0.0);
    return tbb::parallel_reduce(all, 0.0, block, max_keeping_nan);
}

namespace {
// The scalar twin of simd::candidates_avx512 (neighbor_avx512.hpp): the same list, entry for
// entry. d2 = dx dx + dy dy + dz dz against (r_i + d_j/2 + skin)^2 and (r_i + d_j/2)^2.
std::uint64_t scalar_candidates(const simd::CandidateProbe& p, const std::uint32_t* q0,
                                const std::uint32_t* q1, int ranges, std::uint32_t* touch,
                                std::uint32_t* apart) {
    std::uint32_t nt = 0, na = 0;
    for (int k = 0; k < ranges; ++k)
        for (std::uint32_t q = q0[k]; q != q1[k]; ++q) {
            const std::uint32_t j = p.sorted[q];
            if (j <= p.i) // half list: the pair belongs to its smaller index
                continue;
            const double dx = p.x0[j] - p.x, dy = p.x1[j] - p.y, dz = p.x2[j] - p.z;
            const double tch = p.r + 0.5 * p.dia[j];
            const double cut = tch + p.skin, d2 = dx * dx + dy * dy + dz * dz;
            if (d2 < cut * cut) {
                if (d2 < tch * tch)
                    touch[nt++] = j;
                else
                    apart[na++] = j;
            }
        }
    return std::uint64_t{nt} | (std::uint64_t{na} << 32);
}
} // namespace

double max_diameter(FieldSpan<const double, 1> diameter) {
    return tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, diameter.size(), default_grain), 0.0,
        [&](const tbb::blocked_range<std::size_t>& r, double m) {
            for (std::size_t i = r.begin(); i != r.end(); ++i)
                m = std::max(m, diameter[i]);
            return m;
        },
        [](double a, double b) { return std::max(a, b); }); // a maximum: any order
}

BinnedParticles bin_particles(const BinGrid& g, FieldSpan<const double, 3> x) {
    const std::size_t n = x.size();
    BinnedParticles out;
    // The bins in parallel (the floors are most of it), the counts and the scatter in order.
    std::vector<std::uint32_t> bin_of(n);
    out.start.assign(g.bins() + 1, 0);
    out.sorted.resize(n);
    parallel_for_blocks(n, [&](std::size_t b0, std::size_t e0) {
        for (std::size_t i = b0; i < e0; ++i) {
            const auto b = g.bin3(x(i, 0), x(i, 1), x(i, 2));
            bin_of[i] = static_cast<std::uint32_t>(b[0] + g.n[0] * (b[1] + g.n[1] * b[2]));
        }
    });
    for (std::size_t i = 0; i < n; ++i)
        ++out.start[bin_of[i] + 1];
    for (std::size_t b = 0; b < g.bins(); ++b)
        out.start[b + 1] += out.start[b];
    std::vector<std::uint32_t> fill(out.start.begin(), out.start.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
        out.sorted[fill[bin_of[i]]++] = static_cast<std::uint32_t>(i);
    return out;
}

void build_neighbor_list(NeighborList& nl, FieldSpan<const double, 3> ref,
                         FieldSpan<const double, 1> diameter, const Domain& dom,
                         const Walls* walls, const std::uint8_t* wall_mask) {
    const std::size_t n = ref.size();
    const double d_max = max_diameter(diameter);
    const double skin = nl.skin;
    const BinGrid g(dom, d_max + skin, 4 * n + 64);
    const BinnedParticles bins = bin_particles(g, ref);
    const std::vector<std::uint32_t>& start = bins.start;
    const std::vector<std::uint32_t>& sorted = bins.sorted;
    // One visit per particle: each chunk of rows collects its rows into its own buffer (the
    // counts go to offset), then the chunks are copied in place after the prefix sum. (It was
    // two visits, count then fill: the candidate loop twice. In a bubbling A bed the list is
    // rebuilt every ~20-70 particle steps and the visits were most of a rebuild.)
    // Each row holds the pairs touching at the build first, then the others (each group in bin
    // order). The contact loop branches on "touches" per entry; most contacts last many steps, so
    // in this order its branch goes taken ... taken, not taken ... not taken along a row instead
    // of at random, and a misprediction (which also discards the work of the following entries
    // in flight) comes about once a row.
    // The candidates of particle i: the 27 bins around its own, taken as 9 ranges of `sorted`
    // (the three bins of a (z, y) row are consecutive, the bins being numbered x fastest), in
    // the order z, y, then x and index. A bin lists its particles in increasing index.
    const bool use_avx512 = simd::contact_kernel() == simd::Kernel::avx512;
    // The vector loop's copies of the positions and diameters in bin order (CandidateProbe).
    std::vector<double> in_bins(use_avx512 ? 4 * n : 0);
    if (use_avx512)
        parallel_for_blocks(n, [&](std::size_t b, std::size_t e) {
            for (std::size_t q = b; q < e; ++q) {
                const std::uint32_t j = sorted[q];
                in_bins[q] = ref(j, 0);
                in_bins[n + q] = ref(j, 1);
                in_bins[2 * n + q] = ref(j, 2);
                in_bins[3 * n + q] = diameter[j];
            }
        });
    constexpr std::size_t chunk = 1024;
    const std::size_t chunks = (n + chunk - 1) / chunk;
    std::vector<std::vector<std::uint32_t>> rows(chunks), near(chunks), crossing(chunks);
    std::vector<std::vector<std::uint8_t>> near_bits(chunks);
    nl.offset.assign(n + 1, 0);
    // Particles that can reach a wall before the next build (or still hold a wall spring), per
    // chunk, in index order. A wall whose contact bit is set is kept whatever the gap: its
    // spring must be reset by the wall loop when the contact ends.
    auto near_walls = [&](std::size_t k) {
        near[k].clear();
        near_bits[k].clear();
        if (!walls)
            return;
        for (std::size_t i = k * chunk, end = std::min(n, (k + 1) * chunk); i < end; ++i) {
            const double reach = 0.5 * diameter[i] + skin;
            unsigned bits = wall_mask ? wall_mask[i] : 0u;
            for (int w = 0; w < 6; ++w) {
                if (!walls->present[w])
                    continue;
                const int a = w / 2;
                const double gap = (w % 2) ? dom.hi[a] - ref(i, a) : ref(i, a) - dom.lo[a];
                if (gap < reach)
                    bits |= 1u << w;
            }
            if (bits != 0) {
                near[k].push_back(static_cast<std::uint32_t>(i));
                near_bits[k].push_back(static_cast<std::uint8_t>(bits));
            }
        }
    };
    auto fill_chunk = [&](std::size_t k) {
        // Raw pointers in locals: through the spans and vectors captured by reference, each was
        // reloaded after every store of the loop (a store that may alias them).
        const double* const bp = in_bins.data();
        simd::CandidateProbe p{ref.comp(0),
                               ref.comp(1),
                               ref.comp(2),
                               diameter.comp(0),
                               sorted.data(),
                               bp,
                               bp + n,
                               bp + 2 * n,
                               bp + 3 * n,
                               0,
                               0,
                               0,
                               0,
                               skin,
                               0};
        const std::uint32_t* const st = start.data();
        std::vector<std::uint32_t>& out = rows[k];
        std::vector<std::uint32_t> later; // this row's pairs that do not touch yet
        std::size_t used = 0;
        auto room = [](std::vector<std::uint32_t>& v, std::size_t need) {
            if (v.size() < need)
                v.resize(std::max(2 * v.size(), need));
        };
        for (std::size_t i = k * chunk, end = std::min(n, (k + 1) * chunk); i < end; ++i) {
            p.x = p.x0[i];
            p.y = p.x1[i];
            p.z = p.x2[i];
            p.r = 0.5 * p.dia[i];
            p.i = static_cast<std::uint32_t>(i);
            const auto b = g.bin3(p.x, p.y, p.z);
            const int x_lo = std::max(0, b[0] - 1), x_hi = std::min(g.n[0] - 1, b[0] + 1);
            std::uint32_t q0[9], q1[9];
            int ranges = 0;
            std::size_t len = 0;
            for (int bz = std::max(0, b[2] - 1); bz <= std::min(g.n[2] - 1, b[2] + 1); ++bz)
                for (int by = std::max(0, b[1] - 1); by <= std::min(g.n[1] - 1, b[1] + 1); ++by) {
                    const std::size_t row = g.n[0] * (by + static_cast<std::size_t>(g.n[1]) * bz);
                    q0[ranges] = st[row + x_lo];
                    q1[ranges] = st[row + x_hi + 1];
                    len += q1[ranges] - q0[ranges];
                    ++ranges;
                }
            room(out, used + len + 8);
            room(later, len + 8);
            std::uint32_t* const touch = out.data() + used;
            const std::uint64_t c =
                use_avx512 ? simd::candidates_avx512(p, q0, q1, ranges, touch, later.data())
                           : scalar_candidates(p, q0, q1, ranges, touch, later.data());
            const std::size_t touching = c & 0xffffffffu, apart = c >> 32;
            std::copy(later.begin(), later.begin() + static_cast<std::ptrdiff_t>(apart),
                      out.begin() + static_cast<std::ptrdiff_t>(used + touching));
            used += touching + apart;
            nl.offset[i + 1] = static_cast<std::uint32_t>(touching + apart);
        }
        out.resize(used);
    };
    parallel_for_blocks(
        chunks,
        [&](std::size_t b, std::size_t e) {
            for (std::size_t k = b; k < e; ++k) {
                fill_chunk(k);
                near_walls(k);
            }
        },
        1);
    for (std::size_t i = 0; i < n; ++i)
        nl.offset[i + 1] += nl.offset[i];
    nl.index.resize(nl.offset[n]);
    nl.rev_pos.resize(nl.index.size());
    // Transpose of the entries whose partner lies past the block after their owner's (the
    // contact loop adds the others straight into the partner): those that name partner j get
    // consecutive slots, in increasing e. Each chunk copies its rows in place and lists its
    // crossing entries (few: a block is a run of bin layers after the spatial sort), in
    // increasing e; the slots are then given in chunk order, so in increasing e overall.
    nl.block = contact_block(n);
    const std::uint64_t blk = nl.block;
    parallel_for_blocks(
        chunks,
        [&](std::size_t b, std::size_t e) {
            for (std::size_t k = b; k < e; ++k) {
                const std::uint32_t base = nl.offset[k * chunk];
                std::copy(rows[k].begin(), rows[k].end(), nl.index.begin() + base);
                std::fill(nl.rev_pos.begin() + base, nl.rev_pos.begin() + base + rows[k].size(),
                          NeighborList::no_slot);
                crossing[k].clear();
                for (std::size_t i = k * chunk, end = std::min(n, (k + 1) * chunk); i < end; ++i) {
                    // j / blk > i / blk + 1, without a division per entry
                    const std::uint64_t past = (i / blk + 2) * blk;
                    for (std::uint32_t q = nl.offset[i]; q != nl.offset[i + 1]; ++q)
                        if (nl.index[q] >= past)
                            crossing[k].push_back(q);
                }
            }
        },
        1);
    nl.rev_offset.assign(n + 1, 0);
    for (const auto& c : crossing)
        for (const std::uint32_t q : c)
            ++nl.rev_offset[nl.index[q] + 1];
    for (std::size_t i = 0; i < n; ++i)
        nl.rev_offset[i + 1] += nl.rev_offset[i];
    {
        std::vector<std::uint32_t> fill(nl.rev_offset.begin(), nl.rev_offset.end() - 1);
        for (const auto& c : crossing)
            for (const std::uint32_t q : c)
                nl.rev_pos[q] = fill[nl.index[q]]++;
    }
    nl.near_wall.clear();
    nl.near_walls.clear();
    for (std::size_t k = 0; k < chunks; ++k) {
        nl.near_wall.insert(nl.near_wall.end(), near[k].begin(), near[k].end());
        nl.near_walls.insert(nl.near_walls.end(), near_bits[k].begin(), near_bits[k].end());
    }
    ++nl.generation;
    nl.valid = true;
}

} // namespace fb::dem
