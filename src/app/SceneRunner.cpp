#include "app/SceneRunner.hpp"

#include "app/Figures.hpp"
#include "app/OutputFiles.hpp"
#include "app/Pictures.hpp"
#include "app/SceneBuilder.hpp"
#include "app/Timetable.hpp"
#include "observe/TimeSeries.hpp"
#include "sim/Preparation.hpp"

#include <algorithm>
#include <charconv>
#include <csignal>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <functional>
#include <map>
#include <sstream>
#include <stdexcept>

namespace grainreel::app {

namespace {

constexpr int kProgressSlices = 500;  // runUntil boundaries only; they do not touch the state

enum class RunEnd { Completed, Stalled, Interrupted };

/// Runs the engine to endTime in slices, reporting progress, until a stall or an interrupt
/// (interruptedBy() != 0; the engine was asked to stop at its current event).
RunEnd runWithProgress(sim::Engine& engine, double endTime, Progress& progress, const std::function<int()>& interruptedBy) {
    const double start = engine.now();
    for (int k = 1; k <= kProgressSlices; ++k) {
        const double t = (k == kProgressSlices) ? endTime : start + (endTime - start) * k / kProgressSlices;
        while (true) {
            if (interruptedBy() != 0) return RunEnd::Interrupted;
            const sim::RunStatus status = engine.runUntil(t);
            progress.update(engine.now(), engine.counters().events);
            if (status == sim::RunStatus::Stalled) return RunEnd::Stalled;
            if (status == sim::RunStatus::Completed) break;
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

/// The scene's picture requests, wired to the engine: observers built only for the colour modes
/// asked for, frames and panels captured by scheduled actions, rendering on PictureWriter's thread.
class Pictures {
public:
    Pictures(const scene::SceneSpec& spec, sim::Engine& engine, Timetable& timetable, OutputFiles& out,
             const RunOptions& options)
        : m_engine(engine), m_out(out) {
        if (spec.movies.empty() && spec.snapshots.empty()) return;
        const double end = spec.run.duration;

        // Trajectories of chosen particles, sampled every kTrajectoryInterval.
        for (const auto* style : styles(spec))
            for (int number : style->particles) m_trajectories.emplace(number - 1, std::vector<render::Point>{});
        if (!m_trajectories.empty())
            timetable.add("trajectories", {0, 0.0}, Timetable::accumulating(kTrajectoryInterval, end),
                          [this](const Timetable::Occurrence& at) { sampleTrajectories(at.time); });

        // One writer (render thread) per anti-aliasing setting in use.
        std::map<int, std::vector<PictureTarget>> targets;
        for (const scene::MovieSpec& movie : spec.movies) {
            PictureTarget t;
            t.kind = PictureTarget::Kind::Movie;
            t.path = out.reservePath(movie.name + ".mp4");
            if (movie.pngFrames) t.framesDir = out.reservePath(movie.name + "_frames", true);
            t.video.fps = movie.fps;
            t.video.crf = movie.crf;
            t.video.preset = movie.preset;
            t.png.compressionLevel = movie.pngCompression;
            m_outputs.push_back(movie.name + ".mp4");
            if (movie.pngFrames) m_outputs.push_back(movie.name + "_frames");
            m_movieFrames.push_back(0);
            const int msaa = movie.style.msaa;
            const int index = static_cast<int>(targets[msaa].size());
            targets[msaa].push_back(t);
            m_movieRequests.push_back({&movie, msaa, index, pictureView(movie.style, engine, movie.end ? *movie.end : end)});
        }
        for (const scene::SnapshotsSpec& strip : spec.snapshots) {
            PictureTarget t;
            t.kind = PictureTarget::Kind::Png;
            t.path = out.reservePath(strip.name + ".png");
            t.png.compressionLevel = strip.pngCompression;
            m_outputs.push_back(strip.name + ".png");
            const int msaa = strip.style.msaa;
            const int index = static_cast<int>(targets[msaa].size());
            targets[msaa].push_back(t);
            const double last = *std::max_element(strip.times.begin(), strip.times.end());
            m_strips.push_back(std::make_unique<StripRequest>(strip, msaa, index, pictureView(strip.style, engine, last)));
        }
        for (auto& [msaa, list] : targets) {
            render::RendererOptions ro;
            ro.backend = render::parseGlBackend(options.glBackend.empty() ? spec.glBackend : options.glBackend);
            ro.msaaSamples = msaa;
            m_writers[msaa] = std::make_unique<PictureWriter>(ro, std::move(list));
        }

        // The sliding windows must see every collision from t = 0 on: build them now, and only
        // those the colour modes ask for.
        for (const auto* style : styles(spec)) {
            if (style->colour == scene::ColourMode::Collisions) collisionWindow(style->collisionWindow);
            if (style->colour == scene::ColourMode::Dv) velocityWindow(style->dvInterval);
        }

        // Schedule the captures.
        for (std::size_t i = 0; i < m_movieRequests.size(); ++i) {
            const MovieRequest& m = m_movieRequests[i];
            const double last = m.spec->end ? *m.spec->end : end;
            if (m.spec->start > last) continue;
            timetable.add("movie:" + m.spec->name, {0, m.spec->start},
                          Timetable::everyInterval(m.spec->frameInterval, last, m.spec->start),
                          [this, &m, i](const Timetable::Occurrence&) {
                              const PanelInputs in = inputs(m.spec->style);
                              m_writers.at(m.msaa)->submit(m.target, movieFrame(*m.spec, in, m.view));
                              ++m_movieFrames[i];
                          });
        }
        for (auto& strip : m_strips) {
            StripRequest* r = strip.get();
            const auto times = Timetable::listed(r->spec.times);
            const double first = *std::min_element(r->spec.times.begin(), r->spec.times.end());
            timetable.add("snapshots:" + r->spec.name, {0, first}, times, [this, r](const Timetable::Occurrence&) {
                r->strip.addPanel(inputs(r->spec.style));
                if (r->strip.complete()) m_writers.at(r->msaa)->submit(r->target, r->strip.take());
            });
        }
    }

    /// Renders what is queued and closes every picture. A run that ended early (unreached not
    /// empty: why) submits its strips with the panels they have, the others marked as not
    /// reached, and drops the movies that got no frame (summary.json's "not_written").
    void finish(const std::string& unreached) {
        if (!unreached.empty())
            for (auto& r : m_strips)
                if (!r->strip.complete()) {
                    r->strip.markUnreached(unreached);
                    m_writers.at(r->msaa)->submit(r->target, r->strip.take());
                }
        for (auto& [msaa, writer] : m_writers) {
            writer->finish();
            m_rendered += writer->framesRendered();
        }
        if (unreached.empty()) return;
        const auto drop = [this](const std::string& name) {
            m_out.discard(name);
            m_outputs.erase(std::find(m_outputs.begin(), m_outputs.end(), name));
            m_dropped.push_back(name);
        };
        for (std::size_t i = 0; i < m_movieRequests.size(); ++i)
            if (m_movieFrames[i] == 0) {
                drop(m_movieRequests[i].spec->name + ".mp4");
                if (m_movieRequests[i].spec->pngFrames) drop(m_movieRequests[i].spec->name + "_frames");
            }
    }
    const std::vector<std::string>& dropped() const { return m_dropped; }
    const std::vector<std::string>& outputs() const { return m_outputs; }
    long framesRendered() const { return m_rendered; }
    /// Per movie: the pixel row of the top of its view (the time stamp lies above it), for
    /// comparisons that leave the text out (grainreel tradeoff across resolutions).
    nlohmann::ordered_json movieLayouts() const {
        nlohmann::ordered_json all = nlohmann::ordered_json::object();
        for (const MovieRequest& m : m_movieRequests)
            all[m.spec->name] = {{"width", m.spec->width}, {"height", m.spec->height},
                                 {"view_top_px", movieViewTopPixels(*m.spec, m.view)}};
        return all;
    }

private:
    static constexpr double kTrajectoryInterval = 2.5e-4;  // s; smooth at the paper's speeds (< 1 m/s: < d/4 per step)
    static constexpr double kTrail = 0.01;                 // s of path drawn behind a chosen particle

    struct MovieRequest {
        const scene::MovieSpec* spec;
        int msaa;
        int target;
        render::Rect view;
    };
    struct StripRequest {
        StripRequest(const scene::SnapshotsSpec& s, int m, int t, render::Rect v)
            : spec(s), msaa(m), target(t), view(v), strip(s, v) {}
        const scene::SnapshotsSpec& spec;
        int msaa;
        int target;
        render::Rect view;
        SnapshotStrip strip;
    };

    static std::vector<const scene::PictureStyle*> styles(const scene::SceneSpec& spec) {
        std::vector<const scene::PictureStyle*> all;
        for (const auto& m : spec.movies) all.push_back(&m.style);
        for (const auto& s : spec.snapshots) all.push_back(&s.style);
        return all;
    }

    void sampleTrajectories(double t) {
        m_trajectoryTimes.push_back(t);
        for (auto& [k, points] : m_trajectories) {
            if (k < 0 || k >= m_engine.size()) continue;
            const sim::Vec2 r = m_engine.position(k);
            points.push_back({r.x(), r.y()});
        }
    }

    /// What a panel of this style needs, read at now().
    PanelInputs inputs(const scene::PictureStyle& style) {
        PanelInputs in{m_engine, style, m_engine.now()};
        if (style.colour == scene::ColourMode::Collisions) in.collisionCounts = &collisionWindow(style.collisionWindow).countsAt(m_engine.now());
        if (style.colour == scene::ColourMode::Dv) in.velocityChanges = &velocityWindow(style.dvInterval).changesAt(m_engine.now());
        if (!style.particles.empty()) {
            // The last kTrail of each path.
            m_trajectoryScratch.clear();
            const auto first = std::lower_bound(m_trajectoryTimes.begin(), m_trajectoryTimes.end(), m_engine.now() - kTrail);
            const auto skip = first - m_trajectoryTimes.begin();
            for (int number : style.particles) {
                const auto& all = m_trajectories[number - 1];
                m_trajectoryScratch.emplace_back(all.begin() + std::min<std::ptrdiff_t>(skip, all.size()), all.end());
            }
            in.trajectories = &m_trajectoryScratch;
        }
        return in;
    }

    observe::CollisionWindow& collisionWindow(double window) {
        auto& w = m_collisionWindows[window];
        if (!w) {
            w = std::make_unique<observe::CollisionWindow>(m_engine.size(), window);
            m_engine.addObserver(w.get());
        }
        return *w;
    }
    observe::VelocityChangeWindow& velocityWindow(double interval) {
        auto& w = m_velocityWindows[interval];
        if (!w) {
            std::vector<double> masses(m_engine.size());
            for (int k = 0; k < m_engine.size(); ++k) masses[k] = m_engine.mass(k);
            w = std::make_unique<observe::VelocityChangeWindow>(std::move(masses), interval);
            m_engine.addObserver(w.get());
        }
        return *w;
    }

    sim::Engine& m_engine;
    OutputFiles& m_out;
    std::vector<std::string> m_outputs;
    std::vector<MovieRequest> m_movieRequests;
    std::vector<long> m_movieFrames;  ///< per movie: frames submitted
    std::vector<std::string> m_dropped;
    std::vector<std::unique_ptr<StripRequest>> m_strips;
    std::map<int, std::unique_ptr<PictureWriter>> m_writers;
    std::map<double, std::unique_ptr<observe::CollisionWindow>> m_collisionWindows;
    std::map<double, std::unique_ptr<observe::VelocityChangeWindow>> m_velocityWindows;
    std::map<int, std::vector<render::Point>> m_trajectories;
    std::vector<double> m_trajectoryTimes;
    std::vector<std::vector<render::Point>> m_trajectoryScratch;
    long m_rendered = 0;
};

} // namespace

RunReport runScene(const scene::SceneSpec& spec, const RunOptions& options) {
    using Clock = std::chrono::steady_clock;
    const auto began = Clock::now();
    RunReport report;
    report.outputDir = options.outputDir.empty() ? std::filesystem::path("out") / spec.name : options.outputDir;

    InitialState init = initialState(spec);
    const double dmax = largestDiameter(init.particles);
    const sim::EngineConfig config = engineConfig(spec, dmax);

    // Relaxation: elastic and smooth, every wall of the scene in place.
    const bool fixedRelax = spec.relax.mode == scene::RelaxMode::Fixed;
    sim::Engine engine(config, init.particles, fixedRelax ? -spec.relax.duration : 0.0);
    OutputFiles out(report.outputDir);
    if (options.interrupts) {
        options.interrupts->addOutputFolder(report.outputDir);
        options.interrupts->setStopAction([&engine] { engine.requestStop(); });
    }
    // Whatever way this returns, the watcher no longer points at this engine.
    struct StopActionReset {
        Interrupts* interrupts;
        ~StopActionReset() { if (interrupts) interrupts->setStopAction({}); }
    } stopActionReset{options.interrupts};
    const auto interruptedBy = [&options] { return options.interrupts ? options.interrupts->signal() : 0; };
    out.open("scene.resolved.toml") << options.resolvedScene;

    engine.setElasticSmooth(true);
    RunEnd end = RunEnd::Completed;
    sim::RelaxOutcome relax;
    if (fixedRelax) {
        Progress progress(options.progress, "relax", engine.now(), 0.0);
        end = runWithProgress(engine, 0.0, progress, interruptedBy);
        relax.steady = true;
        relax.duration = spec.relax.duration;
    } else {
        sim::SteadyCriterion criterion;
        criterion.checkInterval = spec.relax.checkInterval;
        criterion.tolerance = spec.relax.tolerance;
        criterion.stableChecks = spec.relax.stableChecks;
        criterion.maxDuration = spec.relax.maxDuration;
        criterion.binHeight = spec.relax.binHeight > 0.0 ? spec.relax.binHeight : 5.0 * dmax;
        criterion.stopRequested = [&interruptedBy] { return interruptedBy() != 0; };
        relax = sim::relaxUntilSteady(engine, criterion);
        if (interruptedBy() != 0) {
            end = RunEnd::Interrupted;
        } else if (!relax.steady) {
            char buf[256];
            std::snprintf(buf, sizeof buf,
                          "%s: relax.mode = \"steady\": the profiles still changed by %.3g (> relax.tolerance = %.3g) "
                          "after relax.max_duration = %g s",
                          spec.sourcePath.c_str(), relax.lastChange, spec.relax.tolerance, spec.relax.maxDuration);
            throw std::runtime_error(buf);
        } else {
            engine.resetClock(0.0);
        }
    }
    const bool relaxed = end == RunEnd::Completed;
    const double relaxSeconds = std::chrono::duration<double>(Clock::now() - began).count();
    const sim::Counters relaxCounters = engine.counters();

    // t = 0: rescale to the requested mean speed, switch dissipation and friction on.
    double meanSpeedAfterRelax = 0.0;
    sim::Energies initial;
    if (relaxed) {
        if (!init.velocitiesGiven) {
            const double current = sim::meanSpeed(engine);
            if (current > 0.0) engine.scaleVelocities(spec.relax.meanSpeed / current);
        }
        meanSpeedAfterRelax = sim::meanSpeed(engine);
        engine.setElasticSmooth(false);
        initial = engine.energies();
    }

    // Outputs the scene asks for, and only those.
    Timetable timetable(engine, false);
    std::unique_ptr<observe::TimeSeriesRecorder> series;
    std::vector<std::string> dumps;
    std::unique_ptr<Pictures> pictures;
    std::unique_ptr<Figures> figures;
    if (relaxed) {
        if (spec.run.removeBottomAt && config.boundaries.walls[static_cast<int>(sim::Side::Bottom)].present) {
            if (*spec.run.removeBottomAt <= 0.0) engine.setWallPresent(sim::Side::Bottom, false);
            else
                timetable.add("remove_bottom", {0, *spec.run.removeBottomAt},
                              [](const Timetable::Occurrence&) { return std::nullopt; },
                              [&engine](const Timetable::Occurrence&) { engine.setWallPresent(sim::Side::Bottom, false); });
        }
        if (spec.run.sampleInterval > 0.0) {
            const double area = spec.container.height > 0.0 ? spec.container.width * spec.container.height : 0.0;
            series = std::make_unique<observe::TimeSeriesRecorder>(engine, out.open("timeseries.csv"), area);
            engine.addObserver(series.get());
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
        while (firstLater != dumpTimes.end() && *firstLater <= 0.0) writeDump(*firstLater++);
        dumpTimes.erase(dumpTimes.begin(), firstLater);
        if (!dumpTimes.empty())
            timetable.add("dumps", {0, dumpTimes.front()}, Timetable::listed(dumpTimes),
                          [writeDump](const Timetable::Occurrence& at) { writeDump(at.time); });

        pictures = std::make_unique<Pictures>(spec, engine, timetable, out, options);
        figures = std::make_unique<Figures>(spec, engine, timetable, out);

        Progress progress(options.progress, spec.name, 0.0, spec.run.duration);
        end = runWithProgress(engine, spec.run.duration, progress, interruptedBy);
    }
    const double wallSeconds = std::chrono::duration<double>(Clock::now() - began).count();

    // Counts are of the run after t = 0; the relaxation's are reported apart.
    sim::Counters c = engine.counters();
    c.events -= relaxCounters.events;
    c.collisions -= relaxCounters.collisions;
    c.wallCollisions -= relaxCounters.wallCollisions;
    c.tcCollisions -= relaxCounters.tcCollisions;
    c.staleEvents -= relaxCounters.staleEvents;
    c.cellCrossings -= relaxCounters.cellCrossings;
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
    s["relax_wall_seconds"] = relaxSeconds;
    const double runSeconds = wallSeconds - relaxSeconds;
    s["events_per_second"] = runSeconds > 0.0 ? double(c.events) / runSeconds : 0.0;
    s["relax_events"] = relaxCounters.events;
    s["relax_collisions"] = relaxCounters.collisions + relaxCounters.wallCollisions;
    s["max_overlap"] = c.maxOverlap;  // relaxation included
    s["relax_duration"] = relax.duration;
    s["mean_speed_after_relax"] = meanSpeedAfterRelax;
    s["e_trans_initial"] = initial.translational;
    s["e_rot_initial"] = initial.rotational;
    s["e_pot_initial"] = initial.potential;
    s["e_trans"] = final.translational;
    s["e_rot"] = final.rotational;
    s["e_pot"] = final.potential;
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
        s["phase"] = relaxed ? "run" : "relaxation";
        unreached = "interrupted at " + timeStamp(engine.now());
    }
    if (pictures) {
        pictures->finish(unreached);
        for (const std::string& name : pictures->outputs()) s["outputs"].push_back(name);
        s["frames_rendered"] = pictures->framesRendered();
        s["movies"] = pictures->movieLayouts();
        if (!pictures->dropped().empty()) s["not_written"] = pictures->dropped();
    }
    if (figures) {
        figures->finish(options.glBackend);
        for (const std::string& name : figures->outputs()) s["outputs"].push_back(name);
    }
    out.open("summary.json") << s.dump(2) << '\n';
    out.commit();
    for (const std::string& warning : out.warnings()) std::fprintf(stderr, "grainreel: %s\n", warning.c_str());
    return report;
}

} // namespace grainreel::app
