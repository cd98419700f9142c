#pragma once
/// Scene picture requests ([[movie]], [[snapshots]]) -> plain render::Frame data, and the
/// render thread that turns frames into PNGs and movies while the engine runs on.
/// The physics-to-picture mapping (colour modes, Δv segments, walls) lives here, in the app
/// layer: render/ sees only discs, segments and labels.

#include "observe/CollisionWindow.hpp"
#include "render/Frame.hpp"
#include "render/Png.hpp"
#include "render/Renderer.hpp"
#include "render/VideoEncoder.hpp"
#include "scene/SceneSpec.hpp"
#include "sim/BinaryState.hpp"
#include "sim/Engine.hpp"

#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

namespace grainreel::app {

/// The scales of one whole picture (a movie or a strip), set once so that a colour or a length
/// means the same in every frame and panel.
struct PictureScale {
    double low = 0.0, high = 1.0;  ///< colour range in the mode's unit (collisions, m/s, rad/s)
    double dvScale = 0.0;          ///< m of arrow per m/s of Delta v; 0 = set by the first Delta v drawn
    double dvLength = 0.0;         ///< automatic dvScale: the length (m) its quantile of |Delta v| is drawn
};

/// The scales a picture of `style` starts with: scale, max_collisions, max_speed or max_omega
/// where given; else for speed |g| end (free fall from rest) or the fastest particle now, if
/// faster, and for omega that over the largest diameter (docs/scene.md, `scale`).
PictureScale initialScale(const scene::PictureStyle& style, const sim::Engine& engine, double end);

/// Whether a strip of `style` measures its colour range over its panels (scale = "run", or
/// automatic speed or omega).
bool scaleOverPanels(const scene::PictureStyle& style);

/// Whether the mode colours by a quantity on a scale (collisions, speed, omega).
bool hasColourScale(scene::ColourMode mode);

/// Whether a movie of `style` takes its colour range from a first pass over the run (scale =
/// "run" and a mode with a colour scale: collisions, speed, omega; MovieScales.hpp).
bool movieScaleOverRun(const scene::PictureStyle& style);

/// The largest of a picture's values of the mode's quantity (|omega| for omega), NaNs skipped;
/// 0 where there is none.
double extremeOf(scene::ColourMode mode, const std::vector<double>& values);

/// Sets the colour range of a picture measured over its panels or frames to what `extreme`
/// (extremeOf) spans: [0, extreme], for omega [-extreme, extreme] so that white stays omega = 0;
/// [low, low + 1] where extreme is 0.
void setRangeTo(scene::ColourMode mode, double extreme, PictureScale& scale);

/// A horizontal band to shade across a panel (a crack), heights in m; kind picks the tint, so
/// that any detector's classes (0, 1, ...) can be told apart.
struct ShadedBand {
    double bottom = 0.0, top = 0.0;
    int kind = 0;
};

/// What one panel shows, read from the engine at one instant.
struct PanelInputs {
    const sim::Engine& engine;
    const scene::PictureStyle& style;
    double time;
    const std::vector<int>* collisionCounts = nullptr;                      ///< colour "collisions"
    const std::vector<sim::Vec2>* velocityChanges = nullptr;                ///< colour "dv"
    const std::vector<std::vector<render::Point>>* trajectories = nullptr;  ///< per style.particles entry
    bool numberLabels = true;  ///< label chosen particles with their numbers
    /// Pixel sizes (margin, time stamp, walls, trajectories, numbers) are for the default picture
    /// height and scale with it, so that a picture at another resolution is the same picture
    /// sampled finer or coarser (docs/scene.md; grainreel tradeoff compares resolutions so).
    double pixelScale = 1.0;
    /// The picture's scales; null: initialScale's, for this panel alone. drawPanel sets an
    /// automatic dvScale at the first Delta v it draws.
    PictureScale* scale = nullptr;
    /// When set, one value per disc drawn (the mode's quantity, NaN for none), for a strip that
    /// colours its discs once its range is known.
    std::vector<double>* values = nullptr;
    const std::vector<ShadedBand>* bands = nullptr;  ///< style.shadeCracks
};

/// The width in pixels a key takes right of a picture of this height (even, for the video encoder).
int keyWidthPixels(double pixelScale);

/// Draws the key of style into frame, in the keyWidthPixels right of the frame's view, which
/// must have been widened for it (pixelScale as for the panels).
void drawKey(render::Frame& frame, const scene::PictureStyle& style, const PictureScale& scale, double keyLeftWorld,
             double pixelScale);

/// The pixel scale of a picture: its height over the height the pixel sizes are set for (1080
/// for a movie, 900 for a snapshot strip, docs/scene.md).
double pixelScaleOf(int height, int defaultHeight);

/// The world rectangle a picture shows: style.view, or x over the box and z from the lowest
/// point the pile can reach in free fall by `until` to a diameter above its top now.
render::Rect pictureView(const scene::PictureStyle& style, const sim::Engine& engine, double until);

/// Draws one panel's particles, walls and time label into frame, shifted by xOffset (world).
void drawPanel(render::Frame& frame, const PanelInputs& in, const render::Rect& view, double xOffset);

/// A movie frame without contents: its size, view and margins.
render::Frame movieLayout(const scene::MovieSpec& movie, const render::Rect& view);

/// The pixel row (from the top, fractional) of the top of a movie's view: the time stamp is
/// drawn above it, in the margin, and nothing else is but the walls' round ends.
double movieViewTopPixels(const scene::MovieSpec& movie, const render::Rect& view);

/// The pixel column (from the left, fractional) of the right edge of a movie's view: the key, when
/// the movie has one, lies right of it.
double movieViewRightPixels(const scene::MovieSpec& movie, const render::Rect& view);

/// One frame of a movie: width x height pixels showing view, and right of it the key if asked for.
render::Frame movieFrame(const scene::MovieSpec& movie, const PanelInputs& in, const render::Rect& view);

/// A picture's draw list in a checkpoint (a strip's panels so far).
void writeFrame(sim::StateWriter& out, const render::Frame& frame);
render::Frame readFrame(sim::StateReader& in);

/// A snapshot strip being filled panel by panel.
class SnapshotStrip {
public:
    /// scale: initialScale of the strip's style (its colour range is replaced at the end when
    /// scaleOverPanels).
    SnapshotStrip(const scene::SnapshotsSpec& spec, const render::Rect& view, PictureScale scale);
    void addPanel(PanelInputs in);  ///< the next of spec.times
    bool complete() const { return m_added == static_cast<int>(m_spec.times.size()); }
    int panelsAdded() const { return m_added; }
    /// A run that ends before the last panel (a stall, an interrupt): the places of the panels
    /// not reached say so, e.g. "t = 0.080 s: not reached (stalled at t = 0.034 s)".
    void markUnreached(const std::string& reason);
    render::Frame take() { return std::move(m_frame); }
    /// The strip so far, for a checkpoint.
    const render::Frame& frame() const { return m_frame; }
    void restore(render::Frame frame, int added, render::Rect view) {
        m_frame = std::move(frame);
        m_added = added;
        m_view = view;
    }
    /// The rest of the strip's state in a checkpoint: its scales and the values of its discs.
    void writeState(sim::StateWriter& out) const;
    void readState(sim::StateReader& in);
    const PictureScale& scale() const { return m_scale; }

private:
    /// Widens the strip to the left until the particle numbers fit inside it.
    void keepLabelsInside();
    /// Once the last panel is in (or the run ended): colours over the panels' range, the key.
    void finishPanels();

