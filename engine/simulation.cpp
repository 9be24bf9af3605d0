#include "engine/simulation.hpp"

#include "components/world_params.hpp"
#include "engine/checkpoint.hpp"
#include "engine/errors.hpp"
#include "engine/io/csv.hpp"
#include "engine/io/vtk.hpp"

#include <spdlog/spdlog.h>
#include <tbb/global_control.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace fb {

namespace fs = std::filesystem;

std::int64_t steps_for(double t, double dt) noexcept {
    return static_cast<std::int64_t>(std::llround(t / dt));
}

std::atomic<bool>& Simulation::interrupt_flag() {
    static std::atomic<bool> flag{false};
    return flag;
}

Simulation::Simulation(std::string scenario, ParamSet params)
    : scenario_(std::move(scenario)), params_(std::move(params)),
      world_(std::make_unique<World>()), schedule_(*world_, "step") {}

void Simulation::prepare(const RunOptions& opt) {
    if (opt.threads > 0)
        thread_control_ = std::make_shared<tbb::global_control>(
            tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(opt.threads));
    if (!prepared_) {
        schedule_.build();
        prepared_ = true;
    }
    schedule_.set_serial(opt.serial);
}

void Simulation::initialize() {
    if (initialized_)
        return;
    initialized_ = true; // before the call: the initial state may itself load a checkpoint
    if (initial_state_)
        initial_state_(*this);
}

void Simulation::step(bool observed) {
    if (!initialized_)
        initialize();
    StepContext ctx;
    ctx.step = step_;
    ctx.time = time_;
    ctx.dt = dt_;
    bool hook_due = false;
    for (const auto& h : sync_hooks_)
        hook_due = hook_due || (step_ + 1) % h.every == 0;
    ctx.defer_kick = !observed && !hook_due;
    if (schedule_.serial())
        schedule_.run_step_serial(ctx);
    else
        schedule_.run_step(ctx);
    ++step_;
    // Time from the step count, not by summation, so long runs do not drift.
    // With the origin at (0, 0) this is n dt to the bit (0.0 + x == x).
    time_ = time0_ + static_cast<double>(step_ - step0_) * dt_;
    for (auto& h : sync_hooks_)
        if (step_ % h.every == 0)
            h.fn(*world_, step_);
    if (updates_)
        updates_done_ += updates_(*world_);
}

void Simulation::synchronize() {
    if (!world_->has<PendingKick>())
        return;
    auto& pending = world_->get<PendingKick>();
    if (!pending.apply)
        return;
    const auto apply = std::move(pending.apply);
    pending.apply = nullptr;
    apply();
}

void Simulation::write_checkpoint(const std::string& path) {
    synchronize(); // a checkpoint holds the end-of-step state, whoever asks for it
    CheckpointHeader h;
    h.version = checkpoint_format_version;
    h.scenario = scenario_;
    h.params_toml = params_.to_toml();
    h.step = step_;
    h.time = time_;
    fb::write_checkpoint(path, *world_, h);
}

void Simulation::restart_from(const std::string& path) {
    for (const auto& h : restart_hooks_)
        if (h.before)
            h.before(*this);
    load_checkpoint(path);
    for (const auto& h : restart_hooks_)
        if (h.after)
            h.after(*this);
}

void Simulation::load_checkpoint(const std::string& path) {
    const CheckpointHeader hdr = read_checkpoint_header(path);
    if (hdr.scenario != scenario_)
        throw CheckpointError("checkpoint '" + path + "' belongs to scenario '" + hdr.scenario +
                              "', not '" + scenario_ + "'");
    const CheckpointHeader h = read_checkpoint(path, *world_);
    if (world_->has<PendingKick>()) // a half kick pending from before belongs to the old state
        world_->get<PendingKick>().apply = nullptr;
    initialized_ = true;
    step_ = h.step;
    time_ = h.time;
    // Before this, a restart with a changed run.dt took t = n dt with the new dt: a bed
    // fluidized to t = 0.1 s in 10 000 steps of 1e-5 s restarted at "t = 0.2 s" with 2e-5 s.
    const bool same_dt = static_cast<double>(h.step) * dt_ == h.time;
    step0_ = same_dt ? 0 : h.step;
    time0_ = same_dt ? 0.0 : h.time;
}

void Simulation::write_outputs(const std::string& dir, bool vtk) {
    if (!vtk)
        return;
    char name[64];
    std::snprintf(name, sizeof name, "particles_%09lld.vtk", static_cast<long long>(step_));
    if (world_->particles().size() > 0)
        write_particles_vtk((fs::path(dir) / "vtk" / name).string(), *world_, time_);
    if (world_->has<Grid>() && world_->cells().size() > 0) {
        std::snprintf(name, sizeof name, "cells_%09lld.vtk", static_cast<long long>(step_));
        write_cells_vtk((fs::path(dir) / "vtk" / name).string(), *world_, world_->get<Grid>(),
                        time_);
    }
}

