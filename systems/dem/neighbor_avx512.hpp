#pragma once
// The candidate loop of the neighbour build (neighbor_search.cpp), eight candidates at a time
// with AVX-512. Why: per particle the build tests ~50 candidates of its 27 bins against the
// cutoff, and the scalar loop branches on every one of them ("above i?", "within reach?",
// "touching?", each taken at random) and on every bin ("empty?", "all below i?"), walking the 27
// bins one by one: perf put its samples on those branches and on the loads behind them (this
// machine's VM has no branch counters). Here the three bins of each (z, y) row of the 3 x 3 x 3
// block are one contiguous range of the sorted indices (the bins are numbered x fastest), so a
// particle has 9 ranges of ~6 candidates, each one masked vector with no branch per candidate.
//
// The list is the scalar loop's, entry for entry: the same cutoff arithmetic operation for
// operation (d2 = (dx dx + dy dy) + dz dz against (r_i + d_j/2 + skin)^2 and (r_i + d_j/2)^2,
// no fused multiply-add), and the candidates kept in the ranges' order (bin order, then index
// order within a bin), the touching ones and the others each compacted in that order. The
// kernel is chosen with the contact loops' (FLUIDBED_CONTACT_KERNEL, contacts_avx512.hpp).
#include <cstdint>

namespace fb::dem::simd {

// The particle whose partners are sought, and the arrays it reads.
struct CandidateProbe {
    const double *x0, *x1, *x2, *dia; // the reference positions [m] and diameters [m]
    const std::uint32_t* sorted;      // the particles in bin order
    // x0, x1, x2 and dia in that order (b0[q] = x0[sorted[q]], ...): the vector loop reads a
    // range's candidates with plain loads instead of four gathers per eight (built once per
    // list build; the same values, so the same list).
    const double *b0, *b1, *b2, *bdia;
    double x, y, z;                   // the probe's position [m]
    double r;                         // its radius [m]
    double skin;                      // [m]
    std::uint32_t i;                  // its index: only partners above it are kept (half list)
};

// For each range k < ranges, the entries sorted[q0[k] .. q1[k]) in order: the j > i with
// |x_j - x| < r + d_j/2 + skin go to `touch` if also < r + d_j/2, else to `apart`. Each buffer
// needs room for the sum of the range lengths plus 8 (a compacted vector is stored whole).
// Returns the counts written to touch (low 32 bits) and to apart (high 32 bits).
[[nodiscard]] std::uint64_t candidates_avx512(const CandidateProbe& p,
                                              const std::uint32_t* q0,
                                              const std::uint32_t* q1,
                                              int ranges,
                                              std::uint32_t* touch,
                                              std::uint32_t* apart);

} // namespace fb::dem::simd
