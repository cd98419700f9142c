#pragma once
/// `grainreel bench`: engine speed on the paper's scene and on dense elastic hard-disk gases.
/// Prints figures; asserts nothing (speed goals are read, not tested).

#include <string>
#include <vector>

namespace grainreel::app {

struct BenchOptions {
    std::vector<int> gasSizes{1000, 10000, 100000, 1000000};
    double collisionsPerParticle = 20.0;
    double minimumCollisions = 2.0e6;
    std::string scenePath = "examples/paper/fig1b.toml";
    std::string queue = "ladder";
    double longRunCollisions = 0.0;
    int dropRounds = 6;   ///< rounds of the interleaved drop, smallest to largest size; 0: none
    bool render = false;  ///< also time the picture pipeline (render, readback, PNG, encode)
    std::vector<int> renderSizes{1562, 100000, 1000000};
    bool checkpoints = false;  ///< also time checkpoints: the scene's, and the largest gas's engine
};

int runBench(const BenchOptions& options);

}  // namespace grainreel::app
