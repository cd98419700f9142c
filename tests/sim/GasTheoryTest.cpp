// Validation of the engine and the TimeSeriesRecorder against the theory of the hard-disk gas:
// an elastic, smooth, periodic gas of unit discs (d = 1, m = 1, no gravity) at area fractions
// eta = 0.1, 0.3, 0.5 (all fluid; hard discs freeze near eta = 0.70).
//
// Theory (2D, k T = <sum m v^2> / (2 N), n = N / A, eta = n pi sigma^2 / 4):
//  - equation of state, D. Henderson, Mol. Phys. 30, 971 (1975):
//        Z = P A / (N k T) = (1 + eta^2 / 8) / (1 - eta)^2;
//  - contact value of the pair correlation that goes with it (from Z = 1 + 2 eta g(sigma), the
//    2D virial theorem for hard discs; note 2 eta = (pi / 2) n sigma^2):
//        g(sigma) = (1 - 7 eta / 16) / (1 - eta)^2;
//  - Enskog collision frequency per particle in 2D (e.g. Chapman & Cowling; Luding,
//    Phys. Rev. E 63, 042201 (2001), Eq. 4):
//        omega_E = 2 n sigma g(sigma) sqrt(pi k T / m);
//  - Maxwell distribution in 2D: v^2 is exponentially distributed, so <v^4> / <v^2>^2 = 2.
// The tolerances are fixed by the theory's accuracy (Henderson's Z and g are good to about 1% up
// to eta = 0.5), not by what the engine happens to give; the statistical errors of the run
// (block errors, printed) are several times smaller.

#include "observe/TimeSeries.hpp"
#include "sim/Engine.hpp"
#include "HardDiscGas.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

using namespace grainreel::sim;
using namespace grainreel::sim::testing;
using grainreel::observe::TimeSeriesRecorder;

