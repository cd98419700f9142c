#pragma once
/// A ladder queue (after Tang, Goh & Thng, ACM TOMACS 15, 175 (2005)) with lazy deletion, over a
/// fixed set of leaves, each holding at most one live event time.
///
/// Three tiers, each a plain array of (time, leaf, stamp) entries:
///  - the bottom: the events of the current bucket, sorted, read front to back, beside a small
///    binary heap for events filed into the current bucket after its sort;
///  - the rung: K buckets of width w from the origin on, each unsorted and only appended to
///    (32 entries at a time, from a stage: see file);
///  - the top: the events beyond the rung. When the rung runs dry, everything restarts at the
///    earliest event, with a width estimated from the events' density.
/// An update never looks for the leaf's old entry: it bumps the leaf's stamp, which makes every
/// older entry stale, and appends a new one. Stale entries are dropped when their bucket is
/// sorted or reaches the front. So an update touches the leaf's stamp and the tail of one bucket
/// (K lines, hot at small N; at large N the stage lets a batch's tail misses overlap), where a
/// calendar queue's touches the leaf record and the old and new buckets, scattered over memory;
/// and the events to come are known exactly (the sorted bottom), which
/// makes prefetching them precise (nextUpcoming). It replaced a bounded calendar queue (Paul
/// 2007), which was slower from N = 10^5 on (docs/performance.md).
///
/// The width adapts so a bucket holds about m_target live events.
///
/// Same interface as EventTree; ties are broken by the lower leaf index, so runs are
/// deterministic and identical to those with EventTree.
///
/// Answers. minLeaf and minTime give the least (time, leaf) over the leaves' latest finite
/// times, ties to the lower leaf, whatever the history of updates, stale entries and restarts:
///  - only live entries answer: an entry is live while its stamp is the leaf's, and every
///    update restamps the leaf, so a leaf's one live entry holds its latest time (none where it
///    is infinite);
///  - the tiers are ordered in time. An entry's place comes from rel = (time - origin) / width
///    (as (time - origin) * inverseWidth, monotone in time after rounding too); origin and width
///    change only in restart, which files every live entry anew. The bottom and the late heap
///    hold every entry with rel < current + 1, the rung's bucket b those with b <= rel < b + 1
///    (b > current, staged ones included, filed before a bucket is loaded), the top the rest.
///    So an entry outside the bottom and the heap is strictly later than every entry in them,
///    and equal times never lie in different tiers;
///  - the bottom is sorted by (time, leaf) (sortBottom's slices are monotone in time), the heap
///    gives its least (time, leaf), and settle answers with the lesser of the two fronts.
/// So two ladders whose leaves hold the same times answer the same from then on, one rebuilt
/// with assignAll included: the engine's checkpoints rely on it (Engine.cpp, "Checkpoints").

#include "sim/HugePages.hpp"
#include "sim/Vec.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace grainreel::sim {

class LadderQueue {
public:
    explicit LadderQueue(int leafCount = 0) { reset(leafCount); }

    /// Drops every event: all leaves at +infinity.
    void reset(int leafCount) {
        m_leafCount = leafCount;
        m_stamps.assign(leafCount, 0);
        m_outsideCount = 0;
        m_live = 0;
        // Small buckets while everything is in cache (their sort is cheap), large ones where it
        // is not (fewer bucket tails to keep hot): a power of two near N / 256 in [8, 2048].
        // The rung covers about 4 N events, but K stays at most 2048: the tails of the buckets
        // being filled must stay in cache. A new event lies about N events ahead; one beyond the
        // rung goes to the top, and each restart reads the stamp of every entry there, a random
        // line at large N. Sizes chosen by measurement on the hard-disk gas (docs/performance.md).
        m_target = 8;
        while (m_target < 2048 && m_target * 256 < leafCount) m_target <<= 1;
        m_crowded = 16 * m_target;
        std::int64_t buckets = 16;
        while (buckets < 2048 && buckets * m_target < 4 * static_cast<std::int64_t>(leafCount)) buckets <<= 1;
        m_rung.assign(buckets, {});
        setWidth(1.0);
        restart(0.0, {});
    }

    int leafCount() const { return m_leafCount; }

