// Validation of the engine against the theory of the homogeneous cooling state (HCS) of a granular
// gas of smooth and of rough discs: unit discs (d = 2a = 1, m = 1, I = q m a^2), periodic square
// box, no gravity, TC model off, area fraction eta = 0.1, N = 4096, quenched at t = 0 from an
// equilibrated elastic smooth gas (equilibrium positions and velocities, T_tr = 1, omega = 0).
//
// Theory (derived here, in the form of Huthmann & Zippelius, Phys. Rev. E 56, R6275 (1997), for
// spheres; Luding, Huthmann, McNamara & Zippelius, Phys. Rev. E 58, 3416 (1998), treat 2D and 3D).
// Temperatures per particle: T_tr = <m v^2> / 2 (2 dof, E_tr = N T_tr) and
// T_rot = <I omega^2> (1 dof, E_rot = N T_rot / 2).
//  - Collision rule (CollisionRule.hpp; Luding et al., Eq. 1-3, any q): g = v_1 - v_2, t = n
//    rotated by +90 degrees, contact velocity g_c = g - a (omega_1 + omega_2) t. The tangential
//    mass is m_t = (m / 2) q / (1 + q), and with mu = inf the Coulomb bound beta_1 = -1 + mu
//    |Delta P_n| / (m_t |g_c . t|) is infinite, so beta = beta_0 always (CollisionRule.cpp):
//        Delta P = -(m / 2)(1 + eps)(g . n) n - m eta_t (g_c . t) t,  eta_t = q (1 + beta) / (2 (1 + q)),
//    and both spins change by -(a / I) Delta P . t.
//  - Energy changes: Delta E_tr = Delta P . g + |Delta P|^2 / m, Delta E_rot = -a (Delta P . t)
//    (omega_1 + omega_2) + a^2 (Delta P . t)^2 / I.
//  - Molecular chaos, Maxwellian velocities, spins uncorrelated with them and with each other: a
//    collision picks a pair with weight |g . n|, so <(g . n)^2> = 4 T_tr / m, <(g . t)^2> =
//    2 T_tr / m, <a^2 (omega_1 + omega_2)^2> = 2 T_rot / (q m), cross terms 0, and on average
//        Delta E_tr  = -(1 - eps^2) T_tr - 2 eta_t (1 - eta_t) T_tr + 2 (eta_t^2 / q) T_rot,
//        Delta E_rot = 2 (eta_t^2 / q) T_tr - 2 (eta_t / q)(1 - eta_t / q) T_rot.
//  - N omega / 2 collisions per unit time, omega = omega_E(T_tr) = 2 n sigma g(sigma)
//    sqrt(pi T_tr / m) (Enskog, with Henderson's g(sigma) = (1 - 7 eta / 16) / (1 - eta)^2, as in
//    GasTheoryTest.cpp):
//        dT_tr / dt  = omega (-A T_tr + B T_rot),    A = (1 - eps^2) / 2 + eta_t (1 - eta_t),
//        dT_rot / dt = 2 omega (B T_tr - C T_rot),   B = eta_t^2 / q,  C = (eta_t / q)(1 - eta_t / q),
//    integrated here by RK4. (For spheres two tangential directions make the normal share
//    (1 - eps^2) / 4, and both temperatures carry 3 dof, so the factor 2 is absent.)
//  - The fixed point of R = T_rot / T_tr: B R^2 + (2C - A) R - 2B = 0, R* its positive root; there
//    T_tr and T_rot both decay as t^-2 at a fixed ratio (Huthmann & Zippelius).
//  - Smooth (beta = -1): eta_t = 0 and Haff's law T(t) = T0 / (1 + t / tau)^2, tau = 4 / ((1 -
//    eps^2) omega_E(T0)); each collision takes (1 - eps^2) T_tr.
//  - Perfectly rough and elastic (eps = 1, beta = 1): eta_t = q / (1 + q), A = B = C = q / (1 + q)^2,
//    so E_tr + E_rot is conserved, d(T_rot - T_tr)/dt = -3 omega B (T_rot - T_tr), and the end is
//    equipartition, T_rot = T_tr (exact at any density: it is the equilibrium).
//
// How good the theory is, which sets the tolerances (the statistical errors, printed, come from 16
// independent runs and are 4-15 times smaller):
//  - Exact at the quench: the first collisions are between equilibrium pairs, for which molecular
//    chaos and the Maxwell distribution hold exactly, at T_rot = 0 or with Gaussian spins. Over the
//    first half collision per particle the energy changes per collision must match the formulas to
//    1% (translational; statistics 0.25%) and 2% (rotational; 0.5%).
//  - As the gas cools it leaves both behind. Velocity and spin distributions turn non-Gaussian
//    and correlated (Sonine coefficient a2 ~ -0.03 for smooth discs at eps = 0.9, van Noije &
//    Ernst, Granular Matter 1, 57 (1998); Brilliantov et al., Phys. Rev. Lett. 98, 128001
//    (2007)): a DSMC solution of the Boltzmann equation with this collision rule (molecular chaos
//    by construction; run when this test was written, not part of it) keeps T_tr within 1.6% of
//    the ODE but R 1-4% below it. At finite density, colliding pairs become correlated too (Soto &
//    Mareschal, Phys. Rev. E 63, 041303 (2001)): they approach more slowly than Maxwell says, which the runs
//    print as <(g . n)^2> / (4 T_tr) over their second half (0.97-0.98 here). They grow with
//    density: after ten collisions per particle at eta = 0.25, T_tr is 3.5% (smooth) to 8% (rough)
//    above the theory and R up to 8% below it; at eta = 0.1, where g(sigma) = 1.13 is still a 13%
//    effect, up to 3.5% and 6%. Hence eta = 0.1 and the tolerances: 4% for Haff's law (measured 1.8%,
//    up to 2.7% with other equilibrations), 6% for the rough temperatures (up to 4%), 8% for R (up
//    to 6%), 4% for the elastic relaxation (up to 2.5%), 1% for equipartition (exact; statistics 0.4%).
//  - Homogeneity: the HCS is unstable to shear modes longer than a few tens of d (Goldhirsch &
//    Zanetti, Phys. Rev. Lett. 70, 1619 (1993)), whose flow energy is not dissipated like heat and
//    biases T_tr up. The cooling runs stop after 7-15 collisions per particle (T_tr down by 4-5)
//    and assert that the flow energy of the 8 x 8 coarse-grained velocity field exceeds its thermal
//    value by less than 3% of E_tr, half the temperature tolerance.

