#pragma once
/// A complete binary tournament tree over a fixed set of leaves, each holding one event time:
/// the root holds the earliest. Updating one leaf costs O(log n) comparisons and stops early as
/// soon as an ancestor's winner is unchanged, which in an event-driven run is usually within a few
/// levels. Ties are broken by the lower leaf index, so runs are deterministic.
/// Every inner node holds the earlier of its children (an update stops only where a node's
/// winner is unchanged, and then so are its ancestors'), so minLeaf and minTime are the least
/// (time, leaf) of the leaves' present times, however they were reached: a tree rebuilt with
/// assignAll from the same times answers the same (the engine's checkpoints rely on it).
///
/// Chosen over a binary heap with a position index: the tree never moves entries, so an update
/// touches one root-ward path of 16-byte nodes and needs no index bookkeeping.

#include "sim/Vec.hpp"

#include <cstdint>
#include <vector>

namespace grainreel::sim {

class EventTree {
public:
    explicit EventTree(int leafCount = 0) { reset(leafCount); }

    /// Drops every event: all leaves at +infinity.
    void reset(int leafCount) {
        m_leafCount = leafCount;
        m_base = 1;
        while (m_base < static_cast<std::size_t>(leafCount)) m_base <<= 1;
        m_nodes.assign(2 * static_cast<std::size_t>(m_base), Node{kInfinity, -1});
        for (int i = 0; i < leafCount; ++i) m_nodes[m_base + i].leaf = i;
        rebuild();
    }

    int leafCount() const { return m_leafCount; }
    double time(int leaf) const { return m_nodes[m_base + leaf].time; }

    /// Sets a leaf's time and restores the winners on its path to the root.
    void update(int leaf, double time) {
        std::size_t k = m_base + static_cast<std::size_t>(leaf);
        m_nodes[k].time = time;
        for (k >>= 1; k >= 1; k >>= 1) {
            const Node& winner = earlier(m_nodes[2 * k], m_nodes[2 * k + 1]);
            if (winner.time == m_nodes[k].time && winner.leaf == m_nodes[k].leaf) break;
            m_nodes[k] = winner;
        }
    }

    /// Sets every leaf's time at once (O(n)), e.g. after all events were predicted anew.
    template <class TimeOf>
    void assignAll(TimeOf timeOf) {
        for (int i = 0; i < m_leafCount; ++i) m_nodes[m_base + i].time = timeOf(i);
        rebuild();
    }

    /// No look-ahead: the tree has no cheap list of the events to come (see LadderQueue).
    static constexpr int kUpcomingHorizon = 0;
    int nextUpcoming(int) { return -1; }
    void prefetch(int) const {}
    void prefetchUpdate(int) const {}
    int minLeaf() const { return m_nodes[1].leaf; }
    double minTime() const { return m_nodes[1].time; }

private:
    struct Node {
        double time;
        std::int32_t leaf;
    };

    static const Node& earlier(const Node& a, const Node& b) {
        if (a.time < b.time) return a;
        if (b.time < a.time) return b;
        // Equal times (or both infinite): lower index; padding leaves (-1) lose.
        if (a.leaf < 0) return b;
        if (b.leaf < 0) return a;
        return a.leaf < b.leaf ? a : b;
    }

    void rebuild() {
        for (std::size_t k = m_base - 1; k >= 1; --k) m_nodes[k] = earlier(m_nodes[2 * k], m_nodes[2 * k + 1]);
    }

    int m_leafCount = 0;
    std::size_t m_base = 1;
    std::vector<Node> m_nodes;
};

}  // namespace grainreel::sim