namespace {
extern "C" void on_sigint(int) { Simulation::interrupt_flag().store(true); }

std::string fmt_duration(double s) {
    char b[32];
    const long t = static_cast<long>(s);
    std::snprintf(b, sizeof b, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
    return b;
}
} // namespace

RunStatus Simulation::run(const RunOptions& opt) {
    prepare(opt);
    const bool files = !opt.out_dir.empty();
    const fs::path dir = opt.out_dir;
    if (!opt.restart.empty())
        restart_from(opt.restart);
    else
        initialize();
    std::unique_ptr<CsvSeries> csv;
    if (files) {
        fs::create_directories(dir / "vtk");
        fs::create_directories(dir / "checkpoints");
        std::ofstream(dir / "params.toml") << "# scenario: " << scenario_ << "\n"
                                           << params_.to_toml();
        std::vector<std::string> cols{"step", "time [s]"};
        for (const auto& p : probes_)
            cols.push_back(p.name);
        // On a restart the rows after the checkpoint's step are written again: drop the old ones.
        csv = std::make_unique<CsvSeries>((dir / "series.csv").string(), cols,
                                          !opt.restart.empty(), static_cast<double>(step_));
    }
    auto sample = [&] {
        if (!csv)
            return;
        std::vector<double> row{static_cast<double>(step_), time_};
        for (auto& p : probes_)
            row.push_back(p.eval(*world_));
        csv->row(row);
        csv->flush();
    };
    const std::int64_t last = step0_ + steps_for(end_time_ - time0_, dt_);
    auto every = [&](double interval) {
        return interval > 0 ? std::max<std::int64_t>(1, steps_for(interval, dt_)) : 0;
    };
    const std::int64_t out_every = every(output_interval_);
    const std::int64_t vtk_every = every(vtk_interval_);
    const std::int64_t ckpt_every = every(checkpoint_interval_);
    const fs::path latest = dir / "checkpoints" / "latest.ckpt";

    auto checkpoint = [&] {
        if (!files)
            return;
        // Keep the previous good checkpoint until the new one is safely on disk.
        const fs::path prev = dir / "checkpoints" / "previous.ckpt";
        if (fs::exists(latest))
            fs::rename(latest, prev);
        write_checkpoint(latest.string());
    };
    const std::int64_t resume_every = opt.resume_file.empty() ? 0 : every(opt.resume_interval);
    auto write_resume = [&] {
        if (opt.resume_file.empty())
            return;
        const std::string tmp = opt.resume_file + ".tmp";
        write_checkpoint(tmp);
        fs::rename(tmp, opt.resume_file);
    };

    if (opt.restart.empty()) {
        sample();
        if (files)
            write_outputs(dir.string(), vtk_every > 0);
    }
    interrupt_flag().store(false);
    auto old_handler = std::signal(SIGINT, on_sigint);
    const auto wall0 = std::chrono::steady_clock::now();
    auto last_report = wall0;
    const std::int64_t first = step_;
    const double updates0 = updates_done_;
    RunStatus status = RunStatus::finished;
    try {
        // Whether anything below looks at the state after the step that ends at step count n.
        auto observed = [&](std::int64_t n) {
            const std::int64_t r = n - step0_;
            auto at = [r](std::int64_t each) { return each > 0 && r % each == 0; };
            return n >= last || at(out_every) || at(vtk_every) || at(ckpt_every) ||
                   at(resume_every);
        };
        while (step_ < last) {
            step(observed(step_ + 1));
            if (out_every && (step_ - step0_) % out_every == 0)
                sample();
            if (files && vtk_every && (step_ - step0_) % vtk_every == 0)
                write_outputs(dir.string(), true);
            if (ckpt_every && (step_ - step0_) % ckpt_every == 0)
                checkpoint();
            if (resume_every && (step_ - step0_) % resume_every == 0)
                write_resume();
            const auto now = std::chrono::steady_clock::now();
            const double since = std::chrono::duration<double>(now - last_report).count();
            if (!opt.quiet && since >= opt.progress_seconds) {
                last_report = now;
                const double wall = std::chrono::duration<double>(now - wall0).count();
                const double frac = static_cast<double>(step_ - first) /
                                    static_cast<double>(std::max<std::int64_t>(1, last - first));
                spdlog::info("t = {:.6f} / {:.6f} s | wall {} | ETA {} | {:.3g} particle-steps/s",
                             time_, end_time_, fmt_duration(wall),
                             fmt_duration(frac > 0 ? wall * (1 - frac) / frac : 0),
                             (updates_done_ - updates0) / std::max(wall, 1e-9));
            }
            if (interrupt_flag().load()) {
                spdlog::warn("interrupted at step {} (t = {} s): writing checkpoint", step_, time_);
                status = RunStatus::interrupted;
                write_resume();
                break;
            }
            if (stop_requested_) {
                stop_requested_ = false;
                break;
            }
        }
    } catch (const PhysicsError& e) {
        std::signal(SIGINT, old_handler);
        spdlog::error("run stopped: {}", e.what());
        if (files)
            spdlog::error("the last good checkpoint is kept: {}", latest.string());
        throw;
    }
    std::signal(SIGINT, old_handler);
    // Whole again for the finish hooks: after an interrupt the last step may have deferred (the
    // checkpoints synchronize on their own, write_checkpoint).
    synchronize();
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    if (!opt.quiet)
        spdlog::info("{} steps in {:.2f} s wall ({:.3g} particle-steps/s)", step_ - first, wall,
                     (updates_done_ - updates0) / std::max(wall, 1e-9));
    checkpoint();
    for (std::size_t i = 0; i < finish_hooks_.size(); ++i)
        if (status == RunStatus::finished || finish_on_interrupt_[i])
            finish_hooks_[i](*this, opt.out_dir);
    release_threads();
    return status;
}

} // namespace fb
