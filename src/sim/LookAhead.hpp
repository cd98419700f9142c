#pragma once
/// The event loop's look-ahead (ARCHITECTURE.md, "Look-ahead"): where the working set is far
/// larger than the caches, an event would wait on a dozen serial cache misses. The look-ahead
/// starts the misses of the events the queue lists next, in a pipeline of stages, and holds an
/// event's queue updates until the event is done, their misses started when they were made.
/// Prefetching is a hint: a wrong guess only costs bandwidth, so results are the same with it
/// or without it.
///
/// Everything here runs once an event and is inlined into the loop. The prefetching members
/// are always inlined, since GCC judges a function made only of prefetches pure and drops its
/// calls (tests/sim/PrefetchesCompiled.cmake checks that they are compiled). They read the
/// engine's records (Engine.hpp: Bodies of Body, with `event`; Extras of Extra, with `wrappedX`
/// and `wrappedZ`) and its cell grid, never write them.

#include "sim/CellGrid.hpp"
#include "sim/EventKind.hpp"

#include <array>
#include <cstdint>
#include <cstdlib>
#include <utility>

namespace grainreel::sim {

/// From this many particles on, the look-ahead is on: below, everything is in cache and the
/// pipeline would cost a few per cent (docs/performance.md).
inline constexpr int kLookAheadFrom = 30000;

class LookAhead {
public:
    explicit LookAhead(int particleCount = 0) : m_on(particleCount >= kLookAheadFrom) {}
    bool on() const { return m_on; }

    /// Starts the cache misses of the events to come (LadderQueue::nextUpcoming).
    template <class Queue, class Bodies, class Extras>
    [[gnu::always_inline]] void prefetchUpcoming(Queue& queue, const Bodies& bodies, const Extras& extra,
                                                 const CellGrid& grid, int count);

    /// Queue updates, batched from beginEvent to endEvent where the look-ahead is on: their
    /// cache misses (the stamps, the bucket tails) then overlap with each other and with the
    /// predictions instead of each stalling (docs/performance.md).
    void beginEvent() { m_deferring = m_on; }
    bool deferring() const { return m_deferring; }
    template <class Queue>
    void defer(const Queue& queue, int leaf, double time) {
        queue.prefetchUpdate(leaf);
        m_deferred[m_deferredCount++] = {leaf, time};
    }
    template <class Queue>
    void endEvent(Queue& queue) {
        m_deferring = false;
        for (int k = 0; k < m_deferredCount; ++k) queue.update(m_deferred[k].first, m_deferred[k].second);
        m_deferredCount = 0;
    }

private:
    /// The blocks of the 3x3 cells that particle i's next prediction will scan (wrapped): around
    /// its cell, or around the cell it is about to enter.
    template <class Bodies, class Extras>
    [[gnu::always_inline]] static std::array<const std::int32_t*, 9>
    upcomingNeighbourCells(const Bodies& bodies, const Extras& extra, const CellGrid& grid, int i);
    template <class Queue, class Bodies, class Extras>
    [[gnu::always_inline]] static void prefetchParticle(const Queue& queue, const Bodies& bodies, const Extras& extra,
                                                        int i) {
        __builtin_prefetch(&bodies[i]);
        __builtin_prefetch(&extra[i]);
        queue.prefetch(i);
    }
    /// The lines of 3x3 cell blocks (their rows).
    [[gnu::always_inline]] static void prefetchBlocks(const std::array<const std::int32_t*, 9>& blocks) {
        for (const std::int32_t* block : blocks) __builtin_prefetch(block);
    }
    /// The bodies of the members of `count` cell blocks.
    template <class Bodies>
    [[gnu::always_inline]] static void prefetchMembers(const Bodies& bodies, const CellGrid& grid,
                                                       const std::int32_t* const* blocks, int count);
    /// The partner's neighbours in the cells that are not around i.
    template <class Bodies, class Extras>
    [[gnu::always_inline]] static void prefetchPartnerNeighbours(const Bodies& bodies, const Extras& extra,
                                                                 const CellGrid& grid, int i, int partner);

