#pragma once
/// Initial conditions as in Luding et al., section "Results": a triangular lattice of constant
/// d (1 + Delta), random velocities, and an elastic, smooth relaxation before t = 0.

#include "sim/Engine.hpp"
#include "sim/Vec.hpp"

#include <cstdint>
#include <functional>
#include <vector>

namespace grainreel::sim {

struct LatticeLayout {
    int count = 0;           ///< N
    int row = 20;            ///< particles in the bottom row
    double gap = 0.01;       ///< Delta
    double diameter = 1e-3;  ///< d (the largest diameter when polydisperse)
    double width = 20.2e-3;  ///< box width L (the period when periodicX)
    bool periodicX = false;  ///< rows of equal length, alternately offset by half a constant
};

/// Centres on the lattice, numbered left to right, bottom to top: rows alternate row and row-1
/// particles (bottom row: row), each row centred in the box; the bottom row sits a half gap above
/// z = 0. With the paper's N = 1562, L = 20.2 d, Delta = 0.01 particle #371 (index 370) is the
/// rightmost of the 19th row. With periodicX every row has `row` particles, odd rows shifted by
/// half a lattice constant.
std::vector<Vec2> triangularLattice(const LatticeLayout& layout);

/// Gaussian velocities from a seeded generator (mt19937_64 with a portable Box-Muller
/// transform, so a seed means the same numbers everywhere), shifted to zero net momentum when
/// zeroMomentum, then scaled to sqrt(<v^2>) = meanSpeed.
void assignRandomVelocities(std::vector<ParticleState>& particles, double meanSpeed, std::uint64_t seed,
                            bool zeroMomentum);

/// sqrt(<v^2>) over the engine's particles at now().
double meanSpeed(const Engine& engine);

/// Relaxation until the density and energy profiles stop changing: every checkInterval the
/// profiles n(z) and K(z) (bins of binHeight, averaged over ten samples within the interval) are
/// compared with the previous interval's; steady when the relative L1 change of both,
/// sum|p - p_prev| / sum p, stays below tolerance for stableChecks consecutive checks.
struct SteadyCriterion {
    double checkInterval = 0.01;
    double tolerance = 0.05;
    int stableChecks = 3;
    double maxDuration = 1.0;
    double binHeight = 5e-3;
    /// Asked after each slice of the run: true ends the relaxation there, unsteady.
    std::function<bool()> stopRequested;
};

struct RelaxOutcome {
    bool steady = false;      ///< reached the criterion (always true for a fixed duration)
    double duration = 0.0;    ///< t_r actually used
    double lastChange = 0.0;  ///< the last relative profile change measured
};

/// Runs the engine from now() until the profiles are steady or maxDuration has passed.
/// The engine must be in elastic-smooth mode; its clock is left where relaxation ended.
RelaxOutcome relaxUntilSteady(Engine& engine, const SteadyCriterion& criterion);

}  // namespace grainreel::sim
