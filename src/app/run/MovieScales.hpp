#pragma once
/// scale = "run" for movies: a movie is encoded while the run goes on, so its colour range over
/// the whole run is measured first, by running the physics once more without pictures from the
/// engine at t = 0. The engine is deterministic and pictures only read it, so the run that draws
/// the frames reaches the same states at the same times: the range is the largest value over the
/// very frames drawn (docs/scene.md, `scale`).

#include "app/Progress.hpp"
#include "app/run/Timetable.hpp"
#include "scene/SceneSpec.hpp"
#include "sim/Engine.hpp"

#include <functional>
#include <optional>
#include <vector>

namespace grainreel::app {

/// Schedules the removal of the bottom at run.remove_bottom_at (at once where that is 0 and the
/// run is not resumed); the same for the run and for the first pass.
void scheduleBottomRemoval(const scene::SceneSpec& spec, sim::Engine& engine, Timetable& timetable, bool resuming);

/// Whether some movie of spec takes scale = "run" (movieScaleOverRun).
bool needsMovieScalePass(const scene::SceneSpec& spec);

/// The first pass: from atZero's state (t = 0, relaxed) under config, the largest value
/// (Pictures' extremeOf) of each movie's colour quantity over the discs its frames show, by
/// movie index; nullopt for a movie without scale = "run". A stall ends the pass where the run
/// will stall too. Returns nullopt when interruptedBy() says the run was interrupted.
std::optional<std::vector<std::optional<double>>>
measureMovieExtremes(const scene::SceneSpec& spec, const sim::EngineConfig& config, const sim::Engine& atZero,
                     ProgressStyle progress, const std::function<int()>& interruptedBy);

}  // namespace grainreel::app
