#pragma once
/// An 8-bit RGBA image, rows stored top to bottom (row 0 is the top of the picture).

#include <cstdint>
#include <vector>

namespace grainreel::render {

struct Rgba {
    std::uint8_t r = 0, g = 0, b = 0, a = 255;
    friend bool operator==(const Rgba&, const Rgba&) = default;
};

struct Image {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> pixels;  ///< width * height * 4 bytes, RGBA, top row first

    Image() = default;
    Image(int w, int h, Rgba fill = {}) : width(w), height(h), pixels(std::size_t(w) * h * 4) {
        for (std::size_t k = 0; k < std::size_t(w) * h; ++k) {
            pixels[4 * k] = fill.r;
            pixels[4 * k + 1] = fill.g;
            pixels[4 * k + 2] = fill.b;
            pixels[4 * k + 3] = fill.a;
        }
    }
    Rgba at(int x, int y) const {
        const std::size_t k = 4 * (std::size_t(y) * width + x);
        return {pixels[k], pixels[k + 1], pixels[k + 2], pixels[k + 3]};
    }
    void set(int x, int y, Rgba c) {
        const std::size_t k = 4 * (std::size_t(y) * width + x);
        pixels[k] = c.r;
        pixels[k + 1] = c.g;
        pixels[k + 2] = c.b;
        pixels[k + 3] = c.a;
    }
};

}  // namespace grainreel::render
