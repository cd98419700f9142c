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
//  - overlap (currentMaxOverlap() at the samples and counters().maxOverlap at contacts, as a
//    fraction of d): a contact time comes from the quadratic |dr + dv t|^2 = sigma^2, whose
//    constant term c = |dr|^2 - sigma^2 carries an absolute rounding error of a few u sigma^2
//    (u = 1.1e-16), i.e. a contact distance off by ~u sigma; positions carry a rounding error of
//    u |r| <= u * 400 d in these boxes. An elastic run therefore stays near 1e-13 (measured:
//    at most 1.2e-13, at N = 10^5), and 1e-9 leaves four orders of margin for accumulation.
//    Dissipative runs are allowed 1e-6: there touching pairs whose approach rate is within its
//    own rounding error (pairApproachRoundOff: 16 u sigma (|v_1| + |v_2| + spin)) count as at
//    rest and may drift together at that speed until one of them has an event, ~1e-15 of a
//    diameter per diameter travelled, and collapsing clusters re-predict contacts from states
//    already overlapping by round-off many times over. Measured: at most 2.3e-14, so a breach
//    of 1e-6 means lost contact handling, not accumulated rounding.
//  - energy: between two samples the total (kinetic + rotational + potential) may only grow by
//    round-off: 1e-12 of the magnitude of its parts, sum (|translational| + |rotational| +
//    |potential|), plus 1e-15 N m U^2 for energies that have decayed to ~0. Relative to the
//    parts, not to the total, because kinetic and potential energy of a falling pile cancel.
//  - momentum (periodic, g = 0): 1e-12 of sum m |v| at the start.
// Each run is bounded in simulated time, and stall detection is on (characteristicTime = tau),
// with stallRate chosen per case so that a stall is found within a few million events.
#include "sim/LadderQueue.hpp"
#include "sim/Engine.hpp"
#include "sim/EventTree.hpp"
#include "sim/Preparation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ostream>
#include <stdexcept>
#include <string>
#include <utility>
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
    CompleteOrStall,  ///< a genuine collapse is possible: t_c = 0, or epsilon_w = 0 under gravity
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

/// gtest prints a parameter by its name, not its bytes.
void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

struct Scene {
    EngineConfig config;
    std::vector<ParticleState> particles;
    double tau = 1.0;    ///< s
    double speed = 1.0;  ///< U, m/s
};

