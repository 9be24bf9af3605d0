#pragma once
// Bubble-to-emulsion mass transfer coefficient K_be [1/s] from a tracked bubble (SPEC.md §4).
//
// Integral (Geldart B, C_e ~ 0). Tracer in a planar bubble is N_b ∝ C_b D_b^2, and
//   d N_b / dt = -K_be N_b   =>   y(t) = ln[ C_b D_b^2 / (C_b(t0) D_b(t0)^2) ] = -K_be (t - t0).
// K_be is minus the least-squares slope of y against t over the window; the fit has an intercept
// (y = a - K t) so that no single sample, t0 included, carries the fit. R^2 is reported. In 3-D
// the exponent is 3 (N_b ∝ C_b D_b^3); it is a parameter.
//
// Local (Geldart A). From d(C_b V_b)/dt = -K_be (C_b - C_e) V_b with C_b V_b the bubble's tracer
// content N_b = 1000 C_b V_g,b [mol] (V_g,b its gas volume):
//   K_be(t_i) = -(dN/dt)_i / (1000 (C_b,i - C_e,i) V_g,i),
//   (dN/dt)_i = (N_{i+1} - N_{i-1}) / (t_{i+1} - t_{i-1})  (centred; exact to O(dt^2):
//   for N ∝ exp(-K t) the centred slope is K sinh(K dt)/(K dt), relative error (K dt)^2 / 6).
// C_e is the bulk emulsion or a cloud mean. The change splits as
//   dN/dt ≈ 1000 [ V_g dC_b/dt + C_b dV_g/dt ]   (same centred differences).
// The time average weights each sample by (t_{i+1} - t_{i-1}) / 2 over the window.
//
// Window rule (stated in the report): it starts at the first output after the bubble last
// touched the bottom rows (detachment; the track's start if it never did) and ends at the last
// output before the earliest of
//   - the bubble top z_top reaches `top_fraction` (default 0.8) of the bed height;
//   - D_b falls below `fall_fraction` (default 0.95) of its maximum since the window start and
//     stays below it for `shrink_samples` (default 3) consecutive outputs (the window ends before
//     the first of them). D_b of a planar field flickers by a few per cent between outputs (a
//     row of cells joins or leaves the void); a single-output dip ended A-class windows after
//     5-12 samples and tripled a K_be against a run inside the chaos spread (bench/README.md,
//     the Geldart-A knob table). shrink_samples = 1 is the rule before session 13;
//   - the bubble touches the bed surface (eruption);
//   - the track ends.
#include "components/bubble_fields.hpp"

#include <string>
#include <vector>

namespace fb::bubbles {

// One track at one threshold, in time order.
struct TrackSeries {
    int id = 0;
    double threshold = 0;
    std::vector<double> t, d_b, c_b, c_b_std, gas_volume, content, z, z_top, u_b, c_e, bed_height;
    std::vector<char> attached, at_surface;
    std::vector<std::vector<double>> c_cloud; // [cloud][sample]

    [[nodiscard]] std::size_t size() const noexcept { return t.size(); }
};

// The records of `id` at `threshold`, with C_e and the bed height of each time from `steps`.
[[nodiscard]] TrackSeries track_series(const std::vector<BubbleRecord>& records,
                                       const std::vector<StepSummary>& steps, int id,
                                       double threshold);

// The bubble a single-bubble run is about: the id with the most records at `threshold` that
// carry tracer (C_b at least `tracer_fraction` of the largest C_b of any record there), so that
// bubbles of the fluidization stage, before any tracer is injected, are not taken for it; all
// records count when none carries tracer. Ties: the lower id. 0 when there is none.
[[nodiscard]] int main_track(const std::vector<BubbleRecord>& records, double threshold,
                             double tracer_fraction = 0.01);

// Centred rise velocity of the centroid (one-sided at the ends) [m/s].
[[nodiscard]] std::vector<double> rise_velocity(const TrackSeries& s);

struct WindowRule {
    double top_fraction = 0.8;
    double fall_fraction = 0.95;
    int shrink_samples = 3; // consecutive outputs below fall_fraction x max that end the window
};

struct Window {
    std::size_t begin = 0, end = 0; // samples [begin, end)
    std::string ended_by;           // "top", "shrink", "surface", "track end"

    [[nodiscard]] std::size_t size() const noexcept { return end > begin ? end - begin : 0; }
};

[[nodiscard]] Window fit_window(const TrackSeries& s, const WindowRule& rule);

struct IntegralFit {
    double k_be = nan;      // [1/s]
    double intercept = nan; // a of y = a - K t [-]
    double r2 = nan;
    double t_begin = nan, t_end = nan;
    int points = 0;
};

// Relative change of the bubble's tracer content N_b over the window, (N_last - N_first) /
// N_first [-]; NaN below 2 samples or for N_first <= 0. Both methods assume that N_b changes by
// exchange alone, so that it falls: a rise means the bubble is still taking in tracer (voids that
// merge into it, the end of the injection), and over such a window the integral K_be measures
// the end of the bubble's formation, not its exchange (VALIDATION.md 2c: a negative K_be).
[[nodiscard]] double content_change(const TrackSeries& s, const Window& w);

// Needs at least 3 samples in the window (NaN otherwise).
[[nodiscard]] IntegralFit integral_fit(const TrackSeries& s, const Window& w, double exponent = 2);

struct LocalKbe {
    std::vector<double> t;       // samples with both neighbours in the track
    std::vector<double> k_bulk;  // against the bulk emulsion C_e [1/s]
    std::vector<std::vector<double>> k_cloud; // [cloud][sample]
    std::vector<double> dn_dt, v_dc_dt, c_dv_dt; // [mol/s]
    std::vector<char> in_window;
    double mean_bulk = nan;            // window time averages [1/s]
    std::vector<double> mean_cloud;
};

[[nodiscard]] LocalKbe local_kbe(const TrackSeries& s, const Window& w);

} // namespace fb::bubbles
