#pragma once
/// The event-driven (ED) hard-sphere engine: discs in the x-z plane fly on parabolas between
/// instantaneous collisions (Luding et al., section "The Simulation Method").
///
/// Design (see ARCHITECTURE.md):
///  - one predicted event per particle (pair contact, wall contact, cell crossing) in the event
///    queue. A pair event is held by the particle that predicted it only, with the partner's
///    count of velocity changes then: an event whose partner has changed since is recognised as
///    stale when it comes up and merely triggers a new prediction. A pair is only scheduled if it
///    is earlier than the partner's own event (Isobe 1999), which keeps every pair's contact no
///    earlier than the earlier of the two particles' events: the partner, at its own event, is
///    predicted anew and finds the pair then.
///  - lazy updates: each particle stores its state at its own time and is only brought forward
///    when it takes part in an event;
///  - a cell grid of side >= the largest diameter, so only the 3x3 neighbouring cells are searched;
///    along open (non-periodic) axes the grid wraps like a hash, so falling piles need no bounds;
///  - particles are periodically renumbered in cell order so neighbours are neighbours in memory;
///  - scheduled actions (samples, dumps, parameter switches) are a leaf of the same queue;
///  - for large N, the events the queue lists next are prefetched (sim/LookAhead.hpp);
///  - a run whose events stop advancing time stops as stalled (sim/StallDetector.hpp).
/// Particles are addressed from outside by their input index k = 0..N-1 (the paper's number is
/// k + 1), whatever the internal order.

#include "sim/CellGrid.hpp"
#include "sim/CollisionRule.hpp"
#include "sim/EventTree.hpp"
#include "sim/LadderQueue.hpp"
#include "sim/HugePages.hpp"
#include "sim/LookAhead.hpp"
#include "sim/Material.hpp"
#include "sim/StallDetector.hpp"
#include "sim/Vec.hpp"

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <queue>
#include <string>
#include <vector>

