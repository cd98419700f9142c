#include "app/run/Pictures.hpp"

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
constexpr Rgba kNoSpin{255, 255, 255, 255};                // omega == 0: never touched by a rough contact
constexpr double kWallWidthPixels = 2.0;                   // at the default picture height (PanelInputs::pixelScale)
constexpr double kMarginPixels = 24.0;                     // room for the time stamp, at the default height
constexpr double kOutlineWidthPixels = 1.0;                // disc outlines, at the default height
constexpr double kOutlineMinRadiusPixels = 3.0;            // outlines only on discs this big, at the default height
constexpr double kArrowWidthPixels = 1.5;                  // velocity-change arrows (Fig. 7(b)), at the default height
constexpr double kDashPixels = 8.0, kDashGapPixels = 6.0;  // periodic edges, at the default height
constexpr double kMarkLengthPixels = 14.0;                 // the bar marking a particle's height (Fig. 1(b))
constexpr double kMarkGapPixels = 3.0;                     // between that bar and the panel's left edge
constexpr double kKeyWidthPixels = 124.0;                  // the key right of a picture, at the default height
// Shaded crack bands by ShadedBand::kind (diffuse, open, ...): translucent Okabe-Ito sky blue,
// orange and bluish green, so the particles stay visible through them.
constexpr Rgba kBandTints[] = {{86, 180, 233, 90}, {230, 159, 0, 90}, {0, 158, 115, 90}};
// Automatic dv_scale: this quantile of the non-zero |Delta v| is drawn this many diameters long.
// The largest (one hard collision) would leave the momentum wave of Fig. 7(b) a field of dots.
constexpr double kDvQuantile = 0.9, kDvQuantileDiameters = 1.5;
// The heights the pixel sizes above are for: a 1080-pixel movie and a 900-pixel strip (the
// schema's first defaults); other heights scale them.
constexpr int kMovieHeightPixels = 1080, kStripHeightPixels = 900;

std::string timeText(double t) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "t = %.3f s", t);
    return buf;
}

/// The quantity a colour mode maps, for particle k (NaN for modes without a colour scale).
double quantityOf(const PanelInputs& in, int k) {
    switch (in.style.colour) {
    case ColourMode::Collisions: return (*in.collisionCounts)[k];
    case ColourMode::Speed: return in.engine.velocity(k).norm();
    case ColourMode::Omega: return in.engine.omega(k);
    default: return std::nan("");
    }
}

const render::ColorMap& mapOf(ColourMode mode) {
    switch (mode) {
    case ColourMode::Speed: return render::ColorMap::viridis();
    case ColourMode::Omega: return render::ColorMap::diverging();
    default: return render::ColorMap::greyscale();
    }
}

/// The colour of a value of the mode's quantity on the picture's fixed range.
Rgba colourOfValue(ColourMode mode, const PictureScale& scale, double value) {
    const double span = scale.high - scale.low;
    return mapOf(mode).at(span > 0.0 ? (value - scale.low) / span : 0.0);
}

/// Colour of particle k.
Rgba colourOf(const PanelInputs& in, const PictureScale& scale, int k) {
    switch (in.style.colour) {
    case ColourMode::Collisions:
    case ColourMode::Speed:
    case ColourMode::Omega: return colourOfValue(in.style.colour, scale, quantityOf(in, k));
    case ColourMode::Spin: {
        // Luding et al. Fig. 7(a): black clockwise (omega < 0 with z up), grey counter-clockwise.
        const double w = in.engine.omega(k);
        if (w == 0.0) return kNoSpin;
        return render::ColorMap::twoTone().at(w < 0.0 ? 0.0 : 1.0);
    }
    case ColourMode::Dv: return Rgba{255, 255, 255, 255};
    case ColourMode::Plain: return kPlainGrey;
    }
    return kPlainGrey;
}