namespace {

constexpr int kParticles = 2000;
constexpr double kEquilibrationCollisionsPerParticle = 20.0;
// 150 samples 2 collisions per particle apart: 300 collisions per particle in all, which puts
// the statistical error of Z and omega (~0.25% at eta = 0.5) well inside the tolerances.
constexpr int kBlocks = 150;
constexpr double kCollisionsPerParticlePerBlock = 2.0;
constexpr int kRowsPerErrorBlock = 10;  // errors from blocks of 20 collisions per particle, longer
                                        // than the pressure's correlation time

double hendersonZ(double eta) { return (1.0 + eta * eta / 8.0) / ((1.0 - eta) * (1.0 - eta)); }
/// omega_E for unit discs (sigma = d = 1, m = 1) at number density n.
double enskogFrequency(double n, double eta, double kT) {
    return 2.0 * n * hendersonContact(eta) * std::sqrt(std::numbers::pi * kT);
}

/// Mean of equal-weight samples and the standard error of the mean, from the scatter of the
/// means of consecutive groups of `group` samples (block averaging).
struct Estimate {
    double mean = 0.0, error = 0.0;
};
Estimate estimate(const std::vector<double>& xs, std::size_t group = 1) {
    Estimate e;
    for (double x : xs) e.mean += x;
    e.mean /= xs.size();
    std::vector<double> blocks;
    for (std::size_t b = 0; b + group <= xs.size(); b += group) {
        double sum = 0.0;
        for (std::size_t k = b; k < b + group; ++k) sum += xs[k];
        blocks.push_back(sum / group);
    }
    double var = 0.0;
    for (double x : blocks) var += (x - e.mean) * (x - e.mean);
    e.error = std::sqrt(var / (blocks.size() - 1) / blocks.size());
    return e;
}

double kurtosis(const Engine& engine) {
    double v2 = 0.0, v4 = 0.0;
    for (int k = 0; k < engine.size(); ++k) {
        const double s = engine.velocity(k).squaredNorm();
        v2 += s;
        v4 += s * s;
    }
    v2 /= engine.size();
    v4 /= engine.size();
    return v4 / (v2 * v2);
}

struct GasRun {
    double eta = 0.0, density = 0.0, kT = 0.0;
    double kurtosisAtStart = 0.0;
    Estimate z, omega, kurt;
    double measuredCollisionsPerParticle = 0.0;
    double seconds = 0.0;
};

/// The gas of EngineTest.cpp's gas() helper (square lattice in a periodic box), but with every
/// particle at the same speed in a random direction: its kurtosis starts at 1, so the velocity
/// test checks that the collisions make the distribution Maxwellian, not that it stays so.
std::vector<ParticleState> monoSpeedGas(int n, double eta, double& box, std::uint64_t seed) {
    const int side = static_cast<int>(std::ceil(std::sqrt(double(n))));
    box = std::sqrt(n * std::numbers::pi / 4.0 / eta);
    const double spacing = box / side;
    std::mt19937_64 random(seed);
    std::uniform_real_distribution<double> angle(0.0, 2.0 * std::numbers::pi);
    std::vector<ParticleState> ps(n);
    Vec2 drift = Vec2::Zero();
    for (int k = 0; k < n; ++k) {
        ps[k].position = Vec2((k % side + 0.5) * spacing, (k / side + 0.5) * spacing);
        const double a = angle(random);
        ps[k].velocity = Vec2(std::cos(a), std::sin(a));
        drift += ps[k].velocity / n;
    }
    for (ParticleState& p : ps) p.velocity -= drift;  // zero total momentum
    return ps;
}

GasRun runGas(double eta) {
    const auto began = std::chrono::steady_clock::now();
    GasRun run;
    run.eta = eta;
    double box = 0.0;
    const auto ps = monoSpeedGas(kParticles, eta, box, 11);
    const EngineConfig c = periodicElasticGas(box);
    Engine engine(c, ps, 0.0);
    run.density = kParticles / (box * box);
    run.kurtosisAtStart = kurtosis(engine);

    // Equilibration: melt the lattice and relax the velocities.
    const auto equilibrationCollisions =
        static_cast<std::uint64_t>(kEquilibrationCollisionsPerParticle * kParticles / 2.0);
    while (engine.counters().collisions < equilibrationCollisions) engine.runUntil(engine.now() + 0.05);
    const double rate = 2.0 * engine.counters().collisions / kParticles / engine.now();  // per particle
    const double block = kCollisionsPerParticlePerBlock / rate;

    // Measurement: one recorder row per block (the recorder's counts start at its construction).
    std::ostringstream csv;
    TimeSeriesRecorder recorder(engine, csv, box * box);
    engine.addObserver(&recorder);
    const double start = engine.now();
    std::vector<double> kurt;
    for (int b = 1; b <= kBlocks; ++b) {
        engine.runUntil(start + b * block);
        recorder.sample();
        kurt.push_back(kurtosis(engine));
    }

    // Read the rows back: t, e_trans, ..., collisions (column 4), ..., pressure (column 8).
    std::istringstream in(csv.str());
    std::string line;
    std::getline(in, line);  // header
    std::vector<double> zs, omegas;
    double previousT = start, previousCollisions = 0.0;
    while (std::getline(in, line)) {
        std::vector<double> cells;
        std::istringstream row(line);
        for (std::string cell; std::getline(row, cell, ',');) cells.push_back(std::stod(cell));
        const double t = cells[0], eTrans = cells[1], collisions = cells[4], pressure = cells[8];
        run.kT = eTrans / kParticles;  // 2D: k T = sum m v^2 / (2 N); constant in an elastic gas
        zs.push_back(pressure * box * box / (kParticles * run.kT));
        omegas.push_back(2.0 * (collisions - previousCollisions) / kParticles / (t - previousT));
        run.measuredCollisionsPerParticle = 2.0 * collisions / kParticles;
        previousT = t;
        previousCollisions = collisions;
    }
    run.z = estimate(zs, kRowsPerErrorBlock);
    run.omega = estimate(omegas, kRowsPerErrorBlock);
    run.kurt = estimate(kurt);
    run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
    std::printf(
        "eta = %.2f: N = %d, %.1f collisions per particle measured in %.2f s of CPU\n"
        "  Z = %.4f +- %.4f (Henderson %.4f, ratio %.4f)\n"
        "  omega = %.4f +- %.4f (Enskog-Henderson %.4f, ratio %.4f)\n"
        "  kurtosis = %.4f +- %.4f (Maxwell 2; %.4f at the start)\n"
        "  Z / (1 + 2 eta g(sigma) from omega) = %.4f\n",
        eta, kParticles, run.measuredCollisionsPerParticle, run.seconds, run.z.mean, run.z.error, hendersonZ(eta),
        run.z.mean / hendersonZ(eta), run.omega.mean, run.omega.error, enskogFrequency(run.density, eta, run.kT),
        run.omega.mean / enskogFrequency(run.density, eta, run.kT), run.kurt.mean, run.kurt.error, run.kurtosisAtStart,
        run.z.mean / (1.0 + 2.0 * eta * run.omega.mean / (2.0 * run.density * std::sqrt(std::numbers::pi * run.kT))));
    return run;
}

/// One run per area fraction, shared by the tests of that area fraction within a process.
const GasRun& gasAt(double eta) {
    static std::map<double, GasRun> runs;
    auto it = runs.find(eta);
    if (it == runs.end()) it = runs.emplace(eta, runGas(eta)).first;
    return it->second;
}

class GasTheory : public ::testing::TestWithParam<double> {};

}  // namespace

