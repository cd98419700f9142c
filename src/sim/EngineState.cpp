// Checkpoints of the engine (Engine.hpp, writeState and readState). In a file of their own:
// GCC's inlining budget grows with the file, so in Engine.cpp they would change how the event
// loop is compiled; here Engine.cpp's code stays as measured.
#include "sim/BinaryState.hpp"
#include "sim/Engine.hpp"
#include "sim/EventKind.hpp"

#include <cmath>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>

namespace grainreel::sim {

// The queue is not written: readState files each particle's predicted event (eventTime, its
// internal index as the leaf) with assignAll, and the caller's schedule() sets the schedule's
// leaf. That is exact because what both queues answer, minLeaf and minTime, is at every call
// the least (time, leaf) pair over the leaves' latest finite times, ties to the lower leaf,
// whatever the updates that led there: EventTree holds one time per leaf and a tournament over
// them; LadderQueue holds older entries too, but answers from live entries only, and its tiers
// are ordered (LadderQueue.hpp, "Answers"). Nothing else the queue says reaches a result:
// nextUpcoming only picks what to prefetch. So the restored queue answers as the original
// would have, and the trajectory follows. The stamps are the queue's own; they start afresh.

namespace {

/// Version of the engine section: bump it when the layout below changes.
constexpr std::uint32_t kEngineStateVersion = 2;  // 2: plate friction

void putMaterial(StateWriter& out, const Material& m) {
    out.put(m.normalRestitution);
    out.put(m.friction);
    out.put(m.maxTangentialRestitution);
}

Material getMaterial(StateReader& in, std::string_view what) {
    Material m;
    m.normalRestitution = in.get<double>(what);
    m.friction = in.get<double>(what);
    m.maxTangentialRestitution = in.get<double>(what);
    return m;
}

}  // namespace

template <class Queue>
void EngineT<Queue>::writeState(StateWriter& out) const {
    out.putTag("ENGN");
    out.put(kEngineStateVersion);

    // The configuration as it is now: materials, walls and t_c may have changed during the run.
    const Boundaries& box = m_config.boundaries;
    out.put(box.width);
    out.put(box.height);
    out.put(box.periodicX);
    out.put(box.periodicZ);
    for (const Wall& wall : box.walls) {
        out.put(wall.present);
        putMaterial(out, wall.material);
    }
    out.put(m_config.gravity);
    putMaterial(out, m_config.particleMaterial);
    for (double x : {m_config.inertiaFactor, m_config.tc, m_config.plateFriction, m_config.cellSize,
                     m_config.resortInterval, m_config.stallRate, m_config.characteristicTime})
        out.put(x);

    out.put(static_cast<std::int32_t>(m_count));
    out.put(m_now);
    out.put(m_totalMass);
    out.put(m_maxDiameter);
    out.put(m_elasticSmooth);
    out.put(m_dilutionCells);
    out.put(m_keepDiameterCells);

    m_grid.write(out);

    // The particles in internal order, a column per field.
    const auto column = [&]<class T>(T (*field)(const Body&, const Extra&)) {
        std::vector<T> values(m_count);
        for (int i = 0; i < m_count; ++i) values[i] = field(m_bodies[i], m_extra[i]);
        out.putVector(values);
    };
    column(+[](const Body& b, const Extra&) { return b.r.x(); });
    column(+[](const Body& b, const Extra&) { return b.r.y(); });
    column(+[](const Body& b, const Extra&) { return b.v.x(); });
    column(+[](const Body& b, const Extra&) { return b.v.y(); });
    column(+[](const Body& b, const Extra&) { return b.t; });
    column(+[](const Body& b, const Extra&) { return b.eventTime; });
    column(+[](const Body& b, const Extra&) { return b.radius; });
    column(+[](const Body& b, const Extra&) { return b.event; });
    column(+[](const Body& b, const Extra&) { return b.changes; });
    column(+[](const Body&, const Extra& x) { return x.omega; });
    column(+[](const Body&, const Extra& x) { return x.mass; });
    column(+[](const Body&, const Extra& x) { return x.inertia; });
    column(+[](const Body&, const Extra& x) { return x.lastCollision; });
    column(+[](const Body&, const Extra& x) { return x.cellX; });
    column(+[](const Body&, const Extra& x) { return x.cellZ; });
    column(+[](const Body&, const Extra& x) { return x.wrappedX; });
    column(+[](const Body&, const Extra& x) { return x.wrappedZ; });
    column(+[](const Body&, const Extra& x) { return x.input; });
    column(+[](const Body&, const Extra& x) { return x.cell; });
    column(+[](const Body&, const Extra& x) { return x.partnerChanges; });
    out.putVector(m_slot);

    for (std::uint64_t n :
         {m_counters.events, m_counters.collisions, m_counters.wallCollisions, m_counters.tcCollisions,
          m_counters.staleEvents, m_counters.cellCrossings, m_counters.resorts})
        out.put(n);
    out.put(m_counters.maxOverlap);
    out.put(m_collisionsAtRenumber);

    m_stall.writeState(out);
    out.putTag("ENGE");
}

template <class Queue>
EngineT<Queue> EngineT<Queue>::readState(StateReader& in) {
    in.expectTag("ENGN");
    if (const auto version = in.get<std::uint32_t>("engine section version"); version != kEngineStateVersion)
        throw std::runtime_error("checkpoint: engine section of version " + std::to_string(version) +
                                 ", this build reads version " + std::to_string(kEngineStateVersion));
    const auto require = [](bool ok, std::string_view what) {
        if (!ok) throw corruptCheckpoint(what);
    };
    EngineT e;

    Boundaries& box = e.m_config.boundaries;
    box.width = in.get<double>("engine box");
    box.height = in.get<double>("engine box");
    box.periodicX = in.get<bool>("engine box");
    box.periodicZ = in.get<bool>("engine box");
    for (Wall& wall : box.walls) {
        wall.present = in.get<bool>("engine walls");
        wall.material = getMaterial(in, "engine walls");
    }
    e.m_config.gravity = in.get<Vec2>("engine configuration");
    e.m_config.particleMaterial = getMaterial(in, "engine configuration");
    for (double* x : {&e.m_config.inertiaFactor, &e.m_config.tc, &e.m_config.plateFriction, &e.m_config.cellSize,
                      &e.m_config.resortInterval, &e.m_config.stallRate, &e.m_config.characteristicTime})
        *x = in.get<double>("engine configuration");

    const auto count = in.get<std::int32_t>("engine particle count");
    require(count >= 0 && count < std::numeric_limits<std::int32_t>::max(), "engine particle count");
    e.m_count = count;
    e.m_now = in.get<double>("engine clock");
    e.m_totalMass = in.get<double>("engine totals");
    e.m_maxDiameter = in.get<double>("engine totals");
    e.m_elasticSmooth = in.get<bool>("engine flags");
    e.m_dilutionCells = in.get<bool>("engine flags");
    e.m_keepDiameterCells = in.get<bool>("engine flags");

    e.m_grid.read(in);
    const CellGrid& grid = e.m_grid;

    const std::uint64_t n = static_cast<std::uint64_t>(count);
    const auto doubles = [&](std::string_view what) { return in.getVector<double>(what, n); };
    const auto ints = [&](std::string_view what) { return in.getVector<std::int32_t>(what, n); };
    const auto rx = doubles("engine positions"), rz = doubles("engine positions");
    const auto vx = doubles("engine velocities"), vz = doubles("engine velocities");
    const auto t = doubles("engine particle times"), eventTime = doubles("engine event times");
    const auto radius = doubles("engine radii");
    const auto event = ints("engine events");
    const auto changes = in.getVector<std::uint32_t>("engine change counts", n);
    const auto omega = doubles("engine spins"), mass = doubles("engine masses");
    const auto inertia = doubles("engine inertias"), lastCollision = doubles("engine last collisions");
    const auto cellX = ints("engine cell coordinates"), cellZ = ints("engine cell coordinates");
    const auto wrappedX = ints("engine cell coordinates"), wrappedZ = ints("engine cell coordinates");
    const auto input = ints("engine input indices"), cell = ints("engine cell indices");
    const auto partnerChanges = in.getVector<std::uint32_t>("engine partner change counts", n);
    e.m_slot = in.getVector<std::int32_t, HugePageAllocator<std::int32_t>>("engine numbering", n);

    e.m_bodies.resize(count);
    e.m_extra.resize(count);
    for (int i = 0; i < count; ++i) {
        require(radius[i] > 0.0 && std::isfinite(radius[i]) && mass[i] > 0.0, "engine particle sizes");
        require(event[i] < count && (event[i] >= 0 || isEventCode(event[i])), "engine events");
        require(input[i] >= 0 && input[i] < count && e.m_slot[input[i]] == i, "engine numbering");
        const CellGrid::Place place = grid.placeOf(cellX[i], cellZ[i]);
        require(wrappedX[i] == place.wrappedX && wrappedZ[i] == place.wrappedZ && cell[i] == place.cell,
                "engine cell indices");
        Body& b = e.m_bodies[i];
        b.r = Vec2(rx[i], rz[i]);
        b.v = Vec2(vx[i], vz[i]);
        b.t = t[i];
        b.eventTime = eventTime[i];
        b.radius = radius[i];
        b.event = event[i];
        b.changes = changes[i];
        e.m_extra[i] = Extra{omega[i],    mass[i],     inertia[i], lastCollision[i], cellX[i],          cellZ[i],
                             wrappedX[i], wrappedZ[i], input[i],   cell[i],          partnerChanges[i], 0};
    }
    // Every particle once in the block of its own cell.
    std::vector<bool> seen(count, false);
    std::int64_t members = 0;
    for (std::size_t c = 0; c < grid.cellCount(); ++c) {
        const int held = grid.occupancy(c);
        require(held >= 0 && held < grid.blockSize(), "engine cells");
        for (const std::int32_t i : grid.members(c)) {
            require(i >= 0 && i < count && !seen[i] && static_cast<std::size_t>(e.m_extra[i].cell) == c,
                    "engine cells");
            seen[i] = true;
        }
        members += held;
    }
    require(members == count, "engine cells");

    for (std::uint64_t* x :
         {&e.m_counters.events, &e.m_counters.collisions, &e.m_counters.wallCollisions, &e.m_counters.tcCollisions,
          &e.m_counters.staleEvents, &e.m_counters.cellCrossings, &e.m_counters.resorts})
        *x = in.get<std::uint64_t>("engine counters");
    e.m_counters.maxOverlap = in.get<double>("engine counters");
    e.m_collisionsAtRenumber = in.get<std::uint64_t>("engine counters");

    e.m_stall.readState(in);
    in.expectTag("ENGE");

    // What follows from the above, and the queue from the predicted events.
    e.m_lookAhead = LookAhead(e.m_count);
    e.updateRoughness();
    e.sizeScanScratch();
    e.m_queue.reset(e.m_count + 1);
    e.keepQueueStampsInExtras();
    e.m_queue.assignAll([&e](int leaf) { return leaf < e.m_count ? e.m_bodies[leaf].eventTime : kInfinity; });
    return e;
}

template <class Queue>
std::uint64_t EngineT<Queue>::stateDigest() const {
    DigestBuffer buffer;
    std::ostream stream(&buffer);
    StateWriter out(stream);
    writeState(out);
    return buffer.digest();
}

template void EngineT<EventTree>::writeState(StateWriter&) const;
template void EngineT<LadderQueue>::writeState(StateWriter&) const;
template EngineT<EventTree> EngineT<EventTree>::readState(StateReader&);
template EngineT<LadderQueue> EngineT<LadderQueue>::readState(StateReader&);
template std::uint64_t EngineT<EventTree>::stateDigest() const;
template std::uint64_t EngineT<LadderQueue>::stateDigest() const;

}  // namespace grainreel::sim