/// 1, 2 or 5 x 10^n, the largest not above x (x > 0).
double roundDown125(double x) {
    const double decade = std::pow(10.0, std::floor(std::log10(x)));
    const double m = x / decade;
    return (m >= 5.0 ? 5.0 : m >= 2.0 ? 2.0 : 1.0) * decade;
}

std::string shortNumber(double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", x == 0.0 ? 0.0 : x);  // no "-0"
    return buf;
}

/// Dashes of a periodic edge from a to b (world), dash and gap in pixels.
void dashedLine(render::Frame& frame, render::Point a, render::Point b, double pixelsPerWorld, double pixelScale,
                Rgba colour) {
    const double dash = kDashPixels * pixelScale / pixelsPerWorld, gap = kDashGapPixels * pixelScale / pixelsPerWorld;
    const double length = std::hypot(b.x - a.x, b.y - a.y);
    if (!(length > 0.0) || !(dash > 0.0)) return;
    const double ux = (b.x - a.x) / length, uy = (b.y - a.y) / length;
    for (double t = 0.0; t < length; t += dash + gap) {
        const double e = std::min(t + dash, length);
        frame.segments.push_back(render::Segment{{a.x + ux * t, a.y + uy * t},
                                                 {a.x + ux * e, a.y + uy * e},
                                                 kWallWidthPixels * 0.75 * pixelScale,
                                                 colour,
                                                 false,
                                                 render::LineCap::Butt});
    }
}

}  // namespace

PictureScale initialScale(const scene::PictureStyle& style, const sim::Engine& engine, double end) {
    PictureScale scale;
    scale.dvScale = style.dvScale;
    if (style.scale.size() == 2) {
        scale.low = style.scale[0];
        scale.high = style.scale[1];
        return scale;
    }
    // The automatic bounds of speed and omega: free fall from rest by `end`, or the fastest now.
    double speed = std::abs(engine.config().gravity.y()) * end, dmax = 0.0;
    for (int k = 0; k < engine.size(); ++k) {
        speed = std::max(speed, engine.velocity(k).norm());
        dmax = std::max(dmax, engine.diameter(k));
    }
    switch (style.colour) {
    case ColourMode::Collisions: scale.high = style.maxCollisions; break;
    case ColourMode::Speed: scale.high = style.maxSpeed > 0.0 ? style.maxSpeed : speed; break;
    case ColourMode::Omega:
        scale.high = style.maxOmega > 0.0 ? style.maxOmega : dmax > 0.0 ? speed / dmax : 0.0;
        scale.low = -scale.high;
        break;
    default: break;
    }
    if (!(scale.high > scale.low)) scale.high = scale.low + 1.0;
    return scale;
}

bool scaleOverPanels(const scene::PictureStyle& style) {
    if (style.scaleOverRun) return true;
    if (!style.scale.empty()) return false;
    return (style.colour == ColourMode::Speed && style.maxSpeed <= 0.0) ||
           (style.colour == ColourMode::Omega && style.maxOmega <= 0.0);
}

bool hasColourScale(ColourMode mode) {
    return mode == ColourMode::Collisions || mode == ColourMode::Speed || mode == ColourMode::Omega;
}

bool movieScaleOverRun(const scene::PictureStyle& style) { return style.scaleOverRun && hasColourScale(style.colour); }

double extremeOf(ColourMode mode, const std::vector<double>& values) {
    double high = 0.0;
    for (double v : values)
        if (std::isfinite(v)) high = std::max(high, mode == ColourMode::Omega ? std::abs(v) : v);
    return high;
}

void setRangeTo(ColourMode mode, double extreme, PictureScale& scale) {
    scale.low = mode == ColourMode::Omega ? -extreme : 0.0;
    scale.high = extreme > 0.0 ? extreme : scale.low + 1.0;
}

int keyWidthPixels(double pixelScale) {
    return std::max(2, 2 * static_cast<int>(std::lround(0.5 * kKeyWidthPixels * pixelScale)));
}

