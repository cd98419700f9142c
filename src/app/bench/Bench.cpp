#include "app/bench/Bench.hpp"

#include "app/run/Checkpoint.hpp"
#include "app/OutputFiles.hpp"
#include "app/run/SceneRunner.hpp"
#include "render/Png.hpp"
#include "render/Renderer.hpp"
#include "render/VideoEncoder.hpp"
#include "scene/SceneParser.hpp"
#include "sim/BinaryState.hpp"
#include "sim/ElasticGas.hpp"
#include "sim/Engine.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>
#include <unistd.h>

namespace grainreel::app {

namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

/// CPU seconds of this process so far. Where the host takes cycles from the machine the wall
/// clock counts them too and CPU time does not; where the two agree, a spread between runs
/// comes from shared caches and memory instead.
double cpuSeconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

/// Peak resident memory of this process, MiB (VmHWM).
double peakMemoryMiB() {
    std::ifstream status("/proc/self/status");
    std::string key;
    while (status >> key) {
        if (key == "VmHWM:") {
            double kib = 0.0;
            status >> kib;
            return kib / 1024.0;
        }
        status.ignore(1 << 20, '\n');
    }
    return 0.0;
}

/// The median of a non-empty sample (the mean of the middle two for an even count).
double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t half = v.size() / 2;
    return v.size() % 2 ? v[half] : 0.5 * (v[half - 1] + v[half]);
}

/// Runs until `collisions` more collisions have happened, starting with a short step.
template <class Queue>
void runCollisions(sim::EngineT<Queue>& engine, double collisions) {
    double step = 0.01;
    sim::runCollisions(engine, collisions, step);
}

template <class Queue>
void benchGas(int n, const BenchOptions& o, const char* queueName) {
    auto engine = sim::makeBenchGas<Queue>(n);
    runCollisions(engine, 10.0 * n);  // warm-up: forget the lattice
    const sim::Counters before = engine.counters();
    const double e0 = engine.energies().total();
    const double measured = std::max(o.minimumCollisions, o.collisionsPerParticle * n);
    const auto began = Clock::now();
    const double cpuBegan = cpuSeconds();
    runCollisions(engine, measured);
    const double wall = seconds(began);
    const double cpu = cpuSeconds() - cpuBegan;
    const sim::Counters& after = engine.counters();
    const double collisions = double(after.collisions - before.collisions);
    const double events = double(after.events - before.events);
    std::printf("gas  %-8s N = %-8d %12.0f %14.3g %14.3g %14.3g %11.2g %12.2g\n", queueName, n, collisions,
                events / wall, collisions / wall, collisions / cpu, std::abs(engine.energies().total() / e0 - 1.0),
                engine.currentMaxOverlap());
    std::fflush(stdout);
}

/// The drop in speed from the smallest gas to the largest, the two run in turns in one process:
/// each round times a chunk of each, so both see the host as it is then. Run one after the
/// other, the sizes see different hours of a shared host, and the ratio of the table's rows
/// moved by up to 25 % between runs (docs/performance.md).
template <class Queue>
void benchDrop(int small, int large, int rounds, double minimumCollisions, const char* queueName) {
    struct Gas {
        sim::EngineT<Queue> engine;
        double chunk;
        double step = 0.01;
        double collisions = 0.0, cpu = 0.0;
        double rate() {  // one chunk, collisions per CPU second
            const double before = double(engine.counters().collisions), began = cpuSeconds();
            sim::runCollisions(engine, chunk, step);
            const double took = cpuSeconds() - began, done = double(engine.counters().collisions) - before;
            collisions += done;
            cpu += took;
            return done / took;
        }
    };
    // By default chunks of about 0.4 s and 1.7 s at N = 10^3 and 10^6; a warm-up of 10 per
    // particle as in the table.
    Gas a{sim::makeBenchGas<Queue>(small), std::max(0.5 * minimumCollisions, 20.0 * small)};
    Gas b{sim::makeBenchGas<Queue>(large), std::max(minimumCollisions, 2.0 * large)};
    sim::runCollisions(a.engine, 10.0 * small, a.step);
    sim::runCollisions(b.engine, 10.0 * large, b.step);
    std::vector<double> drops;
    for (int round = 0; round < rounds; ++round) drops.push_back(a.rate() / b.rate());
    const double overall = (a.collisions / a.cpu) / (b.collisions / b.cpu);
    std::printf("drop (%s) from N = %d to N = %d, %d rounds in turns: %.2fx overall (%.3g against %.3g "
                "collisions/s, CPU time), median %.2fx; by round:",
                queueName, small, large, rounds, overall, a.collisions / a.cpu, b.collisions / b.cpu, median(drops));
    for (double drop : drops) std::printf(" %.2f", drop);
    std::printf("\n");
    std::fflush(stdout);
}

