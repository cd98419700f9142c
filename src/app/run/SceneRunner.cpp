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

/// Points the signal watcher and the pacer at a run's engine, and away from it however the run
/// ends.
class EngineHooks {
public:
    EngineHooks(sim::Engine& engine, Interrupts* interrupts, RunPacer* pacer)
        : m_interrupts(interrupts), m_pacer(pacer) {
        if (m_interrupts) m_interrupts->setStopAction([&engine] { engine.requestStop(); });
        if (m_pacer) m_pacer->attach(&engine);
    }
    ~EngineHooks() {
        if (m_interrupts) {
            m_interrupts->setStopAction({});
            m_interrupts->setAlarm({});
        }
        if (m_pacer) m_pacer->attach(nullptr);
    }
    EngineHooks(const EngineHooks&) = delete;
    EngineHooks& operator=(const EngineHooks&) = delete;

private:
    Interrupts* m_interrupts;
    RunPacer* m_pacer;
};

/// One run of a scene, in the order it happens: the output folder (and a checkpoint to resume),
/// the engine, the preparation up to t = 0, the outputs the scene asks for, the run after t = 0
/// with its checkpoints, and the summary. Its members are declared in the order they come to
/// be, so they go in the reverse: the pictures' thread stops before the engine it reads.
class SceneRun {
public:
    SceneRun(const scene::SceneSpec& spec, const RunOptions& options)
        : m_spec(spec), m_options(options), m_began(Clock::now()),
          m_hash(sceneHash(options.resolvedScene, spec.start ? spec.start->file : "")) {
        m_report.outputDir = options.outputDir.empty() ? std::filesystem::path("out") / spec.name : options.outputDir;
    }

    RunReport execute() {
        openOrResume();
        buildEngine();
        if (m_options.interrupts) m_options.interrupts->addOutputFolder(m_report.outputDir);
        m_hooks.emplace(engine(), m_options.interrupts, m_options.pacer);
        m_out->open("scene.resolved.toml") << m_options.resolvedScene;
        RunEnd end = prepare();
        if (end == RunEnd::Completed) end = measureMovieScales();
        m_relaxed = end == RunEnd::Completed;
        if (m_relaxed) {
            wireOutputs();
            end = runAfterZero();
        }
        const double wallSeconds = m_prep.wallSecondsBefore + secondsSince(m_began);
        if (m_options.pacer) m_options.pacer->done(engine());
        writeSummary(end, wallSeconds);
        return std::move(m_report);
    }

private:
    using Clock = std::chrono::steady_clock;
    static double secondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
    sim::Engine& engine() { return *m_engine; }
    int interruptedBy() const {
        if (m_options.pacer && m_options.pacer->abandoned()) return SIGINT;
        return m_options.interrupts ? m_options.interrupts->signal() : 0;
    }
    std::function<int()> interruptedByFunction() const {
        return [this] { return interruptedBy(); };
    }

    /// A resumed run takes its folder first: the checkpoint lies there.
    void openOrResume() {
        if (!m_options.resume) return;
        m_out = std::make_unique<OutputFiles>(m_report.outputDir);
        m_checkpoint = checkpointToResume(m_report.outputDir, m_hash, m_spec.name);
        m_savedBytes.emplace(m_checkpoint->state);
        m_savedStream.emplace(&*m_savedBytes);
        m_saved.emplace(*m_savedStream);
    }
    bool resuming() const { return m_checkpoint.has_value(); }

    /// The engine: as the checkpoint left it, from a relaxed state's file, or built to relax here
    /// (elastic and smooth, every wall of the scene in place).
    void buildEngine() {
        const bool fixedRelax = m_spec.relax.mode == scene::RelaxMode::Fixed;
        if (resuming()) {
            m_prep.read(*m_saved);
            m_engine.emplace(sim::Engine::readState(*m_saved));
        } else if (!m_options.relaxedState.empty()) {
            m_fromFile = readRelaxedState(m_options.relaxedState, preparationHash(m_spec));
            m_engine.emplace(engineConfig(m_spec, largestDiameter(m_fromFile->particles)), m_fromFile->particles, 0.0);
        } else {
            m_init = initialState(m_spec);
            m_engine.emplace(engineConfig(m_spec, largestDiameter(m_init.particles)), m_init.particles,
                             fixedRelax ? -m_spec.relax.duration : 0.0);
        }
        for (int k = 0; k < engine().size(); ++k) m_dmax = std::max(m_dmax, engine().diameter(k));
        m_config = engineConfig(m_spec, m_dmax);
        if (!m_out) m_out = std::make_unique<OutputFiles>(m_report.outputDir);
        checkTrajectoryPaths(m_spec, m_out->dir());
    }

