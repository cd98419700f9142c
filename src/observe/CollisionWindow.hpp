#pragma once
/// Sliding-window observers for pictures, built only when a picture asks for them:
///  - CollisionWindow: collisions of each particle (with particles and walls) in (t - W, t],
///    the paper's N_c per millisecond for W = 1 ms (Luding et al., Figs. 1 and 4);
///  - VelocityChangeWindow: each particle's velocity change from collisions in (t - dt, t], which
///    is v(t) - v(t - dt) with gravity removed, the paper's Delta v (Fig. 7b).
/// Both keep a log of the window's collisions and running per-particle totals, so a query costs
/// only the entries that left the window. Query times must not decrease.

#include "sim/BinaryState.hpp"
#include "sim/Engine.hpp"

#include <deque>
#include <vector>

namespace grainreel::observe {

class CollisionWindow : public sim::CollisionObserver {
public:
    CollisionWindow(int particleCount, double window);
    void onCollision(const sim::CollisionEvent& event) override;
    /// Per input index: collisions in (t - window, t].
    const std::vector<int>& countsAt(double t);
    double window() const { return m_window; }
    /// Checkpoints (sim/BinaryState.hpp): everything but the constructor's arguments.
    void writeState(sim::StateWriter& out) const;
    /// Into an object built with the same constructor arguments. Throws std::runtime_error
    /// ("checkpoint: ...") for a stream that is not this observer's or is of another size.
    void readState(sim::StateReader& in);

private:
    struct Entry {
        double time;
        int particle;
    };
    double m_window;
    std::deque<Entry> m_log;
    std::vector<int> m_counts;
};

class VelocityChangeWindow : public sim::CollisionObserver {
public:
    /// masses: per input index (Delta v = Delta P / m).
    VelocityChangeWindow(std::vector<double> masses, double interval);
    void onCollision(const sim::CollisionEvent& event) override;
    /// Per input index: the summed collisional velocity change in (t - interval, t].
    const std::vector<sim::Vec2>& changesAt(double t);
    double interval() const { return m_interval; }
    /// Checkpoints (sim/BinaryState.hpp): everything but the constructor's arguments.
    void writeState(sim::StateWriter& out) const;
    /// Into an object built with the same constructor arguments. Throws std::runtime_error
    /// ("checkpoint: ...") for a stream that is not this observer's or is of another size.
    void readState(sim::StateReader& in);

private:
    struct Entry {
        double time;
        int particle;
        sim::Vec2 change;
    };
    void add(double time, int particle, const sim::Vec2& change);
    double m_interval;
    std::vector<double> m_masses;
    std::deque<Entry> m_log;
    std::vector<sim::Vec2> m_sums;
    std::vector<int> m_entries;  ///< per particle: entries in the window (resets the sum to 0 when none)
};

}  // namespace grainreel::observe
