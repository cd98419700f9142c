// Images without golden references: the comparator, PNG files, colour maps and the
// world-to-pixel transform. (One comparator test renders through GL.)
#include "common/TempDir.hpp"
#include "render/ColorMap.hpp"
#include "render/ImageCompare.hpp"
#include "render/Png.hpp"
#include "render/Renderer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <unistd.h>

namespace grainreel::render {
namespace {

namespace fs = std::filesystem;

using grainreel::test::TempDir;

/// A hard-edged (binary) black disc on white: pixels whose centre lies within r of (cx, cy).
void stampDisc(Image& image, double cx, double cy, double r) {
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
            if (std::hypot(x + 0.5 - cx, y + 0.5 - cy) <= r) image.set(x, y, {0, 0, 0, 255});
}

// ------------------------------------------------------------------------ comparator

TEST(ImageCompareTest, IdenticalImagesDoNotDiffer) {
    Image a(8, 5, {1, 2, 3, 4});
    const ImageDifference d = compareImages(a, a);
    EXPECT_TRUE(d.sameSize);
    EXPECT_EQ(d.maxDiff, 0);
    EXPECT_EQ(d.meanDiff, 0.0);
    EXPECT_EQ(d.differingPixels, 0);
}

TEST(ImageCompareTest, ADiscShiftedByOnePixel) {
    // A binary disc of radius 4 centred on pixel (10, 10), then on pixel (11, 10). Each of the
    // 9 rows it spans (dy = -4..4) is one run of pixels, shifted by one: exactly 2 pixels per row
    // differ (the run's first pixel loses ink, the one past its end gains it), each black vs
    // white, i.e. 255 in R, G and B (alpha equal).
    Image a(32, 32, {255, 255, 255, 255}), b = a;
    stampDisc(a, 10.5, 10.5, 4.0);
    stampDisc(b, 11.5, 10.5, 4.0);
    const ImageDifference d = compareImages(a, b);
    EXPECT_TRUE(d.sameSize);
    EXPECT_EQ(d.maxDiff, 255);
    EXPECT_EQ(d.differingPixels, 18);
    EXPECT_DOUBLE_EQ(d.meanDiff, 18.0 * 255.0 / (32.0 * 32.0));  // 4.482421875
    EXPECT_EQ(compareImages(b, a).differingPixels, 18) << "symmetric";
}

TEST(ImageCompareTest, ARenderedDiscShiftedByOnePixel) {
    // The renderer's disc (r = 6 px, analytic AA) centred on pixel edges x = 20 and 21, on the
    // centre row of pixels y = 16. On that row pixel 14 (centre 14.5) is 5.5 px from the first
    // centre (fully inside, coverage clamp(0.5 + 0.5) = 1) and 6.5 px from the second (outside,
    // coverage 0): difference 255. Only pixels near either edge can differ: fewer than the
    // pixels within 1.5 px of either circle, 2 x 2 pi r x 3 = 226.
    Renderer renderer;
    auto render = [&](double cx) {
        Frame f;
        f.width = 40;
        f.height = 32;
        f.view = {0.0, 0.0, 40.0, 32.0};
        f.discs.push_back({{cx, 32.0 - 16.5}, 6.0, {0, 0, 0, 255}});
        return renderer.render(f);
    };
    const ImageDifference d = compareImages(render(20.0), render(21.0));
    EXPECT_TRUE(d.sameSize);
    EXPECT_GE(d.maxDiff, 250);
    EXPECT_GT(d.differingPixels, 2 * 12) << "at least the 12 rows the disc spans, twice";
    EXPECT_LT(d.differingPixels, 226);
    EXPECT_GT(d.meanDiff, 0.0);
    EXPECT_LT(d.meanDiff, 255.0 * 226 / (40 * 32));
}

TEST(ImageCompareTest, DifferentSizesDifferEverywhere) {
    const ImageDifference d = compareImages(Image(4, 3), Image(3, 4));
    EXPECT_FALSE(d.sameSize);
    EXPECT_EQ(d.maxDiff, 255);
    EXPECT_EQ(d.differingPixels, 12);
}

TEST(ImageCompareTest, TheLargestChannelCounts) {
    Image a(2, 1, {100, 100, 100, 255}), b = a;
    b.set(1, 0, {103, 90, 100, 250});  // differences 3, 10, 0, 5: the pixel differs by 10
    const ImageDifference d = compareImages(a, b);
    EXPECT_EQ(d.maxDiff, 10);
    EXPECT_EQ(d.differingPixels, 1);
    EXPECT_DOUBLE_EQ(d.meanDiff, 5.0);
}

TEST(ImageCompareTest, DifferenceImageMarksDifferingPixelsRed) {
    Image a(3, 1, {0, 0, 0, 255}), b = a;
    b.set(1, 0, {255, 255, 255, 255});
    b.set(2, 0, {1, 0, 0, 255});
    const Image d = differenceImage(a, b);
    ASSERT_EQ(d.width, 3);
    const Rgba same = d.at(0, 0), big = d.at(1, 0), small = d.at(2, 0);
    EXPECT_EQ(same.r, same.g) << "unchanged pixels are grey";
    EXPECT_EQ(same.g, same.b);
    EXPECT_EQ(big, (Rgba{255, 0, 0, 255}));
    EXPECT_EQ(small.g, 0);
    EXPECT_LT(small.r, big.r) << "intensity by size";
    EXPECT_GE(small.r, 80) << "still visible";
    EXPECT_NE(small, same);
}

// ------------------------------------------------------------------------------- PNG

Image testPattern(int w, int h, bool opaque) {
    Image image(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            image.set(x, y,
                      {std::uint8_t(x * 37 + y), std::uint8_t(y * 91 + 3 * x), std::uint8_t((x ^ y) * 13),
                       opaque ? std::uint8_t(255) : std::uint8_t(x * 7 + y * 11)});
    return image;
}

TEST(ImageCompareTest, PsnrOfAKnownError) {
    // Every R, G, B sample off by 5: MSE 25, PSNR = 10 log10(255^2 / 25) = 34.15 dB.
    Image a(8, 4, Rgba{100, 100, 100, 255}), b(8, 4, Rgba{105, 95, 105, 0});
    const PixelError e = pixelError(a, b);
    EXPECT_EQ(e.samples, 8 * 4 * 3);
    EXPECT_DOUBLE_EQ(e.meanSquared(), 25.0);
    EXPECT_EQ(e.maxDiff, 5);  // alpha is not compared
    EXPECT_NEAR(psnr(e.meanSquared()), 34.1514, 1e-4);
    EXPECT_TRUE(std::isinf(psnr(pixelError(a, a).meanSquared())));
    EXPECT_THROW(pixelError(a, Image(4, 8)), std::invalid_argument);
}

TEST(ImageCompareTest, AreaResamplingAveragesBlocksAndCoversFractions) {
    // 4x2 -> 2x1: each output pixel the mean of a 2x2 block.
    Image a(4, 2, Rgba{0, 0, 0, 255});
    a.set(0, 0, Rgba{200, 0, 0, 255});
    a.set(1, 1, Rgba{100, 0, 0, 255});
    a.set(3, 0, Rgba{0, 40, 0, 255});
    const Image half = resampleArea(a, 2, 1);
    EXPECT_EQ(half.at(0, 0), (Rgba{75, 0, 0, 255}));
    EXPECT_EQ(half.at(1, 0), (Rgba{0, 10, 0, 255}));
    // 3 -> 2 along x: output 0 covers input 0 and half of 1.
    Image row(3, 1, Rgba{0, 0, 0, 255});
    row.set(0, 0, Rgba{90, 0, 0, 255});
    row.set(1, 0, Rgba{30, 0, 0, 255});
    row.set(2, 0, Rgba{60, 0, 0, 255});
    const Image two = resampleArea(row, 2, 1);
    EXPECT_EQ(two.at(0, 0).r, 70);  // (90 + 0.5 * 30) / 1.5
    EXPECT_EQ(two.at(1, 0).r, 50);  // (0.5 * 30 + 60) / 1.5
    // A uniform image stays uniform; the same size is a copy.
    const Image grey(7, 5, Rgba{33, 66, 99, 255});
    EXPECT_EQ(compareImages(resampleArea(grey, 3, 2), Image(3, 2, Rgba{33, 66, 99, 255})).maxDiff, 0);
    EXPECT_EQ(compareImages(resampleArea(a, 4, 2), a).maxDiff, 0);
    EXPECT_EQ(compareImages(cropImage(a, 2, 1), resampleArea(a, 4, 2)).sameSize, false);
    EXPECT_EQ(cropImage(a, 2, 1).at(1, 0), (Rgba{0, 0, 0, 255}));
    EXPECT_THROW(cropImage(a, 5, 1), std::invalid_argument);
}

TEST(PngTest, RoundTripIsBitExact) {
    TempDir dir;
    int n = 0;
    for (const bool opaque : {true, false}) {
        for (const auto& [w, h] : {std::pair{1, 1}, {13, 7}, {256, 3}, {5, 130}}) {
            for (const PngOptions options : {PngOptions{}, PngOptions{0, false}, PngOptions{9, true}}) {
                const Image image = testPattern(w, h, opaque);
                std::string name = std::to_string(n++);  // (not "p" + ...: GCC 12 -Wrestrict false positive)
                name += ".png";
                const std::string path = (dir / name).string();
                writePng(path, image, options);
                const Image back = readPng(path);
                ASSERT_EQ(back.width, w);
                ASSERT_EQ(back.height, h);
                EXPECT_EQ(back.pixels, image.pixels) << path << " opaque " << opaque;
            }
        }
    }
}

TEST(PngTest, OpaqueImagesAreWrittenWithoutAlpha) {
    TempDir dir;
    const std::string rgb = (dir / "rgb.png").string(), rgba = (dir / "rgba.png").string();
    writePng(rgb, testPattern(64, 64, true), {0, false});
    writePng(rgba, testPattern(64, 64, false), {0, false});
    // Level 0 stores the rows: 3 bytes per pixel against 4.
    EXPECT_LT(fs::file_size(rgb), fs::file_size(rgba) * 0.8);
}

TEST(PngTest, LeavesOnlyTheFinishedFile) {
    TempDir dir;
    const std::string path = (dir / "frame.png").string();
    writePng(path, testPattern(4, 4, true));
    writePng(path, testPattern(6, 2, false));  // replaces it
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"frame.png"});
    EXPECT_EQ(readPng(path).width, 6);
}

TEST(PngTest, UnwritablePathThrowsNamingIt) {
    TempDir dir;
    const std::string missingDir = (dir / "no-such-dir" / "x.png").string();
    try {
        writePng(missingDir, testPattern(2, 2, true));
        FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find(missingDir), std::string::npos) << what;
        EXPECT_NE(what.find("No such file or directory"), std::string::npos) << what;
    }
    // A directory where the file should go: the temporary file is written, the rename fails,
    // and the temporary file is removed again.
    fs::create_directories(dir / "taken.png");
    const std::string taken = (dir / "taken.png").string();
    try {
        writePng(taken, testPattern(2, 2, true));
        FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find(taken), std::string::npos) << what;
        EXPECT_NE(what.find("Is a directory"), std::string::npos) << what;
    }
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"taken.png"}) << "no temporary file left";
}