    /// Keeps the stamps of leaves 0 .. count - 1 outside the queue, at first + leaf * stride
    /// bytes: in the caller's per-leaf records, beside what the caller reads for an event
    /// anyway. An update or a pop then touches no line of its own for the stamp (3-4 lines
    /// fewer per collision at N = 10^6, where the memory system, not the arithmetic, sets the
    /// pace). The stamps there must be those the queue gave (or 0 before the first update),
    /// and the records moved only with assignAll after (which restarts every entry).
    void keepStampsAt(std::uint32_t* first, std::size_t stride, int count) {
        m_outside = reinterpret_cast<unsigned char*>(first);
        m_outsideStride = stride;
        m_outsideCount = std::min(count, m_leafCount);
        m_live = 0;
        for (int leaf = 0; leaf < m_leafCount; ++leaf) m_live += stampOf(leaf) & 1u;
    }

    void update(int leaf, double time) {
        const bool finite = time < kInfinity;  // NaN counts as never
        const std::uint32_t stamp = restamp(leaf, finite);
        if (finite) file(Entry{time, leaf, stamp});
        if (!m_minValid) return;
        if (leaf == m_minLeaf)
            m_minValid = false;
        else if (finite && (time < m_minTime || (time == m_minTime && leaf < m_minLeaf))) {
            m_minLeaf = leaf;
            m_minTime = time;
        }
    }

    /// Sets every leaf's time at once, e.g. after all events were predicted anew.
    template <class TimeOf>
    void assignAll(TimeOf timeOf) {
        std::vector<Entry> entries;
        entries.reserve(m_leafCount);
        double earliest = kInfinity, sum = 0.0;
        for (int i = 0; i < m_leafCount; ++i) {
            const double t = timeOf(i);
            const std::uint32_t stamp = restamp(i, t < kInfinity);
            if (!(t < kInfinity)) continue;
            entries.push_back(Entry{t, i, stamp});
            earliest = std::min(earliest, t);
            sum += t;
        }
        // Start with about m_target events per bucket: the mean look-ahead spread over the
        // events.
        if (entries.size() > 1) {
            const double spread = (sum / entries.size() - earliest) / entries.size() * 2.0 * m_target;
            if (spread > 0.0 && std::isfinite(spread)) setWidth(spread);
        }
        restart(std::isfinite(earliest) ? earliest : 0.0, std::move(entries));
    }

    int minLeaf() {
        settle();
        return m_minLeaf;
    }
    double minTime() {
        settle();
        return m_minTime;
    }

    /// The events about to come, one at a time, for prefetching: the entries after the front of
    /// the sorted bottom, up to `horizon` ahead of it, each once; -1 when none is left there. A
    /// hint only: stale entries are listed too, late arrivals and the next bucket are not.
    /// Entries ahead: the engine's last prefetch stage then runs some 12 events ahead.
    static constexpr int kUpcomingHorizon = 18;
    int nextUpcoming(int horizon) {
        m_cursor = std::max(m_cursor, m_head + 1);
        const std::size_t end = std::min(m_bottom.size(), m_head + 1 + static_cast<std::size_t>(horizon));
        return m_cursor < end ? m_bottom[m_cursor++].leaf : -1;
    }
    /// Entries held in all tiers, stale ones included (for tests: they must stay O(N)).
    std::size_t heldEntries() const {
        return m_bottom.size() - m_head + m_late.size() + static_cast<std::size_t>(m_inRung) + m_top.size();
    }

    /// Nothing to fetch for a stamp kept in the caller's record.
    void prefetch(int leaf) const {
        if (leaf >= m_outsideCount) __builtin_prefetch(&m_stamps[leaf]);
    }
    void prefetchUpdate(int leaf) const {
        if (leaf >= m_outsideCount) __builtin_prefetch(&m_stamps[leaf], 1);
    }

private:
    struct Entry {
        double time;
        std::int32_t leaf;
        std::uint32_t stamp;
    };
    // Function objects, not functions: std::sort and the heap then inline the comparison.
    struct Earlier {
        bool operator()(const Entry& a, const Entry& b) const {
            return a.time < b.time || (a.time == b.time && a.leaf < b.leaf);
        }
    };
    struct Later {
        bool operator()(const Entry& a, const Entry& b) const { return Earlier{}(b, a); }
    };
    static constexpr Earlier earlier{};
    static constexpr Later later{};
    std::uint32_t& stampOf(int leaf) {
        return leaf < m_outsideCount
                   ? *reinterpret_cast<std::uint32_t*>(m_outside + static_cast<std::size_t>(leaf) * m_outsideStride)
                   : m_stamps[leaf];
    }
    std::uint32_t stampOf(int leaf) const { return const_cast<LadderQueue*>(this)->stampOf(leaf); }
    bool live(const Entry& e) const { return stampOf(e.leaf) == e.stamp; }
    /// A new stamp for the leaf, which makes its older entries stale. The lowest bit says
    /// whether the leaf has a live entry (one array, so an update touches one line).
    std::uint32_t restamp(int leaf, bool finite) {
        std::uint32_t& stamp = stampOf(leaf);
        m_live += static_cast<std::int64_t>(finite) - static_cast<std::int64_t>(stamp & 1u);
        stamp = ((stamp + 2u) & ~1u) | static_cast<std::uint32_t>(finite);
        return stamp;
    }

