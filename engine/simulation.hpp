#pragma once
// A composed simulation: the world, the per-step schedule, and the run loop around them
// (output, checkpoints, progress, Ctrl-C, health). A scenario builds one of these; the CLI runs it.
//
// Between steps (sync points) the loop runs the sync hooks, where structural changes happen:
// spatial sorting, inserting or removing particles. Nothing structural happens inside a step.
#include "components/grid.hpp"
#include "engine/params.hpp"
#include "engine/schedule.hpp"
#include "engine/world.hpp"

#include <algorithm>
#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace fb {

struct RunOptions {
    std::string out_dir;          // empty: no files at all (tests, bench)
    std::string restart;          // checkpoint to continue from
    int threads = 0;              // 0: all cores
    bool serial = false;          // run every schedule on one thread, in order
    double progress_seconds = 5;  // wall-clock interval of the progress line
    bool quiet = false;
    // A second checkpoint for a caller that keeps no run folder (the prepare stage's settling):
    // written every resume_interval of simulated time and on Ctrl-C, each time replaced whole
    // (written beside it, then renamed), so a run killed at any moment leaves the last one intact.
    std::string resume_file;
    double resume_interval = 0; // s of simulated time; 0: only on Ctrl-C
};

struct Probe {
    std::string name; // CSV column, e.g. "kinetic_energy [J]"
    std::function<double(World&)> eval;
};

enum class RunStatus { finished, interrupted };

class Simulation {
public:
    Simulation(std::string scenario, ParamSet params);

    [[nodiscard]] World& world() noexcept { return *world_; }

    [[nodiscard]] Schedule& schedule() noexcept { return schedule_; }

    [[nodiscard]] const ParamSet& params() const noexcept { return params_; }

    [[nodiscard]] const std::string& scenario() const noexcept { return scenario_; }

    // Timing of the outer step.
    void set_time_step(double dt) noexcept { dt_ = dt; }

    void set_end_time(double t) noexcept { end_time_ = t; }

    // Particle updates per outer step (particles x sub-steps), for the particle-steps/s figure.
    void set_particle_updates_per_step(std::function<double(World&)> f) { updates_ = std::move(f); }

    void set_output_interval(double t) noexcept { output_interval_ = t; }

    void set_vtk_interval(double t) noexcept { vtk_interval_ = t; }

    void set_checkpoint_interval(double t) noexcept { checkpoint_interval_ = t; }

    void add_probe(Probe p) { probes_.push_back(std::move(p)); }

    // f(world, step) at the sync point after each step that ends at a multiple of `every` (step:
    // the number of steps taken). A hook that acts only every N steps says so: between its
    // calls a step may leave work to the next one (StepContext::defer_kick), and the state is
    // whole again wherever a hook runs.
    void add_sync_hook(std::function<void(World&, std::int64_t step)> f, std::int64_t every = 1) {
        sync_hooks_.push_back({std::move(f), std::max<std::int64_t>(1, every)});
    }

    // The scene's initial state (a poured and settled bed, the gas switched on, a cached
    // fluidized bed), made on first use instead of in the scenario's build(): `graph` never pays
    // for it, and a restart replaces it by the checkpoint without making it. run() calls it
    // unless it restarts; step() calls it if nobody has.
    void set_initial_state(std::function<void(Simulation&)> f) { initial_state_ = std::move(f); }

    [[nodiscard]] const std::function<void(Simulation&)>& initial_state() const noexcept {
        return initial_state_;
    }

    // Makes the initial state once (no-op after a checkpoint was loaded).
    void initialize();

    [[nodiscard]] bool initialized() const noexcept { return initialized_; }

    // Called once after the last step (analysis, reports).
    // Runs when run() finishes; with on_interrupt also when it stops on Ctrl-C (after the
    // checkpoint), for outputs that are valid up to where the run got (the bubble files), so that
    // an interrupted run can be looked at before it is continued.
    void add_finish_hook(std::function<void(Simulation&, const std::string& out_dir)> f,
                         bool on_interrupt = false) {
        finish_hooks_.push_back(std::move(f));
        finish_on_interrupt_.push_back(on_interrupt);
    }

