// Snapshot strips (app/Pictures): the layout around what the engine shows.
#include "app/Pictures.hpp"
#include "render/Plot.hpp"
#include "render/Renderer.hpp"

#include <gtest/gtest.h>

namespace grainreel::app {
namespace {

// Fig. 1(c): the numbers of a row of chosen particles sit left of the row. With the row
// against the left edge of the first panel, the strip must make room for them, not clip them.
TEST(SnapshotStrip, ParticleNumbersStayInsideTheStrip) {
    sim::EngineConfig c;
    c.boundaries.width = 3.0e-3;
    c.gravity = sim::Vec2::Zero();
    std::vector<sim::ParticleState> ps;
    for (int k = 0; k < 3; ++k) {
        sim::ParticleState p;
        p.position = sim::Vec2((0.5 + k) * 1.0e-3, 0.5e-3);
        p.diameter = 1.0e-3;
        p.mass = 1.0;
        ps.push_back(p);
    }
    const sim::Engine engine(c, ps, 0.0);
    scene::SnapshotsSpec spec;
    spec.style.colour = scene::ColourMode::Plain;
    spec.style.particles = {1, 2, 3};
    spec.times = {0.0, 0.1};
    const render::Rect view{0.0, 0.0, 3.0e-3, 3.0e-3};
    SnapshotStrip strip(spec, view, PictureScale{});
    for (double t : spec.times) strip.addPanel(PanelInputs{engine, spec.style, t});
    const render::Frame frame = strip.take();
    const render::PixelFromWorld toPixels = render::pixelFromWorld(frame);
    int numbers = 0;
    for (const render::Label& label : frame.labels) {
        if (label.text.find('#') == std::string::npos) continue;
        ++numbers;
        const double right = toPixels.apply(label.position).x;
        EXPECT_GE(right - render::textWidth(label.text, label.size), 0.0) << label.text;
    }
    EXPECT_EQ(numbers, 1);  // one row, labelled once, in the first panel
    EXPECT_GT(frame.width, spec.panelWidth * 2);  // it grew
}

} // namespace
} // namespace grainreel::app
