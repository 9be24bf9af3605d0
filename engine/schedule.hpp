#pragma once
// The per-step schedule: systems in program order, run as a oneTBB flow graph whose edges come
// from derive_edges(). The graph is built once and run every step; a serial executor runs the same
// order on the calling thread (the reference for determinism tests). Timings per system are kept
// here, not in systems.
//
// A sub-cycle (N particle steps inside one gas step) is a nested Schedule added as one node; its
// declared accesses are the union of its members'.
#include "engine/access.hpp"
#include "engine/hazards.hpp"
#include "engine/step_context.hpp"
#include "engine/view.hpp"
#include "engine/world.hpp"

#include <concepts>
#include <functional>
#include <limits>
#include <memory>
#include <ostream>
#include <stdexcept>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace fb {

template <class S>
concept System = requires(S& s, const StepContext& ctx, ViewOf<S> v) {
    { S::name } -> std::convertible_to<std::string_view>;
    typename S::reads;
    typename S::writes;
    { s.run(ctx, v) } -> std::same_as<void>;
};

struct SystemTiming {
    std::string name;
    std::int64_t calls = 0;
    double total = 0.0; // [s]
    double min = std::numeric_limits<double>::infinity();
    double max = 0.0;

    void add(double seconds) noexcept {
        ++calls;
        total += seconds;
        min = seconds < min ? seconds : min;
        max = seconds > max ? seconds : max;
    }
};

class Schedule {
public:
    explicit Schedule(World& world, std::string name = "step");
    ~Schedule();
    Schedule(Schedule&&) noexcept;
    Schedule(const Schedule&) = delete;
    Schedule& operator=(const Schedule&) = delete;

    // Adds a system; add() order is program order. Returns the system for configuration.
    template <System S, class... Args>
    S& add(Args&&... args) {
        auto sys = std::make_shared<S>(std::forward<Args>(args)...);
        S& ref = *sys;
        World* w = &world_;
        add_node(std::string(S::name), accesses_of<S>(), overwrite_poisoner<S>(),
                 [sys, w](const StepContext& ctx) {
                     ViewOf<S> v(*w);
                     sys->run(ctx, v);
                 });
        return ref;
    }

    // Adds `inner` as one node that runs it `substeps` times with dt / substeps.
    void add_subcycle(std::string name, Schedule inner, int substeps);

    // Whether independent nodes of the graph may run at the same time (each node a task), or each
    // node runs on the thread that completed its last predecessor (TBB's lightweight policy; the
    // default). Every system's own loops are data-parallel over all threads, so running two of
    // them at once only splits the threads between them: with it, the coupled 45 000-particle A
    // bed ran 0.75x as fast on 2 threads, the settled B bed 0.91x (session 15, bench/README.md).
    // The edges, and so the results, are the same either way. Set before build().
    void set_concurrent_nodes(bool on) {
        if (graph_)
            throw std::logic_error("schedule '" + name_ + "': set_concurrent_nodes() after build()");
        concurrent_nodes_ = on;
    }
    [[nodiscard]] bool concurrent_nodes() const noexcept { return concurrent_nodes_; }

    // Derives the edges and builds the flow graph. Called once, after the last add().
    void build();

    // One step on the flow graph (parallel where the edges allow).
    void run_step(const StepContext& ctx);
    // The same systems in registration order on this thread.
    void run_step_serial(const StepContext& ctx);

    // Serial: every node in registration order, no two at once (nested schedules too); each
    // system's own data-parallel loops still use every thread. The graph's concurrency of nodes
    // is then off, which `fluidbed bench --serial` measures.
    void set_serial(bool serial) noexcept {
        serial_ = serial;
        for (auto& n : nodes_)
            if (n->nested)
                n->nested->set_serial(serial);
    }

    [[nodiscard]] bool serial() const noexcept { return serial_; }

    [[nodiscard]] const std::string& name() const noexcept { return name_; }

    [[nodiscard]] std::size_t size() const noexcept { return nodes_.size(); }

    [[nodiscard]] const std::vector<Edge>& edges() const noexcept { return edges_; }

    [[nodiscard]] std::vector<std::vector<Access>> accesses() const;

    // Timings of this schedule's nodes, then those of nested schedules as "outer/inner".
    [[nodiscard]] std::vector<SystemTiming> timings() const;
    void reset_timings();

    void write_dot(std::ostream& out) const;

private:
    using Body = std::function<void(const StepContext&)>;
    using Poison = std::function<void(World&)>;

    void add_node(std::string name, std::vector<Access> acc, Poison poison, Body body);
    void write_dot_body(std::ostream& out, const std::string& prefix) const;

    template <class S>
    static Poison overwrite_poisoner() {
#ifndef NDEBUG
        return [](World& w) { poison_list(w, static_cast<overwrites_of_t<S>*>(nullptr)); };
#else
        return {};
#endif
    }

    template <class... Ts>
    static void poison_list(World& w, Overwrites<Ts...>*) {
        (poison_one<Ts>(w), ...);
    }

    template <class T>
    static void poison_one(World& w) {
        if constexpr (FieldTag<T>)
            w.set(T::entity).template column<T>().poison();
    }

    struct Node {
        std::string name;
        std::vector<Access> access;
        Poison poison;
        Body body;
        SystemTiming timing;
        std::unique_ptr<Schedule> nested; // set for sub-cycles
        int substeps = 1;
    };

    void run_node(Node& n, const StepContext& ctx);

    World& world_;
    std::string name_;
    std::vector<std::unique_ptr<Node>> nodes_;
    std::vector<Edge> edges_;
    bool serial_ = false;
    bool concurrent_nodes_ = false;
    struct Graph;
    std::unique_ptr<Graph> graph_;
};

} // namespace fb
