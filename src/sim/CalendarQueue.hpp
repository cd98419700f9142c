#pragma once
/// A bounded calendar queue (after Paul, J. Comput. Phys. 221, 615 (2007)) over a fixed set of
/// leaves, each holding one event time. Events are kept in buckets of width w; buckets beyond the
/// current window of B buckets wait in an overflow list that is redistributed when the window
/// moves on. Insertion and removal are O(1); finding the earliest event scans only the current
/// bucket. w adapts to the run: it is halved when buckets hold too many events and doubled when
/// the search passes too many empty ones.
///
/// A bucket is one half cache line: up to kInline leaf numbers in an array, further ones in a
/// linked spill list (rare). Filing or removing an event touches the bucket's line and the
/// leaf's own, not its list neighbours' (as linked buckets do), and the buckets ahead of the
/// search are in memory order, so their events can be listed for prefetching (nextUpcoming).
///
/// Same interface as EventTree; ties are broken by the lower leaf index, so runs are
/// deterministic and identical to those with EventTree.

#include "sim/HugePages.hpp"
#include "sim/Vec.hpp"

#include <cmath>
#include <cstdint>
#include <vector>

namespace grainreel::sim {

class CalendarQueue {
public:
    explicit CalendarQueue(int leafCount = 0) { reset(leafCount); }

    void reset(int leafCount) {
        m_leafCount = leafCount;
        m_leaves.assign(leafCount, Leaf{});
        m_bucketCount = 16;
        while (m_bucketCount < static_cast<std::int64_t>(leafCount)) m_bucketCount <<= 1;
        m_buckets.assign(m_bucketCount, Bucket{});
        setWidth(1.0);
        rebuild(0.0);
    }

    int leafCount() const { return m_leafCount; }
    double time(int leaf) const { return m_leaves[leaf].time; }

    void update(int leaf, double time) {
        unlink(leaf);
        m_leaves[leaf].time = time;
        link(leaf);
        if (!m_minValid) return;
        if (leaf == m_minLeaf) {
            if (time <= m_minTime) m_minTime = time;  // still the earliest
            else m_minValid = false;
        } else if (time < m_minTime || (time == m_minTime && leaf < m_minLeaf)) {
            m_minLeaf = leaf;
            m_minTime = time;
        }
    }

    template <class TimeOf> void assignAll(TimeOf timeOf) {
        double earliest = kInfinity, sum = 0.0;
        int finite = 0;
        for (int i = 0; i < m_leafCount; ++i) {
            const double t = m_leaves[i].time = timeOf(i);
            if (std::isfinite(t)) {
                earliest = std::min(earliest, t);
                sum += t;
                ++finite;
            }
        }
        // Start with about one event per bucket: the mean look-ahead spread over the events.
        if (finite > 1) {
            const double spread = (sum / finite - earliest) / finite * 2.0;
            if (spread > 0.0 && std::isfinite(spread)) setWidth(spread);
        }
        rebuild(std::isfinite(earliest) ? earliest : 0.0);
    }

    int minLeaf() {
        ensureMin();
        return m_minLeaf;
    }
    double minTime() {
        ensureMin();
        return m_minTime;
    }

    /// The events about to come, one at a time, for prefetching: the leaves filed in the
    /// buckets after the current one, up to `horizon` buckets ahead, each once; -1 when none is
    /// left within the horizon. A hint only (spilled leaves are left out).
    int nextUpcoming(int horizon) {
        if (m_cursor <= m_current) {
            m_cursor = m_current + 1;
            m_cursorIndex = 0;
        }
        const std::int64_t end = std::min<std::int64_t>(m_current + horizon, m_windowEnd);
        for (; m_cursor < end; ++m_cursor, m_cursorIndex = 0) {
            const Bucket& b = m_buckets[m_cursor & (m_bucketCount - 1)];
            if (m_cursorIndex < b.count) return b.leaves[m_cursorIndex++];
        }
        return -1;
    }
    void prefetch(int leaf) const { __builtin_prefetch(&m_leaves[leaf]); }
    /// Starts the misses of update(leaf, time): the leaf and the bucket it will be filed in.
    void prefetchUpdate(int leaf, double time) const {
        __builtin_prefetch(&m_leaves[leaf]);
        const double rel = (time - m_origin) * m_inverseWidth;
        if (rel >= static_cast<double>(m_current) && rel < static_cast<double>(m_windowEnd))
            __builtin_prefetch(&m_buckets[static_cast<std::int64_t>(rel) & (m_bucketCount - 1)]);
    }
    /// Starts the miss of the bucket a leaf is filed in now (its removal in update).
    void prefetchFiled(int leaf) const {
        const Leaf& l = m_leaves[leaf];
        if (l.where == kInBucket || l.where == kSpilled) __builtin_prefetch(&m_buckets[l.slot]);
    }

private:
    // Where a leaf is filed.
    static constexpr std::int32_t kNone = 0;      // infinite time: not queued
    static constexpr std::int32_t kInBucket = 1;  // in its bucket's array
    static constexpr std::int32_t kSpilled = 2;   // in its bucket's spill list
    static constexpr std::int32_t kOverflow = 3;  // beyond the current window

