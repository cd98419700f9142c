// Plot raster output: the layout as a Frame for the Renderer, dashes cut into polylines
// (Plot.hpp, plotFrame).

#include "render/Plot.hpp"
#include "render/PlotDetail.hpp"

#include <cmath>
#include <string>
#include <vector>

namespace grainreel::render {

using namespace plotdetail;

namespace {

/// Cuts a stroke's centre line into dashes (each a polyline; a dot is a one-point line).
std::vector<Run> dashes(const Run& points, const std::vector<double>& pattern) {
    if (pattern.empty() || points.size() < 2) return {points};
    std::vector<Run> out;
    std::size_t element = 0;
    double left = pattern[0];
    bool on = true;
    Run current{points[0]};
    for (std::size_t k = 1; k < points.size(); ++k) {
        const Point a = points[k - 1], b = points[k];
        const double length = std::hypot(b.x - a.x, b.y - a.y);
        double position = 0.0;
        while (length - position > left) {
            position += left;
            const Point p = lerp(a, b, position / length);
            if (on) {
                current.push_back(p);
                out.push_back(std::move(current));
                current.clear();
            } else {
                current = {p};
            }
            on = !on;
            element = (element + 1) % pattern.size();
            left = pattern[element];
        }
        left -= length - position;
        if (on) current.push_back(b);
    }
    if (on && !current.empty()) out.push_back(std::move(current));
    return out;
}

}  // namespace

Frame plotFrame(const PlotLayout& layout) {
    Frame f;
    f.width = layout.width;
    f.height = layout.height;
    f.background = layout.background;
    f.view = {0.0, 0.0, double(layout.width), double(layout.height)};  // 1 unit = 1 px
    f.margin = 0;
    const double h = layout.height;
    const auto world = [h](Point p) { return Point{p.x, h - p.y}; };
    for (const PlotMarker& m : layout.markers) f.discs.push_back({world(m.centre), m.radius, m.colour});
    for (const PlotStroke& s : layout.strokes) {
        if (s.cap == LineCap::Butt && s.dash == Dash::Solid) {
            for (std::size_t k = 1; k < s.points.size(); ++k)
                f.segments.push_back(
                    {world(s.points[k - 1]), world(s.points[k]), s.width, s.colour, false, LineCap::Butt});
            continue;
        }
        for (const Run& piece : dashes(s.points, dashPattern(s.dash, s.width))) {
            Polyline p;
            p.width = s.width;
            p.colour = s.colour;
            for (Point q : piece) p.points.push_back(world(q));
            f.polylines.push_back(std::move(p));
        }
    }
    for (const PlotText& t : layout.texts) {
        const std::vector<TextRun> runs = textRuns(t.text);
        if (runs.size() <= 1 && (runs.empty() || runs[0].script == 0)) {
            f.labels.push_back(
                {runs.empty() ? std::string() : runs[0].text, t.at, true, double(t.size), t.colour, t.anchor});
            continue;
        }
        // Sub- and superscripts: one label per run, at a smaller size, on a shifted baseline
        // (the renderer puts a top-left label's baseline at its top plus the ascender).
        const PixelBox box = textBox(t.text, t.at, t.size, t.anchor);
        const long baseline = std::lround(box.top + ascenderPx(t.size));
        double x = box.left;
        for (const TextRun& run : runs) {
            const int px = run.script ? scriptPixelSize(t.size) : t.size;
            const double top = double(baseline + scriptShiftPixels(t.size, run.script) - ascenderPx(px));
            f.labels.push_back({run.text, {x, top}, true, double(px), t.colour, Anchor::TopLeft});
            x += plainWidth(run.text, px);
        }
    }
    return f;
}

Frame plotFrame(const PlotSpec& spec) { return plotFrame(layoutPlot(spec)); }
}  // namespace grainreel::render