namespace grainreel::sim {

class StateWriter;  // sim/BinaryState.hpp
class StateReader;

enum class Side : int { Left = 0, Right = 1, Bottom = 2, Top = 3 };

/// How far, in diameters, a particle may lie outside the box or overlap another at the start:
/// the round-off of generated lattices and of positions written to text. The app's start-file
/// check uses the same tolerance, so what it accepts the engine accepts.
inline constexpr double kStartTolerance = 1e-9;
inline constexpr std::array<Side, 4> kAllSides{Side::Left, Side::Right, Side::Bottom, Side::Top};
const char* sideName(Side side);

struct Wall {
    bool present = false;
    Material material;
};

/// The box: side walls at x = 0 and x = width, bottom at z = 0, top at z = height.
/// A periodic axis has no walls; its period is width (x) or height (z).
struct Boundaries {
    double width = 0.0;
    double height = 0.0;
    bool periodicX = false;
    bool periodicZ = false;
    std::array<Wall, 4> walls{};  ///< indexed by Side
    /// A wall at both ends of x (left and right) or of z (bottom and top).
    bool walledX() const { return walls[0].present && walls[1].present; }
    bool walledZ() const { return walls[2].present && walls[3].present; }
};

struct EngineConfig {
    Boundaries boundaries;
    Vec2 gravity{0.0, -9.81};
    Material particleMaterial;
    double inertiaFactor = 0.4;       ///< q in I = q m (d/2)^2
    double tc = 0.0;                  ///< TC-model cut-off (Luding & McNamara 1998), 0 = off
    double plateFriction = 0.0;       ///< kappa of afterPlateFriction (CollisionRule.hpp), 0 = off
    double cellSize = 0.0;            ///< 0 = automatic: the largest diameter, larger when dilute
    double resortInterval = 20.0;     ///< collisions per particle between renumberings, 0 = never
    double stallRate = 1.0e6;         ///< events per particle per characteristicTime that mean a stall
    double characteristicTime = 0.0;  ///< d / v, for the stall rate; 0 = stall detection off
};

struct ParticleState {
    Vec2 position{0.0, 0.0};
    Vec2 velocity{0.0, 0.0};
    double omega = 0.0;
    double diameter = 1.0;
    double mass = 1.0;
};

/// What observers see of each collision, after it was resolved.
struct CollisionEvent {
    double time;
    int particle;                      ///< input index of particle 1
    int partner;                       ///< input index of particle 2, or -1 for a wall
    Side wall;                         ///< the wall, when partner == -1
    Vec2 normal;                       ///< n = (r_1 - r_2)/|r_1 - r_2|, or the wall normal into the particle
    Vec2 impulse;                      ///< Delta P on particle 1 (Eq. 1); particle 2 or the wall gets -impulse
    double normalImpulse;              ///< n . Delta P >= 0
    double contactDistance;            ///< |r_1 - r_2| (pairs) -- the virial's lever arm
    double energyChange;               ///< kinetic (translational + rotational) energy change, <= 0
    double translationalEnergyChange;  ///< the translational part of energyChange
    bool elasticByTc;                  ///< made elastic and smooth by the TC model
};

/// Per-collision callback (DynamO's output plugins): sees the event, cannot change the engine.
class CollisionObserver {
public:
    virtual ~CollisionObserver() = default;
    virtual void onCollision(const CollisionEvent& event) = 0;
};

struct Counters {
    std::uint64_t events = 0;      ///< every event taken from the queue
    std::uint64_t collisions = 0;  ///< particle-particle collisions
    std::uint64_t wallCollisions = 0;
    std::uint64_t tcCollisions = 0;  ///< collisions (pair or wall) made elastic by the TC model
    std::uint64_t staleEvents = 0;   ///< predictions invalidated by a partner's change
    std::uint64_t cellCrossings = 0;
    std::uint64_t resorts = 0;  ///< renumberings (EngineConfig::resortInterval)
    double maxOverlap = 0.0;    ///< largest overlap met at a contact, as a fraction of d
};

enum class RunStatus { Completed, Stopped, Stalled };

struct Energies {
    double translational = 0.0;  ///< sum m v^2 / 2
    double rotational = 0.0;     ///< sum I omega^2 / 2
    double potential = 0.0;      ///< -sum m g . r
    double total() const { return translational + rotational + potential; }
};

/// Queue: LadderQueue or EventTree (tournament tree); Engine is the one chosen by measurement.
template <class Queue>
class EngineT {
public:
    /// Throws std::invalid_argument for an impossible set-up (overlapping start, particle outside
    /// the box, periodic box smaller than three cells); the message names the particle.
    EngineT(const EngineConfig& config, const std::vector<ParticleState>& particles, double startTime);
    /// Not copyable: the queue keeps its stamps in this engine's records (keepQueueStampsInExtras),
    /// so a copy would write into the original's. Moving keeps the records where they are.
    EngineT(const EngineT&) = delete;
    EngineT& operator=(const EngineT&) = delete;
    EngineT(EngineT&&) = default;
    EngineT& operator=(EngineT&&) = default;

    int size() const { return m_count; }
    double now() const { return m_now; }
    const EngineConfig& config() const { return m_config; }
    const Counters& counters() const { return m_counters; }
    const StallReport& stallReport() const { return m_stall.report(); }
    /// The neighbour grid's cell sides along x and z (EngineConfig::cellSize, or the automatic
    /// choice).
    Vec2 cellSides() const { return Vec2(m_grid.x().cell, m_grid.z().cell); }

    /// State of particle k (input index) at now().
    ParticleState state(int k) const;
    Vec2 position(int k) const;
    Vec2 velocity(int k) const;
    double omega(int k) const;
    double mass(int k) const;
    double diameter(int k) const;
    double inertia(int k) const;
    double lastCollisionTime(int k) const;
    std::vector<ParticleState> states() const;
    Energies energies() const;
    Vec2 momentum() const;
    double totalMass() const { return m_totalMass; }

    // Control, between events: from a scheduled action or between runUntil calls.
    /// Relaxation mode: every contact elastic and smooth whatever the materials.
    void setElasticSmooth(bool on) {
        m_elasticSmooth = on;
        updateRoughness();
    }
    void setParticleMaterial(const Material& m) {
        m_config.particleMaterial = m;
        updateRoughness();
    }
    void setWallMaterial(Side side, const Material& m);
    void setTc(double tc) { m_config.tc = tc; }
    /// Adds or removes a wall (e.g. the bottom at t = 0); every event is predicted anew.
    void setWallPresent(Side side, bool present);
    /// Multiplies every velocity and angular velocity by factor; every event is predicted anew.
    void scaleVelocities(double factor);
    /// Relabels the present instant as `time` (a relaxation of unknown length ends at t = 0):
    /// every particle is brought to now and events are predicted anew. Pending scheduled actions
    /// move with the clock.
    void resetClock(double time);
    /// Runs action at the given time, through the event queue (after every event before it).
    void schedule(double time, std::function<void()> action);
    /// Ends the current runUntil after the current event, or the next one after its first
    /// event. Safe to call from another thread (a signal watcher).
    void requestStop() { m_stopRequested.set(); }
    void addObserver(CollisionObserver* observer) { m_observers.push_back(observer); }

