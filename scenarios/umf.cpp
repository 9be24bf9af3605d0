// umf: minimum fluidization velocity by the pressure-drop method (SPEC.md §3, last paragraph).
//
// A bed of one particle class is poured and settled without gas (fluidized_bed.hpp, "prepare"),
// then N2 enters through the whole bottom at a superficial velocity stepped up through
// umf.levels and back down, each level held umf.hold seconds. The pressure drop over the bed
// (fluidized::bed_pressure_drop: bottom cell row minus the row two cells above the bed surface,
// gas head removed) is averaged over the last umf.window seconds of each level. Output: umf.csv
// (one row per level), umf.txt (the estimate), umf_curve.png (gnuplot, engine/io/plot.hpp).
//
// U_mf rule (umf::estimate_umf): on the decreasing branch, as is usual (the increasing branch
// carries the packing history of the poured bed), the levels with dp < umf.fixed_fraction x W/A
// are the fixed bed; the least-squares line through them meets the plateau dp = W/A (bed weight
// less buoyancy per cross-section) at U_mf. Ergun with eps_mf = 0.40 gives 0.219 m/s for
// Geldart B and 5.94e-3 m/s for Geldart A.
//
// The default bed is the study's Geldart B column (4 cm x 0.5 cm, 72 500 particles); U_mf does
// not depend on the bed height or width, so the presets use smaller beds of the same particles
// (see `fluidbed show umf`).
//
// Operator splitting, per gas step: porosity_map -> gas_step -> gas_to_cells -> particles x N
// (verlet_kick_drift -> dem_neighbor_search -> {dem_contacts | drag_forces}
// -> verlet_kick -> dem_overlap_guard -> particle_guard); sync: spatial sort, gas
// mass budget, pressure-drop sampling every umf.sample_every gas steps.
#include "scenarios/umf.hpp"

#include "components/gas_boundary.hpp"
#include "engine/errors.hpp"
#include "engine/io/plot.hpp"
#include "scenarios/fluidized_bed.hpp"
#include "scenarios/settle_bed.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

