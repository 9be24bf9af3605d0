#pragma once
// Bubble measurements of a run (SPEC.md §4): the records the bubble analysis appends every output
// interval, read by the output writers and `fluidbed report`. Data only.
//
// Units: lengths [m], areas [m^2], volumes [m^3], times [s], velocities [m/s], tracer
// concentrations C [mol/L] (gas-phase CO2, C = rho_g y_CO2 / M_CO2 / 1000), tracer content [mol].
//
// Volume weighting: a cell holds gas volume eps V_cell, so its tracer content is
// 1000 C eps V_cell [mol] (1000 L/m^3). Every mean concentration below is gas-volume weighted,
//   C_mean = sum(C eps V) / sum(eps V),
// which makes C_b V_g,b exactly the tracer content of the bubble.
//
// Restart. BubbleRecords (what has been measured) and BubbleTrackState (what the analysis needs to
// go on: the previous output's labels and bubbles per threshold, the next id, the next analysis
// time) are world resources that save and load themselves, so a run restarted from a checkpoint
// continues the same tracks with the same ids and writes the same files as a straight run.
#include <cstdint>
#include <istream>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace fb::bubbles {

inline constexpr double nan = std::numeric_limits<double>::quiet_NaN();

// One bubble at one output time, for one porosity threshold.
struct BubbleRecord {
    double time = 0;          // [s]
    double threshold = 0;     // eps above which a cell is bubble [-]
    int id = 0;               // track id, stable from step to step (0: not yet tracked)
    int label = 0;            // index in this step's labelling, 1..n
    int cells = 0;
    double area = 0;          // A_b = cells h_x h_z (planar); 0 in 3D [m^2]
    double volume = 0;        // V_b = cells V_cell [m^3]
    double gas_volume = 0;    // V_g,b = sum eps V_cell [m^3]
    double d_b = 0;           // sqrt(4 A_b / pi) planar, (6 V_b / pi)^(1/3) in 3D [m]
    double x = 0, y = 0, z = 0; // centroid of the cell centres [m]
    double width = 0, height = 0; // bounding-box extents in x and z [m]
    double z_bottom = 0, z_top = 0;
    double aspect_moments = 0; // sqrt(var_z / var_x) of the region (b/a for an ellipse) [-]
    double aspect_extent = 0;  // height / width of the bounding box [-]
    double content = 0;        // tracer in the bubble, sum 1000 C eps V_cell [mol]
    double c_b = 0;            // gas-volume-weighted mean C [mol/L]
    double c_b_std = 0;        // its gas-volume-weighted spatial standard deviation [mol/L]
    double u_b = nan;          // rise velocity, backward difference of the centroid z [m/s]
    bool attached = false;     // touches the bottom rows (still on the nozzle)
    bool at_surface = false;   // its top reaches the bed surface row
    std::vector<double> c_cloud; // mean C of each cloud definition [mol/L] (NaN: empty cloud)
    std::vector<int> cloud_cells;
};

// Per output time and threshold: the bed as a whole.
struct StepSummary {
    double time = 0;
    double threshold = 0;
    double bed_height = 0;  // bed surface above the bottom [m]
    int bubbles = 0;
    double c_e = nan;       // emulsion: all non-bubble bed cells, gas-volume-weighted [mol/L]
    double tracer_bed = 0;  // tracer in every bed cell (bubbles + emulsion) [mol]
    double tracer_all = 0;  // tracer in the analysed block including the freeboard [mol]
};

// Detachment from the nozzle, coalescence, break-up, eruption at the surface, ...
struct BubbleEvent {
    double time = 0;
    double threshold = 0;
    std::string kind; // formed, detached, coalesced, split, erupted, vanished
    int id = 0;       // the bubble the event is about
    int other = 0;    // coalesced: the id it merged into; split: the parent id; else 0
};

// A picture's worth of the analysed (planar) block at one time, for the PNG writer.
struct Snapshot {
    double time = 0;
    int nx = 0, nz = 0;
    double hx = 0, hz = 0;
    std::vector<double> eps, conc; // index i + nx k
    std::vector<int> label;        // first threshold: >0 bubble, 0 emulsion, -1 freeboard
};

// The tracker of one threshold between two output times.
struct TrackerState {
    bool has_prev = false;
    double prev_time = 0;
    int next_id = 1;
    std::vector<int> prev_label;       // the previous output's labelling, cells as the block
    std::vector<BubbleRecord> prev;    // and its bubbles, ids set
};

// Every member of each record type, in one place, for the checkpoint (save and load walk the
// same list, so they cannot drift apart).
template <class R, class F>
    requires std::is_same_v<std::remove_const_t<R>, BubbleRecord>
