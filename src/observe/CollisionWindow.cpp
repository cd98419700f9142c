#include "observe/CollisionWindow.hpp"

#include <stdexcept>

namespace grainreel::observe {

CollisionWindow::CollisionWindow(int particleCount, double window) : m_window(window), m_counts(particleCount, 0) {
    if (!(window > 0.0)) throw std::invalid_argument("CollisionWindow: window must be > 0");
}

void CollisionWindow::onCollision(const sim::CollisionEvent& e) {
    // Entries leave as time passes even when nobody asks (a movie that ended): the log holds
    // one window's collisions, whatever the run's length.
    countsAt(e.time);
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
    changesAt(e.time);  // one interval's changes are kept, whatever the run's length
    add(e.time, e.particle, e.impulse / m_masses[e.particle]);
    if (e.partner >= 0) add(e.time, e.partner, -e.impulse / m_masses[e.partner]);
}

const std::vector<sim::Vec2>& VelocityChangeWindow::changesAt(double t) {
    const double expired = t - m_interval;
    while (!m_log.empty() && m_log.front().time <= expired) {
        const Entry& e = m_log.front();
        // Exactly zero once a particle has no collision left in the window, so round-off from
        // adding and removing does not accumulate over a long run.
        if (--m_entries[e.particle] == 0)
            m_sums[e.particle] = sim::Vec2::Zero();
        else
            m_sums[e.particle] -= e.change;
        m_log.pop_front();
    }
    return m_sums;
}

void CollisionWindow::writeState(sim::StateWriter& out) const {
    out.putTag("CWIN");
    out.putVector(m_counts);
    out.put(static_cast<std::uint64_t>(m_log.size()));
    for (const Entry& e : m_log) {
        out.put(e.time);
        out.put(e.particle);
    }
}

void CollisionWindow::readState(sim::StateReader& in) {
    in.expectTag("CWIN");
    std::vector<int> counts = in.getVector<int>("collision window counts", m_counts.size());
    std::deque<Entry> log;
    const std::uint64_t entries = in.getLength("collision window log", sizeof(double) + sizeof(int));
    for (std::uint64_t k = 0; k < entries; ++k) {
        const auto time = in.get<double>("collision window log");
        const auto particle = in.get<int>("collision window log");
        if (particle < 0 || static_cast<std::size_t>(particle) >= counts.size())
            throw sim::corruptCheckpoint("collision window log");
        log.push_back({time, particle});
    }
    m_counts = std::move(counts);
    m_log = std::move(log);
}

void VelocityChangeWindow::writeState(sim::StateWriter& out) const {
    out.putTag("VWIN");
    out.putVector(m_sums);
    out.putVector(m_entries);
    out.put(static_cast<std::uint64_t>(m_log.size()));
    for (const Entry& e : m_log) {
        out.put(e.time);
        out.put(e.particle);
        out.put(e.change);
    }
}

void VelocityChangeWindow::readState(sim::StateReader& in) {
    in.expectTag("VWIN");
    std::vector<sim::Vec2> sums = in.getVector<sim::Vec2>("velocity change sums", m_masses.size());
    std::vector<int> entries = in.getVector<int>("velocity change entries", m_masses.size());
    std::deque<Entry> log;
    const std::uint64_t count = in.getLength("velocity change log", 3 * sizeof(double) + sizeof(int));
    for (std::uint64_t k = 0; k < count; ++k) {
        const auto time = in.get<double>("velocity change log");
        const auto particle = in.get<int>("velocity change log");
        const auto change = in.get<sim::Vec2>("velocity change log");
        if (particle < 0 || static_cast<std::size_t>(particle) >= m_masses.size())
            throw sim::corruptCheckpoint("velocity change log");
        log.push_back({time, particle, change});
    }
    m_sums = std::move(sums);
    m_entries = std::move(entries);
    m_log = std::move(log);
}

}  // namespace grainreel::observe
