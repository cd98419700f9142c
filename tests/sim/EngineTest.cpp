// The event-driven engine: analytic cases, conservation laws, robustness, determinism.
#include "sim/ElasticGas.hpp"
#include "sim/Engine.hpp"
#include "sim/Flight.hpp"
#include "sim/Preparation.hpp"
#include "EngineScenes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace grainreel::sim;
using namespace grainreel::sim::testing;

namespace {

EngineConfig periodicBox(double side, Material m = Material::elasticSmooth()) {
    EngineConfig c = periodicElasticGas(side);
    c.particleMaterial = m;
    return c;
}

/// Records the wall collisions' times and post-collision velocities of particle 0.
struct WallLog : CollisionObserver {
    const Engine* engine = nullptr;
    std::vector<double> times, upSpeeds;
    void onCollision(const CollisionEvent& e) override {
        if (e.partner >= 0) return;
        times.push_back(e.time);
        upSpeeds.push_back(engine->velocity(e.particle).y());
    }
};

EngineConfig floorOnly(double restitution, double tc) {
    EngineConfig c;
    c.boundaries.width = 10.0;
    c.boundaries.walls[static_cast<int>(Side::Bottom)] = Wall{true, Material{restitution, 0.0, -1.0}};
    c.gravity = Vec2(0.0, -9.81);
    c.tc = tc;
    c.characteristicTime = 0.1;
    return c;
}

}  // namespace

TEST(Engine, BouncingBallHeightsFallByEpsilonSquared) {
    const double eps = 0.8;
    Engine engine(floorOnly(eps, 0.0), {disc(5.0, 1.5, 0.0, 0.0)}, 0.0);
    WallLog log;
    log.engine = &engine;
    engine.addObserver(&log);
    // The bounces accumulate at t0 (1 + eps)/(1 - eps) = 4.06 s; stop a little before.
    EXPECT_EQ(engine.runUntil(4.0), RunStatus::Completed);
    ASSERT_GE(log.upSpeeds.size(), 15u);
    for (std::size_t k = 1; k < log.upSpeeds.size(); ++k) {
        const double ratio = std::pow(log.upSpeeds[k] / log.upSpeeds[k - 1], 2);  // apex height h = v^2 / 2g
        EXPECT_NEAR(ratio, eps * eps, 1e-9);
    }
    // First impact after falling h - d/2 = 1 m.
    EXPECT_NEAR(log.times[0], std::sqrt(2.0 / 9.81), 1e-12);
}

TEST(Engine, FreeFlightCrossesCellsOnTheParabola) {
    // A ball thrown across a wide open box: many cell crossings, position always on the parabola.
    EngineConfig c;
    c.boundaries.width = 100.0;
    c.gravity = Vec2(0.3, -9.81);
    Engine engine(c, {disc(1.0, 50.0, 7.0, 12.0)}, 0.0);
    engine.runUntil(3.0);
    const Vec2 expected = flightPosition(Vec2(1.0, 50.0), Vec2(7.0, 12.0), c.gravity, 3.0);
    EXPECT_NEAR((engine.position(0) - expected).norm(), 0.0, 1e-12);
    EXPECT_GT(engine.counters().cellCrossings, 40u);
}

