#pragma once
/// A scene's picture requests ([[movie]], [[snapshots]]) wired to one run: the observers their
/// colour modes need, the captures scheduled on the run's timetable, the render threads, and
/// their part of a checkpoint. runScene (SceneRunner.cpp) owns one; Pictures.hpp draws a frame.

#include "app/OutputFiles.hpp"
#include "app/run/Pictures.hpp"
#include "app/run/SceneRunner.hpp"
#include "app/run/Timetable.hpp"
#include "observe/Cracks.hpp"
#include "scene/SceneSpec.hpp"
#include "sim/BinaryState.hpp"
#include "sim/Engine.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace grainreel::app {

/// Observers built only for the colour modes asked for, frames and panels captured by scheduled
/// actions, rendering on PictureWriter's thread.
class ScenePictures {
public:
    /// movieExtremes: by movie, the first pass's extreme of a movie with scale = "run"
    /// (MovieScales.hpp); empty when resuming (the checkpoint has the scales).
    ScenePictures(const scene::SceneSpec& spec, sim::Engine& engine, Timetable& timetable, OutputFiles& out,
                  const RunOptions& options, const std::vector<std::optional<double>>& movieExtremes)
        : m_engine(engine), m_out(out) {
        if (spec.movies.empty() && spec.snapshots.empty()) return;
        const double end = spec.run.duration;

        // Trajectories of chosen particles, sampled every kTrajectoryInterval.
        for (const auto* style : styles(spec))
            for (int number : style->particles) m_trajectories.emplace(number - 1, std::vector<render::Point>{});
        if (!m_trajectories.empty())
            timetable.add("trajectories", {0, 0.0}, Timetable::everyInterval(kTrajectoryInterval, end),
                          [this](const Timetable::Occurrence& at) { sampleTrajectories(at.time); });

        // One writer (render thread) per anti-aliasing setting in use.
        std::map<int, std::vector<PictureTarget>> targets;
        for (const scene::MovieSpec& movie : spec.movies) {
            PictureTarget t;
            t.kind = PictureTarget::Kind::Movie;
            t.path = out.reservePath(movie.name + ".mp4");
            if (movie.pngFrames) {
                t.framesDir = out.reservePath(movie.name + "_frames", true);
                t.keptFramesDir = out.dir() / keptFramesName(movie);
            }
            t.video.fps = movie.fps;
            t.video.crf = movie.crf;
            t.video.preset = movie.preset;
            t.png.compressionLevel = movie.pngCompression;
            m_outputs.push_back(movie.name + ".mp4");
            if (movie.pngFrames) m_outputs.push_back(movie.name + "_frames");
            m_movieFrames.push_back(0);
            const int msaa = movie.style.msaa;
            const int index = static_cast<int>(targets[msaa].size());
            targets[msaa].push_back(t);
            const double movieEnd = movie.end ? *movie.end : end;
            m_movieRequests.push_back({&movie,
                                       msaa,
                                       index,
                                       pictureView(movie.style, engine, movieEnd),
                                       t.path,
                                       t.framesDir,
                                       {},
                                       0,
                                       t.keptFramesDir,
                                       initialScale(movie.style, engine, movieEnd)});
            const std::size_t m = m_movieRequests.size() - 1;
            if (m < movieExtremes.size() && movieExtremes[m])
                setRangeTo(movie.style.colour, *movieExtremes[m], m_movieRequests.back().scale);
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
            m_strips.push_back(std::make_unique<StripRequest>(
                strip, msaa, index, pictureView(strip.style, engine, last), initialScale(strip.style, engine, last)));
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
            if (style->colour == scene::ColourMode::Collisions && !m_firstCollisionWindow)
                m_firstCollisionWindow = style->collisionWindow;
            if (style->colour == scene::ColourMode::Collisions) collisionWindow(style->collisionWindow);
            if (style->colour == scene::ColourMode::Dv) velocityWindow(style->dvInterval);
        }

        // Schedule the captures.
        for (std::size_t i = 0; i < m_movieRequests.size(); ++i) {
            const MovieRequest& m = m_movieRequests[i];
            const double last = m.spec->end ? *m.spec->end : end;
            if (m.spec->start > last) continue;
            timetable.add("movie:" + m.spec->name, {0, m.spec->start},
                          Timetable::everyInterval(m.spec->frameInterval, last, m.spec->start),
                          [this, &m, i](const Timetable::Occurrence&) {
                              PanelInputs in = inputs(m.spec->style);
                              in.scale = &m_movieRequests[i].scale;
                              m_writers.at(m.msaa)->submit(m.target, movieFrame(*m.spec, in, m.view));
                              ++m_movieFrames[i];
                          });
        }
        for (auto& strip : m_strips) {
            StripRequest* r = strip.get();
            const auto times = Timetable::listed(r->spec.times);
            const double first = *std::min_element(r->spec.times.begin(), r->spec.times.end());
            timetable.add("snapshots:" + r->spec.name, {0, first}, times, [this, r](const Timetable::Occurrence&) {
                r->strip.addPanel(inputs(r->spec.style));
                // A copy: a checkpoint after this keeps the strip, for a resumed run to write.
                if (r->strip.complete()) m_writers.at(r->msaa)->submit(r->target, r->strip.frame());
            });
        }
    }

