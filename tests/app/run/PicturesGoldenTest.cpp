// Golden images of what app/Pictures adds to a panel: the keys (colour bar, spin swatches, the
// Δv scale arrow), the bar marking a particle's height, periodic edges and shaded crack bands.
// Synthetic: a handful of discs placed by hand in an engine that never runs, colours from
// hand-made counts and velocity changes, rendered at the default pixel sizes (scale 1).
#include "app/run/Pictures.hpp"
#include "render/Renderer.hpp"
#include "GoldenImage.hpp"

#include <gtest/gtest.h>

namespace grainreel::app {
namespace {

using render::golden::expectMatchesGolden;
using render::golden::kShapes;

/// A block of 1 mm discs, 4 wide and 8 high, in a 4 mm wide box, numbered row by row from the
/// bottom: as tall as a panel of the paper's pile is, so that the key has its full height.
sim::Engine blockOfDiscs(bool periodic) {
    sim::EngineConfig c;
    c.boundaries.width = 4.0e-3;
    c.boundaries.periodicX = periodic;
    c.boundaries.walls[0].present = c.boundaries.walls[1].present = !periodic;
    c.boundaries.walls[2].present = true;
    c.gravity = sim::Vec2::Zero();
    std::vector<sim::ParticleState> ps;
    for (int row = 0; row < 8; ++row)
        for (int col = 0; col < 4; ++col) {
            sim::ParticleState p;
            p.position = sim::Vec2((0.5 + col) * 1.0e-3, (0.5 + row) * 1.0e-3);
            p.diameter = 1.0e-3;
            p.omega = (row + col) % 3 == 0 ? 0.0 : (row + col) % 3 == 1 ? -5.0 : 5.0;
            ps.push_back(p);
        }
    return sim::Engine(c, ps, 0.0);
}

/// One panel of the block with its key: 256 x 256 pixels at the default pixel sizes.
render::Image renderPanel(const sim::Engine& engine, const scene::PictureStyle& style, PictureScale scale,
                          const std::vector<int>* counts, const std::vector<sim::Vec2>* dv,
                          const std::vector<ShadedBand>* bands) {
    render::Frame frame;
    frame.width = 256 - keyWidthPixels(1.0);
    frame.height = 256;
    frame.margin = 24.0;
    const render::Rect view{-0.5e-3, -0.2e-3, 4.5e-3, 8.2e-3};
    frame.view = view;
    const double pixelsPerWorld = render::pixelFromWorld(frame).scale;
    frame.width += keyWidthPixels(1.0);
    frame.view.right += keyWidthPixels(1.0) / pixelsPerWorld;
    PanelInputs in{engine, style, 0.056};
    in.collisionCounts = counts;
    in.velocityChanges = dv;
    in.bands = bands;
    in.scale = &scale;
    drawPanel(frame, in, view, 0.0);
    drawKey(frame, style, scale, view.right, 1.0);
    render::Renderer renderer;
    return renderer.render(frame);
}

// Fig. 1(b): greyscale collisions with the colour bar (0 to ">= 20", "collisions in 1 ms"),
// and the bar left of the panel at the height of particle 7 (second row).
TEST(GoldenPictureTest, CollisionsKeyAndMarker) {
    const sim::Engine engine = blockOfDiscs(false);
    scene::PictureStyle style;
    style.colour = scene::ColourMode::Collisions;
    style.maxCollisions = 20.0;
    style.markParticles = {7};
    std::vector<int> counts;
    for (int k = 0; k < engine.size(); ++k) counts.push_back(k * 2 / 3);
    expectMatchesGolden(renderPanel(engine, style, initialScale(style, engine, 0.1), &counts, nullptr, nullptr),
                        "key-collisions-marker", kShapes);
}

// Fig. 7(b): Δv arrows with heads, the key's scale arrow of a round Δv in m/s, and a periodic box's
// edges dashed.
TEST(GoldenPictureTest, DvArrowsWithScaleAndPeriodicEdges) {
    const sim::Engine engine = blockOfDiscs(true);
    scene::PictureStyle style;
    style.colour = scene::ColourMode::Dv;
    std::vector<sim::Vec2> dv;
    for (int k = 0; k < engine.size(); ++k)
        dv.push_back(k % 5 == 0 ? sim::Vec2::Zero() : sim::Vec2(0.01 * ((k % 3) - 1), -0.004 * (k % 4 + 1)));
    expectMatchesGolden(renderPanel(engine, style, initialScale(style, engine, 0.1), nullptr, &dv, nullptr),
                        "key-dv-arrows", kShapes);
}

// Fig. 7(a): spin swatches, with a crack band shaded between the fourth and fifth rows.
TEST(GoldenPictureTest, SpinSwatchesAndShadedBand) {
    const sim::Engine engine = blockOfDiscs(false);
    scene::PictureStyle style;
    style.colour = scene::ColourMode::Spin;
    const std::vector<ShadedBand> bands{{3.8e-3, 4.2e-3, 0}};
    expectMatchesGolden(renderPanel(engine, style, initialScale(style, engine, 0.1), nullptr, nullptr, &bands),
                        "key-spin-band", kShapes);
}

// The automatic Δv scale is set once, at the first changes drawn, and then kept: a colour or a
// length means the same in every frame.
TEST(PictureScale, AutomaticDvScaleIsSetOnceThenKept) {
    const sim::Engine engine = blockOfDiscs(false);
    scene::PictureStyle style;
    style.colour = scene::ColourMode::Dv;
    PictureScale scale = initialScale(style, engine, 0.1);
    EXPECT_EQ(scale.dvScale, 0.0);
    std::vector<sim::Vec2> dv(engine.size(), sim::Vec2(0.0, -0.01));
    render::Frame frame;
    PanelInputs in{engine, style, 0.0};
    in.velocityChanges = &dv;
    in.scale = &scale;
    drawPanel(frame, in, {0.0, 0.0, 4e-3, 4e-3}, 0.0);
    // Every change is 0.01 m/s, so the quantile is too: drawn 1.5 diameters long.
    EXPECT_DOUBLE_EQ(scale.dvScale, 1.5 * 1.0e-3 / 0.01);
    for (sim::Vec2& v : dv) v *= 10.0;
    drawPanel(frame, in, {0.0, 0.0, 4e-3, 4e-3}, 0.0);
    EXPECT_DOUBLE_EQ(scale.dvScale, 1.5 * 1.0e-3 / 0.01);
}

// speed's automatic scale is the free fall's speed by the picture's end, not a frame's fastest.
TEST(PictureScale, SpeedRangeIsFixedForThePicture) {
    sim::EngineConfig c;
    c.boundaries.width = 4.0e-3;
    c.gravity = sim::Vec2(0.0, -10.0);
    sim::ParticleState p;
    p.position = sim::Vec2(2e-3, 2e-3);
    p.diameter = 1e-3;
    const sim::Engine engine(c, {p}, 0.0);
    scene::PictureStyle style;
    style.colour = scene::ColourMode::Speed;
    const PictureScale scale = initialScale(style, engine, 0.1);
    EXPECT_DOUBLE_EQ(scale.low, 0.0);
    EXPECT_DOUBLE_EQ(scale.high, 1.0);  // 10 m/s^2 x 0.1 s
    style.scale = {0.2, 0.5};
    EXPECT_EQ(initialScale(style, engine, 0.1).high, 0.5);
    scene::PictureStyle automatic;
    automatic.colour = scene::ColourMode::Speed;
    EXPECT_TRUE(scaleOverPanels(automatic));
    EXPECT_FALSE(scaleOverPanels(style));
}

}  // namespace
}  // namespace grainreel::app