#include "sim/Engine.hpp"
#include "HardDiscGas.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <tuple>
#include <vector>

using namespace grainreel::sim;
using namespace grainreel::sim::testing;

namespace {

constexpr int kSide = 64;
constexpr int kParticles = kSide * kSide;
constexpr double kAreaFraction = 0.1;
constexpr double kRestitution = 0.9;
constexpr double kEquilibrationCollisionsPerParticle = 20.0;  // melts the lattice (GasTheoryTest.cpp)
constexpr int kReplicas = 16;  // independent equilibrations; the errors come from their scatter
// Equilibrium states for the quench, 1.5 collisions per particle apart (longer than the velocity
// memory): 128 quenches of kQuenchWindow collisions per particle each.
constexpr int kSnapshotsPerReplica = 8;
constexpr double kSnapshotSpacing = 1.5;
constexpr double kQuenchWindow = 0.5;
constexpr int kSamples = 20;   // samples of each cooling run, equally spaced in time
constexpr int kLateFrom = 14;  // the last third of them
constexpr int kFlowCells = 8;  // coarse-graining grid of the homogeneity check

// Tolerances (header).
constexpr double kQuenchTolerance = 0.01;
constexpr double kQuenchRotationalTolerance = 0.02;
constexpr double kHaffTolerance = 0.04;
constexpr double kRoughTemperatureTolerance = 0.06;
constexpr double kRatioTolerance = 0.08;
constexpr double kElasticRelaxationTolerance = 0.04;
constexpr double kEquipartitionTolerance = 0.01;
constexpr double kMaxFlowExcess = 0.03;

double boxSide() { return std::sqrt(kParticles * std::numbers::pi / 4.0 / kAreaFraction); }
double density() { return kParticles / (boxSide() * boxSide()); }
/// omega_E for unit discs (sigma = d = 1, m = 1) at translational temperature T_tr.
double enskogFrequency(double tTr) {
    return 2.0 * density() * hendersonContact(kAreaFraction) * std::sqrt(std::numbers::pi * tTr);
}

/// Mean of independent values and its standard error.
struct Estimate {
    double mean = 0.0, error = 0.0;
};
Estimate estimate(const std::vector<double>& xs) {
    Estimate e;
    if (xs.empty()) return e;
    for (double x : xs) e.mean += x;
    e.mean /= xs.size();
    double var = 0.0;
    for (double x : xs) var += (x - e.mean) * (x - e.mean);
    e.error = std::sqrt(var / (xs.size() - 1) / xs.size());
    return e;
}

/// The two-temperature theory of the header for one material and inertia factor.
struct Theory {
    double eps, beta, q, etaT, a, b, c;
    Theory(double eps_, double beta_, double q_)
        : eps(eps_), beta(beta_), q(q_), etaT(q_ * (1.0 + beta_) / (2.0 * (1.0 + q_))),
          a((1.0 - eps_ * eps_) / 2.0 + etaT * (1.0 - etaT)), b(etaT * etaT / q_), c(etaT / q_ * (1.0 - etaT / q_)) {}
    bool rough() const { return beta > -1.0; }
    /// R* = T_rot / T_tr at the fixed point (0 for smooth discs).
    double fixedRatio() const {
        if (b == 0.0) return 0.0;
        const double p = 2.0 * c - a;
        return (-p + std::sqrt(p * p + 8.0 * b * b)) / (2.0 * b);
    }
    /// Mean Delta E_tr and Delta E_rot of one collision under molecular chaos.
    double translationalChange(double tTr, double tRot) const {
        return -(1.0 - eps * eps) * tTr - 2.0 * etaT * (1.0 - etaT) * tTr + 2.0 * b * tRot;
    }
    double rotationalChange(double tTr, double tRot) const {
        return 2.0 * b * tTr - 2.0 * etaT / q * (1.0 - etaT / q) * tRot;
    }
    /// d/dt of (T_tr, T_rot, s), s the collisions per particle.
    std::array<double, 3> rates(double tTr, double tRot) const {
        const double omega = enskogFrequency(tTr);
        return {omega * (-a * tTr + b * tRot), 2.0 * omega * (b * tTr - c * tRot), omega};
    }
};

/// (T_tr, T_rot, s) at the given increasing times, from (1, startRatio, 0) at t = 0: RK4 with
/// steps of 1/200 of a mean free time (relative error < 1e-8).
std::vector<std::array<double, 3>> integrate(const Theory& th, double startRatio, const std::vector<double>& times) {
    std::vector<std::array<double, 3>> out;
    std::array<double, 3> y{1.0, startRatio, 0.0};
    const auto step = [](std::array<double, 3> y0, const std::array<double, 3>& k, double h) {
        for (int i = 0; i < 3; ++i) y0[i] += h * k[i];
        return y0;
    };
    double t = 0.0;
    for (double target : times) {
        while (t < target) {
            const double h = std::min(target - t, 0.005 / enskogFrequency(y[0]));
            const auto k1 = th.rates(y[0], y[1]);
            const auto y2 = step(y, k1, h / 2);
            const auto k2 = th.rates(y2[0], y2[1]);
            const auto y3 = step(y, k2, h / 2);
            const auto k3 = th.rates(y3[0], y3[1]);
            const auto y4 = step(y, k3, h);
            const auto k4 = th.rates(y4[0], y4[1]);
            for (int i = 0; i < 3; ++i) y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            t += h;
        }
        out.push_back(y);
    }
    return out;
}

/// When the theory's T_tr has fallen to `fraction` of its start (bisection).
double coolingTime(const Theory& th, double startRatio, double fraction) {
    double lo = 0.0, hi = 1.0 / enskogFrequency(1.0);
    while (integrate(th, startRatio, {hi})[0][0] > fraction) hi *= 2.0;
    for (int i = 0; i < 40; ++i) {
        const double mid = 0.5 * (lo + hi);
        (integrate(th, startRatio, {mid})[0][0] > fraction ? lo : hi) = mid;
    }
    return hi;
}

/// Equilibrium state `index` of replica `replica`: the elastic smooth gas of GasTheoryTest.cpp
/// (square lattice, here Gaussian velocities, seeded per replica) after
/// kEquilibrationCollisionsPerParticle + index kSnapshotSpacing collisions per particle, with
/// T_tr = 1 exactly, zero momentum and omega = 0. Computed as far as asked, once per process.
const std::vector<ParticleState>& snapshot(int replica, int index) {
    struct Replica {
        std::unique_ptr<Engine> engine;
        std::vector<std::vector<ParticleState>> snapshots;
    };
    static std::vector<Replica> replicas(kReplicas);
    Replica& rep = replicas[replica];
    const double box = boxSide();
    if (!rep.engine) {
        const double spacing = box / kSide;
        std::mt19937_64 random(1000 + replica);
        std::normal_distribution<double> gauss;
        std::vector<ParticleState> ps(kParticles);
        Vec2 drift = Vec2::Zero();
        for (int k = 0; k < kParticles; ++k) {
            ps[k].position = Vec2((k % kSide + 0.5) * spacing, (k / kSide + 0.5) * spacing);
            ps[k].velocity = Vec2(gauss(random), gauss(random));
            drift += ps[k].velocity / kParticles;
        }
        for (ParticleState& p : ps) p.velocity -= drift;
        const EngineConfig c = periodicElasticGas(box);
        rep.engine = std::make_unique<Engine>(c, ps, 0.0);
    }
    while (static_cast<int>(rep.snapshots.size()) <= index) {
        Engine& engine = *rep.engine;
        const double cpp = kEquilibrationCollisionsPerParticle + rep.snapshots.size() * kSnapshotSpacing;
        while (engine.counters().collisions < static_cast<std::uint64_t>(cpp * kParticles / 2.0))
            engine.runUntil(engine.now() + 0.5);
        std::vector<ParticleState> state = engine.states();
        const double scale = 1.0 / std::sqrt(engine.energies().translational / kParticles);
        for (ParticleState& p : state) {
            p.velocity *= scale;
            for (int axis = 0; axis < 2; ++axis) {  // into [0, box) against round-off
                double& x = p.position[axis];
                x -= box * std::floor(x / box);
                if (x >= box) x = 0.0;
            }
        }
        rep.snapshots.push_back(std::move(state));
    }
    return rep.snapshots[index];
}

/// A periodic engine of the theory's material from an equilibrium state; startRatio > 0 gives
/// every disc a Gaussian spin, scaled to T_rot = startRatio T_tr exactly.
Engine quenched(const std::vector<ParticleState>& state, const Theory& th, double startRatio, std::uint64_t seed) {
    std::vector<ParticleState> ps = state;
    if (startRatio > 0.0) {
        std::mt19937_64 random(seed);
        std::normal_distribution<double> gauss;
        double sum = 0.0;
        for (ParticleState& p : ps) {
            p.omega = gauss(random);
            sum += th.q * 0.25 * p.omega * p.omega;  // I omega^2 with I = q m (d / 2)^2
        }
        const double scale = std::sqrt(startRatio * kParticles / sum);  // T_tr = 1
        for (ParticleState& p : ps) p.omega *= scale;
    }
    EngineConfig c = periodicElasticGas(boxSide());
    c.inertiaFactor = th.q;
    c.tc = 0.0;
    // mu = inf, so beta = beta_0 in every collision (header); beta_0 = -1 is the smooth material.
    c.particleMaterial = Material{th.eps, th.rough() ? kInfinity : 0.0, th.beta};
    return Engine(c, ps, 0.0);
}

/// Keeps E_tr and E_rot up to date collision by collision and, over a window of collisions,
/// sums each collision's energy changes and their molecular-chaos means at the temperatures just
/// before it.
class EnergyLedger : public CollisionObserver {
public:
    EnergyLedger(const Engine& engine, const Theory& theory, std::uint64_t from, std::uint64_t to)
        : m_theory(theory), m_from(from), m_to(to) {
        const Energies e = engine.energies();
        m_eTr = e.translational;
        m_eRot = e.rotational;
    }
    void onCollision(const CollisionEvent& event) override {
        const double tTr = m_eTr / kParticles, tRot = 2.0 * m_eRot / kParticles;
        const double dTr = event.translationalEnergyChange, dRot = event.energyChange - dTr;
        if (m_collisions >= m_from && m_collisions < m_to) {
            measuredTr += dTr;
            measuredRot += dRot;
            theoryTr += m_theory.translationalChange(tTr, tRot);
            theoryRot += m_theory.rotationalChange(tTr, tRot);
            const double gn = event.normalImpulse / (0.5 * (1.0 + m_theory.eps));  // |Delta P_n| = (m/2)(1+eps)|g.n|
            normalSquare += gn * gn / (4.0 * tTr);
            ++counted;
        }
        m_eTr += dTr;
        m_eRot += dRot;
        ++m_collisions;
    }
    std::uint64_t collisions() const { return m_collisions; }