    /// Renders what is queued and closes every picture. A run that ended early (unreached not
    /// empty: why) submits its strips with the panels they have, the others marked as not
    /// reached, and drops the movies that got no frame (summary.json's "not_written").
    void finish(const std::string& unreached) {
        if (!unreached.empty())
            for (auto& r : m_strips)
                if (!r->strip.complete()) {
                    r->strip.markUnreached(unreached);
                    m_writers.at(r->msaa)->submit(r->target, r->strip.take());
                }
        for (auto& [msaa, writer] : m_writers) {
            writer->finish();
        }
        // A movie made in parts (at checkpoints) is joined: the parts, then what came after; so
        // are its PNG frames.
        for (MovieRequest& m : m_movieRequests) {
            if (!m.keptFramesDir.empty()) linkKeptFrames(m);
            if (m.parts.empty()) continue;
            std::vector<std::string> files;
            for (const std::string& part : m.parts) files.push_back((m_out.dir() / part).string());
            if (std::filesystem::exists(m.path)) files.push_back(m.path.string());
            render::concatenateMovies(files, m.path.string());
        }
        if (unreached.empty()) return;
        const auto drop = [this](const std::string& name) {
            m_out.discard(name);
            m_outputs.erase(std::find(m_outputs.begin(), m_outputs.end(), name));
            m_dropped.push_back(name);
        };
        for (std::size_t i = 0; i < m_movieRequests.size(); ++i)
            if (m_movieFrames[i] == 0) {
                drop(m_movieRequests[i].spec->name + ".mp4");
                if (m_movieRequests[i].spec->pngFrames) drop(m_movieRequests[i].spec->name + "_frames");
            }
    }
    const std::vector<std::string>& dropped() const { return m_dropped; }
    /// The thresholds shade_cracks measures bands with (the scene's crack diagram's, or the defaults).
    void shadeCracksWith(const observe::CrackMeasureCriteria& criteria) { m_crackCriteria = criteria; }

    /// The movie parts of a run that completed: joined into their movies, no longer needed.
    void removeParts() {
        for (MovieRequest& m : m_movieRequests) {
            for (const std::string& part : m.parts) m_out.removeCommitted(part);
            m.parts.clear();
            if (!m.keptFramesDir.empty()) m_out.removeCommitted(keptFramesName(*m.spec));
        }
    }

