// Plot layout: a PlotSpec laid out once in pixels, the one geometry of the PNG, SVG and PDF
// (Plot.hpp, layoutPlot).

#include "render/Plot.hpp"
#include "render/PlotDetail.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace grainreel::render {

using namespace plotdetail;

std::vector<double> dashPattern(Dash dash, double width) {
    const double w = std::max(width, 1.0);
    const double dashOn = std::max(3.5 * w, 5.0);
    switch (dash) {
    case Dash::Solid: return {};
    case Dash::Dashed: return {dashOn, std::max(2.0 * w, 3.0) + w};
    case Dash::Dotted: return {0.0, std::max(1.4 * w, 2.2) + w};
    case Dash::DashDot: {
        const double gap = std::max(1.6 * w, 2.5) + w;
        return {dashOn, gap, 0.0, gap};
    }
    }
    return {};
}

namespace {

// --------------------------------------------------------------------------- clipping

bool finitePoint(Point p) { return std::isfinite(p.x) && std::isfinite(p.y); }

/// The parameter interval [t0, t1] of a -> b inside the box (Liang-Barsky); false when none.
bool clipInterval(Point a, Point b, const PixelBox& box, double& t0, double& t1) {
    t0 = 0.0, t1 = 1.0;
    const double dx = b.x - a.x, dy = b.y - a.y;
    const double p[4] = {-dx, dx, -dy, dy};
    const double q[4] = {a.x - box.left, box.right - a.x, a.y - box.top, box.bottom - a.y};
    for (int i = 0; i < 4; ++i) {
        if (p[i] == 0.0) {
            if (q[i] < 0.0) return false;
            continue;
        }
        const double r = q[i] / p[i];
        if (p[i] < 0.0) {
            if (r > t1) return false;
            t0 = std::max(t0, r);
        } else {
            if (r < t0) return false;
            t1 = std::min(t1, r);
        }
    }
    return t0 <= t1;
}

/// Cuts a polyline (non-finite points break it) to the parts inside `box` and outside every
/// hole: one run per unbroken visible part. An isolated point stays a one-point run.
std::vector<Run> clipPolyline(const std::vector<Point>& points, const PixelBox& box,
                              const std::vector<PixelBox>& holes) {
    std::vector<Run> runs;
    bool open = false;  // the last run ends at the previous vertex and may go on
    const auto piece = [&](Point a, Point b, bool fromVertex, bool toVertex) {
        if (!(open && fromVertex)) runs.push_back({a});
        runs.back().push_back(b);
        open = toVertex;
    };
    const auto inHole = [&](Point p) {
        return std::any_of(holes.begin(), holes.end(), [&](const PixelBox& h) { return h.contains(p); });
    };
    const std::size_t n = points.size();
    for (std::size_t i = 0; i < n; ++i) {
        const Point a = points[i];
        if (!finitePoint(a)) {
            open = false;
            continue;
        }
        const bool previous = i > 0 && finitePoint(points[i - 1]);
        const bool next = i + 1 < n && finitePoint(points[i + 1]);
        if (!previous && !next) {
            if (box.contains(a) && !inHole(a)) runs.push_back({a});
            open = false;
            continue;
        }
        if (!next) continue;
        const Point b = points[i + 1];
        double t0, t1;
        if (!clipInterval(a, b, box, t0, t1)) {
            open = false;
            continue;
        }
        // The parameter intervals outside the holes; zero-length parts of a real segment (a
        // corner touched) are dropped.
        const bool degenerate = a.x == b.x && a.y == b.y;
        std::vector<std::pair<double, double>> kept;
        if (degenerate) {
            if (!inHole(a)) kept.push_back({0.0, 1.0});
        } else {
            kept.push_back({t0, t1});
            for (const PixelBox& hole : holes) {
                double h0, h1;
                if (!clipInterval(a, b, hole, h0, h1) || !(h1 > h0)) continue;
                std::vector<std::pair<double, double>> rest;
                for (const auto& [u0, u1] : kept) {
                    if (h1 <= u0 || h0 >= u1) {
                        rest.push_back({u0, u1});
                        continue;
                    }
                    if (h0 > u0) rest.push_back({u0, h0});
                    if (h1 < u1) rest.push_back({h1, u1});
                }
                kept = std::move(rest);
            }
        }
        bool any = false;
        for (const auto& [u0, u1] : kept) {
            if (!degenerate && !(u1 > u0)) continue;
            piece(lerp(a, b, u0), lerp(a, b, u1), u0 == 0.0, u1 == 1.0);
            any = true;
        }
        if (!any) open = false;
    }
    return runs;
}

/// Points every 2 px along the visible runs: what a legend or a label would hide.
void sampleRuns(const std::vector<Run>& runs, std::vector<Point>& samples) {
    for (const Run& run : runs) {
        samples.push_back(run.front());
        for (std::size_t k = 1; k < run.size(); ++k) {
            const double length = std::hypot(run[k].x - run[k - 1].x, run[k].y - run[k - 1].y);
            const int n = int(std::ceil(length / 2.0));
            for (int j = 1; j <= n; ++j) samples.push_back(lerp(run[k - 1], run[k], double(j) / n));
        }
    }
}

std::size_t covered(const std::vector<Point>& samples, const PixelBox& b) {
    return std::size_t(std::count_if(samples.begin(), samples.end(), [&](Point p) { return b.contains(p); }));
}

PixelBox grown(const PixelBox& b, double by) { return {b.left - by, b.top - by, b.right + by, b.bottom + by}; }

// ----------------------------------------------------------------------------- styles

struct DefaultStyle {
    Rgba colour;
    Dash dash;
};

/// Series without a colour or dash: the Okabe-Ito colours (Okabe & Ito 2008, told apart with
/// every common colour-vision deficiency; their yellow left out, too faint on white) and, so
/// that the plot also reads in black and white, solid, dashed, dotted and dash-dot.
DefaultStyle defaultStyle(std::size_t index) {
    static const Dash dashes[] = {Dash::Solid, Dash::Dashed, Dash::Dotted, Dash::DashDot};
    static const Rgba colours[] = {{0, 0, 0, 255},     {213, 94, 0, 255},    {0, 114, 178, 255}, {0, 158, 115, 255},
                                   {230, 159, 0, 255}, {204, 121, 167, 255}, {86, 180, 233, 255}};
    return {colours[index % std::size(colours)], dashes[index % 4]};
}

}  // namespace

