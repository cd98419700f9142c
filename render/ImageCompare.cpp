#include "render/ImageCompare.hpp"

#include <algorithm>
#include <cstdlib>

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

} // namespace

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

} // namespace grainreel::render
