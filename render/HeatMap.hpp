#pragma once
/// Heat maps as plain data: a grid of numbers over two lists of category labels (the values of
/// two sweep axes), coloured by a colour map with a colour bar. One pixel layout becomes a Frame
/// for the Renderer (PNG) or SVG text, so the two pictures agree. render/ knows no physics: a
/// cell is a number.

#include "render/ColorMap.hpp"
#include "render/Frame.hpp"

#include <optional>
#include <string>
#include <vector>

namespace grainreel::render {

struct HeatMapSpec {
    std::string title, xLabel, yLabel;
    std::string valueLabel;            ///< written above the colour bar
    std::vector<std::string> columns;  ///< x categories, left to right (>= 1)
    std::vector<std::string> rows;     ///< y categories, bottom to top (>= 1)
    /// rows.size() x columns.size() numbers, the bottom row first; NaN: no data (drawn grey,
    /// labelled "–").
    std::vector<double> values;
    /// The colour scale; unset: the finite values' range (a single value v: [v - 1, v + 1]).
    std::optional<double> min, max;
    int width = 720, height = 540;  ///< pixels, 160 .. 16384
    /// Unset: viridis.
    std::optional<ColorMap> colours;
};

/// A filled rectangle of the layout, in pixels from the top-left corner.
struct HeatMapCell {
    double left = 0.0, top = 0.0, right = 0.0, bottom = 0.0;
    Rgba fill;
};

struct HeatMapText {
    std::string text;
    Point at;  ///< pixels from the top-left corner
    double size = 13.0;
    Anchor anchor = Anchor::TopLeft;
    Rgba colour{0, 0, 0, 255};
};

struct HeatMapLayout {
    int width = 0, height = 0;
    double min = 0.0, max = 1.0;     ///< the colour scale in use
    std::vector<HeatMapCell> cells;  ///< the grid's cells (row by row from the bottom), then the colour bar's steps
    std::vector<HeatMapText> texts;
};

/// Throws std::invalid_argument for empty categories, a values size other than rows x columns,
/// a size out of range or min >= max.
HeatMapLayout layoutHeatMap(const HeatMapSpec& spec);
Frame heatMapFrame(const HeatMapSpec& spec);
std::string heatMapSvg(const HeatMapSpec& spec);

}  // namespace grainreel::render
