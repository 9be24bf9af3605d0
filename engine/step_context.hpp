#pragma once
// What every system is told each time it runs.
#include <cstdint>

namespace fb {

struct StepContext {
    std::int64_t step = 0;  // index of the step being taken (particle steps inside a sub-cycle)
    double time = 0.0;      // simulated time at the start of the step [s]
    double dt = 0.0;        // this schedule's step [s]
    int substep = 0;        // index inside an enclosing sub-cycle, 0 otherwise
    int substeps = 1;       // length of the enclosing sub-cycle
    // Nothing looks at the state between this step and the next one (no output, checkpoint or
    // due sync hook; Simulation::step), so work that only makes the end-of-step state
    // presentable may be left to the next step: VerletKick leaves its closing half kick to the
    // next VerletKickDrift (velocity_verlet.hpp). Never set inside a sub-cycle.
    bool defer_kick = false;
};

} // namespace fb