template <class Queue>
void checkPairGoesStaleWhenItsPartnerChanges() {
    // A flies at B, due at t = 2; C hits B obliquely from above at t = 0.6 (normal (0.6, 0.8))
    // and sends it down and back, clear of A. A's pair event is held by A alone: it must come up stale (B's count of changes moved
    // on) and must not collide A with B, now far away. Cells of 10 so that A has no crossing
    // before t = 2 to make it predict anew earlier.
    EngineConfig c = periodicBox(40.0);
    c.cellSize = 10.0;
    EngineT<Queue> engine(c, {disc(12.0, 20.5, 1.0, 0.0), disc(15.0, 20.5, 0.0, 0.0), disc(15.6, 22.5, 0.0, -2.0)},
                          0.0);
    engine.runUntil(4.0);
    EXPECT_EQ(engine.counters().collisions, 1u);
    EXPECT_GE(engine.counters().staleEvents, 1u);
    EXPECT_EQ(engine.velocity(0), Vec2(1.0, 0.0));
    // Elastic, equal masses: B takes C's normal velocity, -1.6 (0.6, 0.8).
    EXPECT_NEAR(engine.velocity(1).x(), -0.96, 1e-14);
    EXPECT_NEAR(engine.velocity(1).y(), -1.28, 1e-14);
    EXPECT_NEAR(engine.velocity(2).x(), 0.96, 1e-14);
    EXPECT_NEAR(engine.velocity(2).y(), -0.72, 1e-14);
    EXPECT_NEAR(engine.position(0).x(), 16.0, 1e-12);
}

TEST(Engine, PairEventGoesStaleWhenItsPartnerChangesFirst) {
    checkPairGoesStaleWhenItsPartnerChanges<LadderQueue>();
    checkPairGoesStaleWhenItsPartnerChanges<EventTree>();
}

TEST(Engine, CollidesAcrossThePeriodicBoundary) {
    // Discs of d = 0.2 at x = 0.2 and x = L - 0.2 moving apart in x meet through the boundary.
    EngineConfig c = periodicBox(4.0);
    Engine engine(c, {disc(0.2, 2.0, -1.0, 0.0, 0.2), disc(3.8, 2.0, 1.0, 0.0, 0.2)}, 0.0);
    engine.runUntil(0.099);
    EXPECT_EQ(engine.counters().collisions, 0u);
    engine.runUntil(0.101);
    EXPECT_EQ(engine.counters().collisions, 1u);
    EXPECT_NEAR(engine.velocity(0).x(), 1.0, 1e-14);  // equal masses, elastic, head-on: swap
    EXPECT_NEAR(engine.velocity(1).x(), -1.0, 1e-14);
}

TEST(Engine, ElasticSmoothGasConservesEnergyOverAMillionCollisions) {
    double box;
    const auto ps = gas(1000, 0.5, box);
    Engine run(periodicBox(box), ps, 0.0);
    const double e0 = run.energies().total();
    const Vec2 p0 = run.momentum();
    while (run.counters().collisions < 1000000) run.runUntil(run.now() + 10.0);
    EXPECT_NEAR(run.energies().total() / e0 - 1.0, 0.0, 1e-9);
    EXPECT_NEAR((run.momentum() - p0).norm(), 0.0, 1e-9);
    EXPECT_LT(run.currentMaxOverlap(), 1e-9);
    EXPECT_LT(run.counters().maxOverlap, 1e-9);
}

TEST(Engine, PerfectlyRoughGasConservesEnergyOverAMillionCollisions) {
    // beta_0 = +1 and mu = inf: every contact reverses the tangential contact velocity elastically.
    double box;
    const auto ps = gas(1000, 0.5, box, 5);
    Engine run(periodicBox(box, Material{1.0, kInfinity, 1.0}), ps, 0.0);
    const double e0 = run.energies().total();
    while (run.counters().collisions < 1000000) run.runUntil(run.now() + 10.0);
    const Energies e = run.energies();
    EXPECT_GT(e.rotational, 0.1 * e0);  // spin was exchanged
    EXPECT_NEAR(e.total() / e0 - 1.0, 0.0, 1e-9);
}

TEST(Engine, DenseElasticRunHasNoOverlap) {
    double box;
    const auto ps = gas(2000, 0.72, box, 9);
    Engine run(periodicBox(box), ps, 0.0);
    while (run.counters().collisions < 500000) run.runUntil(run.now() + 1.0);
    EXPECT_LT(run.currentMaxOverlap(), 1e-9);
    EXPECT_LT(run.counters().maxOverlap, 1e-9);
}

