#pragma once
/// Line plots as plain data: a PlotSpec (series of numbers, reference lines, labels) is laid out
/// once in pixels (layoutPlot) and that one layout becomes either a Frame for the Renderer (PNG)
/// or standalone SVG text, so the two pictures have the same geometry. render/ knows no physics:
/// a series is a list of (x, y) numbers with a label.
///
/// Style: a closed axes box with inward ticks on all four sides (1-2-5 steps; on a log y axis
/// decades with minor ticks at 2..9), no grid, DejaVu Sans, the y label written horizontally
/// above the axis at the top-left. Series without a colour or dash cycle through the Okabe-Ito
/// colours and solid, dashed, dotted, dash-dot, so a plot reads in colour and in black and white.
/// Texts take sub- and superscripts, "V_{z}", "10^{-3}" (textRuns). Everything the
/// data draws is clipped to the axes box here (the renderer does not clip), and dashes are
/// polylines cut in pixel space. The legend and the reference lines' labels are opaque: data
/// lines are cut away behind them (and the legend gets a thin grey frame when that happens).
/// The legend sits in the corner, a line's label on the side of its line, that hides least data;
/// a legend that would hide data in every corner goes beside the axes.

#include "render/Frame.hpp"
#include "render/Image.hpp"

#include <optional>
#include <string>
#include <vector>