template <class Queue>
void longRun(double total) {
    auto engine = sim::makeBenchGas<Queue>(10000);
    runCollisions(engine, 1e5);
    const double e0 = engine.energies().total();
    const double chunk = total / 10.0;
    std::printf("long run: N = 10000 elastic gas, %.3g collisions in ten parts\n", total);
    std::printf("  part  collisions/s   |E/E0 - 1|   peak memory (MiB)\n");
    for (int part = 1; part <= 10; ++part) {
        const auto began = Clock::now();
        const std::uint64_t before = engine.counters().collisions;
        runCollisions(engine, chunk);
        const double rate = double(engine.counters().collisions - before) / seconds(began);
        std::printf("  %4d  %12.3g   %10.2g   %8.1f\n", part, rate, std::abs(engine.energies().total() / e0 - 1.0),
                    peakMemoryMiB());
        std::fflush(stdout);
    }
    std::printf("  largest overlap now: %.2g d; largest at any contact: %.2g d\n", engine.currentMaxOverlap(),
                engine.counters().maxOverlap);
}

/// One run of the scene without pictures: the engine alone (figures off too), or with the
/// scene's figures, whose observers (the crack diagram's measures above all) are part of its cost.
void benchScene(const std::string& path, bool withFigures) {
    scene::SceneSpec spec = scene::parseSceneFile(path);
    spec.movies.clear();  // pictures are timed by --render
    spec.snapshots.clear();
    // A trajectory's collision count is a picture's: without pictures there is none.
    for (scene::TrajectorySpec& t : spec.trajectories) std::erase(t.fields, scene::TrajectoryField::Collisions);
    if (!withFigures) spec.figures.clear();
    RunOptions options;
    options.outputDir = std::filesystem::temp_directory_path() / ("grainreel-bench-" + std::to_string(::getpid()));
    options.resolvedScene = scene::resolvedSceneToml(spec);
    const RunReport report = runScene(spec, options);
    const auto& s = report.summary;
    const double runSeconds = s["wall_seconds"].get<double>() - s["relax_wall_seconds"].get<double>();
    const double collisions = double(s["collisions"].get<std::uint64_t>() + s["wall_collisions"].get<std::uint64_t>());
    std::printf("scene %-40s N = %-6d run %.3g s simulated%s: %.3g events/s, %.3g collisions/s (pair + wall), "
                "relaxation %.3g s wall\n",
                path.c_str(), s["n_particles"].get<int>(), s["sim_time"].get<double>(),
                withFigures ? ", with its figures" : ", engine alone", s["events_per_second"].get<double>(),
                collisions / runSeconds, s["relax_wall_seconds"].get<double>());
    std::error_code ec;
    std::filesystem::remove_all(options.outputDir, ec);
}