TEST(Engine, ElasticPileUnderGravityConservesTotalEnergy) {
    // Walls on four sides, gravity, elastic smooth contacts: kinetic + potential is conserved.
    EngineConfig c;
    c.boundaries.width = 20.2;
    c.boundaries.height = 60.0;
    for (Side s : kAllSides) c.boundaries.walls[static_cast<int>(s)] = Wall{true, Material::elasticSmooth()};
    c.gravity = Vec2(0.0, -1.0);
    c.particleMaterial = Material::elasticSmooth();
    LatticeLayout layout;
    layout.count = 400;
    layout.diameter = 1.0;
    layout.width = 20.2;
    std::vector<ParticleState> ps;
    for (const Vec2& r : triangularLattice(layout)) ps.push_back(disc(r.x(), r.y(), 0, 0));
    assignRandomVelocities(ps, 1.0, 4, false);
    Engine run(c, ps, 0.0);
    const double e0 = run.energies().total();
    while (run.counters().collisions + run.counters().wallCollisions < 300000) run.runUntil(run.now() + 1.0);
    EXPECT_NEAR(run.energies().total() / e0 - 1.0, 0.0, 1e-9);
    EXPECT_LT(run.currentMaxOverlap(), 1e-9);
}

TEST(Engine, DissipativeGasConservesMomentumAndLosesEnergy) {
    double box;
    const auto ps = gas(500, 0.3, box, 11);
    EngineConfig c = periodicBox(box, Material{0.8, 0.5, 0.2});
    c.tc = 1e-4;
    Engine run(c, ps, 0.0);
    const Vec2 p0 = run.momentum();
    double e = run.energies().total();
    for (int k = 0; k < 50; ++k) {
        run.runUntil(run.now() + 0.05);
        const double now = run.energies().total();
        EXPECT_LE(now, e * (1.0 + 1e-12));
        e = now;
    }
    EXPECT_LT(e, 0.5 * (0.5 * 500 * 1.0));  // cooled to below half the initial sum m v^2 / 2
    EXPECT_NEAR((run.momentum() - p0).norm(), 0.0, 1e-10);
}

TEST(Engine, TcModelMakesRapidCollisionsElasticAndPreventsCollapse) {
    // A strongly inelastic ball on a floor would bounce infinitely often in finite time; with the
    // TC model bounces closer than tc are elastic, so the number of events stays finite.
    const double tc = 1e-3;
    Engine engine(floorOnly(0.5, tc), {disc(5.0, 1.0, 0.0, 0.0)}, 0.0);
    WallLog log;
    log.engine = &engine;
    engine.addObserver(&log);
    EXPECT_EQ(engine.runUntil(5.0), RunStatus::Completed);
    EXPECT_GT(engine.counters().tcCollisions, 0u);
    EXPECT_LT(engine.counters().wallCollisions, 20000u);
    // Once elastic, the ball keeps its last bounce: intervals stop shrinking, at about tc.
    const std::size_t n = log.times.size();
    ASSERT_GT(n, 10u);
    const double lastInterval = log.times[n - 1] - log.times[n - 2];
    EXPECT_LT(lastInterval, tc);
    EXPECT_NEAR(lastInterval, log.times[n - 2] - log.times[n - 3], 1e-9);
}

TEST(Engine, InelasticCollapseWithoutTcIsDiagnosedNotHung) {
    Engine engine(floorOnly(0.5, 0.0), {disc(5.0, 1.0, 0.0, 0.0)}, 0.0);
    EXPECT_EQ(engine.runUntil(5.0), RunStatus::Stalled);
    const StallReport& report = engine.stallReport();
    ASSERT_FALSE(report.culprits.empty());
    EXPECT_EQ(report.culprits[0].particle, 0);
    EXPECT_LT(report.time, 5.0);
    EXPECT_NE(report.describe().find("#1"), std::string::npos);
}

