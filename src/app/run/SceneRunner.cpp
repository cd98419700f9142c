#include "app/run/SceneRunner.hpp"

#include "app/run/Checkpoint.hpp"
#include "app/run/Figures.hpp"
#include "app/run/MovieScales.hpp"
#include "app/OutputFiles.hpp"
#include "app/run/ScenePictures.hpp"
#include "app/run/RelaxedState.hpp"
#include "app/run/SceneBuilder.hpp"
#include "app/run/Timetable.hpp"
#include "app/run/Trajectories.hpp"
#include "observe/Cracks.hpp"
#include "observe/TimeSeries.hpp"
#include "sim/Preparation.hpp"

#include <algorithm>
#include <charconv>
#include <csignal>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <map>
#include <sstream>
#include <stdexcept>

namespace grainreel::app {

namespace {

constexpr int kProgressSlices = 500;  // runUntil boundaries only; they do not touch the state

enum class RunEnd { Completed, Stalled, Interrupted };

/// When a run writes checkpoints (SceneRunner's writeCheckpoint).
struct CheckpointPlan {
    double interval = 0.0;           ///< s of simulated time; 0 = none
    std::function<bool()> alarmDue;  ///< the wall-clock alarm rang (taken by asking)
    std::function<void()> write;
};

/// Runs the engine to endTime in slices, reporting progress, until a stall or an interrupt
/// (interruptedBy() != 0; the engine was asked to stop at its current event). Checkpoints fall
/// on slice ends or where the engine stopped for the alarm: neither touches the trajectory.
RunEnd runWithProgress(sim::Engine& engine, double endTime, Progress& progress,
                       const std::function<int()>& interruptedBy, const CheckpointPlan* plan, RunPacer* pacer) {
    const double start = engine.now();
    // A pacer's limits are runUntil boundaries too, and pauses wait between events.
    double allowed = pacer ? pacer->wait(engine) : sim::kInfinity;
    const double interval = plan ? plan->interval : 0.0;
    // The checkpoint times k * interval, the first after now (a resumed run's start included).
    long next = interval > 0.0 ? static_cast<long>(std::floor(start / interval)) + 1 : 0;
    while (interval > 0.0 && next * interval <= start) ++next;
    const auto nextTime = [&] {
        return interval > 0.0 && next * interval < endTime ? next * interval : sim::kInfinity;
    };
    for (int k = 1; k <= kProgressSlices; ++k) {
        const double t = (k == kProgressSlices) ? endTime : start + (endTime - start) * k / kProgressSlices;
        while (true) {
            if (interruptedBy() != 0) return RunEnd::Interrupted;
            const double limit = std::min(t, nextTime());
            const double target = std::min(limit, allowed);
            const sim::RunStatus status = engine.runUntil(target);
            progress.update(engine.now(), engine.counters().events);
            if (status == sim::RunStatus::Stalled) return RunEnd::Stalled;
            if (status == sim::RunStatus::Stopped) {
                if (interruptedBy() != 0) return RunEnd::Interrupted;
                if (pacer && pacer->paused()) allowed = pacer->wait(engine);
                if (plan && plan->alarmDue()) plan->write();
                continue;
            }
            if (target < limit) {  // the pacer's limit
                allowed = pacer->wait(engine);
                continue;
            }
            if (target < t) {  // a checkpoint time
                plan->write();
                ++next;
                continue;
            }
            break;
        }
    }
    progress.finish(engine.now(), engine.counters().events);
    return RunEnd::Completed;
}

std::string timeStamp(double t) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "t = %.4g s", t);
    return buf;
}

/// state_t<T>.csv with the shortest digits that read back as t, so distinct times get
/// distinct names.
std::string dumpName(double t) {
    char buf[64];
    const auto result = std::to_chars(buf, buf + sizeof buf, t);
    return "state_t" + std::string(buf, result.ptr) + ".csv";
}

