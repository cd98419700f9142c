#pragma once
/// PNG files through libpng.

#include "render/Image.hpp"

#include <string>

namespace grainreel::render {

struct PngOptions {
    int compressionLevel = 2;  ///< zlib level 0-9; default fast (measured: docs/tradeoffs.md later)
    bool filters = false;      ///< false: filter "none" (fastest); true: libpng's adaptive filters
    double dpi = 0.0;          ///< > 0: written as the image's resolution (pHYs), for print
};

/// Writes image to path under a temporary name, renamed when complete. Throws std::runtime_error
/// naming the file and the reason (e.g. "No space left on device").
void writePng(const std::string& path, const Image& image, const PngOptions& options = {});

/// Reads an 8-bit RGB or RGBA PNG (grey and palette are expanded). Throws std::runtime_error.
Image readPng(const std::string& path);

}  // namespace grainreel::render
