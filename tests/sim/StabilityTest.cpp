// Stability matrix of the engine at the extremes of its parameters (issue "Speed against
// accuracy, measured; numerical stability at the extremes"): every case must keep finite states
// and energies, bounded overlaps, no energy gain, momentum where nothing external acts, and must
// either complete or stop with a diagnosed stall -- never hang.
//
// Units. Every scene is built dimensionless and then scaled: lengths by the diameter d, times by
// tau = sqrt(d / g0) and velocities by U = sqrt(g0 d), with g0 = 9.81 m/s^2 (also when gravity is
// off); masses are 1. Gravity is 0 or 100 g0, t_c is 0 or 1e-5 s at the paper's d = 1 mm scaled
// like tau (about 1e-3 tau), and d runs from 1 um to 1 m.
//
// Bounds, and why:
//  - overlap: a contact time comes from the quadratic |dr + dv t|^2 = sigma^2, whose constant
//    term c = |dr|^2 - sigma^2 carries an absolute rounding error of a few u sigma^2
//    (u = 1.1e-16), i.e. a contact distance off by ~u sigma; positions carry a rounding error of
//    u |r| <= u * 400 d in these boxes. So an elastic run keeps overlaps near 1e-13 d, and
//    1e-9 leaves four orders of margin. In dissipative runs pairs stay in near-contact with
//    relative normal speeds shrunk by epsilon^k, where the sign of dr . dv is itself at round-off
//    level; a pair can then drift into overlap for as long as neither partner has an event. The
//    drift is bounded by (relative speed) x (time to the next event), both tiny in a collapsing
//    cluster; 1e-6 d is far below anything visible yet above the ~1e-12 seen in these runs.
//  - energy: between two samples the total (kinetic + rotational + potential) may only grow by
//    round-off: 1e-12 of the magnitude of its parts, sum (|translational| + |rotational| +
//    |potential|), plus 1e-15 N m U^2 for energies that have decayed to ~0. Relative to the
//    parts, not to the total, because kinetic and potential energy of a falling pile cancel.
//  - momentum (periodic, g = 0): 1e-12 of sum m |v| at the start.
// Each run is bounded in simulated time, and stall detection is on (characteristicTime = tau),
// with stallRate chosen per case so that a stall is found within a few million events.
#include "sim/Engine.hpp"
#include "sim/Preparation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

using namespace grainreel::sim;