TEST(PngTest, RejectsBadArguments) {
    TempDir dir;
    const std::string path = (dir / "x.png").string();
    EXPECT_THROW(writePng(path, testPattern(2, 2, true), {10, false}), std::invalid_argument);
    EXPECT_THROW(writePng(path, testPattern(2, 2, true), {-1, false}), std::invalid_argument);
    EXPECT_THROW(writePng(path, Image(), {}), std::invalid_argument);
    EXPECT_TRUE(dir.entries().empty());
}

TEST(PngTest, ReadErrorsNameTheFile) {
    TempDir dir;
    const std::string missing = (dir / "missing.png").string();
    const std::string text = (dir / "text.png").string();
    const std::string truncated = (dir / "truncated.png").string();
    std::ofstream(text) << "not a png at all";
    writePng(truncated, testPattern(40, 40, false), {0, false});
    fs::resize_file(truncated, fs::file_size(truncated) / 2);
    for (const std::string& path : {missing, text, truncated}) {
        try {
            readPng(path);
            ADD_FAILURE() << path << ": no exception";
        } catch (const std::runtime_error& e) {
            EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
        }
    }
}

TEST(PngTest, ReadExpandsGreyPaletteAndSixteenBit) {
    const std::string data = std::string(GRAINREEL_SOURCE_DIR) + "/tests/render/data/";
    // Made by a few lines of Python's zlib (values as written there).
    const Image grey = readPng(data + "grey8-3x2.png");
    ASSERT_EQ(grey.width, 3);
    ASSERT_EQ(grey.height, 2);
    EXPECT_EQ(grey.at(1, 0), (Rgba{128, 128, 128, 255}));
    EXPECT_EQ(grey.at(2, 1), (Rgba{30, 30, 30, 255}));
    const Image palette = readPng(data + "palette2-2x2.png");  // 2-bit indices, tRNS
    EXPECT_EQ(palette.at(0, 0), (Rgba{255, 0, 0, 255}));
    EXPECT_EQ(palette.at(1, 0), (Rgba{0, 255, 0, 100}));
    EXPECT_EQ(palette.at(0, 1), (Rgba{0, 0, 255, 255}));
    const Image wide = readPng(data + "rgb16-2x1.png");  // 16-bit: the high byte is kept
    EXPECT_EQ(wide.at(0, 0), (Rgba{0x12, 0xAB, 0xFF, 255}));
    EXPECT_EQ(wide.at(1, 0), (Rgba{0x00, 0x80, 0x00, 255}));
}