    double measuredTr = 0.0, measuredRot = 0.0, theoryTr = 0.0, theoryRot = 0.0;
    double normalSquare = 0.0;  ///< sum of (g . n)^2 / (4 T_tr); its mean is 1 under molecular chaos
    std::uint64_t counted = 0;

private:
    const Theory& m_theory;
    std::uint64_t m_from, m_to;
    double m_eTr = 0.0, m_eRot = 0.0;
    std::uint64_t m_collisions = 0;
};

/// The flow energy of the coarse-grained (kFlowCells^2) velocity field above its thermal value
/// ((cells - 1) T_tr at zero total momentum), as a fraction of E_tr: 0 +- 0.2% while homogeneous.
double coherentFlowExcess(const Engine& engine) {
    const double box = boxSide();
    std::vector<Vec2> momentum(kFlowCells * kFlowCells, Vec2::Zero());
    std::vector<double> mass(kFlowCells * kFlowCells, 0.0);
    const auto cell = [&](double x) {
        return std::clamp(static_cast<int>(std::floor(x / box * kFlowCells)), 0, kFlowCells - 1);
    };
    for (int k = 0; k < kParticles; ++k) {
        const Vec2 r = engine.position(k);
        const int i = cell(r.x()) * kFlowCells + cell(r.y());
        momentum[i] += engine.mass(k) * engine.velocity(k);
        mass[i] += engine.mass(k);
    }
    double flow = 0.0;
    for (std::size_t i = 0; i < mass.size(); ++i)
        if (mass[i] > 0.0) flow += 0.5 * momentum[i].squaredNorm() / mass[i];
    return flow / engine.energies().translational - (kFlowCells * kFlowCells - 1.0) / kParticles;
}

void printHeading(const Theory& th, double startRatio) {
    std::printf("eps = %.2f, beta = %.2f, q = %.2f (eta_t = %.4f, R* = %.4f), T_rot / T_tr = %.4f at the quench; "
                "N = %d, eta = %.2f\n",
                th.eps, th.beta, th.q, th.etaT, th.fixedRatio(), startRatio, kParticles, kAreaFraction);
}

/// Energy changes per collision over their molecular-chaos means, first kQuenchWindow collisions
/// per particle after the quench, one value per equilibrium state.
struct Quench {
    Estimate translational, rotational;
};

Quench runQuench(const Theory& th) {
    const auto began = std::chrono::steady_clock::now();
    const auto window = static_cast<std::uint64_t>(kQuenchWindow * kParticles / 2.0);
    std::vector<double> tr, rot;
    for (int r = 0; r < kReplicas; ++r)
        for (int i = 0; i < kSnapshotsPerReplica; ++i) {
            Engine engine = quenched(snapshot(r, i), th, 0.0, 0);
            EnergyLedger ledger(engine, th, 0, window);
            engine.addObserver(&ledger);
            while (ledger.collisions() < window) engine.runUntil(engine.now() + 0.1 / enskogFrequency(1.0));
            tr.push_back(ledger.measuredTr / ledger.theoryTr);
            if (th.rough()) rot.push_back(ledger.measuredRot / ledger.theoryRot);
        }
    const Quench result{estimate(tr), estimate(rot)};
    printHeading(th, 0.0);
    std::printf("  first %.1f collisions per particle of %d quenches (%.2f s of CPU with the equilibrations): "
                "Delta E_tr / theory = %.4f +- %.4f, Delta E_rot / theory = %.4f +- %.4f\n",
                kQuenchWindow, kReplicas * kSnapshotsPerReplica,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count(),
                result.translational.mean, result.translational.error, result.rotational.mean, result.rotational.error);
    return result;
}

/// One quench study per material, shared by the tests within a process.
const Quench& quench(double eps, double beta, double q) {
    static std::map<std::tuple<double, double, double>, Quench> quenches;
    const auto key = std::make_tuple(eps, beta, q);
    auto it = quenches.find(key);
    if (it == quenches.end()) it = quenches.emplace(key, runQuench(Theory(eps, beta, q))).first;
    return it->second;
}

struct Sample {
    double t = 0.0, theoryTr = 0.0, theoryRot = 0.0, theoryCollisions = 0.0;
    Estimate tr, rot, ratio;  ///< T_tr, T_rot and R = T_rot / T_tr measured over theory (rough only)
    Estimate collisions;      ///< collisions per particle since the quench
    double flowExcess = 0.0;  ///< coherentFlowExcess, mean over the replicas
};

struct CoolingRun {
    Theory theory{1.0, -1.0, 0.5};
    double startRatio = 0.0;
    std::vector<Sample> samples;
    double maxFlowExcess = 0.0;
    Estimate lateTr;            ///< Delta E_tr per collision over theory, second half of the run
    Estimate lateNormalSquare;  ///< <(g . n)^2> / (4 T_tr) over the second half; 1 = molecular chaos
    Estimate energyChange;      ///< E(t_end) / E(0) - 1
    Estimate lateRatio;         ///< T_rot / T_tr averaged over the samples from kLateFrom on
};

/// kReplicas cooling runs from the first equilibrium state of each replica, until the theory's
/// T_tr has fallen to endFraction of its start (or for `duration`, if given).
CoolingRun runCooling(const Theory& th, double startRatio, double endFraction, double duration) {
    const auto began = std::chrono::steady_clock::now();
    CoolingRun run;
    run.theory = th;
    run.startRatio = startRatio;
    const double end = duration > 0.0 ? duration : coolingTime(th, startRatio, endFraction);
    std::vector<double> times;
    for (int k = 1; k <= kSamples; ++k) times.push_back(end * k / kSamples);
    const auto theory = integrate(th, startRatio, times);
    const auto halfway = static_cast<std::uint64_t>(theory.back()[2] * kParticles / 4.0);

    std::vector<std::vector<double>> tr(kSamples), rot(kSamples), ratio(kSamples), cpp(kSamples);
    std::vector<double> flow(kSamples, 0.0), lateTr, lateNormal, change, lateRatio;
    for (int r = 0; r < kReplicas; ++r) {
        Engine engine = quenched(snapshot(r, 0), th, startRatio, 500 + r);
        const double e0 = engine.energies().translational + engine.energies().rotational;
        EnergyLedger ledger(engine, th, halfway, ~std::uint64_t{0});
        engine.addObserver(&ledger);
        double ratioSum = 0.0;
        for (int k = 0; k < kSamples; ++k) {
            engine.runUntil(times[k]);
            const Energies e = engine.energies();
            const double tTr = e.translational / kParticles, tRot = 2.0 * e.rotational / kParticles;
            tr[k].push_back(tTr / theory[k][0]);
            if (th.rough()) {
                rot[k].push_back(tRot / theory[k][1]);
                ratio[k].push_back((tRot / tTr) / (theory[k][1] / theory[k][0]));
            }
            cpp[k].push_back(2.0 * ledger.collisions() / kParticles);
            flow[k] += coherentFlowExcess(engine) / kReplicas;
            if (k >= kLateFrom) ratioSum += tRot / tTr;
        }
        lateRatio.push_back(ratioSum / (kSamples - kLateFrom));
        const Energies e = engine.energies();
        change.push_back((e.translational + e.rotational) / e0 - 1.0);
        lateTr.push_back(ledger.measuredTr / ledger.theoryTr);
        lateNormal.push_back(ledger.normalSquare / ledger.counted);
    }
    for (int k = 0; k < kSamples; ++k) {
        Sample s;
        s.t = times[k];
        s.theoryTr = theory[k][0];
        s.theoryRot = theory[k][1];
        s.theoryCollisions = theory[k][2];
        s.tr = estimate(tr[k]);
        s.rot = estimate(rot[k]);
        s.ratio = estimate(ratio[k]);
        s.collisions = estimate(cpp[k]);
        s.flowExcess = flow[k];
        run.maxFlowExcess = std::max(run.maxFlowExcess, flow[k]);
        run.samples.push_back(s);
    }
    run.lateTr = estimate(lateTr);
    run.lateNormalSquare = estimate(lateNormal);
    run.energyChange = estimate(change);
    run.lateRatio = estimate(lateRatio);

    printHeading(th, startRatio);
    std::printf("  %d runs, %.2f s of CPU with the equilibrations\n", kReplicas,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count());
    std::printf("  %8s %6s %6s %8s %16s %16s %16s %7s\n", "t", "s", "s_th", "T_tr,th", "T_tr / theory",
                "T_rot / theory", "R / R_theory", "flow");
    double worstTr = 1.0, worstRot = 1.0, worstRatio = 1.0;
    const auto worse = [](double& worst, const Estimate& e) {
        if (std::abs(e.mean - 1.0) > std::abs(worst - 1.0)) worst = e.mean;
    };
    for (const Sample& s : run.samples) {
        worse(worstTr, s.tr);
        if (th.rough()) {
            worse(worstRot, s.rot);
            worse(worstRatio, s.ratio);
        }
    }
    for (int k = 3; k < kSamples; k += 4) {
        const Sample& s = run.samples[k];
        std::printf("  %8.3f %6.2f %6.2f %8.4f %8.4f+-%.4f %8.4f+-%.4f %8.4f+-%.4f %6.2f%%\n", s.t, s.collisions.mean,
                    s.theoryCollisions, s.theoryTr, s.tr.mean, s.tr.error, s.rot.mean, s.rot.error, s.ratio.mean,
                    s.ratio.error, 100.0 * s.flowExcess);
    }
    std::printf("  farthest from the theory: T_tr %.4f, T_rot %.4f, R %.4f; largest flow excess %.2f%%\n", worstTr,
                worstRot, worstRatio, 100.0 * run.maxFlowExcess);
    if (th.eps < 1.0)  // (elastic: the theory's Delta E_tr vanishes at equipartition)
        std::printf("  second half: Delta E_tr / theory = %.4f +- %.4f\n", run.lateTr.mean, run.lateTr.error);
    std::printf(
        "  second half: <(g.n)^2> / (4 T_tr) = %.4f +- %.4f (1 = molecular chaos); E(t_end) / E(0) - 1 = %.3g\n",
        run.lateNormalSquare.mean, run.lateNormalSquare.error, run.energyChange.mean);
    if (th.rough())
        std::printf("  last third: T_rot / T_tr = %.4f +- %.4f (R* = %.4f)\n", run.lateRatio.mean, run.lateRatio.error,
                    th.fixedRatio());
    return run;
}

/// One cooling study per (material, start), shared by the tests within a process.
const CoolingRun& cooling(double eps, double beta, double q, double startRatio, double endFraction,
                          double duration = 0.0) {
    static std::map<std::tuple<double, double, double, double>, CoolingRun> runs;
    const auto key = std::make_tuple(eps, beta, q, startRatio);
    auto it = runs.find(key);
    if (it == runs.end())
        it = runs.emplace(key, runCooling(Theory(eps, beta, q), startRatio, endFraction, duration)).first;
    return it->second;
}

// Smooth: until Haff's tau, a cooling by 4 (~15 collisions per particle at eps = 0.9).
const CoolingRun& smoothCooling() { return cooling(kRestitution, -1.0, 0.5, 0.0, 0.25); }
// Rough: until the theory's T_tr is 1/5 of its start (7-10 collisions per particle). R is then
// within 7% of R* at beta = 0.5 and 25% at beta = -0.5, whose approach is slower (rate
// 0.11 per collision per particle against 0.42).
constexpr double kRoughEndFraction = 0.2;

struct Roughness {
    double beta, q;
};
const std::array<Roughness, 4> kRoughnesses{{{0.5, 0.5}, {0.5, 0.4}, {-0.5, 0.5}, {-0.5, 0.4}}};

void expectHomogeneous(const CoolingRun& run) {
    ASSERT_LT(run.maxFlowExcess, kMaxFlowExcess) << "the gas did not stay homogeneous: the theory does not apply";
}

}  // namespace

