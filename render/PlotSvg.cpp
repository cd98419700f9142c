// Plot SVG output: the layout as standalone SVG 1.1, written atomically (Plot.hpp, plotSvg).

#include "render/Plot.hpp"
#include "render/PlotDetail.hpp"
#include "render/Xml.hpp"

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

namespace grainreel::render {

using namespace plotdetail;

namespace {

/// A coordinate: two decimals at most (`decimals`), no trailing zeros, no "-0".
std::string number(double v, int decimals = 2) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.*f", decimals, v);
    std::string s = buffer;
    if (s.find('.') != std::string::npos) {
        while (s.back() == '0') s.pop_back();
        if (s.back() == '.') s.pop_back();
    }
    if (s == "-0") s = "0";
    return s;
}

std::string hex(Rgba c) {
    char buffer[8];
    std::snprintf(buffer, sizeof buffer, "#%02x%02x%02x", c.r, c.g, c.b);
    return buffer;
}

std::string paint(const char* what, Rgba c) {
    std::string s = std::string(" ") + what + "=\"" + hex(c) + "\"";
    if (c.a != 255) s += std::string(" ") + what + "-opacity=\"" + number(c.a / 255.0) + "\"";
    return s;
}

const char* roleName(PlotStroke::Role role) {
    switch (role) {
    case PlotStroke::Role::Axes: return "axes";
    case PlotStroke::Role::Tick: return "tick";
    case PlotStroke::Role::Reference: return "reference";
    case PlotStroke::Role::Segment: return "segment";
    case PlotStroke::Role::Series: return "series";
    case PlotStroke::Role::LegendSample: return "legend-sample";
    case PlotStroke::Role::LegendFrame: return "legend-frame";
    }
    return "line";
}

const char* roleName(PlotText::Role role) {
    switch (role) {
    case PlotText::Role::Title: return "title";
    case PlotText::Role::XLabel: return "x-label";
    case PlotText::Role::YLabel: return "y-label";
    case PlotText::Role::XTick: return "x-tick";
    case PlotText::Role::YTick: return "y-tick";
    case PlotText::Role::Legend: return "legend";
    case PlotText::Role::LineLabel: return "line-label";
    case PlotText::Role::PointLabel: return "point-label";
    }
    return "text";
}

}  // namespace

