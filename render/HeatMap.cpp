#include "render/HeatMap.hpp"
#include "render/Xml.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace grainreel::render {

namespace {

constexpr Rgba kNoData{200, 200, 200, 255};
constexpr int kColourBarSteps = 64;  // 64 steps of a 300 px bar: under 5 px each, smooth to the eye

std::string cellText(double v) {
    if (!std::isfinite(v)) return "–";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", v);
    return buf;
}

/// Black text on light colours, white on dark (Rec. 601 luma).
Rgba textOn(Rgba fill) {
    const double luma = 0.299 * fill.r + 0.587 * fill.g + 0.114 * fill.b;
    return luma > 140.0 ? Rgba{0, 0, 0, 255} : Rgba{255, 255, 255, 255};
}

std::string paint(Rgba c) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c.r, c.g, c.b);
    return buf;
}

}  // namespace

HeatMapLayout layoutHeatMap(const HeatMapSpec& spec) {
    const std::size_t nx = spec.columns.size(), ny = spec.rows.size();
    if (nx == 0 || ny == 0) throw std::invalid_argument("heat map: needs at least one column and one row");
    if (spec.values.size() != nx * ny)
        throw std::invalid_argument("heat map: " + std::to_string(spec.values.size()) + " values for " +
                                    std::to_string(ny) + " x " + std::to_string(nx) + " cells");
    if (spec.width < 160 || spec.height < 160 || spec.width > 16384 || spec.height > 16384)
        throw std::invalid_argument("heat map: width and height must be in [160, 16384] pixels");
    HeatMapLayout layout;
    layout.width = spec.width;
    layout.height = spec.height;
    double lo = INFINITY, hi = -INFINITY;
    for (double v : spec.values)
        if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    if (!std::isfinite(lo)) lo = 0.0, hi = 1.0;
    if (lo == hi) lo -= 1.0, hi += 1.0;
    layout.min = spec.min.value_or(lo);
    layout.max = spec.max.value_or(hi);
    if (!(layout.max > layout.min)) throw std::invalid_argument("heat map: the colour scale needs min < max");
    const ColorMap& map = spec.colours ? *spec.colours : ColorMap::viridis();
    const auto colourOf = [&](double v) {
        return std::isfinite(v) ? map.at((v - layout.min) / (layout.max - layout.min)) : kNoData;
    };

    // Margins: title on top, x label and categories below, y categories left, colour bar right.
    const double font = std::clamp(spec.width / 50.0, 11.0, 18.0);
    const double left = 0.2 * spec.width, right = spec.width - 0.2 * spec.width;
    const double top = 3.8 * font, bottom = spec.height - 3.6 * font;  // title, then the y label, above the grid
    const double cw = (right - left) / nx, ch = (bottom - top) / ny;
    for (std::size_t j = 0; j < ny; ++j) {
        for (std::size_t i = 0; i < nx; ++i) {
            const double v = spec.values[j * nx + i];
            HeatMapCell cell{left + i * cw, bottom - (j + 1) * ch, left + (i + 1) * cw, bottom - j * ch, colourOf(v)};
            layout.cells.push_back(cell);
            layout.texts.push_back({cellText(v),
                                    {0.5 * (cell.left + cell.right), 0.5 * (cell.top + cell.bottom)},
                                    std::min(font, 0.4 * ch),
                                    Anchor::Centre,
                                    textOn(cell.fill)});
        }
    }
    for (std::size_t i = 0; i < nx; ++i)
        layout.texts.push_back(
            {spec.columns[i], {left + (i + 0.5) * cw, bottom + 0.4 * font}, font, Anchor::TopCentre});
    for (std::size_t j = 0; j < ny; ++j)
        layout.texts.push_back({spec.rows[j], {left - 0.5 * font, bottom - (j + 0.5) * ch}, font, Anchor::CentreRight});
    layout.texts.push_back({spec.title, {0.5 * spec.width, 0.6 * font}, 1.15 * font, Anchor::TopCentre});
    layout.texts.push_back({spec.xLabel, {0.5 * (left + right), bottom + 2.0 * font}, font, Anchor::TopCentre});
    // The y label above the row labels, from the image's left edge (a long sweep key would run
    // off the picture if it ended at the grid).
    layout.texts.push_back({spec.yLabel, {0.5 * font, top - 0.3 * font}, font, Anchor::BottomLeft});

    // Colour bar: steps from min (bottom) to max (top), ticks at the ends and the middle.
    const double barLeft = right + 0.04 * spec.width, barRight = barLeft + 0.03 * spec.width;
    const double step = (bottom - top) / kColourBarSteps;
    for (int k = 0; k < kColourBarSteps; ++k) {
        const double t = (k + 0.5) / kColourBarSteps;
        // Each step reaches half a pixel into the next, so anti-aliased edges leave no seam.
        layout.cells.push_back({barLeft, bottom - (k + 1) * step - (k + 1 < kColourBarSteps ? 0.5 : 0.0), barRight,
                                bottom - k * step, map.at(t)});
    }
    for (double t : {0.0, 0.5, 1.0})
        layout.texts.push_back({cellText(layout.min + t * (layout.max - layout.min)),
                                {barRight + 0.4 * font, bottom - t * (bottom - top)},
                                font,
                                Anchor::CentreLeft});
    layout.texts.push_back(
        {spec.valueLabel, {0.5 * (barLeft + barRight), top - 0.3 * font}, font, Anchor::BottomCentre});
    return layout;
}