Rgba defaultSeriesColour(std::size_t index) { return defaultStyle(index).colour; }

namespace {

/// Pixel centre of the pixel holding v: crisp 1 px lines.
double snap(double v) { return std::floor(v) + 0.5; }

double markerRadius(double width) { return std::max(2.0, 1.3 * width); }

void validate(const PlotSpec& spec) {
    if (spec.width < 64 || spec.width > 16384 || spec.height < 64 || spec.height > 16384)
        throw std::invalid_argument("plot: size " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                                    " outside 64..16384 pixels");
    for (std::size_t i = 0; i < spec.series.size(); ++i) {
        const PlotSeries& s = spec.series[i];
        if (s.x.size() != s.y.size())
            throw std::invalid_argument(
                "plot: series " + std::to_string(i) + (s.label.empty() ? std::string() : " '" + s.label + "'") +
                " has " + std::to_string(s.x.size()) + " x values but " + std::to_string(s.y.size()) + " y values");
        if (!(s.width > 0.0) || !std::isfinite(s.width))
            throw std::invalid_argument("plot: series " + std::to_string(i) + " has line width " +
                                        plainNumber(s.width));
    }
    if (!(spec.fontSize >= 0.0) || !std::isfinite(spec.fontSize))
        throw std::invalid_argument("plot: font size " + plainNumber(spec.fontSize));
}

// --------------------------------------------------------------------- sizes and axes

/// The pixel sizes of a plot's texts and marks, all from its tick labels' size.
struct Sizes {
    int font = 0;  ///< tick labels and axis labels
    int title = 0, legend = 0;
    int lineLabel = 0;  ///< also the point labels
    double pad = 0.0;   ///< from the picture's edge to the texts
    double majorTick = 0.0, minorTick = 0.0;
    double legendSample = 0.0;  ///< the length of a legend row's line
    double legendRow = 0.0, legendPad = 0.0;
    double clearance = 0.0;  ///< kept free around a label
};

Sizes sizesFor(const PlotSpec& spec) {
    const int fs = spec.fontSize > 0.0 ? pixelSize(spec.fontSize)
                                       : int(std::lround(std::clamp(8.0 + spec.width / 80.0, 10.0, 20.0)));
    Sizes s;
    s.font = fs;
    s.title = int(std::lround(1.1 * fs));
    s.legend = std::max(6, int(std::lround(0.92 * fs)));
    s.lineLabel = std::max(6, int(std::lround(0.85 * fs)));
    s.pad = std::round(0.5 * fs);
    s.majorTick = std::round(0.45 * fs);
    s.minorTick = std::round(0.25 * fs);
    s.legendSample = std::round(2.4 * fs);
    s.legendRow = std::round(1.3 * s.legend);
    s.legendPad = std::round(0.4 * fs);
    s.clearance = std::round(0.2 * fs);
    return s;
}

/// The texts around the axes, each made one line.
struct Titles {
    std::string title, xLabel, yLabel;
};

Titles titlesOf(const PlotSpec& spec) {
    return {sanitizeText(spec.title), sanitizeText(spec.xLabel), sanitizeText(spec.yLabel)};
}

/// The smallest and largest x and y of the points that can be drawn (+inf, -inf when none).
struct DataRange {
    double xMin, xMax, yMin, yMax;
};

DataRange drawableRange(const PlotSpec& spec) {
    double xLo = std::numeric_limits<double>::infinity(), xHi = -xLo, yLo = xLo, yHi = -xLo;
    for (const PlotSeries& s : spec.series)
        for (std::size_t k = 0; k < s.x.size(); ++k) {
            const double x = s.x[k], y = s.y[k];
            if (!std::isfinite(x) || !std::isfinite(y) || (spec.logY && !(y > 0.0))) continue;
            xLo = std::min(xLo, x), xHi = std::max(xHi, x);
            yLo = std::min(yLo, y), yHi = std::max(yHi, y);
        }
    return {xLo, xHi, yLo, yHi};
}

/// From the top: the title, the y label above the axes, the axes box, the x tick labels, the
/// x label.
struct VerticalLayout {
    double titleTop = 0.0, yLabelBottom = 0.0;
    double axesTop = 0.0, axesBottom = 0.0;  ///< on pixel centres
};

VerticalLayout verticalLayout(const Titles& titles, const Sizes& sizes, int height) {
    const int fs = sizes.font;
    VerticalLayout v;
    double top = sizes.pad;
    v.titleTop = top;
    if (!titles.title.empty()) top += textHeight(sizes.title) + 0.35 * fs;
    v.yLabelBottom = top + textHeight(fs);
    if (!titles.yLabel.empty())
        top = v.yLabelBottom + 0.7 * fs;
    else
        top += 0.6 * fs;  // half the top tick label
    double bottom = height - sizes.pad - textHeight(fs) - 0.3 * fs;
    if (!titles.xLabel.empty()) bottom -= textHeight(fs) + 0.25 * fs;
    v.axesTop = snap(top);
    v.axesBottom = snap(bottom);
    if (v.axesBottom - v.axesTop < 2.0 * fs)
        throw std::invalid_argument("plot: " + std::to_string(height) + " pixels are too short");
    return v;
}

/// The y ticks: as many as the axes' height holds at the label size; a log axis whose decades
/// are too short for them goes without minor ticks.
AxisTicks yTicksFor(const PlotSpec& spec, const DataRange& data, double axesHeight, int fs) {
    if (!spec.logY)
        return linearTicks(data.yMin, data.yMax, spec.yMin, spec.yMax, std::clamp(int(axesHeight / (2.4 * fs)), 2, 10));
    const int maxDecades = std::max(2, int(axesHeight / (1.8 * fs)));
    AxisTicks y = logTicks(data.yMin, data.yMax, spec.yMin, spec.yMax, maxDecades);
    const double perDecade = axesHeight / (std::log10(y.max) - std::log10(y.min));
    if (perDecade < 1.5 * fs) y = logTicks(data.yMin, data.yMax, spec.yMin, spec.yMax, maxDecades, false);
    return y;
}

/// The axes' right edge before the x labels are fitted: room for half the last label, or for
/// the legend beside the axes.
double axesRight(const PlotSpec& spec, const Sizes& sizes, bool outsideLegend) {
    const int fs = sizes.font;
    if (!outsideLegend) return snap(spec.width - std::max(sizes.pad, 1.2 * fs));
    double widest = 0.0;
    for (const PlotSeries& s : spec.series)
        if (!s.label.empty()) widest = std::max(widest, textWidth(sanitizeText(s.label), sizes.legend));
    for (const PlotSegmentLine& s : spec.segments)
        if (!s.label.empty()) widest = std::max(widest, textWidth(sanitizeText(s.label), sizes.legend));
    const double legendWidth = sizes.legendSample + 0.5 * fs + widest;
    return snap(spec.width - sizes.pad - legendWidth - 0.8 * fs);
}

/// The x ticks, fewer intervals while their labels crowd; the axes' right edge moves in where
/// the last label would leave the picture.
AxisTicks fitXTicks(const PlotSpec& spec, const DataRange& data, int fs, PixelBox& axes) {
    const int W = spec.width;
    AxisTicks x;
    int intervals = std::clamp(int((axes.right - axes.left) / (3.5 * fs)), 2, 10);
    for (int attempt = 0; attempt < 8; ++attempt) {
        x = linearTicks(data.xMin, data.xMax, spec.xMin, spec.xMax, intervals);
        const double widest = widestText(x.labels, fs);
        if (!x.labels.empty()) {
            const double lastHalf = 0.5 * textWidth(x.labels.back(), fs);
            const double lastX = axes.left + (x.major.back() - x.min) / (x.max - x.min) * (axes.right - axes.left);
            if (lastX + lastHalf > W - 2.0) axes.right = snap(axes.right - (lastX + lastHalf - (W - 2.0)));
        }
        const double spacing = (axes.right - axes.left) / std::max<std::size_t>(1, x.major.size() - 1);
        if (x.major.size() <= 2 || spacing >= widest + 1.0 * fs || intervals <= 1) break;
        --intervals;
    }
    return x;
}

/// The axes box and both axes' ticks: the left margin holds the y labels, the right one the
/// last x label (or the legend).
struct Axes {
    PixelBox box;
    AxisTicks x, y;
};

Axes fitAxes(const PlotSpec& spec, const VerticalLayout& vertical, const Sizes& sizes, bool outsideLegend) {
    const DataRange data = drawableRange(spec);
    const int fs = sizes.font;
    Axes axes;
    axes.box.top = vertical.axesTop;
    axes.box.bottom = vertical.axesBottom;
    axes.y = yTicksFor(spec, data, axes.box.bottom - axes.box.top, fs);
    axes.box.left = snap(sizes.pad + widestText(axes.y.labels, fs) + 0.4 * fs);
    axes.box.right = axesRight(spec, sizes, outsideLegend);
    axes.x = fitXTicks(spec, data, fs, axes.box);
    if (axes.box.right - axes.box.left < 2.0 * fs)
        throw std::invalid_argument("plot: " + std::to_string(spec.width) + " pixels are too narrow");
    return axes;
}

// ----------------------------------------------------------------------- the axes box

const Rgba kBlack{0, 0, 0, 255};

/// Data to pixels inside the axes box, x right and y down (log10 y on a log axis).
struct PixelFromData {
    PixelFromData(const Axes& axes, bool logY)
        : box(axes.box), xMin(axes.x.min), xMax(axes.x.max), xSpan(axes.x.max - axes.x.min),
          yBase(logY ? std::log10(axes.y.min) : axes.y.min),
          ySpan((logY ? std::log10(axes.y.max) : axes.y.max) - yBase), logY(logY) {}

