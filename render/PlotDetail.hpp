#pragma once
/// What the plot's source files share inside render/ (Plot.hpp is the interface): the text
/// metrics of DejaVu Sans as the renderer sets it, through FreeType (PlotText.cpp), a number for messages
/// (PlotTicks.cpp), and a polyline's unbroken runs.

#include "render/Frame.hpp"

#include <string>
#include <vector>

namespace grainreel::render::plotdetail {

/// The renderer's pixel size for a label size (GlyphAtlas::pixelSize).
int pixelSize(double size);
/// The font's size metrics in whole pixels (FreeType's, rounded outwards): the ascender and the
/// descender below the baseline. Throws std::runtime_error when the font cannot be read.
int ascenderPx(int px);
int descenderPx(int px);
/// Height of a one-line label's box (what the anchors refer to).
double textHeight(int px);
/// Width of plain text (no markup) at a whole pixel size: advances and kerning as the renderer
/// adds them.
double plainWidth(const std::string& text, int px);
/// The largest textWidth of the texts at `size`; 0 for none.
double widestText(const std::vector<std::string>& texts, double size);
/// One line of text both pictures can hold: valid UTF-8, control characters (newlines too)
/// and the XML-forbidden U+FFFE, U+FFFF as spaces / U+FFFD.
std::string sanitizeText(const std::string& text);

/// A number that is not a decade, "%g" with the minus sign U+2212.
std::string plainNumber(double v);

/// An unbroken piece of a polyline, in pixels.
using Run = std::vector<Point>;
inline Point lerp(Point a, Point b, double t) { return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)}; }

}  // namespace grainreel::render::plotdetail