    static constexpr std::uint64_t kAdaptEvery = 64;  ///< buckets between checks of the width

    void setWidth(double width) {
        // Bounded, so its inverse stays finite and a rescaling can always undo another.
        m_width = std::clamp(width, 1e-300, 1e307);
        m_inverseWidth = 1.0 / m_width;
    }
    /// Scales the width and restarts, unless the width is at its bound and cannot change: a
    /// restart with the same width would find the same crowd again, and again.
    void rescale(double factor) {
        const double before = m_width;
        setWidth(m_width * factor);
        if (m_width != before) restartFromEarliest();
    }

    /// Files an entry in the tier its time falls in.
    void file(const Entry& e) {
        const double rel = (e.time - m_origin) * m_inverseWidth;
        if (rel < static_cast<double>(m_current + 1)) {
            m_late.push_back(e);
            m_lateLatest = std::max(m_lateLatest, e.time);
            ++m_filedLate;
            std::push_heap(m_late.begin(), m_late.end(), later);
        } else if (rel < static_cast<double>(m_rung.size())) {
            // Staged, then filed in batches: appends to a bucket tail miss the caches at large
            // N, and a batch starts all of its misses before the first write.
            m_staged.push_back(Staged{e, static_cast<std::uint32_t>(rel)});
            ++m_inRung;
            if (m_staged.size() == kStagedBatch) fileStaged();
        } else {
            m_top.push_back(e);
        }
    }

    void fileStaged() {
        for (const Staged& s : m_staged) {
            const std::vector<Entry>& bucket = m_rung[s.bucket];
            __builtin_prefetch(bucket.data() + bucket.size(), 1);
        }
        for (const Staged& s : m_staged) m_rung[s.bucket].push_back(s.entry);
        m_staged.clear();
    }

    /// Empties every tier and files `entries` anew, with bucket 0 starting at origin.
    void restart(double origin, std::vector<Entry> entries) {
        m_staged.clear();
        for (auto& bucket : m_rung) bucket.clear();
        m_inRung = 0;
        m_top.clear();
        m_late.clear();
        m_lateLatest = -kInfinity;
        m_bottom.clear();
        m_head = m_cursor = 0;
        m_origin = origin;
        m_current = -1;  // no bucket sorted yet: the late heap holds anything before origin
        for (const Entry& e : entries) file(e);
        m_minValid = false;
    }

    /// Every live entry, from all tiers, for a restart.
    std::vector<Entry> liveEntries() const {
        std::vector<Entry> entries;
        entries.reserve(static_cast<std::size_t>(m_live));
        const auto keep = [&](const std::vector<Entry>& tier, std::size_t from) {
            for (std::size_t k = from; k < tier.size(); ++k)
                if (live(tier[k])) entries.push_back(tier[k]);
        };
        keep(m_bottom, m_head);
        keep(m_late, 0);
        keep(m_top, 0);
        for (const Staged& s : m_staged)
            if (live(s.entry)) entries.push_back(s.entry);
        for (const auto& bucket : m_rung) keep(bucket, 0);
        return entries;
    }

    /// Restarts at the earliest live event. With estimateWidth, the width is set anew from how
    /// densely the nearest live events follow each other (after a jump, the old width says
    /// nothing: the buckets it skipped were never seen).
    void restartFromEarliest(bool estimateWidth = false) {
        std::vector<Entry> entries = liveEntries();
        double earliest = kInfinity;
        for (const Entry& e : entries) earliest = std::min(earliest, e.time);
        if (estimateWidth && entries.size() > 1) {
            const std::size_t k = std::min<std::size_t>(entries.size() - 1, 16 * m_target);
            std::vector<double> times(entries.size());
            for (std::size_t i = 0; i < entries.size(); ++i) times[i] = entries[i].time;
            std::nth_element(times.begin(), times.begin() + k, times.end());
            const double spread = (times[k] - earliest) / double(k) * double(m_target);
            if (spread > 0.0) setWidth(spread);
        }
        restart(std::isfinite(earliest) ? earliest : m_origin, std::move(entries));
    }