TEST(Engine, RemovingTheBottomLetsThePileFall) {
    // An elastic ball bouncing 1 um high on the floor; the floor goes at t = 0.5 s.
    EngineConfig c = floorOnly(1.0, 0.0);
    Engine engine(c, {disc(5.0, 0.5 + 1e-6, 0.0, 0.0)}, 0.0);
    engine.schedule(0.5, [&engine] { engine.setWallPresent(Side::Bottom, false); });
    engine.runUntil(0.5);
    EXPECT_NEAR(engine.position(0).y(), 0.5, 2e-6);
    EXPECT_GT(engine.counters().wallCollisions, 100u);
    const double z = engine.position(0).y(), vz = engine.velocity(0).y();
    engine.runUntil(1.5);
    EXPECT_NEAR(engine.position(0).y(), z + vz - 0.5 * 9.81, 1e-12);
}

TEST(Engine, IsDeterministicAndIndependentOfQueueAndNumbering) {
    double box;
    const auto ps = gas(900, 0.6, box, 21);
    EngineConfig c = periodicBox(box, Material{0.9, 0.5, 0.2});
    c.tc = 1e-3;
    const auto finalStates = [&](auto engine) {
        engine.runUntil(20.0);
        return engine.states();
    };
    EngineConfig unsorted = c;
    unsorted.resortInterval = 0.0;
    const auto a = finalStates(EngineT<LadderQueue>(c, ps, 0.0));
    const auto b = finalStates(EngineT<LadderQueue>(c, ps, 0.0));
    const auto t = finalStates(EngineT<EventTree>(c, ps, 0.0));
    const auto u = finalStates(EngineT<LadderQueue>(unsorted, ps, 0.0));
    for (std::size_t k = 0; k < ps.size(); ++k) {
        EXPECT_EQ(a[k].position, b[k].position);
        EXPECT_EQ(a[k].omega, b[k].omega);
        EXPECT_EQ(a[k].position, t[k].position);
        EXPECT_EQ(a[k].position, u[k].position);
    }
}

TEST(Engine, PrefetchingLargeSystemsChangesNoResult) {
    // Above kLookAheadFrom the ladder's queue updates are batched and the events to come
    // prefetched; the tree has neither. Renumbering every 2 collisions per particle mixes in
    // renumberings, which leave the look-ahead pointing at the wrong particles (a hint only).
    double box;
    const auto ps = gas(kLookAheadFrom + 1000, 0.5, box, 5);
    EngineConfig c = periodicBox(box, Material{0.9, 0.5, 0.2});
    c.tc = 1e-3;
    c.resortInterval = 2.0;
    EngineT<LadderQueue> ladder(c, ps, 0.0);
    EngineT<EventTree> tree(c, ps, 0.0);
    ladder.runUntil(2.0);
    tree.runUntil(2.0);
    EXPECT_GT(ladder.counters().resorts, 0u);
    EXPECT_GT(ladder.counters().collisions, 100000u);
    EXPECT_EQ(ladder.counters().collisions, tree.counters().collisions);
    for (int k = 0; k < ladder.size(); ++k) {
        ASSERT_EQ(ladder.position(k), tree.position(k)) << "#" << k + 1;
        ASSERT_EQ(ladder.omega(k), tree.omega(k)) << "#" << k + 1;
    }
}

