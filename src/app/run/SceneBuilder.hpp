#pragma once
/// SceneSpec -> the engine's configuration and initial particles.

#include "scene/SceneSpec.hpp"
#include "sim/Engine.hpp"

#include <vector>

namespace grainreel::app {

struct InitialState {
    std::vector<sim::ParticleState> particles;
    bool velocitiesGiven = false;  ///< the start file had vx,vz: no random velocities, no rescaling
    bool massesGiven = false;      ///< the start file had m; else the masses come from particles.density
    std::vector<int> lines;        ///< the start file's line of each particle (input index); empty for a lattice
};

/// Engine configuration of the run after t = 0 (materials on, every wall of the scene present).
sim::EngineConfig engineConfig(const scene::SceneSpec& spec, double largestDiameter);

/// Lattice or start file, diameters, masses, velocities, checked by checkInitialState: the one
/// preparation that `grainreel check` and a run share. Throws scene::SceneError naming the start
/// file and line of each bad row (std::runtime_error for an unreadable file).
InitialState initialState(const scene::SceneSpec& spec);

double largestDiameter(const std::vector<sim::ParticleState>& particles);

}  // namespace grainreel::app
