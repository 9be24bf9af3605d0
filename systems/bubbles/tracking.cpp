#include "systems/bubbles/tracking.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

namespace fb::bubbles {

void track(TrackerState& st, double gate_cells, double time, double cell_size,
           const std::vector<int>& label, std::vector<BubbleRecord>& now,
           std::vector<BubbleEvent>& events) {
    const double thr = now.empty() ? (st.prev.empty() ? 0.0 : st.prev.front().threshold)
                                   : now.front().threshold;
    auto event = [&](const char* kind, int id, int other) {
        events.push_back(BubbleEvent{time, thr, kind, id, other});
    };
    if (!st.has_prev || st.prev_label.size() != label.size()) {
        for (auto& b : now) {
            b.id = st.next_id++;
            event("formed", b.id, 0);
        }
    } else {
        const std::size_t np = st.prev.size(), nn = now.size();
        // overlap[(old, new)] in cells; std::map keeps a fixed iteration order.
        std::map<std::pair<int, int>, int> overlap;
        for (std::size_t c = 0; c < label.size(); ++c)
            if (st.prev_label[c] > 0 && label[c] > 0)
                ++overlap[{st.prev_label[c] - 1, label[c] - 1}];
        std::vector<int> heir(np, -1), heir_ov(np, 0);
        std::vector<char> has_pred(nn, 0);
        for (const auto& [ij, ov] : overlap) {
            has_pred[ij.second] = 1;
            if (ov > heir_ov[ij.first]) { // ties: the lower new label, met first
                heir_ov[ij.first] = ov;
                heir[ij.first] = ij.second;
            }
        }
        std::vector<int> from(nn, -1); // old index whose id a new bubble takes
        for (std::size_t i = 0; i < np; ++i) {
            const int j = heir[i];
            if (j < 0)
                continue;
            const int f = from[j];
            if (f < 0 || heir_ov[i] > heir_ov[f] ||
                (heir_ov[i] == heir_ov[f] && st.prev[i].cells > st.prev[f].cells))
                from[j] = static_cast<int>(i);
        }
        std::vector<char> continued(np, 0);
        for (std::size_t j = 0; j < nn; ++j)
            if (from[j] >= 0)
                continued[from[j]] = 1;
        // Nearest-centroid fallback for new bubbles with no overlap at all.
        const double dt = time - st.prev_time;
        for (std::size_t j = 0; j < nn; ++j) {
            if (from[j] >= 0 || has_pred[j])
                continue;
            int best = -1;
            double best_d = 0;
            for (std::size_t i = 0; i < np; ++i) {
                if (continued[i] || heir[i] >= 0)
                    continue;
                const double u = std::isfinite(st.prev[i].u_b) ? st.prev[i].u_b : 0.0;
                const double dx = now[j].x - st.prev[i].x, dz = now[j].z - (st.prev[i].z + u * dt);
                const double d = std::hypot(dx, dz);
                const double gate = std::max(gate_cells * cell_size, 0.5 * st.prev[i].d_b);
                if (d <= gate && (best < 0 || d < best_d)) {
                    best = static_cast<int>(i);
                    best_d = d;
                }
            }
            if (best >= 0) {
                from[j] = best;
                continued[best] = 1;
            }
        }
        for (std::size_t j = 0; j < nn; ++j) {
            if (from[j] >= 0) {
                const BubbleRecord& p = st.prev[from[j]];
                now[j].id = p.id;
                now[j].u_b = dt > 0 ? (now[j].z - p.z) / dt : nan;
                if (p.attached && !now[j].attached)
                    event("detached", p.id, 0);
            } else {
                now[j].id = st.next_id++;
                if (has_pred[j]) {
                    // Parent: the old bubble this one overlaps most.
                    int parent = -1, pov = 0;
                    for (const auto& [ij, ov] : overlap)
                        if (ij.second == static_cast<int>(j) && ov > pov) {
                            pov = ov;
                            parent = ij.first;
                        }
                    event("split", now[j].id, st.prev[parent].id);
                } else {
                    event("formed", now[j].id, 0);
                }
            }
        }
        for (std::size_t i = 0; i < np; ++i) {
            if (continued[i])
                continue;
            if (heir[i] >= 0)
                event("coalesced", st.prev[i].id, now[heir[i]].id);
            else
                event(st.prev[i].at_surface ? "erupted" : "vanished", st.prev[i].id, 0);
        }
    }
    st.has_prev = true;
    st.prev_time = time;
    st.prev_label = label;
    st.prev = now;
}

} // namespace fb::bubbles
