#include "app/Pictures.hpp"

#include "render/ColorMap.hpp"
#include "render/Plot.hpp"
#include "render/Renderer.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <unistd.h>
#include <cmath>
#include <cstdio>

namespace grainreel::app {

using render::Rgba;
using scene::ColourMode;

namespace {

constexpr Rgba kBlack{0, 0, 0, 255};
constexpr Rgba kWallColour{40, 40, 40, 255};
constexpr Rgba kOutline{90, 90, 90, 255};
constexpr Rgba kPlainGrey{150, 150, 150, 255};
constexpr Rgba kNoSpin{255, 255, 255, 255};  // omega == 0: never touched by a rough contact
constexpr double kWallWidthPixels = 2.0;  // at the default picture height (PanelInputs::pixelScale)
constexpr double kMarginPixels = 24.0;    // room for the time stamp, at the default height
constexpr double kOutlineWidthPixels = 1.0;      // disc outlines, at the default height
constexpr double kOutlineMinRadiusPixels = 3.0;  // outlines only on discs this big, at the default height
constexpr double kArrowWidthPixels = 1.5;        // velocity-change arrows (Fig. 7(b)), at the default height
// The heights the pixel sizes above are for: a 1080-pixel movie and a 900-pixel strip (the
// schema's first defaults); other heights scale them.
constexpr int kMovieHeightPixels = 1080, kStripHeightPixels = 900;

std::string timeText(double t) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "t = %.3f s", t);
    return buf;
}

/// Colour of particle k for the modes that colour discs; automatic ranges are per picture.
struct Colouring {
    ColourMode mode;
    double scale = 1.0;  // maxCollisions, maxSpeed or maxOmega in use

    Colouring(const PanelInputs& in) : mode(in.style.colour) {
        const sim::Engine& e = in.engine;
        switch (mode) {
        case ColourMode::Collisions: scale = in.style.maxCollisions; break;
        case ColourMode::Speed:
            scale = in.style.maxSpeed;
            if (scale <= 0.0)
                for (int k = 0; k < e.size(); ++k) scale = std::max(scale, e.velocity(k).norm());
            break;
        case ColourMode::Omega:
            scale = in.style.maxOmega;
            if (scale <= 0.0)
                for (int k = 0; k < e.size(); ++k) scale = std::max(scale, std::abs(e.omega(k)));
            break;
        default: break;
        }
        if (!(scale > 0.0)) scale = 1.0;
    }

    Rgba of(const PanelInputs& in, int k) const {
        switch (mode) {
        case ColourMode::Collisions:
            return render::ColorMap::greyscale().at((*in.collisionCounts)[k] / scale);
        case ColourMode::Spin: {
            // Luding et al. Fig. 7(a): black clockwise (omega < 0 with z up), grey counter-clockwise.
            const double w = in.engine.omega(k);
            if (w == 0.0) return kNoSpin;
            return render::ColorMap::twoTone().at(w < 0.0 ? 0.0 : 1.0);
        }
        case ColourMode::Speed: return render::ColorMap::viridis().at(in.engine.velocity(k).norm() / scale);
        case ColourMode::Omega: return render::ColorMap::diverging().at(0.5 + 0.5 * in.engine.omega(k) / scale);
        case ColourMode::Dv: return Rgba{255, 255, 255, 255};
        case ColourMode::Plain: return kPlainGrey;
        }
        return kPlainGrey;
    }
};

} // namespace