// ------------------------------------------------------------------------- colour maps

TEST(ColorMapTest, GreyscaleEndpointsAndClamping) {
    const ColorMap& m = ColorMap::greyscale();
    EXPECT_EQ(m.at(0.0), (Rgba{0, 0, 0, 255}));
    EXPECT_EQ(m.at(1.0), (Rgba{255, 255, 255, 255}));
    EXPECT_EQ(m.at(-3.0), m.at(0.0));
    EXPECT_EQ(m.at(7.0), m.at(1.0));
    EXPECT_EQ(m.at(std::numeric_limits<double>::quiet_NaN()), m.at(0.0));
    EXPECT_EQ(m.at(0.5), (Rgba{128, 128, 128, 255}));  // 127.5 rounds up
    EXPECT_EQ(m.at(0.2).r, 51);
}

TEST(ColorMapTest, TwoToneSwitchesAtOneHalf) {
    const ColorMap& m = ColorMap::twoTone();
    EXPECT_EQ(m.at(0.0), (Rgba{0, 0, 0, 255}));
    EXPECT_EQ(m.at(0.4999), (Rgba{0, 0, 0, 255}));
    EXPECT_EQ(m.at(0.5), (Rgba{153, 153, 153, 255}));  // grey 0.6
    EXPECT_EQ(m.at(1.0), (Rgba{153, 153, 153, 255}));
    EXPECT_EQ(m.at(2.0), m.at(1.0));
}

