#pragma once
/// The app's scheduled actions as named streams of occurrences (samples, frames, panels, dumps,
/// the bottom's removal). sim::Engine holds std::functions, which a checkpoint cannot save; the
/// timetable knows, for each stream, its next occurrence and the order in which it was put into
/// the engine, so a resumed run re-creates exactly what was pending, in the same order.
/// Each stream has at most one occurrence pending: the next is scheduled when one fires, so a
/// schedule of any length costs memory for one entry a stream.

#include "sim/BinaryState.hpp"
#include "sim/Engine.hpp"

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>

namespace grainreel::app {

class Timetable {
public:
    struct Occurrence {
        long index = 0;     ///< 0, 1, ... within its stream
        double time = 0.0;  ///< s
    };
    /// The occurrence after `current`, or nullopt at the stream's end.
    using Next = std::function<std::optional<Occurrence>(const Occurrence& current)>;
    using Action = std::function<void(const Occurrence&)>;

    /// restoring: streams are registered without scheduling anything; readState then schedules
    /// what the checkpoint says was pending.
    Timetable(sim::Engine& engine, bool restoring) : m_engine(engine), m_restoring(restoring) {}
    Timetable(const Timetable&) = delete;
    Timetable& operator=(const Timetable&) = delete;

    /// Registers stream `name` (unique) and schedules its first occurrence.
    void add(const std::string& name, Occurrence first, Next next, Action action);
    /// Times t_k = start + k * interval (computed so, not accumulated) up to end, the last one
    /// clamped to end where it rounds past it (0.009 = 9 x 0.001 + 1 ulp).
    static Next everyInterval(double interval, double end, double start = 0.0);
    /// The given times, in ascending order (index k = position in the list).
    static Next listed(std::vector<double> times);

    void writeState(sim::StateWriter& out) const;
    /// Throws std::runtime_error when the checkpoint names a stream this run did not register.
    void readState(sim::StateReader& in);

private:
    struct Stream {
        Next next;
        Action action;
        std::optional<Occurrence> pending;
        std::uint64_t order = 0;  ///< when `pending` went into the engine
    };
    void put(const std::string& name, Stream& stream, Occurrence occurrence);

    sim::Engine& m_engine;
    bool m_restoring;
    std::map<std::string, Stream> m_streams;
    std::uint64_t m_order = 0;
};

}  // namespace grainreel::app