/// What the run after t = 0 starts from besides the engine, as the summary reports it.
struct Preparation {
    sim::RelaxOutcome relax;
    sim::Counters relaxCounters;
    double meanSpeedAfterRelax = 0.0;
    sim::Energies initial;
    double relaxSeconds = 0.0;
    double wallSecondsBefore = 0.0;  ///< spent by the runs this one resumes
    std::uint64_t checkpoints = 0;   ///< written so far, resumed runs included

    void write(sim::StateWriter& out) const {
        out.putTag("RUN ");
        out.put(relax.steady);
        out.put(relax.duration);
        out.put(relax.lastChange);
        out.put(relaxCounters);
        out.put(meanSpeedAfterRelax);
        out.put(initial);
        out.put(relaxSeconds);
        out.put(wallSecondsBefore);
        out.put(checkpoints);
    }
    void read(sim::StateReader& in) {
        in.expectTag("RUN ");
        relax.steady = in.get<bool>("relaxation");
        relax.duration = in.get<double>("relaxation");
        relax.lastChange = in.get<double>("relaxation");
        relaxCounters = in.get<sim::Counters>("relaxation counts");
        meanSpeedAfterRelax = in.get<double>("mean speed");
        initial = in.get<sim::Energies>("initial energies");
        relaxSeconds = in.get<double>("relaxation seconds");
        wallSecondsBefore = in.get<double>("wall seconds");
        checkpoints = in.get<std::uint64_t>("checkpoint count");
    }
};

/// The relaxation (elastic and smooth, every wall of the scene in place) and, at t = 0, the
/// rescale to the requested mean speed; prep gets the outcome and counts. Throws when a steady
/// relaxation never settles.
RunEnd relaxAndRescale(sim::Engine& engine, const scene::SceneSpec& spec, bool velocitiesGiven, double dmax,
                       ProgressStyle style, const std::function<int()>& interruptedBy, Preparation& prep,
                       RunPacer* pacer) {
    RunEnd end = RunEnd::Completed;
    engine.setElasticSmooth(true);
    if (spec.relax.mode == scene::RelaxMode::Fixed) {
        Progress progress(style, "relax", engine.now(), 0.0);
        end = runWithProgress(engine, 0.0, progress, interruptedBy, nullptr, pacer);
        prep.relax.steady = true;
        prep.relax.duration = spec.relax.duration;
    } else {
        sim::SteadyCriterion criterion;
        criterion.checkInterval = spec.relax.checkInterval;
        criterion.tolerance = spec.relax.tolerance;
        criterion.stableChecks = spec.relax.stableChecks;
        criterion.maxDuration = spec.relax.maxDuration;
        criterion.binHeight = spec.relax.binHeight > 0.0 ? spec.relax.binHeight : 5.0 * dmax;
        criterion.stopRequested = [&interruptedBy] { return interruptedBy() != 0; };
        prep.relax = sim::relaxUntilSteady(engine, criterion);
        if (interruptedBy() != 0) {
            end = RunEnd::Interrupted;
        } else if (!prep.relax.steady) {
            char buf[256];
            std::snprintf(buf, sizeof buf,
                          "%s: relax.mode = \"steady\": the profiles still changed by %.3g (> relax.tolerance = %.3g) "
                          "after relax.max_duration = %g s",
                          spec.sourcePath.c_str(), prep.relax.lastChange, spec.relax.tolerance, spec.relax.maxDuration);
            throw std::runtime_error(buf);
        } else {
            engine.resetClock(0.0);
        }
    }
    prep.relaxCounters = engine.counters();
    if (end == RunEnd::Completed) {
        if (!velocitiesGiven) {
            const double current = sim::meanSpeed(engine);
            if (current > 0.0) engine.scaleVelocities(spec.relax.meanSpeed / current);
        }
        prep.meanSpeedAfterRelax = sim::meanSpeed(engine);
        engine.setElasticSmooth(false);
    }
    return end;
}