Frame heatMapFrame(const HeatMapSpec& spec) {
    const HeatMapLayout layout = layoutHeatMap(spec);
    Frame frame;
    frame.width = layout.width;
    frame.height = layout.height;
    // World units are pixels, y up, so the layout's rectangles map one to one.
    frame.view = Rect{0.0, 0.0, double(layout.width), double(layout.height)};
    const auto world = [&](double x, double y) { return Point{x, layout.height - y}; };
    for (const HeatMapCell& c : layout.cells) {
        // A rectangle as a butt-capped segment as thick as the cell is high.
        const double y = 0.5 * (c.top + c.bottom);
        frame.segments.push_back(
            Segment{world(c.left, y), world(c.right, y), c.bottom - c.top, c.fill, false, LineCap::Butt});
    }
    for (const HeatMapText& t : layout.texts)
        frame.labels.push_back(Label{t.text, t.at, true, t.size, t.colour, t.anchor});
    return frame;
}

std::string heatMapSvg(const HeatMapSpec& spec) {
    const HeatMapLayout layout = layoutHeatMap(spec);
    std::ostringstream os;
    os << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << layout.width << "\" height=\"" << layout.height
       << "\" viewBox=\"0 0 " << layout.width << ' ' << layout.height << "\">\n";
    os << "<title>" << escapeXml(spec.title) << "</title>\n";
    os << "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";
    for (const HeatMapCell& c : layout.cells)
        os << "<rect x=\"" << c.left << "\" y=\"" << c.top << "\" width=\"" << (c.right - c.left) << "\" height=\""
           << (c.bottom - c.top) << "\" fill=\"" << paint(c.fill) << "\"/>\n";
    for (const HeatMapText& t : layout.texts) {
        const char* anchor = "start";
        const char* baseline = "hanging";
        switch (t.anchor) {
        case Anchor::TopLeft: break;
        case Anchor::TopCentre: anchor = "middle"; break;
        case Anchor::TopRight: anchor = "end"; break;
        case Anchor::CentreLeft: baseline = "central"; break;
        case Anchor::Centre: anchor = "middle", baseline = "central"; break;
        case Anchor::CentreRight: anchor = "end", baseline = "central"; break;
        case Anchor::BottomLeft: baseline = "alphabetic"; break;
        case Anchor::BottomCentre: anchor = "middle", baseline = "alphabetic"; break;
        case Anchor::BottomRight: anchor = "end", baseline = "alphabetic"; break;
        }
        os << "<text x=\"" << t.at.x << "\" y=\"" << t.at.y << "\" font-family=\"DejaVu Sans, sans-serif\" font-size=\""
           << t.size << "\" text-anchor=\"" << anchor << "\" dominant-baseline=\"" << baseline << "\" fill=\""
           << paint(t.colour) << "\">" << escapeXml(t.text) << "</text>\n";
    }
    os << "</svg>\n";
    return os.str();
}

}  // namespace grainreel::render