    const scene::SnapshotsSpec& m_spec;
    render::Rect m_view;
    render::Frame m_frame;
    int m_added = 0;
    PictureScale m_scale;
    std::vector<double> m_values;  ///< per disc of m_frame, when the range is over the panels
};

/// Where rendered frames go.
struct PictureTarget {
    enum class Kind { Movie, Png } kind = Kind::Png;
    std::filesystem::path path;       ///< the .mp4 or .png
    std::filesystem::path framesDir;  ///< movie: PNG frames too, when not empty
    /// movie with PNG frames: where a checkpoint's cut moves the frames so far, so that they
    /// outlive a killed run (framesDir is a temporary)
    std::filesystem::path keptFramesDir;
    render::VideoOptions video;
    render::PngOptions png;
};

/// Renders and encodes on its own thread, fed through a bounded queue, so simulation, rendering
/// and encoding overlap and memory stays bounded. Errors on the render thread surface at the
/// next submit() or at finish().
class PictureWriter {
public:
    PictureWriter(render::RendererOptions options, std::vector<PictureTarget> targets);
    ~PictureWriter();
    PictureWriter(const PictureWriter&) = delete;
    PictureWriter& operator=(const PictureWriter&) = delete;

    /// Queues a frame for target; blocks while the queue is full.
    void submit(int target, render::Frame frame);
    /// Renders what is queued, closes every movie and PNG; rethrows a render-thread error.
    void finish();
    /// After the frames queued so far, closes the movies' encoders and moves each target's file,
    /// whole, to the path given for it (a part, for a checkpoint), synced to disk; the next frame
    /// starts a new file at the target's path. Does not wait: the simulation goes on meanwhile.
    void cut(std::vector<std::pair<int, std::filesystem::path>> parts);
    /// The number of a movie's first PNG frame (a resumed run goes on from the frames before).
    void setFirstFrameNumber(int target, long number);

    long framesRendered() const { return m_rendered; }

private:
    struct Job {
        int target;  ///< kCut: close the encoders
        render::Frame frame;
        std::vector<std::pair<int, std::filesystem::path>> parts;  ///< kCut: where each target's file goes
    };
    static constexpr int kCut = -1;
    void work();
    void rethrowIfFailed();

    static constexpr std::size_t kQueueCapacity = 8;  // frames in flight between the threads

    render::RendererOptions m_options;
    std::vector<PictureTarget> m_targets;
    std::mutex m_mutex;
    std::condition_variable m_changed;
    std::deque<Job> m_queue;
    bool m_closed = false;
    std::exception_ptr m_error;
    long m_rendered = 0;
    std::map<int, long> m_firstFrames;
    std::thread m_thread;
};

}  // namespace grainreel::app
