// Both event queues must give the same, correct order (run over every implementation).
#include "sim/EventTree.hpp"
#include "sim/LadderQueue.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>

using namespace grainreel::sim;

/// The earliest time's leaf, ties to the lower index: the reference the queues must match.
int earliestOf(const std::vector<double>& times) {
    return static_cast<int>(std::min_element(times.begin(), times.end()) - times.begin());
}

/// What the brute-force tests share: the times the linear scan reads, and the random streams
/// that move them (one generator, so each test's sequence is fixed by its seed).
struct RandomTimes {
    RandomTimes(int n, std::uint64_t seed) : times(n), rng(seed), pick(0, n - 1) {}
    double ahead() { return aheadDistribution(rng); }  ///< exponential, mean 1
    int anyLeaf() { return pick(rng); }
    std::vector<double> times;
    std::mt19937_64 rng;
    std::exponential_distribution<double> aheadDistribution{1.0};
    std::uniform_int_distribution<int> pick;
};

template <class Queue>
class EventQueueTest : public ::testing::Test {};
using Queues = ::testing::Types<EventTree, LadderQueue>;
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
    RandomTimes random(n, 7);
    std::vector<double>& reference = random.times;
    for (int i = 0; i < n; ++i) reference[i] = random.ahead();
    q.assignAll([&](int i) { return reference[i]; });
    double now = 0.0;
    for (int step = 0; step < 100000; ++step) {
        const int expected = earliestOf(reference);
        ASSERT_EQ(q.minLeaf(), expected) << "step " << step;
        ASSERT_EQ(q.minTime(), reference[expected]);
        ASSERT_GE(reference[expected], now);
        now = reference[expected];
        const double next = (step % 97 == 0) ? kInfinity : now + random.ahead() * (step % 5 == 0 ? 100.0 : 1.0);
        reference[expected] = next;
        q.update(expected, next);
        const int other = random.anyLeaf();
        if (std::isfinite(reference[other]) || step % 3 == 0) {
            reference[other] = now + random.ahead() * 0.5;
            q.update(other, reference[other]);
        }
    }
}