TEST_P(GasTheory, PressureFollowsHendersonEquationOfState) {
    const GasRun& run = gasAt(GetParam());
    ASSERT_GE(run.measuredCollisionsPerParticle, 250.0);
    const double theory = hendersonZ(run.eta);
    EXPECT_NEAR(run.z.mean / theory, 1.0, 0.015)
        << "Z = " << run.z.mean << " +- " << run.z.error << ", Henderson " << theory;
}

TEST_P(GasTheory, CollisionFrequencyFollowsEnskogWithHendersonContactValue) {
    const GasRun& run = gasAt(GetParam());
    const double theory = enskogFrequency(run.density, run.eta, run.kT);
    EXPECT_NEAR(run.omega.mean / theory, 1.0, 0.03)
        << "omega = " << run.omega.mean << " +- " << run.omega.error << ", Enskog " << theory;
}

TEST_P(GasTheory, VelocitiesRelaxToTwoDimensionalMaxwellDistribution) {
    const GasRun& run = gasAt(GetParam());
    ASSERT_LT(run.kurtosisAtStart, 1.1);  // the start is far from Maxwell: equal speeds
    EXPECT_NEAR(run.kurt.mean / 2.0, 1.0, 0.03) << "kurtosis = " << run.kurt.mean << " +- " << run.kurt.error;
}

TEST_P(GasTheory, PressureAndCollisionFrequencyAgreeThroughContactValue) {
    // In equilibrium the virial and the collision rate are both n sigma g(sigma) times moments of
    // the Maxwell distribution: Z = 1 + 2 eta g(sigma) with g(sigma) = omega / (2 n sigma
    // sqrt(pi k T / m)), whatever g(sigma) is. A check of the recorder's pressure against the
    // engine's collision count that needs no approximate theory.
    const GasRun& run = gasAt(GetParam());
    const double contact = run.omega.mean / (2.0 * run.density * std::sqrt(std::numbers::pi * run.kT));
    EXPECT_NEAR(run.z.mean / (1.0 + 2.0 * run.eta * contact), 1.0, 0.005)
        << "Z = " << run.z.mean << ", g(sigma) from omega = " << contact;
}

INSTANTIATE_TEST_SUITE_P(AreaFractions, GasTheory, ::testing::Values(0.1, 0.3, 0.5),
                         [](const ::testing::TestParamInfo<double>& info) {
                             char name[32];
                             std::snprintf(name, sizeof name, "Eta0p%d",
                                           static_cast<int>(std::lround(info.param * 10)));
                             return std::string(name);
                         });