render::Rect pictureView(const scene::PictureStyle& style, const sim::Engine& engine, double until) {
    if (style.view.size() == 4) return render::Rect{style.view[0], style.view[1], style.view[2], style.view[3]};
    const sim::Boundaries& box = engine.config().boundaries;
    const double g = std::max(0.0, -engine.config().gravity.y());
    const double span = std::max(0.0, until - engine.now());
    const double fall = 0.5 * g * span * span;  // free fall from rest, initial speeds neglected
    if (!style.particles.empty()) {
        // Chosen particles (Fig. 1(c)): a close-up of them and the nearest side wall.
        double left = 1e300, right = -1e300, lo = 1e300, hi = -1e300, d = 0.0;
        for (int number : style.particles) {
            if (number < 1 || number > engine.size()) continue;
            const sim::Vec2 r = engine.position(number - 1);
            left = std::min(left, r.x());
            right = std::max(right, r.x());
            lo = std::min(lo, r.y());
            hi = std::max(hi, r.y());
            d = std::max(d, engine.diameter(number - 1));
        }
        if (d > 0.0) {
            if (box.walls[1].present && box.width - right < 4.0 * d) right = box.width;
            if (box.walls[0].present && left < 4.0 * d) left = 0.0;
            return render::Rect{left - 3.0 * d, lo - fall - 3.0 * d, right + 3.0 * d, hi + 3.0 * d};
        }
    }
    double lo = 0.0, hi = 0.0, left = 0.0, right = box.width, dmax = 0.0;
    if (engine.size() > 0) {
        lo = hi = engine.position(0).y();
        for (int k = 0; k < engine.size(); ++k) {
            const sim::Vec2 r = engine.position(k);
            lo = std::min(lo, r.y());
            hi = std::max(hi, r.y());
            dmax = std::max(dmax, engine.diameter(k));
            if (!box.walls[0].present && !box.periodicX) left = std::min(left, r.x() - dmax);
            if (!box.walls[1].present && !box.periodicX) right = std::max(right, r.x() + dmax);
        }
    }
    double bottom = lo - dmax - fall, top = hi + dmax;
    if (box.walls[2].present) bottom = std::min(bottom, 0.0);
    if (box.height > 0.0) top = std::max(top, box.height);
    return render::Rect{left, bottom, right, top};
}

void drawPanel(render::Frame& frame, const PanelInputs& in, const render::Rect& view, double xOffset) {
    const sim::Engine& e = in.engine;
    const scene::PictureStyle& style = in.style;
    const render::PixelFromWorld px = render::pixelFromWorld(frame);
    const Colouring colouring(in);

    const auto point = [xOffset](const sim::Vec2& r) { return render::Point{r.x() + xOffset, r.y()}; };
    // Outlines only where discs are big enough on screen for one to read as an edge: a radius
    // of 3 pixels at the default height, so that a picture at another height is the same
    // picture sampled finer or coarser (with or without outlines at every size).
    double dmax = 0.0;
    for (int k = 0; k < e.size(); ++k) dmax = std::max(dmax, e.diameter(k));
    const bool outlines = 0.5 * dmax * px.scale >= kOutlineMinRadiusPixels * in.pixelScale;

    const auto inView = [&view](const sim::Vec2& r, double radius) {
        return r.x() + radius >= view.left && r.x() - radius <= view.right && r.y() + radius >= view.bottom &&
               r.y() - radius <= view.top;
    };

    if (style.particles.empty()) {
        for (int k = 0; k < e.size(); ++k) {
            const sim::Vec2 r = e.position(k);
            const double radius = 0.5 * e.diameter(k);
            if (!inView(r, radius)) continue;
            render::Disc disc{point(r), radius, colouring.of(in, k)};
            if (outlines || style.colour == ColourMode::Dv) {
                disc.outline = kOutline;
                disc.outlineWidth = kOutlineWidthPixels * in.pixelScale;
            }
            frame.discs.push_back(disc);
        }
        if (style.colour == ColourMode::Dv) {
            // Luding et al. Fig. 7(b): the velocity change due to collisions in the last dt.
            const std::vector<sim::Vec2>& dv = *in.velocityChanges;
            double scale = style.dvScale;
            if (scale <= 0.0) {  // automatic: the largest change drawn two diameters long
                double largest = 0.0;
                for (const sim::Vec2& v : dv) largest = std::max(largest, v.norm());
                scale = largest > 0.0 ? 2.0 * dmax / largest : 0.0;
            }
            for (int k = 0; k < e.size(); ++k) {
                if (dv[k].squaredNorm() == 0.0) continue;
                const sim::Vec2 r = e.position(k);
                if (!inView(r, 0.5 * e.diameter(k))) continue;
                frame.segments.push_back(
                    render::Segment{point(r), point(r + scale * dv[k]), kArrowWidthPixels * in.pixelScale, kBlack, true});
            }
        }
    } else {
        // Chosen particles only, as filled markers with their trajectories (Fig. 1(c)).
        std::vector<std::pair<sim::Vec2, int>> chosen;  // position, number
        for (std::size_t c = 0; c < style.particles.size(); ++c) {
            const int k = style.particles[c] - 1;
            if (k < 0 || k >= e.size()) continue;
            if (in.trajectories && c < in.trajectories->size() && (*in.trajectories)[c].size() > 1) {
                render::Polyline line;
                line.width = 1.0 * in.pixelScale;
                line.colour = kOutline;
                for (const render::Point& p : (*in.trajectories)[c]) line.points.push_back({p.x + xOffset, p.y});
                frame.polylines.push_back(std::move(line));
            }
            frame.discs.push_back(render::Disc{point(e.position(k)), 0.5 * e.diameter(k), kBlack});
            chosen.emplace_back(e.position(k), k + 1);
        }
        if (in.numberLabels && !chosen.empty()) {
            // One label per row of particles, left of the row, so neighbours' numbers never overlap.
            std::sort(chosen.begin(), chosen.end(), [](const auto& a, const auto& b) {
                return a.first.y() != b.first.y() ? a.first.y() < b.first.y() : a.first.x() < b.first.x();
            });
            for (std::size_t a = 0; a < chosen.size();) {
                std::size_t b = a;
                std::string text;
                while (b < chosen.size() && std::abs(chosen[b].first.y() - chosen[a].first.y()) < 0.3 * dmax) {
                    text += text.empty() ? "#" : " #";
                    text += std::to_string(chosen[b].second);
                    ++b;
                }
                const sim::Vec2 leftmost = chosen[a].first - sim::Vec2(0.7 * dmax, 0.0);
                frame.labels.push_back(render::Label{text, point(leftmost), false, 11.0 * in.pixelScale, kBlack, render::Anchor::CentreRight});
                a = b;
            }
        }
    }

    if (style.walls) {
        const sim::Boundaries& box = e.config().boundaries;
        const auto wall = [&](double x0, double z0, double x1, double z1) {
            if (std::max(x0, x1) < view.left || std::min(x0, x1) > view.right) return;  // outside this panel
            frame.segments.push_back(render::Segment{{x0 + xOffset, z0}, {x1 + xOffset, z1}, kWallWidthPixels * in.pixelScale, kWallColour, false});
        };
        if (box.walls[0].present) wall(0.0, view.bottom, 0.0, view.top);
        if (box.walls[1].present) wall(box.width, view.bottom, box.width, view.top);
        if (box.walls[2].present) wall(0.0, 0.0, box.width, 0.0);
        if (box.walls[3].present) wall(0.0, box.height, box.width, box.height);
    }
    if (style.timeLabel) {
        render::Label label{timeText(in.time), {0.5 * (view.left + view.right) + xOffset, view.top}, false, 14.0 * in.pixelScale, kBlack,
                            render::Anchor::BottomCentre};
        frame.labels.push_back(label);
    }
}