namespace {

constexpr double kG0 = 9.81;
constexpr double kElasticOverlap = 1e-9;
constexpr double kDissipativeOverlap = 1e-6;
constexpr double kEnergyRoundOff = 1e-12;
constexpr double kMomentumRoundOff = 1e-12;
/// t_c = 1e-5 s at the paper's d = 1 mm, scaled with the scene: 1e-5 s / sqrt(1 mm / g0), in tau.
const double kTc = 1e-5 / std::sqrt(1e-3 / kG0);

enum class Box {
    Periodic,  ///< periodic along x and z, no walls
    Channel,   ///< periodic along x, floor and roof
    Walled,    ///< four walls
};
const char* boxName(Box b) {
    switch (b) {
    case Box::Periodic: return "periodic";
    case Box::Channel: return "channel";
    case Box::Walled: return "walled";
    }
    return "?";
}

/// What a case may end in.
enum class Expect {
    Complete,         ///< must run to the end
    CompleteOrStall,  ///< inelastic collapse is possible (t_c = 0, or epsilon = 0 at rest)
};

struct Case {
    const char* name;
    int n;
    Box box;
    double gravity;  ///< in g0
    double eps, mu, beta0;
    double epsW, muW, beta0W;
    double gap;       ///< lattice Delta
    double tc;        ///< in tau
    double d;         ///< m
    double duration;  ///< in tau
    Expect expect = Expect::Complete;
    int samples = 100;
};

struct Scene {
    EngineConfig config;
    std::vector<ParticleState> particles;
    double tau = 1.0;  ///< s
    double speed = 1.0;  ///< U, m/s
};

/// Contacts that keep the energy: elastic and smooth, or elastic and perfectly rough (beta_0 = 1
/// with friction so strong, mu >= 1e6, that Coulomb sliding -- beta_1 < 1 -- needs a contact
/// more grazing than |v_t| / |v_n| = 3.5e6). beta_0 = 1 with a finite mu still slides.
bool conservative(const Material& m) {
    return m.normalRestitution == 1.0 &&
           (!m.isRough() || (m.maxTangentialRestitution == 1.0 && m.friction >= 1e6));
}

/// The dimensionless scene of a case, scaled to its diameter.
Scene makeScene(const Case& c) {
    Scene s;
    const double d = c.d;
    s.tau = std::sqrt(d / kG0);
    s.speed = std::sqrt(kG0 * d);
    EngineConfig& cfg = s.config;
    cfg.gravity = Vec2(0.0, -c.gravity * kG0);
    cfg.particleMaterial = Material{c.eps, c.mu, c.beta0};
    cfg.tc = c.tc * s.tau;
    cfg.characteristicTime = s.tau;

    const int row = std::clamp(static_cast<int>(std::lround(std::sqrt(double(std::max(c.n, 1))))), 3, 400);
    const double a = d * (1.0 + c.gap);
    const int rows = (std::max(c.n, 1) + row - 1) / row + 1;
    const double pileHeight = rows * a * std::sqrt(3.0) / 2.0 + d;
    Boundaries& b = cfg.boundaries;
    LatticeLayout layout;
    layout.count = c.n;
    layout.row = row;
    layout.gap = c.gap;
    layout.diameter = d;
    switch (c.box) {
    case Box::Periodic:
        b.periodicX = b.periodicZ = true;
        // Rows end 0.2 d short of their periodic image: a row touching itself around the
        // period is rigid (see JammedPeriodicRing), which is a stall, not a gas.
        b.width = row * a + 0.2 * d;
        b.height = std::max(2.0 * pileHeight, 4.0 * d);
        layout.periodicX = true;
        break;
    case Box::Channel:
        b.periodicX = true;
        b.width = row * a + 0.2 * d;
        b.height = std::max(3.0 * pileHeight, 6.0 * d);
        layout.periodicX = true;
        break;
    case Box::Walled:
        b.width = row * a + 0.2 * d;
        b.height = std::max(3.0 * pileHeight, 6.0 * d);
        break;
    }
    layout.width = b.width;
    const Material wall{c.epsW, c.muW, c.beta0W};
    if (c.box != Box::Periodic) {
        b.walls[static_cast<int>(Side::Bottom)] = Wall{true, wall};
        b.walls[static_cast<int>(Side::Top)] = Wall{true, wall};
    }
    if (c.box == Box::Walled) {
        b.walls[static_cast<int>(Side::Left)] = Wall{true, wall};
        b.walls[static_cast<int>(Side::Right)] = Wall{true, wall};
    }
    for (Vec2 r : triangularLattice(layout)) {
        if (b.periodicX && r.x() >= b.width) r.x() -= b.width;
        ParticleState p;
        p.position = r;
        p.diameter = d;
        p.mass = 1.0;
        s.particles.push_back(p);
    }
    assignRandomVelocities(s.particles, s.speed, 17 + c.n, c.box == Box::Periodic);
    // Stall detection. The busiest legitimate rate, in events per particle per tau, is about
    // 10 / t_c in a TC-limited pile (each of some six contacts bouncing elastically every ~t_c)
    // and below 1000 in a 100 g flow without t_c; the limit sits a factor 10 above that. A run
    // then costs at most stallRate N T events before it either ends or is diagnosed.
    const double legit = c.tc > 0.0 ? 10.0 / c.tc : 1000.0;
    cfg.stallRate = 10.0 * legit;
    return s;
}

struct Outcome {
    RunStatus status = RunStatus::Completed;
    Counters counters;
    double maxOverlap = 0.0;  ///< largest currentMaxOverlap() seen at the samples
    double wallSeconds = 0.0;
    std::vector<double> energy;  ///< total energy at the samples, in N m U^2 (sample 0 = start)
};

bool allFinite(const ParticleState& p) {
    return p.position.allFinite() && p.velocity.allFinite() && std::isfinite(p.omega);
}

/// Runs a case with every invariant checked at each sample; failures are reported once per kind.
template <class E = Engine> Outcome runChecked(const Case& c, const Scene& scene, bool print = true) {
    const auto start = std::chrono::steady_clock::now();
    E engine(scene.config, scene.particles, 0.0);
    const EngineConfig& cfg = scene.config;
    const bool elastic = conservative(cfg.particleMaterial) &&
                         std::all_of(cfg.boundaries.walls.begin(), cfg.boundaries.walls.end(),
                                     [](const Wall& w) { return !w.present || conservative(w.material); });
    const double overlapBound = elastic ? kElasticOverlap : kDissipativeOverlap;
    const bool momentumConserved = cfg.boundaries.periodicX && cfg.boundaries.periodicZ &&
                                   cfg.gravity.squaredNorm() == 0.0;
    const double unitEnergy = std::max(c.n, 1) * scene.speed * scene.speed;  // N m U^2
    const double tiny = 1e-15 * unitEnergy;

    const Vec2 p0 = engine.momentum();
    double momentumScale = 0.0;
    for (const ParticleState& p : scene.particles) momentumScale += p.mass * p.velocity.norm();
    const double e0 = engine.energies().total();

    Outcome out;
    bool reportedNaN = false, reportedOverlap = false, reportedEnergy = false, reportedMomentum = false;
    double previous = e0;
    out.energy.push_back(e0 / unitEnergy);
    for (int k = 1; k <= c.samples; ++k) {
        const double t = c.duration * scene.tau * k / c.samples;
        out.status = engine.runUntil(t);
        EXPECT_NE(out.status, RunStatus::Stopped);
        // States.
        bool finite = true;
        for (int i = 0; i < engine.size() && finite; ++i) finite = allFinite(engine.state(i));
        const Energies e = engine.energies();
        finite = finite && std::isfinite(e.translational) && std::isfinite(e.rotational) &&
                 std::isfinite(e.potential);
        if (!finite && !reportedNaN) {
            ADD_FAILURE() << c.name << ": non-finite state or energy at t = " << engine.now();
            reportedNaN = true;
        }
        // Overlaps.
        const double overlap = engine.currentMaxOverlap();
        out.maxOverlap = std::max(out.maxOverlap, overlap);
        if ((overlap > overlapBound || engine.counters().maxOverlap > overlapBound) && !reportedOverlap) {
            ADD_FAILURE() << c.name << ": overlap " << overlap << " (max at contact "
                          << engine.counters().maxOverlap << ") beyond " << overlapBound << " at t = "
                          << engine.now() / scene.tau << " tau";
            reportedOverlap = true;
        }
        // Energy never gained.
        const double total = e.total();
        const double parts = std::abs(e.translational) + std::abs(e.rotational) + std::abs(e.potential);
        if (!(total <= previous + kEnergyRoundOff * parts + tiny) && !reportedEnergy) {
            ADD_FAILURE() << c.name << ": energy gained between samples at t = " << engine.now() / scene.tau
                          << " tau: " << previous << " -> " << total << " (relative "
                          << (total - previous) / parts << ")";
            reportedEnergy = true;
        }
        if (elastic && !(std::abs(total - e0) <= 1e-10 * parts + tiny) && !reportedEnergy) {
            ADD_FAILURE() << c.name << ": elastic run changed its energy at t = " << engine.now() / scene.tau
                          << " tau: " << e0 << " -> " << total;
            reportedEnergy = true;
        }
        previous = total;
        out.energy.push_back(total / unitEnergy);
        // Momentum.
        if (momentumConserved && !((engine.momentum() - p0).norm() <= kMomentumRoundOff * momentumScale) &&
            !reportedMomentum) {
            ADD_FAILURE() << c.name << ": momentum drifted by " << (engine.momentum() - p0).norm() << " of "
                          << momentumScale << " at t = " << engine.now() / scene.tau << " tau";
            reportedMomentum = true;
        }
        if (out.status == RunStatus::Stalled) break;
    }
    out.counters = engine.counters();
    out.wallSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    if (out.status == RunStatus::Stalled) {
        const StallReport& report = engine.stallReport();
        EXPECT_FALSE(report.culprits.empty()) << c.name;
        EXPECT_NE(report.describe().find("stall"), std::string::npos) << c.name;
        EXPECT_EQ(c.expect, Expect::CompleteOrStall) << c.name << ": unexpected " << report.describe();
    } else {
        EXPECT_EQ(out.status, RunStatus::Completed) << c.name;
        EXPECT_DOUBLE_EQ(engine.now(), c.duration * scene.tau) << c.name;
    }
    if (print)
        std::printf("[ case     ] %-34s %-8s N=%-6d %-9s t=%.3g tau events=%llu coll=%llu wall=%llu tc=%llu "
                    "overlap=%.2g/%.2g E=%.6g->%.6g %.2fs\n",
                    c.name, boxName(c.box), c.n,
                    out.status == RunStatus::Stalled ? "STALLED" : "completed", engine.now() / scene.tau,
                    static_cast<unsigned long long>(out.counters.events),
                    static_cast<unsigned long long>(out.counters.collisions),
                    static_cast<unsigned long long>(out.counters.wallCollisions),
                    static_cast<unsigned long long>(out.counters.tcCollisions), out.maxOverlap,
                    out.counters.maxOverlap, out.energy.front(), out.energy.back(), out.wallSeconds);
    return out;
}

// ---------------------------------------------------------------------------------------------
// The matrix: a pruned set that covers every value of every axis at least once and pairs the
// riskiest values (epsilon = 0, mu = 1e6, Delta = 0, t_c = 0, 100 g, d at both ends).
//  name                                   N   box            g    eps  mu   b0   epsW muW  b0W  gap    tc    d     T
const Case kMatrix[] = {
    // Periodic, g = 0: momentum conserved.
    {"ElasticSmoothTouchingLattice", 400, Box::Periodic, 0, 1, 0, -1, 1, 0, -1, 0, 0, 1e-3, 5},
    {"PerfectlyRoughElasticTinyGap", 400, Box::Periodic, 0, 1, 1e6, 1, 1, 0, -1, 1e-12, 0, 1e-6, 5},
    {"StickyPerfectlyRoughWithTc", 400, Box::Periodic, 0, 0, 1e6, 1, 1, 0, -1, 0, kTc, 1, 5},
    {"StickySmoothWithoutTc", 400, Box::Periodic, 0, 0, 0, -1, 1, 0, -1, 0.01, 0, 1e-3, 5,
     Expect::CompleteOrStall},
    {"HalfRestitutionFrictionWithTc", 400, Box::Periodic, 0, 0.5, 0.5, 0, 1, 0, -1, 1e-12, kTc, 1e-3, 5},
    {"NearlyElasticStrongFriction", 400, Box::Periodic, 0, 0.98, 10, 0, 1, 0, -1, 0.01, 0, 1e-6, 5,
     Expect::CompleteOrStall},
    {"SmoothInelasticTouchingWithTc", 400, Box::Periodic, 0, 0.8, 0, -1, 1, 0, -1, 0, kTc, 1, 5},
    {"FrictionIsTheOnlyDissipation", 400, Box::Periodic, 0, 1, 0.5, 0, 1, 0, -1, 0.01, 0, 1e-3, 5},
    {"HalfRestitutionRoughNoTc", 400, Box::Periodic, 0, 0.5, 10, 1, 1, 0, -1, 1e-12, 0, 1, 5,
     Expect::CompleteOrStall},
    {"HugeFrictionButSmoothBeta", 400, Box::Periodic, 0, 0.8, 1e6, -1, 1, 0, -1, 0.01, kTc, 1e-6, 5},
    {"OneDiscPeriodic", 1, Box::Periodic, 0, 0.5, 0.5, 0, 1, 0, -1, 0.01, kTc, 1e-3, 20},
    {"TwoDiscsStickyPeriodic", 2, Box::Periodic, 0, 0, 10, 0, 1, 0, -1, 0, 0, 1e-6, 20},
    // Channel: periodic x, floor and roof, 100 g.
    {"ChannelRoughPile100gTouching", 200, Box::Channel, 100, 0.8, 10, 0, 0.8, 0.5, -1, 0, kTc, 1e-3, 1},
    {"ChannelNearlyElasticNoTc", 200, Box::Channel, 100, 0.98, 0.5, 1, 1, 0, -1, 0.01, 0, 1e-6, 1,
     Expect::CompleteOrStall},
    {"ChannelElasticRough100g", 200, Box::Channel, 100, 1, 1e6, 1, 1, 1e6, 1, 1e-12, 0, 1, 1},
    // Walled, 100 g: kinetic + potential never grows.
    {"DissipativePile100g", 100, Box::Walled, 100, 0.5, 0.5, 0, 0.5, 0.5, 0, 0.01, kTc, 1e-3, 1},
    {"StickyWallsHugeFriction100g", 100, Box::Walled, 100, 0.8, 0.5, 0, 0, 1e6, 1, 0.01, kTc, 1e-3, 1,
     Expect::CompleteOrStall},
    {"NearlyElasticTouching100g", 100, Box::Walled, 100, 0.98, 10, 0, 0.98, 10, 0, 0, kTc, 1e-6, 1},
    {"StrongWallFrictionTinyGap", 100, Box::Walled, 100, 0.8, 0, -1, 0.8, 10, 0, 1e-12, kTc, 1, 1},
    {"PileWithoutTc100g", 100, Box::Walled, 100, 0.8, 0.5, 0, 0.5, 0.5, 0, 0.01, 0, 1e-3, 1,
     Expect::CompleteOrStall},
    {"HalfWallsHugeFrictionBeta0", 100, Box::Walled, 100, 0.5, 1e6, 0, 0.5, 1e6, 0, 1e-12, kTc, 1e-6, 1},
    {"ElasticRoughWalls100g", 100, Box::Walled, 100, 1, 0.5, 1, 1, 10, 1, 0, 0, 1, 1},
    {"OneDiscBouncing100g", 1, Box::Walled, 100, 1, 0, -1, 0.98, 0.5, 0, 0.01, kTc, 1, 5},
    {"OneDiscElastic100g", 1, Box::Walled, 100, 1, 0, -1, 1, 0, -1, 0, 0, 1e-6, 5},
    // Walled, g = 0: only the walls dissipate.
    {"GasInDissipativeBox", 200, Box::Walled, 0, 1, 0, -1, 0.5, 0.5, 1, 0.01, 0, 1e-3, 5},
    {"GasInStickyBox", 200, Box::Walled, 0, 0.98, 0.5, 0, 0, 0, -1, 1e-12, kTc, 1, 5},
    {"GasRoughWallsTouching", 200, Box::Walled, 0, 0.8, 10, 1, 0.98, 1e6, -1, 0, 0, 1e-6, 5,
     Expect::CompleteOrStall},
};

class Stability : public ::testing::TestWithParam<Case> {};

TEST_P(Stability, StaysFiniteBoundedAndDissipative) {
    const Case& c = GetParam();
    runChecked(c, makeScene(c));
}

INSTANTIATE_TEST_SUITE_P(Matrix, Stability, ::testing::ValuesIn(kMatrix),
                         [](const ::testing::TestParamInfo<Case>& info) { return std::string(info.param.name); });

} // namespace
