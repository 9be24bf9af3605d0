// The system wrapper on a World, the files of a run, and `fluidbed report` on them.
#include "components/gas_fields.hpp"
#include "engine/io/png.hpp"
#include "engine/schedule.hpp"
#include "scenarios/cli/report.hpp"
#include "systems/bubbles/bubble_analysis.hpp"

#include <doctest/doctest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using namespace fb;
using namespace fb::bubbles;

namespace {
// Stand-in for the species family's CO2 mass fraction field.
struct TestTracerMassFraction : FieldOf<double, 1, EntityKind::cell> {
    static constexpr std::string_view name = "y_co2_test";
};

constexpr double M_co2 = 44.0095e-3;

// A 3-D pseudo-2D bed (24 x 3 x 60 cells of 1 mm) with a freeboard from row 48, a bubble rising
// 1 cell per output (2 ms) from the nozzle while its tracer decays as exp(-K t).
void fill(World& w, double t) {
    const Grid& g = w.get<Grid>();
    auto eps = w.span<gas::VolumeFraction>();
    auto rho = w.span<gas::Density>();
    auto y = w.span<TestTracerMassFraction>();
    const double zc = 3e-3 + t / 2e-3 * 1e-3, R = 3.5e-3 + 0.02 * t;
    for (int k = 0; k < g.n[2]; ++k)
        for (int j = 0; j < g.n[1]; ++j)
            for (int i = 0; i < g.n[0]; ++i) {
                const std::size_t c = g.cell(i, j, k);
                const double x = (i + 0.5) * 1e-3, z = (k + 0.5) * 1e-3;
                const bool in = (x - 12e-3) * (x - 12e-3) + (z - zc) * (z - zc) < R * R;
                eps[c] = k >= 48 ? 1.0 : (in ? 0.98 : 0.42);
                rho[c] = 1.2;
                y[c] = in ? 0.9 * std::exp(-20.0 * t) : 0.01;
            }
}

BubbleRecords simulate(int threads) {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, threads);
    World w;
    auto& g = w.emplace<Grid>();
    g.n = {24, 3, 60};
    g.h = {1e-3, 1e-3, 1e-3};
    w.cells().resize(g.cells());
    w.add_fields<gas::VolumeFraction, gas::Density, TestTracerMassFraction>();
    emplace_bubble_resources(w);
    BubbleAnalysisConfig cfg;
    cfg.interval = 2e-3;
    cfg.settings.thresholds = {0.85, 0.8};
    Schedule s(w);
    s.add<BubbleAnalysis<TestTracerMassFraction>>(cfg);
    s.build();
    const double dt = 1e-3;
    for (int n = 0; n < 60; ++n) {
        fill(w, (n + 1) * dt); // the fields at the end of step n
        s.run_step(StepContext{n, n * dt, dt});
    }
    return w.get<BubbleRecords>();
}
} // namespace

TEST_CASE("system: analyses every interval, concentration from rho y / M") {
    // Why: the wrapper must only gather fields; C = rho y / M / 1000 is checked exactly, and the
    // interval logic must fire at t = 2, 4, ... ms (30 times in 60 steps of 1 ms).
    const auto r = simulate(1);
    CHECK(r.steps.size() == 2 * 30);
    const auto& b = r.records.front();
    CHECK(b.time == doctest::Approx(2e-3).scale(0).epsilon(1e-12));
    CHECK(b.c_b == doctest::Approx(1.2 * 0.9 * std::exp(-20.0 * 2e-3) / M_co2 / 1000).scale(0).epsilon(1e-12));
    CHECK(r.steps.front().bed_height == doctest::Approx(48e-3).scale(0).epsilon(1e-12));
    CHECK(b.attached);
    CHECK(r.snapshots.size() == 30);
}

TEST_CASE("determinism: 1 and 2 threads give identical records") {
    // Why: results must be bit-identical for any thread count (STYLE §11).
    const auto a = simulate(1), b = simulate(2);
    REQUIRE(a.records.size() == b.records.size());
    for (std::size_t i = 0; i < a.records.size(); ++i) {
        CHECK(std::memcmp(&a.records[i].c_b, &b.records[i].c_b, sizeof(double)) == 0);
        CHECK(a.records[i].id == b.records[i].id);
    }
}