void writeFrame(sim::StateWriter& out, const render::Frame& frame) {
    out.putTag("FRAM");
    out.put(frame.width);
    out.put(frame.height);
    out.put(frame.background);
    out.put(frame.view);
    out.put(frame.margin);
    out.putVector(frame.discs);
    out.putVector(frame.segments);
    out.put<std::uint64_t>(frame.polylines.size());
    for (const render::Polyline& line : frame.polylines) {
        out.putVector(line.points);
        out.put(line.width);
        out.put(line.colour);
    }
    out.put<std::uint64_t>(frame.labels.size());
    for (const render::Label& label : frame.labels) {
        out.putString(label.text);
        out.put(label.position);
        out.put(label.inPixels);
        out.put(label.size);
        out.put(label.colour);
        out.put(label.anchor);
    }
}

render::Frame readFrame(sim::StateReader& in) {
    in.expectTag("FRAM");
    render::Frame frame;
    frame.width = in.get<int>("frame width");
    frame.height = in.get<int>("frame height");
    frame.background = in.get<render::Rgba>("frame background");
    frame.view = in.get<render::Rect>("frame view");
    frame.margin = in.get<double>("frame margin");
    frame.discs = in.getVector<render::Disc>("frame discs");
    frame.segments = in.getVector<render::Segment>("frame segments");
    frame.polylines.resize(in.getLength("frame polylines", 8));
    for (render::Polyline& line : frame.polylines) {
        line.points = in.getVector<render::Point>("polyline points");
        line.width = in.get<double>("polyline width");
        line.colour = in.get<render::Rgba>("polyline colour");
    }
    frame.labels.resize(in.getLength("frame labels", 8));
    for (render::Label& label : frame.labels) {
        label.text = in.getString("label text");
        label.position = in.get<render::Point>("label position");
        label.inPixels = in.get<bool>("label units");
        label.size = in.get<double>("label size");
        label.colour = in.get<render::Rgba>("label colour");
        label.anchor = in.get<render::Anchor>("label anchor");
    }
    return frame;
}

double pixelScaleOf(int height, int defaultHeight) { return double(height) / double(defaultHeight); }