TEST(ColorMapTest, ViridisStops) {
    const ColorMap& m = ColorMap::viridis();
    EXPECT_GE(m.stops.size(), 9u);
    EXPECT_EQ(m.at(0.0), (Rgba{0x44, 0x01, 0x54, 255}));
    EXPECT_EQ(m.at(1.0), (Rgba{0xFD, 0xE7, 0x25, 255}));
    EXPECT_EQ(m.at(1.0 / 9.0), (Rgba{0x48, 0x28, 0x78, 255}));
    EXPECT_EQ(m.at(-1.0), m.at(0.0));
    EXPECT_EQ(m.at(1.5), m.at(1.0));
    // Lightness rises monotonically (green channel as a proxy).
    for (int k = 1; k <= 20; ++k) EXPECT_GT(m.at(k / 20.0).g, m.at((k - 1) / 20.0).g);
}

TEST(ColorMapTest, DivergingIsBlueGreyRed) {
    const ColorMap& m = ColorMap::diverging();
    EXPECT_EQ(m.at(0.0), (Rgba{0x3B, 0x4C, 0xC0, 255}));
    EXPECT_EQ(m.at(0.5), (Rgba{0xDD, 0xDD, 0xDD, 255}));
    EXPECT_EQ(m.at(1.0), (Rgba{0xB4, 0x04, 0x26, 255}));
    EXPECT_GT(m.at(0.25).b, m.at(0.25).r);
    EXPECT_GT(m.at(0.75).r, m.at(0.75).b);
}