/// Contacts that keep the energy: elastic and smooth, or elastic and perfectly rough (beta_0 = 1
/// with friction so strong, mu >= 1e6, that Coulomb sliding -- beta_1 < 1 -- needs a contact
/// more grazing than |v_t| / |v_n| = 3.5e6). beta_0 = 1 with a finite mu still slides.
bool conservative(const Material& m) {
    return m.normalRestitution == 1.0 && (!m.isRough() || (m.maxTangentialRestitution == 1.0 && m.friction >= 1e6));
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

bool allFinite(const ParticleState& p) {
    return p.position.allFinite() && p.velocity.allFinite() && std::isfinite(p.omega);
}

bool conservativeRun(const EngineConfig& cfg) {
    return conservative(cfg.particleMaterial) &&
           std::all_of(cfg.boundaries.walls.begin(), cfg.boundaries.walls.end(),
                       [](const Wall& w) { return !w.present || conservative(w.material); });
}

/// The invariants of every run, checked at each sample; each kind of failure is reported once.
class Checker {
public:
    /// unitEnergy: the scale below which energies count as zero (N m U^2).
    Checker(const Engine& engine, std::string name, double unitEnergy)
        : m_name(std::move(name)), m_tiny(1e-15 * unitEnergy) {
        const EngineConfig& cfg = engine.config();
        m_elastic = conservativeRun(cfg);
        m_overlapBound = m_elastic ? kElasticOverlap : kDissipativeOverlap;
        m_momentum = cfg.boundaries.periodicX && cfg.boundaries.periodicZ && cfg.gravity.squaredNorm() == 0.0;
        m_p0 = engine.momentum();
        for (int k = 0; k < engine.size(); ++k) m_momentumScale += engine.mass(k) * engine.velocity(k).norm();
        m_e0 = m_previous = engine.energies().total();
    }

    /// Dissipative bound even for elastic materials (e.g. after a switch of materials).
    void useDissipativeBounds() {
        m_elastic = false;
        m_overlapBound = kDissipativeOverlap;
    }

    void sample(const Engine& engine) {
        bool finite = true;
        for (int i = 0; i < engine.size() && finite; ++i) finite = allFinite(engine.state(i));
        const Energies e = engine.energies();
        finite = finite && std::isfinite(e.translational) && std::isfinite(e.rotational) && std::isfinite(e.potential);
        if (!finite && !m_reportedNaN) {
            ADD_FAILURE() << m_name << ": non-finite state or energy at t = " << engine.now() << " s";
            m_reportedNaN = true;
        }
        const double overlap = engine.currentMaxOverlap();
        m_maxOverlap = std::max(m_maxOverlap, overlap);
        if ((overlap > m_overlapBound || engine.counters().maxOverlap > m_overlapBound) && !m_reportedOverlap) {
            ADD_FAILURE() << m_name << ": overlap " << overlap << " (largest at a contact "
                          << engine.counters().maxOverlap << ") beyond " << m_overlapBound << " at t = " << engine.now()
                          << " s";
            m_reportedOverlap = true;
        }
        const double total = e.total();
        const double parts = std::abs(e.translational) + std::abs(e.rotational) + std::abs(e.potential);
        if (!(total <= m_previous + kEnergyRoundOff * parts + m_tiny) && !m_reportedEnergy) {
            ADD_FAILURE() << m_name << ": energy gained between samples at t = " << engine.now() << " s: " << m_previous
                          << " -> " << total << " J (" << (total - m_previous) / parts << " of its parts)";
            m_reportedEnergy = true;
        }
        if (m_elastic && !(std::abs(total - m_e0) <= 1e-10 * parts + m_tiny) && !m_reportedEnergy) {
            ADD_FAILURE() << m_name << ": elastic run changed its energy by " << (total - m_e0) / parts
                          << " of its parts by t = " << engine.now() << " s";
            m_reportedEnergy = true;
        }
        m_previous = total;
        const Vec2 drift = engine.momentum() - m_p0;
        if (m_momentum && !(drift.norm() <= kMomentumRoundOff * m_momentumScale) && !m_reportedMomentum) {
            ADD_FAILURE() << m_name << ": momentum drifted by " << drift.norm() << " of " << m_momentumScale
                          << " at t = " << engine.now() << " s";
            m_reportedMomentum = true;
        }
    }

    double maxOverlap() const { return m_maxOverlap; }

private:
    std::string m_name;
    double m_tiny;
    bool m_elastic = false, m_momentum = false;
    double m_overlapBound = kDissipativeOverlap;
    Vec2 m_p0 = Vec2::Zero();
    double m_momentumScale = 0.0, m_e0 = 0.0, m_previous = 0.0, m_maxOverlap = 0.0;
    bool m_reportedNaN = false, m_reportedOverlap = false, m_reportedEnergy = false, m_reportedMomentum = false;
};

/// A stall must come with a diagnosis.
void expectDiagnosed(const Engine& engine, const std::string& name) {
    const StallReport& report = engine.stallReport();
    EXPECT_FALSE(report.culprits.empty()) << name;
    EXPECT_GT(report.rate, engine.config().stallRate) << name;
    EXPECT_NE(report.describe().find("stall at t"), std::string::npos) << name;
}

struct Outcome {
    RunStatus status = RunStatus::Completed;
    Counters counters;
    double maxOverlap = 0.0;  ///< largest currentMaxOverlap() seen at the samples
    double wallSeconds = 0.0;
    std::vector<double> energy;  ///< total energy at the samples, in N m U^2 (sample 0 = start)
    StallReport stall;           ///< when stalled
};

/// Runs a case to its end (or its stall) with every invariant checked at each sample.
Outcome runChecked(const Case& c, const Scene& scene, bool print = true) {
    const auto start = std::chrono::steady_clock::now();
    Engine engine(scene.config, scene.particles, 0.0);
    const double unitEnergy = std::max(c.n, 1) * scene.speed * scene.speed;  // N m U^2
    Checker checker(engine, c.name, unitEnergy);
    Outcome out;
    out.energy.push_back(engine.energies().total() / unitEnergy);
    for (int k = 1; k <= c.samples; ++k) {
        out.status = engine.runUntil(c.duration * scene.tau * k / c.samples);
        EXPECT_NE(out.status, RunStatus::Stopped) << c.name;
        checker.sample(engine);
        out.energy.push_back(engine.energies().total() / unitEnergy);
        if (out.status == RunStatus::Stalled) break;
    }
    out.counters = engine.counters();
    out.maxOverlap = checker.maxOverlap();
    out.wallSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    // Never hangs: stall detection lets each window of events advance the clock at no more
    // than stallRate events per particle per tau, so a run costs at most stallRate N T events,
    // plus the window that trips it and the 10^4 events of the diagnosis.
    const double window = std::max(100000.0, 20.0 * c.n);
    EXPECT_LE(double(out.counters.events), scene.config.stallRate * c.n * c.duration + window + 1e4) << c.name;

    if (out.status == RunStatus::Stalled) {
        out.stall = engine.stallReport();
        expectDiagnosed(engine, c.name);
        EXPECT_EQ(c.expect, Expect::CompleteOrStall) << c.name << ": unexpected " << out.stall.describe();
    } else {
        EXPECT_EQ(out.status, RunStatus::Completed) << c.name;
        EXPECT_DOUBLE_EQ(engine.now(), c.duration * scene.tau) << c.name;
    }
    if (print) {
        char stall[96] = "";
        if (out.status == RunStatus::Stalled)
            std::snprintf(stall, sizeof stall, " (%.3g events per particle per tau, %zu culprits)", out.stall.rate,
                          out.stall.culprits.size());
        std::printf("[ case     ] %-30s %-8s N=%-6d %s at %.3g tau: events %llu, collisions %llu + %llu at walls "
                    "(%llu by TC), overlap %.2g, at contact %.2g, E %.6g -> %.6g, %.2f s%s\n",
                    c.name, boxName(c.box), c.n, out.status == RunStatus::Stalled ? "STALLED" : "completed",
                    engine.now() / scene.tau, static_cast<unsigned long long>(out.counters.events),
                    static_cast<unsigned long long>(out.counters.collisions),
                    static_cast<unsigned long long>(out.counters.wallCollisions),
                    static_cast<unsigned long long>(out.counters.tcCollisions), out.maxOverlap, out.counters.maxOverlap,
                    out.energy.front(), out.energy.back(), out.wallSeconds, stall);
    }
    return out;
}

// ---------------------------------------------------------------------------------------------
// The matrix: a pruned set that covers every value of every axis at least once (checked by
// StabilityMatrix.CoversEveryValue) and pairs the riskiest values: epsilon = 0 with mu = 1e6, touching
// lattices (Delta = 0), t_c = 0 under 100 g, beta_0 = +1 with finite and huge mu, and d at both
// ends. Cases that can end in a genuine inelastic collapse -- t_c = 0 with dissipation, or
// epsilon_w = 0 under gravity, where a disc stopped on the floor must be re-hit at once for
// ever (a resting contact, which no TC model can undo) -- may end Stalled; all others must
// complete.
//  name                               N     box            g    eps   mu   b0   epsW muW  b0W  gap    tc   d     T
constexpr Expect kOr = Expect::CompleteOrStall;
const Case kMatrix[] = {
    // Periodic, g = 0: momentum conserved (the wall columns are unused).
    {"ElasticSmoothTouchingLattice", 400, Box::Periodic, 0, 1, 0, -1, 1, 0, -1, 0, 0, 1e-3, 5},
    {"PerfectlyRoughElasticTinyGap", 400, Box::Periodic, 0, 1, 1e6, 1, 1, 0, -1, 1e-12, 0, 1e-6, 5},
    {"StickyPerfectlyRoughWithTc", 400, Box::Periodic, 0, 0, 1e6, 1, 1, 0, -1, 0, kTc, 1, 5},
    {"StickyRoughBeta0WithTc", 400, Box::Periodic, 0, 0, 10, 0, 1, 0, -1, 1e-12, kTc, 1e-6, 5},
    {"StickySmoothWithoutTc", 400, Box::Periodic, 0, 0, 0, -1, 1, 0, -1, 0.01, 0, 1e-3, 5, kOr},
    {"HalfRestitutionFrictionWithTc", 400, Box::Periodic, 0, 0.5, 0.5, 0, 1, 0, -1, 1e-12, kTc, 1e-3, 5},
    {"NearlyElasticStrongFriction", 400, Box::Periodic, 0, 0.98, 10, 0, 1, 0, -1, 0.01, 0, 1e-6, 5, kOr},
    {"SmoothInelasticTouchingWithTc", 400, Box::Periodic, 0, 0.8, 0, -1, 1, 0, -1, 0, kTc, 1, 5},
    {"FrictionIsTheOnlyDissipation", 400, Box::Periodic, 0, 1, 0.5, 0, 1, 0, -1, 0.01, 0, 1e-3, 5},
    {"SlidingWithBeta0One", 400, Box::Periodic, 0, 1, 0.5, 1, 1, 0, -1, 0, 0, 1, 5},
    {"HalfRestitutionRoughNoTc", 400, Box::Periodic, 0, 0.5, 10, 1, 1, 0, -1, 1e-12, 0, 1, 5, kOr},
    {"HugeFrictionButSmoothBeta", 400, Box::Periodic, 0, 0.8, 1e6, -1, 1, 0, -1, 0.01, kTc, 1e-6, 5},
    {"DenseCoolingGasWithTc", 10000, Box::Periodic, 0, 0.8, 0.5, 0, 1, 0, -1, 0.01, kTc, 1e-3, 0.5, Expect::Complete,
     10},
    {"HundredThousandElastic", 100000, Box::Periodic, 0, 1, 0, -1, 1, 0, -1, 0.01, 0, 1e-3, 0.2, Expect::Complete, 5},
    {"OneDiscPeriodic", 1, Box::Periodic, 0, 0.5, 0.5, 0, 1, 0, -1, 0.01, kTc, 1e-3, 20},
    {"TwoDiscsStickyPeriodic", 2, Box::Periodic, 0, 0, 10, 0, 1, 0, -1, 0, 0, 1e-6, 20},
    // Channel: periodic along x, floor and roof, 100 g.
    {"ChannelRoughPile100gTouching", 200, Box::Channel, 100, 0.8, 10, 0, 0.8, 0.5, -1, 0, kTc, 1e-3, 2},
    {"ChannelNearlyElasticNoTc", 200, Box::Channel, 100, 0.98, 0.5, 1, 1, 0, -1, 0.01, 0, 1e-6, 2, kOr},
    {"ChannelElasticRough100g", 200, Box::Channel, 100, 1, 1e6, 1, 1, 1e6, 1, 1e-12, 0, 1, 2},
    {"ChannelStickyPileBouncyFloor", 200, Box::Channel, 100, 0, 1e6, 1, 0.98, 0, -1, 0.01, kTc, 1e-6, 2},
    {"OneDiscChannel100g", 1, Box::Channel, 100, 1, 0, -1, 0.8, 10, 1, 0, kTc, 1, 20},
    // Walled, 100 g: kinetic + potential never grows.
    {"DissipativePile100g", 100, Box::Walled, 100, 0.5, 0.5, 0, 0.5, 0.5, 0, 0.01, kTc, 1e-3, 2},
    {"StickyWallsHugeFriction100g", 100, Box::Walled, 100, 0.8, 0.5, 0, 0, 1e6, 1, 0.01, kTc, 1e-3, 2, kOr},
    {"NearlyElasticTouching100g", 100, Box::Walled, 100, 0.98, 10, 0, 0.98, 10, 0, 0, kTc, 1e-6, 2},
    {"StrongWallFrictionTinyGap", 100, Box::Walled, 100, 0.8, 0, -1, 0.8, 10, 0, 1e-12, kTc, 1, 2},
    {"PileWithoutTc100g", 100, Box::Walled, 100, 0.8, 0.5, 0, 0.5, 0.5, 0, 0.01, 0, 1e-3, 2, kOr},
    {"HalfWallsHugeFrictionBeta0", 100, Box::Walled, 100, 0.5, 1e6, 0, 0.5, 1e6, 0, 1e-12, kTc, 1e-6, 2},
    {"SlidingRoughWallsNoTc100g", 100, Box::Walled, 100, 1, 0.5, 1, 1, 10, 1, 0, 0, 1, 2, kOr},
    {"ElasticPerfectlyRoughWalls100g", 100, Box::Walled, 100, 1, 1e6, 1, 1, 1e6, 1, 0.01, 0, 1e-3, 2},
    {"PerfectlyRoughHalfPile100g", 100, Box::Walled, 100, 0.5, 1e6, 1, 0.8, 0, -1, 0, kTc, 1, 2},
    {"LargePile100g", 2000, Box::Walled, 100, 0.8, 0.5, 0, 0.8, 0.5, 0, 0.01, kTc, 1e-3, 0.5, Expect::Complete, 20},
    {"OneDiscBouncing100g", 1, Box::Walled, 100, 1, 0, -1, 0.98, 0.5, 0, 0.01, kTc, 1, 20},
    {"OneDiscStickyFloor100g", 1, Box::Walled, 100, 1, 0, -1, 0, 0.5, 1, 1e-12, kTc, 1e-6, 20, kOr},
    {"OneDiscElastic100g", 1, Box::Walled, 100, 1, 0, -1, 1, 0, -1, 0, 0, 1e-6, 20},
    // Walled, g = 0: only the walls dissipate where epsilon = 1.
    {"GasInDissipativeBox", 200, Box::Walled, 0, 1, 0, -1, 0.5, 0.5, 1, 0.01, 0, 1e-3, 10},
    {"GasInStickyBox", 200, Box::Walled, 0, 0.98, 0.5, 0, 0, 0, -1, 1e-12, kTc, 1, 10},
    {"GasRoughWallsTouching", 200, Box::Walled, 0, 0.8, 10, 1, 0.98, 1e6, -1, 0, 0, 1e-6, 10, kOr},
    {"StickyGasStickyRoughBox", 200, Box::Walled, 0, 0, 0.5, 1, 0, 10, 0, 0, kTc, 1e-3, 10},
    {"OneDiscFloatingInBox", 1, Box::Walled, 0, 1, 0, -1, 0.5, 1e6, 1, 0, 0, 1, 20},
};

class Stability : public ::testing::TestWithParam<Case> {};

TEST_P(Stability, StaysFiniteBoundedAndDissipative) {
    const Case& c = GetParam();
    runChecked(c, makeScene(c));
}

INSTANTIATE_TEST_SUITE_P(Matrix, Stability, ::testing::ValuesIn(kMatrix),
                         [](const ::testing::TestParamInfo<Case>& info) { return std::string(info.param.name); });

TEST(StabilityMatrix, CoversEveryValue) {
    const auto covered = [](auto field, std::initializer_list<double> values, const char* axis) {
        for (double v : values)
            EXPECT_TRUE(
                std::any_of(std::begin(kMatrix), std::end(kMatrix), [&](const Case& c) { return field(c) == v; }))
                << axis << " = " << v << " is not in the matrix";
    };
    const auto walls = [](const Case& c) { return c.box != Box::Periodic; };
    covered([](const Case& c) { return c.eps; }, {0, 0.5, 0.8, 0.98, 1}, "epsilon");
    covered([&](const Case& c) { return walls(c) ? c.epsW : -9.0; }, {0, 0.5, 0.8, 0.98, 1}, "epsilon_w");
    covered([](const Case& c) { return c.mu; }, {0, 0.5, 10, 1e6}, "mu");
    covered([&](const Case& c) { return walls(c) ? c.muW : -9.0; }, {0, 0.5, 10, 1e6}, "mu_w");
    covered([](const Case& c) { return c.beta0; }, {-1, 0, 1}, "beta_0");
    covered([&](const Case& c) { return walls(c) ? c.beta0W : -9.0; }, {-1, 0, 1}, "beta_0w");
    covered([](const Case& c) { return c.gap; }, {0, 1e-12, 0.01}, "Delta");
    covered([](const Case& c) { return c.tc; }, {0, kTc}, "t_c");
    covered([](const Case& c) { return c.gravity; }, {0, 100}, "gravity");
    covered([](const Case& c) { return c.d; }, {1e-6, 1e-3, 1}, "d");
    covered([](const Case& c) { return double(c.n); }, {1, 2, 100, 1e4, 1e5}, "N");
    covered([](const Case& c) { return double(c.box); },
            {double(Box::Periodic), double(Box::Channel), double(Box::Walled)}, "box");
}

// ---------------------------------------------------------------------------------------------
// Set-ups that the matrix cannot express.

ParticleState disc(double x, double z, double vx, double vz, double d, double omega = 0.0) {
    ParticleState p;
    p.position = Vec2(x, z);
    p.velocity = Vec2(vx, vz);
    p.omega = omega;
    p.diameter = d;
    p.mass = 1.0;
    return p;
}

TEST(Stability, JammedPeriodicRingIsDiagnosedAtOnce) {
    // A row of touching discs (Delta = 0) that closes on itself around a periodic x axis is
    // rigid: no binary collision can resolve the approach of its members, so every collision
    // passes the momentum on around the ring for ever at t = 0. The engine must report a stall
    // at t = 0, not hang.
    const double d = 1e-3, tau = std::sqrt(d / kG0);
    EngineConfig c;
    c.boundaries.width = 20 * d;
    c.boundaries.height = 10 * d;
    c.boundaries.periodicX = c.boundaries.periodicZ = true;
    c.gravity = Vec2::Zero();
    c.characteristicTime = tau;
    c.stallRate = 1e4;
    std::vector<ParticleState> ps;
    for (int k = 0; k < 20; ++k) ps.push_back(disc((k + 0.5) * d, 5 * d, 0, 0, d));
    assignRandomVelocities(ps, std::sqrt(kG0 * d), 7, true);
    for (ParticleState& p : ps) p.velocity.y() = 0.0;  // along the ring only
    Engine engine(c, ps, 0.0);
    ASSERT_EQ(engine.runUntil(10 * tau), RunStatus::Stalled);
    expectDiagnosed(engine, "ring");
    EXPECT_LT(engine.stallReport().time, 1e-9 * tau);  // at once (the lattice touches up to rounding)
    EXPECT_LT(engine.currentMaxOverlap(), kElasticOverlap);
    for (int k = 0; k < engine.size(); ++k) EXPECT_TRUE(allFinite(engine.state(k)));
}

TEST(Stability, StickySpinningPairsDoNotFreeze) {
    // Regression: two spinning discs colliding with epsilon = 0 were left approaching at
    // dr . dv ~ -1e-16 (round-off), so the engine predicted the same contact again at once, the
    // collision rule found nothing to resolve (its normal velocity includes the rounding of the
    // spin term), and the pair collided at the same instant for ever: a false "inelastic
    // collapse" stall in about 2% of such pairs, touching or not at the start, with or without
    // t_c. Fixed by treating an approach within round-off as rest (pairApproachRoundOff).
    const double tau = 1.0;
    int stalls = 0, collided = 0;
    for (int trial = 0; trial < 400; ++trial) {
        for (double gap : {0.0, 0.1}) {
            for (double tc : {0.0, 1e-3}) {
                EngineConfig c;
                c.boundaries.width = c.boundaries.height = 10.0;
                c.boundaries.periodicX = c.boundaries.periodicZ = true;
                c.gravity = Vec2::Zero();
                c.particleMaterial = Material{0.0, trial % 2 ? 1e6 : 0.0, trial % 2 ? 1.0 : -1.0};
                c.tc = tc;
                c.characteristicTime = tau;
                c.stallRate = 1e4;
                const double angle = 0.1 + 0.37 * trial;
                std::vector<ParticleState> ps{disc(5.0, 5.0, 0, 0, 1.0, 0.3 * std::sin(3.0 * trial)),
                                              disc(5.0 + (1.0 + gap) * std::cos(angle),
                                                   5.0 + (1.0 + gap) * std::sin(angle), 0, 0, 1.0,
                                                   -0.7 * std::cos(1.7 * trial))};
                assignRandomVelocities(ps, 1.0, trial, true);
                Engine engine(c, ps, 0.0);
                if (engine.runUntil(3.0) == RunStatus::Stalled) ++stalls;
                collided += engine.counters().collisions > 0;
                // epsilon = 0: once they have collided, they never collide again.
                EXPECT_LE(engine.counters().collisions, 1u) << "trial " << trial;
            }
        }
    }
    EXPECT_EQ(stalls, 0);
    EXPECT_GT(collided, 400);
}

// ---------------------------------------------------------------------------------------------
// The classic collapse cases.

/// A pile of n discs in a walled box `row` discs wide (lattice gap 0.01, random speeds of U),
/// at d = 1 mm under g0.
Scene pile(int n, int row, const Material& particles, const Material& walls, double tcInTau) {
    Scene s;
    const double d = 1e-3;
    s.tau = std::sqrt(d / kG0);
    s.speed = std::sqrt(kG0 * d);
    EngineConfig& c = s.config;
    c.gravity = Vec2(0.0, -kG0);
    c.particleMaterial = particles;
    c.tc = tcInTau * s.tau;
    c.characteristicTime = s.tau;
    LatticeLayout layout;
    layout.count = n;
    layout.row = row;
    layout.gap = 0.01;
    layout.diameter = d;
    layout.width = row * 1.01 * d + 0.2 * d;
    c.boundaries.width = layout.width;
    c.boundaries.height = 3.0 * (n / row + 2) * d;
    for (Side side : kAllSides) c.boundaries.walls[static_cast<int>(side)] = Wall{true, walls};
    for (const Vec2& r : triangularLattice(layout)) s.particles.push_back(disc(r.x(), r.y(), 0, 0, d));
    assignRandomVelocities(s.particles, s.speed, 11, false);
    return s;
}

TEST(Collapse, DissipativePileSettlesWithTcAtBoundedCost) {
    // 100 discs, epsilon = mu = 0.5, settling on the floor. With t_c the pile comes to rest
    // bouncing elastically at intervals ~t_c, which fixes both the cost -- some contacts per
    // particle per t_c -- and the kinetic energy left: a disc bouncing every t_c rises at
    // g t_c / 2, i.e. (m g d / 8) (t_c / tau)^2.
    const Material m{0.5, 0.5, 0.0};
    std::vector<double> residue;
    for (const double tc : {kTc, 3.0 * kTc}) {
        Scene s = pile(100, 10, m, m, tc);
        s.config.stallRate = 100.0 / tc;  // ten times the TC-limited rate: a stall is an error here
        Engine engine(s.config, s.particles, 0.0);
        const double unit = 100 * s.speed * s.speed;  // N m g d
        Checker checker(engine, "pile", unit);
        std::uint64_t eventsAtSettled = 0;
        for (int k = 1; k <= 100; ++k) {
            ASSERT_EQ(engine.runUntil(0.1 * k * s.tau), RunStatus::Completed) << engine.stallReport().describe();
            checker.sample(engine);
            if (k == 60) eventsAtSettled = engine.counters().events;
        }
        const double rate = double(engine.counters().events - eventsAtSettled) / (100 * 4.0);  // per particle per tau
        const Energies e = engine.energies();
        std::printf("t_c = %.3g tau: %.4g events per particle per tau settled (%.3g per t_c); kinetic energy "
                    "%.3g + %.3g rotational, in N m g d (t_c / tau)^2\n",
                    tc, rate, rate * tc, e.translational / unit / (tc * tc), e.rotational / unit / (tc * tc));
        EXPECT_LT(rate * tc, 20.0);                                    // measured: 4 to 6 per t_c
        EXPECT_LT(e.translational / unit, 3.0 * tc * tc);              // measured: 0.4 to 0.8 (t_c / tau)^2
        EXPECT_LT(e.translational + e.rotational, 1e-4 * 0.5 * unit);  // from 0.5 N m g d at the start
        EXPECT_GT(engine.counters().tcCollisions, engine.counters().collisions / 2);
        residue.push_back(e.translational);
    }
    // Set by t_c: three times t_c leaves (much) more (measured: 18 times).
    EXPECT_GT(residue[1], 3.0 * residue[0]);
}

TEST(Collapse, DissipativePileWithoutTcIsDiagnosedInBoundedTime) {
    const Material m{0.5, 0.5, 0.0};
    Scene s = pile(100, 10, m, m, 0.0);
    s.config.stallRate = 1e4;  // the falling pile needs some 500 events per particle per tau
    const auto start = std::chrono::steady_clock::now();
    Engine engine(s.config, s.particles, 0.0);
    Checker checker(engine, "pile without t_c", 100 * s.speed * s.speed);
    RunStatus status = RunStatus::Completed;
    for (int k = 1; k <= 100 && status == RunStatus::Completed; ++k) {
        status = engine.runUntil(0.1 * k * s.tau);
        checker.sample(engine);
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ASSERT_EQ(status, RunStatus::Stalled);
    expectDiagnosed(engine, "pile without t_c");
    EXPECT_LT(engine.stallReport().time, 10 * s.tau);
    EXPECT_LT(seconds, 20.0);  // measured: ~0.05 s
    EXPECT_LT(engine.counters().events, 10'000'000u);
}

/// Times of the wall collisions.
struct WallLog : CollisionObserver {
    std::vector<double> times;
    void onCollision(const CollisionEvent& e) override {
        if (e.partner < 0) times.push_back(e.time);
    }
};

class BouncingBall : public ::testing::TestWithParam<double> {};

TEST_P(BouncingBall, ComesToRestWhereTheGeometricSeriesSaysWithinTheTcBound) {
    // Dropped from h onto a floor of restitution epsilon: first impact at t0 = sqrt(2 h / g), then
    // flights T_k = 2 t0 epsilon^k that sum to t_inf = t0 (1 + epsilon) / (1 - epsilon). With t_c
    // the first bounce closer than t_c to the previous one is elastic, and so are all after it:
    // the ball "rests" bouncing for ever at T_k* = the first T_k < t_c, from
    // t_rest = t0 + sum_{k <= k*} T_k, with 0 < t_inf - t_rest = T_k* epsilon / (1 - epsilon)
    // < t_c epsilon / (1 - epsilon) -- the TC bound.
    const double eps = GetParam();
    const double d = 1e-3, tau = std::sqrt(d / kG0), tc = kTc * tau, h = 10 * d;
    EngineConfig c;
    c.boundaries.width = 10 * d;
    c.boundaries.walls[static_cast<int>(Side::Bottom)] = Wall{true, Material{eps, 0.0, -1.0}};
    c.gravity = Vec2(0.0, -kG0);
    c.tc = tc;
    c.characteristicTime = tau;
    c.stallRate = 100.0 * tau / tc;  // ten times the bounce rate at rest: a stall is an error
    Engine engine(c, {disc(5 * d, h + 0.5 * d, 0, 0, d)}, 0.0);
    WallLog log;
    engine.addObserver(&log);

    const double t0 = std::sqrt(2.0 * h / kG0), tInf = t0 * (1.0 + eps) / (1.0 - eps);
    int kStar = 1;
    double tRest = t0 + 2.0 * t0 * eps;
    while (2.0 * t0 * std::pow(eps, kStar) >= tc) tRest += 2.0 * t0 * std::pow(eps, ++kStar);
    const double restInterval = 2.0 * t0 * std::pow(eps, kStar);
    const double end = tInf + 2000 * tc;

    Checker checker(engine, "ball", 1.0 * kG0 * d);
    for (int k = 1; k <= 200; ++k) {
        ASSERT_EQ(engine.runUntil(end * k / 200), RunStatus::Completed) << engine.stallReport().describe();
        checker.sample(engine);
    }
    ASSERT_GT(log.times.size(), static_cast<std::size_t>(kStar) + 10);
    EXPECT_NEAR(log.times[0], t0, 1e-12 * t0);
    std::size_t first = 1;
    while (log.times[first] - log.times[first - 1] >= tc) ++first;
    EXPECT_EQ(first, static_cast<std::size_t>(kStar));
    const double tRestSim = log.times[first];
    EXPECT_NEAR(tRestSim, tRest, 1e-9 * tInf);
    EXPECT_GT(tInf - tRestSim, 0.0);
    EXPECT_LE(tInf - tRestSim, eps * tc / (1.0 - eps));
    // At rest: elastic bounces at the interval reached, a finite number of events.
    const std::size_t n = log.times.size();
    EXPECT_NEAR(log.times[n - 1] - log.times[n - 2], restInterval, 1e-6 * restInterval);
    EXPECT_EQ(engine.counters().wallCollisions - engine.counters().tcCollisions, static_cast<std::uint64_t>(kStar));
    EXPECT_LE(engine.counters().wallCollisions, kStar + (end - tRest) / (eps * tc) + 2);
    std::printf("epsilon = %g: k* = %d, t_rest = %.9g s, t_inf = %.9g s, TC bound %.3g s, %llu events\n", eps, kStar,
                tRestSim, tInf, eps * tc / (1.0 - eps), static_cast<unsigned long long>(engine.counters().events));
}

INSTANTIATE_TEST_SUITE_P(Restitution, BouncingBall, ::testing::Values(0.1, 0.5, 0.8, 0.98),
                         [](const ::testing::TestParamInfo<double>& info) {
                             return "Epsilon" + std::to_string(static_cast<int>(std::lround(info.param * 100)));
                         });

/// A column of frictional discs against rough side walls, relaxed elastic and smooth, then
/// falling from t = 0 when the bottom goes (the paper's set-up, narrower and with mu_w = 10).
/// Returns the engine at t = 0.
Engine fallingColumn(double tcInTau) {
    Scene s = pile(200, 5, Material{0.96, 0.5, 0.2}, Material{0.92, 10.0, 0.2}, tcInTau);
    s.config.stallRate = tcInTau > 0.0 ? 100.0 / tcInTau : 1e4;
    Engine engine(s.config, s.particles, 0.0);
    engine.setElasticSmooth(true);
    EXPECT_EQ(engine.runUntil(2.0 * s.tau), RunStatus::Completed);
    engine.setElasticSmooth(false);
    engine.resetClock(0.0);
    engine.setWallPresent(Side::Bottom, false);
    return engine;
}

double centreOfMassHeight(const Engine& e) {
    double z = 0.0;
    for (int k = 0; k < e.size(); ++k) z += e.position(k).y();
    return z / e.size();
}

TEST(Collapse, DenseFrictionalColumnFallsAgainstRoughWalls) {
    Engine engine = fallingColumn(kTc);
    const double tau = engine.config().characteristicTime, d = engine.diameter(0);
    Checker checker(engine, "column", engine.size() * kG0 * d);
    const double z0 = centreOfMassHeight(engine);
    const double duration = 8.0 * tau;
    for (int k = 1; k <= 100; ++k) {
        ASSERT_EQ(engine.runUntil(duration * k / 100), RunStatus::Completed) << engine.stallReport().describe();
        checker.sample(engine);
    }
    // It falls, and the walls hold it back.
    const double drop = z0 - centreOfMassHeight(engine), freeFall = 0.5 * kG0 * duration * duration;
    std::printf("column: dropped %.3g d in %.3g tau (free fall %.3g d), %llu events, %llu at walls\n", drop / d,
                duration / tau, freeFall / d, static_cast<unsigned long long>(engine.counters().events),
                static_cast<unsigned long long>(engine.counters().wallCollisions));
    EXPECT_GT(drop, 0.05 * freeFall);
    EXPECT_LT(drop, 0.95 * freeFall);
}

// ---------------------------------------------------------------------------------------------
// Determinism, degenerate sizes, scale.

const Case& matrixCase(const char* name) {
    for (const Case& c : kMatrix)
        if (std::strcmp(c.name, name) == 0) return c;
    throw std::logic_error(name);
}

template <class E>
std::pair<std::vector<ParticleState>, Counters> finalState(const Case& c) {
    const Scene s = makeScene(c);
    E engine(s.config, s.particles, 0.0);
    engine.runUntil(c.duration * s.tau);
    return {engine.states(), engine.counters()};
}

TEST(Stability, ExtremeRunsAreBitIdentical) {
    // epsilon = 0 with mu = 1e6 and a touching lattice, and a perfectly rough half-restitution
    // pile at 100 g with d = 1 m: twice with the same queue, once with the other.
    for (const char* name : {"StickyPerfectlyRoughWithTc", "PerfectlyRoughHalfPile100g"}) {
        const Case& c = matrixCase(name);
        const auto a = finalState<EngineT<LadderQueue>>(c);
        const auto b = finalState<EngineT<LadderQueue>>(c);
        const auto t = finalState<EngineT<EventTree>>(c);
        EXPECT_EQ(a.second.events, b.second.events) << name;
        EXPECT_EQ(a.second.collisions, b.second.collisions) << name;
        EXPECT_EQ(a.second.events, t.second.events) << name;
        for (std::size_t k = 0; k < a.first.size(); ++k) {
            EXPECT_EQ(a.first[k].position, b.first[k].position) << name << " #" << k + 1;
            EXPECT_EQ(a.first[k].velocity, b.first[k].velocity) << name << " #" << k + 1;
            EXPECT_EQ(a.first[k].omega, b.first[k].omega) << name << " #" << k + 1;
            EXPECT_EQ(a.first[k].position, t.first[k].position) << name << " #" << k + 1;
            EXPECT_EQ(a.first[k].omega, t.first[k].omega) << name << " #" << k + 1;
        }
    }
}

TEST(Stability, NoParticlesIsAnEmptyRun) {
    // N = 0 is allowed: in every kind of box, and with an open axis, the run just advances.
    // Regression: with no particles the cells had side 0, and a periodic box was refused as
    // "smaller than three largest diameters" (the walled box relied on converting infinity to
    // int).
    for (int kind = 0; kind < 4; ++kind) {
        Case c{"empty", 0, kind == 3 ? Box::Walled : static_cast<Box>(kind), 100, 0.5, 0.5, 0, 0.5, 0.5, 0, 0, kTc,
               1e-3,    5};
        Scene s = makeScene(c);
        if (kind == 3) s.config.boundaries.walls[static_cast<int>(Side::Top)].present = false;  // open upwards
        Engine engine(s.config, {}, 0.0);
        EXPECT_EQ(engine.size(), 0);
        EXPECT_EQ(engine.runUntil(5 * s.tau), RunStatus::Completed);
        EXPECT_EQ(engine.now(), 5 * s.tau);
        EXPECT_EQ(engine.counters().events, 0u);
        EXPECT_EQ(engine.energies().total(), 0.0);
        EXPECT_EQ(engine.momentum(), Vec2::Zero());
        EXPECT_EQ(engine.currentMaxOverlap(), 0.0);
        EXPECT_TRUE(engine.states().empty());
        if (kind != 0) engine.setWallPresent(Side::Top, kind == 3);  // takes the roof off, or puts one on
        EXPECT_EQ(engine.runUntil(6 * s.tau), RunStatus::Completed);
    }
}

TEST(Stability, OneDiscFliesExactly) {
    // N = 1: in a periodic box without gravity it crosses the boundaries on a straight line; on
    // an elastic floor under 100 g it bounces back to the same height for ever.
    const double d = 1e-6, tau = std::sqrt(d / kG0), u = std::sqrt(kG0 * d);
    EngineConfig c;
    c.boundaries.width = c.boundaries.height = 5 * d;
    c.boundaries.periodicX = c.boundaries.periodicZ = true;
    c.gravity = Vec2::Zero();
    c.characteristicTime = tau;
    Engine flying(c, {disc(1 * d, 2 * d, 3.13 * u, -1.71 * u, d)}, 0.0);
    EXPECT_EQ(flying.runUntil(100 * tau), RunStatus::Completed);
    const auto wrap = [](double x) { return x - 5.0 * std::floor(x / 5.0); };
    EXPECT_NEAR(flying.position(0).x(), wrap(1.0 + 313.0) * d, 1e-10 * d);  // 4 d
    EXPECT_NEAR(flying.position(0).y(), wrap(2.0 - 171.0) * d, 1e-10 * d);  // 1 d
    EXPECT_EQ(flying.velocity(0), Vec2(3.13 * u, -1.71 * u));
    EXPECT_GT(flying.counters().cellCrossings, 100u);

    EngineConfig f;
    f.boundaries.width = 5 * d;
    f.boundaries.walls[static_cast<int>(Side::Bottom)] = Wall{true, Material::elasticSmooth()};
    f.gravity = Vec2(0.0, -100 * kG0);
    f.characteristicTime = tau;
    Engine bouncing(f, {disc(2.5 * d, 3.5 * d, 0, 0, d)}, 0.0);
    for (int k = 1; k <= 10; ++k) {
        EXPECT_EQ(bouncing.runUntil(k * 10 * tau), RunStatus::Completed);
        const Vec2 r = bouncing.position(0), v = bouncing.velocity(0);
        EXPECT_NEAR(r.y() + v.squaredNorm() / (200 * kG0), 3.5 * d, 1e-12 * d);  // apex height
    }
}

/// Largest relative difference between dimensionless energy series.
double energyMismatch(const Outcome& a, const Outcome& b) {
    double worst = 0.0;
    EXPECT_EQ(a.energy.size(), b.energy.size());
    for (std::size_t k = 0; k < std::min(a.energy.size(), b.energy.size()); ++k)
        worst = std::max(worst, std::abs(a.energy[k] - b.energy[k]) / std::abs(b.energy[k]));
    return worst;
}

double relativeDifference(std::uint64_t a, std::uint64_t b) {
    return std::abs(double(a) - double(b)) / std::max(1.0, double(b));
}

TEST(Stability, DimensionlessResultsDoNotDependOnScale) {
    // The same dimensionless scene at d = 1 um, 1 mm and 1 m (times in tau = sqrt(d / g0),
    // speeds in sqrt(g0 d), t_c scaled alike): the engine has no absolute length or time
    // tolerance, so only rounding differs. Where the dynamics amplify it slowly (dilute gases,
    // ~10 collisions per particle) the runs agree event for event and in energy to round-off
    // (measured: 3e-15). A 100 g pile is chaotic -- the rounding grows tenfold every 0.02 tau
    // and flips the first TC decision near 0.3 tau -- so it agrees event for event and to 1e-9
    // only up to 0.2 tau (measured: 3e-13), and statistically after that (measured at 1 tau:
    // collision counts within 3.5%, energies within 7e-5).
    struct Scaled {
        Case c;
        double energyTolerance, countTolerance;
    };
    const Scaled scenes[] = {
        {{"DilutePeriodicGas", 400, Box::Periodic, 0, 0.8, 0.5, 0.2, 1, 0, -1, 0.01, kTc, 1, 5, Expect::Complete, 25},
         1e-12,
         0.0},
        {{"GasInRoughBox", 100, Box::Walled, 0, 0.8, 0.5, 0.2, 0.8, 0.5, 0.2, 0.01, kTc, 1, 5, Expect::Complete, 25},
         1e-12,
         0.0},
        {{"PileEarly", 100, Box::Walled, 100, 0.8, 0.5, 0.2, 0.8, 0.5, 0.2, 0.01, kTc, 1, 0.2, Expect::Complete, 10},
         1e-9,
         0.0},
        {{"PileLate", 100, Box::Walled, 100, 0.8, 0.5, 0.2, 0.8, 0.5, 0.2, 0.01, kTc, 1, 1, Expect::Complete, 20},
         1e-3,
         0.15},
    };
    for (const Scaled& s : scenes) {
        std::vector<Outcome> runs;
        for (double d : {1e-6, 1e-3, 1.0}) {
            Case c = s.c;
            c.d = d;
            runs.push_back(runChecked(c, makeScene(c), false));
            ASSERT_EQ(runs.back().status, RunStatus::Completed);
        }
        for (int k : {0, 2}) {
            const Counters &a = runs[k].counters, &b = runs[1].counters;
            EXPECT_LE(relativeDifference(a.collisions, b.collisions), s.countTolerance) << s.c.name << " " << k;
            EXPECT_LE(relativeDifference(a.wallCollisions, b.wallCollisions), s.countTolerance) << s.c.name << " " << k;
            EXPECT_LE(relativeDifference(a.tcCollisions, b.tcCollisions), s.countTolerance) << s.c.name << " " << k;
            EXPECT_LE(energyMismatch(runs[k], runs[1]), s.energyTolerance) << s.c.name << " d index " << k;
        }
        std::printf("%s: %llu / %llu / %llu collisions at d = 1 um / 1 mm / 1 m, energies within %.2g\n", s.c.name,
                    static_cast<unsigned long long>(runs[0].counters.collisions),
                    static_cast<unsigned long long>(runs[1].counters.collisions),
                    static_cast<unsigned long long>(runs[2].counters.collisions),
                    std::max(energyMismatch(runs[0], runs[1]), energyMismatch(runs[2], runs[1])));
    }
}

}  // namespace
