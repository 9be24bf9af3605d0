// The flow-graph executor must respect every derived edge, run independent systems concurrently,
// surface exceptions from nodes, run nested sub-cycles N times with dt/N, and keep timings.
#include "engine/schedule.hpp"

#include <doctest/doctest.h>
#include <tbb/global_control.h>

#include <atomic>
#include <chrono>
#include <sstream>
#include <thread>

using namespace fb;

namespace {
struct A { static constexpr std::string_view name = "test_res_a"; int v = 0; };
struct B { static constexpr std::string_view name = "test_res_b"; int v = 0; };
struct Log {
    static constexpr std::string_view name = "test_res_log";
    std::vector<std::string> order;
    std::mutex m;
    void push(std::string s) { std::lock_guard l(m); order.push_back(std::move(s)); }
};

struct WriteA {
    static constexpr std::string_view name = "write_a";
    using reads = Reads<>;
    using writes = Writes<A, Log>;
    template <class V> void run(const StepContext&, V& v) { v.template get<A>().v = 1; v.template get<Log>().push("write_a"); }
};

// Two readers of A that write disjoint things: concurrent. Each waits until the other has started
// (with a generous timeout for loaded CI machines), which only succeeds when they really run
// side by side.
std::atomic<int> started{0};
template <int I>
struct ReadA {
    static constexpr std::string_view name = I == 0 ? "read_a0" : "read_a1";
    using reads = Reads<A>;
    using writes = Writes<std::conditional_t<I == 0, B, Log>>;
    bool saw_other = false;
    template <class V> void run(const StepContext&, V& v) {
        REQUIRE(v.template get<A>().v == 1);
        started.fetch_add(1);
        const auto t0 = std::chrono::steady_clock::now();
        while (started.load() < 2 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30))
            std::this_thread::yield();
        saw_other = started.load() >= 2;
    }
};

// Reads A, so it runs after WriteA: a failing node stops only what has not started.
struct Thrower {
    static constexpr std::string_view name = "thrower";
    using reads = Reads<A>;
    using writes = Writes<B>;
    template <class V> void run(const StepContext&, V&) { throw std::runtime_error("boom"); }
};

struct CountDt {
    static constexpr std::string_view name = "count_dt";
    using reads = Reads<>;
    using writes = Writes<A>;
    template <class V> void run(const StepContext& c, V& v) { v.template get<A>().v += int(c.dt * 1000 + 0.5); }
};
} // namespace

TEST_CASE("independent readers of one resource run concurrently after its writer") {
    if (std::thread::hardware_concurrency() < 2)
        return; // needs two hardware threads to observe overlap
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
    World w;
    w.emplace<A>();
    w.emplace<B>();
    w.emplace<Log>();
    Schedule s(w);
    s.set_concurrent_nodes(true); // the default runs each node on one thread, in turn
    s.add<WriteA>();
    auto& r0 = s.add<ReadA<0>>();
    auto& r1 = s.add<ReadA<1>>();
    s.build();
    CHECK(s.edges().size() == 2);
    started = 0;
    s.run_step(StepContext{});
    CHECK(r0.saw_other);
    CHECK(r1.saw_other);
}

TEST_CASE("an exception in a node surfaces from run_step and the graph stays usable") {
    World w;
    w.emplace<A>();
    w.emplace<B>();
    w.emplace<Log>();
    Schedule s(w);
    s.add<WriteA>();
    s.add<Thrower>();
    s.build();
    CHECK_THROWS_WITH(s.run_step(StepContext{}), "boom");
    CHECK_THROWS_WITH(s.run_step(StepContext{}), "boom");
    CHECK(w.get<A>().v == 1);
}

TEST_CASE("a sub-cycle runs its schedule N times with dt/N and reports nested timings") {
    World w;
    w.emplace<A>();
    Schedule inner(w, "inner");
    inner.add<CountDt>();
    Schedule outer(w);
    outer.add_subcycle("particles", std::move(inner), 10);
    outer.build();
    StepContext c;
    c.dt = 0.01; // 10 sub-steps of 1 ms each add 1
    outer.run_step(c);
    CHECK(w.get<A>().v == 10);
    const auto t = outer.timings();
    REQUIRE(t.size() == 2);
    CHECK(t[0].name == "particles");
    CHECK(t[0].calls == 1);
    CHECK(t[1].name == "particles/count_dt");
    CHECK(t[1].calls == 10);
    std::ostringstream dot;
    outer.write_dot(dot);
    CHECK(dot.str().find("cluster") != std::string::npos);
    CHECK(dot.str().find("count_dt") != std::string::npos);
}

TEST_CASE("serial and graph executors run the same program order") {
    World w;
    w.emplace<A>();
    w.emplace<B>();
    w.emplace<Log>();
    Schedule s(w);
    s.add<WriteA>();
    s.add<ReadA<1>>();
    s.build();
    started = 2;
    s.run_step_serial(StepContext{});
    s.run_step(StepContext{});
    const auto& o = w.get<Log>().order;
    REQUIRE(o.size() == 2);
    CHECK(o[0] == "write_a");
    CHECK(o[1] == "write_a");
}