render::Frame movieLayout(const scene::MovieSpec& movie, const render::Rect& view) {
    render::Frame frame;
    frame.width = movie.width;
    frame.height = movie.height;
    frame.view = view;
    frame.margin = kMarginPixels * pixelScaleOf(movie.height, kMovieHeightPixels);  // room for the time stamp
    return frame;
}

double movieViewTopPixels(const scene::MovieSpec& movie, const render::Rect& view) {
    const render::Frame layout = movieLayout(movie, view);
    return render::pixelFromWorld(layout).apply({view.left, view.top}).y;
}

render::Frame movieFrame(const scene::MovieSpec& movie, const PanelInputs& in, const render::Rect& view) {
    render::Frame frame = movieLayout(movie, view);
    PanelInputs scaled = in;
    scaled.pixelScale = pixelScaleOf(movie.height, kMovieHeightPixels);
    drawPanel(frame, scaled, view, 0.0);
    return frame;
}

SnapshotStrip::SnapshotStrip(const scene::SnapshotsSpec& spec, const render::Rect& view) : m_spec(spec), m_view(view) {
    const int panels = static_cast<int>(spec.times.size());
    const double width = view.right - view.left;
    const double gap = 0.25 * width;  // white space between panels
    m_frame.width = spec.panelWidth * panels;
    m_frame.height = spec.height;
    m_frame.margin = kMarginPixels * pixelScaleOf(spec.height, kStripHeightPixels);
    m_frame.view = render::Rect{view.left - 0.5 * gap, view.bottom, view.left + panels * (width + gap) - 0.5 * gap, view.top};
}

void SnapshotStrip::addPanel(PanelInputs in) {
    const double width = m_view.right - m_view.left;
    in.numberLabels = (m_added == 0);  // particle numbers once, in the first panel
    in.pixelScale = pixelScaleOf(m_spec.height, kStripHeightPixels);
    drawPanel(m_frame, in, m_view, m_added * 1.25 * width);
    if (in.numberLabels) keepLabelsInside();
    ++m_added;
}

void SnapshotStrip::markUnreached(const std::string& reason) {
    const double width = m_view.right - m_view.left;
    const double middle = 0.5 * (m_view.bottom + m_view.top);
    const double size = 14.0 * pixelScaleOf(m_spec.height, kStripHeightPixels);
    std::vector<double> times = m_spec.times;
    std::sort(times.begin(), times.end());  // panels are added in time order
    for (int j = m_added; j < static_cast<int>(times.size()); ++j) {
        const double centre = 0.5 * (m_view.left + m_view.right) + j * 1.25 * width;
        m_frame.labels.push_back(render::Label{timeText(times[j]) + ":", {centre, middle}, false, size, kBlack,
                                               render::Anchor::BottomCentre});
        m_frame.labels.push_back(render::Label{"not reached", {centre, middle}, false, size, kBlack,
                                               render::Anchor::TopCentre});
        m_frame.labels.push_back(render::Label{"(" + reason + ")", {centre, middle - 0.04 * (m_view.top - m_view.bottom)},
                                               false, 0.8 * size, kBlack, render::Anchor::TopCentre});
    }
}

void SnapshotStrip::keepLabelsInside() {
    // A row's numbers sit left of its leftmost particle (drawPanel). Where the first panel's
    // particles are near the strip's left edge (Fig. 1(c): the bottom row "#369 #370 #371"),
    // they would be clipped: the strip grows leftwards at the same scale. Where the scale is set
    // by the height, growing also re-centres the view, so a pass closes only part of the gap.
    for (int pass = 0; pass < 8; ++pass) {
        const render::PixelFromWorld t = render::pixelFromWorld(m_frame);
        double missing = 0.0;
        for (const render::Label& label : m_frame.labels) {
            if (label.inPixels || label.anchor != render::Anchor::CentreRight) continue;
            const double left = t.offsetX + t.scale * label.position.x - render::textWidth(label.text, label.size);
            missing = std::max(missing, m_frame.margin - left);
        }
        if (missing < 0.5) return;
        const int grow = static_cast<int>(std::ceil(missing));
        m_frame.width += grow;
        m_frame.view.left -= grow / t.scale;
    }
}

// ---------------------------------------------------------------------------------------------

PictureWriter::PictureWriter(render::RendererOptions options, std::vector<PictureTarget> targets)
    : m_options(std::move(options)), m_targets(std::move(targets)) {
    m_thread = std::thread([this] { work(); });
}

PictureWriter::~PictureWriter() {
    {
        std::lock_guard lock(m_mutex);
        m_closed = true;
    }
    m_changed.notify_all();
    if (m_thread.joinable()) m_thread.join();
}