/// The checkpoint that `grainreel run --resume` continues from. Throws std::runtime_error
/// saying why there is none.
LoadedCheckpoint checkpointToResume(const std::filesystem::path& dir, std::uint64_t hash,
                                    const std::string& sceneName) {
    std::string status;
    try {
        std::ifstream in(dir / "summary.json");
        if (in) status = nlohmann::json::parse(in).value("status", "");
    } catch (const std::exception&) {}
    if (status == "completed")
        throw std::runtime_error(dir.string() + ": the run there is complete (summary.json); nothing to resume");
    std::vector<std::string> warnings;
    std::optional<LoadedCheckpoint> found = newestCheckpoint(dir, hash, sceneName, warnings);
    for (const std::string& w : warnings) std::fprintf(stderr, "grainreel: warning: %s\n", w.c_str());
    if (!found)
        throw std::runtime_error(dir.string() + ": no valid checkpoint to resume from" +
                                 (warnings.empty() ? "" : " (see the warnings above)") +
                                 "; checkpoints are written every run.checkpoint_interval, every --checkpoint-every "
                                 "minutes and when a run after t = 0 is interrupted");
    return std::move(*found);
}

}  // namespace

RunReport runScene(const scene::SceneSpec& spec, const RunOptions& options) {
    using Clock = std::chrono::steady_clock;
    const auto began = Clock::now();
    RunReport report;
    report.outputDir = options.outputDir.empty() ? std::filesystem::path("out") / spec.name : options.outputDir;
    const std::uint64_t hash = sceneHash(options.resolvedScene, spec.start ? spec.start->file : "");

    // A resumed run takes its folder first: the checkpoint lies there.
    std::unique_ptr<OutputFiles> outputs;
    std::optional<LoadedCheckpoint> checkpoint;
    if (options.resume) {
        outputs = std::make_unique<OutputFiles>(report.outputDir);
        checkpoint = checkpointToResume(report.outputDir, hash, spec.name);
    }
    std::string noState;
    StateView savedBytes(checkpoint ? checkpoint->state : noState);
    std::istream savedState(&savedBytes);
    sim::StateReader saved(savedState);
    const bool resuming = checkpoint.has_value();

    // The engine: relaxed here (elastic and smooth, every wall of the scene in place), or as the
    // checkpoint left it.
    Preparation prep;
    std::optional<sim::Engine> engineHolder;
    InitialState init;
    const bool fixedRelax = spec.relax.mode == scene::RelaxMode::Fixed;
    std::optional<RelaxedState> fromFile;
    if (resuming) {
        prep.read(saved);
        engineHolder.emplace(sim::Engine::readState(saved));
    } else if (!options.relaxedState.empty()) {
        fromFile = readRelaxedState(options.relaxedState, preparationHash(spec));
        engineHolder.emplace(engineConfig(spec, largestDiameter(fromFile->particles)), fromFile->particles, 0.0);
    } else {
        init = initialState(spec);
        engineHolder.emplace(engineConfig(spec, largestDiameter(init.particles)), init.particles,
                             fixedRelax ? -spec.relax.duration : 0.0);
    }
    sim::Engine& engine = *engineHolder;
    double dmax = 0.0;
    for (int k = 0; k < engine.size(); ++k) dmax = std::max(dmax, engine.diameter(k));
    const sim::EngineConfig config = engineConfig(spec, dmax);
    if (!outputs) outputs = std::make_unique<OutputFiles>(report.outputDir);
    OutputFiles& out = *outputs;
    checkTrajectoryPaths(spec, out.dir());
    if (options.interrupts) {
        options.interrupts->addOutputFolder(report.outputDir);
        options.interrupts->setStopAction([&engine] { engine.requestStop(); });
    }
    if (options.pacer) options.pacer->attach(&engine);
    // Whatever way this returns, the watcher and the pacer no longer point at this engine.
    struct StopActionReset {
        Interrupts* interrupts;
        RunPacer* pacer;
        ~StopActionReset() {
            if (interrupts) {
                interrupts->setStopAction({});
                interrupts->setAlarm({});
            }
            if (pacer) pacer->attach(nullptr);
        }
    } stopActionReset{options.interrupts, options.pacer};
    const auto interruptedBy = [&options] {
        if (options.pacer && options.pacer->abandoned()) return SIGINT;
        return options.interrupts ? options.interrupts->signal() : 0;
    };
    out.open("scene.resolved.toml") << options.resolvedScene;

    RunEnd end = RunEnd::Completed;
    if (!resuming && fromFile) {
        prep.relax = fromFile->relax;
        prep.relaxCounters = fromFile->counters;
        prep.meanSpeedAfterRelax = fromFile->meanSpeedAfterRelax;
        prep.initial = engine.energies();
    } else if (!resuming) {
        end = relaxAndRescale(engine, spec, init.velocitiesGiven, dmax, options.progress, interruptedBy, prep,
                              options.pacer);
        prep.relaxSeconds = std::chrono::duration<double>(Clock::now() - began).count();
        if (end == RunEnd::Completed) {
            // Every run starts from an engine built afresh at t = 0, whether it relaxed itself or
            // read the relaxed state of a shared preparation: the two give the same run to the bit.
            const std::vector<sim::ParticleState> atZero = engine.states();
            engineHolder.emplace(config, atZero, 0.0);
            prep.initial = engine.energies();
        }
    }
    // scale = "run" for movies: a first pass over the run measures their colour ranges (a
    // resumed run has them from its checkpoint).
    std::vector<std::optional<double>> movieExtremes;
    bool interruptedInScalePass = false;
    if (end == RunEnd::Completed && !resuming && needsMovieScalePass(spec)) {
        auto measured = measureMovieExtremes(spec, config, engine, options.progress, interruptedBy);
        if (measured) {
            movieExtremes = std::move(*measured);
        } else {
            end = RunEnd::Interrupted;
            interruptedInScalePass = true;
        }
    }
    const bool relaxed = end == RunEnd::Completed;

    // Outputs the scene asks for, and only those; on resuming, each takes its state from the
    // checkpoint, in the order they wrote it.
    Timetable timetable(engine, resuming);
    std::unique_ptr<observe::TimeSeriesRecorder> series;
    std::vector<std::string> dumps;
    std::unique_ptr<ScenePictures> pictures;
    std::unique_ptr<Figures> figures;
    std::unique_ptr<Trajectories> trajectories;
    std::vector<std::string> warnings;
    std::uint64_t checkpointBytes = 0;
    double checkpointSeconds = 0.0, checkpointSecondsMax = 0.0;  // this process's, summed and largest
    long checkpointsHere = 0;
    if (relaxed) {
        scheduleBottomRemoval(spec, engine, timetable, resuming);
        if (resuming) saved.expectTag("SERI");
        if (resuming && saved.get<bool>("time series") != (spec.run.sampleInterval > 0.0))
            throw sim::corruptCheckpoint("time series");
        if (spec.run.sampleInterval > 0.0) {
            const double area = spec.container.height > 0.0 ? spec.container.width * spec.container.height : 0.0;
            std::ofstream& csv = out.open("timeseries.csv");
            if (resuming) csv << saved.getString("time series rows");
            series = std::make_unique<observe::TimeSeriesRecorder>(engine, csv, area, !resuming);
            engine.addObserver(series.get());
            if (resuming)
                series->readState(saved);
            else
                series->sample();  // t = 0 (its pressure column is 0: no interval yet)
            if (spec.run.sampleInterval <= spec.run.duration * (1.0 + 1e-12))
                timetable.add("samples", {1, std::min(spec.run.sampleInterval, spec.run.duration)},
                              Timetable::everyInterval(spec.run.sampleInterval, spec.run.duration),
                              [&series](const Timetable::Occurrence&) { series->sample(); });
        }
        // Each dump goes to its file when it is taken: memory stays bounded, and a run that
        // stops early keeps those it reached.
        std::vector<double> dumpTimes = spec.run.dumpTimes;
        if (const auto interval = spec.run.dumpInterval) {
            // k * interval, not a running sum, so that the times do not drift; clamped to the end
            // like the samples (k * interval may round past it).
            const auto count = static_cast<long>(std::floor(spec.run.duration / *interval * (1.0 + 1e-12)));
            for (long k = 1; k <= count; ++k) dumpTimes.push_back(std::min(k * *interval, spec.run.duration));
        }
        std::sort(dumpTimes.begin(), dumpTimes.end());
        dumpTimes.erase(std::unique(dumpTimes.begin(), dumpTimes.end()), dumpTimes.end());
        const auto writeDump = [&engine, &out, &dumps](double t) {
            const std::string name = dumpName(t);
            observe::writeStateCsv(engine, out.open(name));
            out.commitFile(name);
            dumps.push_back(name);
        };
        auto firstLater = dumpTimes.begin();
        while (firstLater != dumpTimes.end() && *firstLater <= 0.0) {
            if (!resuming) writeDump(*firstLater);
            ++firstLater;
        }
        dumpTimes.erase(dumpTimes.begin(), firstLater);
        if (!dumpTimes.empty())
            timetable.add("dumps", {0, dumpTimes.front()}, Timetable::listed(dumpTimes),
                          [writeDump](const Timetable::Occurrence& at) { writeDump(at.time); });
        if (resuming) {
            saved.expectTag("DUMP");
            dumps.resize(saved.getLength("dumps", 8));
            for (std::string& name : dumps) {
                name = saved.getString("dump");
                if (!out.adopt(name))
                    warnings.push_back((out.dir() / name).string() + ": this state dump, taken before the checkpoint, "
                                                                     "is missing");
            }
        }

        pictures = std::make_unique<ScenePictures>(spec, engine, timetable, out, options, movieExtremes);
        figures = std::make_unique<Figures>(spec, engine, timetable, out);
        pictures->shadeCracksWith(figures->crackCriteria());
        if (!spec.trajectories.empty())
            trajectories =
                std::make_unique<Trajectories>(spec, engine, timetable, out, [&pictures]() -> const std::vector<int>& {
                    return pictures->collisionCounts();
                });
        if (resuming) {
            pictures->readState(saved, warnings);
            figures->readState(saved);
            saved.expectTag("TRJS");
            if (saved.get<bool>("trajectories") != (trajectories != nullptr))
                throw sim::corruptCheckpoint("trajectories");
            if (trajectories) trajectories->readState(saved, warnings);
            timetable.readState(saved);
            // The checkpoints this run goes on from stay until newer ones replace them.
            for (const auto& [sequence, name] : checkpointFiles(out.dir()))
                if (sequence <= checkpoint->header.sequence) out.adopt(name);
        }

        // Checkpoints: every run.checkpoint_interval of simulated time, every --checkpoint-every
        // of wall time and at an interrupt, in the output folder; the last two are kept.
        const auto writeCheckpoint = [&] {
            const auto started = Clock::now();
            const std::uint64_t sequence = ++prep.checkpoints;
            const std::vector<std::string> parts = pictures->cut(sequence);
            CheckpointHeader header;
            header.build = buildIdentity();
            header.sceneName = spec.name;
            header.sceneHash = hash;
            header.sequence = sequence;
            header.simTime = engine.now();
            header.needs = parts;
            const std::string name = checkpointName(sequence);
            CheckpointStream stream(out.open(name), header);
            sim::StateWriter& w = stream.state();
            Preparation now = prep;
            now.wallSecondsBefore += std::chrono::duration<double>(Clock::now() - began).count();
            now.write(w);
            engine.writeState(w);
            w.putTag("SERI");
            w.put(series != nullptr);
            if (series) {
                w.putString(out.writtenSoFar("timeseries.csv"));
                series->writeState(w);
            }
            w.putTag("DUMP");
            w.put<std::uint64_t>(dumps.size());
            for (const std::string& dump : dumps) w.putString(dump);
            pictures->writeState(w);
            figures->writeState(w);
            w.putTag("TRJS");
            w.put(trajectories != nullptr);
            if (trajectories) trajectories->writeState(w);
            timetable.writeState(w);
            const std::uint64_t bytes = stream.finish();
            out.commitFile(name);
            for (const auto& [older, file] : checkpointFiles(out.dir()))
                if (older + 2 <= sequence) {
                    out.removeCommitted(file);
                    std::error_code ec;
                    std::filesystem::remove(out.dir() / file, ec);
                }
            checkpointBytes = bytes;
            const double took = std::chrono::duration<double>(Clock::now() - started).count();
            checkpointSeconds += took;
            checkpointSecondsMax = std::max(checkpointSecondsMax, took);
            ++checkpointsHere;
        };
        CheckpointPlan plan;
        plan.interval = spec.run.checkpointInterval.value_or(0.0);
        plan.alarmDue = [&options] {
            if (!options.interrupts || !options.interrupts->alarmDue()) return false;
            options.interrupts->takeAlarm();
            return true;
        };
        plan.write = writeCheckpoint;
        if (options.interrupts && options.checkpointEveryMinutes > 0.0)
            options.interrupts->setAlarm(std::chrono::duration_cast<Clock::duration>(
                std::chrono::duration<double>(60.0 * options.checkpointEveryMinutes)));

        Progress progress(options.progress, spec.name, engine.now(), spec.run.duration);
        end = runWithProgress(engine, spec.run.duration, progress, interruptedBy, &plan, options.pacer);
        if (end == RunEnd::Interrupted) writeCheckpoint();
    }
    const double wallSeconds = prep.wallSecondsBefore + std::chrono::duration<double>(Clock::now() - began).count();
    if (options.pacer) options.pacer->done(engine);

    // Counts are of the run after t = 0; the relaxation's are reported apart.
    // The engine counts from t = 0 (it was built afresh there); the relaxation's counts apart.
    const sim::Counters& relaxCounters = prep.relaxCounters;
    sim::Counters c = engine.counters();
    c.maxOverlap = std::max(c.maxOverlap, relaxCounters.maxOverlap);
    const sim::Energies final = engine.energies();
    auto& s = report.summary;
    s["scene"] = spec.name;
    s["seed"] = spec.seed;
    s["status"] = end == RunEnd::Completed ? "completed" : end == RunEnd::Stalled ? "stalled" : "interrupted";
    s["n_particles"] = engine.size();
    s["total_mass"] = engine.totalMass();
    s["gravity_z"] = config.gravity.y();
    s["events"] = c.events;
    s["collisions"] = c.collisions;
    s["wall_collisions"] = c.wallCollisions;
    s["tc"] = engine.config().tc;  // the cut-off used, s (run.tc = "auto" resolved)
    s["tc_collisions"] = c.tcCollisions;
    s["stale_events"] = c.staleEvents;
    s["cell_crossings"] = c.cellCrossings;
    s["sim_time"] = engine.now();
    s["wall_seconds"] = wallSeconds;
    s["relax_wall_seconds"] = prep.relaxSeconds;
    const double runSeconds = wallSeconds - prep.relaxSeconds;
    s["events_per_second"] = runSeconds > 0.0 ? double(c.events) / runSeconds : 0.0;
    s["relax_events"] = relaxCounters.events;
    s["relax_collisions"] = relaxCounters.collisions + relaxCounters.wallCollisions;
    s["max_overlap"] = c.maxOverlap;  // relaxation included
    s["relax_duration"] = prep.relax.duration;
    s["mean_speed_after_relax"] = prep.meanSpeedAfterRelax;
    s["e_trans_initial"] = prep.initial.translational;
    s["e_rot_initial"] = prep.initial.rotational;
    s["e_pot_initial"] = prep.initial.potential;
    s["e_trans"] = final.translational;
    s["e_rot"] = final.rotational;
    s["e_pot"] = final.potential;
    if (prep.checkpoints > 0) {
        s["checkpoints"] = prep.checkpoints;
        if (checkpointsHere > 0) {
            s["checkpoint_bytes"] = checkpointBytes;                        // the last one this process wrote
            s["checkpoint_seconds"] = checkpointSeconds / checkpointsHere;  // mean
            s["checkpoint_seconds_max"] = checkpointSecondsMax;
        }
    }
    if (resuming) s["resumed_from"] = checkpoint->file.filename().string();
    if (fromFile) s["relaxed_from"] = options.relaxedState.string();
    s["preparation_hash"] = hashText(preparationHash(spec));
    s["outputs"] = nlohmann::ordered_json::array();
    s["outputs"].push_back("scene.resolved.toml");
    if (series) s["outputs"].push_back("timeseries.csv");
    for (const std::string& name : dumps) s["outputs"].push_back(name);
    std::string unreached;
    if (end == RunEnd::Stalled) {
        report.stalled = true;
        report.stallMessage = engine.stallReport().describe();
        s["stall"] = report.stallMessage;
        unreached = "stalled at " + timeStamp(engine.now());
    } else if (end == RunEnd::Interrupted) {
        report.interruptedBy = interruptedBy();
        s["signal"] = report.interruptedBy == SIGINT ? "SIGINT" : "SIGTERM";
        s["phase"] = relaxed ? "run" : interruptedInScalePass ? "movie scale" : "relaxation";
        unreached = "interrupted at " + timeStamp(engine.now());
    }
    if (pictures) {
        pictures->finish(unreached);
        if (end == RunEnd::Completed) pictures->removeParts();
        for (const std::string& name : pictures->outputs()) s["outputs"].push_back(name);
        s["frames_rendered"] = pictures->framesRendered();
        s["movies"] = pictures->movieLayouts();
        if (!pictures->dropped().empty()) s["not_written"] = pictures->dropped();
    }
    if (figures) {
        figures->finish(options.glBackend);
        for (const std::string& name : figures->outputs()) s["outputs"].push_back(name);
    }
    if (trajectories) {
        trajectories->finish();
        for (const std::string& name : trajectories->outputs()) s["outputs"].push_back(name);
    }
    out.open("summary.json") << s.dump(2) << '\n';
    out.commit();
    for (const std::string& warning : warnings) std::fprintf(stderr, "grainreel: warning: %s\n", warning.c_str());
    for (const std::string& warning : out.warnings()) std::fprintf(stderr, "grainreel: %s\n", warning.c_str());
    return report;
}

