#include "app/Progress.hpp"

#include <algorithm>
#include <cstdio>
#include <unistd.h>

namespace grainreel::app {

ProgressStyle defaultProgressStyle(bool quiet) {
    if (quiet) return ProgressStyle::Quiet;
    return ::isatty(STDERR_FILENO) ? ProgressStyle::Bar : ProgressStyle::Lines;
}

Progress::Progress(ProgressStyle style, std::string label, double start, double end)
    : m_style(style), m_label(std::move(label)), m_start(start), m_end(end), m_began(std::chrono::steady_clock::now()),
      m_lastPrint(m_began) {}

void Progress::update(double t, std::uint64_t events) {
    if (m_style == ProgressStyle::Quiet) return;
    if (!m_haveEventsAtStart) {
        m_eventsAtStart = events;
        m_haveEventsAtStart = true;
    }
    const auto now = std::chrono::steady_clock::now();
    const double since = std::chrono::duration<double>(now - m_lastPrint).count();
    if (since < (m_style == ProgressStyle::Bar ? 0.2 : 10.0)) return;
    m_lastPrint = now;
    print(t, events, false);
}

void Progress::finish(double t, std::uint64_t events) {
    if (m_style == ProgressStyle::Quiet) return;
    if (!m_haveEventsAtStart) m_eventsAtStart = events;
    print(t, events, true);
    if (m_style == ProgressStyle::Bar) std::fputc('\n', stderr);
    std::fflush(stderr);
}

void Progress::print(double t, std::uint64_t events, bool final) {
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - m_began).count();
    const double span = m_end - m_start;
    const double fraction = span > 0.0 ? std::clamp((t - m_start) / span, 0.0, 1.0) : 1.0;
    const double rate = wall > 0.0 ? double(events - m_eventsAtStart) / wall : 0.0;
    const double eta = fraction > 0.0 ? wall * (1.0 - fraction) / fraction : 0.0;
    if (m_style == ProgressStyle::Bar) {
        constexpr int kWidth = 30;
        const int filled = static_cast<int>(fraction * kWidth);
        char bar[kWidth + 1];
        for (int k = 0; k < kWidth; ++k) bar[k] = k < filled ? '=' : (k == filled ? '>' : ' ');
        bar[kWidth] = '\0';
        std::fprintf(stderr, "\r%s [%s] t = %.4g s  %.3g events/s  %s %.1f s ", m_label.c_str(), bar, t, rate,
                     final ? "took" : "ETA", final ? wall : eta);
    } else {
        std::fprintf(stderr, "%s: t = %.4g s (%.4g to %.4g s, %3.0f%%), %.3g events/s, %s %.1f s\n", m_label.c_str(), t,
                     m_start, m_end, 100.0 * fraction, rate, final ? "took" : "ETA", final ? wall : eta);
    }
    std::fflush(stderr);
}

}  // namespace grainreel::app