    /// Up to t = 0: the relaxed state read, or the relaxation and rescale run here.
    RunEnd prepare() {
        if (resuming()) return RunEnd::Completed;
        if (m_fromFile) {
            m_prep.relax = m_fromFile->relax;
            m_prep.relaxCounters = m_fromFile->counters;
            m_prep.meanSpeedAfterRelax = m_fromFile->meanSpeedAfterRelax;
            m_prep.initial = engine().energies();
            return RunEnd::Completed;
        }
        const RunEnd end = relaxAndRescale(engine(), m_spec, m_init.velocitiesGiven, m_dmax, m_options.progress,
                                           interruptedByFunction(), m_prep, m_options.pacer);
        m_prep.relaxSeconds = secondsSince(m_began);
        if (end == RunEnd::Completed) {
            // Every run starts from an engine built afresh at t = 0, whether it relaxed itself or
            // read the relaxed state of a shared preparation: the two give the same run to the bit.
            const std::vector<sim::ParticleState> atZero = engine().states();
            m_engine.emplace(m_config, atZero, 0.0);
            m_prep.initial = engine().energies();
        }
        return end;
    }

    /// scale = "run" for movies: a first pass over the run measures their colour ranges (a
    /// resumed run has them from its checkpoint).
    RunEnd measureMovieScales() {
        if (resuming() || !needsMovieScalePass(m_spec)) return RunEnd::Completed;
        auto measured = measureMovieExtremes(m_spec, m_config, engine(), m_options.progress, interruptedByFunction());
        if (!measured) {
            m_interruptedInScalePass = true;
            return RunEnd::Interrupted;
        }
        m_movieExtremes = std::move(*measured);
        return RunEnd::Completed;
    }

    /// The outputs the scene asks for, and only those; on resuming, each takes its state from
    /// the checkpoint, in the order they wrote it.
    void wireOutputs() {
        m_timetable.emplace(engine(), resuming());
        scheduleBottomRemoval(m_spec, engine(), *m_timetable, resuming());
        wireTimeSeries();
        wireDumps();
        m_pictures =
            std::make_unique<ScenePictures>(m_spec, engine(), *m_timetable, *m_out, m_options, m_movieExtremes);
        m_figures = std::make_unique<Figures>(m_spec, engine(), *m_timetable, *m_out);
        m_pictures->shadeCracksWith(m_figures->crackCriteria());
        if (!m_spec.trajectories.empty())
            m_trajectories = std::make_unique<Trajectories>(
                m_spec, engine(), *m_timetable, *m_out,
                [this]() -> const std::vector<int>& { return m_pictures->collisionCounts(); });
        if (resuming()) readObserverStates();
    }

    void wireTimeSeries() {
        if (resuming()) m_saved->expectTag("SERI");
        if (resuming() && m_saved->get<bool>("time series") != (m_spec.run.sampleInterval > 0.0))
            throw sim::corruptCheckpoint("time series");
        if (m_spec.run.sampleInterval <= 0.0) return;
        const double area = m_spec.container.height > 0.0 ? m_spec.container.width * m_spec.container.height : 0.0;
        std::ofstream& csv = m_out->open("timeseries.csv");
        if (resuming()) csv << m_saved->getString("time series rows");
        m_series = std::make_unique<observe::TimeSeriesRecorder>(engine(), csv, area, !resuming());
        engine().addObserver(m_series.get());
        if (resuming())
            m_series->readState(*m_saved);
        else
            m_series->sample();  // t = 0 (its pressure column is 0: no interval yet)
        if (m_spec.run.sampleInterval <= m_spec.run.duration * (1.0 + 1e-12))
            m_timetable->add("samples", {1, std::min(m_spec.run.sampleInterval, m_spec.run.duration)},
                             Timetable::everyInterval(m_spec.run.sampleInterval, m_spec.run.duration),
                             [this](const Timetable::Occurrence&) { m_series->sample(); });
    }

