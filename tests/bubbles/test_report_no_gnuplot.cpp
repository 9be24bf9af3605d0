// `fluidbed report` without gnuplot, and its tracer budget table, on a synthetic run directory.
// A process of its own: the gnuplot probe is made once per process, so PATH is emptied before it.
#include "synthetic.hpp"
#include "engine/io/plot.hpp"
#include "scenarios/cli/report.hpp"
#include "systems/bubbles/analysis.hpp"
#include "systems/bubbles/bubble_io.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using namespace fb;
using namespace fb::bubbles;
using fb::bubbles::test::Void;

namespace {
std::string slurp(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// A run directory with a bubble rising one cell per output and a series.csv whose tracer
// columns are made up: initial 1e-9 kg, then 5e-9 kg injected, 2e-9 kg out and 3.9e-9 kg
// inside at the end, so the balance is 1 + 5 - 3.9 - 2 = 0.1e-9 kg, 0.1 / 6 = 1.667e-2 of
// initial + injected.
fs::path make_run(const std::string& name) {
    const fs::path dir = fs::temp_directory_path() / name;
    fs::remove_all(dir);
    AnalysisSettings s;
    s.snapshot_every = 2;
    const BubbleAnalyser an(s);
    BubbleRecords rec;
    BubbleTrackState st;
    for (int n = 0; n < 12; ++n) {
        auto b = test::dense_bed(20, 40, 1e-3);
        test::paint(b, Void{10e-3, 6e-3 + n * 1e-3, 3e-3, 3e-3, 1.0, 0.05 * std::exp(-30.0 * n * 2e-3)});
        an.analyse(b, n * 2e-3, rec, st);
    }
    AnalysisMeta m;
    m.u_mf = 0.22;
    m.interval = 2e-3;
    write_bubble_outputs(dir.string(), rec, m);
    std::ofstream(dir / "params.toml") << "# scenario: synthetic\nrun.dt = 1e-05  # [s]\n";
    std::ofstream(dir / "series.csv")
        << "step,time [s],CO2_injected [kg],CO2_inside [kg],CO2_out [kg],CO2_balance [-]\n"
        << "0,0,0,1e-09,0,0\n"
        << "100,0.001,3e-09,3.5e-09,5e-10,0\n"
        << "200,0.002,5e-09,3.9e-09,2e-09,0.016666666666666666\n";
    return dir;
}
} // namespace

TEST_CASE("report without gnuplot: a message and the .dat/.gp pair instead of each plot") {
    // Why: gnuplot is optional (README); the report must still be complete and say how to make
    // the plots.
    REQUIRE(setenv("PATH", "/nonexistent-fb-test", 1) == 0);
    REQUIRE(plot::gnuplot_terminal().empty());
    const fs::path dir = make_run("fb_test_report_no_gnuplot");
    const auto rep = cli::write_report(dir.string());
    CHECK(rep.plots == 0);
    const std::string md = slurp(rep.markdown);
    CHECK(md.find("gnuplot not found") != std::string::npos);
    CHECK(md.find("report/d_b_0.85.dat") != std::string::npos);
    CHECK(fs::file_size(dir / "report" / "d_b_0.85.dat") > 0);
    CHECK(fs::file_size(dir / "report" / "d_b_0.85.gp") > 0);
    CHECK_FALSE(fs::exists(dir / "report" / "d_b_0.85.png"));
    // The pictures do not need gnuplot.
    CHECK(rep.pictures > 0);
    CHECK(fs::exists(dir / "pictures" / "eps_0000.0000ms.png"));
    CHECK(slurp(rep.html).find("gnuplot not found") != std::string::npos);
}

TEST_CASE("tracer budget: initial + injected = inside + out, from series.csv") {
    // Why: SPEC §4's bookkeeping; the numbers must be the first and last samples and the balance
    // their difference (values above).
    const fs::path dir = make_run("fb_test_report_budget");
    const auto sp = cli::tracer_species((dir / "series.csv").string());
    REQUIRE(sp.size() == 1);
    CHECK(sp[0] == "CO2");
    const auto b = cli::tracer_budget((dir / "series.csv").string(), "CO2");
    REQUIRE(b.found);
    CHECK(b.initial == doctest::Approx(1e-9).scale(0).epsilon(1e-12));
    CHECK(b.injected == doctest::Approx(5e-9).scale(0).epsilon(1e-12));
    CHECK(b.inside == doctest::Approx(3.9e-9).scale(0).epsilon(1e-12));
    CHECK(b.out == doctest::Approx(2e-9).scale(0).epsilon(1e-12));
    CHECK(b.residual == doctest::Approx(1e-10).scale(0).epsilon(1e-9));
    CHECK(b.relative == doctest::Approx(1.0 / 60).scale(0).epsilon(1e-9));
    CHECK(b.t_last == 0.002);
    const auto rep = cli::write_report(dir.string());
    CHECK(rep.budgets == 1);
    const std::string md = slurp(rep.markdown);
    CHECK(md.find("## Tracer budget") != std::string::npos);
    CHECK(md.find("| injected through the inlets | 5.000000e-09 | 1.136118e-07 |") != std::string::npos);
    CHECK(md.find("| balance: initial + injected - inside - out | 1.000000e-10 |") != std::string::npos);
    CHECK(md.find("| balance / (initial + injected) | 1.667e-02 |  |") != std::string::npos);
}

namespace {
// A bed settling into its fluidized state: dp rises from 0 at t = 0 to W/A (1 + 0.05 e^(-t/tau))
// and the bed height grows as H0 + dH (1 - e^(-t/theta)), sampled every 1 ms to t = 0.1 s.
constexpr double W = 150, tau = 0.01, H0 = 0.017, dH = 5e-4, theta = 0.02;
double dp_at(double t) { return t == 0 ? 0.0 : W * (1 + 0.05 * std::exp(-t / tau)); }
double h_at(double t) { return H0 + dH * (1 - std::exp(-t / theta)); }

void write_fluidizing_series(const fs::path& file, int first_sample) {
    std::ofstream o(file);
    o.precision(17);
    o << "step,time [s],pressure_drop [Pa],bed_weight_per_area [Pa],bed_height [m]\n";
    for (int n = first_sample; n <= 100; ++n) {
        const double t = n * 1e-3;
        o << 100 * n << ',' << t << ',' << dp_at(t) << ',' << W << ',' << h_at(t) << '\n';
    }
}
} // namespace

TEST_CASE("fluidized bed before the injection: windows of fluidize.check_time ending at t0") {
    // Why: the issue asks that the fluidized state be shown steady by pressure drop and bed
    // height; the report's table must be the series' values at the windows' ends, as the
    // analytic series above gives them.
    const fs::path dir = make_run("fb_test_report_fluidized");
    write_fluidizing_series(dir / "series.csv", 0);
    const double t0 = 0.08, check = 0.02;
    const auto f = cli::fluidization((dir / "series.csv").string(), t0, check);
    REQUIRE(f.found);
    CHECK(f.dp == doctest::Approx(dp_at(t0)).epsilon(1e-14));
    CHECK(f.height == doctest::Approx(h_at(t0)).epsilon(1e-14));
    REQUIRE(f.windows.size() == 4); // 0-0.02, ..., 0.06-0.08
    CHECK(f.windows.front().t_begin == 0.0);
    CHECK_FALSE(std::isfinite(f.windows.front().dp_change)); // dp = 0 at its start
    const auto& w = f.windows.back();
    CHECK(w.t_begin == doctest::Approx(0.06).epsilon(1e-12));
    CHECK(w.t_end == doctest::Approx(0.08).epsilon(1e-12));
    CHECK(w.dp_change == doctest::Approx((dp_at(0.08) - dp_at(0.06)) / dp_at(0.06)).epsilon(1e-12));
    CHECK(w.height_change == doctest::Approx((h_at(0.08) - h_at(0.06)) / h_at(0.06)).epsilon(1e-12));
    // Mean and standard deviation of dp / (W/A) over the 20 samples 0.061 ... 0.080.
    double m = 0, q = 0;
    for (int n = 61; n <= 80; ++n) {
        m += dp_at(n * 1e-3) / W / 20;
        q += std::pow(dp_at(n * 1e-3) / W, 2) / 20;
    }
    CHECK(w.dp_ratio_mean == doctest::Approx(m).epsilon(1e-12));
    CHECK(w.dp_ratio_std == doctest::Approx(std::sqrt(q - m * m)).epsilon(1e-6));
    // The last two windows only, when asked for two.
    const auto two = cli::fluidization((dir / "series.csv").string(), t0, check, 2);
    REQUIRE(two.windows.size() == 2);
    CHECK(two.windows.front().t_begin == doctest::Approx(0.04).epsilon(1e-12));

    std::ofstream(dir / "params.toml") << "# scenario: synthetic\n\"fluidize.time\" = 0.08  # [s]\n"
                                          "\"fluidize.check_time\" = 0.02  # [s]\n";
    const std::string md = slurp(cli::write_report(dir.string()).markdown);
    CHECK(md.find("## Fluidized bed before the injection") != std::string::npos);
    // Last window: dp / (W/A) 1 + 0.05 e^-6 -> 1 + 0.05 e^-8 (-0.01 %), height +0.09 %.
    char row[160];
    std::snprintf(row, sizeof row, "| 0.06 - 0.08 | %.4f | %+.2f %% |", dp_at(0.08) / W,
                  100 * w.dp_change);
    CHECK(md.find(row) != std::string::npos);
    std::snprintf(row, sizeof row, "| %.3f | %+.2f %% |", 1e3 * h_at(0.08), 100 * w.height_change);
    CHECK(md.find(row) != std::string::npos);
    CHECK(md.find("n/a (dp at its start below W/A / 2)") != std::string::npos);

    // The criterion, from the windows above: dp and height changes of the analytic series.
    // Height over 0.04-0.06: dH (e^-2 - e^-3) / h(0.04) = 0.245 %; over 0.06-0.08: 0.090 %;
    // dp over 0.04-0.06: -0.079 %. The defaults (0.3 %, 0.2 %) hold for the last window only.
    CHECK(std::abs(f.windows[2].height_change - 0.00245) < 5e-5);
    CHECK_FALSE(cli::holds(f.windows[2], cli::SteadyCriterion{}));
    CHECK(cli::holds(f.windows[3], cli::SteadyCriterion{}));
    CHECK(md.find("predates them") != std::string::npos); // no fluidize.steady_* in params.toml
    CHECK(md.find("**Steady by it at t0**: first at t = 0.08 s") != std::string::npos);
    CHECK(md.find("| +0.09 % | yes |") != std::string::npos);
    // Two windows with a 0.3 % height bound: 0.04-0.06 and 0.06-0.08 hold, steady from 0.08;
    // two windows with the default 0.2 %: never.
    std::ofstream(dir / "params.toml") << "# scenario: synthetic\n\"fluidize.time\" = 0.08  # [s]\n"
                                          "\"fluidize.check_time\" = 0.02  # [s]\n"
                                          "\"fluidize.steady_height\" = 0.003  # [-]\n"
                                          "\"fluidize.steady_windows\" = 2\n";
    std::string md2 = slurp(cli::write_report(dir.string()).markdown);
    CHECK(md2.find("over each of 2 consecutive window(s) of 0.02 s") != std::string::npos);
    CHECK(md2.find("**Steady by it at t0**: first at t = 0.08 s, and without a break since "
                   "t = 0.08 s") != std::string::npos);
    std::ofstream(dir / "params.toml") << "# scenario: synthetic\n\"fluidize.time\" = 0.08  # [s]\n"
                                          "\"fluidize.check_time\" = 0.02  # [s]\n"
                                          "\"fluidize.steady_windows\" = 2\n";
    md2 = slurp(cli::write_report(dir.string()).markdown);
    CHECK(md2.find("**Not steady by it** in the 4 window(s) from t = 0 to t0.") != std::string::npos);

    // A run still fluidizing (t0 = 0.2 s, its series to 0.1 s): its last sample's state and the
    // windows aligned on t0 that end by then: 0 - 0.02, ..., 0.08 - 0.1.
    const auto running = cli::fluidization((dir / "series.csv").string(), 0.2, check, 100);
    REQUIRE(running.found);
    CHECK_FALSE(running.reached);
    CHECK(running.t_state == doctest::Approx(0.1).epsilon(1e-12));
    CHECK(running.height == doctest::Approx(h_at(0.1)).epsilon(1e-14));
    REQUIRE(running.windows.size() == 5);
    CHECK(running.windows.back().t_end == doctest::Approx(0.1).epsilon(1e-12));
    CHECK(running.windows.back().height_change ==
          doctest::Approx((h_at(0.1) - h_at(0.08)) / h_at(0.08)).epsilon(1e-12));
    CHECK(std::abs(running.windows.front().t_begin) < 1e-12);
    std::ofstream(dir / "params.toml") << "# scenario: synthetic\n\"fluidize.time\" = 0.2  # [s]\n"
                                          "\"fluidize.check_time\" = 0.02  # [s]\n"
                                          "\"fluidize.steady_windows\" = 2\n";
    md2 = slurp(cli::write_report(dir.string()).markdown);
    CHECK(md2.find("The run has not reached t0 = 0.2 s") != std::string::npos);
    // Height over 0.08 - 0.1: dH (e^-4 - e^-5) / h(0.08) = 0.033 %: 0.06 - 0.08 and 0.08 - 0.1.
    CHECK(md2.find("**Steady by it at the last window**: first at t = 0.1 s") != std::string::npos);
    // Past t0 with no sample at t0 (a gap): nothing.
    CHECK_FALSE(cli::fluidization((dir / "series.csv").string(), 0.0995, check).found);

    // A run whose series starts at t0 (from the cached fluidized bed): the state at t0, no windows.
    std::ofstream(dir / "params.toml") << "# scenario: synthetic\n\"fluidize.time\" = 0.08  # [s]\n"
                                          "\"fluidize.check_time\" = 0.02  # [s]\n";
    write_fluidizing_series(dir / "series.csv", 80);
    const auto late = cli::fluidization((dir / "series.csv").string(), t0, check);
    CHECK(late.found);
    CHECK(late.windows.empty());
    CHECK(slurp(cli::write_report(dir.string()).markdown).find("was fluidized by the run that made") !=
          std::string::npos);
}

TEST_CASE("steadiness criterion: the first run of holding windows, and the run that reaches t0") {
    // Why: the report states when the bed first met the criterion and whether it meets it at t0;
    // a bed that was steady and then moved again (the A bed at U_mb, VALIDATION.md 2h) must not
    // be called steady at t0, and "since" must be the start of the last unbroken run.
    const cli::SteadyCriterion c{0.003, 0.002, 2};
    auto win = [](double t_end, double dp, double h) {
        return cli::FluidizationWindow{t_end - 0.05, t_end, 1, 0.018, dp, h, 1, 0};
    };
    const double nan = std::numeric_limits<double>::quiet_NaN();
    // holds: no (dp n/a), yes, yes, no (height), yes, yes
    const std::vector<cli::FluidizationWindow> w{win(0.05, nan, 0), win(0.10, 0.001, 0.001),
                                                 win(0.15, -0.003, -0.002), win(0.20, 0, 0.0034),
                                                 win(0.25, 0.0001, 0.0019), win(0.30, 0, 0)};
    CHECK_FALSE(cli::holds(w[0], c));
    CHECK(cli::holds(w[2], c)); // at the bounds: within
    const auto s = cli::steadiness(w, c);
    CHECK(s.first == 0.15);
    CHECK(s.at_t0);
    CHECK(s.since == 0.30);
    // The last window breaks: steady first at 0.15, not at t0.
    auto w2 = w;
    w2.back().height_change = -0.0021;
    const auto s2 = cli::steadiness(w2, c);
    CHECK(s2.first == 0.15);
    CHECK_FALSE(s2.at_t0);
    CHECK(std::isnan(s2.since));
    // One window: steady from the first holding window, and since the one after the break.
    const auto s1 = cli::steadiness(w, cli::SteadyCriterion{0.003, 0.002, 1});
    CHECK(s1.first == 0.10);
    CHECK(s1.since == 0.25);
    CHECK(std::isnan(cli::steadiness({}, c).first));
    // The stage log's use (bubble_study.cpp): its steady_windows windows before t0, oldest first,
    // steady only when every one holds.
    fluidized::SteadyRun log3(cli::SteadyCriterion{0.003, 0.002, 3});
    CHECK_FALSE(log3.add(true));
    CHECK_FALSE(log3.add(true));
    CHECK(log3.add(true));
    CHECK(log3.steady());
    fluidized::SteadyRun broken(cli::SteadyCriterion{0.003, 0.002, 3});
    for (const bool h : {true, false, true})
        broken.add(h);
    CHECK_FALSE(broken.steady());
    fluidized::SteadyRun none(cli::SteadyCriterion{0.003, 0.002, 1});
    CHECK_FALSE(none.steady()); // no window: not steady
}