TEST(Engine, DiluteSystemsGetCellsOfAboutOneParticle) {
    // Cells of the largest diameter leave a dilute gas with 70 cell crossings per collision;
    // automatic cells then hold about one particle each, and the physics is the same.
    double box;
    const auto dilute = gas(400, 0.01, box, 9);
    EngineConfig c = periodicBox(box);
    Engine automatic(c, dilute, 0.0);
    const double spacing = std::sqrt(box * box / 400.0);
    EXPECT_GT(automatic.cellSides().x(), 0.8 * spacing);
    EXPECT_LE(automatic.cellSides().x(), spacing);
    c.cellSize = 1.0;
    Engine unit(c, dilute, 0.0);
    EXPECT_EQ(unit.cellSides().x(), box / std::floor(box));
    automatic.runUntil(200.0);
    unit.runUntil(200.0);
    EXPECT_GT(automatic.counters().collisions, 1000u);
    EXPECT_LT(automatic.counters().cellCrossings * 5, unit.counters().cellCrossings);
    const double e0 = 0.5 * 400 * 1.0;  // unit mass, mean square speed 1
    EXPECT_NEAR(automatic.energies().total() / e0, 1.0, 1e-12);
    EXPECT_EQ(automatic.currentMaxOverlap(), 0.0);

    // Dense: cells of the diameter (the period split into whole cells).
    const auto dense = gas(400, 0.5, box, 9);
    Engine packed(periodicBox(box), dense, 0.0);
    EXPECT_LT(packed.cellSides().x(), 1.1);
    // A small periodic box keeps three cells per axis, whatever the density.
    std::vector<ParticleState> few{disc(1.0, 1.0, 0.1, 0.0), disc(6.0, 5.0, -0.1, 0.2)};
    Engine small(periodicBox(9.0), few, 0.0);
    EXPECT_EQ(small.cellSides().x(), 3.0);
}

TEST(Engine, CellsOfADiluteStartShrinkWhereTheParticlesGather) {
    // A dilute gas settling under gravity into a pile at the bottom: the large cells of the
    // start would hold a dozen particles each there, so they go back to the diameter.
    double box;
    auto ps = gas(400, 0.05, box, 4);
    EngineConfig c;
    c.boundaries.width = c.boundaries.height = box;
    for (Wall& wall : c.boundaries.walls) wall = Wall{true, Material{0.8, 0.0, -1.0}};
    c.gravity = Vec2(0.0, -0.1);
    c.particleMaterial = Material{0.8, 0.0, -1.0};
    c.tc = 1e-3;
    c.characteristicTime = 1.0;
    Engine engine(c, ps, 0.0);
    EXPECT_GT(engine.cellSides().x(), 3.0);
    ASSERT_EQ(engine.runUntil(80.0), RunStatus::Completed);
    EXPECT_EQ(engine.cellSides().x(), 1.0);
    EXPECT_EQ(engine.currentMaxOverlap(), 0.0);
    EXPECT_LT(engine.energies().translational, 0.05 * 0.5 * 400);  // settling
}

TEST(Engine, RefusesAnOverlappingStart) {
    EngineConfig c = periodicBox(10.0);
    try {
        Engine engine(c, {disc(1.0, 1.0, 0, 0), disc(5.0, 5.0, 0, 0), disc(1.5, 1.0, 0, 0)}, 0.0);
        FAIL() << "no error";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("#1 and #3"), std::string::npos) << e.what();
    }
}

TEST(Engine, RefusesAParticleOutsideTheBox) {
    EngineConfig c = floorOnly(1.0, 0.0);
    EXPECT_THROW(Engine(c, {disc(5.0, 0.2, 0, 0)}, 0.0), std::invalid_argument);
}

TEST(Engine, SmoothRunsDoNoRotationalWork) {
    // mu = 0: spins stay as they were.
    double box;
    auto ps = gas(200, 0.4, box, 2);
    for (auto& p : ps) p.omega = 3.0;
    Engine run(periodicBox(box, Material{0.9, 0.0, 0.2}), ps, 0.0);
    run.runUntil(5.0);
    for (int k = 0; k < run.size(); ++k) EXPECT_EQ(run.omega(k), 3.0);
}

