#include "engine/schedule.hpp"

#include <tbb/flow_graph.h>

#include <chrono>
#include <exception>
#include <mutex>

namespace fb {

struct Schedule::Graph {
    tbb::flow::graph g;
    tbb::flow::broadcast_node<tbb::flow::continue_msg> start{g};
    // The nodes as graph nodes, and as the senders and receivers the edges join (a node is one
    // of the two continue_node types below, by Schedule::concurrent_nodes()).
    std::vector<std::unique_ptr<tbb::flow::graph_node>> nodes;
    std::vector<tbb::flow::sender<tbb::flow::continue_msg>*> out;
    std::vector<tbb::flow::receiver<tbb::flow::continue_msg>*> in;
    const StepContext* ctx = nullptr;
    std::mutex error_mutex;
    std::exception_ptr error;
};

Schedule::Schedule(World& world, std::string name) : world_(world), name_(std::move(name)) {}

Schedule::~Schedule() = default;

Schedule::Schedule(Schedule&& o) noexcept
    : world_(o.world_), name_(std::move(o.name_)), nodes_(std::move(o.nodes_)),
      edges_(std::move(o.edges_)), serial_(o.serial_), concurrent_nodes_(o.concurrent_nodes_),
      graph_(std::move(o.graph_)) {}

void Schedule::add_node(std::string name, std::vector<Access> acc, Poison poison, Body body) {
    if (graph_)
        throw std::logic_error("schedule '" + name_ + "': add() after build()");
    auto n = std::make_unique<Node>();
    n->name = std::move(name);
    n->access = std::move(acc);
    n->poison = std::move(poison);
    n->body = std::move(body);
    n->timing.name = n->name;
    nodes_.push_back(std::move(n));
}

void Schedule::add_subcycle(std::string name, Schedule inner, int substeps) {
    if (substeps < 1)
        throw std::logic_error("sub-cycle '" + name + "' needs at least one sub-step");
    auto in = std::make_unique<Schedule>(std::move(inner));
    in->name_ = name;
    auto acc = in->accesses();
    auto merged = merge_accesses(acc);
    Schedule* raw = in.get();
    add_node(name, std::move(merged), {}, [raw, substeps](const StepContext& ctx) {
        StepContext sub = ctx;
        sub.dt = ctx.dt / substeps;
        sub.substeps = substeps;
        sub.defer_kick = false; // the sub-cycle defers its own kicks (substep, substeps)
        for (int k = 0; k < substeps; ++k) {
            sub.substep = k;
            sub.step = ctx.step * substeps + k;
            sub.time = ctx.time + k * sub.dt;
            if (raw->serial())
                raw->run_step_serial(sub);
            else
                raw->run_step(sub);
        }
    });
    nodes_.back()->nested = std::move(in);
    nodes_.back()->substeps = substeps;
}

std::vector<std::vector<Access>> Schedule::accesses() const {
    std::vector<std::vector<Access>> out;
    for (const auto& n : nodes_)
        out.push_back(n->access);
    return out;
}

void Schedule::build() {
    for (auto& n : nodes_)
        if (n->nested && !n->nested->graph_)
            n->nested->build();
    const auto acc = accesses();
    edges_ = derive_edges(acc);

    graph_ = std::make_unique<Graph>();
    Graph& G = *graph_;
    for (auto& n : nodes_) {
        Node* node = n.get();
        auto run = [this, node, &G](const tbb::flow::continue_msg&) {
            {
                // After a failure the remaining nodes of this step do nothing.
                std::lock_guard lock(G.error_mutex);
                if (G.error)
                    return;
            }
            try {
                run_node(*node, *G.ctx);
            } catch (...) {
                std::lock_guard lock(G.error_mutex);
                if (!G.error)
                    G.error = std::current_exception();
            }
        };
        auto keep = [&G](auto c) {
            G.out.push_back(c.get());
            G.in.push_back(c.get());
            G.nodes.push_back(std::move(c));
        };
        using Msg = tbb::flow::continue_msg;
        if (concurrent_nodes_) // each node a task: independent nodes may run at once
            keep(std::make_unique<tbb::flow::continue_node<Msg>>(G.g, run));
        else // each node run by the thread that completed its last predecessor
            keep(std::make_unique<tbb::flow::continue_node<Msg, tbb::flow::lightweight>>(G.g, run));
    }
    std::vector<bool> has_pred(nodes_.size(), false);
    for (const auto& e : edges_) {
        tbb::flow::make_edge(*G.out[e.from], *G.in[e.to]);
        has_pred[e.to] = true;
    }
    for (std::size_t i = 0; i < nodes_.size(); ++i)
        if (!has_pred[i])
            tbb::flow::make_edge(G.start, *G.in[i]);
}

void Schedule::run_node(Node& n, const StepContext& ctx) {
    if (n.poison)
        n.poison(world_);
    const auto t0 = std::chrono::steady_clock::now();
    n.body(ctx);
    const auto t1 = std::chrono::steady_clock::now();
    n.timing.add(std::chrono::duration<double>(t1 - t0).count());
}

void Schedule::run_step(const StepContext& ctx) {
    if (!graph_)
        throw std::logic_error("schedule '" + name_ + "': run before build()");
    if (serial_) {
        run_step_serial(ctx);
        return;
    }
    Graph& G = *graph_;
    G.ctx = &ctx;
    G.error = nullptr;
    G.start.try_put(tbb::flow::continue_msg());
    G.g.wait_for_all();
    if (G.error) {
        auto e = G.error;
        G.error = nullptr;
        G.g.reset();
        std::rethrow_exception(e);
    }
}

void Schedule::run_step_serial(const StepContext& ctx) {
    for (auto& n : nodes_)
        run_node(*n, ctx);
}

std::vector<SystemTiming> Schedule::timings() const {
    std::vector<SystemTiming> out;
    for (const auto& n : nodes_)
        out.push_back(n->timing);
    for (const auto& n : nodes_)
        if (n->nested)
            for (auto t : n->nested->timings()) {
                t.name = n->name + "/" + t.name;
                out.push_back(std::move(t));
            }
    return out;
}

void Schedule::reset_timings() {
    for (auto& n : nodes_) {
        n->timing = SystemTiming{};
        n->timing.name = n->name;
        if (n->nested)
            n->nested->reset_timings();
    }
}

namespace {
std::string_view hazard_name(Hazard h) {
    switch (h) {
    case Hazard::raw: return "RAW";
    case Hazard::war: return "WAR";
    case Hazard::waw: return "WAW";
    }
    return "?";
}
} // namespace

void Schedule::write_dot_body(std::ostream& out, const std::string& prefix) const {
    for (std::size_t i = 0; i < nodes_.size(); ++i) {
        const auto& n = *nodes_[i];
        if (n.nested) {
            out << "  subgraph \"cluster_" << prefix << i << "\" {\n    label=\"" << n.name
                << " (x" << n.substeps << ")\";\n";
            n.nested->write_dot_body(out, prefix + std::to_string(i) + "_");
            out << "  }\n";
        } else {
            out << "  \"" << prefix << i << "\" [label=\"" << n.name << "\"];\n";
        }
    }
    auto anchor = [&](std::size_t i) {
        const auto& n = *nodes_[i];
        return n.nested ? prefix + std::to_string(i) + "_0" : prefix + std::to_string(i);
    };
    for (const auto& e : edges_) {
        out << "  \"" << anchor(e.from) << "\" -> \"" << anchor(e.to) << "\" [label=\""
            << resource_name(e.on) << " " << hazard_name(e.kind) << "\"";
        if (nodes_[e.from]->nested)
            out << ", ltail=\"cluster_" << prefix << e.from << "\"";
        if (nodes_[e.to]->nested)
            out << ", lhead=\"cluster_" << prefix << e.to << "\"";
        out << "];\n";
    }
}

void Schedule::write_dot(std::ostream& out) const {
    out << "digraph \"" << name_ << "\" {\n  compound=true;\n  node [shape=box];\n";
    write_dot_body(out, "n");
    out << "}\n";
}

} // namespace fb
