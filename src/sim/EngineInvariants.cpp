// The engine's invariants (Engine.hpp, checkInvariants), for tests and debugging. In a file of
// its own, as the checkpoints are (EngineState.cpp): Engine.cpp's event loop stays as measured.
#include "sim/Engine.hpp"
#include "sim/EventKind.hpp"
#include "sim/Flight.hpp"

#include <cmath>
#include <sstream>
#include <vector>

namespace grainreel::sim {

template <class Queue>
std::string EngineT<Queue>::checkInvariants(double overlapTolerance) {
    std::ostringstream report;
    int problems = 0;
    constexpr int kListed = 10;
    const auto fail = [&](int i, const auto&... what) {
        if (++problems > kListed) return;
        if (i >= 0) report << "particle #" << m_extra[i].input + 1 << ": ";
        (report << ... << what);
        report << "\n";
    };
    const CellGrid::Axis &axisX = m_grid.x(), &axisZ = m_grid.z();

    // The numbering, the particle's time and its predicted event.
    for (int i = 0; i < m_count; ++i) {
        const Body& b = m_bodies[i];
        const Extra& x = m_extra[i];
        if (x.input < 0 || x.input >= m_count || m_slot[x.input] != i)
            fail(i, "numbering: slot ", i, " of input ", x.input);
        if (!(b.t <= m_now)) fail(i, "its own time ", b.t, " is after now ", m_now);
        if (!(b.eventTime >= m_now)) fail(i, "its event at ", b.eventTime, " is before now ", m_now);
        switch (eventKind(b.event)) {
        case EventKind::Pair:
            if (b.event >= m_count || b.event == i) fail(i, "pair event with internal index ", b.event);
            break;
        case EventKind::Wall:
            if (!m_config.boundaries.walls[static_cast<int>(wallOf(b.event))].present)
                fail(i, "event at the absent ", sideName(wallOf(b.event)), " wall");
            break;
        case EventKind::Crossing: break;
        case EventKind::None:
            if (b.event != kNoEvent) fail(i, "unknown event code ", b.event);
            break;
        }
        if ((b.event == kNoEvent) != (b.eventTime == kInfinity)) fail(i, "event ", b.event, " at time ", b.eventTime);
    }

    // Cell membership: each particle once in the block of its cell, and its centre in that
    // cell up to round-off (the crossing is an event no later than the particle's own).
    std::vector<int> filed(m_count, 0);
    std::int64_t members = 0;
    for (std::size_t c = 0; c < m_grid.cellCount(); ++c) {
        const int held = m_grid.occupancy(c);
        if (held < 0 || held >= m_grid.blockSize()) {
            fail(-1, "cell ", c, " holds ", held, " in blocks of ", m_grid.blockSize());
            continue;
        }
        for (const std::int32_t i : m_grid.members(c)) {
            if (i < 0 || i >= m_count) {
                fail(-1, "cell ", c, " holds internal index ", i);
                continue;
            }
            ++filed[i];
            if (static_cast<std::size_t>(m_extra[i].cell) != c)
                fail(i, "filed in cell ", c, ", its cell is ", m_extra[i].cell);
        }
        members += held;
    }
    if (members != m_count) fail(-1, "the cells hold ", members, " members for ", m_count, " particles");
    for (int i = 0; i < m_count; ++i) {
        const Extra& x = m_extra[i];
        if (filed[i] != 1) fail(i, "filed ", filed[i], " times");
        const CellGrid::Place place = m_grid.placeOf(x.cellX, x.cellZ);
        if (x.wrappedX != place.wrappedX || x.wrappedZ != place.wrappedZ || x.cell != place.cell)
            fail(i, "cell (", x.cellX, ", ", x.cellZ, ") recorded as block ", x.cell);
        const Vec2 r = positionAt(i, m_now);
        const auto outside = [](const CellGrid::Axis& axis, int c, double at) {
            const double lo = axis.origin + c * axis.cell;
            // Round-off of the crossing time and of the position there, relative to the cell
            // and to the coordinate.
            const double slack = 1e-9 * (axis.cell + std::abs(at));
            return !(at >= lo - slack && at <= lo + axis.cell + slack);
        };
        if (outside(axisX, x.cellX, r.x()) || outside(axisZ, x.cellZ, r.y()))
            fail(i, "at (", r.x(), ", ", r.y(), ") outside its cell (", x.cellX, ", ", x.cellZ, ")");
    }

    // No overlap beyond round-off.
    if (const Overlap o = worstOverlap(); o.fraction > overlapTolerance) {
        if (o.second >= 0)
            fail(o.first, "overlaps #", m_extra[o.second].input + 1, " by ", o.fraction, " of a diameter");
        else
            fail(o.first, "overlaps the ", sideName(o.wall), " wall by ", o.fraction, " of a diameter");
    }

    // Isobe's invariant: for every pair, the earlier of the two particles' events is no later
    // than their contact. Pairs farther apart than the 3x3 cells cross a cell first.
    for (int i = 0; i < m_count; ++i) {
        const Extra& x = m_extra[i];
        const Vec2 ri = positionAt(i, m_now), vi = velocityAt(i, m_now);
        for (const std::int32_t* block : m_grid.neighbourhood(x.wrappedX, x.wrappedZ)) {
            const int held = m_grid.occupancyOf(block);
            for (int k = 0; k < held && held < m_grid.blockSize(); ++k) {
                const int j = block[k];
                if (j <= i || j >= m_count) continue;
                const Vec2 vj = velocityAt(j, m_now);
                const double sigma = m_bodies[i].radius + m_bodies[j].radius;
                const double spin =
                    m_bodies[i].radius * std::abs(x.omega) + m_bodies[j].radius * std::abs(m_extra[j].omega);
                const double dt = pairContactTime(minimumImage(ri - positionAt(j, m_now)), vi - vj, sigma,
                                                  pairApproachRoundOff(vi, vj, spin, sigma));
                if (!std::isfinite(dt)) continue;
                const double contact = m_now + dt;
                // Round-off of the two predictions of one contact, made from different instants.
                const double slack = 1e-6 * dt + 1e-12 * std::abs(contact);
                const double earlier = std::min(m_bodies[i].eventTime, m_bodies[j].eventTime);
                if (earlier > contact + slack)
                    fail(i, "meets #", m_extra[j].input + 1, " at ", contact,
                         ", but the earlier of their events is at ", earlier, " (Isobe's invariant)");
            }
        }
    }

    // The queue answers with the least (time, leaf) of the particles' events and the schedule.
    double least = m_scheduled.empty() ? kInfinity : m_scheduled.top().time;
    int leastLeaf = m_count;
    for (int i = m_count - 1; i >= 0; --i)
        if (m_bodies[i].eventTime <= least && m_bodies[i].eventTime < kInfinity) {
            least = m_bodies[i].eventTime;
            leastLeaf = i;
        }
    const double queued = m_queue.minTime();
    if (queued != least || (least < kInfinity && m_queue.minLeaf() != leastLeaf))
        fail(-1, "the queue's next event is leaf ", m_queue.minLeaf(), " at ", queued, ", not leaf ", leastLeaf, " at ",
             least);

    if (problems > kListed) report << "and " << problems - kListed << " more\n";
    return report.str();
}

template std::string EngineT<EventTree>::checkInvariants(double);
template std::string EngineT<LadderQueue>::checkInvariants(double);

}  // namespace grainreel::sim