    // Ends run() after the current step as if end_time were reached (checkpoint, finish hooks);
    // for scenes with a stopping criterion (a bed at rest), called from a sync hook.
    void request_stop() noexcept { stop_requested_ = true; }

    [[nodiscard]] std::int64_t step_index() const noexcept { return step_; }

    [[nodiscard]] double time() const noexcept { return time_; }

    [[nodiscard]] double time_step() const noexcept { return dt_; }

    [[nodiscard]] double end_time() const noexcept { return end_time_; }

    // Builds the schedule (once) and applies thread settings.
    void prepare(const RunOptions& opt);
    // Drops this simulation's thread limit (oneTBB applies the smallest live limit process-wide).
    void release_threads() noexcept { thread_control_.reset(); }
    // One outer step, then the sync hooks that are due. observed = false: the caller will not
    // look at the state before the next step() or synchronize(), so the step may defer its
    // closing half kick to the next one (when no sync hook is due after it either).
    void step(bool observed = true);
    // Completes what the last step deferred (a no-op if nothing is): the state is then the
    // end-of-step state, bit for bit as if nothing had been deferred.
    void synchronize();
    // Steps until end_time with output; honours SIGINT. Throws PhysicsError on instability.
    RunStatus run(const RunOptions& opt);

    void write_checkpoint(const std::string& path);
    // Loads the state, the step and the time. With the checkpoint's time step the time goes on
    // as t = n dt, the uninterrupted run's value, bit for bit. A restart with another run.dt
    // (the checkpoint's t is not its n times the new dt) counts the time from the checkpoint
    // instead: t = t_ckpt + (n - n_ckpt) dt, and so do the end step and the output intervals.
    void load_checkpoint(const std::string& path);

    // A restart: the restart hooks' `before` (they see the state the parameters built), then
    // load_checkpoint, then their `after` (they see the loaded state). run() restarts this way,
    // and so does `fluidbed bench --restart`. A scene uses the pair for state that the checkpoint
    // holds but a restart's --set may change: it carries the new value over where that is
    // consistent, and throws a ConfigError where it is not, before anything is written.
    struct RestartHook {
        std::function<void(Simulation&)> before, after;
    };
    void add_restart_hook(RestartHook h) { restart_hooks_.push_back(std::move(h)); }
    void restart_from(const std::string& path);

    // Accumulated wall time in run()/step() and particle updates done, for throughput figures.
    [[nodiscard]] double particle_updates_done() const noexcept { return updates_done_; }

    // Set by the SIGINT handler; the loop finishes the current step, checkpoints and returns.
    static std::atomic<bool>& interrupt_flag();

private:
    void write_outputs(const std::string& dir, bool vtk);

    std::string scenario_;
    ParamSet params_;
    std::unique_ptr<World> world_;
    Schedule schedule_;
    double dt_ = 1e-6;
    double end_time_ = 0.0;
    double output_interval_ = 0.0;
    double vtk_interval_ = 0.0;
    double checkpoint_interval_ = 0.0;
    std::int64_t step_ = 0;
    double time_ = 0.0;
    // Time origin: t = time0_ + (step_ - step0_) dt_. (0, 0) unless a restart changed the time
    // step (run.dt): then the checkpoint's own step and time (see load_checkpoint).
    std::int64_t step0_ = 0;
    double time0_ = 0.0;
    bool prepared_ = false;
    bool initialized_ = false;
    bool stop_requested_ = false;
    double updates_done_ = 0.0;
    std::function<double(World&)> updates_;
    std::function<void(Simulation&)> initial_state_;
    std::vector<Probe> probes_;
    struct SyncHook {
        std::function<void(World&, std::int64_t)> fn;
        std::int64_t every = 1;
    };
    std::vector<SyncHook> sync_hooks_;
    std::vector<RestartHook> restart_hooks_;
    std::vector<std::function<void(Simulation&, const std::string&)>> finish_hooks_;
    std::vector<bool> finish_on_interrupt_; // per finish hook
    std::shared_ptr<void> thread_control_;
};

// Number of outer steps to reach `t` from 0 with step dt, robust to round-off (t = 0.3, dt = 1e-6).
[[nodiscard]] std::int64_t steps_for(double t, double dt) noexcept;

} // namespace fb
