#include "sim/StallDetector.hpp"

#include "sim/BinaryState.hpp"

#include <limits>
#include <sstream>

namespace grainreel::sim {

std::string StallReport::describe() const {
    std::ostringstream out;
    out << "stall at t = " << time << " s: " << rate
        << " events per particle per characteristic time (inelastic collapse?)";
    if (!culprits.empty()) {
        out << "; most active particles:";
        for (const Culprit& c : culprits)
            out << " #" << (c.particle + 1) << " (" << c.events << " events at x = " << c.position.x()
                << ", z = " << c.position.y() << ")";
    }
    out << ". Raise run.tc (TC model) or lower the dissipation.";
    return out.str();
}

StallDetector::StallDetector(int particleCount, double startTime)
    : m_windowLength(std::max<std::uint64_t>(100000, 20 * static_cast<std::uint64_t>(particleCount))),
      m_windowStart(startTime) {}

std::optional<double> StallDetector::closeWindow(double now, int particleCount, double stallRate,
                                                 double characteristicTime) {
    const double elapsed = now - m_windowStart;
    const std::uint64_t events = m_windowEvents;
    m_windowEvents = 0;
    m_windowStart = now;
    if (characteristicTime <= 0.0 || particleCount == 0) return std::nullopt;
    const double rate = elapsed > 0.0 ? static_cast<double>(events) * characteristicTime / (particleCount * elapsed)
                                      : std::numeric_limits<double>::infinity();
    if (rate <= stallRate) return std::nullopt;
    return rate;
}

std::vector<std::pair<int, std::uint64_t>> StallDetector::mostActive(const Participation& participation,
                                                                     std::size_t count) {
    std::vector<std::pair<int, std::uint64_t>> ranked(participation.begin(), participation.end());
    std::sort(ranked.begin(), ranked.end(), [](const auto& x, const auto& y) {
        return x.second != y.second ? x.second > y.second : x.first < y.first;
    });
    ranked.resize(std::min(count, ranked.size()));
    return ranked;
}

void StallDetector::writeState(StateWriter& out) const {
    out.put(m_windowLength);
    out.put(m_windowEvents);
    out.put(m_windowStart);
    out.put(m_report.time);
    out.put(m_report.rate);
    out.put(static_cast<std::uint64_t>(m_report.culprits.size()));
    for (const StallReport::Culprit& c : m_report.culprits) {
        out.put(static_cast<std::int32_t>(c.particle));
        out.put(c.events);
        out.put(c.position);
    }
}

void StallDetector::readState(StateReader& in) {
    m_windowLength = in.get<std::uint64_t>("engine stall window");
    m_windowEvents = in.get<std::uint64_t>("engine stall window");
    m_windowStart = in.get<double>("engine stall window");
    m_report = StallReport{};
    m_report.time = in.get<double>("engine stall report");
    m_report.rate = in.get<double>("engine stall report");
    const std::uint64_t culprits = in.getLength("engine stall report", 28);
    for (std::uint64_t k = 0; k < culprits; ++k) {
        StallReport::Culprit c;
        c.particle = in.get<std::int32_t>("engine stall report");
        c.events = in.get<std::uint64_t>("engine stall report");
        c.position = in.get<Vec2>("engine stall report");
        m_report.culprits.push_back(c);
    }
}

}  // namespace grainreel::sim