TEST(CoolingTheory, SmoothDiscsFollowHaffLaw) {
    const CoolingRun& run = smoothCooling();
    ASSERT_NO_FATAL_FAILURE(expectHomogeneous(run));
    const Sample& last = run.samples.back();
    ASSERT_LE(last.tr.mean * last.theoryTr, 0.26) << "cooled by less than 4";
    const double tau = 4.0 / ((1.0 - kRestitution * kRestitution) * enskogFrequency(1.0));
    for (const Sample& s : run.samples) {
        const double haff = 1.0 / ((1.0 + s.t / tau) * (1.0 + s.t / tau));
        ASSERT_NEAR(s.theoryTr / haff, 1.0, 1e-6) << "the RK4 integration of the smooth ODE is not Haff's law";
        EXPECT_NEAR(s.tr.mean, 1.0, kHaffTolerance)
            << "t = " << s.t << ": T / T_Haff = " << s.tr.mean << " +- " << s.tr.error;
        // The collision count is the Enskog frequency integrated over the cooling.
        EXPECT_NEAR(s.collisions.mean / s.theoryCollisions, 1.0, kHaffTolerance)
            << "t = " << s.t << ": " << s.collisions.mean << " collisions per particle, Enskog " << s.theoryCollisions;
    }
}

TEST(CoolingTheory, SmoothDiscsLoseOneMinusEpsSquaredTimesTemperaturePerCollision) {
    // Exact for equilibrium pairs: -Delta E = (m / 4)(1 - eps^2)(g . n)^2 with <(g . n)^2> = 4 T / m.
    // (In the cooling state the loss falls with <(g . n)^2> / (4 T), which smoothCooling() prints.)
    const Quench& q = quench(kRestitution, -1.0, 0.5);
    EXPECT_NEAR(q.translational.mean, 1.0, kQuenchTolerance) << q.translational.mean << " +- " << q.translational.error;
}

