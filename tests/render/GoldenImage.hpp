#pragma once
// Golden-image comparison shared by the render tests (RendererTest.cpp, PlotTest.cpp): the
// tolerances, the reference files in tests/golden/ and GRAINREEL_UPDATE_GOLDENS=1 to rewrite
// them (tests/golden/README.md).

#include "render/Image.hpp"
#include "render/ImageCompare.hpp"
#include "render/Png.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>
#include <string>

namespace grainreel::render::golden {

/// How far a rendering may stray from its reference.
struct Tolerance {
    int maxDiff;      ///< largest per-pixel difference (0-255)
    double meanDiff;  ///< mean per-pixel difference over the frame (0-255)
};

// Why these numbers. The references are made here with llvmpipe (OSMesa); another driver (a
// GPU through EGL, another Mesa) computes the same analytic coverage clamp(0.5 - d, 0, 1) in
// its own float arithmetic, blends in 8 bits with its own rounding (+-1 per layer) and may place
// an AA edge a little differently:
//  - maxDiff 24: a pixel on an anti-aliased edge may move by 24/255 = ~0.1 px of edge position,
//    about what differing float precision and rounding can do; a real error (a disc in the wrong
//    place, a wrong colour, a missing arrow head) changes some pixel by far more than 24.
//  - meanDiff 0.5: the whole frame may drift by half a grey level on average (e.g. every edge
//    pixel off by a few levels), while a missing or displaced shape moves the mean much more:
//    one missing 10 px disc in a 160x120 frame adds ~4 to it, a wrong background 255.
// Text is rasterised on the CPU by FreeType and placed on whole pixels, so it agrees exactly
// across GL drivers; a different FreeType or DejaVu version changes glyph pixels outright and
// needs the references regenerated (tests/golden/README.md).
inline constexpr Tolerance kShapes{24, 0.5};
// MSAA adds the driver's sample positions and resolve filter (the standard 4x pattern on
// llvmpipe and GPUs alike); the analytic edges dominate, so the same bounds hold.
inline constexpr Tolerance kMsaa{24, 0.5};

inline bool updatingGoldens() {
    const char* v = std::getenv("GRAINREEL_UPDATE_GOLDENS");
    return v && std::string(v) == "1";
}

inline std::filesystem::path goldenPath(const std::string& name) {
    return std::filesystem::path(GRAINREEL_SOURCE_DIR) / "tests" / "golden" / (name + ".png");
}

/// Compares with tests/golden/<name>.png, or writes it when GRAINREEL_UPDATE_GOLDENS=1. On a
/// mismatch writes <name>-actual.png and <name>-diff.png under GRAINREEL_GOLDEN_FAILURE_DIR.
inline void expectMatchesGolden(const Image& actual, const std::string& name, Tolerance tolerance) {
    const std::filesystem::path reference = goldenPath(name);
    if (updatingGoldens()) {
        std::filesystem::create_directories(reference.parent_path());
        writePng(reference.string(), actual, {9, true});  // small files in the repository
        std::cout << "[golden] wrote " << reference.string() << '\n';
        return;
    }
    Image expected;
    try {
        expected = readPng(reference.string());
    } catch (const std::exception& e) {
        FAIL() << e.what() << "\n(make the references with GRAINREEL_UPDATE_GOLDENS=1, see tests/golden/README.md)";
    }
    const ImageDifference d = compareImages(actual, expected);
    const bool ok = d.sameSize && d.maxDiff <= tolerance.maxDiff && d.meanDiff <= tolerance.meanDiff;
    if (ok) return;
    const std::filesystem::path dir(GRAINREEL_GOLDEN_FAILURE_DIR);
    std::filesystem::create_directories(dir);
    const std::string actualPath = (dir / (name + "-actual.png")).string();
    const std::string diffPath = (dir / (name + "-diff.png")).string();
    writePng(actualPath, actual);
    writePng(diffPath, differenceImage(actual, expected));
    ADD_FAILURE() << "golden image " << name << " differs: sameSize " << d.sameSize << ", maxDiff " << d.maxDiff
                  << " (allowed " << tolerance.maxDiff << "), meanDiff " << d.meanDiff << " (allowed "
                  << tolerance.meanDiff << "), " << d.differingPixels << " pixels differ\n"
                  << "  reference: " << reference.string() << "\n  actual:    " << actualPath
                  << "\n  diff:      " << diffPath;
}

}  // namespace grainreel::render::golden
