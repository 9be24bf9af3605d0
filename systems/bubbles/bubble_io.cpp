#include "systems/bubbles/bubble_io.hpp"

#include "engine/io/png.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace fb::bubbles {

namespace fs = std::filesystem;

namespace {
std::string num(double v) {
    char buf[32];
    auto r = std::to_chars(buf, buf + sizeof buf, v);
    return {buf, r.ptr};
}

std::string list(const std::vector<double>& v) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i)
        s += (i ? ", " : "") + num(v[i]);
    return s + "]";
}

std::vector<double> parse_list(std::string s) {
    std::vector<double> v;
    for (char& c : s)
        if (c == '[' || c == ']' || c == ',')
            c = ' ';
    std::istringstream in(s);
    std::string tok;
    while (in >> tok)
        v.push_back(std::strtod(tok.c_str(), nullptr));
    return v;
}

std::string trim(const std::string& s) {
    const auto b = s.find_first_not_of(" \t\r\"");
    const auto e = s.find_last_not_of(" \t\r\"");
    return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

std::ofstream open_out(const fs::path& p) {
    std::ofstream o(p);
    if (!o)
        throw std::runtime_error("cannot write '" + p.string() + "'");
    return o;
}

// A CSV read into columns by header name (the part before " [unit]").
struct Table {
    std::vector<std::string> names;
    std::vector<std::vector<std::string>> rows;

    [[nodiscard]] int col(const std::string& name) const {
        for (std::size_t i = 0; i < names.size(); ++i)
            if (names[i] == name)
                return static_cast<int>(i);
        return -1;
    }
};

std::vector<std::string> split(const std::string& line) {
    std::vector<std::string> out;
    std::string cur;
    for (char c : line) {
        if (c == ',') {
            out.push_back(cur);
            cur.clear();
        } else if (c != '\r') {
            cur += c;
        }
    }
    out.push_back(cur);
    return out;
}

Table read_table(const fs::path& p) {
    std::ifstream in(p);
    if (!in)
        throw std::runtime_error("cannot read '" + p.string() + "'");
    Table t;
    std::string line;
    if (!std::getline(in, line))
        return t;
    for (auto& h : split(line))
        t.names.push_back(trim(h.substr(0, h.find(" ["))));
    while (std::getline(in, line))
        if (!line.empty())
            t.rows.push_back(split(line));
    return t;
}

double get(const Table& t, const std::vector<std::string>& row, const std::string& name) {
    const int c = t.col(name);
    if (c < 0 || c >= static_cast<int>(row.size()))
        return nan;
    return std::strtod(row[c].c_str(), nullptr);
}

std::string pct(double f) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", 100 * f);
    return b;
}
} // namespace

void write_meta(const std::string& path, const AnalysisMeta& m) {
    auto o = open_out(path);
    o << "# bubble analysis settings (SI units), read by `fluidbed report`\n"
      << "mode = \"" << m.mode << "\"\n"
      << "u_mf = " << num(m.u_mf) << "  # [m/s]\n"
      << "diffusivity = " << num(m.diffusivity) << "  # [m^2/s]\n"
      << "eps_mf = " << num(m.eps_mf) << "\n"
      << "wake_fraction = " << num(m.wake_fraction) << "\n"
      << "gravity = " << num(m.gravity) << "  # [m/s^2]\n"
      << "tracer_molar_mass = " << num(m.tracer_molar_mass) << "  # [kg/mol]\n"
      << "interval = " << num(m.interval) << "  # [s]\n"
      << "top_fraction = " << num(m.window.top_fraction) << "\n"
      << "fall_fraction = " << num(m.window.fall_fraction) << "\n"
      << "shrink_samples = " << m.window.shrink_samples << "\n"
      << "thresholds = " << list(m.thresholds) << "\n"
      << "cloud_fractions = " << list(m.cloud_fractions) << "\n";
}