void drawKey(render::Frame& frame, const scene::PictureStyle& style, const PictureScale& scale, double keyLeftWorld,
             double pixelScale) {
    const render::PixelFromWorld t = render::pixelFromWorld(frame);
    const auto world = [&t](double x, double y) {
        return render::Point{(x - t.offsetX) / t.scale, (t.offsetY - y) / t.scale};
    };
    const double ps = pixelScale;
    const double x0 = t.apply({keyLeftWorld, 0.0}).x + 10.0 * ps;
    const double viewTop = t.apply({0.0, frame.view.top}).y, viewBottom = t.apply({0.0, frame.view.bottom}).y;
    const double top = viewTop + 44.0 * ps;  // below the title, which sits in the top margin's height
    const double titleSize = 12.0 * ps, textSize = 11.0 * ps;
    const auto label = [&](const std::string& text, double x, double y, double size, render::Anchor anchor) {
        frame.labels.push_back(render::Label{text, world(x, y), false, size, kBlack, anchor});
    };
    const auto line = [&](double xa, double ya, double xb, double yb, double width, Rgba colour) {
        frame.segments.push_back(
            render::Segment{world(xa, ya), world(xb, yb), width, colour, false, render::LineCap::Butt});
    };
    const double window = style.colour == ColourMode::Dv ? style.dvInterval : style.collisionWindow;
    const std::string per = "in " + shortNumber(window * 1e3) + " ms";
    double end = top;  // the lowest pixel row of what the key shows so far

    if (hasColourScale(style.colour)) {
        // A colour bar, bottom = low, top = high, its ends and middle labelled.
        // Two fifths of the view's height, at least 100 and at most 320 px, within the frame.
        const double barWidth = 14.0 * ps;
        const double barHeight = std::max(std::min({std::clamp(0.4 * (viewBottom - viewTop), 100.0 * ps, 320.0 * ps),
                                                    frame.height - top - 30.0 * ps}),
                                          10.0 * ps);
        const int steps = 64;
        const double step = barHeight / steps;
        for (int i = 0; i < steps; ++i) {
            const double y = top + barHeight - (i + 0.5) * step;
            // A third of a pixel of overlap, so that no background shows between the steps.
            line(x0, y, x0 + barWidth, y, step + 0.35, mapOf(style.colour).at((i + 0.5) / steps));
        }
        const double w = std::max(1.0, kOutlineWidthPixels * ps);
        line(x0, top, x0 + barWidth, top, w, kOutline);
        line(x0, top + barHeight, x0 + barWidth, top + barHeight, w, kOutline);
        line(x0, top - 0.5 * w, x0, top + barHeight + 0.5 * w, w, kOutline);
        line(x0 + barWidth, top - 0.5 * w, x0 + barWidth, top + barHeight + 0.5 * w, w, kOutline);
        const double mid = 0.5 * (scale.low + scale.high);
        const std::string highText = (style.colour == ColourMode::Collisions ? "≥ " : "") + shortNumber(scale.high);
        const std::pair<double, std::string> ticks[] = {
            {top + barHeight, shortNumber(scale.low)}, {top + 0.5 * barHeight, shortNumber(mid)}, {top, highText}};
        for (const auto& [y, text] : ticks) {
            line(x0 + barWidth, y, x0 + barWidth + 4.0 * ps, y, w, kBlack);
            label(text, x0 + barWidth + 6.0 * ps, y, textSize, render::Anchor::CentreLeft);
        }
        const std::string title = style.colour == ColourMode::Collisions ? "collisions\n" + per
                                  : style.colour == ColourMode::Speed    ? std::string("|v| (m/s)")
                                                                         : std::string("ω (rad/s)");
        label(title, x0, top - 8.0 * ps, titleSize, render::Anchor::BottomLeft);
        end = top + barHeight + 0.5 * textSize;
    } else if (style.colour == ColourMode::Spin) {
        // Swatches of the three colours of Fig. 7(a).
        const std::pair<Rgba, const char*> swatches[] = {{render::ColorMap::twoTone().at(0.0), "clockwise"},
                                                         {render::ColorMap::twoTone().at(1.0), "counter-\nclockwise"},
                                                         {kNoSpin, "ω = 0"}};
        const double radius = 6.0 * ps;
        double y = top + radius;
        for (const auto& [colour, text] : swatches) {
            render::Disc disc{world(x0 + radius, y), radius / t.scale, colour, kOutline, kOutlineWidthPixels * ps};
            frame.discs.push_back(disc);
            label(text, x0 + 2.0 * radius + 6.0 * ps, y, textSize, render::Anchor::CentreLeft);
            end = y + textSize;
            y += 34.0 * ps;
        }
        label("spin", x0, top - 8.0 * ps, titleSize, render::Anchor::BottomLeft);
    } else if (style.colour == ColourMode::Dv) {
        // An arrow of a round Delta v at the picture's scale, about 60 pixels long.
        const double y = top + 8.0 * ps;
        if (scale.dvScale > 0.0) {
            const double pixelsPerMps = scale.dvScale * t.scale;
            const double dv = roundDown125(60.0 * ps / pixelsPerMps);
            frame.segments.push_back(
                render::Segment{world(x0, y), world(x0 + dv * pixelsPerMps, y), kArrowWidthPixels * ps, kBlack, true});
            label(shortNumber(dv) + " m/s", x0, y + 8.0 * ps, textSize, render::Anchor::TopLeft);
        } else {
            label("none", x0, y, textSize, render::Anchor::CentreLeft);
        }
        label("Δv " + per, x0, top - 8.0 * ps, titleSize, render::Anchor::BottomLeft);
        end = y + 8.0 * ps + 1.2 * textSize;
    }
    if (!style.markParticles.empty()) {
        // What the bars beside the panels mark.
        std::string numbers;
        for (int number : style.markParticles) numbers += (numbers.empty() ? "#" : ", #") + std::to_string(number);
        const double y = end + 30.0 * ps;
        line(x0, y, x0 + kMarkLengthPixels * ps, y, kWallWidthPixels * ps, kBlack);
        label("height of\n" + numbers, x0 + (kMarkLengthPixels + 6.0) * ps, y, textSize, render::Anchor::CentreLeft);
        end = y + textSize;
    }
    if (style.shadeCracks) {
        // The tints of the shaded crack bands (ShadedBand::kind 0 and 1).
        const char* names[] = {"diffuse\ncrack band", "open\ncrack band"};
        double y = end + 30.0 * ps;
        for (int kind = 0; kind < 2; ++kind) {
            line(x0, y, x0 + kMarkLengthPixels * ps, y, 12.0 * ps, kBandTints[kind]);
            label(names[kind], x0 + (kMarkLengthPixels + 6.0) * ps, y, textSize, render::Anchor::CentreLeft);
            y += 34.0 * ps;
        }
    }
}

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

