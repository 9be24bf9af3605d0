// The memory bandwidth the DEM's streaming passes run against, on this machine, with 1 and 2
// threads: how close a pass is to the hardware is its bytes over its time against these figures
// (bench/README.md, "How far from the hardware").
//   triad      c = a + s b over three arrays far larger than the L3 (24 B moved per element, plus
//              the write-allocate read of c that the figure does not count: STREAM's convention)
//   kick-drift the integrator's pattern over n particles: 15 columns read (x, v, w, F, T), 9 of
//              them written back (x, v, w): 120 B read and 72 B written per particle, in tasks
//              of default_grain, of stream_grain (parallel_for_blocks) and one piece per
//              thread (parallel_for_stream, as VerletKickDrift runs it). "cold": straight
//              after the triad, which streamed 768 MB through the caches (as the contact pass
//              streams its list and lines between two kick-drifts on the 279 000-particle A
//              bed); "warm": straight after the same pass.
// Each figure is the median of `repeats` timed passes.
//   bench_memory [particles = 279000] [repeats = 11]
#include "engine/parallel.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <tbb/global_control.h>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

// grain 0: one piece per thread (the engine's parallel_for_stream); else tasks of `grain`.
template <class F>
void parallel(std::size_t n, std::size_t grain, F&& f) {
    if (grain == 0)
        fb::parallel_for_stream(n, f);
    else
        fb::parallel_for_blocks(n, f, grain);
}

struct Columns {
    std::array<std::vector<double>, 15> c; // x, v, w (written), then F, T (read only)

    explicit Columns(std::size_t n) {
        for (auto& v : c)
            v.assign(n, 1e-3);
    }

    void kick_drift(std::size_t grain) {
        const std::size_t n = c[0].size();
        parallel(n, grain, [&](std::size_t b, std::size_t e) {
            for (int k = 0; k < 3; ++k) {
                double* x = c[k].data();
                double* v = c[3 + k].data();
                double* w = c[6 + k].data();
                const double* f = c[9 + k].data();
                const double* t = c[12 + k].data();
                for (std::size_t i = b; i < e; ++i) {
                    v[i] += 5e-7 * f[i];
                    w[i] += 5e-7 * t[i];
                    x[i] += 1e-6 * v[i];
                }
            }
        });
    }
};

} // namespace

int main(int argc, char** argv) {
    const std::size_t particles = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 279000;
    const int repeats = argc > 2 ? std::max(1, std::atoi(argv[2])) : 11;
    const std::size_t big = 32u << 20; // 32 Mi doubles = 256 MB per array
    std::vector<double> a(big, 1.0), b(big, 2.0), c(big, 0.0);
    Columns cols(particles);
    double sink = 0;
    auto seconds = [](Clock::time_point t0) {
        return std::chrono::duration<double>(Clock::now() - t0).count();
    };
    std::printf(
        "particles %zu, %d repeats; GB/s (1e9 bytes per second), medians\n", particles, repeats);
    std::printf("threads  triad   kick-drift by task size: cold / warm\n");
    std::printf("                 grain 2048      grain 16384     one task per thread\n");
    for (int threads : {1, 2}) {
        tbb::global_control gc(tbb::global_control::max_allowed_parallelism,
                               static_cast<std::size_t>(threads));
        std::vector<double> triad;
        std::vector<std::vector<double>> cold(3), warm(3);
        const std::size_t grains[3] = {fb::default_grain, fb::stream_grain, 0};
        for (int r = 0; r < repeats; ++r)
            for (int g = 0; g < 3; ++g) {
                auto t0 = Clock::now();
                parallel(big, 0, [&](std::size_t s, std::size_t e) {
                    for (std::size_t i = s; i < e; ++i)
                        c[i] = a[i] + 1.5 * b[i];
                });
                triad.push_back(24.0 * double(big) / seconds(t0));
                sink += c[static_cast<std::size_t>(r)];
                // the triad streamed 768 MB: the columns come from memory
                t0 = Clock::now();
                cols.kick_drift(grains[g]);
                cold[g].push_back(192.0 * double(particles) / seconds(t0));
                t0 = Clock::now();
                cols.kick_drift(grains[g]);
                warm[g].push_back(192.0 * double(particles) / seconds(t0));
            }
        std::printf("%7d %6.1f", threads, median(triad) / 1e9);
        for (int g = 0; g < 3; ++g)
            std::printf("   %6.1f / %-6.1f", median(cold[g]) / 1e9, median(warm[g]) / 1e9);
        std::printf("\n");
    }
    std::printf("(checksum %g)\n", sink + cols.c[0][0]);
    return 0;
}
