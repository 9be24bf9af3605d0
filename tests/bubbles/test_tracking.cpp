// Tracking: identity, rise velocity and events from one output time to the next.
#include "synthetic.hpp"
#include "systems/bubbles/labelling.hpp"
#include "systems/bubbles/tracking.hpp"

#include <doctest/doctest.h>

#include <string>

using namespace fb::bubbles;
using fb::bubbles::test::Void;

namespace {
constexpr double h = 1e-3;

int count(const std::vector<BubbleEvent>& ev, const std::string& kind) {
    int n = 0;
    for (const auto& e : ev)
        n += e.kind == kind;
    return n;
}
} // namespace

TEST_CASE("a bubble moving one cell per step keeps its identity and its rise velocity") {
    // Why: the K_be fits follow one bubble through time; losing its id ends the series.
    // A translated digitised disc is the same cell set shifted by one cell, so the centroid moves
    // exactly h per step: U_b = h / dt to round-off.
    BubbleTracker tr;
    std::vector<BubbleEvent> ev;
    const double dt = 2e-3;
    for (int s = 0; s < 12; ++s) {
        auto b = test::dense_bed(30, 60, h);
        test::paint(b, Void{15e-3, 10e-3 + s * h, 4e-3, 4e-3});
        auto L = label_bubbles(b, LabelOptions{}, s * dt);
        tr.update(s * dt, h, L.label, L.bubbles, ev);
        REQUIRE(L.bubbles.size() == 1);
        CHECK(L.bubbles[0].id == 1);
        if (s > 0)
            CHECK(L.bubbles[0].u_b == doctest::Approx(h / dt).epsilon(1e-9));
    }
    CHECK(ev.size() == 1); // formed, nothing else
    CHECK(ev[0].kind == "formed");
}

TEST_CASE("detachment, coalescence and eruption events") {
    // Why: the window of the integral K_be fit starts at detachment; coalescence and eruption end
    // a bubble's series and must be reported rather than silently renumbered.
    BubbleTracker tr;
    std::vector<BubbleEvent> ev;
    auto step = [&](double t, std::vector<Void> voids, int freeboard_from = 1000) {
        auto b = test::dense_bed(30, 60, h);
        for (int k = std::min(freeboard_from, 60); k < 60; ++k)
            for (int i = 0; i < 30; ++i)
                b.eps[b.index(i, 0, k)] = 1.0;
        for (const auto& v : voids)
            test::paint(b, v);
        auto L = label_bubbles(b, LabelOptions{}, t);
        tr.update(t, h, L.label, L.bubbles, ev);
        return L.bubbles;
    };
    // On the nozzle (touches row 0), then detached.
    auto b0 = step(0.000, {Void{15e-3, 3e-3, 3e-3, 3.6e-3}});
    REQUIRE(b0.size() == 1);
    CHECK(b0[0].attached);
    auto b1 = step(0.002, {Void{15e-3, 5e-3, 3e-3, 3e-3}});
    CHECK(!b1[0].attached);
    CHECK(count(ev, "detached") == 1);
    // A second, smaller bubble forms beside it and merges with it: the merged bubble keeps the
    // id of the larger overlap (the first bubble), the second ends as coalesced into it.
    auto two = step(0.004, {Void{15e-3, 8e-3, 4e-3, 4e-3}, Void{8e-3, 8e-3, 2.5e-3, 2.5e-3}});
    REQUIRE(two.size() == 2);
    step(0.006, {Void{15e-3, 10e-3, 4e-3, 4e-3}, Void{8e-3, 10e-3, 2.5e-3, 2.5e-3}});
    auto m = step(0.008, {Void{13e-3, 11e-3, 5.5e-3, 5e-3}});
    REQUIRE(m.size() == 1);
    CHECK(m[0].id == b0[0].id);
    CHECK(count(ev, "coalesced") == 1);
    // It reaches the surface (freeboard from row 40) and is gone the next time: erupted.
    auto s = step(0.010, {Void{15e-3, 36e-3, 4e-3, 5e-3}}, 40);
    REQUIRE(s.size() == 1);
    CHECK(s[0].at_surface);
    step(0.012, {}, 40);
    CHECK(count(ev, "erupted") == 1);
}

TEST_CASE("break-up: a bubble that splits keeps its id in the larger part; a lost one vanishes") {
    // Why: break-up at the surface is one of the recorded events; the larger child must carry the
    // track (so the K_be series goes on) and the smaller one start a new id with parent = the
    // old id. A bubble that disappears inside the bed (no successor, not at the surface) is
    // `vanished`, not `erupted`.
    BubbleTracker tr;
    std::vector<BubbleEvent> ev;
    auto step = [&](double t, std::vector<Void> voids) {
        auto b = test::dense_bed(30, 60, h);
        for (const auto& v : voids)
            test::paint(b, v);
        auto L = label_bubbles(b, LabelOptions{}, t);
        tr.update(t, h, L.label, L.bubbles, ev);
        return L.bubbles;
    };
    const auto one = step(0.0, {Void{15e-3, 20e-3, 6e-3, 4e-3}});
    REQUIRE(one.size() == 1);
    // Two parts, both overlapping the parent: the left one larger.
    const auto two = step(2e-3, {Void{12e-3, 21e-3, 3.2e-3, 3.2e-3}, Void{19.5e-3, 21e-3, 2e-3, 2e-3}});
    REQUIRE(two.size() == 2);
    CHECK(two[0].cells > two[1].cells);
    CHECK(two[0].id == one[0].id);
    CHECK(two[1].id == 2);
    REQUIRE(count(ev, "split") == 1);
    for (const auto& e : ev)
        if (e.kind == "split") {
            CHECK(e.id == 2);
            CHECK(e.other == one[0].id);
        }
    // The small one is gone the next time, deep in the bed: vanished.
    const auto last = step(4e-3, {Void{12e-3, 22e-3, 3.2e-3, 3.2e-3}});
    REQUIRE(last.size() == 1);
    CHECK(last[0].id == one[0].id);
    CHECK(count(ev, "vanished") == 1);
    CHECK(count(ev, "erupted") == 0);
}