    /// Sorts the next bucket into the bottom.
    void loadNextBucket() {
        fileStaged();
        ++m_current;
        std::vector<Entry>& bucket = m_rung[m_current];
        m_inRung -= static_cast<std::int64_t>(bucket.size());
        m_bottom.clear();
        for (const Entry& e : bucket)
            if (live(e)) m_bottom.push_back(e);
        bucket.clear();
        sortBottom();
        m_head = m_cursor = 0;
        adaptWidth();
    }

    /// Sorts the bottom by (time, leaf). Buckets of kDistributeFrom entries or more (N of about
    /// 10^4 and more) are first distributed over as many equal slices of the bucket's width as
    /// they hold entries, then each slice is sorted, mostly by insertion of its one to three
    /// entries: linear time, where std::sort's comparisons of random times are mispredicted
    /// half the time. The order is the same either way (docs/performance.md).
    void sortBottom() {
        const std::size_t n = m_bottom.size();
        if (n < kDistributeFrom) {
            std::sort(m_bottom.begin(), m_bottom.end(), earlier);
            return;
        }
        // Slices from the bucket's own times: the slice of a time never decreases with it.
        const double first = static_cast<double>(m_current), slices = static_cast<double>(n);
        m_sliceOf.resize(n);
        m_sliceStart.assign(n + 1, 0);
        for (std::size_t k = 0; k < n; ++k) {
            const double x = ((m_bottom[k].time - m_origin) * m_inverseWidth - first) * slices;
            const auto slice = static_cast<std::uint32_t>(std::clamp(x, 0.0, slices - 1.0));
            m_sliceOf[k] = slice;
            ++m_sliceStart[slice + 1];
        }
        for (std::size_t s = 1; s <= n; ++s) m_sliceStart[s] += m_sliceStart[s - 1];
        m_sorted.resize(n);
        for (std::size_t k = 0; k < n; ++k) m_sorted[m_sliceStart[m_sliceOf[k]]++] = m_bottom[k];
        // Now m_sliceStart[s] is where slice s ends. A crowded slice (events at one instant, a
        // burst) gets std::sort: insertion would be quadratic there.
        std::size_t begin = 0;
        for (std::size_t s = 0; s < n; ++s) {
            const std::size_t end = m_sliceStart[s];
            if (end - begin > kInsertionAtMost) {
                std::sort(m_sorted.begin() + begin, m_sorted.begin() + end, earlier);
            } else {
                for (std::size_t k = begin + 1; k < end; ++k) {
                    const Entry e = m_sorted[k];
                    std::size_t j = k;
                    for (; j > begin && earlier(e, m_sorted[j - 1]); --j) m_sorted[j] = m_sorted[j - 1];
                    m_sorted[j] = e;
                }
            }
            begin = end;
        }
        m_bottom.swap(m_sorted);
    }

    /// Every kAdaptEvery buckets, the width is scaled so a bucket holds about m_target
    /// live events, if it held under half or over twice that; at once if a bucket is crowded
    /// (the event rate rose sharply). A crowded bucket whose events are all at one instant
    /// cannot be split, and is left alone rather than restarted over and over.
    void adaptWidth() {
        // The events of a bucket: those sorted into the bottom and those filed after the sort.
        // Counting only the first would read a too wide bucket as a too narrow one.
        m_loadedLive += m_bottom.size() + m_filedLate;
        m_filedLate = 0;
        ++m_bucketsLoaded;
        const bool crowded = m_bottom.size() > m_crowded && m_bottom.back().time > m_bottom.front().time;
        if (!crowded && m_bucketsLoaded < kAdaptEvery) return;
        const double perBucket = crowded ? double(m_bottom.size()) : double(m_loadedLive) / double(m_bucketsLoaded);
        m_loadedLive = m_bucketsLoaded = 0;
        if (perBucket >= 0.5 * m_target && perBucket <= 2.0 * m_target) return;
        rescale(std::clamp(double(m_target) / perBucket, 1.0 / 1024, 1024.0));
    }

