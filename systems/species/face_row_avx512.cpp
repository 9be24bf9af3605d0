// The species face-flux rows (face_row.hpp) compiled for AVX-512: the same source as the
// baseline loop, inlined into a function with the AVX-512 target, where GCC vectorises it.
#include "engine/simd_kernel.hpp"
#include "systems/species/face_row.hpp"

#include <stdexcept>

namespace fb::species {

namespace {
const simd::KernelSwitch species_switch{"FLUIDBED_SPECIES_KERNEL"};
} // namespace

simd::Kernel species_kernel() { return species_switch.get(); }
void set_species_kernel(simd::Kernel k) { species_switch.set(k); }

#if defined(__x86_64__) && defined(__GNUC__)
FB_AVX512_AUTOVEC
void face_row_avx512(bool average, const FaceRow& r, std::size_t n) {
    if (average)
        face_row<true>(r, n);
    else
        face_row<false>(r, n);
}
#else
void face_row_avx512(bool, const FaceRow&, std::size_t) {
    // species_kernel() never says avx512 here (simd::avx512_supported() is false).
    throw std::logic_error("face_row_avx512 called on a CPU without AVX-512");
}
#endif

} // namespace fb::species