/// What a checkpoint costs: the paper scene through runScene (its observers and figures, no
/// pictures, whose render thread would share the cores), and the engine state of the largest gas
/// written, checksummed and synced to a file, then read back.
void benchCheckpoints(const std::string& path, int largest) {
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("grainreel-bench-checkpoints-" + std::to_string(::getpid()));
    if (!path.empty()) {
        scene::SceneSpec spec = scene::parseSceneFile(path, scene::parseOverrides({"run.checkpoint_interval=0.01"}));
        spec.movies.clear();
        spec.snapshots.clear();
        RunOptions options;
        options.outputDir = dir / "scene";
        options.resolvedScene = scene::resolvedSceneToml(spec);
        const auto& s = runScene(spec, options).summary;
        std::printf("checkpoints: %s every 0.01 s (no pictures): %d written, %.1f ms each (largest %.1f ms), "
                    "the last %.2f MB\n",
                    path.c_str(), s["checkpoints"].get<int>(), 1e3 * s["checkpoint_seconds"].get<double>(),
                    1e3 * s["checkpoint_seconds_max"].get<double>(), s["checkpoint_bytes"].get<double>() / 1e6);
    }
    if (largest > 0) {
        auto engine = sim::makeBenchGas<sim::LadderQueue>(largest);
        runCollisions(engine, 2.0 * largest);
        fs::create_directories(dir);
        const auto began = Clock::now();
        CheckpointHeader header;
        header.build = buildIdentity();
        std::uint64_t size = 0;
        {
            OutputFiles out(dir);  // as a run writes them: synced, renamed into place, listed
            CheckpointStream stream(out.open(checkpointName(1)), header);
            engine.writeState(stream.state());
            size = stream.finish();
            out.commitFile(checkpointName(1));
            out.commit();
        }
        const double written = seconds(began);
        const auto readBegan = Clock::now();
        std::vector<std::string> warnings;
        auto loaded = newestCheckpoint(dir, 0, "", warnings);
        std::istringstream stateStream(loaded->state);
        sim::StateReader reader(stateStream);
        const auto restored = sim::Engine::readState(reader);
        const double read = seconds(readBegan);
        std::printf(
            "checkpoints: engine of an N = %d gas: %.2f MB written and synced in %.3f s, read back in %.3f s%s\n",
            largest, size / 1e6, written, read,
            restored.stateDigest() == engine.stateDigest() ? "" : " (DIFFERENT STATE)");
    }
    std::error_code ec;
    fs::remove_all(dir, ec);
}

/// n discs on a triangular lattice filling a 1920 x 1080 view, greyscale like a collision picture.
render::Frame benchFrame(int n) {
    render::Frame f;
    f.width = 1920;
    f.height = 1080;
    const double aspect = 16.0 / 9.0;
    const int columns = static_cast<int>(std::ceil(std::sqrt(n * aspect)));
    const int rows = (n + columns - 1) / columns;
    f.view = render::Rect{0.0, 0.0, double(columns), rows * std::sqrt(3.0) / 2.0};
    f.margin = 8;
    for (int k = 0; k < n; ++k) {
        const int r = k / columns, c = k % columns;
        const auto grey = static_cast<std::uint8_t>((k * 37) % 256);
        f.discs.push_back(render::Disc{{c + 0.5 * (r % 2) + 0.25, (r + 0.5) * std::sqrt(3.0) / 2.0},
                                       0.48,
                                       render::Rgba{grey, grey, grey, 255},
                                       render::Rgba{90, 90, 90, 255},
                                       1.0});
    }
    f.labels.push_back(render::Label{"t = 0.056 s", {20.0, 20.0}, true, 24.0});
    return f;
}