TEST_CASE("report on a synthetic run directory") {
    // Why: `fluidbed report` must work from the files alone, and the files must round-trip.
    // (This bubble's C_b decays as exp(-20 t) while D_b grows, so its K_be is not 20 1/s; the
    // K_be methods are checked in test_mass_transfer.cpp. Here: the report is complete.)
    const auto r = simulate(1);
    const fs::path dir = fs::temp_directory_path() / "fb_test_report_run";
    fs::remove_all(dir);
    AnalysisMeta m;
    m.u_mf = 0.22;
    m.thresholds = {0.85, 0.8};
    m.interval = 2e-3;
    write_bubble_outputs(dir.string(), r, m);
    std::ofstream(dir / "params.toml") << "# scenario: synthetic-bubble\nrun.end_time = 0.06  # [s]\n";
    const auto rep = cli::write_report(dir.string());
    CHECK(fs::exists(rep.markdown));
    CHECK(fs::exists(rep.html));
    std::ifstream in(rep.markdown);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string md = ss.str();
    CHECK(md.find("Davidson & Harrison 2-D") != std::string::npos);
    CHECK(md.find("simulated, integral fit") != std::string::npos);
    CHECK(md.find("synthetic-bubble") != std::string::npos);
    CHECK(rep.pictures > 0);
    // The intake note: said exactly when the main bubble's content rises by more than 1 % over
    // its window (the report's own numbers, recomputed here from the records).
    {
        const int id = main_track(r.records, 0.85);
        const TrackSeries ts = track_series(r.records, r.steps, id, 0.85);
        const double change = content_change(ts, fit_window(ts, m.window));
        const bool noted = md.find("it is still taking in tracer") != std::string::npos;
        CHECK(md.find("tracer content, change over the window") != std::string::npos);
        CHECK(noted == (change > 0.01));
        MESSAGE("synthetic bubble: content change over the window " << change);
        // The same run with the bubble's tracer growing instead (x e^{60 t}: C_b e^{-20 t} of the
        // synthetic decay becomes e^{+40 t}): the note is there.
        auto rising = r;
        for (auto& b : rising.records) {
            b.content *= std::exp(60 * b.time);
            b.c_b *= std::exp(60 * b.time);
        }
        const fs::path dir2 = fs::temp_directory_path() / "fb_test_report_run_intake";
        fs::remove_all(dir2);
        write_bubble_outputs(dir2.string(), rising, m);
        std::ofstream(dir2 / "params.toml") << "# scenario: synthetic-bubble\nrun.end_time = 0.06  # [s]\n";
        const auto rep2 = cli::write_report(dir2.string());
        std::ifstream in2(rep2.markdown);
        std::stringstream ss2;
        ss2 << in2.rdbuf();
        const TrackSeries ts2 = track_series(rising.records, rising.steps, id, 0.85);
        const double change2 = content_change(ts2, fit_window(ts2, m.window));
        CHECK(change2 > 0.01);
        CHECK(ss2.str().find("it is still taking in tracer") != std::string::npos);
        fs::remove_all(dir2);
    }
    // kbe.csv: the K_be table for scripts, one row per method (4 simulated with the two default
    // cloud definitions, 5 correlations) and threshold, the integral fit's K_be exactly as the
    // table's ratio column divides by.
    {
        std::ifstream kin(dir / "kbe.csv");
        std::string line, header;
        std::getline(kin, header);
        CHECK(header.rfind("threshold [-],method,k_be [1/s]", 0) == 0);
        int rows = 0, integral = 0;
        while (std::getline(kin, line)) {
            ++rows;
            if (line.find("\"simulated, integral fit\"") != std::string::npos) {
                ++integral;
                // ratio_to_integral of the fit itself is 1 (or nan when there is no fit)
                const auto c3 = line.find(',', line.find("\",") + 2);
                const std::string ratio = line.substr(c3 + 1, line.find(',', c3 + 1) - c3 - 1);
                CHECK((ratio == "1" || ratio == "nan"));
            }
        }
        CHECK(rows == 2 * 9);
        CHECK(integral == 2);
    }
    const auto pic = png::read_png((dir / "pictures").string() + "/eps_0002.0000ms.png");
    CHECK(pic.width == 24 * 4);
    CHECK(pic.height == 60 * 4);
    // Read back: the records survive the CSV round trip bit for bit.
    const auto back = read_bubble_csvs(dir.string());
    REQUIRE(back.records.size() == r.records.size());
    CHECK(back.records[7].c_b == r.records[7].c_b);
    CHECK(back.records[7].d_b == r.records[7].d_b);
    // --track N: the main bubble asked for by id gives the same K_be table, written beside the
    // run's own (which is kept); an id with no record says so instead of fitting anything.
    {
        auto slurp = [](const fs::path& p) {
            std::ifstream f(p);
            std::stringstream t;
            t << f.rdbuf();
            return t.str();
        };
        const int id = main_track(r.records, 0.85);
        REQUIRE(id > 0);
        const std::string own = slurp(dir / "kbe.csv"), own_md = slurp(dir / "report.md");
        const auto rt = cli::write_report(dir.string(), id);
        CHECK(rt.markdown == (dir / ("report-track" + std::to_string(id) + ".md")).string());
        CHECK(slurp(dir / ("kbe-track" + std::to_string(id) + ".csv")) == own);
        CHECK(slurp(dir / "kbe.csv") == own);
        CHECK(slurp(dir / "report.md") == own_md);
        const auto none = cli::write_report(dir.string(), 999);
        CHECK(slurp(none.markdown).find("Track 999 has no record at this threshold.") != std::string::npos);
    }
    MESSAGE("report: " << rep.markdown << ", plots " << rep.plots);
}
