#include "systems/dem/neighbor_search.hpp"

#include "engine/parallel.hpp"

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

void build_neighbor_list(NeighborList& nl, FieldSpan<const double, 3> ref,
                         FieldSpan<const double, 1> diameter, const Domain& dom,
                         const Walls* walls, const std::uint8_t* wall_mask) {
    const std::size_t n = ref.size();
    double d_max = 0;
    for (std::size_t i = 0; i < n; ++i)
        d_max = std::max(d_max, diameter[i]);
    const double skin = nl.skin;
    const BinGrid g(dom, d_max + skin, 4 * n + 64);
    // Counting sort of particles into bins (stable: index order inside a bin).
    std::vector<std::uint32_t> bin_of(n), start(g.bins() + 1, 0), sorted(n);
    for (std::size_t i = 0; i < n; ++i) {
        const auto b = g.bin3(ref(i, 0), ref(i, 1), ref(i, 2));
        bin_of[i] = static_cast<std::uint32_t>(b[0] + g.n[0] * (b[1] + g.n[1] * b[2]));
        ++start[bin_of[i] + 1];
    }
    for (std::size_t b = 0; b < g.bins(); ++b)
        start[b + 1] += start[b];
    {
        std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
        for (std::size_t i = 0; i < n; ++i)
            sorted[fill[bin_of[i]]++] = static_cast<std::uint32_t>(i);
    }
    // The candidates of particle i within reach (d_i/2 + d_j/2 + skin), in bin order, to emit.
    auto visit = [&](std::size_t i, auto&& emit) {
        // Raw pointers in locals: through the spans and vectors captured by reference, each was
        // reloaded after every push_back of the caller (a store that may alias them).
        const double *const x0 = ref.comp(0), *const x1 = ref.comp(1), *const x2 = ref.comp(2);
        const double* const dia = diameter.comp(0);
        const std::uint32_t *const st = start.data(), *const srt = sorted.data();
        const double xi = x0[i], yi = x1[i], zi = x2[i];
        const double ri = 0.5 * dia[i];
        const auto b = g.bin3(xi, yi, zi);
        for (int bz = std::max(0, b[2] - 1); bz <= std::min(g.n[2] - 1, b[2] + 1); ++bz)
            for (int by = std::max(0, b[1] - 1); by <= std::min(g.n[1] - 1, b[1] + 1); ++by)
                for (int bx = std::max(0, b[0] - 1); bx <= std::min(g.n[0] - 1, b[0] + 1); ++bx) {
                    const std::size_t c = bx + g.n[0] * (by + static_cast<std::size_t>(g.n[1]) * bz);
                    // Half list: the pair belongs to its smaller index. A bin lists its particles
                    // in increasing index, so those above i are a suffix of it, and a bin whose
                    // last index is not above i is passed over with one test. The periodic
                    // spatial sort orders the particles by these bins, so between sorts that is
                    // nearly every bin before i's own in the 27 (same list, fewer visits).
                    const std::uint32_t q_end = st[c + 1];
                    if (q_end == st[c] || srt[q_end - 1] <= i)
                        continue;
                    std::uint32_t q = st[c];
                    while (srt[q] <= i)
                        ++q;
                    for (; q != q_end; ++q) {
                        const std::uint32_t j = srt[q];
                        const double dx = x0[j] - xi, dy = x1[j] - yi, dz = x2[j] - zi;
                        const double touch = ri + 0.5 * dia[j];
                        const double cut = touch + skin, d2 = dx * dx + dy * dy + dz * dz;
                        if (d2 < cut * cut)
                            emit(j, d2 < touch * touch);
                    }
                }
    };
    // One visit per particle: each chunk of rows collects its rows into its own buffer (the
    // counts go to offset), then the chunks are copied in place after the prefix sum. (It was
    // two visits, count then fill: the candidate loop twice. In a bubbling A bed the list is
    // rebuilt every ~70 particle steps and the visits were most of a rebuild.)
    // Each row holds the pairs touching at the build first, then the others (each group in bin
    // order). The contact loop branches on "touches" per entry; most contacts last many steps, so
    // in this order its branch goes taken ... taken, not taken ... not taken along a row instead
    // of at random, and a misprediction (which also discards the work of the following entries
    // in flight) comes about once a row.
    constexpr std::size_t chunk = 1024;
    const std::size_t chunks = (n + chunk - 1) / chunk;
    std::vector<std::vector<std::uint32_t>> rows(chunks);
    nl.offset.assign(n + 1, 0);
    auto fill_chunk = [&](std::size_t k) {
        std::vector<std::uint32_t>& out = rows[k];
        std::vector<std::uint32_t> later; // this row's pairs that do not touch yet
        out.clear();
        for (std::size_t i = k * chunk, end = std::min(n, (k + 1) * chunk); i < end; ++i) {
            const std::size_t first = out.size();
            later.clear();
            visit(i, [&](std::uint32_t j, bool touching) {
                if (touching)
                    out.push_back(j);
                else
                    later.push_back(j);
            });
            out.insert(out.end(), later.begin(), later.end());
            nl.offset[i + 1] = static_cast<std::uint32_t>(out.size() - first);
        }
    };
    parallel_for_blocks(
        chunks,
        [&](std::size_t b, std::size_t e) {
            for (std::size_t k = b; k < e; ++k)
                fill_chunk(k);
        },
        1);
    for (std::size_t i = 0; i < n; ++i)
        nl.offset[i + 1] += nl.offset[i];
    nl.index.resize(nl.offset[n]);
    parallel_for_blocks(
        chunks,
        [&](std::size_t b, std::size_t e) {
            for (std::size_t k = b; k < e; ++k)
                std::copy(rows[k].begin(), rows[k].end(), nl.index.begin() + nl.offset[k * chunk]);
        },
        1);
    // Transpose of the entries whose partner lies past the block after their owner's (the
    // contact loop adds the others straight into the partner): those that name partner j get
    // consecutive slots, in increasing e.
    nl.block = contact_block(n);
    const std::uint32_t blk = nl.block;
    auto crosses = [&](std::size_t i, std::uint32_t j) { return j / blk > i / blk + 1; };
    nl.rev_offset.assign(n + 1, 0);
    for (std::size_t i = 0; i < n; ++i)
        for (std::uint32_t e = nl.offset[i]; e != nl.offset[i + 1]; ++e)
            if (crosses(i, nl.index[e]))
                ++nl.rev_offset[nl.index[e] + 1];
    for (std::size_t i = 0; i < n; ++i)
        nl.rev_offset[i + 1] += nl.rev_offset[i];
    nl.rev_pos.assign(nl.index.size(), NeighborList::no_slot);
    {
        std::vector<std::uint32_t> fill(nl.rev_offset.begin(), nl.rev_offset.end() - 1);
        for (std::size_t i = 0; i < n; ++i)
            for (std::uint32_t e = nl.offset[i]; e != nl.offset[i + 1]; ++e)
                if (crosses(i, nl.index[e]))
                    nl.rev_pos[e] = fill[nl.index[e]]++;
    }
    // Particles that can reach a wall before the next build (or still hold a wall spring).
    // A wall whose contact bit is set is kept whatever the gap: its spring must be reset by the
    // wall loop when the contact ends.
    nl.near_wall.clear();
    nl.near_walls.clear();
    if (walls)
        for (std::size_t i = 0; i < n; ++i) {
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
                nl.near_wall.push_back(static_cast<std::uint32_t>(i));
                nl.near_walls.push_back(static_cast<std::uint8_t>(bits));
            }
        }
    ++nl.generation;
    nl.valid = true;
}

} // namespace fb::dem
