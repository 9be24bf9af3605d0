#pragma once
// `fluidbed report <run-dir>`: reads a run directory (params.toml, series.csv, the bubble files
// of systems/bubbles/bubble_io.hpp and pictures/) and writes report.md and report.html beside
// them, with the parameters, the pictures, plots of D_b(t), C_b(t), C_e(t) and the K_be fits
// (report/*.png through gnuplot, or .dat + .gp when gnuplot is missing), and the table of
// simulated K_be beside every correlation of SPEC.md §6 for the same D_b, U_b and U_mf, and the
// tracer budget of the domain (SPEC.md §4) from the run's tracer probes in series.csv.
#include "scenarios/steadiness.hpp"

#include <limits>
#include <string>
#include <vector>

namespace fb::cli {

struct ReportResult {
    std::string markdown, html; // paths written
    int plots = 0;              // PNG plots made (0 without gnuplot)
    int pictures = 0;           // snapshot pictures referenced
    int budgets = 0;            // tracer budget tables (one per species with probes)
};

// Tracer budget of one species from series.csv (columns <species>_injected [kg],
// <species>_inside [kg], <species>_out [kg], <species>_balance [-]), all [kg]:
//   initial + injected = inside + out,  residual = initial + injected - inside - out.
// `initial` is what was inside at the first sample less what had been injected and plus what
// had left by then (both 0 at t = 0).
struct TracerBudgetRow {
    static constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    std::string species;
    bool found = false;
    double t_first = nan, t_last = nan; // [s]
    double initial = nan, injected = nan, inside = nan, out = nan, residual = nan;
    double relative = nan;       // residual / (initial + injected)
    double probe_relative = nan; // the run's own <species>_balance at the last sample
};

[[nodiscard]] TracerBudgetRow tracer_budget(const std::string& series_csv,
                                            const std::string& species);
// Species with a <species>_injected column, in column order.
[[nodiscard]] std::vector<std::string> tracer_species(const std::string& series_csv);

// The fluidized bed before the injection at t0 (the bubble scenes' fluidize.time), from
// series.csv (time [s], pressure_drop [Pa], bed_weight_per_area [Pa], bed_height [m]): windows
// of length `check` (fluidize.check_time) ending at t0, t0 - check, ..., the last `max_windows`
// that the series covers, in time order. A change is (end - begin) / begin of the samples
// nearest the window's ends, as the run's log states it at t0 for the last window. A run
// started at or after t0 - check (from the cached fluidized bed, or a restart) has none: its
// fluidization is in the run that made its checkpoint. A series that ends before t0 (a run still
// fluidizing) gives its last sample's state and the windows, still aligned on t0, that end by
// then: a long fluidization can be watched, and injected into earlier by a restart with
// another fluidize.time (README).
struct FluidizationWindow {
    double t_begin, t_end;                 // [s]
    double dp_ratio_end, height_end;       // dp / (W/A) [-], bed height [m], at t_end
    double dp_change, height_change;       // over the window [-]; dp: NaN where dp at its
                                           // start is below W/A / 2 (the gas not yet carrying)
    double dp_ratio_mean, dp_ratio_std;    // of the samples in (t_begin, t_end] [-]
};
struct Fluidization {
    bool found = false;  // the series has the columns and a sample at t0, or ends before t0
    bool reached = true; // it has the sample at t0; false: a run still fluidizing, whose
                         // windows end at its last sample at the latest
    double t_first = 0, t0 = 0, check = 0;            // [s]
    double t_state = 0;                               // t0, or the last sample's time [s]
    double dp = 0, weight_per_area = 0, height = 0;   // at t_state: [Pa], [Pa], [m]
    std::vector<FluidizationWindow> windows;
};
[[nodiscard]] Fluidization fluidization(const std::string& series_csv, double t0, double check,
                                        int max_windows = 12);

// The steadiness criterion of the bubble scenes (fluidize.steady_dp, fluidize.steady_height,
// fluidize.steady_windows): a window holds when |dp change| <= dp and |height change| <= height
// (a window whose dp change is n/a does not); the bed is steady at the end of `windows`
// consecutive holding windows.
using SteadyCriterion = fluidized::SteadyCriterion; // scenarios/steadiness.hpp
struct Steadiness {
    double first = std::numeric_limits<double>::quiet_NaN(); // end of the first run of `windows`
                                                             // holding windows [s]; NaN: none
    bool at_t0 = false;  // the last `windows` windows, ending at t0, hold
    double since = std::numeric_limits<double>::quiet_NaN(); // at_t0: the end of the first
                         // `windows` of the unbroken run of holding windows that reaches t0 [s]
};
[[nodiscard]] bool holds(const FluidizationWindow& w, const SteadyCriterion& c);
[[nodiscard]] Steadiness steadiness(const std::vector<FluidizationWindow>& windows,
                                    const SteadyCriterion& c);

// Throws ConfigError when the directory has no bubble analysis. track > 0 reports that bubble
// track instead of the main one (bubbles::main_track), into report-track<N>.md/.html and
// kbe-track<N>.csv (its plots named ..._track<N>), so the run's own report is kept: for comparing
// the same bubble across runs that number their voids differently (bench/speed_error.py).
ReportResult write_report(const std::string& run_dir, int track = 0);

} // namespace fb::cli
