#pragma once
// Bubble tracking from one output time to the next.
//
// Match by overlap: bubble i at t_n and bubble j at t_{n+1} are linked when they share cells.
// At the output intervals of a run (~1-5 ms) a bubble rises a fraction of its own size
// (U_b dt ~ 0.3 m/s x 5 ms = 1.5 mm against D_b ~ 10 mm), so overlap is unambiguous and needs no
// tuning. A bubble with no overlap falls back to the nearest centroid, predicted forward with its
// last rise velocity, inside a gate of max(gate_cells h, D_b / 2).
//
// Each old bubble passes its id to the new one it overlaps most ("heir"); a new bubble that is
// heir to several keeps the id of the largest overlap, the others end as `coalesced` (other = the
// id they joined). A new bubble that overlaps an old one without being its heir is a `split`
// (other = parent). An old bubble with no successor ends as `erupted` if its top was at the bed
// surface, else `vanished`. `detached`: the bubble touched the bottom rows at t_n and not at
// t_{n+1}. `formed`: a new bubble with no predecessor.
//
// Rise velocity: U_b = (z_{n+1} - z_n) / (t_{n+1} - t_n) of the centroid (backward difference;
// the mass-transfer analysis recomputes centred differences from the whole track).
//
// The state between two calls is a TrackerState (components/bubble_fields.hpp), kept by the
// caller: in a run it is part of the BubbleTrackState resource, so it is checkpointed.
#include "components/bubble_fields.hpp"

#include <vector>

namespace fb::bubbles {

// Sets id and u_b of `now` (labelled with `label`, cells as the block), appends events and
// moves `st` on to this output time.
void track(TrackerState& st, double gate_cells, double time, double cell_size,
           const std::vector<int>& label, std::vector<BubbleRecord>& now,
           std::vector<BubbleEvent>& events);

// track() with the state held inside (tests, tools).
class BubbleTracker {
public:
    explicit BubbleTracker(double gate_cells = 2.0) : gate_cells_(gate_cells) {}

    void update(double time, double cell_size, const std::vector<int>& label,
                std::vector<BubbleRecord>& now, std::vector<BubbleEvent>& events) {
        track(st_, gate_cells_, time, cell_size, label, now, events);
    }

    [[nodiscard]] int next_id() const noexcept { return st_.next_id; }

    [[nodiscard]] const TrackerState& state() const noexcept { return st_; }

private:
    double gate_cells_;
    TrackerState st_;
};

} // namespace fb::bubbles
