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

TYPED_TEST(EventQueueTest, ManyEventsAtOneTimeComeOutByIndex) {
    // More events in one bucket than its array holds: the rest spill into a list.
    const int n = 40;
    TypeParam q(n);
    std::vector<int> order(n);
    for (int i = 0; i < n; ++i) order[i] = (i * 17) % n;  // a permutation
    for (int i : order) q.update(i, 1.0 + (i % 3) * 1e-15);
    q.update(order[5], kInfinity);  // removed from the middle
    for (int expectedTie = 0; expectedTie < 3; ++expectedTie)
        for (int i = expectedTie; i < n; i += 3) {
            if (i == order[5]) continue;
            ASSERT_EQ(q.minLeaf(), i);
            ASSERT_EQ(q.minTime(), 1.0 + expectedTie * 1e-15);
            q.update(i, kInfinity);
        }
    EXPECT_EQ(q.minTime(), kInfinity);
}

TEST(CalendarQueue, ListsEachUpcomingEventOnce) {
    const int n = 2000;
    CalendarQueue q(n);
    std::mt19937_64 rng(11);
    std::exponential_distribution<double> ahead(1.0);
    std::vector<double> times(n);
    for (double& t : times) t = ahead(rng);
    q.assignAll([&](int i) { return times[i]; });
    const double now = q.minTime();
    std::vector<int> seen(n, 0);
    int listed = 0;
    for (int leaf; (leaf = q.nextUpcoming(1 << 20)) >= 0; ++listed) {
        ASSERT_LT(leaf, n);
        EXPECT_EQ(seen[leaf]++, 0) << "leaf " << leaf << " twice";
        EXPECT_GT(times[leaf], now);
    }
    EXPECT_GT(listed, n / 2);
    EXPECT_EQ(q.nextUpcoming(1 << 20), -1);  // each once, until the search moves on
    EXPECT_EQ(q.minTime(), now);             // listing changes nothing
}
