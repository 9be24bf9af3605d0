#pragma once
#include "scenarios/scenario.hpp"

#include <cstdint>
#include <istream>
#include <limits>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace fb {

// umf: minimum fluidization velocity by the pressure-drop method (SPEC.md §3, last paragraph).
[[nodiscard]] Scenario umf_scenario();

namespace umf {

// Running sums of the pressure drop per velocity level over its averaging window (checkpointed,
// so a restarted run keeps the levels it has measured).
struct LevelSums {
    static constexpr std::string_view name = "umf_level_sums";
    std::vector<double> dp, dp2, height;
    std::vector<std::int64_t> samples;

    void resize(std::size_t n) {
        dp.assign(n, 0);
        dp2.assign(n, 0);
        height.assign(n, 0);
        samples.assign(n, 0);
    }

    void save(std::ostream& os) const {
        const std::uint64_t n = dp.size();
        os.write(reinterpret_cast<const char*>(&n), sizeof n);
        for (const auto* v : {&dp, &dp2, &height})
            os.write(reinterpret_cast<const char*>(v->data()), std::streamsize(n * sizeof(double)));
        os.write(reinterpret_cast<const char*>(samples.data()),
                 std::streamsize(n * sizeof(std::int64_t)));
    }

    void load(std::istream& is) {
        std::uint64_t n = 0;
        is.read(reinterpret_cast<char*>(&n), sizeof n);
        resize(n);
        for (auto* v : {&dp, &dp2, &height})
            is.read(reinterpret_cast<char*>(v->data()), std::streamsize(n * sizeof(double)));
        is.read(reinterpret_cast<char*>(samples.data()), std::streamsize(n * sizeof(std::int64_t)));
    }
};

struct Level {
    double u = 0;          // superficial velocity [m/s]
    bool increasing = true;
    double dp = 0, dp_std = 0, height = 0; // window means [Pa], [Pa], [m]
    std::int64_t samples = 0;
};

struct Estimate {
    double u_mf = 0;         // [m/s], NaN when the rule found no fixed-bed points
    double slope = 0, intercept = 0; // fixed-bed fit dp = intercept + slope u
    int fit_points = 0;
    double weight_per_area = 0;      // W/A [Pa]
    double plateau = 0;              // mean measured dp of the levels above U_mf [Pa] (NaN: none)
};

// The rule: on the decreasing branch (from the highest level down), the levels with
// dp < fraction x W/A are the fixed bed; a least-squares line dp = a + b u through them (through
// the origin when there is only one) meets the plateau dp = W/A at U_mf = (W/A - a) / b.
[[nodiscard]] Estimate estimate_umf(const std::vector<Level>& levels, double weight_per_area,
                                    double fraction, bool decreasing = true);

// Minimum bubbling velocity from the onset of pressure-drop fluctuations (the paper's U_mb):
// on the increasing branch, the normalised fluctuation s(u) = dp_std / (W/A) of each level (the
// standard deviation of the sampled dp over its averaging window). U_mb is where s first reaches
// `threshold`, interpolated linearly in s between that level and the level below it; NaN when no
// level reaches it. The threshold is a choice (umf.bubbling_std): umf.csv has s for every level.
struct Bubbling {
    static constexpr double none = std::numeric_limits<double>::quiet_NaN();
    double u_mb = none;    // [m/s]
    double u_below = none; // the last level below the threshold [m/s] (NaN: the first level)
    double u_above = none; // the first level at or above it [m/s] (NaN: none)
};
[[nodiscard]] Bubbling estimate_umb(const std::vector<Level>& levels, double weight_per_area,
                                    double threshold);

// "0.05, 0.1,0.2" -> {0.05, 0.1, 0.2}; throws ConfigError(key) unless strictly increasing > 0.
[[nodiscard]] std::vector<double> parse_levels(const std::string& text, const std::string& key);

} // namespace umf
} // namespace fb