    /// Processes events up to and including endTime; afterwards now() == endTime unless stopped
    /// or stalled.
    RunStatus runUntil(double endTime);

    /// Largest overlap between any two particles or a particle and a wall at now(), as a
    /// fraction of the (mean) diameter. O(N); for tests and debug checks.
    double currentMaxOverlap() const;
    /// Checks the engine's invariants at now(), between runUntil calls or from a scheduled
    /// action: the numbering; every particle filed once in its cell, its centre inside it; no
    /// overlap beyond overlapTolerance (a fraction of the diameter); Isobe's invariant (for every
    /// pair, the earlier of the two particles' events is no later than their contact); and the
    /// queue's next event the least of the particles' and the schedule's. Returns what fails, a
    /// line each (the first 10), or "" if all hold. O(N); asks the queue for its next event,
    /// which changes none of its answers.
    std::string checkInvariants(double overlapTolerance = 1e-9);

    // Checkpoints (sim/BinaryState.hpp), between runUntil calls only: after a run completed,
    // stopped (requestStop) or stalled, not from inside a scheduled action or an observer.
    /// Writes everything that decides the rest of the trajectory: the configuration as it is
    /// now (materials, walls, t_c), the clock, every particle's record (state at its own time,
    /// predicted event, change counts, spin, cell), the numbering, the cell grid with the order
    /// of the members in each cell, the flags, the counters and the stall window. Not written:
    /// the scheduled actions and the observers (functions and pointers; see readState), and the
    /// event queue, which readState rebuilds from the particles' predicted events (exact: see
    /// EngineState.cpp).
    void writeState(StateWriter& out) const;
    /// The engine that wrote `in`, continuing exactly as it would have (same events in the same
    /// order, same numbers), for either queue whichever wrote it. Its schedule is empty and it
    /// has no observers: the caller schedules its pending actions again, at their times and in
    /// the order they were first scheduled (ties at one instant run in that order), and adds
    /// its observers (restored with their own readState). Throws std::runtime_error
    /// ("checkpoint: ...") for a truncated or inconsistent stream.
    static EngineT readState(StateReader& in);
    /// The 64-bit FNV-1a hash of writeState's bytes: engines with equal digests are in the same
    /// state, to the bit (tests compare engines with it). O(N).
    std::uint64_t stateDigest() const;

private:
    EngineT() = default;  ///< for readState

    struct alignas(64) Body {
        Vec2 r;            ///< position at time t
        Vec2 v;            ///< velocity at time t
        double t;          ///< the particle's own time (lazy update)
        double eventTime;  ///< its predicted event
        double radius;
        std::int32_t event;  ///< >= 0: pair partner (internal index); < 0: a code (sim/EventKind.hpp)
        /// Counts the changes of the particle's velocity: a pair event predicted by a partner
        /// holds the count it saw (Extra::partnerChanges), and is void once it moved on.
        std::uint32_t changes;
    };
    struct alignas(64) Extra {  // one line: a record across two lines is two misses
        double omega;
        double mass;
        double inertia;
        double lastCollision;
        std::int32_t cellX;  ///< cell coordinates (unbounded along open axes)
        std::int32_t cellZ;
        std::int32_t wrappedX;  ///< the same, wrapped into the grid
        std::int32_t wrappedZ;
        std::int32_t input;                ///< input index
        std::int32_t cell = -1;            ///< index of its cell's block
        std::uint32_t partnerChanges = 0;  ///< the pair partner's Body::changes when predicted
        /// The event queue's stamp of this particle, where the queue keeps it here
        /// (LadderQueue::keepStampsAt): every event reads this line anyway.
        std::uint32_t queueStamp = 0;
    };
    static_assert(sizeof(Body) == 64 && sizeof(Extra) == 64);
    struct Overlap {
        double fraction = -kInfinity;
        int first = -1;
        int second = -1;  ///< -1: a wall
        Side wall = Side::Left;
    };
    Overlap worstOverlap() const;

    struct Scheduled {
        double time;
        std::uint64_t order;
        std::function<void()> action;
        bool operator>(const Scheduled& o) const { return time > o.time || (time == o.time && order > o.order); }
    };

