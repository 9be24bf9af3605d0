#pragma once
// Resources every scene has: the box, gravity and the state of the particle integrator.
#include <array>
#include <cstdint>
#include <functional>
#include <string_view>

namespace fb {

// Axis-aligned simulation box [lo, hi] in metres; z is up (gravity along -z by default).
struct Domain {
    static constexpr std::string_view name = "domain";
    std::array<double, 3> lo{0, 0, 0};
    std::array<double, 3> hi{1, 1, 1};
};

struct Gravity {
    static constexpr std::string_view name = "gravity";
    std::array<double, 3> g{0, 0, -9.81}; // [m/s^2]
};

// The last drift of the particle integrator (VerletKickDrift): its step (StepContext::step) and
// the farthest any particle moved in it, dt max_i |v_i| [m] (NaN if a velocity was NaN). The
// neighbour search sums these into a bound on the displacement since its last build, so that it
// reads the positions only when the bound nears half the skin.
struct LastDrift {
    static constexpr std::string_view name = "last_drift";
    std::int64_t step = -2; // -2: none yet
    double distance = 0;    // [m]
};

// A closing half kick that VerletKick left to the next step's VerletKickDrift
// (StepContext::defer_kick): `apply` does it now, for a caller that must see v^{n+1} before that
// step (Simulation::synchronize). Empty: none is pending.
struct PendingKick {
    static constexpr std::string_view name = "pending_kick";
    std::function<void()> apply;
    double dt = 0; // the step it belongs to [s]
};

} // namespace fb
