// Heat map layout: the cells carry the colour map's colours at their values, NaN is grey, the
// colour bar runs from min to max, and bad input is refused.
#include "render/HeatMap.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

using namespace grainreel::render;

namespace {

HeatMapSpec twoByThree() {
    HeatMapSpec spec;
    spec.title = "P(open)";
    spec.columns = {"0", "0.5", "1"};
    spec.rows = {"0.8", "0.98"};
    spec.values = {0.0, 0.5, 1.0, 0.25, std::nan(""), 0.75};
    return spec;
}

std::size_t count(const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
}

}  // namespace

TEST(HeatMap, CellsTakeTheMapsColourAndNaNIsGrey) {
    const HeatMapLayout layout = layoutHeatMap(twoByThree());
    EXPECT_EQ(layout.min, 0.0);
    EXPECT_EQ(layout.max, 1.0);
    ASSERT_GE(layout.cells.size(), 6u);
    EXPECT_EQ(layout.cells[0].fill, ColorMap::viridis().at(0.0));
    EXPECT_EQ(layout.cells[2].fill, ColorMap::viridis().at(1.0));
    EXPECT_EQ(layout.cells[3].fill, ColorMap::viridis().at(0.25));
    EXPECT_EQ(layout.cells[4].fill, (Rgba{200, 200, 200, 255}));
    // The bottom row is drawn below the top row; columns left to right.
    EXPECT_GT(layout.cells[0].top, layout.cells[3].top);
    EXPECT_LT(layout.cells[0].left, layout.cells[1].left);
    // The colour bar follows the cells, from min at the bottom to max at the top.
    const HeatMapCell& barBottom = layout.cells[6];
    const HeatMapCell& barTop = layout.cells.back();
    EXPECT_GT(barBottom.top, barTop.top);
    EXPECT_GT(barBottom.left, layout.cells[2].right);
}

TEST(HeatMap, GivenScaleAndSvgHaveEveryCell) {
    HeatMapSpec spec = twoByThree();
    spec.min = 0.0;
    spec.max = 2.0;
    const HeatMapLayout layout = layoutHeatMap(spec);
    EXPECT_EQ(layout.cells[2].fill, ColorMap::viridis().at(0.5));
    const std::string svg = heatMapSvg(spec);
    EXPECT_EQ(count(svg, "<rect "), 1 + layout.cells.size());  // the background too
    EXPECT_NE(svg.find(">P(open)<"), std::string::npos);
    EXPECT_NE(svg.find(">0.75<"), std::string::npos);
    EXPECT_NE(svg.find(">–<"), std::string::npos);
    const Frame frame = heatMapFrame(spec);
    EXPECT_EQ(frame.segments.size(), layout.cells.size());
    EXPECT_EQ(frame.labels.size(), layout.texts.size());
}

TEST(HeatMap, BadInputIsRefused) {
    HeatMapSpec spec = twoByThree();
    spec.values.pop_back();
    EXPECT_THROW(layoutHeatMap(spec), std::invalid_argument);
    spec = twoByThree();
    spec.columns.clear();
    spec.values.clear();
    EXPECT_THROW(layoutHeatMap(spec), std::invalid_argument);
    spec = twoByThree();
    spec.min = 1.0;
    spec.max = 1.0;
    EXPECT_THROW(layoutHeatMap(spec), std::invalid_argument);
    spec = twoByThree();
    spec.width = 100;
    EXPECT_THROW(layoutHeatMap(spec), std::invalid_argument);
}