namespace grainreel::render {

enum class Dash { Solid, Dashed, Dotted, DashDot };

struct PlotSeries {
    std::string label{};           ///< legend text (UTF-8); empty: not in the legend
    std::vector<double> x{}, y{};  ///< equal lengths; a non-finite point breaks the line there
                                   ///< (on a log y axis so does y <= 0)
    std::optional<Rgba> colour{};  ///< unset: black, dark grey, black, ... by series index
    std::optional<Dash> dash{};    ///< unset: solid, dashed, dotted, dash-dot by series index
    double width = 1.5;            ///< pixels
    bool markers = false;          ///< a filled dot at every point inside the axes
    /// Optional text beside each point (empty: none), e.g. the setting a point stands for in a
    /// cost-against-error plot. Placed on the side of the point that hides least of the data
    /// and clears the legend and the other labels; a label that fits nowhere is left out.
    std::vector<std::string> pointLabels{};
};

/// A reference line across the whole axes box: a horizontal zero line, a vertical marker (the
/// moment the pile's bottom is removed, ...). Its label is written beside it, inside the box.
struct PlotLine {
    double value = 0.0;  ///< y of a horizontal line, x of a vertical one
    bool vertical = false;
    std::string label{};
    Dash dash = Dash::Solid;
    Rgba colour{110, 110, 110, 255};
    double width = 1.0;
};

/// A straight line between two data points (e.g. the free-fall line v = -g t); clipped to the
/// axes; on a log y axis it is the curve that is straight in data space. Its label goes in the
/// legend, after the series.
struct PlotSegmentLine {
    double x0 = 0.0, y0 = 0.0, x1 = 0.0, y1 = 0.0;
    std::string label{};
    Dash dash = Dash::Dashed;
    Rgba colour{0, 0, 0, 255};
    double width = 1.0;
};

enum class LegendPosition { Auto, TopRight, TopLeft, BottomRight, BottomLeft, Outside };

/// The colour a series without one gets at this index (Okabe-Ito), e.g. for a reference line
/// that belongs to it.
Rgba defaultSeriesColour(std::size_t index);

struct PlotSpec {
    std::string title, xLabel, yLabel;  ///< units go in the labels: "t (s)", "v (m/s)"
    bool logY = false;                  ///< limits must then be positive
    /// Unset: from the series' data (not the lines or segments), rounded out to a tick (linear)
    /// or a decade (log).
    std::optional<double> xMin, xMax, yMin, yMax;
    std::vector<PlotSeries> series;
    std::vector<PlotLine> lines;
    std::vector<PlotSegmentLine> segments;
    int width = 640, height = 480;  ///< pixels, 64 .. 16384
    double fontSize = 0.0;          ///< tick labels' pixel size; 0: from the width
                                    ///< (13 px at 400 px wide, 16 px at 640)
    /// > 0: the picture's resolution, pixels per inch: the SVG and the PDF are width / dpi x
    /// height / dpi inches. 0: sized in pixels (the PDF at 96 per inch, CSS's).
    double dpi = 0.0;
    double strokeScale = 1.0;  ///< every line width and marker radius times this (print)
    bool legend = true;        ///< shown when some series or segment has a label
    /// Auto: top-right, unless another corner covers less of the data (then that one); where
    /// every corner covers some, Outside. Outside: right of the axes box, which narrows for it.
    LegendPosition legendPosition = LegendPosition::Auto;
    Rgba background{255, 255, 255, 255};
};

// ------------------------------------------------------------------------------ ticks

/// One axis: its limits and ticks (values in data units, ascending, inside [min, max]).
struct AxisTicks {
    double min = 0.0, max = 1.0;
    bool log = false;
    std::vector<double> major;        ///< labelled
    std::vector<std::string> labels;  ///< one per major tick
    std::vector<double> minor;        ///< unlabelled (log axes: 2..9 times a decade)
};

/// The smallest of 1, 2, 5 times a power of ten that is >= rough (rough > 0).
double niceStep(double rough);

/// A linear axis: the smallest step of 1-2-5 x 10^k that leaves at most `maxIntervals` (>= 1)
/// steps between the first and last tick. Unset limits come from the data range [dataMin,
/// dataMax] rounded out to a multiple of the step; an empty or non-finite data range gives
/// [0, 1], a single value v is widened to a range around it.
/// Labels have the step's decimals ("0.00", "0.02", ..., "0.10"), a minus sign U+2212, and
/// "2×10⁵" style when the numbers are very large or small.
AxisTicks linearTicks(double dataMin, double dataMax, std::optional<double> min = {}, std::optional<double> max = {},
                      int maxIntervals = 5);

/// A log axis: unset limits are the decades around the positive data range (no positive data:
/// [1, 10]); majors are the decades inside, labelled "10⁻³" (every second or fifth decade when
/// more than `maxDecades`); minors at 2..9 x 10^k when `minorTicks`. With fewer than two
/// decades inside the limits the 1..9 x 10^k values become the labelled ticks ("2", "0.5").
/// Throws std::invalid_argument for a limit <= 0.
AxisTicks logTicks(double dataMin, double dataMax, std::optional<double> min = {}, std::optional<double> max = {},
                   int maxDecades = 8, bool minorTicks = true);

/// "10" followed by the exponent in Unicode superscripts: 10⁻³, 10⁰, 10¹².
std::string powerOfTenLabel(int exponent);

/// Math-style text: "V_{z}" is V with a subscript z, "10^{-3}" a superscript; any other '_'
/// or '^' is itself. A run is a piece of the text at one level (script: 0, -1 sub, +1 super).
struct TextRun {
    std::string text;
    int script = 0;
};
std::vector<TextRun> textRuns(const std::string& text);
/// Pixel size of a sub- or superscript of text at px, and how far its baseline moves (down > 0).
int scriptPixelSize(int px);
int scriptShiftPixels(int px, int script);

/// Pixel width of a single-line UTF-8 text in DejaVu Sans at `size` pixels, as the renderer
/// sets it: the font's advances and kerning through FreeType; sub- and superscripts at their
/// size. Throws std::runtime_error when the font cannot be read.
double textWidth(const std::string& text, double size);

// ----------------------------------------------------------------------------- layout

/// A stroked line in image pixels (x right, y down). Dashed strokes are kept whole here: the
/// Frame cuts them into dash polylines, the SVG gives them a stroke-dasharray.
struct PlotStroke {
    enum class Role { Axes, Tick, LegendFrame, Reference, Segment, Series, LegendSample };
    Role role = Role::Series;
    int index = -1;             ///< the series / line / segment it draws; -1 for axes, ticks
    std::vector<Point> points;  ///< pixels; one point: a dot
    double width = 1.0;
    Rgba colour;
    Dash dash = Dash::Solid;
    LineCap cap = LineCap::Round;  ///< Butt only for the solid axes box, ticks, legend frame
};

struct PlotMarker {
    Point centre;  ///< pixels
    double radius = 2.0;
    Rgba colour;
};

struct PlotText {
    enum class Role { Title, XLabel, YLabel, XTick, YTick, Legend, LineLabel, PointLabel };
    Role role = Role::XTick;
    std::string text;  ///< UTF-8, one line
    Point at;          ///< pixels from the top-left corner
    int size = 13;     ///< pixels (em)
    Anchor anchor = Anchor::TopLeft;
    Rgba colour{0, 0, 0, 255};
};

/// A rectangle in image pixels, y down.
struct PixelBox {
    double left = 0.0, top = 0.0, right = 0.0, bottom = 0.0;
    bool contains(Point p) const { return p.x >= left && p.x <= right && p.y >= top && p.y <= bottom; }
    bool intersects(const PixelBox& o) const {
        return left < o.right && o.left < right && top < o.bottom && o.top < bottom;
    }
    /// Inside this box, at least `margin` px from each side.
    bool holds(const PixelBox& o, double margin) const {
        return o.left >= left + margin && o.right <= right - margin && o.top >= top + margin &&
               o.bottom <= bottom - margin;
    }
};

struct PlotLayout {
    int width = 640, height = 480;
    double dpi = 0.0;  ///< PlotSpec::dpi
    Rgba background{255, 255, 255, 255};
    PixelBox axes;                   ///< the axes box (centre of its 1 px frame line)
    std::optional<PixelBox> legend;  ///< where the legend sits, when there is one
    AxisTicks x, y;
    /// In drawing order: axes box, ticks and the legend's frame (butt caps; the frame only when
    /// data passes under the legend), then reference lines, segments, series, legend samples
    /// (round caps). Markers go under all strokes, texts over them.
    std::vector<PlotStroke> strokes;
    std::vector<PlotMarker> markers;
    std::vector<PlotText> texts;
};

/// Pixel box of a one-line text of `size` px anchored at `at`, as the renderer places it.
PixelBox textBox(const std::string& text, Point at, int size, Anchor anchor);

/// Lays the plot out. Throws std::invalid_argument for a bad spec: a size outside 64..16384 or
/// too small for its labels, min >= max, non-finite limits, x and y of different lengths
/// (naming the series), a line width <= 0, a log axis limit <= 0.
PlotLayout layoutPlot(const PlotSpec& spec);

/// The visible dash pattern of a stroke in pixels along its centre line: alternating on and
/// off lengths, starting with on (empty for Solid). An "on" of 0 is a dot: round caps add half
/// the width at each end of every dash.
std::vector<double> dashPattern(Dash dash, double width);

/// The layout as a Frame (view = the image in pixels, y up): the axes box and ticks as segments
/// (butt caps), markers as discs, every other stroke as polylines (a dashed stroke as one
/// polyline per dash), texts as pixel-positioned labels.
Frame plotFrame(const PlotLayout& layout);
Frame plotFrame(const PlotSpec& spec);

/// Standalone SVG 1.1 of the same layout (same pixel coordinates): <line>/<polyline> with
/// stroke-dasharray (one <polyline class="series"> per unbroken run of a series), <circle>
/// markers, <text font-family="DejaVu Sans, sans-serif"> at the renderer's baselines and with
/// its anchors (text-anchor start / middle / end): a viewer's own glyph advances may shift a
/// centred or right-aligned text by a pixel or two against the PNG, never its anchor point.
std::string plotSvg(const PlotLayout& layout);
std::string plotSvg(const PlotSpec& spec);

/// Writes plotSvg(spec) to path under a temporary name, renamed when complete. Throws
/// std::runtime_error naming the file and the reason.
void writePlotSvg(const std::string& path, const PlotSpec& spec);

/// PDF of the same layout through cairo (vector lines, DejaVu Sans text at the layout's
/// positions), width / dpi x height / dpi inches; written as writePlotSvg writes.
void writePlotPdf(const std::string& path, const PlotLayout& layout);
void writePlotPdf(const std::string& path, const PlotSpec& spec);

}  // namespace grainreel::render