    void settle() {
        if (m_minValid) return;
        // Stale entries are dropped when their bucket is reached; should the queue stay in one
        // bucket for long (the rate rose sharply, and too few leaves crowd it to narrow it),
        // they would pile up in the tiers ahead. A restart keeps only the live ones: O(1) per
        // update, amortised.
        if (m_inRung + static_cast<std::int64_t>(m_top.size() + m_late.size()) >
            8 * m_live + static_cast<std::int64_t>(m_crowded))
            restartFromEarliest();
        while (true) {
            while (m_head < m_bottom.size() && !live(m_bottom[m_head])) ++m_head;
            while (!m_late.empty() && !live(m_late.front())) {
                std::pop_heap(m_late.begin(), m_late.end(), later);
                m_late.pop_back();
            }
            if (m_late.size() > m_crowded && m_lateLatest > m_late.front().time) {
                // The bucket in the bottom is far too wide: the events now go to the heap.
                const double before = m_width;
                rescale(std::max(1.0 / 1024, double(m_target) / double(m_late.size())));
                if (m_width != before) continue;
            }
            const bool inBottom = m_head < m_bottom.size();
            if (inBottom || !m_late.empty()) {
                const Entry& e = !inBottom                                                       ? m_late.front()
                                 : (m_late.empty() || earlier(m_bottom[m_head], m_late.front())) ? m_bottom[m_head]
                                                                                                 : m_late.front();
                m_minLeaf = e.leaf;
                m_minTime = e.time;
                m_minValid = true;
                return;
            }
            if (m_live == 0) {
                m_minLeaf = -1;
                m_minTime = kInfinity;
                m_minValid = true;
                return;
            }
            if (m_inRung == 0) {
                // The rung ran dry: the rest is in the top.
                restartFromEarliest(true);
                continue;
            }
            loadNextBucket();
        }
    }

    int m_leafCount = 0;
    std::int64_t m_target = 16;   ///< live events wanted per bucket
    std::size_t m_crowded = 256;  ///< a bucket this full is split at once
    /// Per leaf: the stamp of its one live entry. Wraps after 2^31 updates of one leaf, far
    /// more than one leaf sees while an entry of it waits in the rung or the top.
    LargeVector<std::uint32_t> m_stamps;
    unsigned char* m_outside = nullptr;  ///< keepStampsAt: where leaves below m_outsideCount keep theirs
    std::size_t m_outsideStride = 0;
    int m_outsideCount = 0;
    std::int64_t m_live = 0;  ///< leaves with a live entry

    std::vector<Entry> m_bottom;  ///< the current bucket, sorted
    // sortBottom's scratch, kept so its buffers are allocated once.
    static constexpr std::size_t kDistributeFrom = 32;
    static constexpr std::size_t kInsertionAtMost = 16;
    std::vector<Entry> m_sorted;
    std::vector<std::uint32_t> m_sliceOf;
    std::vector<std::uint32_t> m_sliceStart;
    std::size_t m_head = 0;            ///< the bottom's front
    std::size_t m_cursor = 0;          ///< nextUpcoming's place in the bottom
    std::vector<Entry> m_late;         ///< min-heap: filed into the current bucket after its sort
    double m_lateLatest = -kInfinity;  ///< the latest time the late heap took since the restart
    std::vector<std::vector<Entry>> m_rung;
    struct Staged {
        Entry entry;
        std::uint32_t bucket;
    };
    static constexpr std::size_t kStagedBatch = 32;  ///< 16 and 64 are no faster (docs/performance.md)
    std::vector<Staged> m_staged;                    ///< rung entries not yet in their buckets (fileStaged)
    std::int64_t m_inRung = 0;                       ///< entries in the rung, stale ones included
    std::vector<Entry> m_top;

    double m_width = 1.0;
    double m_inverseWidth = 1.0;
    double m_origin = 0.0;
    std::int64_t m_current = -1;                          ///< the bucket in the bottom
    std::uint64_t m_loadedLive = 0, m_bucketsLoaded = 0;  ///< since the width was last checked
    std::uint64_t m_filedLate = 0;                        ///< into the late heap, since the last sort

    bool m_minValid = false;
    int m_minLeaf = -1;
    double m_minTime = kInfinity;
};

}  // namespace grainreel::sim
