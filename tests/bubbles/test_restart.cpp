// Restart of the bubble analysis: the records and the tracker state are checkpointed resources,
// so analysing N outputs, checkpointing, loading into fresh resources and analysing N more gives
// the same records, events, ids and snapshots as 2N outputs in one go.
#include "synthetic.hpp"
#include "engine/checkpoint.hpp"
#include "systems/bubbles/analysis.hpp"
#include "systems/bubbles/bubble_io.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using namespace fb::bubbles;
using fb::bubbles::test::Void;

namespace {
constexpr double h = 1e-3, dt = 2e-3;

static_assert(fb::Checkpointable<BubbleRecords>);
static_assert(fb::Checkpointable<BubbleTrackState>);

// Output n of a synthetic run: a bubble rising one cell per output from the nozzle while its
// tracer decays, a second one that forms at n = 4 and joins the first at n = 8, and a ring of
// eps = 0.82 around the first that is bubble at the 0.80 threshold only.
CellBlock output(int n) {
    auto b = test::dense_bed(30, 60, h, 1e-4);
    for (int k = 50; k < 60; ++k)
        for (int i = 0; i < 30; ++i)
            b.eps[b.index(i, 0, k)] = 1.0;
    const double zc = 3e-3 + n * h, c = 0.05 * std::exp(-20.0 * n * dt);
    test::paint(b, Void{15e-3, zc, 5e-3, 5e-3, 0.82, 0.6 * c});
    test::paint(b, Void{15e-3, zc, 4e-3, 4e-3, 1.0, c});
    if (n >= 4 && n < 8)
        test::paint(b, Void{7e-3 + 0.5e-3 * (n - 4), zc, 2e-3, 2e-3, 1.0, 0.5 * c});
    if (n == 8) // a void across the gap: one region overlapping both old bubbles
        test::paint(b, Void{10e-3, zc, 2.5e-3, 2.5e-3, 1.0, 0.5 * c});
    return b;
}

AnalysisSettings settings() {
    AnalysisSettings s;
    s.thresholds = {0.85, 0.80};
    s.snapshot_every = 3;
    return s;
}

std::string file(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// The three CSVs of `r` as one string.
std::string csvs(const BubbleRecords& r, const std::string& name) {
    const fs::path d = fs::temp_directory_path() / ("fb_test_bubble_restart_" + name);
    fs::remove_all(d);
    fs::create_directories(d);
    write_bubble_csvs(d.string(), r);
    return file(d / "bubbles.csv") + file(d / "bubble_steps.csv") + file(d / "bubble_events.csv");
}
} // namespace

TEST_CASE("analyser: N + N outputs across a save/load equal 2N outputs") {
    // Why: without the tracker state a restarted run re-numbers its bubbles ("formed" again),
    // loses u_b at the first output and the coalescence that spans the restart.
    const BubbleAnalyser an(settings());
    const int N = 6; // the restart falls between the formation (4) and the coalescence (8)
    BubbleRecords ref;
    BubbleTrackState ref_st;
    for (int n = 0; n < 2 * N; ++n)
        an.analyse(output(n), n * dt, ref, ref_st);

    BubbleRecords a;
    BubbleTrackState a_st;
    for (int n = 0; n < N; ++n)
        an.analyse(output(n), n * dt, a, a_st);
    std::stringstream blob_r, blob_s;
    a.save(blob_r);
    a_st.save(blob_s);
    BubbleRecords b;
    BubbleTrackState b_st;
    b.load(blob_r);
    b_st.load(blob_s);
    for (int n = N; n < 2 * N; ++n)
        an.analyse(output(n), n * dt, b, b_st);

    CHECK(csvs(b, "b") == csvs(ref, "ref"));
    REQUIRE(b.snapshots.size() == ref.snapshots.size());
    CHECK(b.snapshots.size() == 4); // outputs 0, 3, 6, 9
    for (std::size_t i = 0; i < ref.snapshots.size(); ++i) {
        CHECK(b.snapshots[i].time == ref.snapshots[i].time);
        CHECK(b.snapshots[i].conc == ref.snapshots[i].conc);
        CHECK(b.snapshots[i].label == ref.snapshots[i].label);
    }
    CHECK(b_st.trackers[0].next_id == ref_st.trackers[0].next_id);
    // The run has the events the restart must not lose or invent.
    int coalesced = 0, formed = 0;
    for (const auto& e : ref.events) {
        coalesced += e.kind == "coalesced" && e.threshold == 0.85;
        formed += e.kind == "formed" && e.threshold == 0.85;
    }
    CHECK(coalesced == 1);
    CHECK(formed == 2);

    // Without the state (the old behaviour) the same split run differs: a control that the
    // comparison above can fail.
    BubbleRecords c = a;
    BubbleTrackState fresh;
    for (int n = N; n < 2 * N; ++n)
        an.analyse(output(n), n * dt, c, fresh);
    CHECK(csvs(c, "c") != csvs(ref, "ref"));
}

TEST_CASE("both resources go through a world checkpoint") {
    // Why: the engine writes every Checkpointable resource by name; this is the path a run's
    // --restart takes.
    const BubbleAnalyser an(settings());
    fb::World w;
    auto& rec = w.emplace<BubbleRecords>();
    auto& st = w.emplace<BubbleTrackState>();
    st.started = true;
    st.next_time = 0.125;
    for (int n = 0; n < 5; ++n)
        an.analyse(output(n), n * dt, rec, st);
    const std::string path = (fs::temp_directory_path() / "fb_test_bubbles.ckpt").string();
    fb::write_checkpoint(path, w, fb::CheckpointHeader{fb::checkpoint_format_version, "t", "", 5, 5 * dt});
    fb::World w2;
    w2.emplace<BubbleRecords>();
    w2.emplace<BubbleTrackState>();
    (void)fb::read_checkpoint(path, w2);
    const auto& r2 = w2.get<BubbleRecords>();
    const auto& s2 = w2.get<BubbleTrackState>();
    CHECK(csvs(r2, "w2") == csvs(rec, "w1"));
    CHECK(r2.snapshots.size() == rec.snapshots.size());
    CHECK(s2.started);
    CHECK(s2.next_time == 0.125);
    CHECK(s2.calls == 5);
    CHECK(s2.last_time == st.last_time);
    REQUIRE(s2.trackers.size() == 2);
    CHECK(s2.trackers[1].prev_label == st.trackers[1].prev_label);
    CHECK(s2.trackers[1].prev.size() == st.trackers[1].prev.size());
    // (c_cloud may be NaN for an empty cloud: compare the cell counts and C_b.)
    CHECK(s2.trackers[1].prev.front().cloud_cells == st.trackers[1].prev.front().cloud_cells);
    CHECK(s2.trackers[1].prev.front().c_b == st.trackers[1].prev.front().c_b);
    fs::remove(path);
}

TEST_CASE("snapshots at chosen times") {
    // Why: the pictures of a paper are at chosen times; each listed time gives the first
    // analysis at or after it, once.
    AnalysisSettings s = settings();
    s.snapshot_times = {0.0, 5e-3, 5.5e-3, 100.0};
    const BubbleAnalyser an(s);
    BubbleRecords r;
    BubbleTrackState st;
    for (int n = 0; n < 6; ++n)
        an.analyse(output(n), n * dt, r, st);
    REQUIRE(r.snapshots.size() == 2);
    CHECK(r.snapshots[0].time == 0.0);
    CHECK(r.snapshots[1].time == doctest::Approx(6e-3).scale(0)); // 5 and 5.5 ms -> the output at 6 ms
}

TEST_CASE("snapshots wait for the tracer") {
    // Why: a study fluidizes for 1 s before the injection; with a snapshot every analysis the
    // 200 pictures would all be of the bed without tracer. Only analyses whose block holds some
    // tracer count (snapshot_every counts them too).
    AnalysisSettings s = settings(); // every 3rd
    const BubbleAnalyser an(s);
    BubbleRecords r;
    BubbleTrackState st;
    for (int n = 0; n < 10; ++n) {
        CellBlock b = output(n);
        if (n < 4)
            b.conc.assign(b.size(), 0.0);
        an.analyse(b, n * dt, r, st);
    }
    REQUIRE(r.snapshots.size() == 2); // outputs 4 and 7
    CHECK(r.snapshots[0].time == doctest::Approx(4 * dt).scale(0));
    CHECK(r.snapshots[1].time == doctest::Approx(7 * dt).scale(0));
    CHECK(st.calls == 10);
    CHECK(st.snapshot_calls == 6);
}
