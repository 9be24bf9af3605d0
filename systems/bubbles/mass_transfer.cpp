#include "systems/bubbles/mass_transfer.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace fb::bubbles {

TrackSeries track_series(const std::vector<BubbleRecord>& records,
                         const std::vector<StepSummary>& steps, int id, double threshold) {
    TrackSeries s;
    s.id = id;
    s.threshold = threshold;
    std::map<double, const StepSummary*> at;
    for (const auto& st : steps)
        if (st.threshold == threshold)
            at[st.time] = &st;
    std::vector<const BubbleRecord*> r;
    for (const auto& b : records)
        if (b.id == id && b.threshold == threshold)
            r.push_back(&b);
    std::stable_sort(r.begin(), r.end(),
                     [](const BubbleRecord* a, const BubbleRecord* b) { return a->time < b->time; });
    const std::size_t nc = r.empty() ? 0 : r.front()->c_cloud.size();
    s.c_cloud.assign(nc, {});
    for (const BubbleRecord* b : r) {
        s.t.push_back(b->time);
        s.d_b.push_back(b->d_b);
        s.c_b.push_back(b->c_b);
        s.c_b_std.push_back(b->c_b_std);
        s.gas_volume.push_back(b->gas_volume);
        s.content.push_back(b->content);
        s.z.push_back(b->z);
        s.z_top.push_back(b->z_top);
        s.u_b.push_back(b->u_b);
        s.attached.push_back(b->attached);
        s.at_surface.push_back(b->at_surface);
        const auto it = at.find(b->time);
        s.c_e.push_back(it != at.end() ? it->second->c_e : nan);
        s.bed_height.push_back(it != at.end() ? it->second->bed_height : nan);
        for (std::size_t c = 0; c < nc; ++c)
            s.c_cloud[c].push_back(c < b->c_cloud.size() ? b->c_cloud[c] : nan);
    }
    return s;
}

int main_track(const std::vector<BubbleRecord>& records, double threshold,
               double tracer_fraction) {
    double c_max = 0;
    for (const auto& b : records)
        if (b.threshold == threshold && std::isfinite(b.c_b))
            c_max = std::max(c_max, b.c_b);
    const double c_min = c_max > 0 ? tracer_fraction * c_max : -1.0; // -1: every record counts
    std::map<int, int> count;
    for (const auto& b : records)
        if (b.threshold == threshold && b.id > 0 && b.c_b >= c_min)
            ++count[b.id];
    int best = 0, n = 0;
    for (const auto& [id, c] : count)
        if (c > n) {
            best = id;
            n = c;
        }
    return best;
}

std::vector<double> rise_velocity(const TrackSeries& s) {
    const std::size_t n = s.size();
    std::vector<double> u(n, nan);
    if (n < 2)
        return u;
    for (std::size_t i = 0; i < n; ++i) {
        const std::size_t a = i == 0 ? 0 : i - 1, b = i + 1 == n ? n - 1 : i + 1;
        u[i] = (s.z[b] - s.z[a]) / (s.t[b] - s.t[a]);
    }
    return u;
}

namespace {
// D_b stays below fall_fraction of its running maximum for rule.shrink_samples outputs from i
// (or to the end of the track, if it ends sooner).
bool shrinks_from(const TrackSeries& s, std::size_t i, double d_max, const WindowRule& rule) {
    const std::size_t last = std::min(s.size(), i + static_cast<std::size_t>(std::max(1, rule.shrink_samples)));
    for (std::size_t j = i; j < last; ++j) {
        d_max = std::max(d_max, s.d_b[j]);
        if (!(s.d_b[j] < rule.fall_fraction * d_max))
            return false;
    }
    return true;
}
} // namespace

Window fit_window(const TrackSeries& s, const WindowRule& rule) {
    Window w;
    const std::size_t n = s.size();
    for (std::size_t i = 0; i < n; ++i)
        if (s.attached[i])
            w.begin = i + 1;
    w.end = n;
    w.ended_by = "track end";
    double d_max = 0;
    for (std::size_t i = w.begin; i < n; ++i) {
        d_max = std::max(d_max, s.d_b[i]);
        const char* why = nullptr;
        if (s.at_surface[i])
            why = "surface";
        else if (std::isfinite(s.bed_height[i]) && s.z_top[i] >= rule.top_fraction * s.bed_height[i])
            why = "top";
        else if (s.d_b[i] < rule.fall_fraction * d_max && shrinks_from(s, i, d_max, rule))
            why = "shrink";
        if (why) {
            w.end = i;
            w.ended_by = why;
            break;
        }
    }
    return w;
}

