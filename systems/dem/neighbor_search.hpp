#pragma once
// Verlet neighbour list with cell binning (SPEC.md §2 contacts need every touching pair).
//
// A pair (i, j) is listed when |x_i - x_j| < r_i + r_j + skin at the build. As long as no particle
// has moved more than skin/2 from its position at the build, two particles that were farther
// apart than r_i + r_j + skin cannot touch, so the list still holds every contact; the per-pair
// cutoff makes this exact for polydisperse beds. The bins have side >= d_max + skin, so every
// listed pair lies in the same or an adjacent bin.
//
// The list is built from ReferencePosition, never from the current positions directly: after a
// reorder (spatial sort) or a restart the list is rebuilt from the same reference and is the list
// the uninterrupted run holds, so the order of the force sums - and the result - is unchanged.
#include "components/dem_fields.hpp"
#include "components/particle_fields.hpp"
#include "components/world_params.hpp"
#include "engine/access.hpp"
#include "engine/errors.hpp"
#include "engine/field_span.hpp"
#include "engine/parallel.hpp"
#include "engine/step_context.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace fb::dem {

// Cell binning of the box for the neighbour search and the spatial sort.
struct BinGrid {
    std::array<int, 3> n{1, 1, 1};
    std::array<double, 3> lo{0, 0, 0};
    std::array<double, 3> inv_h{1, 1, 1};

    BinGrid(const Domain& dom, double min_side, std::size_t max_bins);

    [[nodiscard]] std::array<int, 3> bin3(double x, double y, double z) const noexcept;

    [[nodiscard]] std::size_t bins() const noexcept {
        return static_cast<std::size_t>(n[0]) * n[1] * n[2];
    }
};

// The largest diameter [m] (0 for no particles).
[[nodiscard]] double max_diameter(FieldSpan<const double, 1> diameter);

// The particles in bin order, stable (increasing index within a bin), by a counting sort:
// sorted[start[c] .. start[c + 1]) are the particles of bin c (bins numbered x fastest, then y,
// then z, as BinGrid's). The neighbour build's binning and the spatial sort's order.
struct BinnedParticles {
    std::vector<std::uint32_t> start;  // bins + 1
    std::vector<std::uint32_t> sorted; // n
};
[[nodiscard]] BinnedParticles bin_particles(const BinGrid& g, FieldSpan<const double, 3> x);

// Builds the half CSR list (partners j > i), its transpose and, with `walls`, the near-wall list
// from `ref` (the positions of the build), in a fixed order: partners of i by bin (z, y, x of the
// 27 bins) then by index. Thread-count independent. `wall_mask` (may be null): particles with a
// bit set join the near-wall list whatever their distance (their wall spring must be cleared).
void build_neighbor_list(NeighborList& nl, FieldSpan<const double, 3> ref,
                         FieldSpan<const double, 1> diameter, const Domain& dom,
                         const Walls* walls = nullptr, const std::uint8_t* wall_mask = nullptr);

// Owners per contact block (NeighborList::block) for n particles: a function of n alone, so the
// blocks, and with them the order of every force sum, are the same for any thread count. Large
// enough that few pairs cross a block boundary after the spatial sort, small enough that there
// are 16 blocks to share between threads: max(2048, n/16). A crossing pair costs a store into its
// slot and a second pass; the other pairs add straight into the partner. After the sort a block
// is a run of bin layers, and a pair crosses where a layer meets the next block's, so the
// crossing share falls as the block holds more layers. On the 72 500-particle B bed (~1 300
// particles per layer of bins): n/32 rows per block let 23.6 % of the list entries cross,
// n/16 11.4 %, n/8 5.3 %; n/16 instead of n/32 made the contact loop 0.86-0.91 of its time
// (1 thread), and n/8 or n/4 gained nothing more (bench/README.md, session 14).
[[nodiscard]] std::uint32_t contact_block(std::size_t n) noexcept;

// The largest |x_i - ref_i|^2 [m^2] (a maximum: independent of the reduction order).
[[nodiscard]] double max_displacement2(FieldSpan<const double, 3> x,
                                       FieldSpan<const double, 3> ref);


class NeighborSearch {
public:
    static constexpr std::string_view name = "dem_neighbor_search";
    using reads = Reads<particle::Position, particle::Diameter, Domain, Walls, WallContactMask,
                        LastDrift>;
    using writes = Writes<NeighborList, ReferencePosition>;

