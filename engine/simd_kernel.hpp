#pragma once
// Which loop a system runs where it has a vector (AVX-512) twin of its scalar loop. The vector
// loops in this code base do the scalar loop's arithmetic operation for operation, in its order,
// with IEEE roots and divisions and no fused multiply-add (-ffp-contract=off), so the choice never
// changes a result: it is a speed switch, made once per process and per family of loops by an
// environment variable with the values
//   auto (default: avx512 where the CPU and OS have AVX-512 F, VL, BW and DQ) | scalar | avx512
// (FLUIDBED_CONTACT_KERNEL for the DEM contact loops, FLUIDBED_DRAG_KERNEL for the drag loop and
// the porosity map's stencil pass, FLUIDBED_GAS_KERNEL for the gas step's momentum predictor,
// FLUIDBED_SPECIES_KERNEL for the species transport's face fluxes).
// The binary is built for baseline x86-64; only the functions of the *_avx512.cpp files use
// AVX-512, and only after the CPU check.
#include <atomic>
#include <string_view>

// The target of the loops that GCC vectorises from their baseline source (the gas, species and
// coupling rows): AVX-512 with 512-bit vectors (GCC's default for the target is 256 bits), for
// the functions of the *_avx512.cpp files only.
#if defined(__x86_64__) && defined(__GNUC__)
#define FB_AVX512_AUTOVEC \
    __attribute__((target("avx512f,avx512vl,avx512bw,avx512dq,prefer-vector-width=512")))
#endif

namespace fb::simd {

enum class Kernel { scalar, avx512 };

[[nodiscard]] bool avx512_supported() noexcept;
[[nodiscard]] std::string_view kernel_name(Kernel k) noexcept;

// One family's choice: set() if called, else the environment variable `key` (ConfigError naming
// the variable for a value other than auto, scalar, avx512, or for avx512 on a CPU without it).
class KernelSwitch {
public:
    explicit constexpr KernelSwitch(const char* key) noexcept : key_(key) {}
    [[nodiscard]] Kernel get() const;
    void set(Kernel k) const; // tests and the bench; ConfigError for avx512 without it
    [[nodiscard]] const char* key() const noexcept { return key_; }

private:
    const char* key_;
    mutable std::atomic<int> chosen_{-1}; // -1: not chosen yet
};

} // namespace fb::simd
