// Line plots as PDF through cairo: the PlotLayout that makes the PNG and the SVG, drawn in its
// pixel coordinates on a page of the plot's physical size (Plot.hpp, writePlotPdf).

#include "render/Plot.hpp"
#include "render/PlotDetail.hpp"

#include <cairo-pdf.h>
#include <cairo.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <unistd.h>

namespace grainreel::render {
namespace {

void setColour(cairo_t* cr, Rgba c) { cairo_set_source_rgba(cr, c.r / 255.0, c.g / 255.0, c.b / 255.0, c.a / 255.0); }

/// The renderer's baseline of a text box's top (PlotLayout.cpp places texts so): the top plus
/// the ascender, on a whole pixel.
double baselineOf(double top, int px) { return double(std::lround(top + plotdetail::ascenderPx(px))); }

}  // namespace

void writePlotPdf(const std::string& path, const PlotLayout& layout) {
    const double pointsPerPixel = 72.0 / (layout.dpi > 0.0 ? layout.dpi : 96.0);
    const std::string temporary = path + ".tmp" + std::to_string(::getpid());
    cairo_surface_t* surface =
        cairo_pdf_surface_create(temporary.c_str(), layout.width * pointsPerPixel, layout.height * pointsPerPixel);
    if (cairo_surface_status(surface) != CAIRO_STATUS_SUCCESS) {
        const std::string why = cairo_status_to_string(cairo_surface_status(surface));
        cairo_surface_destroy(surface);
        throw std::runtime_error("PDF '" + path + "': " + why);
    }
    cairo_t* cr = cairo_create(surface);
    cairo_scale(cr, pointsPerPixel, pointsPerPixel);  // from here on, the layout's pixels

    if (layout.background.a != 0) {
        setColour(cr, layout.background);
        cairo_rectangle(cr, 0, 0, layout.width, layout.height);
        cairo_fill(cr);
    }
    // The renderer's order: markers, strokes, texts.
    for (const PlotMarker& m : layout.markers) {
        setColour(cr, m.colour);
        cairo_arc(cr, m.centre.x, m.centre.y, m.radius, 0.0, 2.0 * M_PI);
        cairo_fill(cr);
    }
    for (const PlotStroke& s : layout.strokes) {
        if (s.points.empty()) continue;
        setColour(cr, s.colour);
        cairo_set_line_width(cr, s.width);
        cairo_set_line_cap(cr, s.cap == LineCap::Butt ? CAIRO_LINE_CAP_BUTT : CAIRO_LINE_CAP_ROUND);
        cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
        const std::vector<double> pattern = dashPattern(s.dash, s.width);
        cairo_set_dash(cr, pattern.empty() ? nullptr : pattern.data(), int(pattern.size()), 0.0);
        bool pen = false;
        for (const Point& p : s.points) {
            if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
                pen = false;
                continue;
            }
            if (pen)
                cairo_line_to(cr, p.x, p.y);
            else
                cairo_move_to(cr, p.x, p.y), pen = true;
        }
        if (s.points.size() == 1) cairo_line_to(cr, s.points[0].x, s.points[0].y);  // a dot
        cairo_stroke(cr);
    }
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    for (const PlotText& t : layout.texts) {
        // Placed by the layout's own measures, so that the PDF matches the PNG and the SVG.
        const PixelBox box = textBox(t.text, t.at, t.size, t.anchor);
        const double baseline = baselineOf(box.top, t.size);
        double x = box.left;
        setColour(cr, t.colour);
        for (const TextRun& run : textRuns(t.text)) {
            const int px = run.script ? scriptPixelSize(t.size) : t.size;
            cairo_set_font_size(cr, px);
            cairo_move_to(cr, x, baseline + scriptShiftPixels(t.size, run.script));
            cairo_show_text(cr, run.text.c_str());
            x += textWidth(run.text, px);
        }
    }
    cairo_destroy(cr);
    cairo_surface_finish(surface);
    const cairo_status_t status = cairo_surface_status(surface);
    cairo_surface_destroy(surface);
    if (status != CAIRO_STATUS_SUCCESS) {
        std::remove(temporary.c_str());
        throw std::runtime_error("PDF '" + path + "': " + cairo_status_to_string(status));
    }
    std::error_code ec;
    std::filesystem::rename(temporary, path, ec);
    if (ec) {
        std::remove(temporary.c_str());
        throw std::runtime_error("PDF '" + path + "': " + ec.message());
    }
}

void writePlotPdf(const std::string& path, const PlotSpec& spec) { writePlotPdf(path, layoutPlot(spec)); }

}  // namespace grainreel::render
