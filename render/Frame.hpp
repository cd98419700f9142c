#pragma once
/// A picture described as plain data in world units: what to draw, never why. The renderer maps
/// the world rectangle `view` to pixels keeping the aspect ratio (letterboxed), inside margins.
/// render/ knows no physics: a disc is a centre, a radius and a colour.

#include "render/Image.hpp"

#include <string>
#include <vector>

namespace grainreel::render {

struct Point {
    double x = 0.0, y = 0.0;  ///< world units, y up
};

struct Disc {
    Point centre;
    double radius = 0.0;  ///< world units; below half a pixel it fades by area
    Rgba fill;
    Rgba outline{0, 0, 0, 0};   ///< alpha 0: no outline
    double outlineWidth = 0.0;  ///< pixels, a ring inside the edge (the disc keeps its radius)
};

enum class LineCap { Round, Butt };

struct Segment {
    Point from, to;
    double width = 1.0;  ///< pixels
    Rgba colour;
    bool arrowHead = false;        ///< a filled head at `to`: length max(4 width, 6 px)
    LineCap cap = LineCap::Round;  ///< the ends (an arrow's tip is always pointed); round caps
                                   ///< close the corners of walls drawn as segments
};

struct Polyline {  ///< drawn as segments with round caps (round joins)
    std::vector<Point> points;
    double width = 1.0;  ///< pixels
    Rgba colour;
};

enum class Anchor {
    TopLeft,
    TopCentre,
    TopRight,
    CentreLeft,
    Centre,
    CentreRight,
    BottomLeft,
    BottomCentre,
    BottomRight
};

struct Label {
    std::string text;  ///< UTF-8
    Point position;    ///< pixels from the top-left corner of the image when inPixels, else world
    bool inPixels = true;
    double size = 14.0;  ///< pixel height of the font (em)
    Rgba colour{0, 0, 0, 255};
    Anchor anchor = Anchor::TopLeft;
};

struct Rect {
    double left = 0.0, bottom = 0.0, right = 1.0, top = 1.0;  ///< world units
};

struct Frame {
    int width = 640;  ///< pixels
    int height = 480;
    Rgba background{255, 255, 255, 255};
    Rect view;            ///< world rectangle shown
    double margin = 0.0;  ///< pixels kept free around the view on every side (fractions allowed)
    std::vector<Disc> discs;
    std::vector<Segment> segments;    ///< drawn over the discs
    std::vector<Polyline> polylines;  ///< drawn over the segments
    std::vector<Label> labels;        ///< drawn last
};

}  // namespace grainreel::render