TEST(Engine, CellsOverfullWithSmallDiscsStayExact) {
    // Cells are sized by the largest diameter: discs a tenth as wide crowd dozens into one cell,
    // far beyond the cell blocks' initial room, which must grow without losing a member. The
    // same run with cells so large that blocks overflow from the start must give the same
    // collisions, and energy is conserved with no overlap.
    const double box = 12.0;
    std::vector<ParticleState> ps;
    for (int k = 0; k < 16; ++k) ps.push_back(disc(1.5 + 3.0 * (k % 4), 1.5 + 3.0 * (k / 4), 0, 0, 1.0, 1.0));
    for (int row = 0; row < 60; ++row)
        for (int col = 0; col < 60; ++col) {
            const double x = 0.1 + 0.2 * col, z = 0.1 + 0.2 * row;
            bool clear = true;
            for (int k = 0; k < 16; ++k) clear = clear && (Vec2(x, z) - ps[k].position).norm() > 0.56;
            if (clear) ps.push_back(disc(x, z, 0, 0, 0.1, 0.01));
        }
    ASSERT_GT(ps.size(), 2000u);
    assignRandomVelocities(ps, 1.0, 5, true);
    const auto run = [&](double cellSize) {
        EngineConfig c = periodicBox(box);
        c.cellSize = cellSize;
        Engine engine(c, ps, 0.0);
        const double e0 = engine.energies().total();
        engine.runUntil(0.5);
        EXPECT_NEAR(engine.energies().total() / e0, 1.0, 1e-9);
        EXPECT_LT(engine.currentMaxOverlap(), 1e-9);
        return std::pair{engine.counters().collisions, engine.states()};
    };
    const auto [collisions, states] = run(0.0);
    const auto [wideCollisions, wideStates] = run(3.0);
    EXPECT_GT(collisions, 5000u);
    EXPECT_EQ(collisions, wideCollisions);
    for (std::size_t k = 0; k < ps.size(); ++k)
        EXPECT_NEAR((states[k].position - wideStates[k].position).norm(), 0.0, 1e-9);
}

// Plate friction (sim/CollisionRule.hpp, afterPlateFriction) after Eq. (1)-(3): a head-on pair
// with v = +-1, m = 1, epsilon = 0.5 gets Delta P_n = m_12 (1 + epsilon) 2 = 1.5 and leaves at
// epsilon = 0.5 less kappa Delta P_n / m.
TEST(Engine, PlateFrictionSlowsAHeadOnPairByKappaTimesTheImpulse) {
    for (const auto& [kappa, speedAfter] : {std::pair{0.0, 0.5}, {0.2, 0.2}, {1.0, 0.0}}) {
        EngineConfig c = periodicBox(10.0, Material{0.5, 0.0, -1.0});
        c.plateFriction = kappa;
        Engine run(c, {disc(2.0, 5.0, 1.0, 0.0), disc(4.0, 5.0, -1.0, 0.0)}, 0.0);
        run.runUntil(3.0);
        EXPECT_EQ(run.counters().collisions, 1u) << "kappa " << kappa;
        EXPECT_NEAR(run.velocity(0).x(), -speedAfter, 1e-14) << "kappa " << kappa;
        EXPECT_NEAR(run.velocity(1).x(), speedAfter, 1e-14) << "kappa " << kappa;
    }
}

/// Sums the energy changes the collisions report.
struct EnergyLog : CollisionObserver {
    double sum = 0.0;
    bool anyGain = false;
    void onCollision(const CollisionEvent& e) override {
        sum += e.energyChange;
        anyGain = anyGain || e.energyChange > 0.0;
    }
};

TEST(Engine, PlateFrictionOnlyDissipatesAndCollisionsReportItsLoss) {
    double box;
    const auto ps = gas(300, 0.3, box, 5);
    // Smooth and all but elastic (the plates act in inelastic collisions only): the plates are
    // nearly the only loss.
    EngineConfig c = periodicBox(box, Material{1.0 - 1e-12, 0.0, -1.0});
    c.plateFriction = 0.05;
    Engine run(c, ps, 0.0);
    EnergyLog log;
    run.addObserver(&log);
    const double e0 = run.energies().total();
    run.runUntil(20.0);
    const double e1 = run.energies().total();
    EXPECT_GT(run.counters().collisions, 1000u);
    EXPECT_FALSE(log.anyGain);
    EXPECT_LT(e1, 0.9 * e0);
    EXPECT_NEAR(e1 - e0, log.sum, 1e-9 * e0);
}
