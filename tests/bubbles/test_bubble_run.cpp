// A small real run of geldart-b-bubble (smoke preset, fluidization cut to 2 ms): a run of N + N
// steps with a restart half way writes the same bubble files and pictures as a straight 2N-step
// run, and `fluidbed report` renders from it (pictures of the right size that are not blank,
// the tracer budget adding up).
#include "engine/io/plot.hpp"
#include "engine/io/png.hpp"
#include "scenarios/cli/report.hpp"
#include "scenarios/scenario.hpp"
#include "systems/bubbles/bubble_io.hpp"

#include <doctest/doctest.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace fs = std::filesystem;
using namespace fb;

namespace {
const fs::path root = fs::temp_directory_path() / "fb_test_bubble_run";

// 2N = 1300 steps of 10 us. The restart at 650 steps (6.5 ms) falls between the formation of two
// bubbles (6 ms) and their coalescence (7 ms) in this case, so tracks and events span it.
constexpr const char* t_half = "0.0065";
constexpr const char* t_full = "0.013";

std::unique_ptr<Simulation> build(const std::string& end_time) {
    const Scenario& s = find_scenario("geldart-b-bubble");
    ParamSources src;
    src.preset = "smoke";
    // A cache folder of this test's own: the first run settles the bed and stores it (and the
    // bed at t0), the others load it, and nothing of other runs comes in.
    src.sets = {"fluidize.time=0.002", "fluidize.check_time=0.001", "run.end_time=" + end_time,
                "prepare.cache=" + (root / "cache").string()};
    return s.build(resolve_params(s, src));
}

void run(const std::string& end_time, const fs::path& out, const std::string& restart = "") {
    auto sim = build(end_time);
    RunOptions opt;
    opt.quiet = true;
    opt.threads = 2;
    opt.out_dir = out.string();
    opt.restart = restart;
    REQUIRE(sim->run(opt) == RunStatus::finished);
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

std::vector<std::string> pictures(const fs::path& dir) {
    std::vector<std::string> v;
    for (const auto& e : fs::directory_iterator(dir / "pictures"))
        v.push_back(e.path().filename().string());
    std::sort(v.begin(), v.end());
    return v;
}

struct Runs {
    fs::path straight = root / "straight", split = root / "split";
    Runs() {
        spdlog::set_level(spdlog::level::warn);
        fs::remove_all(root);
        run(t_full, straight);
        run(t_half, split);
        run(t_full, split, (split / "checkpoints" / "latest.ckpt").string());
    }
};

const Runs& runs() {
    static const Runs r;
    return r;
}
} // namespace

TEST_CASE("restart: N + N steps give the bubble files of a straight 2N-step run") {
    // Why: the bubble records and the tracker state are checkpointed; before they were, the
    // restarted half re-numbered its bubbles, lost the coalescence across the restart and ran
    // an extra analysis right after it.
    const Runs& r = runs();
    for (const char* f : {"bubbles.csv", "bubble_steps.csv", "bubble_events.csv", "bubble_analysis.toml"}) {
        CAPTURE(f);
        const std::string a = slurp(r.straight / f), b = slurp(r.split / f);
        CHECK(!a.empty());
        CHECK(a == b);
    }
    const auto pa = pictures(r.straight), pb = pictures(r.split);
    CHECK(pa == pb);
    // eps and conc every 1 ms once the block holds tracer: the injection starts at 2 ms, so the
    // analyses at 3 .. 13 ms.
    CHECK(pa.size() == 2 * 11);
    for (const auto& p : pa)
        CHECK(slurp(r.straight / "pictures" / p) == slurp(r.split / "pictures" / p));
    // The comparison is not vacuous: some track has records on both sides of the restart.
    const auto rec = bubbles::read_bubble_csvs(r.straight.string());
    std::set<int> before, across;
    for (const auto& b : rec.records)
        if (b.time < 0.0065)
            before.insert(b.id);
    for (const auto& b : rec.records)
        if (b.time > 0.0065 && before.count(b.id))
            across.insert(b.id);
    MESSAGE(rec.records.size() << " records, " << rec.events.size() << " events, "
                               << across.size() << " track(s) across the restart");
    CHECK(!across.empty());
}

TEST_CASE("report of a small real run: pictures, plots and the tracer budget") {
    // Why: the check that the report renders from a real run: an image that exists, has
    // the grid's size (8 x 30 cells at 4 px) and is not blank (the field's colours and the white
    // bubble outline), and SPEC §4's budget adding up.
    const Runs& r = runs();
    const auto rep = cli::write_report(r.straight.string());
    const std::string md = slurp(rep.markdown);
    CHECK(md.find("## Tracer budget") != std::string::npos);
    CHECK(md.find("Davidson & Harrison 2-D") != std::string::npos);
    CHECK(fs::exists(rep.html));
    CHECK(rep.budgets == 1);
    CHECK(rep.pictures == 16); // 8 times, porosity and tracer

    // Budget: the run's transport conserves the tracer to the solver tolerance; 1e-10 of the
    // injected mass over ~1300 steps, as tests/study checks on the world itself.
    const auto b = cli::tracer_budget((r.straight / "series.csv").string(), "CO2");
    REQUIRE(b.found);
    CHECK(b.injected > 0);
    CHECK(std::abs(b.relative) < 1e-10);
    CHECK(b.t_last == doctest::Approx(0.013).scale(0).epsilon(1e-9));

    // A picture at a time with a bubble.
    const auto rec = bubbles::read_bubble_csvs(r.straight.string());
    fs::path pic;
    for (const auto& rb : rec.records) {
        char stem[64];
        std::snprintf(stem, sizeof stem, "%09.4f", rb.time * 1000);
        pic = r.straight / "pictures" / (std::string("eps_") + stem + "ms.png");
        if (fs::exists(pic))
            break;
    }
    REQUIRE(fs::exists(pic));
    const auto img = png::read_png(pic.string());
    CHECK(img.width == 8 * 4);
    CHECK(img.height == 30 * 4);
    std::set<int> colours;
    int white = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const auto c = img.get(x, y);
            colours.insert(c.r << 16 | c.g << 8 | c.b);
            white += c == png::Rgb{255, 255, 255};
        }
    CHECK(colours.size() >= 10);
    CHECK(white >= 12); // at least the outline of one cell (4 x 4 px, 12 on its border)
    if (!plot::gnuplot_terminal().empty()) {
        CHECK(rep.plots > 0);
        const auto p = png::read_png((r.straight / "report" / "budget_CO2.png").string());
        CHECK(p.width == 800);
        CHECK(p.height == 500);
    }
    MESSAGE("report " << rep.markdown << ": " << rep.plots << " plots, " << colours.size()
                      << " colours in the picture");
}