AnalysisMeta read_meta(const std::string& path) {
    std::ifstream in(path);
    if (!in)
        throw std::runtime_error("cannot read '" + path + "'");
    AnalysisMeta m;
    std::string line;
    while (std::getline(in, line)) {
        line = line.substr(0, line.find('#'));
        const auto eq = line.find('=');
        if (eq == std::string::npos)
            continue;
        const std::string k = trim(line.substr(0, eq)), v = trim(line.substr(eq + 1));
        const double d = std::strtod(v.c_str(), nullptr);
        if (k == "mode") m.mode = v;
        else if (k == "u_mf") m.u_mf = d;
        else if (k == "diffusivity") m.diffusivity = d;
        else if (k == "eps_mf") m.eps_mf = d;
        else if (k == "wake_fraction") m.wake_fraction = d;
        else if (k == "gravity") m.gravity = d;
        else if (k == "tracer_molar_mass") m.tracer_molar_mass = d;
        else if (k == "interval") m.interval = d;
        else if (k == "top_fraction") m.window.top_fraction = d;
        else if (k == "fall_fraction") m.window.fall_fraction = d;
        else if (k == "shrink_samples") m.window.shrink_samples = static_cast<int>(d);
        else if (k == "thresholds") m.thresholds = parse_list(v);
        else if (k == "cloud_fractions") m.cloud_fractions = parse_list(v);
    }
    return m;
}

void write_bubble_csvs(const std::string& dir, const BubbleRecords& r) {
    const fs::path d = dir;
    {
        auto o = open_out(d / "bubbles.csv");
        o << "time [s],threshold [-],id,label,cells,area [m^2],volume [m^3],gas_volume [m^3],"
             "d_b [m],x [m],y [m],z [m],width [m],height [m],z_bottom [m],z_top [m],"
             "aspect_moments [-],aspect_extent [-],content [mol],c_b [mol/L],c_b_std [mol/L],"
             "u_b [m/s],attached,at_surface";
        for (double f : r.cloud_fractions)
            o << ",c_cloud_" << pct(f) << " [mol/L],cloud_cells_" << pct(f);
        o << '\n';
        for (const auto& b : r.records) {
            o << num(b.time) << ',' << num(b.threshold) << ',' << b.id << ',' << b.label << ','
              << b.cells;
            for (double v : {b.area, b.volume, b.gas_volume, b.d_b, b.x, b.y, b.z, b.width,
                             b.height, b.z_bottom, b.z_top, b.aspect_moments, b.aspect_extent,
                             b.content, b.c_b, b.c_b_std, b.u_b})
                o << ',' << num(v);
            o << ',' << int(b.attached) << ',' << int(b.at_surface);
            for (std::size_t c = 0; c < r.cloud_fractions.size(); ++c)
                o << ',' << num(c < b.c_cloud.size() ? b.c_cloud[c] : nan) << ','
                  << (c < b.cloud_cells.size() ? b.cloud_cells[c] : 0);
            o << '\n';
        }
    }
    {
        auto o = open_out(d / "bubble_steps.csv");
        o << "time [s],threshold [-],bed_height [m],bubbles,c_e [mol/L],tracer_bed [mol],"
             "tracer_all [mol]\n";
        for (const auto& s : r.steps)
            o << num(s.time) << ',' << num(s.threshold) << ',' << num(s.bed_height) << ','
              << s.bubbles << ',' << num(s.c_e) << ',' << num(s.tracer_bed) << ','
              << num(s.tracer_all) << '\n';
    }
    {
        auto o = open_out(d / "bubble_events.csv");
        o << "time [s],threshold [-],kind,id,other\n";
        for (const auto& e : r.events)
            o << num(e.time) << ',' << num(e.threshold) << ',' << e.kind << ',' << e.id << ','
              << e.other << '\n';
    }
}

