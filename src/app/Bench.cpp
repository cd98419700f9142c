#include "app/Bench.hpp"

#include "app/SceneRunner.hpp"
#include "scene/SceneParser.hpp"
#include "sim/Engine.hpp"
#include "sim/Preparation.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <unistd.h>

namespace grainreel::app {

namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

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

/// N unit discs (d = 1, m = 1) at area fraction 0.5 in a periodic square, elastic and smooth,
/// starting on a square lattice with Gaussian velocities, sqrt(<v^2>) = 1.
template <class Queue> sim::EngineT<Queue> makeGas(int n) {
    constexpr double kAreaFraction = 0.5;
    const int side = static_cast<int>(std::ceil(std::sqrt(double(n))));
    const double box = std::sqrt(n * std::numbers::pi / 4.0 / kAreaFraction);
    const double spacing = box / side;
    std::vector<sim::ParticleState> particles(n);
    for (int k = 0; k < n; ++k) {
        particles[k].position = sim::Vec2((k % side + 0.5) * spacing, (k / side + 0.5) * spacing);
        particles[k].diameter = 1.0;
        particles[k].mass = 1.0;
    }
    sim::assignRandomVelocities(particles, 1.0, 1, true);
    sim::EngineConfig c;
    c.boundaries.width = c.boundaries.height = box;
    c.boundaries.periodicX = c.boundaries.periodicZ = true;
    c.gravity = sim::Vec2::Zero();
    c.particleMaterial = sim::Material::elasticSmooth();
    c.characteristicTime = 1.0;
    return sim::EngineT<Queue>(c, particles, 0.0);
}

/// Runs until `collisions` more collisions have happened (in steps of simulated time).
template <class Queue> void runCollisions(sim::EngineT<Queue>& engine, double collisions) {
    const double target = double(engine.counters().collisions) + collisions;
    // Collision rate per unit time, estimated as we go; start with a short step.
    double step = 0.01;
    while (double(engine.counters().collisions) < target) {
        const std::uint64_t before = engine.counters().collisions;
        engine.runUntil(engine.now() + step);
        const double done = double(engine.counters().collisions - before);
        const double left = target - double(engine.counters().collisions);
        if (done > 0.0) step = std::max(step * 0.1, std::min(step * 4.0, step * left / done));
        else step *= 4.0;
    }
}

template <class Queue> void benchGas(int n, const BenchOptions& o, const char* queueName) {
    auto engine = makeGas<Queue>(n);
    runCollisions(engine, 10.0 * n);  // warm-up: forget the lattice
    const sim::Counters before = engine.counters();
    const double e0 = engine.energies().total();
    const double measured = std::max(o.minimumCollisions, o.collisionsPerParticle * n);
    const auto began = Clock::now();
    runCollisions(engine, measured);
    const double wall = seconds(began);
    const sim::Counters& after = engine.counters();
    const double collisions = double(after.collisions - before.collisions);
    const double events = double(after.events - before.events);
    std::printf("gas  %-8s N = %-8d %12.0f %14.3g %14.3g %11.2g %12.2g\n", queueName, n, collisions, events / wall,
                collisions / wall, std::abs(engine.energies().total() / e0 - 1.0), engine.currentMaxOverlap());
    std::fflush(stdout);
}

template <class Queue> void longRun(double total) {
    auto engine = makeGas<Queue>(10000);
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

void benchScene(const std::string& path) {
    scene::SceneSpec spec = scene::parseSceneFile(path);
    RunOptions options;
    options.outputDir = std::filesystem::temp_directory_path() / ("grainreel-bench-" + std::to_string(::getpid()));
    options.resolvedScene = scene::resolvedSceneToml(spec);
    const RunReport report = runScene(spec, options);
    const auto& s = report.summary;
    const double runSeconds = s["wall_seconds"].get<double>() - s["relax_wall_seconds"].get<double>();
    const double collisions = double(s["collisions"].get<std::uint64_t>() + s["wall_collisions"].get<std::uint64_t>());
    std::printf("scene %-40s N = %-6d run %.3g s simulated: %.3g events/s, %.3g collisions/s (pair + wall), "
                "relaxation %.3g s wall\n",
                path.c_str(), s["n_particles"].get<int>(), s["sim_time"].get<double>(),
                s["events_per_second"].get<double>(), collisions / runSeconds, s["relax_wall_seconds"].get<double>());
    std::error_code ec;
    std::filesystem::remove_all(options.outputDir, ec);
}

} // namespace

int runBench(const BenchOptions& o) {
    std::printf("grainreel bench (one core; elastic hard-disk gas at area fraction 0.5, periodic)\n");
    if (!o.scenePath.empty()) benchScene(o.scenePath);
    std::printf("gas  queue    size         collisions       events/s   collisions/s   |dE/E|    max overlap\n");
    for (int n : o.gasSizes) {
        if (o.queue == "calendar" || o.queue == "both") benchGas<sim::CalendarQueue>(n, o, "calendar");
        if (o.queue == "tree" || o.queue == "both") benchGas<sim::EventTree>(n, o, "tree");
    }
    if (o.longRunCollisions > 0.0) longRun<sim::CalendarQueue>(o.longRunCollisions);
    return 0;
}

} // namespace grainreel::app