    static constexpr int kInline = 6;

    // Tuning of the adaptive width: wanted events examined and empty buckets passed per search.
    // Measured: 3 events is 4-7% faster than 6 at N = 10^3-10^4 (with linked buckets, where
    // every scanned event was a cache miss, 6 had been best); 2 thrashes the width at 10^6.
    static constexpr double kMaxScannedPerSearch = 3.0;
    static constexpr double kMaxEmptyPerSearch = 6.0;

    void link(int leaf) {
        Leaf& l = m_leaves[leaf];
        const double t = l.time;
        if (!std::isfinite(t)) {
            l.where = kNone;
            return;
        }
        const double rel = (t - m_origin) * m_inverseWidth;
        if (rel >= static_cast<double>(m_windowEnd)) {
            l.where = kOverflow;
            pushFront(m_overflow, leaf);
            return;
        }
        // Earlier than the current bucket (round-off): file it in the current one, which the
        // search scans in full, so it is still found first.
        const std::int64_t bucket = rel < static_cast<double>(m_current) ? m_current : static_cast<std::int64_t>(rel);
        const auto slot = static_cast<std::int32_t>(bucket & (m_bucketCount - 1));
        Bucket& b = m_buckets[slot];
        l.slot = slot;
        ++m_inWindow;
        if (b.count < kInline) {
            l.where = kInBucket;
            b.leaves[b.count++] = leaf;
        } else {
            l.where = kSpilled;
            pushFront(b.spill, leaf);
        }
    }

    void unlink(int leaf) {
        Leaf& l = m_leaves[leaf];
        switch (l.where) {
        case kNone: return;
        case kOverflow: removeFromList(m_overflow, leaf); break;
        case kSpilled:
            removeFromList(m_buckets[l.slot].spill, leaf);
            --m_inWindow;
            break;
        default: {
            Bucket& b = m_buckets[l.slot];
            int k = 0;
            while (b.leaves[k] != leaf) ++k;
            b.leaves[k] = b.leaves[--b.count];
            --m_inWindow;
        }
        }
        l.where = kNone;
    }

    void pushFront(std::int32_t& head, int leaf) {
        Leaf& l = m_leaves[leaf];
        l.prev = -1;
        l.next = head;
        if (head >= 0) m_leaves[head].prev = leaf;
        head = leaf;
    }
    void removeFromList(std::int32_t& head, int leaf) {
        const Leaf& l = m_leaves[leaf];
        if (l.prev >= 0) m_leaves[l.prev].next = l.next;
        else head = l.next;
        if (l.next >= 0) m_leaves[l.next].prev = l.prev;
    }

    void setWidth(double width) {
        m_width = width;
        m_inverseWidth = 1.0 / width;
    }

    void rebuild(double origin) {
        m_origin = origin;
        m_current = 0;
        m_cursor = 0;
        m_windowEnd = m_bucketCount;
        std::fill(m_buckets.begin(), m_buckets.end(), Bucket{});
        m_overflow = -1;
        m_inWindow = 0;
        for (int i = 0; i < m_leafCount; ++i) {
            m_leaves[i].where = kNone;
            link(i);
        }
        m_minValid = false;
        m_searches = m_scanned = m_empty = 0;
    }

