#include "systems/integration/kick_kernel.hpp"

namespace fb::simd {

namespace {
const KernelSwitch kick_switch{"FLUIDBED_KICK_KERNEL"};
} // namespace

Kernel kick_kernel() {
    return kick_switch.get();
}

void set_kick_kernel(Kernel k) {
    kick_switch.set(k);
}

} // namespace fb::simd