    /// Each dump goes to its file when it is taken: memory stays bounded, and a run that stops
    /// early keeps those it reached.
    void wireDumps() {
        std::vector<double> dumpTimes = m_spec.run.dumpTimes;
        if (const auto interval = m_spec.run.dumpInterval) {
            // k * interval, not a running sum, so that the times do not drift; clamped to the end
            // like the samples (k * interval may round past it).
            const auto count = static_cast<long>(std::floor(m_spec.run.duration / *interval * (1.0 + 1e-12)));
            for (long k = 1; k <= count; ++k) dumpTimes.push_back(std::min(k * *interval, m_spec.run.duration));
        }
        std::sort(dumpTimes.begin(), dumpTimes.end());
        dumpTimes.erase(std::unique(dumpTimes.begin(), dumpTimes.end()), dumpTimes.end());
        auto firstLater = dumpTimes.begin();
        while (firstLater != dumpTimes.end() && *firstLater <= 0.0) {
            if (!resuming()) writeDump(*firstLater);
            ++firstLater;
        }
        dumpTimes.erase(dumpTimes.begin(), firstLater);
        if (!dumpTimes.empty())
            m_timetable->add("dumps", {0, dumpTimes.front()}, Timetable::listed(dumpTimes),
                             [this](const Timetable::Occurrence& at) { writeDump(at.time); });
        if (!resuming()) return;
        m_saved->expectTag("DUMP");
        m_dumps.resize(m_saved->getLength("dumps", 8));
        for (std::string& name : m_dumps) {
            name = m_saved->getString("dump");
            if (!m_out->adopt(name))
                m_warnings.push_back((m_out->dir() / name).string() +
                                     ": this state dump, taken before the checkpoint, is missing");
        }
    }
    void writeDump(double t) {
        const std::string name = dumpName(t);
        observe::writeStateCsv(engine(), m_out->open(name));
        m_out->commitFile(name);
        m_dumps.push_back(name);
    }

    void readObserverStates() {
        sim::StateReader& saved = *m_saved;
        m_pictures->readState(saved, m_warnings);
        m_figures->readState(saved);
        saved.expectTag("TRJS");
        if (saved.get<bool>("trajectories") != (m_trajectories != nullptr))
            throw sim::corruptCheckpoint("trajectories");
        if (m_trajectories) m_trajectories->readState(saved, m_warnings);
        m_timetable->readState(saved);
        // The checkpoints this run goes on from stay until newer ones replace them.
        for (const auto& [sequence, name] : checkpointFiles(m_out->dir()))
            if (sequence <= m_checkpoint->header.sequence) m_out->adopt(name);
    }

    /// The run after t = 0, with checkpoints every run.checkpoint_interval of simulated time,
    /// every --checkpoint-every of wall time and at an interrupt.
    RunEnd runAfterZero() {
        CheckpointPlan plan;
        plan.interval = m_spec.run.checkpointInterval.value_or(0.0);
        plan.alarmDue = [this] {
            if (!m_options.interrupts || !m_options.interrupts->alarmDue()) return false;
            m_options.interrupts->takeAlarm();
            return true;
        };
        plan.write = [this] { writeCheckpoint(); };
        if (m_options.interrupts && m_options.checkpointEveryMinutes > 0.0)
            m_options.interrupts->setAlarm(std::chrono::duration_cast<Clock::duration>(
                std::chrono::duration<double>(60.0 * m_options.checkpointEveryMinutes)));
        Progress progress(m_options.progress, m_spec.name, engine().now(), m_spec.run.duration);
        const RunEnd end =
            runWithProgress(engine(), m_spec.run.duration, progress, interruptedByFunction(), &plan, m_options.pacer);
        if (end == RunEnd::Interrupted) writeCheckpoint();
        return end;
    }

