// The gas predictor's row loop (predictor_row.hpp) compiled for AVX-512: the same source as the
// baseline loop, inlined into a function with the AVX-512 target, where GCC vectorises it.
#include "systems/gas/predictor_row.hpp"

#include <stdexcept>

namespace fb::gas {

namespace {
const simd::KernelSwitch gas_switch{"FLUIDBED_GAS_KERNEL"};
} // namespace

simd::Kernel gas_kernel() { return gas_switch.get(); }
void set_gas_kernel(simd::Kernel k) { gas_switch.set(k); }

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx512f,avx512vl,avx512bw,avx512dq,prefer-vector-width=512")))
void predictor_row_avx512(int d, const PredictorRow& r, std::size_t n) {
    if (d == 0)
        predictor_row<0>(r, n);
    else if (d == 1)
        predictor_row<1>(r, n);
    else
        predictor_row<2>(r, n);
}
#else
void predictor_row_avx512(int, const PredictorRow&, std::size_t) {
    // gas_kernel() never says avx512 here (simd::avx512_supported() is false).
    throw std::logic_error("predictor_row_avx512 called on a CPU without AVX-512");
}
#endif

} // namespace fb::gas
