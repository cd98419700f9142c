#include "sim/Preparation.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

namespace grainreel::sim {

std::vector<Vec2> triangularLattice(const LatticeLayout& layout) {
    std::vector<Vec2> centres;
    centres.reserve(layout.count);
    const double a = layout.diameter * (1.0 + layout.gap);  // lattice constant d (1 + Delta)
    const double rowHeight = a * std::sqrt(3.0) / 2.0;
    const double z0 = 0.5 * layout.diameter + 0.5 * layout.gap * layout.diameter;
    for (int r = 0; static_cast<int>(centres.size()) < layout.count; ++r) {
        const bool shortRow = (r % 2 == 1);
        double x0;
        int inRow;
        if (layout.periodicX) {
            inRow = layout.row;
            x0 = 0.5 * a + (shortRow ? 0.5 * a : 0.0);
        } else {
            inRow = shortRow ? layout.row - 1 : layout.row;
            x0 = 0.5 * layout.width - 0.5 * (inRow - 1) * a;  // centred between the walls
        }
        const double z = z0 + r * rowHeight;
        for (int k = 0; k < inRow && static_cast<int>(centres.size()) < layout.count; ++k) {
            double x = x0 + k * a;
            if (layout.periodicX && x >= layout.width) x -= layout.width;
            centres.emplace_back(x, z);
        }
    }
    return centres;
}

namespace {

/// Standard normal deviates from raw 64-bit draws; unlike std::normal_distribution the
/// sequence does not depend on the standard library.
class PortableNormal {
public:
    explicit PortableNormal(std::uint64_t seed) : m_engine(seed) {}
    double next() {
        if (m_hasSpare) {
            m_hasSpare = false;
            return m_spare;
        }
        const double u1 = uniform(), u2 = uniform();
        const double radius = std::sqrt(-2.0 * std::log(u1));
        const double angle = 2.0 * std::numbers::pi * u2;
        m_spare = radius * std::sin(angle);
        m_hasSpare = true;
        return radius * std::cos(angle);
    }

private:
    double uniform() {  // (0, 1]
        return (static_cast<double>(m_engine() >> 11) + 1.0) * 0x1.0p-53;
    }
    std::mt19937_64 m_engine;
    double m_spare = 0.0;
    bool m_hasSpare = false;
};

}  // namespace

void assignRandomVelocities(std::vector<ParticleState>& particles, double meanSpeed, std::uint64_t seed,
                            bool zeroMomentum) {
    if (particles.empty()) return;
    PortableNormal normal(seed);
    for (ParticleState& p : particles) p.velocity = Vec2(normal.next(), normal.next());
    if (zeroMomentum && particles.size() > 1) {
        Vec2 momentum = Vec2::Zero();
        double mass = 0.0;
        for (const ParticleState& p : particles) {
            momentum += p.mass * p.velocity;
            mass += p.mass;
        }
        const Vec2 drift = momentum / mass;
        for (ParticleState& p : particles) p.velocity -= drift;
    }
    double sum = 0.0;
    for (const ParticleState& p : particles) sum += p.velocity.squaredNorm();
    const double current = std::sqrt(sum / particles.size());
    if (current > 0.0)
        for (ParticleState& p : particles) p.velocity *= meanSpeed / current;
}

double meanSpeed(const Engine& engine) {
    if (engine.size() == 0) return 0.0;
    double sum = 0.0;
    for (int k = 0; k < engine.size(); ++k) sum += engine.velocity(k).squaredNorm();
    return std::sqrt(sum / engine.size());
}

namespace {

struct Profiles {
    std::vector<double> density, energy;
    void add(const Engine& engine, double z0, double bin) {
        for (int k = 0; k < engine.size(); ++k) {
            const auto b = static_cast<long>(std::floor((engine.position(k).y() - z0) / bin));
            if (b < 0) continue;
            if (static_cast<std::size_t>(b) >= density.size()) {
                density.resize(b + 1, 0.0);
                energy.resize(b + 1, 0.0);
            }
            density[b] += 1.0;
            energy[b] += engine.velocity(k).squaredNorm();
        }
    }
};

double relativeChange(const std::vector<double>& now, const std::vector<double>& before) {
    double diff = 0.0, total = 0.0;
    const std::size_t n = std::max(now.size(), before.size());
    for (std::size_t k = 0; k < n; ++k) {
        const double a = k < now.size() ? now[k] : 0.0, b = k < before.size() ? before[k] : 0.0;
        diff += std::abs(a - b);
        total += a;
    }
    return total > 0.0 ? diff / total : 0.0;
}

}  // namespace

RelaxOutcome relaxUntilSteady(Engine& engine, const SteadyCriterion& criterion) {
    const double start = engine.now();
    double z0 = kInfinity;
    for (int k = 0; k < engine.size(); ++k) z0 = std::min(z0, engine.position(k).y());
    z0 -= 0.5 * criterion.binHeight;

    constexpr int kSamplesPerCheck = 10;  // averaging ten samples damps the profiles' noise
    Profiles current, previous;
    bool havePrevious = false;
    int stable = 0;
    RelaxOutcome outcome;
    for (int check = 1;; ++check) {
        const double checkEnd = start + check * criterion.checkInterval;
        if (checkEnd - start > criterion.maxDuration) break;
        current = Profiles{};
        for (int s = 1; s <= kSamplesPerCheck; ++s) {
            const double t = checkEnd - criterion.checkInterval * (1.0 - double(s) / kSamplesPerCheck);
            engine.runUntil(t);
            if (criterion.stopRequested && criterion.stopRequested()) {
                outcome.duration = engine.now() - start;
                return outcome;
            }
            current.add(engine, z0, criterion.binHeight);
        }
        if (havePrevious) {
            outcome.lastChange = std::max(relativeChange(current.density, previous.density),
                                          relativeChange(current.energy, previous.energy));
            stable = outcome.lastChange < criterion.tolerance ? stable + 1 : 0;
            if (stable >= criterion.stableChecks) {
                outcome.steady = true;
                break;
            }
        }
        previous = current;
        havePrevious = true;
    }
    outcome.duration = engine.now() - start;
    return outcome;
}

}  // namespace grainreel::sim
