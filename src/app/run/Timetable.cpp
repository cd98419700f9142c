#include "app/run/Timetable.hpp"

#include "sim/Check.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <vector>

namespace grainreel::app {

void Timetable::add(const std::string& name, Occurrence first, Next next, Action action) {
    auto [it, inserted] = m_streams.emplace(name, Stream{std::move(next), std::move(action), std::nullopt, 0});
    if (!inserted) throw std::logic_error("Timetable::add: stream " + name + " added twice");
    if (!m_restoring) put(it->first, it->second, first);
}

void Timetable::put(const std::string& name, Stream& stream, Occurrence occurrence) {
    stream.pending = occurrence;
    stream.order = m_order++;
    m_engine.schedule(occurrence.time, [this, &name, &stream] {
        GRAINREEL_CHECK(stream.pending, "a stream has one occurrence in the engine's queue, the pending one");
        const Occurrence now = *stream.pending;
        stream.pending.reset();
        stream.action(now);
        if (const auto following = stream.next(now)) {
            GRAINREEL_CHECK(following->time >= now.time && following->index > now.index, "a stream goes forward");
            put(name, stream, *following);
        }
    });
}

Timetable::Next Timetable::everyInterval(double interval, double end, double start) {
    const auto last = static_cast<long>(std::floor((end - start) / interval * (1.0 + 1e-12)));
    return [interval, end, start, last](const Occurrence& current) -> std::optional<Occurrence> {
        const long k = current.index + 1;
        if (k > last) return std::nullopt;
        return Occurrence{k, std::min(start + k * interval, end)};
    };
}

Timetable::Next Timetable::listed(std::vector<double> times) {
    std::sort(times.begin(), times.end());
    auto shared = std::make_shared<const std::vector<double>>(std::move(times));
    return [shared](const Occurrence& current) -> std::optional<Occurrence> {
        const auto k = static_cast<std::size_t>(current.index + 1);
        if (k >= shared->size()) return std::nullopt;
        return Occurrence{static_cast<long>(k), (*shared)[k]};
    };
}

void Timetable::writeState(sim::StateWriter& out) const {
    // Pending occurrences in the order they went into the engine: re-scheduled in that order,
    // they keep their order among equal times.
    std::vector<std::pair<std::uint64_t, const std::string*>> pending;
    for (const auto& [name, stream] : m_streams)
        if (stream.pending) pending.emplace_back(stream.order, &name);
    std::sort(pending.begin(), pending.end());
    out.putTag("TIME");
    out.put<std::uint64_t>(pending.size());
    for (const auto& [order, name] : pending) {
        const Stream& stream = m_streams.at(*name);
        out.putString(*name);
        out.put<std::int64_t>(stream.pending->index);
        out.put<double>(stream.pending->time);
    }
}

void Timetable::readState(sim::StateReader& in) {
    in.expectTag("TIME");
    const auto count = in.get<std::uint64_t>("pending action count");
    if (count > m_streams.size())
        throw std::runtime_error("checkpoint: " + std::to_string(count) + " pending actions, but the scene has " +
                                 std::to_string(m_streams.size()) + " streams");
    for (std::uint64_t i = 0; i < count; ++i) {
        const std::string name = in.getString("action stream");
        const auto index = in.get<std::int64_t>("action index");
        const auto time = in.get<double>("action time");
        const auto it = m_streams.find(name);
        if (it == m_streams.end())
            throw std::runtime_error("checkpoint: it schedules '" + name + "', which this scene does not have");
        put(it->first, it->second, Occurrence{static_cast<long>(index), time});
    }
    m_restoring = false;
}

}  // namespace grainreel::app