TEST(CoolingTheory, RoughDiscsExchangeEnergyPerCollisionAsMolecularChaosSaysAtQuench) {
    for (const Roughness& r : kRoughnesses) {
        const Quench& q = quench(kRestitution, r.beta, r.q);
        EXPECT_NEAR(q.translational.mean, 1.0, kQuenchTolerance)
            << "beta = " << r.beta << ", q = " << r.q << ": Delta E_tr / theory = " << q.translational.mean << " +- "
            << q.translational.error;
        EXPECT_NEAR(q.rotational.mean, 1.0, kQuenchRotationalTolerance)
            << "beta = " << r.beta << ", q = " << r.q << ": Delta E_rot / theory = " << q.rotational.mean << " +- "
            << q.rotational.error;
    }
}

class RoughCooling : public ::testing::TestWithParam<Roughness> {};

TEST_P(RoughCooling, TemperaturesFollowTwoTemperatureTheoryFromNonRotatingStart) {
    const CoolingRun& run = cooling(kRestitution, GetParam().beta, GetParam().q, 0.0, kRoughEndFraction);
    ASSERT_NO_FATAL_FAILURE(expectHomogeneous(run));
    for (const Sample& s : run.samples) {
        EXPECT_NEAR(s.tr.mean, 1.0, kRoughTemperatureTolerance)
            << "t = " << s.t << ": T_tr / theory = " << s.tr.mean << " +- " << s.tr.error;
        EXPECT_NEAR(s.rot.mean, 1.0, kRoughTemperatureTolerance)
            << "t = " << s.t << ": T_rot / theory = " << s.rot.mean << " +- " << s.rot.error;
        EXPECT_NEAR(s.ratio.mean, 1.0, kRatioTolerance)
            << "t = " << s.t << ": R / R_theory = " << s.ratio.mean << " +- " << s.ratio.error;
    }
    const Sample& last = run.samples.back();
    std::printf("  at the end R = %.4f, the theory's %.4f, R* = %.4f\n",
                last.ratio.mean * last.theoryRot / last.theoryTr, last.theoryRot / last.theoryTr,
                run.theory.fixedRatio());
}

