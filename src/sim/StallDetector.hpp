#pragma once
/// Stall detection (ARCHITECTURE.md, "Stalls"): an inelastic collapse shows as events that no
/// longer advance simulated time. The detector counts the events of a window of
/// max(10^5, 20 N) and, when the window is full, compares their rate per particle per
/// characteristic time with EngineConfig::stallRate; after a stall it names the most active
/// particles of the events traced next.

#include "sim/Vec.hpp"

#include <algorithm>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace grainreel::sim {

class StateWriter;  // sim/BinaryState.hpp
class StateReader;

struct StallReport {
    double time = 0.0;
    double rate = 0.0;  ///< events per particle per characteristic time
    struct Culprit {
        int particle;  ///< input index
        std::uint64_t events;
        Vec2 position;
    };
    std::vector<Culprit> culprits;  ///< most active particles, most active first
    std::string describe() const;
};

class StallDetector {
public:
    /// Events traced after a stall to name the culprits: enough for the few particles that
    /// collapse to stand out.
    static constexpr std::uint64_t kTracedEvents = 10000;
    /// Events per traced particle, by input index.
    using Participation = std::map<int, std::uint64_t>;

    StallDetector() = default;
    /// The first window starts at startTime.
    StallDetector(int particleCount, double startTime);

    /// Counts one event; true when the window is full (then closeWindow is due).
    bool countEvent() { return ++m_windowEvents >= m_windowLength; }
    /// Closes the window at `now` and opens the next. Returns the window's rate (events per
    /// particle per characteristicTime) where it exceeds stallRate; never with
    /// characteristicTime <= 0 (detection off) or no particles.
    std::optional<double> closeWindow(double now, int particleCount, double stallRate, double characteristicTime);
    /// The clock was relabelled (Engine::resetClock): the window now starts at `time`.
    void restartWindowAt(double time) { m_windowStart = time; }

    /// Writes the report of a stall at `time`: the five particles most active in
    /// `participation`, positionOf(input index) giving where each is.
    template <class PositionOf>
    void report(double time, double rate, const Participation& participation, PositionOf positionOf) {
        m_report = StallReport{};
        m_report.time = time;
        m_report.rate = rate;
        for (const auto& [particle, events] : mostActive(participation, 5))
            m_report.culprits.push_back({particle, events, positionOf(particle)});
    }
    const StallReport& report() const { return m_report; }

    /// The window and the last report, in the engine's checkpoint (EngineState.cpp).
    void writeState(StateWriter& out) const;
    void readState(StateReader& in);

private:
    /// Up to `count` (particle, events) pairs, most events first, ties to the lower index.
    static std::vector<std::pair<int, std::uint64_t>> mostActive(const Participation& participation, std::size_t count);

    std::uint64_t m_windowLength = 0;  ///< events per window
    std::uint64_t m_windowEvents = 0;  ///< events so far in this window
    double m_windowStart = 0.0;
    StallReport m_report;
};

}  // namespace grainreel::sim
