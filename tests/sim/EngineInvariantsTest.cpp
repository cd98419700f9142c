// The engine's invariants (Engine::checkInvariants) hold during and after runs of the test
// scenes, and a state broken by hand, read from a changed checkpoint, is caught.
#include "sim/BinaryState.hpp"
#include "sim/ElasticGas.hpp"
#include "sim/Engine.hpp"
#include "sim/Preparation.hpp"
#include "EngineScenes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <sstream>

using namespace grainreel::sim;
using namespace grainreel::sim::testing;

namespace {

/// Runs the engine to endTime, checking its invariants `checks` times on the way (from
/// scheduled actions) and at the end; returns the first failure, or "".
template <class Queue>
std::string runChecked(EngineT<Queue>& engine, double endTime, int checks) {
    std::string failure = engine.checkInvariants();
    const double start = engine.now();
    for (int k = 1; k <= checks; ++k)
        engine.schedule(start + (endTime - start) * k / (checks + 1), [&] {
            if (failure.empty()) failure = engine.checkInvariants();
            if (!failure.empty()) failure = "at t = " + std::to_string(engine.now()) + ":\n" + failure;
        });
    EXPECT_EQ(engine.runUntil(endTime), RunStatus::Completed);
    if (failure.empty()) failure = engine.checkInvariants();
    return failure;
}

}  // namespace

TEST(EngineInvariants, HoldInADenseGas) {
    double box;
    const auto ps = gas(2000, 0.72, box, 9);
    Engine engine(periodicElasticGas(box), ps, 0.0);
    EXPECT_EQ(runChecked(engine, 3.0, 20), "");
    EXPECT_GT(engine.counters().collisions, 50000u);
    EXPECT_GT(engine.counters().resorts, 0u);
}

TEST(EngineInvariants, HoldInADissipativePeriodicGasForBothQueues) {
    double box;
    const auto ps = gas(900, 0.6, box, 21);
    EngineConfig c = periodicElasticGas(box);
    c.particleMaterial = Material{0.9, 0.5, 0.2};
    c.tc = 1e-3;
    EngineT<LadderQueue> ladder(c, ps, 0.0);
    EngineT<EventTree> tree(c, ps, 0.0);
    EXPECT_EQ(runChecked(ladder, 5.0, 10), "");
    EXPECT_EQ(runChecked(tree, 5.0, 10), "");
}

TEST(EngineInvariants, HoldInAPileSettlingUnderGravity) {
    // A dilute start settling into a pile against rough walls: cells shrink on the way.
    double box;
    const auto ps = gas(400, 0.05, box, 4);
    EngineConfig c;
    c.boundaries.width = c.boundaries.height = box;
    for (Wall& wall : c.boundaries.walls) wall = Wall{true, Material{0.8, 0.5, 0.3}};
    c.gravity = Vec2(0.0, -0.1);
    c.particleMaterial = Material{0.8, 0.5, 0.3};
    c.tc = 1e-3;
    c.characteristicTime = 1.0;
    Engine engine(c, ps, 0.0);
    EXPECT_EQ(runChecked(engine, 80.0, 40), "");
    EXPECT_EQ(engine.cellSides().x(), 1.0);
}

TEST(EngineInvariants, HoldWithCellsOverfullWithSmallDiscs) {
    const double box = 12.0;
    std::vector<ParticleState> ps;
    for (int k = 0; k < 16; ++k) ps.push_back(disc(1.5 + 3.0 * (k % 4), 1.5 + 3.0 * (k / 4), 0, 0));
    for (int row = 0; row < 30; ++row)
        for (int col = 0; col < 30; ++col) {
            const double x = 0.2 + 0.4 * col, z = 0.2 + 0.4 * row;
            bool clear = true;
            for (int k = 0; k < 16; ++k) clear = clear && (Vec2(x, z) - ps[k].position).norm() > 0.56;
            if (clear) ps.push_back(disc(x, z, 0, 0, 0.1, 0.01));
        }
    assignRandomVelocities(ps, 1.0, 5, true);
    Engine engine(periodicElasticGas(box), ps, 0.0);
    EXPECT_EQ(runChecked(engine, 0.5, 10), "");
}

namespace {

/// The checkpoint of `engine` with the 8 bytes of `from` replaced by those of `to` (a value that
/// occurs once in it), read back.
Engine withValueReplaced(const Engine& engine, double from, double to) {
    std::ostringstream bytes;
    StateWriter out(bytes);
    engine.writeState(out);
    std::string s = bytes.str();
    char pattern[8], replacement[8];
    std::memcpy(pattern, &from, 8);
    std::memcpy(replacement, &to, 8);
    const std::size_t at = s.find(std::string(pattern, 8));
    EXPECT_NE(at, std::string::npos);
    EXPECT_EQ(s.find(std::string(pattern, 8), at + 1), std::string::npos);
    s.replace(at, 8, replacement, 8);
    std::istringstream in(s);
    StateReader reader(in);
    return Engine::readState(reader);
}

}  // namespace

TEST(EngineInvariants, CatchAStateBrokenByHand) {
    // Three discs on a line in a periodic box of 3 x 3 cells, the first drifting slowly
    // towards the second in its cell: its next event is a cell crossing far ahead, the others
    // have none.
    EngineConfig c = periodicElasticGas(20.0);
    c.resortInterval = 0.0;
    const double slow = 0.001234567, near = 5.123456789, far = 12.123456789;
    const Engine engine(c, {disc(2.0, 10.0, slow, 0.0), disc(near, 10.0, 0.0, 0.0), disc(far, 10.0, 0.0, 0.0)}, 0.0);
    ASSERT_EQ(Engine(engine.config(), engine.states(), 0.0).checkInvariants(), "");

    // Faster: the discs now meet long before the left one's crossing (Isobe's invariant).
    Engine fast = withValueReplaced(engine, slow, 10.0);
    EXPECT_NE(fast.checkInvariants().find("Isobe's invariant"), std::string::npos) << fast.checkInvariants();

    // The third moved onto the first: an overlap, and a centre outside its cell.
    Engine moved = withValueReplaced(engine, far, 2.5);
    const std::string report = moved.checkInvariants();
    EXPECT_NE(report.find("overlaps #3"), std::string::npos) << report;
    EXPECT_NE(report.find("outside its cell"), std::string::npos) << report;
}