BubbleRecords read_bubble_csvs(const std::string& dir) {
    const fs::path d = dir;
    BubbleRecords r;
    const Table b = read_table(d / "bubbles.csv");
    for (const auto& n : b.names)
        if (n.rfind("c_cloud_", 0) == 0)
            r.cloud_fractions.push_back(std::strtod(n.c_str() + 8, nullptr) / 100);
    for (const auto& row : b.rows) {
        BubbleRecord x;
        x.time = get(b, row, "time");
        x.threshold = get(b, row, "threshold");
        x.id = static_cast<int>(get(b, row, "id"));
        x.label = static_cast<int>(get(b, row, "label"));
        x.cells = static_cast<int>(get(b, row, "cells"));
        x.area = get(b, row, "area");
        x.volume = get(b, row, "volume");
        x.gas_volume = get(b, row, "gas_volume");
        x.d_b = get(b, row, "d_b");
        x.x = get(b, row, "x");
        x.y = get(b, row, "y");
        x.z = get(b, row, "z");
        x.width = get(b, row, "width");
        x.height = get(b, row, "height");
        x.z_bottom = get(b, row, "z_bottom");
        x.z_top = get(b, row, "z_top");
        x.aspect_moments = get(b, row, "aspect_moments");
        x.aspect_extent = get(b, row, "aspect_extent");
        x.content = get(b, row, "content");
        x.c_b = get(b, row, "c_b");
        x.c_b_std = get(b, row, "c_b_std");
        x.u_b = get(b, row, "u_b");
        x.attached = get(b, row, "attached") != 0;
        x.at_surface = get(b, row, "at_surface") != 0;
        for (double f : r.cloud_fractions) {
            x.c_cloud.push_back(get(b, row, "c_cloud_" + pct(f)));
            x.cloud_cells.push_back(static_cast<int>(get(b, row, "cloud_cells_" + pct(f))));
        }
        if (std::find(r.thresholds.begin(), r.thresholds.end(), x.threshold) == r.thresholds.end())
            r.thresholds.push_back(x.threshold);
        r.records.push_back(std::move(x));
    }
    const Table s = read_table(d / "bubble_steps.csv");
    for (const auto& row : s.rows) {
        StepSummary x;
        x.time = get(s, row, "time");
        x.threshold = get(s, row, "threshold");
        x.bed_height = get(s, row, "bed_height");
        x.bubbles = static_cast<int>(get(s, row, "bubbles"));
        x.c_e = get(s, row, "c_e");
        x.tracer_bed = get(s, row, "tracer_bed");
        x.tracer_all = get(s, row, "tracer_all");
        if (std::find(r.thresholds.begin(), r.thresholds.end(), x.threshold) == r.thresholds.end())
            r.thresholds.push_back(x.threshold);
        r.steps.push_back(x);
    }
    if (fs::exists(d / "bubble_events.csv")) {
        const Table e = read_table(d / "bubble_events.csv");
        const int kc = e.col("kind");
        for (const auto& row : e.rows) {
            BubbleEvent x;
            x.time = get(e, row, "time");
            x.threshold = get(e, row, "threshold");
            x.kind = kc >= 0 && kc < static_cast<int>(row.size()) ? row[kc] : "";
            x.id = static_cast<int>(get(e, row, "id"));
            x.other = static_cast<int>(get(e, row, "other"));
            r.events.push_back(std::move(x));
        }
    }
    return r;
}

std::vector<std::string> write_snapshot_pngs(const std::string& dir, const BubbleRecords& r,
                                             int scale) {
    std::vector<std::string> out;
    if (r.snapshots.empty())
        return out;
    fs::create_directories(fs::path(dir) / "pictures");
    // One concentration scale for every picture of the run, so that the pictures compare.
    double cmax = 0;
    for (const auto& s : r.snapshots)
        for (double c : s.conc)
            cmax = std::max(cmax, c);
    if (!(cmax > 0))
        cmax = 1;
    const png::Rgb white{255, 255, 255}, black{0, 0, 0};
    for (const auto& s : r.snapshots) {
        char stem[64];
        std::snprintf(stem, sizeof stem, "%09.4f", s.time * 1000); // [ms], sorts by name
        const std::string e = std::string("pictures/eps_") + stem + "ms.png";
        const std::string c = std::string("pictures/conc_") + stem + "ms.png";
        auto ie = png::render_field(s.nx, s.nz, s.eps.data(), 0.35, 1.0, png::ColourMap::viridis, scale);
        png::draw_outline(ie, s.nx, s.nz, s.label.data(), scale, white);
        png::write_png((fs::path(dir) / e).string(), ie);
        auto ic = png::render_field(s.nx, s.nz, s.conc.data(), 0.0, cmax, png::ColourMap::jet, scale);
        png::draw_outline(ic, s.nx, s.nz, s.label.data(), scale, black);
        png::write_png((fs::path(dir) / c).string(), ic);
        out.push_back(e);
        out.push_back(c);
    }
    return out;
}

void write_bubble_outputs(const std::string& dir, const BubbleRecords& r, const AnalysisMeta& m) {
    fs::create_directories(dir);
    write_bubble_csvs(dir, r);
    write_meta((fs::path(dir) / "bubble_analysis.toml").string(), m);
    write_snapshot_pngs(dir, r);
}

} // namespace fb::bubbles
