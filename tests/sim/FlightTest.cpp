// Free flight and event prediction: parabolas, wall and cell-boundary gaps, pair contacts.
#include "sim/Flight.hpp"

#include <gtest/gtest.h>

using namespace grainreel::sim;

TEST(Flight, ParabolaIsExact) {
    const Vec2 r(1.0, 2.0), v(0.5, 3.0), g(0.0, -9.81);
    for (double dt : {0.0, 0.1, 0.37, 1.0}) {
        const Vec2 p = flightPosition(r, v, g, dt);
        EXPECT_DOUBLE_EQ(p.x(), 1.0 + 0.5 * dt);
        EXPECT_NEAR(p.y(), 2.0 + 3.0 * dt - 0.5 * 9.81 * dt * dt, 1e-15);
        EXPECT_NEAR(flightVelocity(v, g, dt).y(), 3.0 - 9.81 * dt, 1e-15);
    }
    // Flying twice equals flying once (lazy updates may split a flight anywhere).
    const Vec2 twice = flightPosition(flightPosition(r, v, g, 0.2), flightVelocity(v, g, 0.2), g, 0.3);
    EXPECT_NEAR((twice - flightPosition(r, v, g, 0.5)).norm(), 0.0, 1e-15);
}

TEST(Flight, GapClosingWithoutGravity) {
    EXPECT_DOUBLE_EQ(gapClosingTime(1.0, -2.0, 0.0), 0.5);
    EXPECT_EQ(gapClosingTime(1.0, 2.0, 0.0), kInfinity);
    EXPECT_EQ(gapClosingTime(1.0, 0.0, 0.0), kInfinity);
}

TEST(Flight, GapClosingUnderGravity) {
    // Dropped from rest 1 m above the floor: t = sqrt(2 h / g).
    const double g = 9.81;
    EXPECT_NEAR(gapClosingTime(1.0, 0.0, -0.5 * g), std::sqrt(2.0 / g), 1e-15);
    // Thrown up at 3 m/s from 1 m: the positive root of 1 + 3t - g t^2 / 2.
    const double t = (3.0 + std::sqrt(9.0 + 2.0 * g)) / g;
    EXPECT_NEAR(gapClosingTime(1.0, 3.0, -0.5 * g), t, 1e-14);
    // Ceiling 1 m above, thrown up at 5 m/s: reached (g t^2/2 - 5t + 1 = 0, first root).
    EXPECT_NEAR(gapClosingTime(1.0, -5.0, 0.5 * g), (5.0 - std::sqrt(25.0 - 2.0 * g)) / g, 1e-14);
    // ... but not at 3 m/s: it turns back first.
    EXPECT_EQ(gapClosingTime(1.0, -3.0, 0.5 * g), kInfinity);
}

TEST(Flight, TouchingOrOverlappingGap) {
    EXPECT_EQ(gapClosingTime(0.0, -1.0, 0.0), 0.0);  // closing: at once
    EXPECT_EQ(gapClosingTime(-1e-12, -1.0, 0.0), 0.0);
    EXPECT_EQ(gapClosingTime(-1e-12, 1.0, 0.0), kInfinity);  // opening for good: never
    // Bounced off the floor at 2 m/s under gravity: back when the parabola closes again.
    EXPECT_NEAR(gapClosingTime(0.0, 2.0, -0.5 * 9.81), 2.0 * 2.0 / 9.81, 1e-14);
    // Overlapping slightly and opening too slowly to clear it: contact at the turning point.
    EXPECT_NEAR(gapClosingTime(-1e-6, 1e-6, -0.5), 1e-6, 1e-18);
}

TEST(Flight, PairContactTimeHeadOn) {
    // Unit discs 3 apart approaching at 2: contact when the gap of 2 is closed, after 1.
    EXPECT_DOUBLE_EQ(pairContactTime(Vec2(3.0, 0.0), Vec2(-2.0, 0.0), 1.0), 1.0);
    EXPECT_EQ(pairContactTime(Vec2(3.0, 0.0), Vec2(2.0, 0.0), 1.0), kInfinity);  // receding
    EXPECT_EQ(pairContactTime(Vec2(3.0, 0.0), Vec2(0.0, 2.0), 1.0), kInfinity);  // passing by
}

TEST(Flight, PairContactTimeOblique) {
    // Impact parameter 0.6 < sigma = 1: contact at distance 1 along the line.
    const Vec2 dr(5.0, 0.6), dv(-1.0, 0.0);
    const double t = pairContactTime(dr, dv, 1.0);
    const Vec2 at = dr + t * dv;
    EXPECT_NEAR(at.norm(), 1.0, 1e-14);
    EXPECT_NEAR(t, 5.0 - 0.8, 1e-14);
    // Just missing: impact parameter above sigma.
    EXPECT_EQ(pairContactTime(Vec2(5.0, 1.0001), dv, 1.0), kInfinity);
}

TEST(Flight, OverlappingPairsNeitherPassNorStick) {
    // Overlapping by round-off and approaching: collide at once; receding: never.
    EXPECT_EQ(pairContactTime(Vec2(1.0 - 1e-12, 0.0), Vec2(-1.0, 0.0), 1.0), 0.0);
    EXPECT_EQ(pairContactTime(Vec2(1.0 - 1e-12, 0.0), Vec2(1.0, 0.0), 1.0), kInfinity);
}

TEST(Flight, TouchingPairsApproachingWithinRoundOffAreAtRest) {
    // After an epsilon = 0 collision the normal relative velocity is zero only up to rounding;
    // such a pair must not be predicted to collide again at once (see pairApproachRoundOff).
    const Vec2 dr(1.0, 0.0), creeping(-1e-17, 0.0);
    EXPECT_EQ(pairContactTime(dr, creeping, 1.0), 0.0);  // without a tolerance: at once
    const double roundOff = pairApproachRoundOff(Vec2(3.0, 1.0), Vec2(3.0, 1.0), 0.5, 1.0);
    EXPECT_NEAR(roundOff, 8.0 * 2.220446049250313e-16 * 8.5, 1e-30);
    EXPECT_EQ(pairContactTime(dr, creeping, 1.0, roundOff), kInfinity);
    // A real approach still collides at once, and a gap still closes in time.
    EXPECT_EQ(pairContactTime(dr, Vec2(-1e-3, 0.0), 1.0, roundOff), 0.0);
    EXPECT_NEAR(pairContactTime(Vec2(2.0, 0.0), creeping, 1.0, roundOff), 1e17, 1e3);
}
