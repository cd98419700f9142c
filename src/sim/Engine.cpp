#include "sim/Engine.hpp"

#include "sim/EventKind.hpp"
#include "sim/EventTree.hpp"
#include "sim/Flight.hpp"
#include "sim/LadderQueue.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numeric>
#include <stdexcept>

namespace grainreel::sim {

const char* sideName(Side side) {
    switch (side) {
    case Side::Left: return "left";
    case Side::Right: return "right";
    case Side::Bottom: return "bottom";
    case Side::Top: return "top";
    }
    return "?";
}

template <class Queue>
EngineT<Queue>::EngineT(const EngineConfig& config, const std::vector<ParticleState>& particles, double startTime)
    : m_config(config), m_count(static_cast<int>(particles.size())), m_now(startTime) {
    const Boundaries& box = m_config.boundaries;
    if (box.periodicX && (box.walls[0].present || box.walls[1].present))
        throw std::invalid_argument("a periodic x axis cannot have left or right walls");
    if (box.periodicZ && (box.walls[2].present || box.walls[3].present))
        throw std::invalid_argument("a periodic z axis cannot have bottom or top walls");

    m_bodies.resize(m_count);
    m_extra.resize(m_count);
    m_slot.resize(m_count);
    for (int k = 0; k < m_count; ++k) {
        const ParticleState& p = particles[k];
        if (!(p.diameter > 0.0) || !(p.mass > 0.0) || !p.position.allFinite() || !p.velocity.allFinite())
            throw std::invalid_argument("particle #" + std::to_string(k + 1) +
                                        ": diameter and mass must be > 0, position and velocity finite");
        const double radius = 0.5 * p.diameter;
        Body& b = m_bodies[k];
        b.r = p.position;
        b.v = p.velocity;
        b.t = startTime;
        b.eventTime = kInfinity;
        b.radius = radius;
        b.event = kNoEvent;
        b.changes = 0;
        m_extra[k] =
            Extra{p.omega, p.mass, m_config.inertiaFactor * p.mass * radius * radius, -kInfinity, 0, 0, 0, 0, k};
        m_slot[k] = k;
        m_totalMass += p.mass;
        m_maxDiameter = std::max(m_maxDiameter, p.diameter);

        // Inside the box?
        const double tol = kStartTolerance * p.diameter;
        const auto outside = [&](const char* what) {
            char buf[160];
            std::snprintf(buf, sizeof buf, "particle #%d at x = %.9g m, z = %.9g m lies %s", k + 1, p.position.x(),
                          p.position.y(), what);
            throw std::invalid_argument(buf);
        };
        if (box.walls[0].present && p.position.x() - radius < -tol) outside("beyond the left wall (x = 0)");
        if (box.walls[1].present && p.position.x() + radius > box.width + tol) outside("beyond the right wall");
        if (box.walls[2].present && p.position.y() - radius < -tol) outside("below the bottom wall (z = 0)");
        if (box.walls[3].present && p.position.y() + radius > box.height + tol) outside("above the top wall");
        if (box.periodicX && (p.position.x() < 0.0 || p.position.x() >= box.width))
            outside("outside the periodic range 0 <= x < width");
        if (box.periodicZ && (p.position.y() < 0.0 || p.position.y() >= box.height))
            outside("outside the periodic range 0 <= z < height");
    }
    if (m_config.cellSize > 0.0 && m_config.cellSize < m_maxDiameter)
        throw std::invalid_argument("engine cell size must be at least the largest diameter");

    buildGrid();

    // An overlapping start is an error (beyond the round-off of a touching lattice).
    const Overlap overlap = worstOverlap();
    if (overlap.fraction > kStartTolerance) {
        char buf[240];
        if (overlap.second >= 0)
            std::snprintf(buf, sizeof buf, "particles #%d and #%d overlap at start by %.3g of a diameter",
                          m_extra[overlap.first].input + 1, m_extra[overlap.second].input + 1, overlap.fraction);
        else
            std::snprintf(buf, sizeof buf, "particle #%d overlaps the %s wall at start by %.3g of a diameter",
                          m_extra[overlap.first].input + 1, sideName(overlap.wall), overlap.fraction);
        throw std::invalid_argument(buf);
    }

    m_lookAhead = LookAhead(m_count);
    m_queue.reset(m_count + 1);  // the last leaf is the schedule of actions
    keepQueueStampsInExtras();
    updateRoughness();
    m_stall = StallDetector(m_count, m_now);
    if (m_config.resortInterval > 0.0) renumber();
    predictAll();
}

// ---------------------------------------------------------------------------------------------
// Grid

template <class Queue>
void EngineT<Queue>::buildGrid() {
    const Boundaries& box = m_config.boundaries;
    double side = std::max(m_config.cellSize, m_maxDiameter);
    if (!(side > 0.0)) {
        // An empty engine (N = 0) without a configured cell size has no diameter to size the
        // cells by, and a side of 0 would make the cell counts infinite (an undefined conversion
        // to int). Any side works for no particles; a third of the box keeps every axis at three
        // cells or more.
        const bool boundedX = box.periodicX || box.walledX();
        const bool boundedZ = box.periodicZ || box.walledZ();
        side = std::min(boundedX ? box.width / 3.0 : kInfinity, boundedZ ? box.height / 3.0 : kInfinity);
        if (!(side > 0.0) || !std::isfinite(side)) side = 1.0;
    }
    double lo[2] = {kInfinity, kInfinity}, hi[2] = {-kInfinity, -kInfinity};
    for (const Body& b : m_bodies)
        for (int a = 0; a < 2; ++a) {
            lo[a] = std::min(lo[a], b.r[a]);
            hi[a] = std::max(hi[a], b.r[a]);
        }
    m_dilutionCells = false;
    if (m_config.cellSize <= 0.0 && m_count > 0 && !m_keepDiameterCells) {
        side = CellGrid::automaticSide(box, m_count, m_maxDiameter, lo, hi);
        m_dilutionCells = side > m_maxDiameter;
    }
    m_grid.build(box, side, m_count == 0, lo, hi);
    sizeScanScratch();
    for (int i = 0; i < m_count; ++i) {
        const auto [cx, cz] = m_grid.coordinatesOf(m_bodies[i].r);
        placeInCell(i, cx, cz);
    }
}

template <class Queue>
void EngineT<Queue>::shrinkCellsIfCrowded() {
    // Cells sized for a dilute start become a cost where the particles gather (a gas settling
    // into a pile, clusters of a cooling granular gas): a scan gathers 9 cells, so it grows
    // with the square of the cell side. Once crowded, the cells are the largest diameter for good.
    if (!m_grid.crowded(m_count)) return;
    for (int i = 0; i < m_count; ++i) advance(i);
    m_keepDiameterCells = true;
    buildGrid();
    predictAll();
}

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

template <class Queue>
Vec2 EngineT<Queue>::positionAt(int i, double time) const {
    const Body& b = m_bodies[i];
    return flightPosition(b.r, b.v, m_config.gravity, time - b.t);
}

template <class Queue>
Vec2 EngineT<Queue>::velocityAt(int i, double time) const {
    const Body& b = m_bodies[i];
    return flightVelocity(b.v, m_config.gravity, time - b.t);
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
void EngineT<Queue>::setWallMaterial(Side side, const Material& m) {
    m_config.boundaries.walls[static_cast<int>(side)].material = m;
    updateRoughness();
}

template <class Queue>
void EngineT<Queue>::setWallPresent(Side side, bool present) {
    Wall& wall = m_config.boundaries.walls[static_cast<int>(side)];
    if (wall.present == present) return;
    if (present &&
        ((side == Side::Left || side == Side::Right) ? m_config.boundaries.periodicX : m_config.boundaries.periodicZ))
        throw std::invalid_argument("cannot add a wall on a periodic axis");
    wall.present = present;
    predictAll();
}

template <class Queue>
void EngineT<Queue>::scaleVelocities(double factor) {
    for (int i = 0; i < m_count; ++i) {
        advance(i);
        m_bodies[i].v *= factor;
        ++m_bodies[i].changes;
        m_extra[i].omega *= factor;
    }
    predictAll();
}

template <class Queue>
void EngineT<Queue>::resetClock(double time) {
    const double shift = time - m_now;
    for (int i = 0; i < m_count; ++i) {
        advance(i);
        m_bodies[i].t = time;
        m_extra[i].lastCollision += shift;
    }
    std::vector<Scheduled> pending;
    while (!m_scheduled.empty()) {
        pending.push_back(m_scheduled.top());
        m_scheduled.pop();
    }
    for (Scheduled& item : pending) {
        item.time += shift;
        m_scheduled.push(std::move(item));
    }
    m_now = time;
    m_stall.restartWindowAt(time);
    predictAll();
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

// ---------------------------------------------------------------------------------------------
// Read-only views

template <class Queue>
ParticleState EngineT<Queue>::state(int k) const {
    const int i = m_slot[k];
    return ParticleState{positionAt(i, m_now), velocityAt(i, m_now), m_extra[i].omega, 2.0 * m_bodies[i].radius,
                         m_extra[i].mass};
}
template <class Queue>
Vec2 EngineT<Queue>::position(int k) const {
    return positionAt(m_slot[k], m_now);
}
template <class Queue>
Vec2 EngineT<Queue>::velocity(int k) const {
    return velocityAt(m_slot[k], m_now);
}
template <class Queue>
double EngineT<Queue>::omega(int k) const {
    return m_extra[m_slot[k]].omega;
}
template <class Queue>
double EngineT<Queue>::mass(int k) const {
    return m_extra[m_slot[k]].mass;
}
template <class Queue>
double EngineT<Queue>::diameter(int k) const {
    return 2.0 * m_bodies[m_slot[k]].radius;
}
template <class Queue>
double EngineT<Queue>::inertia(int k) const {
    return m_extra[m_slot[k]].inertia;
}
template <class Queue>
double EngineT<Queue>::lastCollisionTime(int k) const {
    return m_extra[m_slot[k]].lastCollision;
}

template <class Queue>
std::vector<ParticleState> EngineT<Queue>::states() const {
    std::vector<ParticleState> out(m_count);
    for (int k = 0; k < m_count; ++k) out[k] = state(k);
    return out;
}

template <class Queue>
Energies EngineT<Queue>::energies() const {
    Energies e;
    const Vec2& g = m_config.gravity;
    for (int i = 0; i < m_count; ++i) {
        const Extra& x = m_extra[i];
        e.translational += 0.5 * x.mass * velocityAt(i, m_now).squaredNorm();
        e.rotational += 0.5 * x.inertia * x.omega * x.omega;
        e.potential -= x.mass * g.dot(positionAt(i, m_now));
    }
    return e;
}

template <class Queue>
Vec2 EngineT<Queue>::momentum() const {
    Vec2 p = Vec2::Zero();
    for (int i = 0; i < m_count; ++i) p += m_extra[i].mass * velocityAt(i, m_now);
    return p;
}

template <class Queue>
double EngineT<Queue>::currentMaxOverlap() const {
    return std::max(0.0, worstOverlap().fraction);
}

template <class Queue>
typename EngineT<Queue>::Overlap EngineT<Queue>::worstOverlap() const {
    Overlap worst;
    const auto note = [&worst](double fraction, int first, int second, Side wall) {
        if (fraction > worst.fraction) worst = Overlap{fraction, first, second, wall};
    };
    const Boundaries& box = m_config.boundaries;
    for (int i = 0; i < m_count; ++i) {
        const Vec2 ri = positionAt(i, m_now);
        const double radius = m_bodies[i].radius;
        const double d = 2.0 * radius;
        if (box.walls[0].present) note((radius - ri.x()) / d, i, -1, Side::Left);
        if (box.walls[1].present) note((radius - (box.width - ri.x())) / d, i, -1, Side::Right);
        if (box.walls[2].present) note((radius - ri.y()) / d, i, -1, Side::Bottom);
        if (box.walls[3].present) note((radius - (box.height - ri.y())) / d, i, -1, Side::Top);
        const Extra& x = m_extra[i];
        for (const std::int32_t* block : m_grid.neighbourhood(x.wrappedX, x.wrappedZ))
            for (int member = 0; member < m_grid.occupancyOf(block); ++member) {
                const int j = block[member];
                if (j <= i) continue;
                const double sigma = radius + m_bodies[j].radius;
                const double dist = minimumImage(ri - positionAt(j, m_now)).norm();
                note((sigma - dist) / sigma, i, j, Side::Left);
            }
    }
    return worst;
}

template class EngineT<EventTree>;
template class EngineT<LadderQueue>;

}  // namespace grainreel::sim