double content_change(const TrackSeries& s, const Window& w) {
    if (w.size() < 2 || !(s.content[w.begin] > 0))
        return nan;
    return (s.content[w.end - 1] - s.content[w.begin]) / s.content[w.begin];
}

IntegralFit integral_fit(const TrackSeries& s, const Window& w, double exponent) {
    IntegralFit f;
    f.points = static_cast<int>(w.size());
    if (w.size() < 3)
        return f;
    const std::size_t b = w.begin;
    const double ref = std::log(s.c_b[b]) + exponent * std::log(s.d_b[b]);
    double st = 0, sy = 0;
    std::vector<double> t, y;
    for (std::size_t i = b; i < w.end; ++i) {
        t.push_back(s.t[i] - s.t[b]);
        y.push_back(std::log(s.c_b[i]) + exponent * std::log(s.d_b[i]) - ref);
        st += t.back();
        sy += y.back();
    }
    const double m = double(t.size()), tm = st / m, ym = sy / m;
    double stt = 0, sty = 0, syy = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
        stt += (t[i] - tm) * (t[i] - tm);
        sty += (t[i] - tm) * (y[i] - ym);
        syy += (y[i] - ym) * (y[i] - ym);
    }
    const double slope = sty / stt;
    f.k_be = -slope;
    f.intercept = ym - slope * tm;
    double ss_res = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
        const double r = y[i] - (f.intercept + slope * t[i]);
        ss_res += r * r;
    }
    f.r2 = syy > 0 ? 1 - ss_res / syy : 1.0;
    f.t_begin = s.t[b];
    f.t_end = s.t[w.end - 1];
    return f;
}

LocalKbe local_kbe(const TrackSeries& s, const Window& w) {
    LocalKbe L;
    const std::size_t n = s.size(), nc = s.c_cloud.size();
    L.k_cloud.assign(nc, {});
    L.mean_cloud.assign(nc, nan);
    std::vector<double> wsum(nc + 1, 0), ksum(nc + 1, 0);
    for (std::size_t i = 1; i + 1 < n; ++i) {
        const double dt = s.t[i + 1] - s.t[i - 1];
        const double dn = (s.content[i + 1] - s.content[i - 1]) / dt;
        const double vg = s.gas_volume[i], cb = s.c_b[i];
        L.t.push_back(s.t[i]);
        L.dn_dt.push_back(dn);
        L.v_dc_dt.push_back(1000.0 * vg * (s.c_b[i + 1] - s.c_b[i - 1]) / dt);
        L.c_dv_dt.push_back(1000.0 * cb * (s.gas_volume[i + 1] - s.gas_volume[i - 1]) / dt);
        const bool in = i >= w.begin && i < w.end;
        L.in_window.push_back(in);
        auto k_against = [&](double ce) { return -dn / (1000.0 * (cb - ce) * vg); };
        const double kb = k_against(s.c_e[i]);
        L.k_bulk.push_back(kb);
        if (in && std::isfinite(kb)) {
            ksum[0] += kb * dt / 2;
            wsum[0] += dt / 2;
        }
        for (std::size_t c = 0; c < nc; ++c) {
            const double kc = k_against(s.c_cloud[c][i]);
            L.k_cloud[c].push_back(kc);
            if (in && std::isfinite(kc)) {
                ksum[c + 1] += kc * dt / 2;
                wsum[c + 1] += dt / 2;
            }
        }
    }
    if (wsum[0] > 0)
        L.mean_bulk = ksum[0] / wsum[0];
    for (std::size_t c = 0; c < nc; ++c)
        if (wsum[c + 1] > 0)
            L.mean_cloud[c] = ksum[c + 1] / wsum[c + 1];
    return L;
}

} // namespace fb::bubbles
