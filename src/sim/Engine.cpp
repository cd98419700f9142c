#include "sim/Engine.hpp"

#include "sim/EventKind.hpp"
#include "sim/EventTree.hpp"
#include "sim/Flight.hpp"
#include "sim/LadderQueue.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <numeric>

namespace grainreel::sim {

// ---------------------------------------------------------------------------------------------
// Grid

template <class Queue>
void EngineT<Queue>::placeInCell(int i, int cx, int cz) {
    Extra& x = m_extra[i];
    const CellGrid::Place place = m_grid.placeOf(cx, cz);
    x.cellX = cx;
    x.cellZ = cz;
    x.wrappedX = place.wrappedX;
    x.wrappedZ = place.wrappedZ;
    x.cell = place.cell;
    if (m_grid.insert(place.cell, i)) sizeScanScratch();
}

template <class Queue>
void EngineT<Queue>::sizeScanScratch() {
    m_scanStride = m_grid.gatherCapacity();
    m_candidates.assign(static_cast<std::size_t>(m_scanStride), 0);
    m_scanColumns.assign(static_cast<std::size_t>(6) * m_scanStride, 0.0);
}

// ---------------------------------------------------------------------------------------------
// Flight

template <class Queue>
void EngineT<Queue>::advance(int i) {
    Body& b = m_bodies[i];
    const double dt = m_now - b.t;
    if (dt != 0.0) {
        b.r = flightPosition(b.r, b.v, m_config.gravity, dt);
        b.v = flightVelocity(b.v, m_config.gravity, dt);
        b.t = m_now;
    }
}

// ---------------------------------------------------------------------------------------------
// Prediction

template <class Queue>
void EngineT<Queue>::setEvent(int i, double time, std::int32_t event, bool updateQueue) {
    m_bodies[i].eventTime = time;
    m_bodies[i].event = event;
    if (!updateQueue) return;
    if (m_lookAhead.deferring())
        m_lookAhead.defer(m_queue, i, time);
    else
        m_queue.update(i, time);
}

namespace {

/// condition ? yes : no without a branch. GCC may compile ?: on doubles to a branch, which is
/// mispredicted half the time where the condition is a coin toss (which cell boundary a
/// particle reaches first, whether that beats its best time so far).
inline double select(bool condition, double yes, double no) {
    const std::uint64_t mask = -static_cast<std::uint64_t>(condition);
    return std::bit_cast<double>((std::bit_cast<std::uint64_t>(yes) & mask) |
                                 (std::bit_cast<std::uint64_t>(no) & ~mask));
}

}  // namespace

template <class Queue>
template <bool kPeriodic, bool kGravity>
void EngineT<Queue>::scanNeighbours(int i, double& best, std::int32_t& partner) const {
    const Body& a = m_bodies[i];
    const Extra& ax = m_extra[i];
    const Vec2 g = m_config.gravity;
    const Vec2 ra = a.r, va = a.v;
    const double now = m_now, radiusA = a.radius;

    // The members of the 3x3 cells; i itself is among them and is excluded below.
    std::int32_t* const candidates = m_candidates.data();
    const int count = m_grid.gatherAround(ax.wrappedX, ax.wrappedZ, candidates);
    // Start every cache miss before waiting on the first.
    for (int k = 0; k < count; ++k) __builtin_prefetch(&m_bodies[candidates[k]]);

    // The candidates' flights at now, relative to i, in columns.
    double* const dx = m_scanColumns.data();
    double* const dz = dx + m_scanStride;
    double* const ux = dz + m_scanStride;
    double* const uz = ux + m_scanStride;
    double* const sigma = uz + m_scanStride;
    double* const when = sigma + m_scanStride;
    for (int k = 0; k < count; ++k) {
        const Body& b = m_bodies[candidates[k]];
        const double dtb = now - b.t;
        // Relative motion under uniform gravity is linear: only j's lag needs gravity.
        const Vec2 rb = kGravity ? flightPosition(b.r, b.v, g, dtb) : Vec2(b.r + dtb * b.v);
        const Vec2 vb = kGravity ? flightVelocity(b.v, g, dtb) : b.v;
        dx[k] = ra.x() - rb.x();
        dz[k] = ra.y() - rb.y();
        ux[k] = va.x() - vb.x();
        uz[k] = va.y() - vb.y();
        sigma[k] = radiusA + b.radius;
        when[k] = b.eventTime;
    }
    // pairContactTime for every candidate at once, without branches: whether a pair approaches
    // is a coin toss in a dense gas, which a branch mispredicts half the time.
    // The loop vectorises. The arithmetic is pairContactTime's, so the times agree to the bit.
    // A negative disc gives a NaN root, which the selection discards (the library is built
    // with -fno-math-errno, so sqrt is one instruction).
    const CellGrid::Axis &axisX = m_grid.x(), &axisZ = m_grid.z();
    const double halfX = 0.5 * axisX.period, periodX = axisX.period;
    const double halfZ = 0.5 * axisZ.period, periodZ = axisZ.period;
    const bool wrapX = kPeriodic && axisX.periodic, wrapZ = kPeriodic && axisZ.periodic;
    // Written as chains of selects, which GCC vectorises (with -fno-trapping-math).
    double touching = 0.0;
    for (int k = 0; k < count; ++k) {
        double x = dx[k], z = dz[k];
        if constexpr (kPeriodic) {  // minimumImage
            x = (wrapX & (x > halfX)) ? x - periodX : x;
            x = (wrapX & (x < -halfX)) ? x + periodX : x;
            z = (wrapZ & (z > halfZ)) ? z - periodZ : z;
            z = (wrapZ & (z < -halfZ)) ? z + periodZ : z;
            dx[k] = x;
            dz[k] = z;
        }
        const double approach = x * ux[k] + z * uz[k];
        const double gap = (x * x + z * z) - sigma[k] * sigma[k];
        const double disc = approach * approach - (ux[k] * ux[k] + uz[k] * uz[k]) * gap;
        const double t = now + gap / (-approach + std::sqrt(disc));
        // Only if earlier than the partner's own event: otherwise the partner's event comes
        // first and the pair is predicted again then.
        double w = approach < 0.0 ? t : kInfinity;
        w = gap > 0.0 ? w : kInfinity;
        w = disc >= 0.0 ? w : kInfinity;
        when[k] = t < when[k] ? w : kInfinity;
        const double closing = approach < 0.0 ? 1.0 : 0.0;
        touching += gap <= 0.0 ? closing : 0.0;
    }
    // Locals, not the references: stores through them would pin them to memory.
    double earliest = best;
    std::int32_t chosen = partner;
    for (int k = 0; k < count; ++k) {
        const std::int32_t j = candidates[k];
        if (touching > 0.0 && j != i) [[unlikely]] {
            // Touching and approaching: unless the approach is round-off, e.g. the pair has
            // just collided with epsilon = 0 (see pairApproachRoundOff).
            const Vec2 dr(dx[k], dz[k]), dv(ux[k], uz[k]);
            if (dr.dot(dv) < 0.0 && dr.squaredNorm() - sigma[k] * sigma[k] <= 0.0) {
                const Body& b = m_bodies[j];
                const Vec2 vb = kGravity ? flightVelocity(b.v, g, now - b.t) : b.v;
                const double spin = radiusA * std::abs(ax.omega) + b.radius * std::abs(m_extra[j].omega);
                const double t = now + pairContactTime(dr, dv, sigma[k], pairApproachRoundOff(va, vb, spin, sigma[k]));
                when[k] = t < b.eventTime ? t : kInfinity;
            }
        }
        const bool take = when[k] < earliest;
        earliest = take ? when[k] : earliest;
        chosen = take ? j : chosen;
    }
    best = earliest;
    partner = chosen;
}

template <class Queue>
void EngineT<Queue>::predict(int i, bool updateQueue) {
    advance(i);
    Body& a = m_bodies[i];
    const Extra& ax = m_extra[i];
    const Vec2& g = m_config.gravity;
    const double now = m_now;
    double best = kInfinity;
    std::int32_t event = kNoEvent;

    // Walls: gap c + b dt + a dt^2 between the particle's surface and the wall plane.
    const Boundaries& box = m_config.boundaries;
    const auto consider = [&](double dt, std::int32_t code) {
        const double t = now + dt;
        const bool take = t < best;  // a coin toss for the crossings: no branch
        best = select(take, t, best);
        event = take ? code : event;
    };
    if (box.walls[0].present) consider(gapClosingTime(a.r.x() - a.radius, a.v.x(), 0.5 * g.x()), wallCode(Side::Left));
    if (box.walls[1].present)
        consider(gapClosingTime(box.width - a.radius - a.r.x(), -a.v.x(), -0.5 * g.x()), wallCode(Side::Right));
    if (box.walls[2].present)
        consider(gapClosingTime(a.r.y() - a.radius, a.v.y(), 0.5 * g.y()), wallCode(Side::Bottom));
    if (box.walls[3].present)
        consider(gapClosingTime(box.height - a.radius - a.r.y(), -a.v.y(), -0.5 * g.y()), wallCode(Side::Top));

    // Cell crossings: the centre reaching a cell boundary. The gap is clamped at zero because
    // the cell, not the rounded position, says which side of a boundary the particle is on.
    const CellGrid::Axis &axisX = m_grid.x(), &axisZ = m_grid.z();
    const double xl = axisX.origin + ax.cellX * axisX.cell, xr = xl + axisX.cell;
    const double zl = axisZ.origin + ax.cellZ * axisZ.cell, zr = zl + axisZ.cell;
    const auto crossing = [&](double lo, double hi, double x, double v, double ga, std::int32_t down) {
        if (ga == 0.0) {
            // Straight flight: only the boundary ahead can be reached. Selected, not branched
            // on (the sign of v is a coin toss); v = 0 gives inf or NaN, which consider skips.
            const bool back = v < 0.0;
            const double ahead = select(back, std::max(x - lo, 0.0), std::max(hi - x, 0.0));
            consider(ahead / std::abs(v), back ? down : down - 1);
            return;
        }
        consider(gapClosingTime(std::max(x - lo, 0.0), v, 0.5 * ga), down);
        consider(gapClosingTime(std::max(hi - x, 0.0), -v, -0.5 * ga), down - 1);
    };
    crossing(xl, xr, a.r.x(), a.v.x(), g.x(), crossingCode(0));
    crossing(zl, zr, a.r.y(), a.v.y(), g.y(), crossingCode(2));

    // Pairs in the 3x3 neighbourhood, with the periodic and gravity work compiled in only
    // where needed: periodic images only next to the seam. Away from it every neighbour is
    // within 2 cells, under half a period of 5 or more cells, so the minimum image is the
    // separation itself and skipping it changes nothing.
    std::int32_t partner = -1;
    const auto nearSeam = [](const CellGrid::Axis& axis, int wrapped) {
        return axis.periodic && (axis.count < 5 || wrapped == 0 || wrapped == axis.count - 1);
    };
    const bool periodic = nearSeam(axisX, ax.wrappedX) || nearSeam(axisZ, ax.wrappedZ);
    const bool gravity = g.x() != 0.0 || g.y() != 0.0;
    if (periodic) {
        if (gravity)
            scanNeighbours<true, true>(i, best, partner);
        else
            scanNeighbours<true, false>(i, best, partner);
    } else {
        if (gravity)
            scanNeighbours<false, true>(i, best, partner);
        else
            scanNeighbours<false, false>(i, best, partner);
    }
    if (partner >= 0) {
        event = partner;
        m_extra[i].partnerChanges = m_bodies[partner].changes;
    }
    setEvent(i, best, event, updateQueue);
}

template <class Queue>
void EngineT<Queue>::predictAll() {
    for (Body& b : m_bodies) {
        b.eventTime = kInfinity;
        b.event = kNoEvent;
    }
    for (int i = 0; i < m_count; ++i) predict(i, false);
    m_queue.assignAll([this](int leaf) {
        if (leaf < m_count) return m_bodies[leaf].eventTime;
        return m_scheduled.empty() ? kInfinity : m_scheduled.top().time;
    });
}

// ---------------------------------------------------------------------------------------------
// Events

template <class Queue>
void EngineT<Queue>::updateRoughness() {
    m_particleRough = !m_elasticSmooth && m_config.particleMaterial.isRough();
    for (int s = 0; s < 4; ++s) m_wallRough[s] = !m_elasticSmooth && m_config.boundaries.walls[s].material.isRough();
}

template <class Queue>
void EngineT<Queue>::collidePair(int i, int j) {
    advance(i);
    advance(j);
    Body& a = m_bodies[i];
    Body& b = m_bodies[j];
    Extra& ax = m_extra[i];
    Extra& bx = m_extra[j];

    const Vec2 dr = minimumImage(a.r - b.r);
    const double distance = dr.norm();
    const double sigma = a.radius + b.radius;
    m_counters.maxOverlap = std::max(m_counters.maxOverlap, (sigma - distance) / sigma);
    const Vec2 n = dr / distance;

    // TC model (Luding & McNamara 1998): a particle that collided less than tc ago collides
    // elastically and smoothly, which bounds the collision rate and prevents inelastic collapse.
    const bool byTc = !m_elasticSmooth && m_config.tc > 0.0 &&
                      (m_now - ax.lastCollision < m_config.tc || m_now - bx.lastCollision < m_config.tc);
    const bool elastic = m_elasticSmooth || byTc;
    const Material& material = elastic ? Material::elasticSmooth() : m_config.particleMaterial;
    const bool rough = !elastic && m_particleRough;

    const ContactBody b1{ax.mass, ax.inertia, a.radius, a.v, ax.omega};
    const ContactBody b2{bx.mass, bx.inertia, b.radius, b.v, bx.omega};
    const ContactResult res = resolveContact(b1, b2, n, material, rough);

    const Vec2 va = a.v, vb = b.v;
    const double wa = ax.omega, wb = bx.omega;
    a.v += res.impulse / ax.mass;
    b.v -= res.impulse / bx.mass;
    ax.omega += res.deltaOmega1;
    bx.omega += res.deltaOmega2;
    if (m_config.plateFriction > 0.0 && !elastic) {
        a.v = afterPlateFriction(a.v, ax.mass, res.normalImpulse, m_config.plateFriction);
        b.v = afterPlateFriction(b.v, bx.mass, res.normalImpulse, m_config.plateFriction);
    }
    ax.lastCollision = bx.lastCollision = m_now;
    ++a.changes;
    ++b.changes;
    ++m_counters.collisions;
    if (byTc) ++m_counters.tcCollisions;

    if (!m_observers.empty()) {
        const double dTrans = 0.5 * ax.mass * (a.v.squaredNorm() - va.squaredNorm()) +
                              0.5 * bx.mass * (b.v.squaredNorm() - vb.squaredNorm());
        const double dRot =
            0.5 * ax.inertia * (ax.omega * ax.omega - wa * wa) + 0.5 * bx.inertia * (bx.omega * bx.omega - wb * wb);
        const CollisionEvent ev{m_now,    ax.input,      bx.input, Side::Left, n, res.impulse, res.normalImpulse,
                                distance, dTrans + dRot, dTrans,   byTc};
        for (CollisionObserver* o : m_observers) o->onCollision(ev);
    }
}

template <class Queue>
void EngineT<Queue>::collideWall(int i, Side side) {
    advance(i);
    Body& a = m_bodies[i];
    Extra& ax = m_extra[i];
    const Boundaries& box = m_config.boundaries;
    Vec2 n;
    double gap;
    switch (side) {
    case Side::Left:
        n = Vec2(1.0, 0.0);
        gap = a.r.x();
        break;
    case Side::Right:
        n = Vec2(-1.0, 0.0);
        gap = box.width - a.r.x();
        break;
    case Side::Bottom:
        n = Vec2(0.0, 1.0);
        gap = a.r.y();
        break;
    default:
        n = Vec2(0.0, -1.0);
        gap = box.height - a.r.y();
        break;
    }
    m_counters.maxOverlap = std::max(m_counters.maxOverlap, (a.radius - gap) / (2.0 * a.radius));

    const bool byTc = !m_elasticSmooth && m_config.tc > 0.0 && m_now - ax.lastCollision < m_config.tc;
    const bool elastic = m_elasticSmooth || byTc;
    const int s = static_cast<int>(side);
    const Material& material = elastic ? Material::elasticSmooth() : box.walls[s].material;
    const bool rough = !elastic && m_wallRough[s];

    // The wall: m_2 = I_2 = infinity, at rest (Luding et al., after Eq. 1).
    const ContactBody b1{ax.mass, ax.inertia, a.radius, a.v, ax.omega};
    const ContactBody wall{kInfinity, kInfinity, 0.0, Vec2::Zero(), 0.0};
    const ContactResult res = resolveContact(b1, wall, n, material, rough);
    const Vec2 va = a.v;
    const double wa = ax.omega;
    a.v += res.impulse / ax.mass;
    ax.omega += res.deltaOmega1;
    ax.lastCollision = m_now;
    ++a.changes;
    ++m_counters.wallCollisions;
    if (byTc) ++m_counters.tcCollisions;

    if (!m_observers.empty()) {
        const double dTrans = 0.5 * ax.mass * (a.v.squaredNorm() - va.squaredNorm());
        const double dRot = 0.5 * ax.inertia * (ax.omega * ax.omega - wa * wa);
        const CollisionEvent ev{m_now, ax.input,      -1,     side, n, res.impulse, res.normalImpulse,
                                gap,   dTrans + dRot, dTrans, byTc};
        for (CollisionObserver* o : m_observers) o->onCollision(ev);
    }
}

template <class Queue>
void EngineT<Queue>::crossCell(int i, int direction) {
    advance(i);
    Extra& ax = m_extra[i];
    Body& b = m_bodies[i];
    int cx = ax.cellX, cz = ax.cellZ;
    switch (direction) {
    case 0: --cx; break;
    case 1: ++cx; break;
    case 2: --cz; break;
    default: ++cz; break;
    }
    // Periodic axes: wrap the cell and the position together.
    const CellGrid::Axis &axisX = m_grid.x(), &axisZ = m_grid.z();
    if (axisX.periodic) {
        if (cx < 0) {
            cx += axisX.count;
            b.r.x() += axisX.period;
        } else if (cx >= axisX.count) {
            cx -= axisX.count;
            b.r.x() -= axisX.period;
        }
    }
    if (axisZ.periodic) {
        if (cz < 0) {
            cz += axisZ.count;
            b.r.y() += axisZ.period;
        } else if (cz >= axisZ.count) {
            cz -= axisZ.count;
            b.r.y() -= axisZ.period;
        }
    }
    unlinkFromCell(i);
    placeInCell(i, cx, cz);
    ++m_counters.cellCrossings;
}

template <class Queue>
void EngineT<Queue>::schedule(double time, std::function<void()> action) {
    m_scheduled.push(Scheduled{time, m_scheduleOrder++, std::move(action)});
    m_queue.update(m_count, m_scheduled.top().time);
}

template <class Queue>
void EngineT<Queue>::runScheduled() {
    // Take it off the queue first: the action may schedule more.
    Scheduled item = m_scheduled.top();
    m_scheduled.pop();
    m_queue.update(m_count, m_scheduled.empty() ? kInfinity : m_scheduled.top().time);
    item.action();
}

template <class Queue>
RunStatus EngineT<Queue>::runUntil(double endTime) {
    const int scheduleLeaf = m_count;
    while (true) {
        const double t = m_queue.minTime();
        if (t > endTime) break;
        const int i = m_queue.minLeaf();
        m_now = t;
        ++m_counters.events;
        if (i == scheduleLeaf) {
            runScheduled();
        } else {
            if (m_lookAhead.on()) m_lookAhead.prefetchUpcoming(m_queue, m_bodies, m_extra, m_grid, m_count);
            processEvent(i);
            if (m_config.resortInterval > 0.0 && m_counters.collisions - m_collisionsAtRenumber >
                                                     static_cast<std::uint64_t>(m_config.resortInterval * m_count))
                renumber();
        }
        if (m_stall.countEvent()) {
            if (checkStall()) return RunStatus::Stalled;
            if (m_dilutionCells) shrinkCellsIfCrowded();
        }
        if (m_stopRequested.take()) return RunStatus::Stopped;
    }
    m_now = std::max(m_now, endTime);
    return RunStatus::Completed;
}

template <class Queue>
int EngineT<Queue>::processEvent(int i) {
    // The queue updates wait until the event is done (LookAhead::beginEvent).
    m_lookAhead.beginEvent();
    const int partner = carryOut(i);
    m_lookAhead.endEvent(m_queue);
    return partner;
}

template <class Queue>
int EngineT<Queue>::carryOut(int i) {
    const std::int32_t e = m_bodies[i].event;
    const EventKind kind = eventKind(e);
    if (kind == EventKind::Pair) {
        // The collision needs the partner's mass and spin too: start that miss while the counts
        // are compared (the comparison reads i's Extra itself; docs/performance.md).
        __builtin_prefetch(&m_extra[e]);
        if (m_bodies[e].changes == m_extra[i].partnerChanges) {
            collidePair(i, e);
            predict(i);
            predict(e);
            return e;
        }
        ++m_counters.staleEvents;
        predict(i);
    } else if (kind == EventKind::Crossing) {
        crossCell(i, crossingDirection(e));
        predict(i);
    } else if (kind == EventKind::Wall) {
        collideWall(i, wallOf(e));
        predict(i);
    } else {
        // No event at a finite time cannot happen; predicted anew defensively.
        predict(i);
    }
    return -1;
}

template <class Queue>
bool EngineT<Queue>::checkStall() {
    const std::optional<double> rate =
        m_stall.closeWindow(m_now, m_count, m_config.stallRate, m_config.characteristicTime);
    if (!rate) return false;
    // Diagnose: who takes part in the next events?
    StallDetector::Participation participation;
    for (std::uint64_t k = 0; k < StallDetector::kTracedEvents; ++k) {
        const int i = m_queue.minLeaf();
        if (i < 0 || i == m_count || !std::isfinite(m_queue.minTime())) break;
        m_now = m_queue.minTime();
        ++m_counters.events;
        ++participation[m_extra[i].input];
        if (const int partner = processEvent(i); partner >= 0) ++participation[m_extra[partner].input];
    }
    m_stall.report(m_now, *rate, participation, [this](int k) { return position(k); });
    return true;
}

// ---------------------------------------------------------------------------------------------
// Renumbering

template <class Queue>
void EngineT<Queue>::keepQueueStampsInExtras() {
    if constexpr (requires { m_queue.keepStampsAt(nullptr, std::size_t{}, 0); })
        if (m_count > 0) m_queue.keepStampsAt(&m_extra[0].queueStamp, sizeof(Extra), m_count);
}

template <class Queue>
void EngineT<Queue>::renumber() {
    // Renumber particles in cell order so a neighbourhood search walks nearby memory. Only the
    // numbering changes: states, local times and predicted events are carried over exactly, so
    // the trajectory is the same as without renumbering.
    // A counting sort by cell, stable as the order within a cell must be: linear, and it reads
    // the records in their (nearly sorted) order (docs/performance.md).
    const std::size_t cells = m_grid.cellCount();
    std::vector<std::int32_t> firstOfCell(cells + 1, 0);
    for (int k = 0; k < m_count; ++k) ++firstOfCell[m_extra[k].cell + 1];
    std::partial_sum(firstOfCell.begin(), firstOfCell.end(), firstOfCell.begin());
    std::vector<std::int32_t> order(m_count);
    for (int k = 0; k < m_count; ++k) order[firstOfCell[m_extra[k].cell]++] = k;
    std::vector<std::int32_t> newIndex(m_count);
    for (int k = 0; k < m_count; ++k) newIndex[order[k]] = k;

    LargeVector<Body> bodies(m_count);
    LargeVector<Extra> extra(m_count);
    for (int k = 0; k < m_count; ++k) {
        bodies[k] = m_bodies[order[k]];
        extra[k] = m_extra[order[k]];
        if (bodies[k].event >= 0) bodies[k].event = newIndex[bodies[k].event];
        m_slot[extra[k].input] = k;
    }
    m_bodies.swap(bodies);
    m_extra.swap(extra);
    keepQueueStampsInExtras();

    // Rebuild the cells in the new order.
    m_grid.clear();
    for (int k = 0; k < m_count; ++k) placeInCell(k, m_extra[k].cellX, m_extra[k].cellZ);
    m_queue.assignAll([this](int leaf) {
        if (leaf < m_count) return m_bodies[leaf].eventTime;
        return m_scheduled.empty() ? kInfinity : m_scheduled.top().time;
    });
    m_collisionsAtRenumber = m_counters.collisions;
    ++m_counters.resorts;
}

template class EngineT<EventTree>;
template class EngineT<LadderQueue>;

}  // namespace grainreel::sim