std::string plotSvg(const PlotLayout& layout) {
    std::ostringstream os;
    os << "<?xml version=\"1.0\" encoding=\"UTF-8\" standalone=\"no\"?>\n"
       << "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"";
    // With a resolution the SVG has the physical size; its coordinates stay the PNG's pixels.
    if (layout.dpi > 0.0)
        // (four decimals: 640 px at 96 dpi is 6.6667 in, within 0.005 px)
        os << number(layout.width / layout.dpi, 4) << "in\" height=\"" << number(layout.height / layout.dpi, 4) << "in";
    else
        os << layout.width << "\" height=\"" << layout.height;
    os << "\" viewBox=\"0 0 " << layout.width << ' ' << layout.height << "\">\n";
    for (const PlotText& t : layout.texts)
        if (t.role == PlotText::Role::Title) os << "<title>" << escapeXml(t.text) << "</title>\n";
    if (layout.background.a != 0)
        os << "<rect x=\"0\" y=\"0\" width=\"" << layout.width << "\" height=\"" << layout.height << "\""
           << paint("fill", layout.background) << "/>\n";
    // The renderer's order: discs, segments, polylines, labels.
    for (const PlotMarker& m : layout.markers)
        os << "<circle class=\"marker\" cx=\"" << number(m.centre.x) << "\" cy=\"" << number(m.centre.y) << "\" r=\""
           << number(m.radius) << "\"" << paint("fill", m.colour) << "/>\n";
    for (int pass = 0; pass < 2; ++pass) {
        for (const PlotStroke& s : layout.strokes) {
            const bool butt = s.cap == LineCap::Butt && s.dash == Dash::Solid;
            if (butt != (pass == 0) || s.points.empty()) continue;
            std::ostringstream style;
            style << paint("stroke", s.colour) << " stroke-width=\"" << number(s.width) << "\" stroke-linecap=\""
                  << (butt ? "butt" : "round") << "\"";
            std::vector<double> pattern = dashPattern(s.dash, s.width);
            // A dot as a 0.01 px dash (taken from the gap after it): cairo (librsvg) drops
            // zero-length dashes except at the start of the pattern.
            for (std::size_t k = 0; k + 1 < pattern.size(); ++k)
                if (pattern[k] == 0.0) pattern[k] = 0.01, pattern[k + 1] -= 0.01;
            if (!pattern.empty()) {
                style << " stroke-dasharray=\"";
                for (std::size_t k = 0; k < pattern.size(); ++k) style << (k ? " " : "") << number(pattern[k]);
                style << "\"";
            }
            if (s.points.size() == 2 && s.role != PlotStroke::Role::Series) {
                os << "<line class=\"" << roleName(s.role) << "\" x1=\"" << number(s.points[0].x) << "\" y1=\""
                   << number(s.points[0].y) << "\" x2=\"" << number(s.points[1].x) << "\" y2=\""
                   << number(s.points[1].y) << "\"" << style.str() << "/>\n";
                continue;
            }
            os << "<polyline class=\"" << roleName(s.role) << "\" points=\"";
            for (std::size_t k = 0; k < s.points.size(); ++k)
                os << (k ? " " : "") << number(s.points[k].x) << ',' << number(s.points[k].y);
            if (s.points.size() == 1) os << ' ' << number(s.points[0].x) << ',' << number(s.points[0].y);  // a dot
            os << "\" fill=\"none\"" << style.str() << " stroke-linejoin=\"round\"/>\n";
        }
    }
    for (const PlotText& t : layout.texts) {
        // The renderer's placement: the anchor picks the box's top, the baseline is the top plus
        // the ascender on a whole pixel; horizontally SVG's text-anchor does the same.
        const double h = textHeight(t.size);
        double boxTop = t.at.y;
        const char* anchor = "start";
        switch (t.anchor) {
        case Anchor::TopLeft: break;
        case Anchor::TopCentre: anchor = "middle"; break;
        case Anchor::TopRight: anchor = "end"; break;
        case Anchor::CentreLeft: boxTop -= 0.5 * h; break;
        case Anchor::Centre: anchor = "middle", boxTop -= 0.5 * h; break;
        case Anchor::CentreRight: anchor = "end", boxTop -= 0.5 * h; break;
        case Anchor::BottomLeft: boxTop -= h; break;
        case Anchor::BottomCentre: anchor = "middle", boxTop -= h; break;
        case Anchor::BottomRight: anchor = "end", boxTop -= h; break;
        }
        const double baseline = double(std::lround(boxTop + ascenderPx(t.size)));
        os << "<text class=\"" << roleName(t.role) << "\" x=\"" << number(t.at.x) << "\" y=\"" << number(baseline)
           << "\" font-family=\"DejaVu Sans, sans-serif\" font-size=\"" << t.size << "\" text-anchor=\"" << anchor
           << "\"" << paint("fill", t.colour) << ">";
        // Sub- and superscripts as <tspan>s with their own size, each shifted from the baseline
        // and back (dy is relative to the last glyph).
        int shift = 0;
        for (const TextRun& run : textRuns(t.text)) {
            const int wanted = scriptShiftPixels(t.size, run.script);
            if (run.script == 0 && wanted == shift) {
                os << escapeXml(run.text);
                continue;
            }
            os << "<tspan dy=\"" << (wanted - shift) << "\"";
            if (run.script) os << " font-size=\"" << scriptPixelSize(t.size) << "\"";
            os << ">" << escapeXml(run.text) << "</tspan>";
            shift = wanted;
        }
        os << "</text>\n";
    }
    os << "</svg>\n";
    return os.str();
}

std::string plotSvg(const PlotSpec& spec) { return plotSvg(layoutPlot(spec)); }

void writePlotSvg(const std::string& path, const PlotSpec& spec) {
    const std::string svg = plotSvg(spec);
    static std::atomic<unsigned> counter{0};
    const std::string temporary =
        path + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter.fetch_add(1));
    std::FILE* file = std::fopen(temporary.c_str(), "wb");
    if (!file) {
        const int e = errno;
        throw std::runtime_error("SVG '" + path + "': cannot create '" + temporary + "': " + std::strerror(e));
    }
    int error = 0;
    if (std::fwrite(svg.data(), 1, svg.size(), file) != svg.size()) error = errno ? errno : EIO;
    if (!error && std::fflush(file) != 0) error = errno ? errno : EIO;
    if (std::fclose(file) != 0 && !error) error = errno ? errno : EIO;
    if (!error && std::rename(temporary.c_str(), path.c_str()) != 0) error = errno ? errno : EIO;
    if (error) {
        std::remove(temporary.c_str());
        throw std::runtime_error("SVG '" + path + "': " + std::strerror(error));
    }
}
}  // namespace grainreel::render