void for_fields(R& b, F&& f) {
    f(b.time), f(b.threshold), f(b.id), f(b.label), f(b.cells), f(b.area), f(b.volume);
    f(b.gas_volume), f(b.d_b), f(b.x), f(b.y), f(b.z), f(b.width), f(b.height), f(b.z_bottom);
    f(b.z_top), f(b.aspect_moments), f(b.aspect_extent), f(b.content), f(b.c_b), f(b.c_b_std);
    f(b.u_b), f(b.attached), f(b.at_surface), f(b.c_cloud), f(b.cloud_cells);
}

template <class R, class F>
    requires std::is_same_v<std::remove_const_t<R>, StepSummary>
void for_fields(R& s, F&& f) {
    f(s.time), f(s.threshold), f(s.bed_height), f(s.bubbles), f(s.c_e), f(s.tracer_bed);
    f(s.tracer_all);
}

template <class R, class F>
    requires std::is_same_v<std::remove_const_t<R>, BubbleEvent>
void for_fields(R& e, F&& f) {
    f(e.time), f(e.threshold), f(e.kind), f(e.id), f(e.other);
}

template <class R, class F>
    requires std::is_same_v<std::remove_const_t<R>, Snapshot>
void for_fields(R& s, F&& f) {
    f(s.time), f(s.nx), f(s.nz), f(s.hx), f(s.hz), f(s.eps), f(s.conc), f(s.label);
}

template <class R, class F>
    requires std::is_same_v<std::remove_const_t<R>, TrackerState>
void for_fields(R& t, F&& f) {
    f(t.has_prev), f(t.prev_time), f(t.next_id), f(t.prev_label), f(t.prev);
}

// Binary form of the above: arithmetic values as their bytes, strings and vectors as a u64
// count then the elements, records member by member.
namespace blob {
template <class T>
void put(std::ostream& os, const T& v) {
    if constexpr (std::is_arithmetic_v<T>) {
        os.write(reinterpret_cast<const char*>(&v), sizeof v);
    } else if constexpr (std::is_same_v<T, std::string>) {
        put(os, static_cast<std::uint64_t>(v.size()));
        os.write(v.data(), static_cast<std::streamsize>(v.size()));
    } else if constexpr (requires { typename T::value_type; v.size(); v.begin(); }) {
        put(os, static_cast<std::uint64_t>(v.size()));
        for (const auto& x : v)
            put(os, x);
    } else {
        for_fields(v, [&](const auto& m) { put(os, m); });
    }
}

template <class T>
void get(std::istream& is, T& v) {
    if constexpr (std::is_arithmetic_v<T>) {
        is.read(reinterpret_cast<char*>(&v), sizeof v);
        if (!is)
            throw std::runtime_error("bubble analysis: truncated checkpoint");
    } else if constexpr (std::is_same_v<T, std::string>) {
        std::uint64_t n = 0;
        get(is, n);
        v.resize(n);
        is.read(v.data(), static_cast<std::streamsize>(n));
    } else if constexpr (requires { typename T::value_type; v.size(); v.begin(); }) {
        std::uint64_t n = 0;
        get(is, n);
        v.assign(n, typename T::value_type{});
        for (auto& x : v)
            get(is, x);
    } else {
        for_fields(v, [&](auto& m) { get(is, m); });
    }
}
} // namespace blob

struct BubbleRecords {
    static constexpr std::string_view name = "bubble_records";
    std::vector<double> thresholds;
    std::vector<double> cloud_fractions;
    std::vector<BubbleRecord> records;
    std::vector<StepSummary> steps;
    std::vector<BubbleEvent> events;
    std::vector<Snapshot> snapshots;

    void save(std::ostream& os) const {
        blob::put(os, thresholds), blob::put(os, cloud_fractions), blob::put(os, records);
        blob::put(os, steps), blob::put(os, events), blob::put(os, snapshots);
    }

    void load(std::istream& is) {
        blob::get(is, thresholds), blob::get(is, cloud_fractions), blob::get(is, records);
        blob::get(is, steps), blob::get(is, events), blob::get(is, snapshots);
    }
};

// The analysis' own state between output times (see the header comment).
struct BubbleTrackState {
    static constexpr std::string_view name = "bubble_track_state";
    bool started = false;      // next_time is set (the first analysis is at one interval)
    double next_time = 0;      // next analysis time [s]
    double last_time = nan;    // time of the last analysis [s] (NaN: none yet)
    std::int64_t calls = 0;    // analyses done
    std::int64_t snapshot_calls = 0; // of them, those that could give a snapshot (snapshot_every)
    std::vector<TrackerState> trackers; // one per threshold

    void save(std::ostream& os) const {
        blob::put(os, started), blob::put(os, next_time), blob::put(os, last_time);
        blob::put(os, calls), blob::put(os, snapshot_calls), blob::put(os, trackers);
    }

    void load(std::istream& is) {
        blob::get(is, started), blob::get(is, next_time), blob::get(is, last_time);
        blob::get(is, calls), blob::get(is, snapshot_calls), blob::get(is, trackers);
    }
};

} // namespace fb::bubbles