namespace fb {

namespace umf {

std::vector<double> parse_levels(const std::string& text, const std::string& key) {
    std::vector<double> v;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        std::size_t used = 0;
        double u = 0;
        try {
            u = std::stod(item, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        const bool rest_blank = item.find_first_not_of(" \t", used) == std::string::npos;
        if (used == 0 || !rest_blank || !(u > 0) || (!v.empty() && u <= v.back()))
            throw ConfigError(key, text,
                              "a comma-separated list of strictly increasing velocities > 0 m/s");
        v.push_back(u);
    }
    if (v.size() < 2)
        throw ConfigError(key, text, "at least two velocities");
    return v;
}

Estimate estimate_umf(const std::vector<Level>& levels, double wa, double fraction,
                      bool decreasing) {
    Estimate e;
    e.weight_per_area = wa;
    e.u_mf = std::numeric_limits<double>::quiet_NaN();
    e.plateau = e.u_mf;
    // The branch: the top level belongs to both.
    std::vector<const Level*> br;
    double u_top = 0;
    for (const auto& l : levels)
        u_top = std::max(u_top, l.u);
    for (const auto& l : levels)
        if (l.samples > 0 && (l.increasing != decreasing || l.u == u_top))
            br.push_back(&l);
    double su = 0, sp = 0, suu = 0, sup = 0;
    int n = 0;
    for (const Level* l : br)
        if (l->dp < fraction * wa) {
            su += l->u;
            sp += l->dp;
            suu += l->u * l->u;
            sup += l->u * l->dp;
            ++n;
        }
    e.fit_points = n;
    if (n == 0)
        return e;
    const double det = n * suu - su * su;
    if (n >= 2 && det > 0) {
        e.slope = (n * sup - su * sp) / det;
        e.intercept = (sp - e.slope * su) / n;
    } else {
        e.slope = sup / suu;
        e.intercept = 0;
    }
    if (e.slope > 0)
        e.u_mf = (wa - e.intercept) / e.slope;
    double s = 0;
    int m = 0;
    for (const Level* l : br)
        if (l->u > e.u_mf) {
            s += l->dp;
            ++m;
        }
    if (m > 0)
        e.plateau = s / m;
    return e;
}

Bubbling estimate_umb(const std::vector<Level>& levels, double wa, double threshold) {
    Bubbling b; // all NaN until a level reaches the threshold
    const Level* below = nullptr;
    for (const auto& l : levels) {
        if (!l.increasing || l.samples == 0)
            continue;
        const double s = l.dp_std / wa;
        if (s < threshold) {
            below = &l;
            continue;
        }
        b.u_above = l.u;
        if (below == nullptr) {
            b.u_mb = l.u;
        } else {
            const double s0 = below->dp_std / wa;
            b.u_below = below->u;
            b.u_mb = below->u + (threshold - s0) / (s - s0) * (l.u - below->u);
        }
        return b;
    }
    return b;
}

} // namespace umf

namespace {

Grid geldart_b_column() {
    Grid g;
    g.n = {40, 5, 150};
    g.h = {1e-3, 1e-3, 1e-3};
    return g;
}

std::vector<ParamSpec> umf_params() {
    std::vector<ParamSpec> p{
        choice_param("class", "geldart-b", {"geldart-b", "geldart-a"},
                     "particle class (SPEC.md §3); for geldart-a also set its grid (preset "
                     "geldart-a-quick)"),
        text_param("umf.levels", "0.05,0.10,0.15,0.18,0.20,0.22,0.24,0.27,0.30",
                   "superficial velocities [m/s], stepped up through the list and back down"),
        real_param("umf.hold", 0.1, "s", 1e-4, 100, "time at each level"),
        real_param("umf.window", 0.05, "s", 1e-5, 100,
                   "the pressure drop is averaged over the last `window` seconds of each level"),
        int_param("umf.sample_every", 10, 1, 1'000'000, "gas steps between pressure-drop samples"),
        real_param("umf.fixed_fraction", 0.85, "-", 0.1, 1,
                   "decreasing-branch levels with dp < fraction x W/A are the fixed bed of the fit"),
        real_param("umf.bubbling_std", 0.01, "-", 1e-6, 1,
                   "U_mb: the increasing-branch velocity where std(dp) / (W/A) first reaches this"),
    };
    auto b = fluidized::bed_params(fluidized::particle_class("geldart-b"), geldart_b_column());
    p.insert(p.end(), b.begin(), b.end());
    auto r = run_params(0, 1e-5, 1e-3, 0, 0.1);
    for (auto& s : r)
        if (s.key == "run.end_time")
            s.help = "ignored: the run lasts (2 x levels - 1) x umf.hold";
    p.insert(p.end(), r.begin(), r.end());
    return p;
}

std::unique_ptr<Simulation> build_umf(const ParamSet& p) {
    const auto levels = umf::parse_levels(p.text("umf.levels"), "umf.levels");
    const double hold = p.real("umf.hold"), window = p.real("umf.window");
    if (window > hold)
        throw ConfigError("umf.window", p.str("umf.window"), "at most umf.hold = " + p.str("umf.hold"));
    // Up through the list, then down again (the top level once).
    std::vector<umf::Level> plan;
    for (double u : levels)
        plan.push_back({u, true});
    for (std::size_t i = levels.size() - 1; i-- > 0;)
        plan.push_back({levels[i], false});

    const Grid g = fluidized::grid_from(p);
    gas::BoundaryPatch in = fluidized::whole_face(g, gas::BoundaryFace::z_lo,
                                                  gas::BoundaryType::velocity_inlet);
    for (std::size_t i = 0; i < plan.size(); ++i)
        in.schedule.push_back({double(i) * hold, plan[i].u, {1.0}});
    fluidized::CoupledOptions o;
    o.scenario = "umf";
    o.particle_class = p.text("class");
    o.inlets = {in};
    auto sim = fluidized::build_coupled(p, o);
    sim->set_end_time(double(plan.size()) * hold);
    sim->world().emplace<umf::LevelSums>().resize(plan.size());

    const auto every = p.integer("umf.sample_every");
    const double dt = p.real("run.dt");
    Simulation* s = sim.get();
    sim->add_sync_hook([s, every, hold, window, dt, n = plan.size()](World& w, std::int64_t step) {
        if (step % every != 0)
            return;
        const double t = s->time();
        const auto L = static_cast<std::size_t>(std::floor((t - 0.5 * dt) / hold));
        if (L >= n || t < double(L + 1) * hold - window)
            return;
        auto& sums = w.get<umf::LevelSums>();
        const double dp = fluidized::bed_pressure_drop(w);
        sums.dp[L] += dp;
        sums.dp2[L] += dp * dp;
        sums.height[L] += bed_stats(w).height;
        ++sums.samples[L];
    });

    const double fraction = p.real("umf.fixed_fraction");
    const double bubbling = p.real("umf.bubbling_std");
    sim->add_finish_hook([plan, fraction, bubbling](Simulation& sm, const std::string& dir) {
        World& w = sm.world();
        const auto& sums = w.get<umf::LevelSums>();
        std::vector<umf::Level> lv = plan;
        for (std::size_t i = 0; i < lv.size(); ++i) {
            const auto m = sums.samples[i];
            lv[i].samples = m;
            if (m == 0)
                continue;
            lv[i].dp = sums.dp[i] / double(m);
            lv[i].dp_std = std::sqrt(std::max(0.0, sums.dp2[i] / double(m) - lv[i].dp * lv[i].dp));
            lv[i].height = sums.height[i] / double(m);
        }
        const double wa = fluidized::bed_weight_per_area(w);
        const umf::Estimate dn = umf::estimate_umf(lv, wa, fraction, true);
        const umf::Estimate up = umf::estimate_umf(lv, wa, fraction, false);
        spdlog::info("umf: W/A = {:.2f} Pa | U_mf = {:.4f} m/s (decreasing branch, {} fixed-bed "
                     "points, dp = {:.1f} + {:.1f} u) | increasing branch {:.4f} m/s | measured "
                     "plateau {:.2f} Pa",
                     wa, dn.u_mf, dn.fit_points, dn.intercept, dn.slope, up.u_mf, dn.plateau);
        const umf::Bubbling mb = umf::estimate_umb(lv, wa, bubbling);
        spdlog::info("umf: U_mb = {:.4g} m/s (increasing branch, std(dp)/(W/A) reaches {} "
                     "between {:.4g} and {:.4g} m/s)",
                     mb.u_mb, bubbling, mb.u_below, mb.u_above);
        if (dir.empty())
            return;
        namespace fs = std::filesystem;
        std::ofstream csv(fs::path(dir) / "umf.csv");
        csv << "level,branch,u_superficial [m/s],dp [Pa],dp_std [Pa],dp_over_weight [-],"
               "dp_std_over_weight [-],bed_height [m],samples\n";
        csv.precision(10);
        for (std::size_t i = 0; i < lv.size(); ++i)
            csv << i << ',' << (lv[i].increasing ? "up" : "down") << ',' << lv[i].u << ','
                << lv[i].dp << ',' << lv[i].dp_std << ',' << lv[i].dp / wa << ','
                << lv[i].dp_std / wa << ',' << lv[i].height
                << ',' << lv[i].samples << '\n';
        std::ofstream txt(fs::path(dir) / "umf.txt");
        txt.precision(8);
        txt << "particles " << w.particles().size() << "\nweight_per_area_Pa " << wa
            << "\nu_mf_decreasing_m_s " << dn.u_mf << "\nfit_points " << dn.fit_points
            << "\nfit_intercept_Pa " << dn.intercept << "\nfit_slope_Pa_s_m " << dn.slope
            << "\nplateau_measured_Pa " << dn.plateau << "\nu_mf_increasing_m_s " << up.u_mf
            << "\nrule decreasing branch; fixed bed = levels with dp < " << fraction
            << " W/A; least-squares line meets dp = W/A\n"
            << "u_mb_m_s " << mb.u_mb << "\nu_mb_bracket_m_s " << mb.u_below << ' ' << mb.u_above
            << "\nu_mb_rule increasing branch; std(dp) / (W/A) first reaches " << bubbling
            << ", linear between levels\n";
        plot::Spec ps;
        ps.title = "pressure drop over the bed";
        ps.xlabel = "superficial velocity [m/s]";
        ps.ylabel = "dp [Pa]";
        plot::Series a{"increasing", {}, {}, "linespoints"}, b{"decreasing", {}, {}, "linespoints"};
        for (const auto& l : lv)
            if (l.samples > 0)
                (l.increasing ? a : b).x.push_back(l.u), (l.increasing ? a : b).y.push_back(l.dp);
        plot::Series wl{"W/A", {0, plan.empty() ? 0 : lv[plan.size() / 2].u * 1.1}, {wa, wa}, "lines"};
        plot::Series fit{"fixed-bed fit", {}, {}, "lines"};
        if (std::isfinite(dn.u_mf)) {
            fit.x = {0, dn.u_mf};
            fit.y = {dn.intercept, wa};
        }
        ps.series = {a, b, wl, fit};
        plot::write_plot((fs::path(dir) / "umf_curve").string(), ps);
    });
    return sim;
}

} // namespace

Scenario umf_scenario() {
    return Scenario{
        "umf",
        "minimum fluidization velocity by the pressure-drop method: dp over a settled bed vs "
        "superficial velocity stepped up and down",
        "porosity_map -> gas_step -> gas_to_cells -> particles x N (verlet_kick_drift -> "
        "dem_neighbor_search -> {dem_contacts | drag_forces} -> "
        "verlet_kick -> dem_overlap_guard -> particle_guard); sync: sort, gas mass budget, dp "
        "sampling",
        umf_params,
        {{"smoke",
          {"grid.nx=6", "grid.ny=3", "grid.nz=12", "particles.count=500", "prepare.max_time=0.02",
           "prepare.min_time=0.008", "umf.levels=0.04,0.08,0.12", "umf.hold=0.004",
           "umf.window=0.002", "umf.sample_every=2", "output.interval=1e-3",
           "output.checkpoint_interval=0"}},
         // Not the study: a 5 mm wide, 3 mm deep bed of 1000 particles (~8 mm high) in a 3 cm
         // high domain (the walls raise its porosity to ~0.43 and hence U_mf, see VALIDATION.md);
         // 5 levels up and 4 down, 25 ms each (dp averaged over the last 10 ms).
         {"quick",
          {"grid.nx=5", "grid.ny=3", "grid.nz=30", "particles.count=1000",
           "prepare.max_time=0.06", "prepare.min_time=0.02", "umf.levels=0.10,0.16,0.20,0.24,0.30",
           "umf.hold=0.025", "umf.window=0.01", "output.interval=5e-3"}},
         // Not the study: 12 000 Geldart-A particles in 4.8 mm x 0.6 mm (the study's depth),
         // settled without friction (prepare.friction=auto) for 0.2 s: a bed without friction
         // never meets the rest rule, it is still at ~2 % of m g d per particle then
         // (VALIDATION.md 1d).
         {"geldart-a-quick",
          {"class=geldart-a", "grid.nx=12", "grid.ny=2", "grid.nz=30", "grid.hx=4e-4",
           "grid.hy=3e-4", "grid.hz=4e-4", "particles.count=12000", "prepare.max_time=0.2",
           "umf.levels=0.002,0.004,0.005,0.006,0.007,0.008,0.010", "umf.hold=0.04",
           "umf.window=0.02", "output.interval=5e-3"}}},
        build_umf,
    };
}

} // namespace fb
