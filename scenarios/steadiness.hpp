#pragma once
// The steadiness criterion of a fluidized bed before the injection (the bubble scenes'
// fluidize.steady_dp, fluidize.steady_height, fluidize.steady_windows): over a window of
// fluidize.check_time, the relative changes of the bed pressure drop and of the bed height,
//   |dp(t_end) - dp(t_begin)| / dp(t_begin) <= steady_dp,
//   |H(t_end) - H(t_begin)| / H(t_begin)   <= steady_height,
// and the bed is steady at the end of steady_windows consecutive windows that hold. The windows
// end at t0, t0 - check, ... Header-only: the run's stage log (bubble_study.cpp) and the report
// (scenarios/cli/report.cpp, part of the CLI executable) judge a window by the same test.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

namespace fb::fluidized {

struct SteadyCriterion {
    double dp = 0.003, height = 0.002; // [-]
    int windows = 1;
};

// The relative change of dp over a window, (dp_end - dp_begin) / dp_begin; NaN where dp at the
// window's start is no measure of a fluidized bed: below W/A / 2, the gas not yet carrying it
// (dp = 0 when a run starts from the settled bed).
[[nodiscard]] inline double dp_change(double dp_begin, double dp_end,
                                      double weight_per_area) noexcept {
    return dp_begin >= 0.5 * weight_per_area ? (dp_end - dp_begin) / dp_begin
                                             : std::numeric_limits<double>::quiet_NaN();
}

// A window with a NaN dp_change does not hold.
[[nodiscard]] inline bool holds(double dp_change, double height_change,
                                const SteadyCriterion& c) noexcept {
    return std::isfinite(dp_change) && std::abs(dp_change) <= c.dp &&
           std::abs(height_change) <= c.height;
}

// The "steady_windows consecutive windows" rule: fed whether each window holds, in time order,
// it says whether the windows so far end in a run of at least that many holding windows. The
// stage log (the windows before t0) and the report (every window of the series) both count with
// it.
class SteadyRun {
public:
    explicit SteadyRun(const SteadyCriterion& c) noexcept
        : need_(static_cast<std::size_t>(std::max(c.windows, 1))) {}
    // Adds the next window; true when it ends the first `windows` of a run of holding windows.
    bool add(bool window_holds) noexcept {
        run_ = window_holds ? run_ + 1 : 0;
        return run_ == need_;
    }
    [[nodiscard]] bool steady() const noexcept { return run_ >= need_; }

private:
    std::size_t need_;
    std::size_t run_ = 0; // holding windows in a row, up to the last one added
};

} // namespace fb::fluidized