TEST(ColorMapTest, ByName) {
    for (const char* name : {"greyscale", "two-tone", "viridis", "diverging"})
        EXPECT_EQ(ColorMap::byName(name).name, name);
    EXPECT_EQ(&ColorMap::byName("viridis"), &ColorMap::viridis());
    try {
        ColorMap::byName("jet");
        FAIL() << "no exception";
    } catch (const std::invalid_argument& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("jet"), std::string::npos) << what;
        EXPECT_NE(what.find("two-tone"), std::string::npos) << what;
    }
}

// ----------------------------------------------------------------- pixel <- world

TEST(PixelFromWorldTest, WideViewKeepsAspectAndMargins) {
    Frame f;
    f.width = 200;
    f.height = 100;
    f.margin = 10;
    f.view = {0.0, 0.0, 2.0, 1.0};
    // Inside the margins 180 x 80 px: height limits, scale min(180/2, 80/1) = 80; the view is
    // 160 px wide, centred: 20 px each side.
    const PixelFromWorld t = pixelFromWorld(f);
    EXPECT_DOUBLE_EQ(t.scale, 80.0);
    const Point topLeft = t.apply({0.0, 1.0}), bottomRight = t.apply({2.0, 0.0});
    EXPECT_DOUBLE_EQ(topLeft.x, 20.0);
    EXPECT_DOUBLE_EQ(topLeft.y, 10.0);
    EXPECT_DOUBLE_EQ(bottomRight.x, 180.0);
    EXPECT_DOUBLE_EQ(bottomRight.y, 90.0);
}

TEST(PixelFromWorldTest, TallOffsetViewIsCentred) {
    Frame f;
    f.width = 100;
    f.height = 200;
    f.margin = 5;
    f.view = {3.0, -3.0, 5.0, 3.0};  // 2 x 6: scale min(90/2, 190/6) = 31.666...
    const PixelFromWorld t = pixelFromWorld(f);
    EXPECT_DOUBLE_EQ(t.scale, 190.0 / 6.0);
    const Point centre = t.apply({4.0, 0.0});
    EXPECT_NEAR(centre.x, 50.0, 1e-12);
    EXPECT_NEAR(centre.y, 100.0, 1e-12);
    EXPECT_NEAR(t.apply({4.0, 3.0}).y, 5.0, 1e-12) << "the top margin";
    EXPECT_NEAR(t.apply({4.0, -3.0}).y, 195.0, 1e-12) << "the bottom margin";
    // Aspect: a unit step is as long in x as in y.
    EXPECT_NEAR(t.apply({5.0, 0.0}).x - centre.x, centre.y - t.apply({4.0, 1.0}).y, 1e-12);
}

TEST(PixelFromWorldTest, YUpBecomesYDown) {
    Frame f;
    f.width = 10;
    f.height = 10;
    f.view = {0.0, 0.0, 10.0, 10.0};
    const PixelFromWorld t = pixelFromWorld(f);
    EXPECT_DOUBLE_EQ(t.apply({2.0, 9.0}).y, 1.0);
    EXPECT_DOUBLE_EQ(t.apply({2.0, 9.0}).x, 2.0);
    EXPECT_DOUBLE_EQ(t.offsetY, 10.0);
}

}  // namespace
}  // namespace grainreel::render
