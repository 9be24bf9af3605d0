#pragma once
#include "scenarios/scenario.hpp"

#include <string>

namespace fb {

struct BenchOptions {
    std::int64_t steps = 100;
    std::int64_t warmup = 10;
    int threads = 0;
    std::string json;
    std::string csv;
    std::string restart; // checkpoint to start from instead of the initial state
    bool serial = false; // nodes one at a time (each system's loops still parallel)
};

// Runs a scenario for `warmup` untimed then `steps` timed outer steps and prints the per-system
// table, particle-steps/s and cells/s. Returns the process exit code.
int run_bench(const std::string& scenario, const ParamSources& src, const BenchOptions& opt);

} // namespace fb
