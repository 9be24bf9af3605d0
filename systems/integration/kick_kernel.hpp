#pragma once
// Which loop the velocity Verlet kicks run (velocity_verlet.hpp): the kick's baseline source,
// compiled once for baseline x86-64 and once for AVX-512 (GCC vectorises both; the same IEEE
// operations per particle, so the same bits), chosen once per process by
//   FLUIDBED_KICK_KERNEL = auto (default: avx512 where the CPU and OS have it) | scalar | avx512
// (engine/simd_kernel.hpp). Why a vector twin: the contact load is one 64-byte line per particle,
// and reading its force and torque as a group of interleaved loads cost the baseline build's
// 2-wide vectors 1.45x the kick-drift's time on the B bed (session 35, bench/README.md).
#include "engine/simd_kernel.hpp"

namespace fb::simd {

[[nodiscard]] Kernel kick_kernel();
void set_kick_kernel(Kernel k); // tests and the bench; ConfigError for avx512 without it

} // namespace fb::simd