    template <class V>
    void run(const StepContext& ctx, V& v) {
        auto x = v.template get<particle::Position>();
        auto d = v.template get<particle::Diameter>();
        auto& nl = v.template get<NeighborList>();
        auto ref = v.template get<ReferencePosition>();
        FieldSpan<const double, 3> cref({ref.comp(0), ref.comp(1), ref.comp(2)}, ref.size());
        const std::size_t n = x.size();
        const double half = 0.5 * nl.skin;
        // Only the displacement decides a new reference: a restart or a reorder (list invalid)
        // rebuilds from the same reference, so it changes nothing the run computes.
        //
        // The exact displacement (a parallel pass over x and the reference) is needed only
        // once the bound on it can reach half the skin. The bound adds the distance of this
        // step's drift, dt max|v| (LastDrift, from VerletKickDrift, which runs before this
        // system): |x - ref| <= sum of dt |v_i| over the steps. It holds while this system
        // saw every step since it was set (consecutive steps) and each had its drift; any gap
        // (a restart, a step it did not see, a step without a drift) makes it unknown. Each
        // exact check resets it to the exact displacement, a build to zero. Below half the
        // skin (the factor 0.999 leaves the rounding of x += dt v, ~1e-16 |x| per step, and of
        // the root out of reach) the exact check would say "not moved" too, so every rebuild
        // happens at the same step as with the exact check alone. A settled or incipient bed moves ~1e-9 m per step
        // against a half skin of ~5e-5 m: the exact check runs rarely, and this system is
        // then a few comparisons. A NaN or infinite speed fails the bound: exact check.
        bool near = true;
        const auto& drift = v.template get<LastDrift>();
        if (nl.reference_valid && nl.bound_step == ctx.step - 1 && drift.step == ctx.step) {
            nl.drift_bound += drift.distance;
            near = !(nl.drift_bound < 0.999 * half);
        }
        const double m2 = nl.reference_valid && near ? max_displacement2(x, cref) : 0.0;
        const bool moved = !nl.reference_valid || !(m2 <= half * half); // NaN: rebuild, refuse
        if (near && !moved)
            nl.drift_bound = std::sqrt(m2);
        nl.bound_step = ctx.step;
        if (moved)
            refuse_non_finite(ctx, x);
        const auto& walls = v.template get<Walls>();
        const std::uint8_t* mask = v.template get<WallContactMask>().comp(0);
        if (moved) {
            parallel_for_blocks(n, [&](std::size_t b, std::size_t e) {
                for (int k = 0; k < 3; ++k)
                    std::copy(x.comp(k) + b, x.comp(k) + e, ref.comp(k) + b);
            });
            nl.reference_valid = true;
            nl.drift_bound = 0;
            build_neighbor_list(nl, cref, d, v.template get<Domain>(), &walls, mask);
            ++nl.rebuilds;
        } else if (!nl.valid || nl.offset.size() != n + 1) {
            build_neighbor_list(nl, cref, d, v.template get<Domain>(), &walls, mask);
            ++nl.resorts;
        }
    }

private:
    // A NaN or infinite position would bin anywhere: stop with the particle named instead (the
    // particle guard checks only every few steps). Runs on rebuilds only, and a non-finite
    // displacement always forces one.
    static void refuse_non_finite(const StepContext& ctx, FieldSpan<const double, 3> x) {
        // The test in parallel; the serial search below only finds the first bad row to name.
        const bool all_finite = tbb::parallel_reduce(
            tbb::blocked_range<std::size_t>(0, x.size(), default_grain), true,
            [&](const tbb::blocked_range<std::size_t>& r, bool ok) {
                for (std::size_t i = r.begin(); i != r.end(); ++i)
                    ok = ok && std::isfinite(x(i, 0)) && std::isfinite(x(i, 1)) &&
                         std::isfinite(x(i, 2));
                return ok;
            },
            [](bool a, bool b) { return a && b; });
        if (all_finite)
            return;
        for (std::size_t i = 0; i < x.size(); ++i)
            if (!std::isfinite(x(i, 0)) || !std::isfinite(x(i, 1)) || !std::isfinite(x(i, 2)))
                throw PhysicsError(ctx.step, "dem_neighbor_search", "position",
                                   "particle row " + std::to_string(i) + " has a non-finite "
                                   "position (" + std::to_string(x(i, 0)) + ", " +
                                   std::to_string(x(i, 1)) + ", " + std::to_string(x(i, 2)) +
                                   ") m: the run became unstable before this step (reduce "
                                   "the particle step or check the forces)");
    }
};

} // namespace fb::dem
