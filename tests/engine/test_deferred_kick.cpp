// Between outer steps: a step that nothing looks at after it (no output, checkpoint or due sync
// hook) leaves its closing half kick to the next step's VerletKickDrift (StepContext::defer_kick,
// velocity_verlet.hpp). The state must be the undeferred run's to the bit wherever it is looked
// at, and the sync hooks must run at their steps only.
#include "components/world_params.hpp"
#include "tests/engine/scene_util.hpp"

#include <doctest/doctest.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

using namespace fb;

TEST_CASE("outer steps that nobody looks at defer their half kick: the same bits, hooks on time") {
    // A poured smoke bed falling into contact, with a sort every 7 steps (structural: the
    // deferred kick must not reach across it), a counting hook every 4, and the rest check
    // (every 1 s) never due.
    const std::vector<std::string> sets{"settle.min_time=1", "dem.sort_interval=7",
                                        "settle.check_interval=1"};
    auto a = test::build("settle-bed", "smoke", sets);
    auto b = test::build("settle-bed", "smoke", sets);
    std::vector<std::int64_t> called;
    b->add_sync_hook([&called](World&, std::int64_t step) { called.push_back(step); }, 4);
    for (auto* s : {a.get(), b.get()}) {
        s->prepare({});
        s->initialize();
    }
    const int steps = 30;
    bool deferred_seen = false, differed = false;
    for (int n = 1; n <= steps; ++n) {
        a->step();
        b->step(n == steps);
        // Where b deferred, its velocities lack the closing half kick: not a's. synchronize()
        // applies it, after which every column is a's to the bit.
        if (b->world().get<PendingKick>().apply) {
            deferred_seen = true;
            differed = differed || !test::first_difference(a->world(), b->world()).empty();
            if (n % 5 == 0)
                b->synchronize();
        }
        if (!b->world().get<PendingKick>().apply)
            REQUIRE(test::first_difference(a->world(), b->world()).empty());
    }
    CHECK(deferred_seen);
    CHECK(differed);
    CHECK(test::first_difference(a->world(), b->world()).empty());
    CHECK(called == std::vector<std::int64_t>{4, 8, 12, 16, 20, 24, 28});
    // A checkpoint written after a deferred step holds the end-of-step state (it synchronizes).
    a->step();
    b->step(false);
    REQUIRE(b->world().get<PendingKick>().apply);
    const auto file = std::filesystem::temp_directory_path() / "fb_test_deferred_kick.ckpt";
    b->write_checkpoint(file.string());
    std::filesystem::remove(file);
    CHECK(!b->world().get<PendingKick>().apply);
    CHECK(test::first_difference(a->world(), b->world()).empty());
}