TYPED_TEST(EventQueueTest, MatchesABruteForceReferenceWithLargeBuckets) {
    // 20 000 leaves: the ladder's buckets hold about 128 events, which it sorts by distributing
    // them over slices first. Bursts of events crowd a few slices.
    const int n = 20000;
    TypeParam q(n);
    RandomTimes random(n, 11);
    std::vector<double>& reference = random.times;
    for (int i = 0; i < n; ++i) reference[i] = 10.0 * random.ahead();
    q.assignAll([&](int i) { return reference[i]; });
    for (int step = 0; step < 20000; ++step) {
        const int expected = earliestOf(reference);
        ASSERT_EQ(q.minLeaf(), expected) << "step " << step;
        ASSERT_EQ(q.minTime(), reference[expected]);
        const double now = reference[expected];
        q.update(expected, reference[expected] = now + 10.0 * random.ahead());
        if (step % 1000 == 0)  // a burst: 300 events within a billionth of a mean spacing
            for (int k = 0; k < 300; ++k) {
                const int i = random.anyLeaf();
                q.update(i, reference[i] = now + 1e-3 + 1e-12 * random.ahead());
            }
        if (step % 4000 == 0)  // a crowd at one instant
            for (int k = 0; k < 100; ++k) {
                const int i = random.anyLeaf();
                q.update(i, reference[i] = now + 2e-3);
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

TYPED_TEST(EventQueueTest, FollowsRateChangesJumpsAndCrowds) {
    // What the ladder's adaptive width must survive, against a linear scan: the event rate
    // rising and falling a millionfold, a jump of 10^12 in time, hundreds of events at one
    // instant, and times near the largest doubles.
    const int n = 600;
    TypeParam q(n);
    RandomTimes random(n, 3);
    std::vector<double>& reference = random.times;
    for (int i = 0; i < n; ++i) q.update(i, reference[i] = random.ahead());
    for (int step = 0; step < 60000; ++step) {
        const double now = reference[earliestOf(reference)];
        if (step == 30000)  // a jump: everything far ahead
            for (int i = 0; i < n; ++i) q.update(i, reference[i] = now + 1e12 + random.ahead());
        if (step == 40000)  // a crowd at one instant
            for (int i = 0; i < n; i += 2) q.update(i, reference[i] = now + 1.0);
        if (step == 50000)  // near the top of the doubles
            for (int i = 0; i < n; ++i) q.update(i, reference[i] = 1e300 * (1.0 + 1e-3 * random.ahead()));
        const int expected = earliestOf(reference);
        ASSERT_EQ(q.minLeaf(), expected) << "step " << step;
        ASSERT_EQ(q.minTime(), reference[expected]) << "step " << step;
        const int phase = step / 10000;
        const double scale = phase == 1 ? 1e-6 : phase == 2 ? 1e3 : phase == 5 ? 1e297 : 1.0;
        const double at = reference[expected];
        q.update(expected, reference[expected] = at + random.ahead() * scale);
        if (step % 2 == 0) {
            const int other = random.anyLeaf();
            q.update(other, reference[other] = at + random.ahead() * scale * 0.5);
        }
    }
    for (int i = 0; i < n; ++i) q.update(i, kInfinity);
    EXPECT_EQ(q.minTime(), kInfinity);
}

TYPED_TEST(EventQueueTest, OrdersCrowdsCloserThanTheSmallestWidth) {
    // 200 times 1e-303 apart: a bucket cannot be narrowed to split them, and must not be
    // restarted over and over trying; likewise -inf times, which always sort first.
    const int n = 200;
    TypeParam q(n);
    q.assignAll([](int i) { return i * 1e-303; });
    for (int i = 0; i < n; ++i) {
        ASSERT_EQ(q.minLeaf(), i);
        q.update(i, kInfinity);
    }
    for (int i = 0; i < 130; ++i) q.update(i, -kInfinity);
    q.update(150, -1.0);
    EXPECT_EQ(q.minTime(), -kInfinity);
    EXPECT_EQ(q.minLeaf(), 0);
}

TYPED_TEST(EventQueueTest, RebuiltFromItsLeavesTimesAnswersAsBefore) {
    // What an engine's checkpoint relies on: a queue filed anew with assignAll from its leaves'
    // present times answers every later call as the queue with the whole history does (stale
    // entries, restarts, an adapted width and all), at ties too. Times on a coarse grid tie
    // often.
    const int n = 3000;
    TypeParam q(n);
    RandomTimes random(n, 17);
    std::vector<double>& times = random.times;
    const auto ahead = [&](double now) { return now + std::ceil(random.ahead() * 64.0) / 64.0; };
    for (int i = 0; i < n; ++i) q.update(i, times[i] = ahead(0.0));
    std::optional<TypeParam> rebuilt;
    for (int step = 0; step < 120000; ++step) {
        if (step == 40000) {
            rebuilt.emplace(n);
            rebuilt->assignAll([&](int i) { return times[i]; });
        }
        const int leaf = q.minLeaf();
        const double now = q.minTime();
        if (rebuilt) {
            ASSERT_EQ(rebuilt->minLeaf(), leaf) << "step " << step;
            ASSERT_EQ(rebuilt->minTime(), now) << "step " << step;
        }
        const auto set = [&](int i, double t) {
            times[i] = t;
            q.update(i, t);
            if (rebuilt) rebuilt->update(i, t);
        };
        set(leaf, step % 101 == 0 ? kInfinity : ahead(now));
        const int other = random.anyLeaf();
        if (step % 3 == 0) set(other, ahead(now));
    }
}

TEST(LadderQueue, DropsStaleEntriesWhileInOneBucket) {
    // Two leaves, one a million times faster: the queue stays in one bucket, and the slow
    // leaf's re-predictions beyond it would each leave a stale entry there for good.
    LadderQueue q(2);
    q.assignAll([](int i) { return i == 0 ? 0.0 : 1e6; });
    for (int step = 0; step < 200000; ++step) {
        ASSERT_EQ(q.minLeaf(), 0);
        const double now = q.minTime();
        q.update(0, now + 1e-3);
        q.update(1, now + 1e6);
    }
    EXPECT_LT(q.heldEntries(), 1000u);
}

TEST(LadderQueue, ListsTheNextEventsInOrder) {
    // nextUpcoming lists what minLeaf will give next, as long as nothing changes in between.
    const int n = 5000;
    LadderQueue q(n);
    RandomTimes random(n, 11);
    std::vector<double>& times = random.times;
    for (double& t : times) t = random.ahead();
    q.assignAll([&](int i) { return times[i]; });
    for (int round = 0; round < 50; ++round) {
        const int first = q.minLeaf();
        std::vector<int> listed;
        for (int leaf; (leaf = q.nextUpcoming(LadderQueue::kUpcomingHorizon)) >= 0;) listed.push_back(leaf);
        EXPECT_EQ(q.nextUpcoming(LadderQueue::kUpcomingHorizon), -1);  // each once
        EXPECT_EQ(q.minLeaf(), first);                                 // listing changes nothing
        ASSERT_LE(listed.size(), static_cast<std::size_t>(LadderQueue::kUpcomingHorizon));
        q.update(first, kInfinity);
        for (int leaf : listed) {
            ASSERT_EQ(q.minLeaf(), leaf) << "round " << round;
            q.update(leaf, kInfinity);
        }
        if (round % 10 == 0) {
            EXPECT_FALSE(listed.empty()) << "round " << round;
        }
    }
}

TEST(LadderQueue, KeepsStampsInTheCallersRecords) {
    // The engine's use: the stamps of all leaves but the last in its particle records, and the
    // records renumbered between assignAlls (a renumbering). Against a linear scan; the records'
    // stamp fields must be the ones in use.
    struct Record {
        double payload[3];
        std::uint32_t stamp = 0;
    };
    const int n = 3000;
    std::vector<Record> records(n - 1);
    LadderQueue q(n);
    q.keepStampsAt(&records[0].stamp, sizeof(Record), n - 1);
    RandomTimes random(n, 5);
    std::vector<double>& reference = random.times;
    for (double& t : reference) t = random.ahead();
    q.assignAll([&](int i) { return reference[i]; });
    for (int step = 0; step < 30000; ++step) {
        if (step % 10000 == 5000) {  // renumber: reverse the records (the last leaf stays)
            std::reverse(records.begin(), records.end());
            std::reverse(reference.begin(), reference.end() - 1);
            q.keepStampsAt(&records[0].stamp, sizeof(Record), n - 1);
            q.assignAll([&](int i) { return reference[i]; });
        }
        const int expected = earliestOf(reference);
        ASSERT_EQ(q.minLeaf(), expected) << "step " << step;
        ASSERT_EQ(q.minTime(), reference[expected]);
        const std::uint32_t before = expected < n - 1 ? records[expected].stamp : 0;
        q.update(expected, reference[expected] = reference[expected] + random.ahead());
        if (expected < n - 1) {
            ASSERT_NE(records[expected].stamp, before) << "the queue did not use the record's stamp";
        }
    }
}