TEST_P(RoughCooling, SpinToTranslationRatioStaysAtFixedPoint) {
    const double fixed = Theory(kRestitution, GetParam().beta, GetParam().q).fixedRatio();
    const CoolingRun& run = cooling(kRestitution, GetParam().beta, GetParam().q, fixed, kRoughEndFraction);
    ASSERT_NO_FATAL_FAILURE(expectHomogeneous(run));
    for (const Sample& s : run.samples) {
        ASSERT_NEAR(s.theoryRot / s.theoryTr / fixed, 1.0, 1e-6) << "R* is not the fixed point of the ODEs";
        EXPECT_NEAR(s.ratio.mean, 1.0, kRatioTolerance)
            << "t = " << s.t << ": R / R* = " << s.ratio.mean << " +- " << s.ratio.error;
        EXPECT_NEAR(s.tr.mean, 1.0, kRoughTemperatureTolerance)
            << "t = " << s.t << ": T_tr / theory = " << s.tr.mean << " +- " << s.tr.error;
    }
}

INSTANTIATE_TEST_SUITE_P(ConstantTangentialRestitution, RoughCooling, ::testing::ValuesIn(kRoughnesses),
                         [](const ::testing::TestParamInfo<Roughness>& info) {
                             char name[48];
                             std::snprintf(name, sizeof name, "Beta%s0p%dQ0p%d", info.param.beta < 0 ? "Minus" : "",
                                           static_cast<int>(std::lround(std::abs(info.param.beta) * 10)),
                                           static_cast<int>(std::lround(info.param.q * 10)));
                             return std::string(name);
                         });