namespace {

/// What every layer of a panel draws with: the frame, the inputs, the view, and where the panel
/// lies in the frame.
struct Panel {
    render::Frame& frame;
    const PanelInputs& in;
    const render::Rect& view;
    double xOffset;
    render::PixelFromWorld px;
    double dmax;  ///< the largest diameter

    render::Point point(const sim::Vec2& r) const { return render::Point{r.x() + xOffset, r.y()}; }
    bool inView(const sim::Vec2& r, double radius) const {
        return r.x() + radius >= view.left && r.x() - radius <= view.right && r.y() + radius >= view.bottom &&
               r.y() - radius <= view.top;
    }
};

/// Every particle in the view, coloured by the picture's mode.
void addDiscs(const Panel& p, PictureScale& scale) {
    const sim::Engine& e = p.in.engine;
    // Outlines only where discs are big enough on screen for one to read as an edge: a radius
    // of 3 pixels at the default height, so that a picture at another height is the same
    // picture sampled finer or coarser (with or without outlines at every size).
    const bool outlines = 0.5 * p.dmax * p.px.scale >= kOutlineMinRadiusPixels * p.in.pixelScale;
    for (int k = 0; k < e.size(); ++k) {
        const sim::Vec2 r = e.position(k);
        const double radius = 0.5 * e.diameter(k);
        if (!p.inView(r, radius)) continue;
        render::Disc disc{p.point(r), radius, colourOf(p.in, scale, k)};
        if (outlines || p.in.style.colour == ColourMode::Dv) {
            disc.outline = kOutline;
            disc.outlineWidth = kOutlineWidthPixels * p.in.pixelScale;
        }
        p.frame.discs.push_back(disc);
        if (p.in.values) p.in.values->push_back(quantityOf(p.in, k));
    }
}

/// Luding et al. Fig. 7(b): each particle's velocity change due to collisions in the last dt, as
/// an arrow; the scale, when automatic, set once for the picture.
void addDvArrows(const Panel& p, PictureScale& scale) {
    const sim::Engine& e = p.in.engine;
    const std::vector<sim::Vec2>& dv = *p.in.velocityChanges;
    if (scale.dvScale <= 0.0) {
        // A high quantile of the changes, not the largest.
        std::vector<double> sizes;
        for (const sim::Vec2& v : dv)
            if (v.squaredNorm() > 0.0) sizes.push_back(v.norm());
        if (!sizes.empty()) {
            const auto at = sizes.begin() + static_cast<std::ptrdiff_t>(kDvQuantile * double(sizes.size() - 1));
            std::nth_element(sizes.begin(), at, sizes.end());
            scale.dvLength = kDvQuantileDiameters * p.dmax;
            scale.dvScale = scale.dvLength / *at;
        }
    }
    for (int k = 0; k < e.size(); ++k) {
        if (dv[k].squaredNorm() == 0.0) continue;
        const sim::Vec2 r = e.position(k);
        if (!p.inView(r, 0.5 * e.diameter(k))) continue;
        p.frame.segments.push_back(render::Segment{p.point(r), p.point(r + scale.dvScale * dv[k]),
                                                   kArrowWidthPixels * p.in.pixelScale, kBlack, true});
    }
}

/// Chosen particles only, as filled markers with their trajectories (Fig. 1(c)), and their
/// numbers where asked.
void addChosenParticles(const Panel& p) {
    const sim::Engine& e = p.in.engine;
    const scene::PictureStyle& style = p.in.style;
    std::vector<std::pair<sim::Vec2, int>> chosen;  // position, number
    for (std::size_t c = 0; c < style.particles.size(); ++c) {
        const int k = style.particles[c] - 1;
        if (k < 0 || k >= e.size()) continue;
        if (p.in.trajectories && c < p.in.trajectories->size() && (*p.in.trajectories)[c].size() > 1) {
            render::Polyline line;
            line.width = 1.0 * p.in.pixelScale;
            line.colour = kOutline;
            for (const render::Point& q : (*p.in.trajectories)[c]) line.points.push_back({q.x + p.xOffset, q.y});
            p.frame.polylines.push_back(std::move(line));
        }
        p.frame.discs.push_back(render::Disc{p.point(e.position(k)), 0.5 * e.diameter(k), kBlack});
        if (p.in.values) p.in.values->push_back(std::nan(""));
        chosen.emplace_back(e.position(k), k + 1);
    }
    if (!p.in.numberLabels || chosen.empty()) return;
    // One label per row of particles, left of the row, so neighbours' numbers never overlap.
    std::sort(chosen.begin(), chosen.end(), [](const auto& a, const auto& b) {
        return a.first.y() != b.first.y() ? a.first.y() < b.first.y() : a.first.x() < b.first.x();
    });
    for (std::size_t a = 0; a < chosen.size();) {
        std::size_t b = a;
        std::string text;
        while (b < chosen.size() && std::abs(chosen[b].first.y() - chosen[a].first.y()) < 0.3 * p.dmax) {
            text += text.empty() ? "#" : " #";
            text += std::to_string(chosen[b].second);
            ++b;
        }
        const sim::Vec2 leftmost = chosen[a].first - sim::Vec2(0.7 * p.dmax, 0.0);
        p.frame.labels.push_back(
            render::Label{text, p.point(leftmost), false, 11.0 * p.in.pixelScale, kBlack, render::Anchor::CentreRight});
        a = b;
    }
}

/// Translucent tints over the particles, one colour per kind of crack band.
void addBands(const Panel& p) {
    const render::Rect& view = p.view;
    for (const ShadedBand& band : *p.in.bands) {
        const double bottom = std::max(band.bottom, view.bottom), top = std::min(band.top, view.top);
        if (!(top > bottom)) continue;
        const double middle = 0.5 * (bottom + top);
        // Across the box (or the view, where that is narrower).
        const double left = std::max(view.left, 0.0),
                     right = std::min(view.right, p.in.engine.config().boundaries.width);
        p.frame.segments.push_back(
            render::Segment{{left + p.xOffset, middle},
                            {right + p.xOffset, middle},
                            (top - bottom) * p.px.scale,
                            kBandTints[static_cast<std::size_t>(std::abs(band.kind)) % std::size(kBandTints)],
                            false,
                            render::LineCap::Butt});
    }
}

/// The container's walls as lines, its periodic edges dashed.
void addWalls(const Panel& p) {
    const sim::Boundaries& box = p.in.engine.config().boundaries;
    const render::Rect& view = p.view;
    const double xOffset = p.xOffset;
    const auto wall = [&](double x0, double z0, double x1, double z1) {
        if (std::max(x0, x1) < view.left || std::min(x0, x1) > view.right) return;  // outside this panel
        p.frame.segments.push_back(render::Segment{
            {x0 + xOffset, z0}, {x1 + xOffset, z1}, kWallWidthPixels * p.in.pixelScale, kWallColour, false});
    };
    if (box.walls[0].present) wall(0.0, view.bottom, 0.0, view.top);
    if (box.walls[1].present) wall(box.width, view.bottom, box.width, view.top);
    if (box.walls[2].present) wall(0.0, 0.0, box.width, 0.0);
    if (box.walls[3].present) wall(0.0, box.height, box.width, box.height);
    // Periodic edges dashed: particles cross them, walls they are not.
    if (box.periodicX)
        for (double x : {0.0, box.width})
            if (x >= view.left && x <= view.right)
                dashedLine(p.frame, {x + xOffset, view.bottom}, {x + xOffset, view.top}, p.px.scale, p.in.pixelScale,
                           kWallColour);
    if (box.periodicZ && box.height > 0.0)
        for (double z : {0.0, box.height})
            if (z >= view.bottom && z <= view.top)
                dashedLine(p.frame, {view.left + xOffset, z}, {view.right + xOffset, z}, p.px.scale, p.in.pixelScale,
                           kWallColour);
}

/// The heights of marked particles, a short bar left of the panel (Luding et al. Fig. 1(b), #371).
void addMarkedHeights(const Panel& p) {
    const sim::Engine& e = p.in.engine;
    for (int number : p.in.style.markParticles) {
        if (number < 1 || number > e.size()) continue;
        const double z = e.position(number - 1).y();
        if (z < p.view.bottom || z > p.view.top) continue;
        const double right = p.view.left + p.xOffset - kMarkGapPixels * p.in.pixelScale / p.px.scale;
        p.frame.segments.push_back(render::Segment{{right - kMarkLengthPixels * p.in.pixelScale / p.px.scale, z},
                                                   {right, z},
                                                   kWallWidthPixels * p.in.pixelScale,
                                                   kBlack,
                                                   false,
                                                   render::LineCap::Butt});
    }
}

}  // namespace

