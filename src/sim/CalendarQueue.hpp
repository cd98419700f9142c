#pragma once
/// A bounded calendar queue (after Paul, J. Comput. Phys. 221, 615 (2007)) over a fixed set of
/// leaves, each holding one event time. Events are kept in buckets of width w in unsorted
/// doubly-linked lists; buckets beyond the current window of B buckets wait in an overflow list
/// that is redistributed when the window moves on. Insertion and removal are O(1); finding the
/// earliest event scans only the current bucket. w adapts to the run: it is halved when buckets
/// hold too many events and doubled when the search passes too many empty ones.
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
        while (m_bucketCount < 2 * static_cast<std::int64_t>(leafCount)) m_bucketCount <<= 1;
        m_head.assign(m_bucketCount, -1);
        m_overflow = -1;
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

private:
    static constexpr std::int32_t kNone = -1;      // infinite time: not queued
    static constexpr std::int32_t kOverflow = -2;  // beyond the current window

    // Tuning of the adaptive width: wanted events examined and empty buckets passed per search.
    static constexpr double kMaxScannedPerSearch = 6.0;
    static constexpr double kMaxEmptyPerSearch = 6.0;

    void link(int leaf) {
        Leaf& l = m_leaves[leaf];
        const double t = l.time;
        if (!std::isfinite(t)) {
            l.slot = kNone;
            return;
        }
        const double rel = (t - m_origin) * m_inverseWidth;
        std::int32_t* head;
        if (rel >= static_cast<double>(m_windowEnd)) {
            l.slot = kOverflow;
            head = &m_overflow;
        } else {
            // Earlier than the current bucket (round-off): file it in the current one, which the
            // search scans in full, so it is still found first.
            const std::int64_t bucket = rel < static_cast<double>(m_current) ? m_current : static_cast<std::int64_t>(rel);
            const auto slot = static_cast<std::int32_t>(bucket & (m_bucketCount - 1));
            l.slot = slot;
            head = &m_head[slot];
            ++m_inWindow;
        }
        l.prev = -1;
        l.next = *head;
        if (*head >= 0) m_leaves[*head].prev = leaf;
        *head = leaf;
    }

    void unlink(int leaf) {
        Leaf& l = m_leaves[leaf];
        if (l.slot == kNone) return;
        std::int32_t& head = (l.slot == kOverflow) ? m_overflow : m_head[l.slot];
        if (l.slot != kOverflow) --m_inWindow;
        if (l.prev >= 0) m_leaves[l.prev].next = l.next;
        else head = l.next;
        if (l.next >= 0) m_leaves[l.next].prev = l.prev;
        l.slot = kNone;
    }

    void setWidth(double width) {
        m_width = width;
        m_inverseWidth = 1.0 / width;
    }

    void rebuild(double origin) {
        m_origin = origin;
        m_current = 0;
        m_windowEnd = m_bucketCount;
        std::fill(m_head.begin(), m_head.end(), -1);
        m_overflow = -1;
        m_inWindow = 0;
        for (int i = 0; i < m_leafCount; ++i) link(i);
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
            const auto slot = static_cast<std::int32_t>(m_current & (m_bucketCount - 1));
            std::int32_t best = -1;
            double bestTime = kInfinity;
            for (std::int32_t i = m_head[slot]; i >= 0; i = m_leaves[i].next) {
                ++m_scanned;
                const double t = m_leaves[i].time;
                if (t < bestTime || (t == bestTime && i < best)) {
                    best = i;
                    bestTime = t;
                }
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

    /// A leaf's time and links share a cache line: an update touches one line per leaf.
    struct Leaf {
        double time = kInfinity;
        std::int32_t slot = kNone;
        std::int32_t next = -1;
        std::int32_t prev = -1;
    };
    int m_leafCount = 0;
    LargeVector<Leaf> m_leaves;
    LargeVector<std::int32_t> m_head;
    std::int32_t m_overflow = -1;
    std::int64_t m_bucketCount = 16;
    double m_width = 1.0;
    double m_inverseWidth = 1.0;  ///< 1 / m_width: filing an event multiplies (measured faster)
    double m_origin = 0.0;
    std::int64_t m_current = 0;    ///< absolute number of the bucket being searched
    std::int64_t m_windowEnd = 0;  ///< first absolute bucket beyond the window
    std::int64_t m_inWindow = 0;
    bool m_minValid = false;
    int m_minLeaf = -1;
    double m_minTime = kInfinity;
    std::uint64_t m_searches = 0, m_scanned = 0, m_empty = 0;
};

} // namespace grainreel::sim