    /// In the output folder; the last two are kept.
    void writeCheckpoint() {
        const auto started = Clock::now();
        const std::uint64_t sequence = ++m_prep.checkpoints;
        const std::vector<std::string> parts = m_pictures->cut(sequence);
        CheckpointHeader header;
        header.build = buildIdentity();
        header.sceneName = m_spec.name;
        header.sceneHash = m_hash;
        header.sequence = sequence;
        header.simTime = engine().now();
        header.needs = parts;
        const std::string name = checkpointName(sequence);
        CheckpointStream stream(m_out->open(name), header);
        sim::StateWriter& w = stream.state();
        Preparation now = m_prep;
        now.wallSecondsBefore += secondsSince(m_began);
        now.write(w);
        engine().writeState(w);
        w.putTag("SERI");
        w.put(m_series != nullptr);
        if (m_series) {
            w.putString(m_out->writtenSoFar("timeseries.csv"));
            m_series->writeState(w);
        }
        w.putTag("DUMP");
        w.put<std::uint64_t>(m_dumps.size());
        for (const std::string& dump : m_dumps) w.putString(dump);
        m_pictures->writeState(w);
        m_figures->writeState(w);
        w.putTag("TRJS");
        w.put(m_trajectories != nullptr);
        if (m_trajectories) m_trajectories->writeState(w);
        m_timetable->writeState(w);
        const std::uint64_t bytes = stream.finish();
        m_out->commitFile(name);
        for (const auto& [older, file] : checkpointFiles(m_out->dir()))
            if (older + 2 <= sequence) {
                m_out->removeCommitted(file);
                std::error_code ec;
                std::filesystem::remove(m_out->dir() / file, ec);
            }
        m_checkpointBytes = bytes;
        const double took = secondsSince(started);
        m_checkpointSeconds += took;
        m_checkpointSecondsMax = std::max(m_checkpointSecondsMax, took);
        ++m_checkpointsHere;
    }

    /// summary.json, the pictures, figures and trajectories finished, the folder committed.
    void writeSummary(RunEnd end, double wallSeconds) {
        // The engine counts from t = 0 (it was built afresh there); the relaxation's counts apart.
        const sim::Counters& relaxCounters = m_prep.relaxCounters;
        sim::Counters c = engine().counters();
        c.maxOverlap = std::max(c.maxOverlap, relaxCounters.maxOverlap);
        const sim::Energies final = engine().energies();
        auto& s = m_report.summary;
        s["scene"] = m_spec.name;
        s["seed"] = m_spec.seed;
        s["status"] = end == RunEnd::Completed ? "completed" : end == RunEnd::Stalled ? "stalled" : "interrupted";
        s["n_particles"] = engine().size();
        s["total_mass"] = engine().totalMass();
        s["gravity_z"] = m_config.gravity.y();
        s["events"] = c.events;
        s["collisions"] = c.collisions;
        s["wall_collisions"] = c.wallCollisions;
        s["tc"] = engine().config().tc;  // the cut-off used, s (run.tc = "auto" resolved)
        s["tc_collisions"] = c.tcCollisions;
        s["stale_events"] = c.staleEvents;
        s["cell_crossings"] = c.cellCrossings;
        s["sim_time"] = engine().now();
        s["wall_seconds"] = wallSeconds;
        s["relax_wall_seconds"] = m_prep.relaxSeconds;
        const double runSeconds = wallSeconds - m_prep.relaxSeconds;
        s["events_per_second"] = runSeconds > 0.0 ? double(c.events) / runSeconds : 0.0;
        s["relax_events"] = relaxCounters.events;
        s["relax_collisions"] = relaxCounters.collisions + relaxCounters.wallCollisions;
        s["max_overlap"] = c.maxOverlap;  // relaxation included
        s["relax_duration"] = m_prep.relax.duration;
        s["mean_speed_after_relax"] = m_prep.meanSpeedAfterRelax;
        s["e_trans_initial"] = m_prep.initial.translational;
        s["e_rot_initial"] = m_prep.initial.rotational;
        s["e_pot_initial"] = m_prep.initial.potential;
        s["e_trans"] = final.translational;
        s["e_rot"] = final.rotational;
        s["e_pot"] = final.potential;
        if (m_prep.checkpoints > 0) {
            s["checkpoints"] = m_prep.checkpoints;
            if (m_checkpointsHere > 0) {
                s["checkpoint_bytes"] = m_checkpointBytes;                          // the last one this process wrote
                s["checkpoint_seconds"] = m_checkpointSeconds / m_checkpointsHere;  // mean
                s["checkpoint_seconds_max"] = m_checkpointSecondsMax;
            }
        }
        if (resuming()) s["resumed_from"] = m_checkpoint->file.filename().string();
        if (m_fromFile) s["relaxed_from"] = m_options.relaxedState.string();
        s["preparation_hash"] = hashText(preparationHash(m_spec));
        s["outputs"] = nlohmann::ordered_json::array();
        s["outputs"].push_back("scene.resolved.toml");
        if (m_series) s["outputs"].push_back("timeseries.csv");
        for (const std::string& name : m_dumps) s["outputs"].push_back(name);
        std::string unreached;
        if (end == RunEnd::Stalled) {
            m_report.stalled = true;
            m_report.stallMessage = engine().stallReport().describe();
            s["stall"] = m_report.stallMessage;
            unreached = "stalled at " + timeStamp(engine().now());
        } else if (end == RunEnd::Interrupted) {
            m_report.interruptedBy = interruptedBy();
            s["signal"] = m_report.interruptedBy == SIGINT ? "SIGINT" : "SIGTERM";
            s["phase"] = m_relaxed ? "run" : m_interruptedInScalePass ? "movie scale" : "relaxation";
            unreached = "interrupted at " + timeStamp(engine().now());
        }
        if (m_pictures) {
            m_pictures->finish(unreached);
            if (end == RunEnd::Completed) m_pictures->removeParts();
            for (const std::string& name : m_pictures->outputs()) s["outputs"].push_back(name);
            s["frames_rendered"] = m_pictures->framesRendered();
            s["movies"] = m_pictures->movieLayouts();
            if (!m_pictures->dropped().empty()) s["not_written"] = m_pictures->dropped();
        }
        if (m_figures) {
            m_figures->finish(m_options.glBackend);
            for (const std::string& name : m_figures->outputs()) s["outputs"].push_back(name);
        }
        if (m_trajectories) {
            m_trajectories->finish();
            for (const std::string& name : m_trajectories->outputs()) s["outputs"].push_back(name);
        }
        m_out->open("summary.json") << s.dump(2) << '\n';
        m_out->commit();
        for (const std::string& warning : m_warnings) std::fprintf(stderr, "grainreel: warning: %s\n", warning.c_str());
        for (const std::string& warning : m_out->warnings()) std::fprintf(stderr, "grainreel: %s\n", warning.c_str());
    }

