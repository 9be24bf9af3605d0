#include "scenarios/cli/report.hpp"

#include "engine/errors.hpp"
#include "engine/io/plot.hpp"
#include "systems/bubbles/bubble_io.hpp"
#include "systems/bubbles/correlations.hpp"
#include "systems/bubbles/mass_transfer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <charconv>
#include <sstream>
#include <vector>

namespace fb::cli {

namespace fs = std::filesystem;
using namespace fb::bubbles;

namespace {

// The report as a list of blocks, rendered once as Markdown and once as HTML.
struct Block {
    enum Kind { heading, para, table, image } kind;
    std::string text;                         // heading / paragraph / image caption
    std::string src;                          // image path relative to the run directory
    std::vector<std::vector<std::string>> rows; // table, first row the header
};

// A rise of the main bubble's tracer content over its K_be window beyond this fraction gets a
// note in the report: a planar D_b flickers by a few per cent between outputs, and the content
// with it, so smaller changes are not read as intake.
constexpr double content_rise_note = 0.01;

std::string fmt(double v, const char* f = "%.4g") {
    if (!std::isfinite(v))
        return "n/a";
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

std::string html_escape(const std::string& s) {
    std::string o;
    for (char c : s) {
        switch (c) {
        case '<': o += "&lt;"; break;
        case '>': o += "&gt;"; break;
        case '&': o += "&amp;"; break;
        default: o += c;
        }
    }
    return o;
}

std::string render_md(const std::vector<Block>& doc) {
    std::ostringstream o;
    for (const auto& b : doc) {
        switch (b.kind) {
        case Block::heading: o << b.text << "\n\n"; break;
        case Block::para: o << b.text << "\n\n"; break;
        case Block::image: o << "![" << b.text << "](" << b.src << ")\n\n"; break;
        case Block::table:
            for (std::size_t r = 0; r < b.rows.size(); ++r) {
                o << '|';
                for (const auto& c : b.rows[r])
                    o << ' ' << c << " |";
                o << '\n';
                if (r == 0) {
                    o << '|';
                    for (std::size_t c = 0; c < b.rows[0].size(); ++c)
                        o << "---|";
                    o << '\n';
                }
            }
            o << '\n';
            break;
        }
    }
    return o.str();
}

std::string render_html(const std::vector<Block>& doc, const std::string& title) {
    std::ostringstream o;
    o << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" << html_escape(title)
      << "</title>\n<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto}"
         "table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 8px}"
         "img{max-width:100%;margin:4px}figure{display:inline-block}</style></head><body>\n";
    for (const auto& b : doc) {
        switch (b.kind) {
        case Block::heading: {
            std::size_t lvl = b.text.find_first_not_of('#');
            o << "<h" << lvl << ">" << html_escape(b.text.substr(lvl + 1)) << "</h" << lvl << ">\n";
            break;
        }
        case Block::para: o << "<p>" << html_escape(b.text) << "</p>\n"; break;
        case Block::image:
            o << "<figure><img src=\"" << b.src << "\" alt=\"" << html_escape(b.text)
              << "\"><figcaption>" << html_escape(b.text) << "</figcaption></figure>\n";
            break;
        case Block::table:
            o << "<table>\n";
            for (std::size_t r = 0; r < b.rows.size(); ++r) {
                o << "<tr>";
                for (const auto& c : b.rows[r])
                    o << (r ? "<td>" : "<th>") << html_escape(c) << (r ? "</td>" : "</th>");
                o << "</tr>\n";
            }
            o << "</table>\n";
            break;
        }
    }
    o << "</body></html>\n";
    return o.str();
}

// params.toml: "# scenario: X" then "key = value  # [unit] ..." lines.
void read_params(const fs::path& p, std::string& scenario,
                 std::vector<std::vector<std::string>>& rows) {
    std::ifstream in(p);
    std::string line;
    while (std::getline(in, line)) {
        if (line.rfind("# scenario:", 0) == 0) {
            scenario = line.substr(11);
            scenario.erase(0, scenario.find_first_not_of(' '));
            continue;
        }
        const auto eq = line.find('=');
        if (line.empty() || line[0] == '#' || line[0] == '[' || eq == std::string::npos)
            continue;
        const auto hash = line.find('#', eq);
        auto trim = [](std::string s) {
            s.erase(0, s.find_first_not_of(" \t"));
            s.erase(s.find_last_not_of(" \t") + 1);
            return s;
        };
        // Keys are written quoted (they hold dots); the table shows them bare.
        auto unquote = [](std::string s) {
            if (s.size() >= 2 && s.front() == '"' && s.back() == '"')
                s = s.substr(1, s.size() - 2);
            return s;
        };
        rows.push_back({unquote(trim(line.substr(0, eq))),
                        trim(line.substr(eq + 1, hash == std::string::npos ? std::string::npos : hash - eq - 1)),
                        hash == std::string::npos ? "" : trim(line.substr(hash + 1))});
    }
}

// Window mean of v over samples [w.begin, w.end), skipping NaN.
double window_mean(const std::vector<double>& v, const Window& w) {
    double s = 0;
    int n = 0;
    for (std::size_t i = w.begin; i < w.end && i < v.size(); ++i)
        if (std::isfinite(v[i])) {
            s += v[i];
            ++n;
        }
    return n ? s / n : nan;
}

// Window means of the two parts of d(C_b V_b)/dt = V_b dC_b/dt + C_b dV_b/dt.
std::string split_text(const LocalKbe& L) {
    double dn = 0, vc = 0, cv = 0;
    int n = 0;
    for (std::size_t i = 0; i < L.t.size(); ++i)
        if (L.in_window[i]) {
            dn += L.dn_dt[i];
            vc += L.v_dc_dt[i];
            cv += L.c_dv_dt[i];
            ++n;
        }
    if (n == 0)
        return "n/a (no sample with both neighbours in the window)";
    return "mean " + fmt(dn / n) + " = V_b dC_b/dt " + fmt(vc / n) + " + C_b dV_b/dt " + fmt(cv / n);
}

// series.csv of the run: header names (units cut off at " [") and rows of numbers.
struct Series {
    std::vector<std::string> names, units;
    std::vector<std::vector<double>> rows;

    [[nodiscard]] int col(const std::string& n) const {
        for (std::size_t i = 0; i < names.size(); ++i)
            if (names[i] == n)
                return static_cast<int>(i);
        return -1;
    }
};

Series read_series(const fs::path& p) {
    Series s;
    std::ifstream in(p);
    std::string line;
    if (!std::getline(in, line))
        return s;
    std::stringstream hs(line);
    std::string h;
    while (std::getline(hs, h, ',')) {
        const auto b = h.find(" [");
        s.names.push_back(h.substr(0, b));
        s.units.push_back(b == std::string::npos ? "" : h.substr(b + 1));
    }
    while (std::getline(in, line)) {
        if (line.empty())
            continue;
        std::vector<double> r;
        std::stringstream ls(line);
        std::string v;
        while (std::getline(ls, v, ','))
            r.push_back(std::strtod(v.c_str(), nullptr));
        if (r.size() == s.names.size())
            s.rows.push_back(std::move(r));
    }
    return s;
}

} // namespace

TracerBudgetRow tracer_budget(const std::string& series_csv, const std::string& species) {
    TracerBudgetRow b;
    b.species = species;
    const Series s = read_series(series_csv);
    const int ci = s.col(species + "_injected"), cn = s.col(species + "_inside"),
              co = s.col(species + "_out"), cb = s.col(species + "_balance"), ct = s.col("time");
    if (ci < 0 || cn < 0 || co < 0 || s.rows.empty())
        return b;
    b.found = true;
    const auto& first = s.rows.front();
    const auto& last = s.rows.back();
    // At the first sample nothing has been injected or left yet (injected = out = 0 there in a
    // run from t = 0), so what is inside is the initial content.
    b.t_first = ct >= 0 ? first[ct] : nan;
    b.t_last = ct >= 0 ? last[ct] : nan;
    // The run's own record of it when the series has one (species::add_tracer_probes); else
    // inferred from the first sample, which is exact only when the balance holds there.
    const int c0 = s.col(species + "_initial");
    b.initial = c0 >= 0 ? last[c0] : first[cn] - first[ci] + first[co];
    b.injected = last[ci];
    b.inside = last[cn];
    b.out = last[co];
    b.residual = b.initial + b.injected - b.inside - b.out;
    b.relative = b.residual / std::max(std::abs(b.initial + b.injected), 1e-300);
    b.probe_relative = cb >= 0 ? last[cb] : nan;
    return b;
}

std::vector<std::string> tracer_species(const std::string& series_csv) {
    std::vector<std::string> out;
    const Series s = read_series(series_csv);
    const std::string suffix = "_injected";
    for (const auto& n : s.names)
        if (n.size() > suffix.size() && n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0)
            out.push_back(n.substr(0, n.size() - suffix.size()));
    return out;
}

Fluidization fluidization(const std::string& series_csv, double t0, double check, int max_windows) {
    Fluidization f;
    f.t0 = t0;
    f.check = check;
    const Series s = read_series(series_csv);
    const int ct = s.col("time"), cp = s.col("pressure_drop"), cw = s.col("bed_weight_per_area"),
              ch = s.col("bed_height");
    if (ct < 0 || cp < 0 || cw < 0 || ch < 0 || s.rows.size() < 2 || !(t0 > 0) || !(check > 0))
        return f;
    // Half the sample spacing: a time within it of a sample is that sample's.
    const double tol = 0.5 * (s.rows[1][ct] - s.rows[0][ct]);
    // The sample nearest t (the rows are in time order: a restart drops the rows after its
    // checkpoint before it writes again), the earlier one on a tie.
    auto nearest = [&](double t) {
        const auto it = std::lower_bound(s.rows.begin(), s.rows.end(), t,
                                         [&](const auto& r, double q) { return r[ct] < q; });
        std::size_t i = static_cast<std::size_t>(it - s.rows.begin());
        if (i == s.rows.size())
            return i - 1;
        if (i > 0 && std::abs(s.rows[i - 1][ct] - t) <= std::abs(s.rows[i][ct] - t))
            --i;
        return i;
    };
    f.t_first = s.rows.front()[ct];
    const double t_last = s.rows.back()[ct];
    std::size_t i0 = nearest(t0);
    // The windows' ends are t0 - k check; a run still fluidizing (its series ends before t0)
    // has those up to its last sample, and its state is that of the last sample.
    int k_first = 0;
    if (std::abs(s.rows[i0][ct] - t0) > tol) {
        if (!(t_last < t0))
            return f; // past t0 with no sample there (a gap in the series): nothing to say
        f.reached = false;
        i0 = s.rows.size() - 1;
        k_first = static_cast<int>(std::ceil((t0 - t_last - tol) / check));
    }
    f.found = true;
    f.t_state = s.rows[i0][ct];
    f.dp = s.rows[i0][cp];
    f.weight_per_area = s.rows[i0][cw];
    f.height = s.rows[i0][ch];
    for (int k = k_first; k < k_first + max_windows; ++k) {
        const double b = t0 - k * check;
        double a = b - check;
        if (a < f.t_first - tol)
            break;
        if (std::abs(a) < tol)
            a = 0; // t0 - k check rounds to -1e-17 and the like
        const auto& ra = s.rows[nearest(a)];
        const auto& rb = s.rows[nearest(b)];
        const double dp_change = fluidized::dp_change(ra[cp], rb[cp], ra[cw]);
        FluidizationWindow w{a, b, rb[cp] / rb[cw], rb[ch], dp_change, (rb[ch] - ra[ch]) / ra[ch], 0, 0};
        double sum = 0, sq = 0;
        int n = 0;
        // The samples in (a, b]: from the one nearest a on (the rows are in time order).
        for (std::size_t i = nearest(a); i < s.rows.size() && s.rows[i][ct] <= b + tol; ++i)
            if (const auto& r = s.rows[i]; r[ct] > a + tol) {
                const double q = r[cp] / r[cw];
                sum += q;
                sq += q * q;
                ++n;
            }
        if (n > 0) {
            w.dp_ratio_mean = sum / n;
            w.dp_ratio_std = std::sqrt(std::max(0.0, sq / n - w.dp_ratio_mean * w.dp_ratio_mean));
        }
        f.windows.push_back(w);
    }
    std::reverse(f.windows.begin(), f.windows.end());
    return f;
}

bool holds(const FluidizationWindow& w, const SteadyCriterion& c) {
    return fluidized::holds(w.dp_change, w.height_change, c);
}

Steadiness steadiness(const std::vector<FluidizationWindow>& windows, const SteadyCriterion& c) {
    Steadiness r;
    fluidized::SteadyRun run(c);
    for (const FluidizationWindow& w : windows)
        if (run.add(holds(w, c))) { // the first `c.windows` of a run of holding windows
            if (!std::isfinite(r.first))
                r.first = w.t_end;
            r.since = w.t_end;
        }
    r.at_t0 = run.steady();
    if (!r.at_t0)
        r.since = std::numeric_limits<double>::quiet_NaN();
    return r;
}

ReportResult write_report(const std::string& run_dir, int track) {
    const fs::path dir = run_dir;
    if (!fs::exists(dir / "bubbles.csv") || !fs::exists(dir / "bubble_steps.csv"))
        throw ConfigError("run-dir", run_dir,
                          "a run directory with bubbles.csv and bubble_steps.csv (a run whose "
                          "scenario has the bubble analysis)");
    ReportResult res;
    const BubbleRecords rec = read_bubble_csvs(dir.string());
    AnalysisMeta meta;
    if (fs::exists(dir / "bubble_analysis.toml"))
        meta = read_meta((dir / "bubble_analysis.toml").string());
    fs::create_directories(dir / "report");

    std::vector<Block> doc;
    std::string scenario = "?";
    std::vector<std::vector<std::string>> prow{{"parameter", "value", "unit / help"}};
    if (fs::exists(dir / "params.toml"))
        read_params(dir / "params.toml", scenario, prow);
    doc.push_back({Block::heading, "# fluidbed run report: " + scenario, "", {}});
    doc.push_back({Block::para, "Run directory: " + fs::absolute(dir).string(), "", {}});

    doc.push_back({Block::heading, "## Parameters", "", {}});
    doc.push_back({Block::table, "", "", prow});
    doc.push_back({Block::heading, "## Bubble analysis", "", {}});
    std::string thr, clouds;
    for (double t : meta.thresholds)
        thr += (thr.empty() ? "" : ", ") + fmt(t);
    for (double f : meta.cloud_fractions)
        clouds += (clouds.empty() ? "" : ", ") + fmt(100 * f) + " %";
    doc.push_back({Block::table, "", "",
                   {{"setting", "value"},
                    {"field", meta.mode},
                    {"porosity thresholds", thr},
                    {"cloud definitions (C > f C_b)", clouds},
                    {"U_mf [m/s]", fmt(meta.u_mf)},
                    {"D [m^2/s]", fmt(meta.diffusivity)},
                    {"eps_mf", fmt(meta.eps_mf)},
                    {"wake fraction f_w", fmt(meta.wake_fraction)},
                    {"output interval [s]", fmt(meta.interval)}}});
    doc.push_back({Block::para,
                   "Window rule: from the first output after the bubble last touched the bottom "
                   "rows (detachment) to the last output before its top reaches " +
                       fmt(100 * meta.window.top_fraction) +
                       " % of the bed height, D_b falls below " +
                       fmt(100 * meta.window.fall_fraction) +
                       " % of its maximum and stays there for " +
                       std::to_string(meta.window.shrink_samples) +
                       " outputs, it touches the bed surface, or the track ends. "
                       "Integral K_be: least-squares slope of ln[C_b D_b^2 / (C_b(0) D_b(0)^2)] "
                       "against t (D_b^3 in 3-D). Local K_be = -d(C_b V_b)/dt / ((C_b - C_e) V_b) "
                       "by centred differences, time-averaged over the window.",
                   "", {}});

    // Pictures: up to 8 evenly spaced snapshot times, porosity and tracer side by side.
    std::vector<std::string> eps_pics;
    if (fs::exists(dir / "pictures"))
        for (const auto& e : fs::directory_iterator(dir / "pictures"))
            if (e.path().filename().string().rfind("eps_", 0) == 0)
                eps_pics.push_back(e.path().filename().string());
    std::sort(eps_pics.begin(), eps_pics.end());
    if (!eps_pics.empty()) {
        doc.push_back({Block::heading, "## Pictures", "", {}});
        doc.push_back({Block::para,
                       "Porosity (viridis, 0.35 to 1) and tracer concentration (jet, 0 to the "
                       "run's maximum) on the analysed plane, z up, with the outline of the "
                       "bubble cells at the first threshold.",
                       "", {}});
        const std::size_t n = eps_pics.size(), show = std::min<std::size_t>(n, 8);
        for (std::size_t s = 0; s < show; ++s) {
            const std::string e = eps_pics[show == 1 ? 0 : s * (n - 1) / (show - 1)];
            // The file name holds the time zero-padded for sorting ("eps_0201.0000ms.png");
            // the caption gives it as a number.
            char t[32];
            std::snprintf(t, sizeof t, "%.2f ms", std::strtod(e.c_str() + 4, nullptr));
            doc.push_back({Block::image, std::string("porosity, t = ") + t, "pictures/" + e, {}});
            doc.push_back({Block::image, std::string("tracer, t = ") + t, "pictures/conc_" + e.substr(4), {}});
            res.pictures += 2;
        }
    }

    auto add_plot = [&](const std::string& name, const plot::Spec& spec, const std::string& cap) {
        const std::string file = track > 0 ? name + "_track" + std::to_string(track) : name;
        const auto r = plot::write_plot((dir / "report" / file).string(), spec);
        if (!r.png.empty()) {
            doc.push_back({Block::image, cap, "report/" + file + ".png", {}});
            ++res.plots;
        } else {
            doc.push_back({Block::para,
                           cap + ": gnuplot not found; data and script in report/" + file +
                               ".dat and report/" + file + ".gp",
                           "", {}});
        }
    };

    const fs::path series = dir / "series.csv";
    // The fluidized state the injection started from (the criterion: dp and bed height
    // steady; the log states the last window's change at t0).
    auto param = [&](const std::string& key) {
        for (const auto& r : prow)
            if (r[0] == key)
                return std::strtod(r[1].c_str(), nullptr);
        return nan;
    };
    const double t0 = param("fluidize.time"), check = param("fluidize.check_time");
    if (std::isfinite(t0) && std::isfinite(check) && fs::exists(series)) {
        // Every window the series covers for the criterion (the windows are aligned on t0, so
        // a run's own series gives the same windows whatever its length); the table shows the
        // last twelve.
        const Fluidization all = fluidization(series.string(), t0, check, 100000);
        Fluidization fl = all;
        if (fl.windows.size() > 12)
            fl.windows.erase(fl.windows.begin(), fl.windows.end() - 12);
        // The criterion: the run's parameters; a run made before they existed gets the
        // defaults of the geldart-b-bubble scene (one window).
        SteadyCriterion crit;
        if (std::isfinite(param("fluidize.steady_dp")))
            crit.dp = param("fluidize.steady_dp");
        if (std::isfinite(param("fluidize.steady_height")))
            crit.height = param("fluidize.steady_height");
        const bool crit_given = std::isfinite(param("fluidize.steady_windows"));
        if (crit_given)
            crit.windows = static_cast<int>(param("fluidize.steady_windows"));
        const Steadiness st = steadiness(all.windows, crit);
        if (fl.found) {
            doc.push_back({Block::heading, "## Fluidized bed before the injection", "", {}});
            const std::string when = fl.reached ? "t0" : "the last window";
            std::string text =
                (fl.reached ? "At t0 = " + fmt(t0) + " s"
                            : "The run has not reached t0 = " + fmt(t0) +
                                  " s (it is still fluidizing, or stopped before the injection): "
                                  "at its last sample, t = " +
                                  fmt(fl.t_state, "%.4g") + " s") +
                ": dp " + fmt(fl.dp, "%.2f") + " Pa (W/A " +
                               fmt(fl.weight_per_area, "%.2f") + " Pa, dp / (W/A) " +
                               fmt(fl.dp / fl.weight_per_area, "%.4f") + "), bed height " +
                               fmt(1e3 * fl.height, "%.3f") + " mm.";
            if (fl.windows.empty() && !fl.reached) {
                text += " No window of fluidize.check_time = " + fmt(check) +
                        " s (ending at t0 - k check) lies within its series yet.";
                doc.push_back({Block::para, text, "", {}});
            } else if (fl.windows.empty()) {
                text += " This run's series starts at t = " + fmt(fl.t_first) +
                        " s, after t0 - fluidize.check_time: its bed was fluidized by the run "
                        "that made the checkpoint it started from (the cached fluidized bed or "
                        "a restart), whose log and report give the steadiness.";
                doc.push_back({Block::para, text, "", {}});
            } else {
                // A change of dp is NaN where dp at the window's start is below W/A / 2.
                auto dp_pct = [](double c) {
                    return std::isfinite(c) ? fmt(100 * c, "%+.2f") + " %"
                                            : std::string("n/a (dp at its start below W/A / 2)");
                };
                const auto& last = fl.windows.back();
                text += " Over the last window (" + fmt(last.t_begin, "%.4g") + " - " +
                        fmt(last.t_end, "%.4g") + " s): dp " + dp_pct(last.dp_change) +
                        ", bed height " +
                        fmt(100 * last.height_change, "%+.2f") +
                        " % (series.csv, the samples nearest each window's ends; the mean and "
                        "standard deviation of dp / (W/A) over the window's samples).";
                doc.push_back({Block::para, text, "", {}});
                // The criterion and the time it took (the issue: "state the criterion and the
                // time it took"), from every window of the series.
                std::string sc = "Steadiness criterion: dp within " + fmt(100 * crit.dp, "%.2f") +
                                 " % and bed height within " + fmt(100 * crit.height, "%.2f") +
                                 " % over each of " + std::to_string(crit.windows) +
                                 " consecutive window(s) of " + fmt(check) +
                                 " s (fluidize.steady_dp, fluidize.steady_height, "
                                 "fluidize.steady_windows" +
                                 (crit_given ? std::string(")")
                                             : std::string("; this run's params.toml predates "
                                                           "them: the defaults of one window)")) +
                                 ". ";
                const std::string to =
                    fl.reached ? std::string("t0") : fmt(all.windows.back().t_end, "%.4g") + " s";
                if (!std::isfinite(st.first))
                    sc += "**Not steady by it** in the " + std::to_string(all.windows.size()) +
                          " window(s) from t = " + fmt(all.windows.front().t_begin, "%.4g") +
                          " to " + to + ".";
                else if (st.at_t0)
                    sc += "**Steady by it at " + when + "**: first at t = " +
                          fmt(st.first, "%.4g") + " s, and without a break since t = " +
                          fmt(st.since, "%.4g") + " s.";
                else
                    sc += "**Not steady by it at " + when + "**: it held first at t = " +
                          fmt(st.first, "%.4g") + " s, but not over the last window(s).";
                doc.push_back({Block::para, sc, "", {}});
                std::vector<std::vector<std::string>> t{
                    {"window [s]", "dp / (W/A) at its end", "change of dp", "mean dp / (W/A)",
                     "std dp / (W/A)", "bed height at its end [mm]", "change of height",
                     "within the criterion"}};
                for (const auto& w : fl.windows)
                    t.push_back({fmt(w.t_begin, "%.4g") + " - " + fmt(w.t_end, "%.4g"),
                                 fmt(w.dp_ratio_end, "%.4f"), dp_pct(w.dp_change),
                                 fmt(w.dp_ratio_mean, "%.4f"), fmt(w.dp_ratio_std, "%.1e"),
                                 fmt(1e3 * w.height_end, "%.3f"),
                                 fmt(100 * w.height_change, "%+.2f") + " %",
                                 holds(w, crit) ? "yes" : "no"});
                doc.push_back({Block::table, "", "", t});
            }
        }
    }

    // Tracer budget of the whole domain from the run's probes (SPEC.md §4: injected, in the
    // bed, left through the outlet; they must add up).
    doc.push_back({Block::heading, "## Tracer budget", "", {}});
    const auto species = fs::exists(series) ? tracer_species(series.string())
                                            : std::vector<std::string>{};
    if (species.empty()) {
        doc.push_back({Block::para,
                       "No tracer budget: the run directory has no series.csv with the columns "
                       "<species>_injected [kg], <species>_inside [kg], <species>_out [kg] "
                       "(species::add_tracer_probes).",
                       "", {}});
    }
    for (const auto& sp : species) {
        const TracerBudgetRow b = tracer_budget(series.string(), sp);
        if (!b.found)
            continue;
        ++res.budgets;
        // Amounts in mol for the analysed tracer, whose molar mass the analysis recorded.
        const bool mol = species.size() == 1 && meta.tracer_molar_mass > 0;
        auto row = [&](const std::string& q, double kg) {
            std::vector<std::string> r{q, fmt(kg, "%.6e")};
            if (mol)
                r.push_back(fmt(kg / meta.tracer_molar_mass, "%.6e"));
            return r;
        };
        std::vector<std::vector<std::string>> t{{"quantity", "mass [kg]"}};
        if (mol)
            t[0].push_back("amount [mol]");
        t.push_back(row("initial, in the domain at t = " + fmt(b.t_first) + " s", b.initial));
        t.push_back(row("injected through the inlets", b.injected));
        t.push_back(row("in the domain at t = " + fmt(b.t_last) + " s", b.inside));
        t.push_back(row("left through the outlets", b.out));
        t.push_back(row("balance: initial + injected - inside - out", b.residual));
        auto ratio = [&](const std::string& q, double v) {
            std::vector<std::string> r{q, fmt(v, "%.3e")};
            if (mol)
                r.push_back("");
            return r;
        };
        t.push_back(ratio("balance / (initial + injected)", b.relative));
        if (std::isfinite(b.probe_relative))
            t.push_back(ratio("balance / (initial + injected), the run's own probe", b.probe_relative));
        doc.push_back({Block::para, "Tracer " + sp + " (series.csv, first and last sample):", "", {}});
        doc.push_back({Block::table, "", "", t});
        const Series sr = read_series(series);
        const int ct = sr.col("time"), ci = sr.col(sp + "_injected"), cn = sr.col(sp + "_inside"),
                  co = sr.col(sp + "_out");
        if (ct >= 0) {
            plot::Series a{"injected", {}, {}, "lines"}, n{"in the domain", {}, {}, "lines"},
                o{"left through the outlets", {}, {}, "lines"};
            for (const auto& r : sr.rows) {
                a.x.push_back(r[ct]);
                a.y.push_back(r[ci]);
                n.x.push_back(r[ct]);
                n.y.push_back(r[cn]);
                o.x.push_back(r[ct]);
                o.y.push_back(r[co]);
            }
            add_plot("budget_" + sp, {"Tracer budget, " + sp, "t [s]", "mass [kg]", {a, n, o}, false},
                     "tracer budget of " + sp + " over time");
        }
    }

    // Tracer bookkeeping over the analysed block.
    {
        plot::Spec sp{"Tracer in the analysed block", "t [s]", "tracer [mol]", {}, false};
        plot::Series a{"bed", {}, {}, "lines"}, b{"bed + freeboard", {}, {}, "lines"};
        for (const auto& s : rec.steps)
            if (!rec.thresholds.empty() && s.threshold == rec.thresholds.front()) {
                a.x.push_back(s.time);
                a.y.push_back(s.tracer_bed);
                b.x.push_back(s.time);
                b.y.push_back(s.tracer_all);
            }
        sp.series = {a, b};
        doc.push_back({Block::heading, "## Tracer in the analysed " +
                                           std::string(meta.planar() ? "plane" : "block"),
                       "", {}});
        doc.push_back({Block::para,
                       "Sum of 1000 C eps V over the cells the bubble analysis sees (" + meta.mode +
                           "): below the bed surface, and with the freeboard.",
                       "", {}});
        add_plot("tracer", sp, "tracer in the bed and in the whole block");
    }

    std::vector<std::vector<std::string>> ktable{
        {"threshold", "method", "K_be [1/s]", "/ simulated integral", "note"}};
    // The same table for scripts (kbe.csv), full precision, with the inputs of each row.
    std::ostringstream kcsv;
    kcsv << "threshold [-],method,k_be [1/s],ratio_to_integral [-],d_b [m],u_b [m/s],"
            "window_begin [s],window_end [s],window_samples,window_ended_by,integral_r2 [-]\n";
    auto full = [](double v) -> std::string { // shortest text that reads back to v; nan
        if (!std::isfinite(v))
            return "nan";
        char b[32];
        const auto r = std::to_chars(b, b + sizeof b, v);
        return std::string(b, r.ptr);
    };
    for (double thr_v : rec.thresholds) {
        const bool asked = track > 0 && std::any_of(rec.records.begin(), rec.records.end(), [&](const auto& r) {
            return r.id == track && r.threshold == thr_v;
        });
        const int id = track > 0 ? (asked ? track : 0) : main_track(rec.records, thr_v);
        const std::string tag = "eps > " + fmt(thr_v) + (track > 0 ? ", track " + std::to_string(track) : "");
        doc.push_back({Block::heading, (track > 0 ? "## Bubble track " + std::to_string(track) + ", "
                                                  : "## Main bubble, ") + tag, "", {}});
        if (id == 0) {
            doc.push_back({Block::para, track > 0 ? "Track " + std::to_string(track) +
                                                        " has no record at this threshold."
                                                  : "No bubble found at this threshold.",
                           "", {}});
            continue;
        }
        const TrackSeries s = track_series(rec.records, rec.steps, id, thr_v);
        const Window w = fit_window(s, meta.window);
        const auto fit = integral_fit(s, w, meta.planar() ? 2.0 : 3.0);
        const auto loc = local_kbe(s, w);
        const double change = content_change(s, w);
        const auto u = rise_velocity(s);
        // D_b and U_b for the correlations: means over the window, or over the whole track
        // when the window is empty (a bubble at the surface as soon as it detaches).
        Window avg = w;
        if (w.size() == 0) {
            avg.begin = 0;
            avg.end = s.size();
        }
        const double d_b = window_mean(s.d_b, avg), u_b = window_mean(u, avg);
        const std::string avg_over = w.size() ? "window" : "whole track (empty window)";
        std::map<std::string, int> ev;
        std::vector<const BubbleEvent*> mine;
        for (const auto& e : rec.events)
            if (e.threshold == thr_v) {
                ++ev[e.kind];
                if (e.id == id || e.other == id)
                    mine.push_back(&e);
            }
        // Every event while there are few; past that (a Geldart-B bubble takes in and sheds
        // voids hundreds of times) the others by time and the coalescences and splits as counts
        // with their first and last times: bubble_events.csv keeps them all.
        constexpr std::size_t listed_events = 12;
        struct Runs {
            int n = 0;
            double first = 0, last = 0; // [s]; events come in time order
        };
        std::string ev_text;
        std::map<std::string, Runs> merged;
        for (const BubbleEvent* e : mine) {
            const bool often = mine.size() > listed_events
                               && (e->kind == "coalesced" || e->kind == "split");
            if (!often) {
                ev_text += (ev_text.empty() ? "" : "; ") + e->kind + " at " + fmt(e->time) + " s";
                continue;
            }
            Runs& r = merged[e->kind];
            if (r.n++ == 0)
                r.first = e->time;
            r.last = e->time;
        }
        for (const auto& [kind, r] : merged)
            ev_text += (ev_text.empty() ? "" : "; ") + kind + " " + std::to_string(r.n) +
                       " times, " + fmt(r.first) + " .. " + fmt(r.last) + " s";
        if (!merged.empty())
            ev_text += " (each in bubble_events.csv)";
        std::string counts;
        for (const auto& [k, n] : ev)
            counts += (counts.empty() ? "" : ", ") + k + " " + std::to_string(n);
        doc.push_back({Block::table, "", "",
                       {{"quantity", "value"},
                        {"track id / samples", std::to_string(id) + " / " + std::to_string(s.size())},
                        {"events of this bubble", ev_text.empty() ? "none" : ev_text},
                        {"all events", counts.empty() ? "none" : counts},
                        {"window [s]", fmt(fit.t_begin) + " .. " + fmt(fit.t_end) + " (" +
                                           std::to_string(w.size()) + " samples, ended by " +
                                           w.ended_by + ")"},
                        {"mean D_b over the " + avg_over + " [m]", fmt(d_b)},
                        {"mean U_b over the " + avg_over + " [m/s]", fmt(u_b)},
                        {"integral fit R^2", fmt(fit.r2)},
                        {"d(C_b V_b)/dt over the window [mol/s]", split_text(loc)},
                        {"tracer content, change over the window", std::isfinite(change)
                                                                       ? fmt(100 * change, "%+.1f") + " %"
                                                                       : std::string("-")}}});
        if (change > content_rise_note)
            doc.push_back({Block::para,
                           "Over this window the bubble's tracer content rises by " +
                               fmt(100 * change, "%.1f") +
                               " %: it is still taking in tracer (merging voids, the end of the "
                               "injection). Both K_be methods assume that the content changes by "
                               "exchange alone, so over this window they measure the end of the "
                               "bubble's formation, not its exchange (a low or negative integral "
                               "K_be). Later windows are in `bubbles.csv`; the window rule is in "
                               "bubble_analysis.toml.",
                           "", {}});

        plot::Spec pd{"Bubble diameter, " + tag, "t [s]", "D_b [m]", {{"D_b", s.t, s.d_b}}, false};
        add_plot("d_b_" + fmt(thr_v), pd, "D_b(t), " + tag);
        plot::Spec pc{"Concentrations, " + tag, "t [s]", "C [mol/L]", {}, false};
        pc.series.push_back({"C_b", s.t, s.c_b});
        pc.series.push_back({"spatial std-dev of C in the bubble", s.t, s.c_b_std});
        pc.series.push_back({"C_e (bulk)", s.t, s.c_e});
        for (std::size_t c = 0; c < s.c_cloud.size() && c < rec.cloud_fractions.size(); ++c)
            pc.series.push_back({"C_cloud " + fmt(100 * rec.cloud_fractions[c]) + " %", s.t, s.c_cloud[c]});
        add_plot("conc_" + fmt(thr_v), pc, "C_b(t), C_e(t) and clouds, " + tag);
        if (w.size() >= 3) {
            plot::Series pts{"ln[C_b D_b^2 / (C_b(0) D_b(0)^2)]", {}, {}, "points"};
            plot::Series line{"fit, K_be = " + fmt(fit.k_be) + " 1/s", {}, {}, "lines"};
            const double e = meta.planar() ? 2.0 : 3.0;
            const double ref = std::log(s.c_b[w.begin]) + e * std::log(s.d_b[w.begin]);
            for (std::size_t i = w.begin; i < w.end; ++i) {
                const double t = s.t[i] - s.t[w.begin];
                pts.x.push_back(t);
                pts.y.push_back(std::log(s.c_b[i]) + e * std::log(s.d_b[i]) - ref);
                line.x.push_back(t);
                line.y.push_back(fit.intercept - fit.k_be * t);
            }
            add_plot("kbe_fit_" + fmt(thr_v),
                     {"Integral K_be fit, " + tag, "t - t_0 [s]", "ln ratio [-]", {pts, line}, false},
                     "integral K_be fit, " + tag);
        }
        if (!loc.t.empty()) {
            plot::Spec pk{"Local K_be, " + tag, "t [s]", "K_be [1/s]", {{"bulk C_e", loc.t, loc.k_bulk}}, false};
            for (std::size_t c = 0; c < loc.k_cloud.size() && c < rec.cloud_fractions.size(); ++c)
                pk.series.push_back({"cloud " + fmt(100 * rec.cloud_fractions[c]) + " %", loc.t, loc.k_cloud[c]});
            add_plot("kbe_local_" + fmt(thr_v), pk, "local K_be(t), " + tag);
            plot::Spec ps{"d(C_b V_b)/dt split, " + tag, "t [s]", "[mol/s]",
                          {{"d(C_b V_b)/dt", loc.t, loc.dn_dt}, {"V_b dC_b/dt", loc.t, loc.v_dc_dt},
                           {"C_b dV_b/dt", loc.t, loc.c_dv_dt}}, false};
            add_plot("split_" + fmt(thr_v), ps, "concentration and volume parts, " + tag);
        }

        // The table: simulated beside every correlation at the window's D_b and U_b.
        const double ref = fit.k_be;
        auto row = [&](const std::string& m, double k, const std::string& note) {
            ktable.push_back({fmt(thr_v), m, fmt(k), fmt(k / ref, "%.3f"), note});
            kcsv << full(thr_v) << ",\"" << m << "\"," << full(k) << ',' << full(k / ref) << ','
                 << full(d_b) << ',' << full(u_b) << ',' << full(fit.t_begin) << ','
                 << full(fit.t_end) << ',' << w.size() << ',' << w.ended_by << ','
                 << full(fit.r2) << '\n';
        };
        row("simulated, integral fit", fit.k_be, "R^2 = " + fmt(fit.r2));
        row("simulated, local vs bulk C_e", loc.mean_bulk, "window average");
        for (std::size_t c = 0; c < loc.mean_cloud.size() && c < rec.cloud_fractions.size(); ++c)
            row("simulated, local vs cloud " + fmt(100 * rec.cloud_fractions[c]) + " %",
                loc.mean_cloud[c], "window average");
        correlation::MassTransferInputs in{d_b, meta.diffusivity, meta.u_mf, u_b, meta.eps_mf,
                                           meta.wake_fraction, meta.gravity};
        const auto dh2 = correlation::davidson_harrison_1963_2d(in);
        const auto dh3 = correlation::davidson_harrison_1963_3d(in);
        const auto kl = correlation::kunii_levenspiel_1991(in);
        row("Davidson & Harrison 2-D", dh2.total,
            "convective " + fmt(dh2.convective) + ", diffusive " + fmt(dh2.diffusive));
        row("Davidson & Harrison 3-D", dh3.total,
            "convective " + fmt(dh3.convective) + ", diffusive " + fmt(dh3.diffusive));
        row("Kunii & Levenspiel K_be", kl.k_be, "K_bc " + fmt(kl.k_bc) + ", K_ce " + fmt(kl.k_ce));
        row("Chiba & Kobayashi 2-D (c = 4.52)",
            correlation::chiba_kobayashi_1970(in, correlation::chiba_kobayashi_c_2d), "");
        row("Chiba & Kobayashi 3-D (c = 6.78)",
            correlation::chiba_kobayashi_1970(in, correlation::chiba_kobayashi_c_3d), "");
    }
    doc.push_back({Block::heading, "## K_be: simulation and correlations", "", {}});
    doc.push_back({Block::para,
                   "Correlations evaluated at the mean D_b and the mean centred rise velocity U_b "
                   "of the main bubble over the fit window (over its whole track when the window "
                   "is empty, as stated with each bubble above), with U_mf, D, eps_mf and f_w "
                   "above.",
                   "", {}});
    doc.push_back({Block::table, "", "", ktable});
    doc.push_back({Block::para, "The same table with full precision and the inputs of each row: "
                                "kbe.csv.", "", {}});
    const std::string suffix = track > 0 ? "-track" + std::to_string(track) : "";
    std::ofstream(dir / ("kbe" + suffix + ".csv")) << kcsv.str();

    res.markdown = (dir / ("report" + suffix + ".md")).string();
    res.html = (dir / ("report" + suffix + ".html")).string();
    std::ofstream(res.markdown) << render_md(doc);
    std::ofstream(res.html) << render_html(doc, "fluidbed report: " + scenario);
    return res;
}

} // namespace fb::cli
