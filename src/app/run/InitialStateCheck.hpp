#pragma once
/// The whole check of a scene's initial particles, before anything is built: what the engine
/// would refuse at the start of a run is refused here, at the start file's line.

#include "app/run/SceneBuilder.hpp"
#include "scene/SceneSpec.hpp"

namespace grainreel::app {

/// Checks every particle of `state` (from initialState): positive diameter and mass, finite
/// numbers, inside the box (within sim::kStartTolerance of a diameter), no two overlapping by
/// more than that, and the limits of scene/Limits.hpp (grid cells, extents, energies, profile
/// bins). O(N) for equal sizes, with a hashed cell grid for each factor of 2 in diameter down to
/// 2^-20 d_max (O(N log2(d_max / d_min)) for mixed sizes); smaller diameters share one grid.
/// Throws scene::SceneError with one line per problem, "FILE:LINE: ..." for start-file rows.
void checkInitialState(const scene::SceneSpec& spec, const InitialState& state);

}  // namespace grainreel::app
