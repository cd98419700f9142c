// Building the engine and changing it between events: the checks of a set-up, the grid's
// sizing, and the controls that predict every event anew. Nothing here runs once an event, so
// it lives apart from the event loop (Engine.cpp).
#include "sim/Engine.hpp"

#include "sim/EventKind.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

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

#define GRAINREEL_ENGINE_SETUP(Queue)                                                                                  \
    template EngineT<Queue>::EngineT(const EngineConfig&, const std::vector<ParticleState>&, double);                  \
    template void EngineT<Queue>::buildGrid();                                                                         \
    template void EngineT<Queue>::shrinkCellsIfCrowded();                                                              \
    template void EngineT<Queue>::setWallMaterial(Side, const Material&);                                              \
    template void EngineT<Queue>::setWallPresent(Side, bool);                                                          \
    template void EngineT<Queue>::scaleVelocities(double);                                                             \
    template void EngineT<Queue>::resetClock(double);
GRAINREEL_ENGINE_SETUP(EventTree)
GRAINREEL_ENGINE_SETUP(LadderQueue)
#undef GRAINREEL_ENGINE_SETUP

}  // namespace grainreel::sim
