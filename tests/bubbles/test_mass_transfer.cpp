// K_be both ways (SPEC.md §4) on a synthetic bubble whose tracer decays at a known rate while it
// grows.
#include "synthetic.hpp"
#include "systems/bubbles/analysis.hpp"
#include "systems/bubbles/mass_transfer.hpp"

#include <doctest/doctest.h>

#include <cmath>

using namespace fb::bubbles;
using fb::bubbles::test::Void;

namespace {
constexpr double h = 1e-3, dt = 2e-3, K = 27.4;

// A bubble at fixed centre growing from R = 5 to 8 mm over 60 ms, holding tracer
//   N(t) = E + B exp(-K t)  [mol]
// spread uniformly over its (digitised) cells, and an emulsion at C_e = E / (1000 V_g(t)), so
// that N - 1000 C_e V_g = B exp(-K t) and d N/dt = -K (C_b - C_e) 1000 V_g holds exactly with
// the digitised volume. E = 0 is the Geldart B case (C_e = 0).
BubbleRecords run(double E, double B) {
    AnalysisSettings s;
    s.snapshot_every = 0;
    BubbleAnalyser an(s);
    BubbleRecords rec;
    BubbleTrackState st;
    for (int n = 0; n <= 30; ++n) {
        const double t = n * dt;
        auto b = test::dense_bed(40, 100, h);
        const double R = 5e-3 * (1 + 0.6 * t / 0.06);
        test::paint(b, Void{20.1e-3, 30.2e-3, R, R, 1.0, 1.0});
        double vg = 0;
        for (std::size_t c = 0; c < b.size(); ++c)
            if (b.eps[c] > 0.85)
                vg += b.eps[c] * b.cell_volume();
        const double N = E + B * std::exp(-K * t);
        for (std::size_t c = 0; c < b.size(); ++c)
            b.conc[c] = b.eps[c] > 0.85 ? N / (1000 * vg) : E / (1000 * vg);
        an.analyse(b, t, rec, st);
    }
    return rec;
}
} // namespace

TEST_CASE("integral K_be of a growing bubble with C_e = 0") {
    // Why: the Geldart B method. C_b D_b^2 is proportional to the tracer content when the bubble's
    // gas volume is its area times the depth (eps = 1 here), so the fitted slope is K exactly: the
    // only error is round-off (relative ~1e-12 over 30 points); the brief asks for 1 %.
    const auto rec = run(0.0, 1e-6);
    const int id = main_track(rec.records, 0.85);
    REQUIRE(id == 1);
    const auto s = track_series(rec.records, rec.steps, id, 0.85);
    REQUIRE(s.size() == 31);
    const Window w = fit_window(s, WindowRule{});
    CHECK(w.begin == 0);
    CHECK(w.end == 31);
    CHECK(w.ended_by == "track end");
    const auto f = integral_fit(s, w);
    MESSAGE("integral K_be = " << f.k_be << " (exact " << K << "), R2 = " << f.r2);
    CHECK(f.k_be == doctest::Approx(K).scale(0).epsilon(1e-9));
    CHECK(f.r2 == doctest::Approx(1.0).epsilon(1e-12));
    CHECK(std::abs(f.k_be / K - 1) < 0.01);
}

TEST_CASE("local K_be against the bulk emulsion, and the split of d(C_b V_b)/dt") {
    // Why: the Geldart A method. Centred differences of N = E + B exp(-K t) give
    // K sinh(K dt)/(K dt): relative error (K dt)^2/6 = 5.0e-4 at dt = 2 ms, well inside 1 %.
    const auto rec = run(2e-7, 8e-7);
    const auto s = track_series(rec.records, rec.steps, 1, 0.85);
    const Window w = fit_window(s, WindowRule{});
    const auto L = local_kbe(s, w);
    const double bound = (K * dt) * (K * dt) / 6;
    MESSAGE("local K_be mean = " << L.mean_bulk << " (exact " << K << ", bound rel " << bound << ")");
    CHECK(std::abs(L.mean_bulk / K - 1) <= 1.05 * bound);
    CHECK(std::abs(L.mean_bulk / K - 1) < 0.01);
    for (std::size_t i = 0; i < L.t.size(); ++i) {
        CHECK(std::abs(L.k_bulk[i] / K - 1) <= 1.05 * bound);
        // Discrete product rule: with a = C_{i+1} - C_i, b = C_{i-1} - C_i (and the same for V),
        // N_{i+1} - N_{i-1} = V_i (C_{i+1} - C_{i-1}) + C_i (V_{i+1} - V_{i-1}) + r,
        // r = a_C a_V - b_C b_V, exactly. The split must miss dN/dt by r alone (to round-off);
        // the digitised V_g jumps by whole cells, so r is a few % here.
        const std::size_t j = i + 1; // L.t[i] is track sample j
        const double aC = s.c_b[j + 1] - s.c_b[j], bC = s.c_b[j - 1] - s.c_b[j];
        const double aV = s.gas_volume[j + 1] - s.gas_volume[j], bV = s.gas_volume[j - 1] - s.gas_volume[j];
        const double r = 1000 * (aC * aV - bC * bV) / (s.t[j + 1] - s.t[j - 1]);
        CHECK(L.v_dc_dt[i] + L.c_dv_dt[i] + r == doctest::Approx(L.dn_dt[i]).scale(0).epsilon(1e-9));
    }
    // The bubble grows, so the volume part is positive and the concentration part negative.
    CHECK(L.c_dv_dt[5] > 0);
    CHECK(L.v_dc_dt[5] < 0);
}