    const scene::SceneSpec& m_spec;
    const RunOptions& m_options;
    const Clock::time_point m_began;
    const std::uint64_t m_hash;
    RunReport m_report;
    std::unique_ptr<OutputFiles> m_out;
    std::optional<LoadedCheckpoint> m_checkpoint;  ///< the one a resumed run goes on from
    std::optional<StateView> m_savedBytes;
    std::optional<std::istream> m_savedStream;
    std::optional<sim::StateReader> m_saved;  ///< reads the checkpoint's state, part after part
    Preparation m_prep;
    std::optional<sim::Engine> m_engine;
    InitialState m_init;
    std::optional<RelaxedState> m_fromFile;
    double m_dmax = 0.0;
    sim::EngineConfig m_config;
    std::optional<EngineHooks> m_hooks;
    std::vector<std::optional<double>> m_movieExtremes;
    bool m_interruptedInScalePass = false;
    bool m_relaxed = false;  ///< reached t = 0 (and the movie scales)
    std::optional<Timetable> m_timetable;
    std::unique_ptr<observe::TimeSeriesRecorder> m_series;
    std::vector<std::string> m_dumps;
    std::unique_ptr<ScenePictures> m_pictures;
    std::unique_ptr<Figures> m_figures;
    std::unique_ptr<Trajectories> m_trajectories;
    std::vector<std::string> m_warnings;
    std::uint64_t m_checkpointBytes = 0;
    double m_checkpointSeconds = 0.0, m_checkpointSecondsMax = 0.0;  // this process's, summed and largest
    long m_checkpointsHere = 0;
};

}  // namespace

RunReport runScene(const scene::SceneSpec& spec, const RunOptions& options) {
    return SceneRun(spec, options).execute();
}

double relaxScene(const scene::SceneSpec& spec, const std::filesystem::path& file, const RunOptions& options) {
    const auto began = std::chrono::steady_clock::now();
    InitialState init = initialState(spec);
    const double dmax = largestDiameter(init.particles);
    const bool fixedRelax = spec.relax.mode == scene::RelaxMode::Fixed;
    sim::Engine engine(engineConfig(spec, dmax), init.particles, fixedRelax ? -spec.relax.duration : 0.0);
    const EngineHooks hooks(engine, options.interrupts, nullptr);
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
