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

/// Squared error of two images for PSNR, over R, G and B (alpha is left out: pictures are
/// opaque, and a movie has no alpha to compare).
struct PixelError {
    double sumSquared = 0.0;  ///< sum over pixels and the three channels of (a - b)^2
    long long samples = 0;    ///< pixels x 3
    int maxDiff = 0;          ///< largest absolute difference of one channel, 0-255
    double meanSquared() const { return samples ? sumSquared / double(samples) : 0.0; }
    PixelError& operator+=(const PixelError& o);
};

/// Throws std::invalid_argument (giving both sizes) when the sizes differ.
PixelError pixelError(const Image& a, const Image& b);

/// Peak signal-to-noise ratio of an 8-bit picture, 10 log10(255^2 / MSE) in dB; +inf for MSE 0
/// (identical pictures).
double psnr(double meanSquaredError);

/// The top-left width x height of an image (a decoded movie is padded to even sizes).
/// Throws std::invalid_argument when that is larger than the image.
Image cropImage(const Image& image, int width, int height);

/// The rectangle of an image from (left, top), width x height. Throws std::invalid_argument
/// when it does not lie inside the image.
Image cropImage(const Image& image, int left, int top, int width, int height);

/// The image resampled to width x height by area averaging: each output pixel is the mean of
/// the input over its footprint, partly covered input pixels weighted by the part covered (a
/// box filter; exact for integer factors, e.g. 2x2 blocks averaged). For comparing a picture
/// with one rendered at another resolution, on the smaller of the two grids.
Image resampleArea(const Image& image, int width, int height);

}  // namespace grainreel::render
