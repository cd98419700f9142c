#pragma once
/// Runs a scene: preparation (lattice, velocities, relaxation), the run after t = 0 with the
/// scheduled changes, and the outputs the scene asks for.

#include "app/Interrupts.hpp"
#include "app/Progress.hpp"
#include "scene/SceneSpec.hpp"
#include "sim/Engine.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace grainreel::app {

/// Lets a caller on another thread run a scene in steps (the Python module). The run thread
/// calls wait() between events, where the engine may be read; it returns when the run may go on.
/// Pausing never changes the trajectory: a pause is a runUntil boundary or a requested stop.
class RunPacer {
public:
    virtual ~RunPacer() = default;
    /// The engine the run uses (null once runScene returns): the one to ask to stop.
    virtual void attach(sim::Engine* engine) = 0;
    /// Blocks the run thread until the run may go past engine.now(); returns how far it may go.
    virtual double wait(const sim::Engine& engine) = 0;
    /// After the engine stopped at a request: whether the caller asked for it (wait comes next).
    virtual bool paused() = 0;
    /// The run ended (completed, stalled or interrupted), before the outputs are written.
    virtual void done(const sim::Engine& engine) = 0;
    /// The caller gave the run up: it ends as a run interrupted by SIGINT does (outputs so far, a
    /// checkpoint), at once where wait() returns.
    virtual bool abandoned() = 0;
};

struct RunOptions {
    std::filesystem::path outputDir;  ///< empty: out/<scene name>
    ProgressStyle progress = ProgressStyle::Quiet;
    std::string resolvedScene;  ///< scene.resolved.toml's text
    std::string glBackend;      ///< --gl: overrides the scene's [render] backend when not empty
    /// SIGINT/SIGTERM: the first stops the run at its current event and the outputs so far are
    /// written (RunReport::interruptedBy). Null: signals are not caught.
    Interrupts* interrupts = nullptr;
    /// --resume: continue from the newest valid checkpoint in outputDir (docs/checkpoints.md).
    bool resume = false;
    /// --checkpoint-every: a checkpoint every this many minutes of wall time; 0 = none (needs
    /// interrupts, whose thread keeps the time).
    double checkpointEveryMinutes = 0.0;
    /// --relaxed: start at t = 0 from this relaxed state (grainreel relax) instead of relaxing.
    std::filesystem::path relaxedState;
    /// Null: the run goes to its end at once.
    RunPacer* pacer = nullptr;
};

struct RunReport {
    bool stalled = false;
    std::string stallMessage;
    int interruptedBy = 0;  ///< the signal that stopped the run, or 0
    std::filesystem::path outputDir;
    nlohmann::ordered_json summary;
};

/// Throws std::runtime_error (bad start file, relaxation that never settles, unwritable
/// output) or std::invalid_argument (impossible set-up, e.g. overlapping particles); nothing is
/// left in the output folder then. A stall is not an exception: the outputs up to the stall are
/// written and the report says so.
RunReport runScene(const scene::SceneSpec& spec, const RunOptions& options);

/// `grainreel relax`: the preparation alone, written as a relaxed state (app/run/RelaxedState.hpp)
/// to file and file.json. Returns its wall seconds; throws as runScene does, and when
/// interrupted (nothing is written then).
double relaxScene(const scene::SceneSpec& spec, const std::filesystem::path& file, const RunOptions& options);

}  // namespace grainreel::app
