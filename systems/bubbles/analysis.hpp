#pragma once
// One output interval of the bubble analysis: label the block at every threshold, track each
// threshold's bubbles from the previous interval, append records, summaries, events and a
// snapshot for the pictures. Serial and in index order, so the result does not depend on the
// thread count.
//
// Snapshots: at the first analysis at or after each of `snapshot_times` when that list is given,
// else every `snapshot_every` analyses; at most `max_snapshots` in all. With
// `snapshot_needs_tracer` (default) only analyses whose block holds tracer (some C > 0) count, so
// that a long fluidization stage before the injection does not use up `max_snapshots` on
// pictures without tracer.
//
// The analyser holds only its settings; everything that carries from one output time to the next
// is in BubbleTrackState, which the caller keeps (a world resource in a run, so it is
// checkpointed with BubbleRecords).
#include "components/bubble_fields.hpp"
#include "systems/bubbles/cell_block.hpp"
#include "systems/bubbles/labelling.hpp"
#include "systems/bubbles/tracking.hpp"

#include <vector>

namespace fb::bubbles {

struct AnalysisSettings {
    std::vector<double> thresholds{0.85};
    LabelOptions label;       // threshold is taken from `thresholds`
    double gate_cells = 2.0;  // tracking fallback gate [cells]
    int snapshot_every = 1;   // keep a snapshot every this many calls (0: none)
    std::vector<double> snapshot_times; // [s]; when not empty, replaces snapshot_every
    int max_snapshots = 200;
    bool snapshot_needs_tracer = true;
};

class BubbleAnalyser {
public:
    // Throws ConfigError for an empty threshold list or snapshot_every < 0.
    explicit BubbleAnalyser(AnalysisSettings s);

    void analyse(const CellBlock& block, double time, BubbleRecords& out,
                 BubbleTrackState& state) const;

    [[nodiscard]] const AnalysisSettings& settings() const noexcept { return s_; }

private:
    [[nodiscard]] bool snapshot_due(double time, const BubbleTrackState& st) const;

    AnalysisSettings s_;
};

} // namespace fb::bubbles
