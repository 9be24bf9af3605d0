#include "engine/simd_kernel.hpp"

#include "engine/errors.hpp"

#include <cstdlib>
#include <string>

namespace fb::simd {

bool avx512_supported() noexcept {
#if defined(__x86_64__) && defined(__GNUC__)
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
           __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq");
#else
    return false;
#endif
}

std::string_view kernel_name(Kernel k) noexcept {
    return k == Kernel::avx512 ? "avx512" : "scalar";
}

namespace {
constexpr const char* allowed = "auto, scalar, or avx512 (a CPU with AVX-512 F, VL, BW and DQ)";

Kernel from_env(const char* key) {
    const char* v = std::getenv(key);
    const std::string s = v ? v : "auto";
    if (s == "auto" || s.empty())
        return avx512_supported() ? Kernel::avx512 : Kernel::scalar;
    if (s == "scalar")
        return Kernel::scalar;
    if (s == "avx512" && avx512_supported())
        return Kernel::avx512;
    throw ConfigError(key, s, allowed);
}
} // namespace

Kernel KernelSwitch::get() const {
    int k = chosen_.load();
    if (k < 0) {
        k = static_cast<int>(from_env(key_));
        chosen_.store(k);
    }
    return static_cast<Kernel>(k);
}

void KernelSwitch::set(Kernel k) const {
    if (k == Kernel::avx512 && !avx512_supported())
        throw ConfigError(key_, "avx512", allowed);
    chosen_.store(static_cast<int>(k));
}

} // namespace fb::simd
