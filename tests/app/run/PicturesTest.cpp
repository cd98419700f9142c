// Snapshot strips (app/Pictures): the layout around what the engine shows.
#include "app/run/Pictures.hpp"
#include "render/Plot.hpp"
#include "render/Renderer.hpp"

#include <gtest/gtest.h>

#include <sstream>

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
    EXPECT_EQ(numbers, 1);                        // one row, labelled once, in the first panel
    EXPECT_GT(frame.width, spec.panelWidth * 2);  // it grew
}

// A strip measures its speed range over all its panels, so what it has measured so far goes
// into a checkpoint: a strip resumed after its first panel is the strip drawn in one go.
TEST(SnapshotStrip, ScaleOverThePanelsOutlivesACheckpoint) {
    sim::EngineConfig c;
    c.boundaries.width = 3.0e-3;
    c.gravity = sim::Vec2::Zero();
    std::vector<sim::ParticleState> ps;
    for (int k = 0; k < 3; ++k) {
        sim::ParticleState p;
        p.position = sim::Vec2((0.5 + k) * 1.0e-3, 0.5e-3);
        p.velocity = sim::Vec2(0.0, 0.1 * (k + 1));
        p.diameter = 1.0e-3;
        ps.push_back(p);
    }
    const sim::Engine slow(c, ps, 0.0);
    for (auto& p : ps) p.velocity *= 3.0;
    const sim::Engine fast(c, ps, 0.0);
    scene::SnapshotsSpec spec;
    spec.style.colour = scene::ColourMode::Speed;
    spec.times = {0.0, 0.1};
    spec.height = 300;
    const render::Rect view{0.0, 0.0, 3.0e-3, 3.0e-3};
    ASSERT_TRUE(scaleOverPanels(spec.style));

    SnapshotStrip whole(spec, view, initialScale(spec.style, slow, 0.1));
    whole.addPanel(PanelInputs{slow, spec.style, 0.0});
    whole.addPanel(PanelInputs{fast, spec.style, 0.1});
    EXPECT_DOUBLE_EQ(whole.scale().high, 0.9) << "the fastest of both panels";

    SnapshotStrip first(spec, view, initialScale(spec.style, slow, 0.1));
    first.addPanel(PanelInputs{slow, spec.style, 0.0});
    std::stringstream bytes;
    sim::StateWriter out(bytes);
    writeFrame(out, first.frame());
    first.writeState(out);
    sim::StateReader in(bytes);
    SnapshotStrip resumed(spec, view, initialScale(spec.style, slow, 0.1));
    resumed.restore(readFrame(in), 1, view);
    resumed.readState(in);
    resumed.addPanel(PanelInputs{fast, spec.style, 0.1});

    const render::Frame a = whole.take(), b = resumed.take();
    ASSERT_EQ(a.discs.size(), b.discs.size());
    for (std::size_t i = 0; i < a.discs.size(); ++i) EXPECT_EQ(a.discs[i].fill, b.discs[i].fill) << i;
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.labels.size(), b.labels.size());
}

}  // namespace
}  // namespace grainreel::app