void drawPanel(render::Frame& frame, const PanelInputs& in, const render::Rect& view, double xOffset) {
    const sim::Engine& e = in.engine;
    const scene::PictureStyle& style = in.style;
    PictureScale own;
    if (!in.scale) own = initialScale(style, e, in.time);
    PictureScale& scale = in.scale ? *in.scale : own;
    double dmax = 0.0;
    for (int k = 0; k < e.size(); ++k) dmax = std::max(dmax, e.diameter(k));
    const Panel panel{frame, in, view, xOffset, render::pixelFromWorld(frame), dmax};

    if (style.particles.empty()) {
        addDiscs(panel, scale);
        if (style.colour == ColourMode::Dv) addDvArrows(panel, scale);
    } else {
        addChosenParticles(panel);
    }
    if (in.bands) addBands(panel);
    if (style.walls) addWalls(panel);
    addMarkedHeights(panel);
    if (style.timeLabel) {
        render::Label label{timeText(in.time),
                            {0.5 * (view.left + view.right) + xOffset, view.top},
                            false,
                            14.0 * in.pixelScale,
                            kBlack,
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
    if (movie.key) {
        // Room for the key at the same scale: the frame and its view grow by the same width.
        const render::PixelFromWorld t = render::pixelFromWorld(frame);
        const int grow = keyWidthPixels(pixelScaleOf(movie.height, kMovieHeightPixels));
        frame.width += grow;
        frame.view.right += grow / t.scale;
    }
    return frame;
}

double movieViewTopPixels(const scene::MovieSpec& movie, const render::Rect& view) {
    const render::Frame layout = movieLayout(movie, view);
    return render::pixelFromWorld(layout).apply({view.left, view.top}).y;
}

double movieViewRightPixels(const scene::MovieSpec& movie, const render::Rect& view) {
    const render::Frame layout = movieLayout(movie, view);
    return render::pixelFromWorld(layout).apply({view.right, view.top}).x;
}

render::Frame movieFrame(const scene::MovieSpec& movie, const PanelInputs& in, const render::Rect& view) {
    render::Frame frame = movieLayout(movie, view);
    PanelInputs scaled = in;
    scaled.pixelScale = pixelScaleOf(movie.height, kMovieHeightPixels);
    drawPanel(frame, scaled, view, 0.0);
    if (movie.key) {
        const PictureScale own = initialScale(in.style, in.engine, in.time);
        drawKey(frame, in.style, in.scale ? *in.scale : own, view.right, scaled.pixelScale);
    }
    return frame;
}

SnapshotStrip::SnapshotStrip(const scene::SnapshotsSpec& spec, const render::Rect& view, PictureScale scale)
    : m_spec(spec), m_view(view), m_scale(scale) {
    const int panels = static_cast<int>(spec.times.size());
    const double width = view.right - view.left;
    const double gap = 0.25 * width;  // white space between panels
    m_frame.width = spec.panelWidth * panels;
    m_frame.height = spec.height;
    m_frame.margin = kMarginPixels * pixelScaleOf(spec.height, kStripHeightPixels);
    m_frame.view =
        render::Rect{view.left - 0.5 * gap, view.bottom, view.left + panels * (width + gap) - 0.5 * gap, view.top};
}

void SnapshotStrip::addPanel(PanelInputs in) {
    const double width = m_view.right - m_view.left;
    in.numberLabels = (m_added == 0);  // particle numbers once, in the first panel
    in.pixelScale = pixelScaleOf(m_spec.height, kStripHeightPixels);
    in.scale = &m_scale;
    if (scaleOverPanels(m_spec.style)) in.values = &m_values;
    drawPanel(m_frame, in, m_view, m_added * 1.25 * width);
    if (in.numberLabels) keepLabelsInside();
    ++m_added;
    if (complete()) finishPanels();
}

void SnapshotStrip::finishPanels() {
    const ColourMode mode = m_spec.style.colour;
    if (scaleOverPanels(m_spec.style) && hasColourScale(mode)) {
        // The range over every panel.
        setRangeTo(mode, extremeOf(mode, m_values), m_scale);
        for (std::size_t i = 0; i < m_values.size() && i < m_frame.discs.size(); ++i)
            if (std::isfinite(m_values[i])) m_frame.discs[i].fill = colourOfValue(mode, m_scale, m_values[i]);
    }
    if (mode == ColourMode::Dv && m_spec.style.dvScale <= 0.0 && m_scale.dvLength > 0.0) {
        // An automatic arrow scale over every panel, as the colour ranges: the arrows so far were
        // drawn at the first panel's, and are stretched alike.
        std::vector<double> lengths;
        for (const render::Segment& s : m_frame.segments)
            if (s.arrowHead) lengths.push_back(std::hypot(s.to.x - s.from.x, s.to.y - s.from.y));
        if (!lengths.empty()) {
            const auto at = lengths.begin() + static_cast<std::ptrdiff_t>(kDvQuantile * double(lengths.size() - 1));
            std::nth_element(lengths.begin(), at, lengths.end());
            const double stretch = *at > 0.0 ? m_scale.dvLength / *at : 1.0;
            for (render::Segment& s : m_frame.segments)
                if (s.arrowHead)
                    s.to = {s.from.x + stretch * (s.to.x - s.from.x), s.from.y + stretch * (s.to.y - s.from.y)};
            m_scale.dvScale *= stretch;
        }
    }
    if (!m_spec.key || mode == ColourMode::Plain) return;
    // Room for the key right of the last panel, at the same scale (the frame and the view grow alike).
    const double pixelScale = pixelScaleOf(m_spec.height, kStripHeightPixels);
    const render::PixelFromWorld t = render::pixelFromWorld(m_frame);
    const double keyLeft = m_frame.view.right;
    const int grow = keyWidthPixels(pixelScale);
    m_frame.width += grow;
    m_frame.view.right += grow / t.scale;
    drawKey(m_frame, m_spec.style, m_scale, keyLeft, pixelScale);
}

void SnapshotStrip::writeState(sim::StateWriter& out) const {
    out.put(m_scale.low);
    out.put(m_scale.high);
    out.put(m_scale.dvScale);
    out.put(m_scale.dvLength);
    out.putVector(m_values);
}

void SnapshotStrip::readState(sim::StateReader& in) {
    m_scale.low = in.get<double>("strip scale low");
    m_scale.high = in.get<double>("strip scale high");
    m_scale.dvScale = in.get<double>("strip dv scale");
    m_scale.dvLength = in.get<double>("strip dv length");
    m_values = in.getVector<double>("strip values");
}

void SnapshotStrip::markUnreached(const std::string& reason) {
    const double width = m_view.right - m_view.left;
    const double middle = 0.5 * (m_view.bottom + m_view.top);
    const double size = 14.0 * pixelScaleOf(m_spec.height, kStripHeightPixels);
    std::vector<double> times = m_spec.times;
    std::sort(times.begin(), times.end());  // panels are added in time order
    for (int j = m_added; j < static_cast<int>(times.size()); ++j) {
        const double centre = 0.5 * (m_view.left + m_view.right) + j * 1.25 * width;
        m_frame.labels.push_back(render::Label{
            timeText(times[j]) + ":", {centre, middle}, false, size, kBlack, render::Anchor::BottomCentre});
        m_frame.labels.push_back(
            render::Label{"not reached", {centre, middle}, false, size, kBlack, render::Anchor::TopCentre});
        m_frame.labels.push_back(render::Label{"(" + reason + ")",
                                               {centre, middle - 0.04 * (m_view.top - m_view.bottom)},
                                               false,
                                               0.8 * size,
                                               kBlack,
                                               render::Anchor::TopCentre});
    }
    finishPanels();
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

}  // namespace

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

}  // namespace grainreel::app
