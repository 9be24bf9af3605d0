#include "systems/bubbles/analysis.hpp"

#include "engine/errors.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace fb::bubbles {

BubbleAnalyser::BubbleAnalyser(AnalysisSettings s) : s_(std::move(s)) {
    if (s_.thresholds.empty())
        throw ConfigError("bubbles.thresholds", "[]", "at least one threshold in (0, 1)");
    if (s_.snapshot_every < 0)
        throw ConfigError("bubbles.snapshot_every", std::to_string(s_.snapshot_every), ">= 0");
    std::sort(s_.snapshot_times.begin(), s_.snapshot_times.end());
}

bool BubbleAnalyser::snapshot_due(double time, const BubbleTrackState& st) const {
    if (s_.snapshot_times.empty())
        return s_.snapshot_every > 0 && st.snapshot_calls % s_.snapshot_every == 0;
    // A listed time in (last analysis, this one]: this is the first analysis at or after it.
    const double last = std::isfinite(st.last_time) ? st.last_time : -std::numeric_limits<double>::infinity();
    for (double t : s_.snapshot_times)
        if (t > last && t <= time)
            return true;
    return false;
}

void BubbleAnalyser::analyse(const CellBlock& block, double time, BubbleRecords& out,
                             BubbleTrackState& st) const {
    out.thresholds = s_.thresholds;
    out.cloud_fractions = s_.label.cloud_fractions;
    // A state of another threshold count (a restart with other settings) starts fresh tracks
    // for the thresholds it did not have.
    st.trackers.resize(s_.thresholds.size());
    const double cell = std::max(block.h[0], block.h[2]);
    std::vector<int> first_label;
    for (std::size_t t = 0; t < s_.thresholds.size(); ++t) {
        LabelOptions opt = s_.label;
        opt.threshold = s_.thresholds[t];
        Labelling L = label_bubbles(block, opt, time);
        track(st.trackers[t], s_.gate_cells, time, cell, L.label, L.bubbles, out.events);
        out.records.insert(out.records.end(), L.bubbles.begin(), L.bubbles.end());
        out.steps.push_back(L.summary);
        if (t == 0)
            first_label = std::move(L.label);
    }
    const bool eligible =
        block.planar() &&
        (!s_.snapshot_needs_tracer ||
         std::any_of(block.conc.begin(), block.conc.end(), [](double c) { return c > 0; }));
    const bool keep = eligible && snapshot_due(time, st) &&
                      static_cast<int>(out.snapshots.size()) < s_.max_snapshots;
    if (keep) {
        Snapshot sn;
        sn.time = time;
        sn.nx = block.n[0];
        sn.nz = block.n[2];
        sn.hx = block.h[0];
        sn.hz = block.h[2];
        sn.eps = block.eps;
        sn.conc = block.conc;
        sn.label = std::move(first_label);
        out.snapshots.push_back(std::move(sn));
    }
    ++st.calls;
    if (eligible)
        ++st.snapshot_calls;
    st.last_time = time;
}

} // namespace fb::bubbles
