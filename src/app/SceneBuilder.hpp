#pragma once
/// SceneSpec -> the engine's configuration and initial particles.

#include "scene/SceneSpec.hpp"
#include "sim/Engine.hpp"

#include <vector>

namespace grainreel::app {

struct InitialState {
    std::vector<sim::ParticleState> particles;
    bool velocitiesGiven = false;  ///< the start file had vx,vz: no random velocities, no rescaling
};

/// Engine configuration of the run after t = 0 (materials on, every wall of the scene present).
sim::EngineConfig engineConfig(const scene::SceneSpec& spec, double largestDiameter);

/// Lattice or start file, diameters, masses, velocities. Throws std::runtime_error naming the
/// start file and line for a bad file.
InitialState initialState(const scene::SceneSpec& spec);

double largestDiameter(const std::vector<sim::ParticleState>& particles);

} // namespace grainreel::app
