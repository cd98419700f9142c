// Renderer: golden images of small synthetic frames (tests/golden/*.png, see its README.md),
// then properties that need no reference picture (y up, coverage, anchors, backends, errors).
#include "render/ColorMap.hpp"
#include "render/GlContext.hpp"
#include "render/ImageCompare.hpp"
#include "render/Png.hpp"
#include "render/Renderer.hpp"
#include "GoldenImage.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <numbers>
#include <optional>
#include <string>
#include <thread>

namespace grainreel::render {
namespace {

// ------------------------------------------------------------------------ golden images

// Tolerance, kShapes / kMsaa (and why those numbers), expectMatchesGolden: GoldenImage.hpp.
using namespace golden;

Rgba grey(double t) { return ColorMap::greyscale().at(t); }

/// A small deterministic generator (so the frames never depend on the standard library's).
struct Lcg {
    unsigned state;
    double next() {
        state = state * 1664525u + 1013904223u;
        return double(state >> 8) / double(1u << 24);
    }
};

class GoldenTest : public testing::Test {
protected:
    Renderer renderer;  // Auto: OSMesa here
};

TEST_F(GoldenTest, GreyDiscsOfManySizes) {
    Frame f;
    f.width = 168;
    f.height = 128;
    f.margin = 4;
    f.view = {0.0, 0.0, 4.0, 3.0};  // 40 px per world unit
    const double px = 1.0 / 40.0;
    // A row of black discs from 0.2 px to 12 px radius, the smallest sub-pixel.
    const double radii[] = {0.2, 0.35, 0.5, 0.8, 1.5, 3.0, 6.0, 12.0};
    double x = 0.15;
    for (double r : radii) {
        f.discs.push_back({{x, 2.55}, r * px, {0, 0, 0, 255}});
        x += (2.0 * r + 6.0) * px;
    }
    // Greys from the greyscale map, at fractional pixel positions, two touching.
    for (int k = 0; k < 6; ++k)
        f.discs.push_back({{0.4 + 0.62 * k + 0.013 * k, 1.55}, 0.27, grey(0.15 * k), {0, 0, 0, 255}, 1.0});
    f.discs.push_back({{0.9, 0.5}, 0.4, grey(0.6)});
    f.discs.push_back({{1.7, 0.5}, 0.4, grey(0.3)});
    // A translucent disc over an opaque one, and a thick outline.
    f.discs.push_back({{2.7, 0.55}, 0.4, grey(0.2)});
    f.discs.push_back({{3.05, 0.45}, 0.35, {120, 120, 120, 128}, {0, 0, 0, 255}, 3.0});
    expectMatchesGolden(renderer.render(f), "discs-grey", kShapes);
}

TEST_F(GoldenTest, TwoToneViridisAndDivergingDiscs) {
    Frame f;
    f.width = 200;
    f.height = 100;
    f.view = {0.0, 0.0, 10.0, 5.0};  // 20 px per unit
    f.background = {250, 250, 245, 255};
    for (int k = 0; k < 10; ++k) {
        const double t = k / 9.0;
        // Two-tone: black below 0.5, grey 0.6 above (as in the paper's Fig. 7a).
        f.discs.push_back({{0.5 + k, 4.2}, 0.45, ColorMap::twoTone().at(t)});
        f.discs.push_back({{0.5 + k, 2.5}, 0.3 + 0.02 * k, ColorMap::viridis().at(t)});
        f.discs.push_back({{0.5 + k, 0.8}, 0.45, ColorMap::diverging().at(t), {40, 40, 40, 255}, 1.0});
    }
    expectMatchesGolden(renderer.render(f), "discs-colour-maps", kShapes);
}

/// Eight velocity changes (arrows) around a disc, widths 1-3 px, plus plain segments.
Frame arrowsFrame() {
    Frame f;
    f.width = 160;
    f.height = 160;
    f.margin = 8;
    f.view = {-1.0, -1.0, 1.0, 1.0};  // 72 px per unit
    f.discs.push_back({{0.0, 0.0}, 0.12, grey(0.6), {0, 0, 0, 255}, 1.0});
    const double widths[] = {1.0, 1.5, 2.0, 3.0};
    for (int k = 0; k < 8; ++k) {
        const double a = k * std::numbers::pi / 4.0;
        const double inner = 0.17, outer = 0.45 + 0.05 * k;
        Segment s;
        s.from = {inner * std::cos(a), inner * std::sin(a)};
        s.to = {outer * std::cos(a), outer * std::sin(a)};
        s.width = widths[k % 4];
        s.colour = k % 2 ? Rgba{200, 30, 30, 255} : Rgba{30, 30, 200, 255};
        s.arrowHead = true;
        f.segments.push_back(s);
    }
    // Along the bottom: butt and round caps, a thin (0.5 px) and a translucent thick line.
    f.segments.push_back({{-0.9, -0.75}, {-0.3, -0.75}, 6.0, {0, 0, 0, 255}, false, LineCap::Butt});
    f.segments.push_back({{0.3, -0.75}, {0.9, -0.75}, 6.0, {0, 0, 0, 255}, false, LineCap::Round});
    f.segments.push_back({{-0.9, -0.9}, {0.9, -0.82}, 0.5, {0, 0, 0, 255}});
    f.segments.push_back({{-0.9, 0.9}, {0.9, 0.6}, 8.0, {0, 150, 0, 128}});
    return f;
}

TEST_F(GoldenTest, SegmentsAndArrows) {
    expectMatchesGolden(renderer.render(arrowsFrame()), "segments-arrows", kShapes);
}

TEST_F(GoldenTest, PolylineAndContainerWalls) {
    Frame f;
    f.width = 200;
    f.height = 120;
    f.margin = 6;
    f.view = {0.0, 0.0, 2.0, 1.0};  // 108 px per unit, letterboxed horizontally
    // A container: left wall, bottom, right wall (round caps close the corners).
    const Rgba wall{60, 60, 60, 255};
    f.segments.push_back({{0.05, 0.95}, {0.05, 0.05}, 3.0, wall});
    f.segments.push_back({{0.05, 0.05}, {1.95, 0.05}, 3.0, wall});
    f.segments.push_back({{1.95, 0.05}, {1.95, 0.95}, 3.0, wall});
    // Discs resting on the bottom.
    for (int k = 0; k < 9; ++k)
        f.discs.push_back({{0.15 + 0.2 * k, 0.15}, 0.09, ColorMap::twoTone().at(k % 3 == 0 ? 1.0 : 0.0)});
    // A damped oscillation as a polyline, drawn over the walls.
    Polyline p;
    p.width = 1.5;
    p.colour = {200, 40, 40, 255};
    for (int k = 0; k <= 60; ++k) {
        const double x = 0.1 + 1.8 * k / 60.0;
        p.points.push_back({x, 0.6 + 0.3 * std::exp(-1.2 * x) * std::cos(9.0 * x)});
    }
    f.polylines.push_back(p);
    expectMatchesGolden(renderer.render(f), "polyline-walls", kShapes);
}

/// A cross of two short segments at pixel position (x, y), to show a label's anchor.
void addMarker(Frame& f, double x, double y, const PixelFromWorld& t) {
    auto world = [&](double px, double py) { return Point{(px - t.offsetX) / t.scale, (t.offsetY - py) / t.scale}; };
    const Rgba c{230, 0, 0, 255};
    f.segments.push_back({world(x - 4, y), world(x + 4, y), 2.0, c});
    f.segments.push_back({world(x, y - 4), world(x, y + 4), 2.0, c});
}

TEST_F(GoldenTest, Labels) {
    Frame f;
    f.width = 220;
    f.height = 120;
    f.view = {0.0, 0.0, 220.0, 120.0};  // 1 unit = 1 px
    const PixelFromWorld t = pixelFromWorld(f);
    f.labels.push_back({"t = 0.056 s", {4, 4}, true, 14.0});
    f.labels.push_back({"(b)", {216, 4}, true, 16.0, {0, 0, 0, 255}, Anchor::TopRight});
    f.labels.push_back({"\xCE\x94v", {110, 52}, true, 28.0, {20, 20, 160, 255}, Anchor::Centre});  // Δv
    addMarker(f, 110, 52, t);
    // μ ε β ω Δ and the degree sign, anchored bottom-left at a marker.
    f.labels.push_back({"\xCE\xBC \xCE\xB5 \xCE\xB2 \xCF\x89 \xCE\x94 30\xC2\xB0",
                        {8, 112},
                        true,
                        15.0,
                        {0, 0, 0, 255},
                        Anchor::BottomLeft});
    addMarker(f, 8, 112, t);
    // In world units (here equal to pixels but y up), anchored bottom-right.
    f.labels.push_back({"e = 0.9", {212, 30}, false, 12.0, {0, 110, 0, 255}, Anchor::BottomRight});
    addMarker(f, 212, 90, t);
    expectMatchesGolden(renderer.render(f), "labels", kShapes);
}

/// Three snapshots in one Frame: three panels, each a container of two-tone discs.
TEST_F(GoldenTest, SnapshotStrip) {
    Frame f;
    f.width = 252;
    f.height = 91;
    f.view = {0.0, -0.2, 3.6, 1.1};  // 70 px per unit
    const Rgba wall{0, 0, 0, 255};
    const char* letters[] = {"(a)", "(b)", "(c)"};
    const char* times[] = {"t = 0.000 s", "t = 0.028 s", "t = 0.056 s"};
    Lcg random{12345u};
    for (int panel = 0; panel < 3; ++panel) {
        const double x0 = 0.1 + 1.2 * panel;
        f.segments.push_back({{x0, 1.0}, {x0, 0.0}, 1.5, wall});
        f.segments.push_back({{x0, 0.0}, {x0 + 1.0, 0.0}, 1.5, wall});
        f.segments.push_back({{x0 + 1.0, 0.0}, {x0 + 1.0, 1.0}, 1.5, wall});
        // A lattice of discs (grey below, black above) that loosens from panel to panel.
        const double r = 0.045, spread = 0.02 + 0.05 * panel;
        for (int row = 0; row < 6; ++row) {
            for (int col = 0; col < 10; ++col) {
                const double x = x0 + 0.05 + 0.1 * col + spread * (random.next() - 0.5);
                const double y = 0.05 + (0.1 + 0.025 * panel) * row + spread * (random.next() - 0.5);
                f.discs.push_back({{std::clamp(x, x0 + r, x0 + 1.0 - r), std::clamp(y, r, 0.85)},
                                   r,
                                   ColorMap::twoTone().at(row < 3 ? 1.0 : 0.0)});
            }
        }
        f.labels.push_back({letters[panel], {x0 + 0.03, 1.08}, false, 11.0});
        f.labels.push_back({times[panel], {x0 + 0.5, -0.04}, false, 10.0, {0, 0, 0, 255}, Anchor::TopCentre});
    }
    expectMatchesGolden(renderer.render(f), "snapshot-strip", kShapes);
}

TEST(GoldenMsaaTest, ArrowsWithMsaa4) {
    RendererOptions options;
    options.msaaSamples = 4;
    Renderer renderer(options);
    Frame f = arrowsFrame();
    f.labels.push_back({"MSAA 4", {156, 4}, true, 12.0, {0, 0, 0, 255}, Anchor::TopRight});
    expectMatchesGolden(renderer.render(f), "msaa4-arrows", kMsaa);
}

// -------------------------------------------------------------------------- properties

/// Sum over the image of how far each pixel is from white (0 white ... 1 black), in pixels.
double inkOnWhite(const Image& image) {
    double sum = 0.0;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) sum += (255 - image.at(x, y).r) / 255.0;
    return sum;
}

Frame pixelFrame(int w, int h) {  // world units = pixels, y up
    Frame f;
    f.width = w;
    f.height = h;
    f.view = {0.0, 0.0, double(w), double(h)};
    return f;
}

TEST(RendererTest, ReportsBackendAndVersion) {
    Renderer renderer;
    EXPECT_EQ(renderer.backend(), GlBackend::OSMesa) << "Auto tries OSMesa first";
    const std::string version = renderer.glVersion();
    ASSERT_FALSE(version.empty());
    EXPECT_GE(std::atoi(version.c_str()), 3) << version;
}

TEST(RendererTest, WorldYUpIsImageUp) {
    Renderer renderer;
    Frame f;
    f.width = 100;
    f.height = 100;
    f.view = {0.0, 0.0, 1.0, 1.0};
    f.discs.push_back({{0.5, 0.8}, 0.1, {255, 0, 0, 255}});  // high in the world
    f.discs.push_back({{0.2, 0.2}, 0.1, {0, 0, 255, 255}});  // low left
    const Image image = renderer.render(f);
    ASSERT_EQ(image.width, 100);
    ASSERT_EQ(image.height, 100);
    EXPECT_EQ(image.at(50, 20), (Rgba{255, 0, 0, 255}));  // row 0 is the top
    EXPECT_EQ(image.at(20, 80), (Rgba{0, 0, 255, 255}));
    EXPECT_EQ(image.at(50, 80), (Rgba{255, 255, 255, 255}));
    EXPECT_EQ(image.at(0, 0), (Rgba{255, 255, 255, 255}));
    for (std::size_t k = 3; k < image.pixels.size(); k += 4) ASSERT_EQ(image.pixels[k], 255) << "opaque";
}

TEST(RendererTest, EmptyFrameIsTheBackground) {
    Renderer renderer;
    Frame f = pixelFrame(37, 23);  // odd sizes: no row padding assumptions
    f.background = {10, 200, 30, 255};
    const Image image = renderer.render(f);
    EXPECT_EQ(compareImages(image, Image(37, 23, f.background)).maxDiff, 0);
}

TEST(RendererTest, DiscCoverageMatchesItsArea) {
    Renderer renderer;
    for (double r : {2.6, 7.3, 20.0}) {
        Frame f = pixelFrame(64, 64);
        f.discs.push_back({{32.3, 31.7}, r, {0, 0, 0, 255}});
        const double area = std::numbers::pi * r * r;
        // Analytic coverage is a box filter across the edge: the area is kept to well under 1%
        // (8-bit rounding adds at most 1/510 per edge pixel).
        EXPECT_NEAR(inkOnWhite(renderer.render(f)), area, 0.01 * area + 1.0) << "r = " << r;
    }
}

TEST(RendererTest, SamePictureAtTwoSizesAgreesAfterAreaAveraging) {
    // The same world picture (discs with outlines, walls) at 96 x 96 and 384 x 384, pixel
    // sizes (margin, outline, wall width) scaled with the height: the larger averaged down to
    // the smaller grid differs only where the analytic edges sample the boundary differently.
    // Moved by half a small pixel, or drawn with the outline not scaled, it differs far more:
    // the comparison tells a resolution's loss from misaligned or unscaled pictures.
    Renderer renderer;
    const auto picture = [](int size, double shift, bool scaleOutline) {
        const double scale = size / 96.0;
        Frame f;
        f.width = f.height = size;
        f.margin = 4.0 * scale;
        f.view = {0.0, 0.0, 10.0, 10.0};  // 8.8 small pixels per unit
        Lcg random{7};
        for (int k = 0; k < 40; ++k) {
            const Point c{0.8 + 8.4 * random.next() + shift, 0.8 + 8.4 * random.next()};
            f.discs.push_back({c,
                               0.4 + 0.3 * random.next(),
                               grey(random.next()),
                               {90, 90, 90, 255},
                               scaleOutline ? 1.0 * scale : 1.0});
        }
        f.segments.push_back({{0.0, 0.0}, {0.0, 10.0}, 2.0 * scale, {40, 40, 40, 255}, false, LineCap::Butt});
        f.segments.push_back({{10.0, 0.0}, {10.0, 10.0}, 2.0 * scale, {40, 40, 40, 255}, false, LineCap::Butt});
        return f;
    };
    const Image small = renderer.render(picture(96, 0.0, true));
    const auto psnrAgainstSmall = [&](const Frame& big) {
        return psnr(pixelError(small, resampleArea(renderer.render(big), 96, 96)).meanSquared());
    };
    const double same = psnrAgainstSmall(picture(384, 0.0, true));
    const double shifted = psnrAgainstSmall(picture(384, 0.5 / 8.8, true));
    const double unscaled = psnrAgainstSmall(picture(384, 0.0, false));
    EXPECT_GT(same, 38.0);      // 43.8 dB here
    EXPECT_LT(shifted, 30.0);   // 23.2
    EXPECT_LT(unscaled, 30.0);  // 22.9
    std::cout << "same picture " << same << " dB, half a pixel off " << shifted << " dB, outline unscaled " << unscaled
              << " dB\n";
}

TEST(RendererTest, SubPixelDiscShowsWithFractionalCoverage) {
    Renderer renderer;
    // Below half a pixel a disc is drawn with radius 0.5 and faded by (r / 0.5)^2: its ink
    // shrinks like its area, continuously with the larger discs. (Coverage clamp(0.5 - d) over
    // a half-pixel disc sums to 1.0-1.17 pixels, against pi/4 exactly: 4 r^2 instead of pi r^2.)
    auto ink = [&](double r, double cx, double cy) {
        Frame f = pixelFrame(16, 16);
        f.discs.push_back({{cx, cy}, r, {0, 0, 0, 255}});
        return renderer.render(f);
    };
    const Image image = ink(0.25, 8.5, 8.5);  // on the centre of pixel (8, 7): y up
    const Rgba centre = image.at(8, 7);
    EXPECT_LT(centre.r, 255) << "visible";
    EXPECT_GT(centre.r, 0) << "not a full pixel";
    EXPECT_EQ(image.at(8, 8), (Rgba{255, 255, 255, 255}));
    for (double r : {0.1, 0.25, 0.4}) {
        for (double offset : {0.0, 0.25, 0.5}) {  // on a pixel centre ... on a pixel corner
            const double area = std::numbers::pi * r * r;
            const double sum = inkOnWhite(ink(r, 8.5 + offset, 8.5 + offset));
            EXPECT_GE(sum, area - 0.01) << "r " << r << " offset " << offset;
            EXPECT_LE(sum, 1.6 * area + 0.01) << "r " << r << " offset " << offset;
        }
    }
}

TEST(RendererTest, ArrowHeadIsAtTheToEnd) {
    Renderer renderer;
    Frame f = pixelFrame(100, 40);
    f.segments.push_back({{10, 20}, {90, 20}, 2.0, {0, 0, 0, 255}, true});
    const Image image = renderer.render(f);
    auto columnInk = [&](int x) {
        double s = 0.0;
        for (int y = 0; y < image.height; ++y) s += (255 - image.at(x, y).r) / 255.0;
        return s;
    };
    // The head (length 8 px, 6.4 px wide at its base) lies on x 82..90; the shaft is 2 px wide.
    EXPECT_NEAR(columnInk(40), 2.0, 0.1);
    EXPECT_GT(columnInk(83), 4.0);
    EXPECT_LT(columnInk(88), columnInk(83)) << "narrowing towards the tip";
    EXPECT_EQ(columnInk(91), 0.0) << "nothing past the tip";
    EXPECT_EQ(columnInk(8), 0.0) << "the round cap at `from` reaches 1 px back only";
}

TEST(RendererTest, LabelAnchorsPlaceTheText) {
    Renderer renderer;
    struct Case {
        Anchor anchor;
        int sx, sy;  // which side of the anchor point the ink is on: -1 before, +1 after, 0 around
    };
    for (const Case& c : {Case{Anchor::TopLeft, 1, 1}, Case{Anchor::BottomRight, -1, -1}, Case{Anchor::Centre, 0, 0},
                          Case{Anchor::TopCentre, 0, 1}}) {
        Frame f = pixelFrame(120, 80);
        f.labels.push_back({"Hx", {60, 40}, true, 20.0, {0, 0, 0, 255}, c.anchor});
        const Image image = renderer.render(f);
        int x0 = image.width, x1 = -1, y0 = image.height, y1 = -1;
        for (int y = 0; y < image.height; ++y)
            for (int x = 0; x < image.width; ++x)
                if (image.at(x, y).r < 128) {
                    x0 = std::min(x0, x), x1 = std::max(x1, x);
                    y0 = std::min(y0, y), y1 = std::max(y1, y);
                }
        ASSERT_GE(x1, 0) << "ink";
        auto side = [](int lo, int hi, int at) { return lo >= at ? 1 : hi < at ? -1 : 0; };
        EXPECT_EQ(side(x0, x1, 60), c.sx) << "x " << x0 << ".." << x1;
        EXPECT_EQ(side(y0, y1, 40), c.sy) << "y " << y0 << ".." << y1;
        if (c.sx == 0) {
            EXPECT_LE(std::abs((x0 + x1) / 2 - 60), 2) << "centred";
        }
    }
}

TEST(RendererTest, Utf8GreekRendersItsOwnGlyphs) {
    Renderer renderer;
    auto render = [&](const std::string& text) {
        Frame f = pixelFrame(40, 30);
        f.labels.push_back({text, {20, 15}, true, 18.0, {0, 0, 0, 255}, Anchor::Centre});
        return renderer.render(f);
    };
    const Image delta = render("\xCE\x94");  // Δ
    const Image latinD = render("D");
    const Image missing = render("\xEE\x80\x80");  // U+E000: not in DejaVu Sans
    EXPECT_GT(inkOnWhite(delta), 10.0);
    EXPECT_GT(compareImages(delta, latinD).maxDiff, 128);
    EXPECT_GT(compareImages(delta, missing).maxDiff, 128);
    EXPECT_NO_THROW(render("bad \xFF\xC0 utf-8 \xE2\x82"));  // malformed: replacement glyphs
}

TEST(RendererTest, TransparentBackgroundGivesStraightAlpha) {
    Renderer renderer;
    Frame f = pixelFrame(20, 20);
    f.background = {0, 0, 0, 0};
    f.discs.push_back({{10, 10}, 6.0, {255, 0, 0, 128}});
    const Image image = renderer.render(f);
    EXPECT_EQ(image.at(0, 0), (Rgba{0, 0, 0, 0}));
    const Rgba c = image.at(10, 10);
    EXPECT_NEAR(c.r, 255, 2);
    EXPECT_EQ(c.g, 0);
    EXPECT_NEAR(c.a, 128, 1);
}

TEST(RendererTest, ResizesBetweenFrames) {
    Renderer renderer;
    Frame a = pixelFrame(64, 48);
    a.discs.push_back({{20, 20}, 9.0, {0, 0, 0, 255}});
    Frame b = pixelFrame(30, 70);
    b.discs.push_back({{15, 50}, 5.0, {0, 0, 200, 255}});
    const Image first = renderer.render(a);
    const Image other = renderer.render(b);
    Image again;
    renderer.render(a, again);
    EXPECT_EQ(other.width, 30);
    EXPECT_EQ(other.height, 70);
    EXPECT_EQ(compareImages(first, again).maxDiff, 0);
}

TEST(RendererTest, BothBackendsRenderTheSameFrame) {
    RendererOptions osmesaOptions;
    osmesaOptions.backend = GlBackend::OSMesa;
    Renderer osmesa(osmesaOptions);
    std::optional<Renderer> egl;
    try {
        RendererOptions eglOptions;
        eglOptions.backend = GlBackend::Egl;
        egl.emplace(eglOptions);
    } catch (const GlUnavailable& e) {
        GTEST_SKIP() << "EGL unavailable here, nothing to compare OSMesa with: " << e.what();
    }
    EXPECT_EQ(egl->backend(), GlBackend::Egl);
    Frame f = arrowsFrame();
    f.labels.push_back({"\xCE\x94v = 1.2 m/s", {4, 4}, true, 12.0});
    const Image a = osmesa.render(f);
    const Image b = egl->render(f);
    // Interleaved use: each render makes its own context current first.
    const Image a2 = osmesa.render(f);
    const ImageDifference d = compareImages(a, b);
    EXPECT_TRUE(d.sameSize);
    EXPECT_LE(d.maxDiff, kShapes.maxDiff) << osmesa.glVersion() << " vs " << egl->glVersion();
    EXPECT_LE(d.meanDiff, kShapes.meanDiff);
    EXPECT_EQ(compareImages(a, a2).maxDiff, 0);
}

TEST(RendererTest, RendersOnAnotherThreadAndInterleaved) {
    // As app/ does: a renderer made and used on a worker thread; and two renderers on one thread
    // taking turns (each render makes its own context current).
    const Frame f = arrowsFrame();
    Renderer here;
    const Image reference = here.render(f);
    Image fromThread;
    std::thread worker([&] {
        Renderer there;
        fromThread = there.render(f);
    });
    worker.join();
    EXPECT_EQ(compareImages(reference, fromThread).maxDiff, 0);
    Renderer second;
    Frame g = pixelFrame(50, 40);
    g.discs.push_back({{25, 20}, 10.0, {0, 0, 0, 255}});
    const Image other = second.render(g);
    EXPECT_EQ(compareImages(here.render(f), reference).maxDiff, 0);
    EXPECT_EQ(compareImages(second.render(g), other).maxDiff, 0);
}

TEST(RendererTest, BackendNames) {
    EXPECT_EQ(parseGlBackend("osmesa"), GlBackend::OSMesa);
    EXPECT_EQ(parseGlBackend("egl"), GlBackend::Egl);
    EXPECT_EQ(parseGlBackend("auto"), GlBackend::Auto);
    for (GlBackend b : {GlBackend::OSMesa, GlBackend::Egl, GlBackend::Auto})
        EXPECT_EQ(parseGlBackend(glBackendName(b)), b);
    try {
        parseGlBackend("vulkan");
        FAIL() << "no exception";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("vulkan"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("osmesa"), std::string::npos) << e.what();
    }
}

TEST(RendererTest, UnavailableContextNamesTheBackendAndWhy) {
    // No driver offers OpenGL 9.9: each backend fails and says which and why.
    GlContextOptions options;
    options.majorVersion = 9;
    options.minorVersion = 9;
    for (const char* name : {"osmesa", "egl", "auto"}) {
        options.backend = parseGlBackend(name);
        try {
            createGlContext(options);
            FAIL() << name << ": no exception";
        } catch (const GlUnavailable& e) {
            const std::string what = e.what();
            if (options.backend != GlBackend::Egl) {
                EXPECT_NE(what.find("OSMesa"), std::string::npos) << what;
            }
            if (options.backend != GlBackend::OSMesa) {
                EXPECT_NE(what.find("EGL"), std::string::npos) << what;
            }
            EXPECT_GT(what.size(), 20u) << what;
        }
    }
}

TEST(RendererTest, RejectsBadOptionsAndSizes) {
    RendererOptions options;
    options.msaaSamples = 3;
    EXPECT_THROW(Renderer{options}, std::invalid_argument);
    Renderer renderer;
    Frame f = pixelFrame(10, 10);
    f.width = 0;
    EXPECT_THROW(renderer.render(f), std::invalid_argument);
    f.width = 1 << 20;
    EXPECT_THROW(renderer.render(f), std::invalid_argument);
}

TEST(RendererTest, MissingFontIsNamed) {
    RendererOptions options;
    options.fontPath = "/nonexistent/NoSuchFont.ttf";
    Renderer renderer(options);
    Frame f = pixelFrame(20, 20);
    EXPECT_NO_THROW(renderer.render(f)) << "no labels, no font needed";
    f.labels.push_back({"x", {1, 1}});
    try {
        renderer.render(f);
        FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("/nonexistent/NoSuchFont.ttf"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace grainreel::render