TEST_CASE("window rule: detachment to the top fraction of the bed") {
    // Why: the window is part of the result; its ends must follow the stated rule.
    TrackSeries s;
    for (int i = 0; i < 10; ++i) {
        s.t.push_back(i * 1e-3);
        s.d_b.push_back(1e-2);
        s.c_b.push_back(1.0);
        s.z_top.push_back(0.0105 * i); // crosses 0.08 m between i = 7 and 8
        s.bed_height.push_back(0.1);
        s.attached.push_back(i < 2);
        s.at_surface.push_back(0);
    }
    const Window w = fit_window(s, WindowRule{0.8, 0.95});
    CHECK(w.begin == 2); // first sample after the last attached one
    CHECK(w.end == 8);   // z_top = 0.084 m > 80 % of 0.1 m first at i = 8
    CHECK(w.ended_by == "top");
}

TEST_CASE("content change over the window: the intake that the K_be methods assume away") {
    // Why: a bubble still taking in tracer over its window gives a low or negative integral K_be
    // (VALIDATION.md 2c); the report says so from this number.
    TrackSeries s;
    for (int i = 0; i < 6; ++i) {
        s.t.push_back(i * 1e-3);
        s.content.push_back(i < 3 ? 1e-6 * (1 + 0.1 * i) : 1.2e-6 * std::exp(-0.5 * (i - 2)));
    }
    Window w;
    w.begin = 0;
    w.end = 3; // 1.0 -> 1.2 (x 1e-6 mol)
    CHECK(content_change(s, w) == doctest::Approx(0.2).epsilon(1e-12));
    w.begin = 2;
    w.end = 6; // 1.2 -> 1.2 exp(-1.5)
    CHECK(content_change(s, w) == doctest::Approx(std::exp(-1.5) - 1).epsilon(1e-12));
    w.end = 3; // one sample: no change to speak of
    CHECK(std::isnan(content_change(s, w)));
    s.content[2] = 0; // an empty first sample: no relative change
    w.end = 6;
    CHECK(std::isnan(content_change(s, w)));
}

TEST_CASE("window rule: a shrink ends the window only when it lasts shrink_samples outputs") {
    // Why: D_b of a planar field flickers between outputs; a one-output dip below 95 % of the
    // maximum must not end the window (it tripled K_be in the A knob table), a lasting one must,
    // before its first sample.
    auto series = [](std::vector<double> d) {
        TrackSeries s;
        for (std::size_t i = 0; i < d.size(); ++i) {
            s.t.push_back(double(i) * 1e-3);
            s.d_b.push_back(d[i]);
            s.c_b.push_back(1.0);
            s.z_top.push_back(0.0);
            s.bed_height.push_back(0.1);
            s.attached.push_back(0);
            s.at_surface.push_back(0);
        }
        return s;
    };
    // Dips of one and two outputs (0.94 < 0.95), then a lasting shrink from i = 9.
    const auto s = series({1.0, 1.0, 0.94, 1.0, 1.0, 0.94, 0.94, 1.0, 1.0, 0.9, 0.9, 0.9, 0.9});
    const Window w3 = fit_window(s, WindowRule{});
    CHECK(WindowRule{}.shrink_samples == 3);
    CHECK(w3.end == 9);
    CHECK(w3.ended_by == "shrink");
    const Window w1 = fit_window(s, WindowRule{0.8, 0.95, 1}); // the rule before session 13
    CHECK(w1.end == 2);
    CHECK(w1.ended_by == "shrink");
    const Window w2 = fit_window(s, WindowRule{0.8, 0.95, 2});
    CHECK(w2.end == 5);
    // The maximum is a running one: a new maximum during the dip's outputs clears it.
    const auto r = series({1.0, 0.94, 0.94, 1.2, 1.2, 1.2});
    CHECK(fit_window(r, WindowRule{}).ended_by == "track end");
    // A shrink that reaches the end of the track in fewer outputs still ends the window.
    const auto e = series({1.0, 1.0, 1.0, 0.9, 0.9});
    CHECK(fit_window(e, WindowRule{}).end == 3);
}

