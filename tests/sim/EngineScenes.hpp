#pragma once
/// The scenes the engine's tests set up (EngineTest.cpp, EngineInvariantsTest.cpp): single
/// discs placed by hand, and a gas of unit discs on a square lattice in a periodic box.

#include "sim/Engine.hpp"
#include "sim/Preparation.hpp"

#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

namespace grainreel::sim::testing {

inline ParticleState disc(double x, double z, double vx, double vz, double d = 1.0, double m = 1.0) {
    ParticleState p;
    p.position = Vec2(x, z);
    p.velocity = Vec2(vx, vz);
    p.diameter = d;
    p.mass = m;
    return p;
}

/// n unit discs at the given area fraction on a square lattice in a periodic box of side `box`
/// (returned), with random velocities of unit temperature from `seed`.
inline std::vector<ParticleState> gas(int n, double areaFraction, double& box, std::uint64_t seed = 3) {
    const int side = static_cast<int>(std::ceil(std::sqrt(double(n))));
    box = std::sqrt(n * std::numbers::pi / 4.0 / areaFraction);
    const double spacing = box / side;
    std::vector<ParticleState> ps;
    for (int k = 0; k < n; ++k) ps.push_back(disc((k % side + 0.5) * spacing, (k / side + 0.5) * spacing, 0, 0));
    assignRandomVelocities(ps, 1.0, seed, true);
    return ps;
}

}  // namespace grainreel::sim::testing