    /// For a checkpoint: closes each movie's frames since the last part as a part of its own
    /// (".NAME.partNNNNNN.mp4"), which the render thread puts in place while the run goes on;
    /// returns the parts the checkpoint needs (all of them, so far).
    std::vector<std::string> cut(std::uint64_t sequence) {
        std::map<int, std::vector<std::pair<int, std::filesystem::path>>> perWriter;
        std::vector<std::string> needed;
        for (std::size_t i = 0; i < m_movieRequests.size(); ++i) {
            MovieRequest& m = m_movieRequests[i];
            if (m_movieFrames[i] > m.framesInParts) {
                char number[32];
                std::snprintf(number, sizeof number, "%06llu", static_cast<unsigned long long>(sequence));
                const std::string part = "." + m.spec->name + ".part" + number + ".mp4";
                m_out.expect(part);
                if (!m.keptFramesDir.empty() && m.parts.empty() && !m_out.adopt(keptFramesName(*m.spec)))
                    m_out.expect(keptFramesName(*m.spec));
                perWriter[m.msaa].emplace_back(m.target, m_out.dir() / part);
                m.parts.push_back(part);
                m.framesInParts = m_movieFrames[i];
            }
            needed.insert(needed.end(), m.parts.begin(), m.parts.end());
        }
        for (auto& [msaa, parts] : perWriter) m_writers.at(msaa)->cut(std::move(parts));
        return needed;
    }

    void writeState(sim::StateWriter& out) const {
        out.putTag("PICT");
        out.put<std::uint64_t>(m_movieRequests.size());
        for (std::size_t i = 0; i < m_movieRequests.size(); ++i) {
            const MovieRequest& m = m_movieRequests[i];
            out.put(m.view);
            out.put<std::int64_t>(m_movieFrames[i]);
            out.put<std::uint64_t>(m.parts.size());
            for (const std::string& part : m.parts) out.putString(part);
            out.put(m.scale.low);
            out.put(m.scale.high);
            out.put(m.scale.dvScale);
            out.put(m.scale.dvLength);
        }
        out.put<std::uint64_t>(m_strips.size());
        for (const auto& r : m_strips) {
            out.put(r->view);
            out.put<std::int32_t>(r->strip.panelsAdded());
            writeFrame(out, r->strip.frame());
            r->strip.writeState(out);
        }
        out.put<std::uint64_t>(m_trajectories.size());
        for (const auto& [k, points] : m_trajectories) {
            out.put<std::int32_t>(k);
            out.putVector(points);
        }
        out.putVector(m_trajectoryTimes);
        out.put<std::uint64_t>(m_collisionWindows.size());
        for (const auto& [window, w] : m_collisionWindows) {
            out.put(window);
            w->writeState(out);
        }
        out.put<std::uint64_t>(m_velocityWindows.size());
        for (const auto& [interval, w] : m_velocityWindows) {
            out.put(interval);
            w->writeState(out);
        }
    }

