// The kernel switch of the vector loops (engine/simd_kernel.hpp): the environment variable's
// values, and the error for a value it does not know.
#include "engine/errors.hpp"
#include "engine/simd_kernel.hpp"

#include <doctest/doctest.h>

#include <cstdlib>
#include <string>

using namespace fb;

namespace {
constexpr const char* key = "FLUIDBED_TEST_KERNEL";

simd::Kernel from(const char* value) {
    if (value)
        setenv(key, value, 1);
    else
        unsetenv(key);
    const simd::KernelSwitch sw{key}; // a fresh switch reads the variable on first use
    return sw.get();
}
} // namespace

// Why: README and the headers promise auto (the default) | scalar | avx512, and a ConfigError
// that names the variable and its value for anything else, before a run starts.
TEST_CASE("FLUIDBED_*_KERNEL: auto, scalar, avx512, and a clear error otherwise") {
    const simd::Kernel best = simd::avx512_supported() ? simd::Kernel::avx512 : simd::Kernel::scalar;
    CHECK(from(nullptr) == best);
    CHECK(from("auto") == best);
    CHECK(from("") == best);
    CHECK(from("scalar") == simd::Kernel::scalar);
    if (simd::avx512_supported())
        CHECK(from("avx512") == simd::Kernel::avx512);
    for (const char* bad : {"AVX512", "sse", "avx512 ", "avx2"}) {
        CAPTURE(bad);
        try {
            (void)from(bad);
            FAIL("no ConfigError for " << bad);
        } catch (const ConfigError& e) {
            CHECK(e.key() == key);
            CHECK(e.value() == bad);
            CHECK(std::string(e.what()).find("auto, scalar, or avx512") != std::string::npos);
        }
    }
    if (!simd::avx512_supported()) {
        CHECK_THROWS_AS((void)from("avx512"), ConfigError);
        const simd::KernelSwitch sw{key};
        CHECK_THROWS_AS(sw.set(simd::Kernel::avx512), ConfigError);
    }
    // set() overrides the variable, and the choice is kept.
    setenv(key, "scalar", 1);
    const simd::KernelSwitch sw{key};
    if (simd::avx512_supported()) {
        sw.set(simd::Kernel::avx512);
        CHECK(sw.get() == simd::Kernel::avx512);
    }
    sw.set(simd::Kernel::scalar);
    CHECK(sw.get() == simd::Kernel::scalar);
    unsetenv(key);
    CHECK(simd::kernel_name(simd::Kernel::avx512) == "avx512");
    CHECK(simd::kernel_name(simd::Kernel::scalar) == "scalar");
}
