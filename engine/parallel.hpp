#pragma once
// Loops for systems. Owner-computes only: each index is written by exactly one iteration, so the
// result does not depend on how TBB splits the range (bit-identical with 1 or 2 threads).
// Reductions go through parallel_deterministic_reduce with a fixed grain, which fixes the
// summation tree independently of the thread count.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/partitioner.h>

#include <cstddef>

namespace fb {

inline constexpr std::size_t default_grain = 2048;

// At least this many particles per task for a pass that streams several particle columns
// (the kick-drift, the kicks, the contact pass's second pass): on a bed whose columns
// come from memory (the 279 000-particle A bed) the hardware prefetchers need long runs, and in
// tasks of default_grain such a pass ran at 0.70-0.87 of the bandwidth one task per thread gets
// (bench/memory/bench_memory; bench/README.md, session 32). Element-wise passes only: the
// results do not depend on the task size. (Not the drag: its loop gathers from the cells, and
// in tasks of this size it was slower in each of 4 pairs on the coupled A bed, by 1-19 %.)
inline constexpr std::size_t stream_grain = 16384;

// fn(begin, end) over [0, n).
template <class Fn>
void parallel_for_blocks(std::size_t n, Fn&& fn, std::size_t grain = default_grain) {
    if (n <= grain) {
        fn(std::size_t{0}, n);
        return;
    }
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, grain),
                      [&](const tbb::blocked_range<std::size_t>& r) { fn(r.begin(), r.end()); });
}

// fn(begin, end) over [0, n) for the kick-drift and the kicks: one contiguous piece per thread,
// the same piece for the same thread each step (tbb::static_partitioner), in pieces of
// stream_grain at least. Each prefetch stream runs the whole piece; bench_memory's kick-drift
// pattern on 279 000 particles, 2 threads, ran at 72.7 GB/s warm against 60.9 in tasks of
// stream_grain. Measured (session 33, paired, 2 threads): kick-drift 1.14x faster on the
// 279 000-particle A bed (1.16x on 1 thread), 1.07x on the B bed; the whole step 1.00-1.02x.
// Not the contact pass's second pass: with it the contact time was 0.96x on the B bed (6 pairs).
// Element-wise passes only, as for stream_grain: the split does not change a result.
template <class Fn>
void parallel_for_stream(std::size_t n, Fn&& fn) {
    if (n <= stream_grain) {
        fn(std::size_t{0}, n);
        return;
    }
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, stream_grain),
                      [&](const tbb::blocked_range<std::size_t>& r) { fn(r.begin(), r.end()); },
                      tbb::static_partitioner{});
}

// max(m, q) that keeps a NaN: once either is NaN the result is (q > m is false for a NaN m, so
// the NaN stays). For the largest-of reductions (displacements, speeds) whose NaN must reach the
// check that stops the run; any order of the operands gives the same value.
[[nodiscard]] inline double max_keeping_nan(double m, double q) noexcept {
    return (q > m || q != q) ? q : m;
}

// Sum of fn(i) over [0, n) with a summation order fixed by n and grain alone.
template <class T, class Fn>
[[nodiscard]] T deterministic_sum(std::size_t n, Fn&& fn, std::size_t grain = default_grain) {
    return tbb::parallel_deterministic_reduce(
        tbb::blocked_range<std::size_t>(0, n, grain), T{},
        [&](const tbb::blocked_range<std::size_t>& r, T acc) {
            for (std::size_t i = r.begin(); i != r.end(); ++i)
                acc += fn(i);
            return acc;
        },
        [](T a, T b) { return a + b; });
}

} // namespace fb