    /// Builds the grid with the configured or automatic cell side and files every particle.
    void buildGrid();
    /// Back to cells of the largest diameter where the particles of a dilute start gathered.
    void shrinkCellsIfCrowded();
    void placeInCell(int i, int cx, int cz);
    void unlinkFromCell(int i) { m_grid.remove(m_extra[i].cell, i); }
    void sizeScanScratch();
    void advance(int i);
    Vec2 positionAt(int i, double time) const;
    Vec2 velocityAt(int i, double time) const;
    /// The periodic image of a separation closest to zero.
    Vec2 minimumImage(Vec2 dr) const {
        const CellGrid::Axis &x = m_grid.x(), &z = m_grid.z();
        if (x.periodic) {
            if (dr.x() > 0.5 * x.period)
                dr.x() -= x.period;
            else if (dr.x() < -0.5 * x.period)
                dr.x() += x.period;
        }
        if (z.periodic) {
            if (dr.y() > 0.5 * z.period)
                dr.y() -= z.period;
            else if (dr.y() < -0.5 * z.period)
                dr.y() += z.period;
        }
        return dr;
    }
    /// Predicts particle i's next event; files it in the queue unless updateQueue is false
    /// (predictAll files all at once).
    void predict(int i, bool updateQueue = true);
    template <bool kPeriodic, bool kGravity>
    void scanNeighbours(int i, double& best, std::int32_t& partner) const;
    void predictAll();
    void setEvent(int i, double time, std::int32_t event, bool updateQueue);
    void collidePair(int i, int j);
    void collideWall(int i, Side side);
    void crossCell(int i, int direction);
    void runScheduled();
    /// Carries out particle i's predicted event at now(); returns the partner of a collision,
    /// or -1 (a wall, a cell crossing, a stale prediction).
    int processEvent(int i);
    /// processEvent's work, without applying deferred queue updates.
    int carryOut(int i);
    /// Renumbers the particles in cell order (every EngineConfig::resortInterval collisions
    /// per particle), so that neighbours are neighbours in memory.
    void renumber();
    /// Where the queue can, it keeps the particles' stamps in their Extra records (after each
    /// move of the records).
    void keepQueueStampsInExtras();
    void updateRoughness();
    /// Closes a full stall window; after a stall, traces the next events to name the culprits
    /// (StallDetector) and returns true.
    bool checkStall();

    EngineConfig m_config;
    int m_count = 0;
    double m_now = 0.0;
    double m_totalMass = 0.0;
    double m_maxDiameter = 0.0;
    bool m_elasticSmooth = false;
    bool m_particleRough = false;
    std::array<bool, 4> m_wallRough{};
    /// An atomic flag that moves with the engine (std::atomic alone would make it immovable).
    struct StopFlag {
        std::atomic<bool> value{false};
        StopFlag() = default;
        StopFlag(StopFlag&& o) noexcept : value(o.value.load()) {}
        StopFlag& operator=(StopFlag&& o) noexcept {
            value = o.value.load();
            return *this;
        }
        void set() { value.store(true, std::memory_order_relaxed); }
        /// True once after set(): clears it.
        bool take() { return value.load(std::memory_order_relaxed) && value.exchange(false); }
    };
    StopFlag m_stopRequested;
    bool m_dilutionCells = false;      ///< the automatic cells are larger than the diameter
    bool m_keepDiameterCells = false;  ///< they were, until the particles gathered
    LookAhead m_lookAhead;

    LargeVector<Body> m_bodies;
    LargeVector<Extra> m_extra;
    LargeVector<std::int32_t> m_slot;  ///< input index -> internal index

    CellGrid m_grid;
    mutable std::vector<std::int32_t> m_candidates;  ///< scratch: the gathered neighbourhood
    mutable std::vector<double> m_scanColumns;       ///< scratch: their flights, in columns
    int m_scanStride = 0;

    Queue m_queue;
    std::priority_queue<Scheduled, std::vector<Scheduled>, std::greater<>> m_scheduled;
    std::uint64_t m_scheduleOrder = 0;

    std::vector<CollisionObserver*> m_observers;
    Counters m_counters;
    std::uint64_t m_collisionsAtRenumber = 0;
    StallDetector m_stall;
};

/// The engine with the queue chosen by measurement (docs/performance.md).
using Engine = EngineT<LadderQueue>;

}  // namespace grainreel::sim