void PictureWriter::rethrowIfFailed() {
    if (m_error) std::rethrow_exception(m_error);
}

void PictureWriter::submit(int target, render::Frame frame) {
    std::unique_lock lock(m_mutex);
    m_changed.wait(lock, [this] { return m_queue.size() < kQueueCapacity || m_error; });
    rethrowIfFailed();
    m_queue.push_back(Job{target, std::move(frame), {}});
    lock.unlock();
    m_changed.notify_all();
}

void PictureWriter::finish() {
    {
        std::lock_guard lock(m_mutex);
        m_closed = true;
    }
    m_changed.notify_all();
    if (m_thread.joinable()) m_thread.join();
    rethrowIfFailed();
}

namespace {

/// A part a checkpoint refers to is on disk before the checkpoint can be used.
void syncFile(const std::filesystem::path& path) {
    const int fd = ::open(path.c_str(), O_RDONLY);
    if (fd < 0 || ::fsync(fd) != 0) {
        const int error = errno;
        if (fd >= 0) ::close(fd);
        throw std::runtime_error("cannot write " + path.string() + ": " + std::strerror(error));
    }
    ::close(fd);
}

} // namespace

void PictureWriter::cut(std::vector<std::pair<int, std::filesystem::path>> parts) {
    std::unique_lock lock(m_mutex);
    m_changed.wait(lock, [this] { return m_queue.size() < kQueueCapacity || m_error; });
    rethrowIfFailed();
    m_queue.push_back(Job{kCut, {}, std::move(parts)});
    lock.unlock();
    m_changed.notify_all();
}

void PictureWriter::setFirstFrameNumber(int target, long number) {
    std::lock_guard lock(m_mutex);
    m_firstFrames[target] = number;
}

void PictureWriter::work() {
    try {
        // The GL context belongs to this thread: it is made and used here only.
        render::Renderer renderer(m_options);
        std::map<int, std::unique_ptr<render::VideoEncoder>> encoders;
        std::map<int, long> frameNumbers;
        while (true) {
            Job job;
            {
                std::unique_lock lock(m_mutex);
                m_changed.wait(lock, [this] { return !m_queue.empty() || m_closed; });
                if (m_queue.empty()) break;
                job = std::move(m_queue.front());
                m_queue.pop_front();
            }
            m_changed.notify_all();
            if (job.target == kCut) {
                for (const auto& [index, part] : job.parts) {
                    const auto encoder = encoders.find(index);
                    if (encoder == encoders.end()) continue;
                    encoder->second->finish();
                    encoders.erase(encoder);
                    // The PNG frames so far go where a killed run leaves them for the next, before
                    // the part appears: a checkpoint is used only once its parts exist.
                    const PictureTarget& t = m_targets.at(index);
                    if (!t.framesDir.empty()) {
                        std::filesystem::create_directories(t.keptFramesDir);
                        for (const auto& frame : std::filesystem::directory_iterator(t.framesDir))
                            std::filesystem::rename(frame.path(), t.keptFramesDir / frame.path().filename());
                        syncFile(t.keptFramesDir);
                    }
                    std::filesystem::rename(t.path, part);
                    syncFile(part);
                }
                continue;
            }
            const PictureTarget& target = m_targets.at(job.target);
            const render::Image image = renderer.render(job.frame);
            if (target.kind == PictureTarget::Kind::Png) {
                render::writePng(target.path.string(), image, target.png);
            } else {
                auto& encoder = encoders[job.target];
                if (!encoder)
                    encoder = std::make_unique<render::VideoEncoder>(target.path.string(), image.width, image.height,
                                                                     target.video);
                encoder->addFrame(image);
                if (!target.framesDir.empty()) {
                    char name[32];
                    if (!frameNumbers.count(job.target)) {
                        std::lock_guard lock(m_mutex);
                        frameNumbers[job.target] = m_firstFrames.count(job.target) ? m_firstFrames[job.target] : 0;
                    }
                    std::snprintf(name, sizeof name, "%06ld.png", frameNumbers[job.target]++);
                    render::writePng((target.framesDir / name).string(), image, target.png);
                }
            }
            ++m_rendered;
        }
        for (auto& [index, encoder] : encoders) encoder->finish();
    } catch (...) {
        std::lock_guard lock(m_mutex);
        m_error = std::current_exception();
        m_queue.clear();
    }
    m_changed.notify_all();
}

} // namespace grainreel::app