    /// Restores into ScenePictures made for the same scene; the movies' parts are taken as this run's
    /// outputs, and a movie's PNG frames so far are carried into its new frames folder.
    void readState(sim::StateReader& in, std::vector<std::string>& warnings) {
        in.expectTag("PICT");
        in.getLength("movies", 8, m_movieRequests.size());
        for (std::size_t i = 0; i < m_movieRequests.size(); ++i) {
            MovieRequest& m = m_movieRequests[i];
            m.view = in.get<render::Rect>("movie view");
            m_movieFrames[i] = in.get<std::int64_t>("movie frames");
            m.framesInParts = m_movieFrames[i];
            m.parts.resize(in.getLength("movie parts", 8));
            for (std::string& part : m.parts) {
                part = in.getString("movie part");
                if (!m_out.adopt(part))
                    throw std::runtime_error("cannot resume " + (m_out.dir() / part).string() +
                                             ": this part of movie " + m.spec->name + " is missing");
            }
            m.scale.low = in.get<double>("movie scale low");
            m.scale.high = in.get<double>("movie scale high");
            m.scale.dvScale = in.get<double>("movie dv scale");
            m.scale.dvLength = in.get<double>("movie dv length");
            if (!m.framesDir.empty()) {
                m_writers.at(m.msaa)->setFirstFrameNumber(m.target, m_movieFrames[i]);
                carryFrames(m, m_movieFrames[i], warnings);
            }
        }
        in.getLength("snapshot strips", 8, m_strips.size());
        for (auto& r : m_strips) {
            r->view = in.get<render::Rect>("strip view");
            const int added = in.get<std::int32_t>("strip panels");
            r->strip.restore(readFrame(in), added, r->view);
            r->strip.readState(in);
            if (r->strip.complete()) m_writers.at(r->msaa)->submit(r->target, r->strip.frame());
        }
        in.getLength("trajectories", 8, m_trajectories.size());
        for (auto& [k, points] : m_trajectories) {
            if (in.get<std::int32_t>("trajectory particle") != k) throw sim::corruptCheckpoint("trajectory particle");
            points = in.getVector<render::Point>("trajectory");
        }
        m_trajectoryTimes = in.getVector<double>("trajectory times");
        in.getLength("collision windows", 8, m_collisionWindows.size());
        for (auto& [window, w] : m_collisionWindows) {
            if (in.get<double>("window") != window) throw sim::corruptCheckpoint("collision window");
            w->readState(in);
        }
        in.getLength("velocity windows", 8, m_velocityWindows.size());
        for (auto& [interval, w] : m_velocityWindows) {
            if (in.get<double>("interval") != interval) throw sim::corruptCheckpoint("velocity window");
            w->readState(in);
        }
    }
    const std::vector<std::string>& outputs() const { return m_outputs; }
    /// Collisions per particle at now() in the window of the first picture coloured by
    /// collisions (a trajectory's "collisions" column, which the parser allows only then).
    const std::vector<int>& collisionCounts() {
        if (!m_firstCollisionWindow)
            throw std::logic_error("ScenePictures::collisionCounts: no picture counts collisions");
        return collisionWindow(*m_firstCollisionWindow).countsAt(m_engine.now());
    }
    /// Movie frames and strips of the whole run (a resumed one's included): what an
    /// uninterrupted run renders.
    long framesRendered() const {
        long frames = static_cast<long>(m_strips.size());
        for (long n : m_movieFrames) frames += n;
        return frames;
    }
    /// Per movie: its frames' size (the key widens them beyond movie.width), the pixel row of the
    /// top of its view (the time stamp lies above it) and the column of its right edge (the key
    /// lies right of it), for comparisons that leave the text out (grainreel tradeoff across
    /// resolutions).
    nlohmann::ordered_json movieLayouts() const {
        nlohmann::ordered_json all = nlohmann::ordered_json::object();
        for (const MovieRequest& m : m_movieRequests) {
            const render::Frame layout = movieLayout(*m.spec, m.view);
            auto& movie = all[m.spec->name] = {{"width", layout.width},
                                               {"height", layout.height},
                                               {"view_top_px", movieViewTopPixels(*m.spec, m.view)},
                                               {"view_right_px", movieViewRightPixels(*m.spec, m.view)}};
            // The colour range every frame shows, in the mode's unit.
            if (hasColourScale(m.spec->style.colour)) movie["colour_scale"] = {m.scale.low, m.scale.high};
        }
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
        std::filesystem::path path;       ///< where the writer puts the movie (a temporary)
        std::filesystem::path framesDir;  ///< its PNG frames' temporary folder, or empty
        std::vector<std::string> parts;   ///< closed at checkpoints, in order (output names)
        long framesInParts = 0;
        std::filesystem::path keptFramesDir;  ///< PNG frames closed at checkpoints, or empty
        PictureScale scale;                   ///< the same for every frame
    };

    static std::string keptFramesName(const scene::MovieSpec& movie) { return "." + movie.name + "_frames.kept"; }

    /// Links (or copies) the PNG frames kept at checkpoints into the movie's frames folder.
    static void linkKeptFrames(const MovieRequest& m) {
        std::error_code ec;
        for (std::filesystem::directory_iterator it(m.keptFramesDir, ec), end; !ec && it != end; it.increment(ec)) {
            const std::filesystem::path to = m.framesDir / it->path().filename();
            std::error_code linkError;
            std::filesystem::create_hard_link(it->path(), to, linkError);
            if (linkError)
                std::filesystem::copy_file(it->path(), to, std::filesystem::copy_options::overwrite_existing,
                                           linkError);
        }
    }