TEST_CASE("local K_be against a cloud: the driving force is C_b - C_cloud") {
    // Why: SPEC §4 asks for K_be(t) with C_e taken as the bulk emulsion and as each cloud.
    // Hand-worked series: constant gas volume V, clouds at alpha C_b, and
    //   d(C_b V)/dt = -K (C_b - alpha C_b) V   =>   C_b = C_0 exp(-K (1 - alpha) t).
    // Against cloud alpha the local K is K (centred-difference error (k dt)^2 / 6 with
    // k = K (1 - alpha)); against the bulk C_e = 0 it is K (1 - alpha).
    const double V = 2e-8, alpha = 0.7, alpha2 = 0.625;
    TrackSeries s;
    for (int i = 0; i < 20; ++i) {
        const double t = i * dt, cb = 0.04 * std::exp(-K * (1 - alpha) * t);
        s.t.push_back(t);
        s.c_b.push_back(cb);
        s.gas_volume.push_back(V);
        s.content.push_back(1000 * cb * V);
        s.d_b.push_back(5e-3);
        s.z_top.push_back(0.0);
        s.bed_height.push_back(0.1);
        s.c_e.push_back(0.0);
        s.attached.push_back(0);
        s.at_surface.push_back(0);
    }
    s.c_cloud.assign(2, {});
    for (double cb : s.c_b) {
        s.c_cloud[0].push_back(alpha2 * cb);
        s.c_cloud[1].push_back(alpha * cb);
    }
    const Window w = fit_window(s, WindowRule{});
    REQUIRE(w.size() == 20);
    const auto L = local_kbe(s, w);
    const double k = K * (1 - alpha), bound = (k * dt) * (k * dt) / 6;
    REQUIRE(L.mean_cloud.size() == 2);
    CHECK(std::abs(L.mean_cloud[1] / K - 1) <= 1.05 * bound);
    CHECK(std::abs(L.mean_bulk / k - 1) <= 1.05 * bound);
    // The 62.5 % cloud: the same dN/dt over a larger driving force (1 - 0.625) C_b.
    CHECK(std::abs(L.mean_cloud[0] / (k / (1 - alpha2)) - 1) <= 1.05 * bound);
    // Constant volume: all of d(C_b V_b)/dt is the concentration part.
    for (std::size_t i = 0; i < L.t.size(); ++i) {
        CHECK(L.c_dv_dt[i] == 0.0);
        CHECK(L.v_dc_dt[i] == doctest::Approx(L.dn_dt[i]).scale(0).epsilon(1e-12));
    }
    MESSAGE("cloud K_be " << L.mean_cloud[1] << " (exact " << K << "), bulk " << L.mean_bulk
                          << " (exact " << k << ")");
}

TEST_CASE("main track: the bubble that carries the tracer, not the longest-lived one") {
    // Why: in a run the bed may bubble before the injection; those bubbles carry no tracer and
    // must not be taken for the injected one, however long they live.
    std::vector<BubbleRecord> r;
    for (int i = 0; i < 10; ++i) { // id 1: 10 records, no tracer
        BubbleRecord b;
        b.id = 1;
        b.threshold = 0.85;
        b.time = i * dt;
        r.push_back(b);
    }
    for (int i = 0; i < 4; ++i) { // id 2: 4 records with tracer
        BubbleRecord b;
        b.id = 2;
        b.threshold = 0.85;
        b.time = (10 + i) * dt;
        b.c_b = 0.04 * std::exp(-K * i * dt);
        r.push_back(b);
    }
    CHECK(main_track(r, 0.85) == 2);
    CHECK(main_track(r, 0.80) == 0);
    for (auto& b : r)
        b.c_b = 0; // no tracer anywhere: the longest track
    CHECK(main_track(r, 0.85) == 1);
}
