#pragma once
/// The periodic elastic hard-disk gas: the system `grainreel bench` times (and
/// bench/compare/compare.sh compares two builds on), and the box the gas-theory validations run in.

#include "sim/Engine.hpp"
#include "sim/Preparation.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace grainreel::sim {

/// A square periodic box of side `box`, no gravity, elastic smooth discs, stall detection on
/// the unit time scale of unit discs.
inline EngineConfig periodicElasticGas(double box) {
    EngineConfig c;
    c.boundaries.width = c.boundaries.height = box;
    c.boundaries.periodicX = c.boundaries.periodicZ = true;
    c.gravity = Vec2::Zero();
    c.particleMaterial = Material::elasticSmooth();
    c.characteristicTime = 1.0;
    return c;
}

/// The bench's gas: N unit discs (d = 1, m = 1) at area fraction 0.5 in a periodic square,
/// starting on a square lattice with Gaussian velocities, sqrt(<v^2>) = 1 (seed 1).
template <class Queue>
EngineT<Queue> makeBenchGas(int n) {
    constexpr double kAreaFraction = 0.5;
    const int side = static_cast<int>(std::ceil(std::sqrt(double(n))));
    const double box = std::sqrt(n * std::numbers::pi / 4.0 / kAreaFraction);
    const double spacing = box / side;
    std::vector<ParticleState> particles(n);
    for (int k = 0; k < n; ++k) {
        particles[k].position = Vec2((k % side + 0.5) * spacing, (k / side + 0.5) * spacing);
        particles[k].diameter = 1.0;
        particles[k].mass = 1.0;
    }
    assignRandomVelocities(particles, 1.0, 1, true);
    return EngineT<Queue>(periodicElasticGas(box), particles, 0.0);
}

/// Runs until `collisions` more collisions have happened, in steps of simulated time; `step`
/// is the step to start with, and is left adapted to the collision rate for the next call.
template <class Queue>
void runCollisions(EngineT<Queue>& engine, double collisions, double& step) {
    const double target = double(engine.counters().collisions) + collisions;
    while (double(engine.counters().collisions) < target) {
        const double before = double(engine.counters().collisions);
        engine.runUntil(engine.now() + step);
        const double done = double(engine.counters().collisions) - before;
        const double left = target - double(engine.counters().collisions);
        if (done > 0.0)
            step = std::max(step * 0.1, std::min(step * 4.0, step * left / done));
        else
            step *= 4.0;
    }
}

}  // namespace grainreel::sim