    double x(double v) const { return box.left + (v - xMin) / xSpan * (box.right - box.left); }
    double y(double v) const {
        if (logY) v = v > 0.0 ? std::log10(v) : std::numeric_limits<double>::quiet_NaN();
        return box.bottom - (v - yBase) / ySpan * (box.bottom - box.top);
    }
    /// A point with a non-finite coordinate stays non-finite: the polyline breaks there.
    Point operator()(double vx, double vy) const {
        if (!std::isfinite(vx) || !std::isfinite(vy)) return {std::numeric_limits<double>::quiet_NaN(), 0.0};
        return {x(vx), y(vy)};
    }
    /// Where a tick goes: on a pixel centre, never outside the box.
    double tickX(double v) const { return std::clamp(snap(x(v)), box.left, box.right); }
    double tickY(double v) const { return std::clamp(snap(y(v)), box.top, box.bottom); }

    PixelBox box;
    double xMin, xMax, xSpan;
    double yBase, ySpan;  ///< of log10 y on a log axis
    bool logY;
};

/// The axes box (butt caps, ends extended by half the width to close the corners) and inward
/// ticks on all four sides.
void addAxesBox(PlotLayout& out, const PixelFromData& toPixel, const Sizes& sizes) {
    const PixelBox& box = out.axes;
    const double frameWidth = 1.0, e = 0.5 * frameWidth;
    const auto line = [&](PlotStroke::Role role, Point a, Point b) {
        out.strokes.push_back({role, -1, {a, b}, frameWidth, kBlack, Dash::Solid, LineCap::Butt});
    };
    line(PlotStroke::Role::Axes, {box.left - e, box.bottom}, {box.right + e, box.bottom});
    line(PlotStroke::Role::Axes, {box.left - e, box.top}, {box.right + e, box.top});
    line(PlotStroke::Role::Axes, {box.left, box.top}, {box.left, box.bottom});
    line(PlotStroke::Role::Axes, {box.right, box.top}, {box.right, box.bottom});
    const auto xTick = [&](double px, double length) {
        if (px < box.left + 1.0 || px > box.right - 1.0) return;  // on the frame itself
        line(PlotStroke::Role::Tick, {px, box.bottom - e}, {px, box.bottom - e - length});
        line(PlotStroke::Role::Tick, {px, box.top + e}, {px, box.top + e + length});
    };
    const auto yTick = [&](double py, double length) {
        if (py < box.top + 1.0 || py > box.bottom - 1.0) return;
        line(PlotStroke::Role::Tick, {box.left + e, py}, {box.left + e + length, py});
        line(PlotStroke::Role::Tick, {box.right - e, py}, {box.right - e - length, py});
    };
    for (double v : out.x.major) xTick(toPixel.tickX(v), sizes.majorTick);
    for (double v : out.x.minor) xTick(toPixel.tickX(v), sizes.minorTick);
    for (double v : out.y.major) yTick(toPixel.tickY(v), sizes.majorTick);
    for (double v : out.y.minor) yTick(toPixel.tickY(v), sizes.minorTick);
}

/// A black text; an empty one is left out.
void addText(PlotLayout& out, PlotText::Role role, const std::string& s, Point at, int size, Anchor anchor) {
    if (!s.empty()) out.texts.push_back({role, s, at, size, anchor, kBlack});
}

/// The tick labels, the title over the axes, the y label above them at the left and the x
/// label below.
void addAxisTexts(PlotLayout& out, const PixelFromData& toPixel, const Titles& titles, const VerticalLayout& vertical,
                  const Sizes& sizes) {
    const PixelBox& box = out.axes;
    const int fs = sizes.font;
    for (std::size_t k = 0; k < out.x.major.size(); ++k)
        addText(out, PlotText::Role::XTick, out.x.labels[k], {toPixel.tickX(out.x.major[k]), box.bottom + 0.3 * fs}, fs,
                Anchor::TopCentre);
    for (std::size_t k = 0; k < out.y.major.size(); ++k)
        addText(out, PlotText::Role::YTick, out.y.labels[k], {box.left - 0.4 * fs, toPixel.tickY(out.y.major[k])}, fs,
                Anchor::CentreRight);
    const double centreX = 0.5 * (box.left + box.right);
    addText(out, PlotText::Role::Title, titles.title, {centreX, vertical.titleTop}, sizes.title, Anchor::TopCentre);
    addText(out, PlotText::Role::YLabel, titles.yLabel, {sizes.pad, vertical.yLabelBottom}, fs, Anchor::BottomLeft);
    addText(out, PlotText::Role::XLabel, titles.xLabel, {centreX, box.bottom + 0.3 * fs + textHeight(fs) + 0.25 * fs},
            fs, Anchor::TopCentre);
}

// ------------------------------------------------------------------------------- data

/// A line of the data in pixels, before clipping: a reference line, a segment or a series.
struct Path {
    PlotStroke::Role role;
    int index;
    std::vector<Point> points;
    double width;
    Rgba colour;
    Dash dash;
    bool markers = false;
};

/// A reference line's label, to go beside its line.
struct LineLabel {
    std::string text;
    Rgba colour;
    bool vertical;
    double at;  ///< the line's pixel x (vertical) or y
};

/// What the data draws, in drawing order (reference lines, segments, series), and the
/// reference lines' labels.
struct DataPaths {
    std::vector<Path> paths;
    std::vector<LineLabel> lineLabels;
};

/// The reference lines inside the axes, across the whole box on pixel centres.
void addReferenceLines(DataPaths& data, const PlotSpec& spec, const PixelFromData& toPixel) {
    const PixelBox& box = toPixel.box;
    for (std::size_t i = 0; i < spec.lines.size(); ++i) {
        const PlotLine& l = spec.lines[i];
        if (!std::isfinite(l.value) || !(l.width > 0.0)) continue;
        double position;
        if (l.vertical) {
            if (l.value < toPixel.xMin || l.value > toPixel.xMax) continue;
            position = snap(toPixel.x(l.value));
            data.paths.push_back({PlotStroke::Role::Reference,
                                  int(i),
                                  {{position, box.top}, {position, box.bottom}},
                                  l.width,
                                  l.colour,
                                  l.dash});
        } else {
            const double py = toPixel.y(l.value);
            if (!std::isfinite(py) || py < box.top - 1e-9 || py > box.bottom + 1e-9) continue;
            position = snap(py);
            data.paths.push_back({PlotStroke::Role::Reference,
                                  int(i),
                                  {{box.left, position}, {box.right, position}},
                                  l.width,
                                  l.colour,
                                  l.dash});
        }
        const std::string label = sanitizeText(l.label);
        if (!label.empty()) data.lineLabels.push_back({label, l.colour, l.vertical, position});
    }
}

/// The segments, straight in data space: on a log axis, a curve of 64 pieces.
void addSegments(std::vector<Path>& paths, const PlotSpec& spec, const PixelFromData& toPixel) {
    for (std::size_t i = 0; i < spec.segments.size(); ++i) {
        const PlotSegmentLine& s = spec.segments[i];
        if (!(s.width > 0.0)) continue;
        Path p{PlotStroke::Role::Segment, int(i), {}, s.width, s.colour, s.dash};
        const int pieces = spec.logY ? 64 : 1;
        for (int k = 0; k <= pieces; ++k) {
            const double t = double(k) / pieces;
            p.points.push_back(toPixel(s.x0 + t * (s.x1 - s.x0), s.y0 + t * (s.y1 - s.y0)));
        }
        paths.push_back(std::move(p));
    }
}

/// The series in their own or their default styles.
void addSeries(std::vector<Path>& paths, const PlotSpec& spec, const PixelFromData& toPixel) {
    for (std::size_t i = 0; i < spec.series.size(); ++i) {
        const PlotSeries& s = spec.series[i];
        const DefaultStyle style = defaultStyle(i);
        Path p{PlotStroke::Role::Series,    int(i),   {}, s.width, s.colour.value_or(style.colour),
               s.dash.value_or(style.dash), s.markers};
        for (std::size_t k = 0; k < s.x.size(); ++k) p.points.push_back(toPixel(s.x[k], s.y[k]));
        paths.push_back(std::move(p));
    }
}

DataPaths dataPaths(const PlotSpec& spec, const PixelFromData& toPixel) {
    DataPaths data;
    addReferenceLines(data, spec, toPixel);
    addSegments(data.paths, spec, toPixel);
    addSeries(data.paths, spec, toPixel);
    return data;
}

/// Points every 2 px along the data inside the axes: what the legend or a label would hide.
std::vector<Point> visibleSamples(const std::vector<Path>& paths, const PixelBox& axes) {
    std::vector<Point> samples;
    for (const Path& p : paths) sampleRuns(clipPolyline(p.points, axes, {}), samples);
    return samples;
}

/// The data's strokes clipped to the axes and cut away around the holes, and its markers
/// inside the axes and off the holes.
void addClippedData(PlotLayout& out, const std::vector<Path>& paths, const std::vector<PixelBox>& holes) {
    for (const Path& p : paths) {
        for (Run& run : clipPolyline(p.points, out.axes, holes))
            out.strokes.push_back({p.role, p.index, std::move(run), p.width, p.colour, p.dash, LineCap::Round});
        if (p.markers)
            for (Point q : p.points)
                if (finitePoint(q) && out.axes.contains(q) &&
                    std::none_of(holes.begin(), holes.end(),
                                 [&](const PixelBox& h) { return grown(h, markerRadius(p.width)).contains(q); }))
                    out.markers.push_back({q, markerRadius(p.width), p.colour});
    }
}

// ----------------------------------------------------------------------------- legend

struct LegendEntry {
    std::string label;
    Rgba colour;
    Dash dash;
    double width;
    bool marker;
    double markerRadius;
};

/// The legend's rows: the labelled series, then the labelled segments.
std::vector<LegendEntry> legendEntries(const PlotSpec& spec) {
    std::vector<LegendEntry> entries;
    for (std::size_t i = 0; i < spec.series.size(); ++i) {
        const PlotSeries& s = spec.series[i];
        if (s.label.empty()) continue;
        const DefaultStyle style = defaultStyle(i);
        entries.push_back({sanitizeText(s.label), s.colour.value_or(style.colour), s.dash.value_or(style.dash), s.width,
                           s.markers, markerRadius(s.width)});
    }
    for (const PlotSegmentLine& s : spec.segments)
        if (s.width > 0.0 && !s.label.empty())
            entries.push_back({sanitizeText(s.label), s.colour, s.dash, s.width, false, 0.0});
    return entries;
}

/// Where the legend sits: beside the axes, in the corner asked for, or (Auto) in the corner
/// that hides least of the data.
PixelBox legendBox(const PlotSpec& spec, const std::vector<LegendEntry>& entries, const PixelBox& axes,
                   const std::vector<Point>& samples, const Sizes& sizes, bool outsideLegend) {
    const int fs = sizes.font;
    double widest = 0.0;
    for (const LegendEntry& entry : entries) widest = std::max(widest, textWidth(entry.label, sizes.legend));
    const double w = sizes.legendSample + 0.5 * fs + widest, h = sizes.legendRow * double(entries.size());
    if (outsideLegend) {
        const double x0 = std::round(axes.right + 0.8 * fs);
        return {x0, axes.top, x0 + w, axes.top + h};
    }
    const double inset = sizes.majorTick + sizes.legendPad + 0.2 * fs;
    const auto at = [&](LegendPosition p) {
        const bool left = p == LegendPosition::TopLeft || p == LegendPosition::BottomLeft;
        const bool topSide = p == LegendPosition::TopLeft || p == LegendPosition::TopRight;
        const double x0 = std::round(left ? axes.left + inset : axes.right - inset - w);
        const double y0 = std::round(topSide ? axes.top + inset : axes.bottom - inset - h);
        return PixelBox{x0, y0, x0 + w, y0 + h};
    };
    LegendPosition where = spec.legendPosition;
    if (where == LegendPosition::Auto) {
        std::size_t best = std::numeric_limits<std::size_t>::max();
        for (LegendPosition p : {LegendPosition::TopRight, LegendPosition::TopLeft, LegendPosition::BottomRight,
                                 LegendPosition::BottomLeft}) {
            const std::size_t n = covered(samples, grown(at(p), sizes.legendPad));
            if (n < best) best = n, where = p;
        }
    }
    return at(where);
}

/// A thin grey frame round the legend's hole: the data behind it is covered, not missing.
void addLegendFrame(PlotLayout& out, const PixelBox& hole) {
    const PixelBox r{snap(hole.left), snap(hole.top), snap(hole.right), snap(hole.bottom)};
    const Rgba grey{150, 150, 150, 255};
    const auto side = [&](Point a, Point b) {
        out.strokes.push_back({PlotStroke::Role::LegendFrame, -1, {a, b}, 1.0, grey, Dash::Solid, LineCap::Butt});
    };
    side({r.left - 0.5, r.top}, {r.right + 0.5, r.top});
    side({r.left - 0.5, r.bottom}, {r.right + 0.5, r.bottom});
    side({r.left, r.top}, {r.left, r.bottom});
    side({r.right, r.top}, {r.right, r.bottom});
}

/// Each row of the legend: a piece of the line (with its marker) and the label.
void addLegendRows(PlotLayout& out, const std::vector<LegendEntry>& entries, const Sizes& sizes) {
    const PixelBox& legend = *out.legend;
    const double sampleLength = sizes.legendSample;
    for (std::size_t k = 0; k < entries.size(); ++k) {
        const LegendEntry& entry = entries[k];
        const double yc = legend.top + (double(k) + 0.5) * sizes.legendRow;
        const double sy = snap(yc);
        out.strokes.push_back({PlotStroke::Role::LegendSample,
                               int(k),
                               {{legend.left, sy}, {legend.left + sampleLength, sy}},
                               entry.width,
                               entry.colour,
                               entry.dash,
                               LineCap::Round});
        if (entry.marker)
            out.markers.push_back({{legend.left + 0.5 * sampleLength, sy}, entry.markerRadius, entry.colour});
        addText(out, PlotText::Role::Legend, entry.label, {legend.left + sampleLength + 0.5 * sizes.font, yc},
                sizes.legend, Anchor::CentreLeft);
    }
}

// ----------------------------------------------------------------------------- labels

struct Placement {
    Point at;
    Anchor anchor;
};

bool meetsAny(const PixelBox& b, const std::vector<PixelBox>& boxes) {
    return std::any_of(boxes.begin(), boxes.end(), [&](const PixelBox& h) { return b.intersects(h); });
}

/// A reference line's label: at either end of its line, on either side, where it fits inside
/// the axes and hides least of the data; never over the legend or another label (a place there
/// counts as hiding all the data).
Placement placeLineLabel(const LineLabel& l, const PixelBox& axes, const std::vector<Point>& samples,
                         const std::vector<PixelBox>& holes, const Sizes& sizes) {
    const int fs = sizes.font;
    const double gap = 0.3 * fs, inset = sizes.majorTick + 0.2 * fs;
    std::vector<Placement> candidates;
    if (l.vertical) {
        candidates = {{{l.at + gap, axes.top + inset}, Anchor::TopLeft},
                      {{l.at - gap, axes.top + inset}, Anchor::TopRight},
                      {{l.at + gap, axes.bottom - inset}, Anchor::BottomLeft},
                      {{l.at - gap, axes.bottom - inset}, Anchor::BottomRight}};
    } else {
        candidates = {{{axes.left + inset, l.at - 0.15 * fs}, Anchor::BottomLeft},
                      {{axes.right - inset, l.at - 0.15 * fs}, Anchor::BottomRight},
                      {{axes.left + inset, l.at + 0.15 * fs}, Anchor::TopLeft},
                      {{axes.right - inset, l.at + 0.15 * fs}, Anchor::TopRight}};
    }
    std::size_t best = std::numeric_limits<std::size_t>::max();
    Placement chosen = candidates.front();
    for (const Placement& c : candidates) {
        const PixelBox b = textBox(l.text, c.at, sizes.lineLabel, c.anchor);
        if (!axes.holds(b, 1.0)) continue;
        const PixelBox g = grown(b, sizes.clearance);
        const std::size_t n = covered(samples, g) + (meetsAny(g, holes) ? samples.size() + 1 : 0);
        if (n < best) best = n, chosen = c;
    }
    return chosen;
}

/// The reference lines' labels; each becomes a hole the data is cut away around.
void addLineLabels(PlotLayout& out, const std::vector<LineLabel>& labels, const std::vector<Point>& samples,
                   std::vector<PixelBox>& holes, const Sizes& sizes) {
    for (const LineLabel& l : labels) {
        const Placement p = placeLineLabel(l, out.axes, samples, holes, sizes);
        out.texts.push_back({PlotText::Role::LineLabel, l.text, p.at, sizes.lineLabel, p.anchor, l.colour});
        holes.push_back(grown(textBox(l.text, p.at, sizes.lineLabel, p.anchor), sizes.clearance));
    }
}

/// A point's label: right, left, above or below the point, whichever fits inside the axes,
/// clears what is taken and hides least of the data; none where none does.
std::optional<Placement> placePointLabel(const std::string& label, Point q, double reach, const PixelBox& axes,
                                         const std::vector<Point>& samples, const std::vector<PixelBox>& taken,
                                         const Sizes& sizes) {
    const Placement candidates[] = {{{q.x + reach, q.y}, Anchor::CentreLeft},
                                    {{q.x - reach, q.y}, Anchor::CentreRight},
                                    {{q.x, q.y - reach}, Anchor::BottomCentre},
                                    {{q.x, q.y + reach}, Anchor::TopCentre}};
    std::size_t best = std::numeric_limits<std::size_t>::max();
    std::optional<Placement> chosen;
    for (const Placement& c : candidates) {
        const PixelBox b = textBox(label, c.at, sizes.lineLabel, c.anchor);
        if (!axes.holds(b, 1.0)) continue;
        const PixelBox g = grown(b, sizes.clearance);
        if (meetsAny(g, taken)) continue;
        const std::size_t n = covered(samples, g);
        if (n < best) best = n, chosen = c;
    }
    return chosen;
}

/// The series' point labels, clear of the legend, the line labels and each other. They do not
/// cut the data away (unlike the legend): they are small and sit beside it.
void addPointLabels(PlotLayout& out, const PlotSpec& spec, const PixelFromData& toPixel,
                    const std::vector<Point>& samples, std::vector<PixelBox> taken, const Sizes& sizes) {
    for (std::size_t i = 0; i < spec.series.size(); ++i) {
        const PlotSeries& s = spec.series[i];
        const Rgba colour = s.colour.value_or(defaultStyle(i).colour);
        const double reach = markerRadius(s.width) + 0.25 * sizes.font;
        for (std::size_t k = 0; k < std::min(s.pointLabels.size(), s.x.size()); ++k) {
            const std::string label = sanitizeText(s.pointLabels[k]);
            const Point q = toPixel(s.x[k], s.y[k]);
            if (label.empty() || !finitePoint(q) || !out.axes.contains(q)) continue;
            const std::optional<Placement> p = placePointLabel(label, q, reach, out.axes, samples, taken, sizes);
            if (!p) continue;
            out.texts.push_back({PlotText::Role::PointLabel, label, p->at, sizes.lineLabel, p->anchor, colour});
            taken.push_back(grown(textBox(label, p->at, sizes.lineLabel, p->anchor), sizes.clearance));
        }
    }
}

/// Print: every line width and marker radius times the scale.
void scaleStrokes(PlotLayout& out, double scale) {
    if (scale == 1.0) return;
    for (PlotStroke& stroke : out.strokes) stroke.width *= scale;
    for (PlotMarker& marker : out.markers) marker.radius *= scale;
}

/// The layout; with outsideLegend, the legend goes right of the axes box, which narrows for it.
PlotLayout layoutPlotWith(const PlotSpec& spec, bool outsideLegend) {
    const Sizes sizes = sizesFor(spec);
    const Titles titles = titlesOf(spec);
    const VerticalLayout vertical = verticalLayout(titles, sizes, spec.height);
    const Axes axes = fitAxes(spec, vertical, sizes, outsideLegend);

    PlotLayout out;
    out.width = spec.width;
    out.height = spec.height;
    out.dpi = spec.dpi;
    out.background = spec.background;
    out.axes = axes.box;
    out.x = axes.x;
    out.y = axes.y;
    const PixelFromData toPixel(axes, spec.logY);
    addAxesBox(out, toPixel, sizes);
    addAxisTexts(out, toPixel, titles, vertical, sizes);

    const DataPaths data = dataPaths(spec, toPixel);
    const std::vector<Point> samples = visibleSamples(data.paths, out.axes);
    // The legend and the lines' labels are opaque: the data is cut away around these holes.
    std::vector<PixelBox> holes;
    const std::vector<LegendEntry> entries = spec.legend ? legendEntries(spec) : std::vector<LegendEntry>{};
    if (!entries.empty()) {
        out.legend = legendBox(spec, entries, out.axes, samples, sizes, outsideLegend);
        holes.push_back(grown(*out.legend, sizes.legendPad));
        if (covered(samples, holes.back()) > 0) addLegendFrame(out, holes.back());
    }
    addLineLabels(out, data.lineLabels, samples, holes, sizes);
    addPointLabels(out, spec, toPixel, samples, holes, sizes);
    addClippedData(out, data.paths, holes);
    if (out.legend) addLegendRows(out, entries, sizes);
    scaleStrokes(out, spec.strokeScale);
    return out;
}

}  // namespace

PlotLayout layoutPlot(const PlotSpec& spec) {
    validate(spec);
    const bool outside = spec.legendPosition == LegendPosition::Outside;
    PlotLayout out = layoutPlotWith(spec, outside);
    // Auto: a corner that covers data (the legend then has its frame) gives way to the outside,
    // when the axes keep at least half the width.
    const auto covers = [](const PlotLayout& l) {
        return std::any_of(l.strokes.begin(), l.strokes.end(),
                           [](const PlotStroke& s) { return s.role == PlotStroke::Role::LegendFrame; });
    };
    if (spec.legendPosition == LegendPosition::Auto && out.legend && covers(out)) {
        try {
            PlotLayout beside = layoutPlotWith(spec, true);
            if (beside.axes.right - beside.axes.left >= 0.5 * (out.axes.right - out.axes.left)) return beside;
        } catch (const std::invalid_argument&) {
            // Too narrow for the legend beside the axes: it stays in its corner.
        }
    }
    return out;
}

}  // namespace grainreel::render
