#include "app/run/MovieScales.hpp"

#include "app/run/Pictures.hpp"
#include "observe/CollisionWindow.hpp"

#include <map>
#include <memory>

namespace grainreel::app {

namespace {

constexpr int kSlices = 500;  // runUntil boundaries, for progress and interrupts; they touch no state

}  // namespace

void scheduleBottomRemoval(const scene::SceneSpec& spec, sim::Engine& engine, Timetable& timetable, bool resuming) {
    if (!spec.run.removeBottomAt || !engine.config().boundaries.walls[static_cast<int>(sim::Side::Bottom)].present)
        return;
    if (*spec.run.removeBottomAt > 0.0)
        timetable.add(
            "remove_bottom", {0, *spec.run.removeBottomAt}, [](const Timetable::Occurrence&) { return std::nullopt; },
            [&engine](const Timetable::Occurrence&) { engine.setWallPresent(sim::Side::Bottom, false); });
    else if (!resuming)
        engine.setWallPresent(sim::Side::Bottom, false);
}

bool needsMovieScalePass(const scene::SceneSpec& spec) {
    for (const scene::MovieSpec& movie : spec.movies)
        if (movieScaleOverRun(movie.style)) return true;
    return false;
}

std::optional<std::vector<std::optional<double>>>
measureMovieExtremes(const scene::SceneSpec& spec, const sim::EngineConfig& config, const sim::Engine& atZero,
                     ProgressStyle progressStyle, const std::function<int()>& interruptedBy) {
    sim::Engine engine(config, atZero.states(), atZero.now());
    Timetable timetable(engine, false);
    scheduleBottomRemoval(spec, engine, timetable, false);
    const double end = spec.run.duration;

    // Each movie's frames as the run schedules them, each measured as drawn (drawPanel's values).
    std::vector<std::optional<double>> extremes(spec.movies.size());
    std::map<double, std::unique_ptr<observe::CollisionWindow>> windows;
    for (std::size_t i = 0; i < spec.movies.size(); ++i) {
        const scene::MovieSpec& movie = spec.movies[i];
        if (!movieScaleOverRun(movie.style)) continue;
        extremes[i] = 0.0;
        const double last = movie.end ? *movie.end : end;
        if (movie.start > last) continue;
        observe::CollisionWindow* window = nullptr;
        if (movie.style.colour == scene::ColourMode::Collisions) {
            auto& w = windows[movie.style.collisionWindow];
            if (!w) {
                w = std::make_unique<observe::CollisionWindow>(engine.size(), movie.style.collisionWindow);
                engine.addObserver(w.get());
            }
            window = w.get();
        }
        const render::Rect view = pictureView(movie.style, engine, last);
        timetable.add("movie:" + movie.name, {0, movie.start},
                      Timetable::everyInterval(movie.frameInterval, last, movie.start),
                      [&engine, &movie, &extremes, window, view, i](const Timetable::Occurrence&) {
                          PanelInputs in{engine, movie.style, engine.now()};
                          if (window) in.collisionCounts = &window->countsAt(engine.now());
                          PictureScale scratchScale = initialScale(movie.style, engine, engine.now());
                          std::vector<double> values;
                          in.scale = &scratchScale;
                          in.values = &values;
                          render::Frame scratch = movieLayout(movie, view);
                          drawPanel(scratch, in, view, 0.0);
                          *extremes[i] = std::max(*extremes[i], extremeOf(movie.style.colour, values));
                      });
    }

    Progress progress(progressStyle, spec.name + " (movie scale)", engine.now(), end);
    const double start = engine.now();
    for (int k = 1; k <= kSlices; ++k) {
        if (interruptedBy() != 0) return std::nullopt;
        const double t = k == kSlices ? end : start + (end - start) * k / kSlices;
        const sim::RunStatus status = engine.runUntil(t);
        progress.update(engine.now(), engine.counters().events);
        if (status == sim::RunStatus::Stalled) break;  // the run stalls there too
        if (status == sim::RunStatus::Stopped) return std::nullopt;
    }
    progress.finish(engine.now(), engine.counters().events);
    return extremes;
}

}  // namespace grainreel::app