class PerfectlyRoughElastic : public ::testing::TestWithParam<double> {};

TEST_P(PerfectlyRoughElastic, ConservesEnergyAndReachesEquipartitionFromNonRotatingStart) {
    // 24 collisions per particle at the final T_tr = 2/3 (E_tr + E_rot = N T_tr(0) conserved). The
    // theory's T_rot - T_tr decays as e^(-3 B s), 3B = 0.61 (q = 0.4) to 0.67 per collision per
    // particle; the measured approach lags (Boltzmann-level velocity-spin correlations: DSMC lags
    // too), by up to 2% in R until s ~ 12.
    const CoolingRun& run = cooling(1.0, 1.0, GetParam(), 0.0, 0.0, 24.0 / enskogFrequency(2.0 / 3.0));
    // Round-off only: ~1e-16 per collision, 10^5 collisions a run.
    EXPECT_LT(std::abs(run.energyChange.mean), 1e-12) << run.energyChange.mean;
    for (const Sample& s : run.samples)
        EXPECT_NEAR(s.rot.mean, 1.0, kElasticRelaxationTolerance)
            << "t = " << s.t << ": T_rot / theory = " << s.rot.mean << " +- " << s.rot.error;
    // The last third starts after 16 collisions per particle, where the theory's R is within 1e-4 of 1.
    ASSERT_GE(run.samples[kLateFrom].theoryCollisions, 16.0);
    EXPECT_NEAR(run.lateRatio.mean, 1.0, kEquipartitionTolerance)
        << run.lateRatio.mean << " +- " << run.lateRatio.error;
}

INSTANTIATE_TEST_SUITE_P(InertiaFactors, PerfectlyRoughElastic, ::testing::Values(0.5, 0.4),
                         [](const ::testing::TestParamInfo<double>& info) {
                             return std::string(info.param == 0.5 ? "Q0p5" : "Q0p4");
                         });
