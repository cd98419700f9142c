#pragma once
/// Image comparison for golden tests and `grainreel compare`: the per-pixel difference is the
/// largest absolute difference over the R, G, B, A channels (0-255).

#include "render/Image.hpp"

namespace grainreel::render {

struct ImageDifference {
    bool sameSize = true;
    int maxDiff = 0;           ///< largest per-pixel difference, 0-255
    double meanDiff = 0.0;     ///< mean per-pixel difference, 0-255
    long differingPixels = 0;  ///< pixels with difference > 0
};

/// Images of different sizes: sameSize false, maxDiff 255, meanDiff 255, differingPixels the
/// larger pixel count.
ImageDifference compareImages(const Image& a, const Image& b);

/// A picture of the difference: grey copy of a, differing pixels in red with intensity by size
/// (over the larger size; where only one image has pixels, full red).
Image differenceImage(const Image& a, const Image& b);

} // namespace grainreel::render
