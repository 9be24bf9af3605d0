// The gas step's row loops (predictor_row.hpp, gas_rows.hpp) compiled for AVX-512: the same
// source as the baseline loops, inlined into functions with the AVX-512 target, where GCC
// vectorises them.
#include "engine/simd_kernel.hpp"
#include "systems/gas/gas_rows.hpp"
#include "systems/gas/predictor_row.hpp"

#include <stdexcept>

namespace fb::gas {

namespace {
const simd::KernelSwitch gas_switch{"FLUIDBED_GAS_KERNEL"};
} // namespace

simd::Kernel gas_kernel() { return gas_switch.get(); }
void set_gas_kernel(simd::Kernel k) { gas_switch.set(k); }

#if defined(__x86_64__) && defined(__GNUC__)
#define FB_AVX512_ROWS FB_AVX512_AUTOVEC
FB_AVX512_ROWS void predictor_row_avx512(int d, const PredictorRow& r, std::size_t n) {
    if (d == 0)
        predictor_row<0>(r, n);
    else if (d == 1)
        predictor_row<1>(r, n);
    else
        predictor_row<2>(r, n);
}
FB_AVX512_ROWS void cell_products_row_avx512(const CellProductsRow& r, std::size_t n) { cell_products_row(r, n); }
FB_AVX512_ROWS void assembly_row_avx512(const AssemblyRow& r, std::size_t n) { assembly_row(r, n); }
FB_AVX512_ROWS void correction_row_avx512(const CorrectionRow& r, std::size_t n) { correction_row(r, n); }
FB_AVX512_ROWS void cell_update_row_avx512(const CellUpdateRow& r, std::size_t n) { cell_update_row(r, n); }
#else
// gas_kernel() never says avx512 here (simd::avx512_supported() is false).
[[noreturn]] static void no_avx512() { throw std::logic_error("an AVX-512 gas row called on a CPU without AVX-512"); }
void predictor_row_avx512(int, const PredictorRow&, std::size_t) { no_avx512(); }
void cell_products_row_avx512(const CellProductsRow&, std::size_t) { no_avx512(); }
void assembly_row_avx512(const AssemblyRow&, std::size_t) { no_avx512(); }
void correction_row_avx512(const CorrectionRow&, std::size_t) { no_avx512(); }
void cell_update_row_avx512(const CellUpdateRow&, std::size_t) { no_avx512(); }
#endif

} // namespace fb::gas
