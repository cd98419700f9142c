#include "app/SceneRunner.hpp"

#include "app/Figures.hpp"
#include "app/OutputFiles.hpp"
#include "app/Pictures.hpp"
#include "app/SceneBuilder.hpp"
#include "observe/TimeSeries.hpp"
#include "sim/Preparation.hpp"

#include <algorithm>
#include <charconv>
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

/// Runs the engine to endTime in slices, reporting progress. Returns false on a stall.
bool runWithProgress(sim::Engine& engine, double endTime, Progress& progress) {
    const double start = engine.now();
    for (int k = 1; k <= kProgressSlices; ++k) {
        const double t = (k == kProgressSlices) ? endTime : start + (endTime - start) * k / kProgressSlices;
        const sim::RunStatus status = engine.runUntil(t);
        progress.update(engine.now(), engine.counters().events);
        if (status == sim::RunStatus::Stalled) return false;
    }
    progress.finish(engine.now(), engine.counters().events);
    return true;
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
    Pictures(const scene::SceneSpec& spec, sim::Engine& engine, OutputFiles& out, const RunOptions& options)
        : m_engine(engine) {
        if (spec.movies.empty() && spec.snapshots.empty()) return;
        const double end = spec.run.duration;

        // Trajectories of chosen particles, sampled every kTrajectoryInterval.
        for (const auto* style : styles(spec))
            for (int number : style->particles) m_trajectories.emplace(number - 1, std::vector<render::Point>{});
        if (!m_trajectories.empty()) scheduleTrajectorySample(0.0, end);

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
        for (const MovieRequest& m : m_movieRequests) {
            const double last = m.spec->end ? *m.spec->end : end;
            const auto frames = static_cast<long>(std::floor((last - m.spec->start) / m.spec->frameInterval * (1.0 + 1e-12)));
            for (long k = 0; k <= frames; ++k) {
                const double t = std::min(m.spec->start + k * m.spec->frameInterval, last);
                engine.schedule(t, [this, &m] {
                    const PanelInputs in = inputs(m.spec->style);
                    m_writers.at(m.msaa)->submit(m.target, movieFrame(*m.spec, in, m.view));
                });
            }
        }
        for (auto& strip : m_strips) {
            StripRequest* r = strip.get();
            for (double t : r->spec.times)
                engine.schedule(t, [this, r] {
                    r->strip.addPanel(inputs(r->spec.style));
                    if (r->strip.complete()) m_writers.at(r->msaa)->submit(r->target, r->strip.take());
                });
        }
    }

    void finish() {
        for (auto& [msaa, writer] : m_writers) {
            writer->finish();
            m_rendered += writer->framesRendered();
        }
    }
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

    void scheduleTrajectorySample(double t, double end) {
        m_engine.schedule(t, [this, t, end] {
            m_trajectoryTimes.push_back(t);
            for (auto& [k, points] : m_trajectories) {
                if (k < 0 || k >= m_engine.size()) continue;
                const sim::Vec2 r = m_engine.position(k);
                points.push_back({r.x(), r.y()});
            }
            if (t + kTrajectoryInterval <= end) scheduleTrajectorySample(t + kTrajectoryInterval, end);
        });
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
    std::vector<std::string> m_outputs;
    std::vector<MovieRequest> m_movieRequests;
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
    out.open("scene.resolved.toml") << options.resolvedScene;

    engine.setElasticSmooth(true);
    bool stalled = false;
    sim::RelaxOutcome relax;
    if (fixedRelax) {
        Progress progress(options.progress, "relax", engine.now(), 0.0);
        stalled = !runWithProgress(engine, 0.0, progress);
        relax.steady = true;
        relax.duration = spec.relax.duration;
    } else {
        sim::SteadyCriterion criterion;
        criterion.checkInterval = spec.relax.checkInterval;
        criterion.tolerance = spec.relax.tolerance;
        criterion.stableChecks = spec.relax.stableChecks;
        criterion.maxDuration = spec.relax.maxDuration;
        criterion.binHeight = spec.relax.binHeight > 0.0 ? spec.relax.binHeight : 5.0 * dmax;
        relax = sim::relaxUntilSteady(engine, criterion);
        if (!relax.steady) {
            char buf[256];
            std::snprintf(buf, sizeof buf,
                          "%s: relax.mode = \"steady\": the profiles still changed by %.3g (> relax.tolerance = %.3g) "
                          "after relax.max_duration = %g s",
                          spec.sourcePath.c_str(), relax.lastChange, spec.relax.tolerance, spec.relax.maxDuration);
            throw std::runtime_error(buf);
        }
        engine.resetClock(0.0);
    }
    const double relaxSeconds = std::chrono::duration<double>(Clock::now() - began).count();
    const sim::Counters relaxCounters = engine.counters();

    // t = 0: rescale to the requested mean speed, switch dissipation and friction on.
    if (!init.velocitiesGiven) {
        const double current = sim::meanSpeed(engine);
        if (current > 0.0) engine.scaleVelocities(spec.relax.meanSpeed / current);
    }
    const double meanSpeedAfterRelax = sim::meanSpeed(engine);
    engine.setElasticSmooth(false);
    const sim::Energies initial = engine.energies();
    if (spec.run.removeBottomAt && config.boundaries.walls[static_cast<int>(sim::Side::Bottom)].present) {
        if (*spec.run.removeBottomAt <= 0.0) engine.setWallPresent(sim::Side::Bottom, false);
        else engine.schedule(*spec.run.removeBottomAt, [&engine] { engine.setWallPresent(sim::Side::Bottom, false); });
    }

    // Outputs the scene asks for, and only those.
    std::unique_ptr<observe::TimeSeriesRecorder> series;
    if (spec.run.sampleInterval > 0.0) {
        const double area = spec.container.height > 0.0 ? spec.container.width * spec.container.height : 0.0;
        series = std::make_unique<observe::TimeSeriesRecorder>(engine, out.open("timeseries.csv"), area);
        engine.addObserver(series.get());
        series->sample();  // t = 0 (its pressure column is 0: no interval yet)
        const auto samples = static_cast<long>(std::floor(spec.run.duration / spec.run.sampleInterval * (1.0 + 1e-12)));
        // k * interval may round past the end (0.009 = 9 x 0.001 + 1 ulp): clamp to it.
        for (long k = 1; k <= samples; ++k)
            engine.schedule(std::min(k * spec.run.sampleInterval, spec.run.duration), [&series] { series->sample(); });
    }
    // Dumps are kept in memory until the end, so a stalled run writes only those it reached.
    std::vector<std::pair<std::string, std::string>> dumps;
    std::vector<double> dumpTimes = spec.run.dumpTimes;
    if (const auto interval = spec.run.dumpInterval) {
        // k * interval, not a running sum, so that the times do not drift; clamped to the end
        // like the samples (k * interval may round past it).
        const auto count = static_cast<long>(std::floor(spec.run.duration / *interval * (1.0 + 1e-12)));
        for (long k = 1; k <= count; ++k) dumpTimes.push_back(std::min(k * *interval, spec.run.duration));
        std::sort(dumpTimes.begin(), dumpTimes.end());
        dumpTimes.erase(std::unique(dumpTimes.begin(), dumpTimes.end()), dumpTimes.end());
    }
    for (double t : dumpTimes) {
        const auto write = [&engine, &dumps, t] {
            std::ostringstream text;
            observe::writeStateCsv(engine, text);
            dumps.emplace_back(dumpName(t), text.str());
        };
        if (t <= 0.0) write();
        else engine.schedule(t, write);
    }

    Pictures pictures(spec, engine, out, options);
    Figures figures(spec, engine, out);

    if (!stalled) {
        Progress progress(options.progress, spec.name, 0.0, spec.run.duration);
        stalled = !runWithProgress(engine, spec.run.duration, progress);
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
    s["status"] = stalled ? "stalled" : "completed";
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
    for (const auto& [name, text] : dumps) {
        out.open(name) << text;
        s["outputs"].push_back(name);
    }
    if (stalled) {
        report.stalled = true;
        report.stallMessage = engine.stallReport().describe();
        s["stall"] = report.stallMessage;
    }
    pictures.finish();
    for (const std::string& name : pictures.outputs()) s["outputs"].push_back(name);
    figures.finish(options.glBackend);
    for (const std::string& name : figures.outputs()) s["outputs"].push_back(name);
    s["frames_rendered"] = pictures.framesRendered();
    s["movies"] = pictures.movieLayouts();
    out.open("summary.json") << s.dump(2) << '\n';
    out.commit();
    return report;
}

} // namespace grainreel::app
