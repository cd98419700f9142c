#pragma once
/// The state a run starts from at t = 0: the pile after its relaxation and the rescale to the
/// requested mean speed, every particle at t = 0. It depends only on the preparation (particles,
/// lattice or start file, container, gravity, relax, engine, seed, run.stall_rate), not on the
/// materials or the run after t = 0, so a sweep relaxes each distinct preparation once
/// (`grainreel relax`) and starts every run of it from the file (`grainreel run --relaxed`).
/// Every run builds its engine afresh from this state at t = 0, whether it relaxed itself or
/// read the file: the two give the same run, to the bit.

#include "scene/SceneSpec.hpp"
#include "sim/Engine.hpp"
#include "sim/Preparation.hpp"

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace grainreel::app {

struct RelaxedState {
    std::vector<sim::ParticleState> particles;  ///< at t = 0, in the input order
    sim::RelaxOutcome relax;
    sim::Counters counters;  ///< the relaxation's
    double meanSpeedAfterRelax = 0.0;
    double seconds = 0.0;  ///< the relaxation's wall time
    std::uint64_t preparationHash = 0;
};

/// FNV-1a of the scene's preparation keys, resolved (and of the start file's bytes).
std::uint64_t preparationHash(const scene::SceneSpec& spec);
std::string hashText(std::uint64_t hash);

/// FILE (id,x,z,vx,vz,omega,d,m, shortest digits that read back exactly: also a valid [start]
/// file) and FILE.json beside it (the relaxation's outcome and counts, the hash), atomically.
void writeRelaxedState(const std::filesystem::path& file, const RelaxedState& state);
/// Throws std::runtime_error naming the file (and line) when it cannot be read, or is of
/// another preparation than `expectedHash`.
RelaxedState readRelaxedState(const std::filesystem::path& file, std::uint64_t expectedHash);

}  // namespace grainreel::app
