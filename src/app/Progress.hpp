#pragma once
/// Progress of a run on stderr: a bar on a terminal, plain lines otherwise, nothing when quiet.

#include <chrono>
#include <cstdint>
#include <string>

namespace grainreel::app {

enum class ProgressStyle { Bar, Lines, Quiet };

/// Bar when stderr is a terminal, else Lines; Quiet when quiet.
ProgressStyle defaultProgressStyle(bool quiet);

class Progress {
public:
    Progress(ProgressStyle style, std::string label, double start, double end);
    /// Reports simulated time t and the events processed so far; prints at most a few times a
    /// second (bar) or every ten seconds (lines).
    void update(double t, std::uint64_t events);
    void finish(double t, std::uint64_t events);

private:
    void print(double t, std::uint64_t events, bool final);

    ProgressStyle m_style;
    std::string m_label;
    double m_start, m_end;
    std::chrono::steady_clock::time_point m_began, m_lastPrint;
    std::uint64_t m_eventsAtStart = 0;
    bool m_haveEventsAtStart = false;
};

}  // namespace grainreel::app