    /// The frames before the checkpoint, from where the checkpoints kept them (or, from an
    /// older run, its NAME_frames), into the new frames folder; missing ones are named.
    void carryFrames(const MovieRequest& m, long count, std::vector<std::string>& warnings) {
        const std::filesystem::path earlier = m_out.dir() / (m.spec->name + "_frames");
        m_out.adopt(keptFramesName(*m.spec));
        long missing = 0;
        for (long k = 0; k < count; ++k) {
            char name[32];
            std::snprintf(name, sizeof name, "%06ld.png", k);
            if (std::filesystem::exists(m.keptFramesDir / name)) continue;  // linked in at the end
            std::error_code ec;
            std::filesystem::copy_file(earlier / name, m.framesDir / name, ec);
            if (ec) ++missing;
        }
        if (missing > 0)
            warnings.push_back(earlier.string() + ": " + std::to_string(missing) + " of the " + std::to_string(count) +
                               " PNG frames before the checkpoint are missing (the run before was killed before it "
                               "wrote them); the movie has every frame");
    }
    struct StripRequest {
        StripRequest(const scene::SnapshotsSpec& s, int m, int t, render::Rect v, PictureScale scale)
            : spec(s), msaa(m), target(t), view(v), strip(s, v, scale) {}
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

    void sampleTrajectories(double t) {
        m_trajectoryTimes.push_back(t);
        for (auto& [k, points] : m_trajectories) {
            if (k < 0 || k >= m_engine.size()) continue;
            const sim::Vec2 r = m_engine.position(k);
            points.push_back({r.x(), r.y()});
        }
    }

    /// What a panel of this style needs, read at now().
    PanelInputs inputs(const scene::PictureStyle& style) {
        PanelInputs in{m_engine, style, m_engine.now()};
        if (style.colour == scene::ColourMode::Collisions)
            in.collisionCounts = &collisionWindow(style.collisionWindow).countsAt(m_engine.now());
        if (style.colour == scene::ColourMode::Dv)
            in.velocityChanges = &velocityWindow(style.dvInterval).changesAt(m_engine.now());
        if (style.shadeCracks) {
            // The crack measures at this instant (a pure function of the positions), with the
            // crack diagram's thresholds: diffuse bands kind 0, open ones kind 1.
            m_bands.clear();
            const observe::CrackMeasures measures =
                observe::measureCracks(observe::discsOf(m_engine), m_engine.config().boundaries.width, m_crackCriteria);
            for (const observe::CrackBand& band : measures.bands)
                m_bands.push_back(ShadedBand{band.zLow, band.zHigh, band.kind == observe::CrackClass::Open ? 1 : 0});
            in.bands = &m_bands;
        }
        if (!style.particles.empty()) {
            // The last kTrail of each path.
            m_trajectoryScratch.clear();
            const auto first =
                std::lower_bound(m_trajectoryTimes.begin(), m_trajectoryTimes.end(), m_engine.now() - kTrail);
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
    OutputFiles& m_out;
    std::vector<std::string> m_outputs;
    std::vector<MovieRequest> m_movieRequests;
    std::vector<long> m_movieFrames;                ///< per movie: frames submitted
    std::vector<ShadedBand> m_bands;                ///< the last panel's cracks (shade_cracks)
    observe::CrackMeasureCriteria m_crackCriteria;  ///< shade_cracks' thresholds: the crack diagram's
    std::vector<std::string> m_dropped;
    std::vector<std::unique_ptr<StripRequest>> m_strips;
    std::map<int, std::unique_ptr<PictureWriter>> m_writers;
    std::map<double, std::unique_ptr<observe::CollisionWindow>> m_collisionWindows;
    std::optional<double> m_firstCollisionWindow;
    std::map<double, std::unique_ptr<observe::VelocityChangeWindow>> m_velocityWindows;
    std::map<int, std::vector<render::Point>> m_trajectories;
    std::vector<double> m_trajectoryTimes;
    std::vector<std::vector<render::Point>> m_trajectoryScratch;
};

}  // namespace grainreel::app
