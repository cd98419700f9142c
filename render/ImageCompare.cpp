#include "render/ImageCompare.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace grainreel::render {
namespace {

bool consistent(const Image& image) {
    return image.width >= 0 && image.height >= 0 &&
           image.pixels.size() == std::size_t(image.width) * std::size_t(image.height) * 4;
}

int pixelDiff(const std::uint8_t* a, const std::uint8_t* b) {
    int d = 0;
    for (int c = 0; c < 4; ++c) d = std::max(d, std::abs(int(a[c]) - int(b[c])));
    return d;
}

/// Weights of the input pixels covering each output pixel along one axis: output pixel k covers
/// input [k s, (k + 1) s) with s = in / out.
struct Footprint {
    int first = 0;
    std::vector<double> weights;  ///< of input pixels first, first + 1, ...; they sum to 1
};

std::vector<Footprint> footprints(int in, int out) {
    std::vector<Footprint> result(out);
    const double scale = double(in) / double(out);
    for (int k = 0; k < out; ++k) {
        const double lo = k * scale, hi = (k + 1) * scale;
        Footprint& f = result[k];
        f.first = std::min(in - 1, int(std::floor(lo)));
        for (int i = f.first; i < in && i < hi; ++i) {
            const double covered = std::min(hi, double(i + 1)) - std::max(lo, double(i));
            if (covered > 0.0) f.weights.push_back(covered / scale);
        }
        if (f.weights.empty()) f.weights.push_back(1.0);
    }
    return result;
}

std::string sizeText(const Image& image) { return std::to_string(image.width) + "x" + std::to_string(image.height); }

}  // namespace

PixelError& PixelError::operator+=(const PixelError& o) {
    sumSquared += o.sumSquared;
    samples += o.samples;
    maxDiff = std::max(maxDiff, o.maxDiff);
    return *this;
}

PixelError pixelError(const Image& a, const Image& b) {
    if (a.width != b.width || a.height != b.height || !consistent(a) || !consistent(b))
        throw std::invalid_argument("pixelError: images of different sizes, " + sizeText(a) + " and " + sizeText(b));
    PixelError e;
    const std::size_t n = std::size_t(a.width) * a.height;
    for (std::size_t k = 0; k < n; ++k)
        for (int c = 0; c < 3; ++c) {
            const int d = int(a.pixels[4 * k + c]) - int(b.pixels[4 * k + c]);
            e.sumSquared += double(d * d);
            e.maxDiff = std::max(e.maxDiff, std::abs(d));
        }
    e.samples = 3 * static_cast<long long>(n);
    return e;
}

double psnr(double meanSquaredError) {
    if (meanSquaredError <= 0.0) return std::numeric_limits<double>::infinity();
    return 10.0 * std::log10(255.0 * 255.0 / meanSquaredError);
}

Image cropImage(const Image& image, int width, int height) { return cropImage(image, 0, 0, width, height); }

Image cropImage(const Image& image, int left, int top, int width, int height) {
    if (left < 0 || top < 0 || width < 0 || height < 0 || left + width > image.width || top + height > image.height ||
        !consistent(image))
        throw std::invalid_argument("cropImage: cannot crop " + sizeText(image) + " to " + std::to_string(width) + "x" +
                                    std::to_string(height) + " at (" + std::to_string(left) + ", " +
                                    std::to_string(top) + ")");
    Image out(width, height);
    for (int y = 0; y < height; ++y)
        std::copy_n(&image.pixels[4 * (std::size_t(y + top) * image.width + left)], 4 * std::size_t(width),
                    &out.pixels[4 * std::size_t(y) * width]);
    return out;
}

Image resampleArea(const Image& image, int width, int height) {
    if (width <= 0 || height <= 0 || !consistent(image) || image.width == 0 || image.height == 0)
        throw std::invalid_argument("resampleArea: cannot resample " + sizeText(image) + " to " +
                                    std::to_string(width) + "x" + std::to_string(height));
    if (width == image.width && height == image.height) return image;
    // Separable: rows first (into doubles), then columns.
    const std::vector<Footprint> fx = footprints(image.width, width), fy = footprints(image.height, height);
    std::vector<double> rows(std::size_t(width) * image.height * 4, 0.0);
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < width; ++x)
            for (std::size_t i = 0; i < fx[x].weights.size(); ++i) {
                const std::uint8_t* p = &image.pixels[4 * (std::size_t(y) * image.width + fx[x].first + i)];
                double* q = &rows[4 * (std::size_t(y) * width + x)];
                for (int c = 0; c < 4; ++c) q[c] += fx[x].weights[i] * p[c];
            }
    Image out(width, height);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            double sum[4] = {0.0, 0.0, 0.0, 0.0};
            for (std::size_t i = 0; i < fy[y].weights.size(); ++i) {
                const double* q = &rows[4 * ((fy[y].first + i) * std::size_t(width) + x)];
                for (int c = 0; c < 4; ++c) sum[c] += fy[y].weights[i] * q[c];
            }
            for (int c = 0; c < 4; ++c)
                out.pixels[4 * (std::size_t(y) * width + x) + c] =
                    std::uint8_t(std::clamp(std::lround(sum[c]), 0L, 255L));
        }
    return out;
}

ImageDifference compareImages(const Image& a, const Image& b) {
    ImageDifference result;
    if (a.width != b.width || a.height != b.height || !consistent(a) || !consistent(b)) {
        // Images of different sizes differ everywhere, as much as possible.
        result.sameSize = false;
        result.maxDiff = 255;
        result.meanDiff = 255.0;
        result.differingPixels = std::max(long(a.width) * a.height, long(b.width) * b.height);
        return result;
    }
    const std::size_t n = std::size_t(a.width) * a.height;
    long long sum = 0;
    for (std::size_t k = 0; k < n; ++k) {
        const int d = pixelDiff(&a.pixels[4 * k], &b.pixels[4 * k]);
        if (d == 0) continue;
        sum += d;
        ++result.differingPixels;
        result.maxDiff = std::max(result.maxDiff, d);
    }
    result.meanDiff = n ? double(sum) / double(n) : 0.0;
    return result;
}

Image differenceImage(const Image& a, const Image& b) {
    // Over the union of both sizes; where only one image has pixels, full red.
    const int w = std::max(a.width, b.width), h = std::max(a.height, b.height);
    Image out(w, h, {255, 0, 0, 255});
    const bool aOk = consistent(a), bOk = consistent(b);
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            const bool inA = aOk && x < a.width && y < a.height;
            const bool inB = bOk && x < b.width && y < b.height;
            if (!inA || !inB) continue;
            const std::size_t ka = 4 * (std::size_t(y) * a.width + x), kb = 4 * (std::size_t(y) * b.width + x);
            const int d = pixelDiff(&a.pixels[ka], &b.pixels[kb]);
            if (d == 0) {
                // Unchanged: a's luma, lightened so the red stands out.
                const int luma = (54 * a.pixels[ka] + 183 * a.pixels[ka + 1] + 19 * a.pixels[ka + 2]) / 256;
                const auto grey = std::uint8_t(128 + luma / 2);
                out.set(x, y, {grey, grey, grey, 255});
            } else {
                // Differing: red, from dark (difference 1) to full (255).
                out.set(x, y, {std::uint8_t(80 + d * 175 / 255), 0, 0, 255});
            }
        }
    }
    return out;
}

}  // namespace grainreel::render