    /// Moves the window on by B buckets: overflow events that now fall inside are filed.
    void nextWindow() {
        m_windowEnd += m_bucketCount;
        for (std::int32_t i = m_overflow, next; i >= 0; i = next) {
            next = m_leaves[i].next;
            if ((m_leaves[i].time - m_origin) * m_inverseWidth < static_cast<double>(m_windowEnd)) {
                unlink(i);
                link(i);
            }
        }
        adaptWidth();
    }

    void adaptWidth() {
        if (m_searches < 64) return;
        const double scanned = double(m_scanned) / m_searches, empty = double(m_empty) / m_searches;
        double factor = 1.0;
        if (scanned > kMaxScannedPerSearch) factor = 0.5;
        else if (empty > kMaxEmptyPerSearch && scanned < 2.0) factor = 2.0;
        m_searches = m_scanned = m_empty = 0;
        if (factor == 1.0) return;
        const double origin = m_origin + static_cast<double>(m_current) * m_width;
        setWidth(m_width * factor);
        rebuild(origin);
    }

    void ensureMin() {
        if (m_minValid) return;
        ++m_searches;
        while (true) {
            if (m_inWindow == 0) {
                if (m_overflow < 0) {
                    m_minLeaf = -1;
                    m_minTime = kInfinity;
                    m_minValid = true;
                    return;
                }
                // Nothing left in this window: jump straight to the earliest overflow event.
                double earliest = kInfinity;
                for (std::int32_t i = m_overflow; i >= 0; i = m_leaves[i].next)
                    earliest = std::min(earliest, m_leaves[i].time);
                const auto bucket = static_cast<std::int64_t>((earliest - m_origin) * m_inverseWidth);
                if (bucket > m_current + 4 * m_bucketCount) {
                    rebuild(earliest);  // far ahead: restart the calendar there
                    continue;
                }
                m_current = bucket - (bucket % m_bucketCount);
                m_windowEnd = m_current;
                nextWindow();
                continue;
            }
            const Bucket& b = m_buckets[m_current & (m_bucketCount - 1)];
            std::int32_t best = -1;
            double bestTime = kInfinity;
            const auto consider = [&](std::int32_t i) {
                const double t = m_leaves[i].time;
                if (t < bestTime || (t == bestTime && i < best)) {
                    best = i;
                    bestTime = t;
                }
            };
            for (int k = 0; k < b.count; ++k) consider(b.leaves[k]);
            m_scanned += b.count;
            for (std::int32_t i = b.spill; i >= 0; i = m_leaves[i].next) {
                consider(i);
                ++m_scanned;
            }
            if (best >= 0) {
                m_minLeaf = best;
                m_minTime = bestTime;
                m_minValid = true;
                return;
            }
            ++m_empty;
            if (++m_current == m_windowEnd) nextWindow();
        }
    }

    /// A leaf's time and links share a cache line (32 B, so no leaf straddles two): an update
    /// touches one line per leaf.
    struct alignas(32) Leaf {
        double time = kInfinity;
        std::int32_t where = kNone;
        std::int32_t slot = 0;   ///< its bucket, when in one
        std::int32_t next = -1;  ///< spill or overflow list
        std::int32_t prev = -1;
    };
    struct alignas(32) Bucket {
        std::int32_t count = 0;
        std::int32_t spill = -1;
        std::int32_t leaves[kInline] = {};
    };
    int m_leafCount = 0;
    LargeVector<Leaf> m_leaves;
    LargeVector<Bucket> m_buckets;
    std::int32_t m_overflow = -1;
    std::int64_t m_bucketCount = 16;
    double m_width = 1.0;
    double m_inverseWidth = 1.0;  ///< 1 / m_width: filing an event multiplies (measured faster)
    double m_origin = 0.0;
    std::int64_t m_current = 0;    ///< absolute number of the bucket being searched
    std::int64_t m_windowEnd = 0;  ///< first absolute bucket beyond the window
    std::int64_t m_inWindow = 0;
    std::int64_t m_cursor = 0;     ///< nextUpcoming's place: a bucket and a place in it
    int m_cursorIndex = 0;
    bool m_minValid = false;
    int m_minLeaf = -1;
    double m_minTime = kInfinity;
    std::uint64_t m_searches = 0, m_scanned = 0, m_empty = 0;
};

} // namespace grainreel::sim
