// Both event queues must give the same, correct order (run over every implementation).
#include "sim/CalendarQueue.hpp"
#include "sim/EventTree.hpp"

#include <gtest/gtest.h>

#include <random>

using namespace grainreel::sim;

template <class Queue> class EventQueueTest : public ::testing::Test {};
using Queues = ::testing::Types<EventTree, CalendarQueue>;
TYPED_TEST_SUITE(EventQueueTest, Queues);

TYPED_TEST(EventQueueTest, EmptyHasNoEvent) {
    TypeParam q(5);
    EXPECT_EQ(q.minTime(), kInfinity);
}

TYPED_TEST(EventQueueTest, FindsTheEarliestAndBreaksTiesByIndex) {
    TypeParam q(4);
    q.update(2, 1.5);
    q.update(3, 0.5);
    q.update(1, 0.5);
    EXPECT_EQ(q.minLeaf(), 1);
    EXPECT_EQ(q.minTime(), 0.5);
    q.update(1, 2.0);
    EXPECT_EQ(q.minLeaf(), 3);
    q.update(3, kInfinity);
    EXPECT_EQ(q.minLeaf(), 2);
}

TYPED_TEST(EventQueueTest, MatchesABruteForceReferenceInAnEventLoop) {
    // An event loop like the engine's: pop the earliest, reschedule it later, and move some
    // others earlier or later; compare every pop with a linear scan.
    const int n = 1000;
    TypeParam q(n);
    std::vector<double> reference(n);
    std::mt19937_64 rng(7);
    std::exponential_distribution<double> ahead(1.0);
    std::uniform_int_distribution<int> pick(0, n - 1);
    for (int i = 0; i < n; ++i) reference[i] = ahead(rng);
    q.assignAll([&](int i) { return reference[i]; });
    double now = 0.0;
    for (int step = 0; step < 100000; ++step) {
        int expected = 0;
        for (int i = 1; i < n; ++i)
            if (reference[i] < reference[expected]) expected = i;
        ASSERT_EQ(q.minLeaf(), expected) << "step " << step;
        ASSERT_EQ(q.minTime(), reference[expected]);
        ASSERT_GE(reference[expected], now);
        now = reference[expected];
        const double next = (step % 97 == 0) ? kInfinity : now + ahead(rng) * (step % 5 == 0 ? 100.0 : 1.0);
        reference[expected] = next;
        q.update(expected, next);
        const int other = pick(rng);
        if (std::isfinite(reference[other]) || step % 3 == 0) {
            reference[other] = now + ahead(rng) * 0.5;
            q.update(other, reference[other]);
        }
    }
}
