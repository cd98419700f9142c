#include "app/SceneRunner.hpp"

#include "app/OutputFiles.hpp"
#include "app/SceneBuilder.hpp"
#include "observe/TimeSeries.hpp"
#include "sim/Preparation.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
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
    for (double t : spec.run.dumpTimes) {
        const auto write = [&engine, &dumps, t] {
            std::ostringstream text;
            observe::writeStateCsv(engine, text);
            dumps.emplace_back(dumpName(t), text.str());
        };
        if (t <= 0.0) write();
        else engine.schedule(t, write);
    }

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
    s["events"] = c.events;
    s["collisions"] = c.collisions;
    s["wall_collisions"] = c.wallCollisions;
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
    out.open("summary.json") << s.dump(2) << '\n';
    out.commit();
    return report;
}

} // namespace grainreel::app