    bool m_on = false;
    bool m_deferring = false;
    /// Queue updates of the event being carried out: at most two predictions of two events.
    std::array<std::pair<int, double>, 4> m_deferred{};
    int m_deferredCount = 0;
    static constexpr int kUpcoming = 16;
    std::array<std::int32_t, kUpcoming> m_upcoming{};  ///< the pipeline's particles
    std::uint32_t m_upcomingCount = 0;                 ///< particles that entered it so far
};

template <class Queue, class Bodies, class Extras>
inline void LookAhead::prefetchUpcoming(Queue& queue, const Bodies& bodies, const Extras& extra, const CellGrid& grid,
                                        int count) {
    // A pipeline over the events to come, as far ahead as the queue lists them: each stage
    // uses what the one before fetched. A particle's body and partner first; 3 particles
    // later, the cell rows; 3 more, the neighbours in them; 3 more, the partner's neighbours
    // that are not i's. Up to 2 per event, to refill it after the queue moved on to a new
    // bucket. The distances and stages are the fastest measured (docs/performance.md).
    constexpr int kHorizon = Queue::kUpcomingHorizon, kPerEvent = 2, kB = 3, kC = 6, kD = 9;
    static_assert(kD < kUpcoming);
    for (int n = 0; n < kPerEvent; ++n) {
        const int leaf = queue.nextUpcoming(kHorizon);
        if (leaf < 0) return;
        const std::uint32_t at = m_upcomingCount++;
        m_upcoming[at % kUpcoming] = leaf < count ? leaf : -1;  // not the schedule of actions
        if (leaf < count) prefetchParticle(queue, bodies, extra, leaf);
        // The particle that entered the pipeline `stage` places before this one, or -1.
        const auto entered = [&](std::uint32_t stage) {
            return at >= stage ? m_upcoming[(at - stage) % kUpcoming] : -1;
        };
        if (const int i = entered(kB); i >= 0) {
            prefetchBlocks(upcomingNeighbourCells(bodies, extra, grid, i));
            const std::int32_t event = bodies[i].event;
            if (event >= 0) prefetchParticle(queue, bodies, extra, event);
        }
        if (const int i = entered(kC); i >= 0) {
            const auto blocks = upcomingNeighbourCells(bodies, extra, grid, i);
            prefetchMembers(bodies, grid, blocks.data(), 9);
            // Around the partner's present cell, where its prediction after the collision
            // scans (and the fourth stage fetches): its own next event, a crossing perhaps,
            // will not happen.
            if (const std::int32_t partner = bodies[i].event; partner >= 0)
                prefetchBlocks(grid.neighbourhood(extra[partner].wrappedX, extra[partner].wrappedZ));
        }
        if (const int i = entered(kD); i >= 0)
            if (const std::int32_t partner = bodies[i].event; partner >= 0)
                prefetchPartnerNeighbours(bodies, extra, grid, i, partner);
    }
}

template <class Bodies, class Extras>
inline std::array<const std::int32_t*, 9> LookAhead::upcomingNeighbourCells(const Bodies& bodies, const Extras& extra,
                                                                            const CellGrid& grid, int i) {
    // A cell crossing is followed by a prediction in the cell entered: its neighbourhood is the
    // one to fetch (docs/performance.md).
    int wx = extra[i].wrappedX, wz = extra[i].wrappedZ;
    if (const std::int32_t e = bodies[i].event; eventKind(e) == EventKind::Crossing) {
        const int direction = crossingDirection(e);
        if (direction < 2)
            wx = grid.x().wrap(wx + (direction == 0 ? -1 : 1));
        else
            wz = grid.z().wrap(wz + (direction == 2 ? -1 : 1));
    }
    return grid.neighbourhood(wx, wz);
}

template <class Bodies>
inline void LookAhead::prefetchMembers(const Bodies& bodies, const CellGrid& grid, const std::int32_t* const* blocks,
                                       int count) {
    if (grid.blockSize() != CellGrid::kInitialBlock) {
        for (int b = 0; b < count; ++b)
            for (int k = 0; k < grid.occupancyOf(blocks[b]); ++k) __builtin_prefetch(&bodies[blocks[b][k]]);
        return;
    }
    // Gathered first, as the neighbour scan does, then one loop: a loop per block of 0-3
    // members mispredicts its exit in most blocks.
    std::array<std::int32_t, 9 * CellGrid::kInitialBlock> members;
    const int gathered = CellGrid::gatherInitialBlocks(blocks, count, members.data());
    for (int k = 0; k < gathered; ++k) __builtin_prefetch(&bodies[members[k]]);
}

template <class Bodies, class Extras>
inline void LookAhead::prefetchPartnerNeighbours(const Bodies& bodies, const Extras& extra, const CellGrid& grid, int i,
                                                 int partner) {
    // Only the partner's cells that are not around i: those were fetched for i already.
    const auto& xi = extra[i];
    const auto& xj = extra[partner];
    const auto offset = [](const CellGrid::Axis& axis, int from, int to) {
        int d = to - from;
        if (d > axis.count / 2)
            d -= axis.count;
        else if (d < -axis.count / 2)
            d += axis.count;
        return d;
    };
    const int ox = offset(grid.x(), xi.wrappedX, xj.wrappedX), oz = offset(grid.z(), xi.wrappedZ, xj.wrappedZ);
    const auto blocks = grid.neighbourhood(xj.wrappedX, xj.wrappedZ);
    std::array<const std::int32_t*, 9> chosen;
    int count = 0;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            chosen[count] = blocks[3 * r + c];
            count += std::abs(ox + c - 1) > 1 || std::abs(oz + r - 1) > 1;
        }
    prefetchMembers(bodies, grid, chosen.data(), count);
}

}  // namespace grainreel::sim
