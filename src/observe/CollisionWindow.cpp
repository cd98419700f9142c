#include "observe/CollisionWindow.hpp"

#include <stdexcept>

namespace grainreel::observe {

CollisionWindow::CollisionWindow(int particleCount, double window)
    : m_window(window), m_counts(particleCount, 0) {
    if (!(window > 0.0)) throw std::invalid_argument("CollisionWindow: window must be > 0");
}

void CollisionWindow::onCollision(const sim::CollisionEvent& e) {
    m_log.push_back({e.time, e.particle});
    ++m_counts[e.particle];
    if (e.partner >= 0) {
        m_log.push_back({e.time, e.partner});
        ++m_counts[e.partner];
    }
}

const std::vector<int>& CollisionWindow::countsAt(double t) {
    const double expired = t - m_window;  // entries at or before this time have left (t - W, t]
    while (!m_log.empty() && m_log.front().time <= expired) {
        --m_counts[m_log.front().particle];
        m_log.pop_front();
    }
    return m_counts;
}

VelocityChangeWindow::VelocityChangeWindow(std::vector<double> masses, double interval)
    : m_interval(interval), m_masses(std::move(masses)), m_sums(m_masses.size(), sim::Vec2::Zero()),
      m_entries(m_masses.size(), 0) {
    if (!(interval > 0.0)) throw std::invalid_argument("VelocityChangeWindow: interval must be > 0");
}

void VelocityChangeWindow::add(double time, int particle, const sim::Vec2& change) {
    m_log.push_back({time, particle, change});
    m_sums[particle] += change;
    ++m_entries[particle];
}

void VelocityChangeWindow::onCollision(const sim::CollisionEvent& e) {
    add(e.time, e.particle, e.impulse / m_masses[e.particle]);
    if (e.partner >= 0) add(e.time, e.partner, -e.impulse / m_masses[e.partner]);
}

const std::vector<sim::Vec2>& VelocityChangeWindow::changesAt(double t) {
    const double expired = t - m_interval;
    while (!m_log.empty() && m_log.front().time <= expired) {
        const Entry& e = m_log.front();
        // Exactly zero once a particle has no collision left in the window, so round-off from
        // adding and removing does not accumulate over a long run.
        if (--m_entries[e.particle] == 0) m_sums[e.particle] = sim::Vec2::Zero();
        else m_sums[e.particle] -= e.change;
        m_log.pop_front();
    }
    return m_sums;
}

} // namespace grainreel::observe