void benchPictures(const BenchOptions& o) {
    std::printf("pictures: 1920 x 1080, ms per frame (median of 15); PNG level 1 without filters; x264 crf 20\n");
    std::printf("  discs     draw  readback  draw MSAA4      PNG  x264 ultrafast  x264 veryfast\n");
    const auto temp = std::filesystem::temp_directory_path() / ("grainreel-bench-" + std::to_string(::getpid()));
    std::filesystem::create_directories(temp);
    render::Renderer renderer;
    render::RendererOptions msaaOptions;
    msaaOptions.msaaSamples = 4;
    render::Renderer msaa(msaaOptions);
    for (int n : o.renderSizes) {
        const render::Frame frame = benchFrame(n);
        constexpr int kRepeats = 15;
        std::vector<double> draw, readback, drawMsaa, png, fast, veryfast;
        render::Image image;
        for (int k = 0; k < kRepeats; ++k) {
            renderer.render(frame, image);
            draw.push_back(renderer.lastTimings().drawMs);
            readback.push_back(renderer.lastTimings().readbackMs);
            msaa.render(frame);
            drawMsaa.push_back(msaa.lastTimings().drawMs);
            const auto began = Clock::now();
            render::writePng((temp / "frame.png").string(), image, render::PngOptions{1, false});
            png.push_back(1e3 * seconds(began));
        }
        for (const char* preset : {"ultrafast", "veryfast"}) {
            render::VideoOptions vo;
            vo.preset = preset;
            render::VideoEncoder encoder((temp / "movie.mp4").string(), image.width, image.height, vo);
            std::vector<double>& times = std::string(preset) == "ultrafast" ? fast : veryfast;
            for (int k = 0; k < kRepeats; ++k) {
                const auto began = Clock::now();
                encoder.addFrame(image);
                times.push_back(1e3 * seconds(began));
            }
            encoder.finish();
        }
        std::printf("  %7d %6.1f %9.1f %11.1f %8.1f %15.1f %14.1f\n", n, median(draw), median(readback),
                    median(drawMsaa), median(png), median(fast), median(veryfast));
        std::fflush(stdout);
    }
    std::error_code ec;
    std::filesystem::remove_all(temp, ec);

    // End to end: the paper scene with its movie at 1920 x 1080 (x264 ultrafast): frames per second
    // of the run after t = 0, simulation, rendering and encoding overlapping.
    if (o.scenePath.empty()) return;
    scene::SceneSpec spec = scene::parseSceneFile(o.scenePath);
    if (spec.movies.empty()) return;
    spec.snapshots.clear();
    spec.movies.resize(1);
    spec.movies[0].width = 1920;
    spec.movies[0].height = 1080;
    spec.movies[0].preset = "ultrafast";
    RunOptions options;
    options.outputDir = temp;
    options.resolvedScene = scene::resolvedSceneToml(spec);
    const RunReport report = runScene(spec, options);
    const auto& s = report.summary;
    const double runSeconds = s["wall_seconds"].get<double>() - s["relax_wall_seconds"].get<double>();
    const long frames = s["frames_rendered"].get<long>();
    std::printf("end to end: %s with a 1920 x 1080 movie: %ld frames in %.2f s after relaxation = %.1f frames/s\n",
                o.scenePath.c_str(), frames, runSeconds, frames / runSeconds);
    std::filesystem::remove_all(temp, ec);
}

}  // namespace

int runBench(const BenchOptions& o) {
    std::printf("grainreel bench (one core; elastic hard-disk gas at area fraction 0.5, periodic)\n");
    if (!o.scenePath.empty()) {
        benchScene(o.scenePath, false);
        benchScene(o.scenePath, true);
    }
    std::printf(
        "gas  queue    size         collisions       events/s   collisions/s  (CPU time)     |dE/E|    max overlap\n");
    for (int n : o.gasSizes) {
        if (n <= 0) continue;
        if (o.queue == "ladder" || o.queue == "both") benchGas<sim::LadderQueue>(n, o, "ladder");
        if (o.queue == "tree" || o.queue == "both") benchGas<sim::EventTree>(n, o, "tree");
    }
    const auto [smallest, largest] = std::minmax_element(o.gasSizes.begin(), o.gasSizes.end());
    if (o.dropRounds > 0 && smallest != o.gasSizes.end() && *smallest > 0 && *smallest < *largest) {
        if (o.queue != "tree")
            benchDrop<sim::LadderQueue>(*smallest, *largest, o.dropRounds, o.minimumCollisions, "ladder");
        else
            benchDrop<sim::EventTree>(*smallest, *largest, o.dropRounds, o.minimumCollisions, "tree");
    }
    if (o.longRunCollisions > 0.0) longRun<sim::LadderQueue>(o.longRunCollisions);
    if (o.render) benchPictures(o);
    if (o.checkpoints) benchCheckpoints(o.scenePath, *largest);
    return 0;
}

}  // namespace grainreel::app
