#pragma once
// The steadiness criterion of a fluidized bed before the injection (the bubble scenes'
// fluidize.steady_dp, fluidize.steady_height, fluidize.steady_windows): over a window of
// fluidize.check_time, the relative changes of the bed pressure drop and of the bed height,
//   |dp(t_end) - dp(t_begin)| / dp(t_begin) <= steady_dp,
//   |H(t_end) - H(t_begin)| / H(t_begin)   <= steady_height,
// and the bed is steady at the end of steady_windows consecutive windows that hold. The windows
// end at t0, t0 - check, ... Header-only: the run's stage log (bubble_study.cpp) and the report
// (scenarios/cli/report.cpp, part of the CLI executable) judge a window by the same test.
#include <cmath>

namespace fb::fluidized {

struct SteadyCriterion {
    double dp = 0.003, height = 0.002; // [-]
    int windows = 1;
};

// dp_change is NaN where dp at the window's start is no measure (below W/A / 2: the gas not yet
// carrying the bed); such a window does not hold.
[[nodiscard]] inline bool holds(double dp_change, double height_change,
                                const SteadyCriterion& c) noexcept {
    return std::isfinite(dp_change) && std::abs(dp_change) <= c.dp &&
           std::abs(height_change) <= c.height;
}

} // namespace fb::fluidized
