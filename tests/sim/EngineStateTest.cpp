// Checkpoints: a run stopped between events, written, read back by a fresh engine and continued
// is the uninterrupted run, to the bit.
#include "sim/BinaryState.hpp"
#include "sim/ElasticGas.hpp"
#include "sim/Engine.hpp"
#include "sim/Preparation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <optional>
#include <sstream>

using namespace grainreel::sim;

namespace {

ParticleState disc(Vec2 r, double d, double m) {
    ParticleState p;
    p.position = r;
    p.diameter = d;
    p.mass = m;
    return p;
}

/// What the scenarios schedule. Stop ends a checkpointed run's runUntil (the run it is
/// compared with ignores it); Sample records the engine's digest; Dissipate ends an
/// elastic-smooth start and switches to the scenario's rough material.
enum class Act { Stop, Sample, RemoveBottom, Dissipate };

struct Scenario {
    EngineConfig config;
    std::vector<ParticleState> particles;
    bool startElasticSmooth = false;
    Material dissipative;     ///< for Act::Dissipate
    double checkpoint = 0.0;  ///< runUntil's end for the run to be checkpointed
    double end = 0.0;
    std::vector<std::pair<double, Act>> actions;  ///< scheduled at the start, in this order
};

/// Hashes every collision reported (FNV-1a over its fields), so two runs compare event by event.
struct CollisionLog : CollisionObserver {
    std::uint64_t hash = 0xcbf29ce484222325ull;
    std::uint64_t count = 0;
    template <class T>
    void add(const T& value) {
        unsigned char bytes[sizeof(T)];
        std::memcpy(bytes, &value, sizeof(T));
        for (unsigned char b : bytes) hash = (hash ^ b) * 0x100000001b3ull;
    }
    void onCollision(const CollisionEvent& e) override {
        add(e.time);
        add(e.particle);
        add(e.partner);
        add(e.wall);
        for (double x : {e.normal.x(), e.normal.y(), e.impulse.x(), e.impulse.y(), e.normalImpulse, e.contactDistance,
                         e.energyChange, e.translationalEnergyChange})
            add(x);
        add(e.elasticByTc);
        ++count;
    }
};

/// A run as an application holds it: the engine, its observer, and which scheduled actions
/// have run. save() writes all of it; restore() builds it anew in a fresh object.
template <class Queue>
class Run {
public:
    Run(const Scenario& s, bool stops) : m_scenario(s), m_stops(stops), m_done(s.actions.size(), false) {
        m_engine.emplace(s.config, s.particles, 0.0);
        if (s.startElasticSmooth) m_engine->setElasticSmooth(true);
        m_engine->addObserver(&m_log);
        for (std::size_t k = 0; k < s.actions.size(); ++k) scheduleAction(k);
    }

    /// The run that save() wrote, continued here (a run holds its own address in its actions:
    /// built in place, never moved).
    Run(const Scenario& s, std::istream& bytes) : m_scenario(s), m_stops(true), m_done(s.actions.size(), false) {
        StateReader in(bytes);
        m_engine.emplace(EngineT<Queue>::readState(in));
        m_log.hash = in.get<std::uint64_t>("log");
        m_log.count = in.get<std::uint64_t>("log");
        m_samples = in.getVector<std::uint64_t>("samples");
        const auto done = in.getVector<std::uint8_t>("done", s.actions.size());
        for (std::size_t k = 0; k < done.size(); ++k) m_done[k] = done[k] != 0;
        // The pending actions again, in the order they were first scheduled.
        m_engine->addObserver(&m_log);
        for (std::size_t k = 0; k < s.actions.size(); ++k)
            if (!m_done[k]) scheduleAction(k);
    }
    Run(const Run&) = delete;
    Run& operator=(const Run&) = delete;

    void save(std::ostream& bytes) const {
        StateWriter out(bytes);
        m_engine->writeState(out);
        out.put(m_log.hash);
        out.put(m_log.count);
        out.putVector(m_samples);
        std::vector<std::uint8_t> done(m_done.begin(), m_done.end());
        out.putVector(done);
    }

    /// Runs to endTime; a stop only interrupts when stopAtStop.
    RunStatus runTo(double endTime, bool stopAtStop) {
        RunStatus status;
        while ((status = m_engine->runUntil(endTime)) == RunStatus::Stopped && !stopAtStop) {}
        return status;
    }

    EngineT<Queue>& engine() { return *m_engine; }
    const CollisionLog& log() const { return m_log; }
    const std::vector<std::uint64_t>& samples() const { return m_samples; }

private:
    void scheduleAction(std::size_t k) {
        const auto [time, act] = m_scenario.actions[k];
        m_engine->schedule(time, [this, k, act] {
            m_done[k] = true;
            EngineT<Queue>& e = *m_engine;
            switch (act) {
            case Act::Stop:
                if (m_stops) e.requestStop();
                break;
            case Act::Sample: m_samples.push_back(e.stateDigest()); break;
            case Act::RemoveBottom: e.setWallPresent(Side::Bottom, false); break;
            case Act::Dissipate:
                e.setElasticSmooth(false);
                e.setParticleMaterial(m_scenario.dissipative);
                break;
            }
        });
    }