double relaxScene(const scene::SceneSpec& spec, const std::filesystem::path& file, const RunOptions& options) {
    const auto began = std::chrono::steady_clock::now();
    InitialState init = initialState(spec);
    const double dmax = largestDiameter(init.particles);
    const bool fixedRelax = spec.relax.mode == scene::RelaxMode::Fixed;
    sim::Engine engine(engineConfig(spec, dmax), init.particles, fixedRelax ? -spec.relax.duration : 0.0);
    if (options.interrupts) options.interrupts->setStopAction([&engine] { engine.requestStop(); });
    struct StopActionReset {
        Interrupts* interrupts;
        ~StopActionReset() {
            if (interrupts) interrupts->setStopAction({});
        }
    } reset{options.interrupts};
    const auto interruptedBy = [&options] { return options.interrupts ? options.interrupts->signal() : 0; };
    Preparation prep;
    if (relaxAndRescale(engine, spec, init.velocitiesGiven, dmax, options.progress, interruptedBy, prep, nullptr) !=
        RunEnd::Completed)
        throw std::runtime_error("interrupted in the relaxation: nothing written");
    RelaxedState state;
    state.particles = engine.states();
    state.relax = prep.relax;
    state.counters = prep.relaxCounters;
    state.meanSpeedAfterRelax = prep.meanSpeedAfterRelax;
    state.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
    state.preparationHash = preparationHash(spec);
    writeRelaxedState(file, state);
    return state.seconds;
}

}  // namespace grainreel::app
