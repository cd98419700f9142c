// Sliding-window observers against hand-computed values on tiny scenes.
#include "observe/CollisionWindow.hpp"

#include <gtest/gtest.h>

using namespace grainreel;
using sim::Vec2;

namespace {

sim::ParticleState disc(double x, double z, double vx, double vz) {
    sim::ParticleState p;
    p.position = Vec2(x, z);
    p.velocity = Vec2(vx, vz);
    p.diameter = 1.0;
    p.mass = 2.0;
    return p;
}

/// Two discs head-on in a gravity-free walled box 10 wide: they meet at t = 1 (gap 2, closing
/// speed 2), bounce back and hit the walls at t = 5 (elastic, smooth).
sim::Engine twoDiscs() {
    sim::EngineConfig c;
    c.boundaries.width = 10.0;
    c.boundaries.walls[0] = sim::Wall{true, sim::Material::elasticSmooth()};
    c.boundaries.walls[1] = sim::Wall{true, sim::Material::elasticSmooth()};
    c.gravity = Vec2::Zero();
    c.particleMaterial = sim::Material::elasticSmooth();
    return sim::Engine(c, {disc(3.5, 5.0, 1.0, 0.0), disc(6.5, 5.0, -1.0, 0.0)}, 0.0);
}

}  // namespace

TEST(CollisionWindow, CountsPairAndWallCollisionsInTheWindow) {
    sim::Engine engine = twoDiscs();
    observe::CollisionWindow window(2, 1.0);
    engine.addObserver(&window);
    engine.runUntil(0.5);
    EXPECT_EQ(window.countsAt(0.5)[0], 0);
    engine.runUntil(1.5);  // the pair collision at t = 1
    EXPECT_EQ(window.countsAt(1.5)[0], 1);
    EXPECT_EQ(window.countsAt(1.5)[1], 1);
    engine.runUntil(2.0);  // (1, 2]: the collision at exactly t = 1 has left the window
    EXPECT_EQ(window.countsAt(2.0)[0], 0);
    engine.runUntil(5.0);  // wall collisions at t = 5
    EXPECT_EQ(window.countsAt(5.0)[0], 1);
    EXPECT_EQ(window.countsAt(5.0)[1], 1);
}

TEST(VelocityChangeWindow, IsTheCollisionalVelocityChange) {
    sim::Engine engine = twoDiscs();
    std::vector<double> masses{2.0, 2.0};
    observe::VelocityChangeWindow dv(masses, 1.0);
    engine.addObserver(&dv);
    engine.runUntil(1.5);
    // Head-on, equal masses, elastic: velocities swap, Delta v = -2 and +2 along x.
    EXPECT_NEAR(dv.changesAt(1.5)[0].x(), -2.0, 1e-12);
    EXPECT_NEAR(dv.changesAt(1.5)[1].x(), 2.0, 1e-12);
    EXPECT_EQ(dv.changesAt(2.5)[0], Vec2::Zero());  // left the window: exactly zero
}

TEST(VelocityChangeWindow, RemovesGravityFromTheVelocityChange) {
    // A ball bouncing on a floor under gravity: over a window the collisional change is
    // v(t) - v(t - dt) + g dt, which here is just the bounce's 2 |v|.
    sim::EngineConfig c;
    c.boundaries.width = 10.0;
    c.boundaries.walls[2] = sim::Wall{true, sim::Material::elasticSmooth()};
    c.gravity = Vec2(0.0, -10.0);
    sim::Engine engine(c, {disc(5.0, 5.5, 0.0, 0.0)}, 0.0);  // falls 5: hits at t = 1 with v = -10
    observe::VelocityChangeWindow dv({2.0}, 0.5);
    engine.addObserver(&dv);
    engine.runUntil(0.9);
    const double before = engine.velocity(0).y();
    engine.runUntil(1.2);
    const Vec2 change = dv.changesAt(1.2)[0];
    EXPECT_NEAR(change.y(), 20.0, 1e-9);
    EXPECT_NEAR(change.y(), engine.velocity(0).y() - before + 10.0 * 0.3, 1e-9);
}

#include "observe/Profiles.hpp"

TEST(Profiles, KineticEnergyIsTheMeanSquaredSpeedPerLayer) {
    sim::EngineConfig c;
    c.boundaries.width = 10.0;
    c.gravity = Vec2::Zero();
    // Two particles in [0, 2), one in [4, 6).
    sim::Engine engine(c, {disc(2.0, 0.5, 1.0, 0.0), disc(5.0, 1.5, 0.0, 3.0), disc(8.0, 4.5, 2.0, 0.0)}, 0.0);
    const auto k = observe::kineticEnergyProfile(engine, 2.0, 0.0);
    ASSERT_EQ(k.size(), 2u);
    EXPECT_DOUBLE_EQ(k[0].zLow, 0.0);
    EXPECT_DOUBLE_EQ(k[0].value, (1.0 + 9.0) / 2.0);  // (1/N) sum v^2, mass disregarded
    EXPECT_EQ(k[0].particles, 2);
    EXPECT_DOUBLE_EQ(k[1].zLow, 4.0);
    EXPECT_DOUBLE_EQ(k[1].value, 4.0);
}

TEST(Profiles, PressureSumsNormalImpulsesOfTheLayerInTheWindow) {
    sim::Engine engine = twoDiscs();  // head-on at t = 1 (m = 2, closing at 2), walls at t = 5
    observe::NormalImpulseProfiles pp(engine, {0.5, 1.5, 5.0}, 1.0, 2.0, 0.0);
    engine.addObserver(&pp);
    engine.runUntil(6.0);
    EXPECT_TRUE(pp.particlePressure(0).empty());  // nothing in (-0.5, 0.5]
    // |Delta P^(n)| = m12 (1 + eps) |v_n| = 1 * 2 * 2 = 4, counted for both partners (z = 5: layer [4, 6)).
    const auto at1 = pp.particlePressure(1);
    ASSERT_EQ(at1.size(), 1u);
    EXPECT_DOUBLE_EQ(at1[0].zLow, 4.0);
    EXPECT_NEAR(at1[0].value, 8.0, 1e-12);
    EXPECT_EQ(at1[0].particles, 2);
    // Each wall takes m (1 + eps) v = 2 * 2 * 1 = 4 N s at t = 5: 4 / (dt dz) = 2 N/m.
    const auto left = pp.wallPressure(2, sim::Side::Left);
    ASSERT_EQ(left.size(), 1u);
    EXPECT_NEAR(left[0].value, 2.0, 1e-12);
    EXPECT_NEAR(pp.wallPressure(2, sim::Side::Right)[0].value, 2.0, 1e-12);
    EXPECT_TRUE(pp.particlePressure(2).empty());
}