    const Scenario& m_scenario;
    bool m_stops;
    std::optional<EngineT<Queue>> m_engine;
    CollisionLog m_log;
    std::vector<std::uint64_t> m_samples;
    std::vector<bool> m_done;
};

void expectSameCounters(const Counters& a, const Counters& b) {
    EXPECT_EQ(a.events, b.events);
    EXPECT_EQ(a.collisions, b.collisions);
    EXPECT_EQ(a.wallCollisions, b.wallCollisions);
    EXPECT_EQ(a.tcCollisions, b.tcCollisions);
    EXPECT_EQ(a.staleEvents, b.staleEvents);
    EXPECT_EQ(a.cellCrossings, b.cellCrossings);
    EXPECT_EQ(a.resorts, b.resorts);
    EXPECT_EQ(a.maxOverlap, b.maxOverlap);
}

/// What happened around the checkpoint, for the scenarios' own checks.
struct Outcome {
    double checkpointTime = 0.0;
    Counters atCheckpoint;
    Counters atEnd;
    Vec2 cellsAtCheckpoint, cellsAtEnd;
};

/// Runs the scenario uninterrupted (queue Q) and checkpointed (written by Q, read by R), and
/// requires the same collisions, samples, particles, counters and digest at the end.
template <class Q, class R = Q>
Outcome expectCheckpointChangesNothing(const Scenario& s) {
    Run<Q> whole(s, false);
    EXPECT_EQ(whole.runTo(s.end, false), RunStatus::Completed);

    Outcome outcome;
    std::stringstream bytes;
    {
        Run<Q> first(s, true);
        const RunStatus status = first.runTo(s.checkpoint, true);
        EXPECT_NE(status, RunStatus::Stalled);
        outcome.checkpointTime = first.engine().now();
        outcome.atCheckpoint = first.engine().counters();
        outcome.cellsAtCheckpoint = first.engine().cellSides();
        first.save(bytes);
    }  // the first engine is gone: nothing of it survives but the bytes
    Run<R> second(s, bytes);
    EXPECT_EQ(second.runTo(s.end, false), RunStatus::Completed);

    EngineT<Q>& a = whole.engine();
    EngineT<R>& b = second.engine();
    outcome.atEnd = b.counters();
    outcome.cellsAtEnd = b.cellSides();
    EXPECT_EQ(a.now(), b.now());
    expectSameCounters(a.counters(), b.counters());
    EXPECT_EQ(whole.log().count, second.log().count);
    EXPECT_EQ(whole.log().hash, second.log().hash);
    EXPECT_EQ(whole.samples(), second.samples());
    EXPECT_EQ(a.cellSides(), b.cellSides());
    for (int k = 0; k < a.size() && !::testing::Test::HasFailure(); ++k) {
        const ParticleState p = a.state(k), q = b.state(k);
        EXPECT_EQ(p.position, q.position) << "#" << k + 1;
        EXPECT_EQ(p.velocity, q.velocity) << "#" << k + 1;
        EXPECT_EQ(p.omega, q.omega) << "#" << k + 1;
        EXPECT_EQ(p.diameter, q.diameter) << "#" << k + 1;
        EXPECT_EQ(p.mass, q.mass) << "#" << k + 1;
        EXPECT_EQ(a.lastCollisionTime(k), b.lastCollisionTime(k)) << "#" << k + 1;
    }
    EXPECT_EQ(a.stateDigest(), b.stateDigest());
    // Something happened on both sides of the checkpoint.
    EXPECT_GT(outcome.atCheckpoint.events, 0u);
    EXPECT_GT(outcome.atEnd.events, outcome.atCheckpoint.events);
    return outcome;
}

/// The paper's set-up, smaller: a triangular lattice of d = 1 mm (Delta = 0.01) in a box of
/// L = 20.2 d, walls on all sides, gravity, rough dissipative contacts with the TC model.
Scenario paperPile(int count, bool top) {
    Scenario s;
    LatticeLayout layout;
    layout.count = count;
    for (const Vec2& r : triangularLattice(layout)) s.particles.push_back(disc(r, 1e-3, 1e-6));
    assignRandomVelocities(s.particles, 0.05, 11, true);
    EngineConfig& c = s.config;
    c.boundaries.width = layout.width;
    c.boundaries.height = 0.05;
    const Material rough{0.9, 0.5, 0.35};
    for (Wall& wall : c.boundaries.walls) wall = Wall{true, Material{0.8, 0.5, 0.35}};
    c.boundaries.walls[static_cast<int>(Side::Top)].present = top;
    c.gravity = Vec2(0.0, -9.81);
    c.particleMaterial = rough;
    c.tc = 1e-5;
    c.characteristicTime = 1e-3 / 0.05;
    s.dissipative = rough;
    return s;
}

Scenario elasticGas(int count, double areaFraction, std::uint64_t seed) {
    Scenario s;
    const int side = static_cast<int>(std::ceil(std::sqrt(double(count))));
    const double box = std::sqrt(count * std::numbers::pi / 4.0 / areaFraction);
    const double spacing = box / side;
    for (int k = 0; k < count; ++k)
        s.particles.push_back(disc(Vec2((k % side + 0.5) * spacing, (k / side + 0.5) * spacing), 1.0, 1.0));
    assignRandomVelocities(s.particles, 1.0, seed, true);
    s.config = periodicElasticGas(box);
    return s;
}

template <class Queue>
class EngineStateTest : public ::testing::Test {};
using Queues = ::testing::Types<LadderQueue, EventTree>;
TYPED_TEST_SUITE(EngineStateTest, Queues);

TYPED_TEST(EngineStateTest, PaperPileContinuesExactlyAfterARunUntilBoundary) {
    Scenario s = paperPile(200, true);
    s.startElasticSmooth = true;
    s.actions = {{0.002, Act::Dissipate}, {0.004, Act::Sample}, {0.012, Act::Sample}};
    s.checkpoint = 0.007;
    s.end = 0.015;
    const Outcome o = expectCheckpointChangesNothing<TypeParam>(s);
    EXPECT_EQ(o.checkpointTime, s.checkpoint);
    EXPECT_GT(o.atEnd.tcCollisions, o.atCheckpoint.tcCollisions);
    EXPECT_GT(o.atEnd.wallCollisions, o.atCheckpoint.wallCollisions);
}

TYPED_TEST(EngineStateTest, PaperPileContinuesExactlyAfterAStopWithAnActionPendingAtThatInstant) {
    Scenario s = paperPile(200, true);
    // The stop and a sample at the same instant: the sample is still due when the state is
    // written, and must run first in the continued run, as it would have.
    s.actions = {{0.003, Act::Sample}, {0.0051234, Act::Stop}, {0.0051234, Act::Sample}, {0.01, Act::Sample}};
    s.checkpoint = 0.012;
    s.end = 0.012;
    const Outcome o = expectCheckpointChangesNothing<TypeParam>(s);
    EXPECT_EQ(o.checkpointTime, 0.0051234);
}

TYPED_TEST(EngineStateTest, ElasticGasContinuesExactlyAcrossRenumberings) {
    Scenario s = elasticGas(400, 0.4, 3);
    s.config.resortInterval = 1.0;
    s.actions = {{2.345678, Act::Stop}, {4.0, Act::Sample}};
    s.checkpoint = 6.0;
    s.end = 8.0;
    const Outcome o = expectCheckpointChangesNothing<TypeParam>(s);
    EXPECT_EQ(o.checkpointTime, 2.345678);
    EXPECT_GT(o.atCheckpoint.resorts, 1u);
    EXPECT_GT(o.atEnd.resorts, o.atCheckpoint.resorts);
}

TYPED_TEST(EngineStateTest, FallingPileContinuesExactlyWithTheBottomGone) {
    Scenario s = paperPile(200, false);
    s.actions = {{0.002, Act::RemoveBottom}, {0.006, Act::Sample}};
    s.checkpoint = 0.004;
    s.end = 0.03;
    const Outcome o = expectCheckpointChangesNothing<TypeParam>(s);
    EXPECT_EQ(o.checkpointTime, s.checkpoint);
    EXPECT_GT(o.atEnd.collisions, o.atCheckpoint.collisions);
}

TYPED_TEST(EngineStateTest, FallingPileContinuesExactlyWithPlateFriction) {
    // The plates' kappa is part of the configuration a checkpoint carries: lost, the resumed
    // run would fall without it and its collisions would differ.
    Scenario s = paperPile(200, false);
    s.config.plateFriction = 0.1;
    s.actions = {{0.002, Act::RemoveBottom}, {0.006, Act::Sample}};
    s.checkpoint = 0.004;
    s.end = 0.03;
    expectCheckpointChangesNothing<TypeParam>(s);
}

TYPED_TEST(EngineStateTest, FallingPileContinuesExactlyWithTheBottomsRemovalPending) {
    Scenario s = paperPile(200, false);
    s.actions = {{0.002, Act::Sample}, {0.005, Act::RemoveBottom}, {0.008, Act::Sample}};
    s.checkpoint = 0.004;
    s.end = 0.02;
    expectCheckpointChangesNothing<TypeParam>(s);
}

TYPED_TEST(EngineStateTest, LargeGasContinuesExactlyWithTheLookAhead) {
    // Above kLookAheadFrom: the prefetch pipeline and batched queue updates, a renumbering on
    // either side of the checkpoint. A couple of collisions per particle.
    Scenario s = elasticGas(kLookAheadFrom + 500, 0.5, 5);
    s.config.resortInterval = 0.3;
    s.actions = {{0.5, Act::Stop}};
    s.checkpoint = 1.2;
    s.end = 1.2;
    const Outcome o = expectCheckpointChangesNothing<TypeParam>(s);
    EXPECT_EQ(o.checkpointTime, 0.5);
    EXPECT_GT(o.atEnd.collisions, 2u * kLookAheadFrom);
    EXPECT_GT(o.atCheckpoint.resorts, 1u);
    EXPECT_GT(o.atEnd.resorts, o.atCheckpoint.resorts);
}

TYPED_TEST(EngineStateTest, DiluteGasContinuesExactlyAcrossTheShrinkOfItsCells) {
    // A dilute gas settling into a pile: its large cells go back to the diameter on the way
    // (EngineTest, CellsOfADiluteStartShrinkWhereTheParticlesGather).
    Scenario s = elasticGas(400, 0.05, 4);
    EngineConfig& c = s.config;
    c.boundaries.periodicX = c.boundaries.periodicZ = false;
    for (Wall& wall : c.boundaries.walls) wall = Wall{true, Material{0.8, 0.0, -1.0}};
    c.gravity = Vec2(0.0, -0.1);
    c.particleMaterial = Material{0.8, 0.0, -1.0};
    c.tc = 1e-3;
    c.characteristicTime = 1.0;
    s.checkpoint = 20.0;
    s.end = 80.0;
    const Outcome o = expectCheckpointChangesNothing<TypeParam>(s);
    EXPECT_GT(o.cellsAtCheckpoint.x(), 3.0);
    EXPECT_EQ(o.cellsAtEnd.x(), 1.0);
}

TEST(EngineState, IsReadByEitherQueue) {
    // The state holds no queue: a ladder's checkpoint continues in a tree engine, and the
    // other way round, as both pop in the same order.
    Scenario s = paperPile(200, true);
    s.actions = {{0.004, Act::Sample}};
    s.checkpoint = 0.003;
    s.end = 0.008;
    expectCheckpointChangesNothing<LadderQueue, EventTree>(s);
    expectCheckpointChangesNothing<EventTree, LadderQueue>(s);
}

/// A small pile's checkpoint after some events.
std::string smallCheckpoint() {
    Scenario s = paperPile(40, true);
    Engine engine(s.config, s.particles, 0.0);
    engine.runUntil(0.003);
    std::ostringstream bytes;
    StateWriter out(bytes);
    engine.writeState(out);
    return bytes.str();
}

TEST(EngineState, EveryTruncationIsReportedAsSuch) {
    const std::string bytes = smallCheckpoint();
    for (std::size_t size = 0; size < bytes.size(); ++size) {
        std::istringstream stream(bytes.substr(0, size));
        StateReader in(stream);
        try {
            Engine::readState(in);
            FAIL() << "a checkpoint cut at " << size << " of " << bytes.size() << " bytes was read";
        } catch (const std::runtime_error& e) {
            ASSERT_EQ(std::string(e.what()).rfind("checkpoint:", 0), 0u) << e.what();
        }
    }
    std::istringstream whole(bytes);
    StateReader in(whole);
    EXPECT_EQ(Engine::readState(in).size(), 40);
}

TEST(EngineState, CorruptBytesThrowOrReadButNeverCrash) {
    // Flipped bits in tags, lengths, counts, indices and flags are found here; in a double they
    // may not be (the application's checksum finds those). Either way nothing but a
    // runtime_error comes out, and nothing is read or allocated out of bounds.
    const std::string bytes = smallCheckpoint();
    std::size_t found = 0;
    for (std::size_t k = 0; k < bytes.size(); ++k) {
        std::string flipped = bytes;
        flipped[k] = static_cast<char>(flipped[k] ^ 0x40);
        std::istringstream stream(flipped);
        StateReader in(stream);
        try {
            Engine::readState(in);
        } catch (const std::runtime_error& e) {
            ASSERT_EQ(std::string(e.what()).rfind("checkpoint:", 0), 0u) << e.what();
            ++found;
        }
    }
    EXPECT_GT(found, 0u);

    std::string wrongTag = bytes;
    wrongTag[0] = 'X';
    std::istringstream stream(wrongTag);
    StateReader in(stream);
    try {
        Engine::readState(in);
        FAIL() << "a wrong tag was read";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("expected section ENGN, found 'XNGN'"), std::string::npos) << e.what();
    }
}

}  // namespace
