// Stall detection on its own: the window's length, the rate it judges and the culprits it names.
#include "sim/StallDetector.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace grainreel::sim {
namespace {

/// Counts events until the window is full; returns how many that took.
std::uint64_t eventsToFill(StallDetector& detector) {
    std::uint64_t events = 1;
    while (!detector.countEvent()) ++events;
    return events;
}

TEST(StallDetector, WindowIsTwentyEventsPerParticleAndAtLeastOneHundredThousand) {
    StallDetector small(100, 0.0);
    EXPECT_EQ(eventsToFill(small), 100000u);
    StallDetector large(10000, 0.0);
    EXPECT_EQ(eventsToFill(large), 200000u);
}

TEST(StallDetector, JudgesEventsPerParticlePerCharacteristicTime) {
    // 10^5 events of 100 particles in 1 s: 1000 per particle per second, 10 per 0.01 s.
    StallDetector detector(100, 0.0);
    eventsToFill(detector);
    const auto rate = detector.closeWindow(1.0, 100, 5.0, 0.01);
    ASSERT_TRUE(rate.has_value());
    EXPECT_DOUBLE_EQ(*rate, 10.0);
    // The next window starts where the last ended: the same events over 2 s are no stall.
    eventsToFill(detector);
    EXPECT_FALSE(detector.closeWindow(3.0, 100, 5.0, 0.01).has_value());
}

TEST(StallDetector, IsOffWithoutACharacteristicTimeOrParticles) {
    StallDetector detector(100, 0.0);
    eventsToFill(detector);
    EXPECT_FALSE(detector.closeWindow(0.0, 100, 1.0, 0.0).has_value());
    eventsToFill(detector);
    EXPECT_FALSE(detector.closeWindow(0.0, 0, 1.0, 0.01).has_value());
}

TEST(StallDetector, ANullWindowIsAStall) {
    StallDetector detector(100, 2.0);
    eventsToFill(detector);
    const auto rate = detector.closeWindow(2.0, 100, 1e6, 0.01);
    ASSERT_TRUE(rate.has_value());
    EXPECT_EQ(*rate, std::numeric_limits<double>::infinity());
}

TEST(StallDetector, NamesTheFiveMostActiveTiesToTheLowerIndex) {
    StallDetector detector(100, 0.0);
    const StallDetector::Participation participation{{7, 3}, {2, 9}, {5, 9}, {1, 1}, {4, 4}, {9, 2}, {3, 3}};
    detector.report(1.5, 42.0, participation, [](int k) { return Vec2(double(k), -double(k)); });
    const StallReport& report = detector.report();
    EXPECT_EQ(report.time, 1.5);
    EXPECT_EQ(report.rate, 42.0);
    ASSERT_EQ(report.culprits.size(), 5u);
    const int expected[] = {2, 5, 4, 3, 7};
    for (int k = 0; k < 5; ++k) {
        EXPECT_EQ(report.culprits[k].particle, expected[k]);
        EXPECT_EQ(report.culprits[k].events, participation.at(expected[k]));
        EXPECT_EQ(report.culprits[k].position, Vec2(double(expected[k]), -double(expected[k])));
    }
    EXPECT_NE(report.describe().find("#3 (9 events"), std::string::npos);  // input index 2 is #3
}

}  // namespace
}  // namespace grainreel::sim
