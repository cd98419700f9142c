#pragma once
/// `grainreel tradeoff SCENE --vary KEY=V1,V2,...`: the price of a speed/accuracy knob, measured.
/// Runs the scene at each setting over several seeds (each run its own process, so its peak
/// memory and CPU time are its own), then compares with the reference setting:
/// - a physics knob (any --set key): coarse physical observables (centre of mass, the pile's
///   bottom, the K(z) and pp(z) profiles of the scene's figures, energy dissipated, cracks), each
///   difference of seed means beside the reference's seed-to-seed spread;
/// - a picture knob (a key of the scene's [[movie]] or [[snapshots]] tables): pictures do not
///   perturb the physics, so every frame is compared exactly with the reference setting's frame
///   of the same seed (PSNR, largest difference) beside the output's size and the run's cost.
/// The definitions are in docs/tradeoffs.md.

#include "app/sweep/Slurm.hpp"

#include <string>
#include <vector>

namespace grainreel::app {

/// One varied key and its settings, as TOML values.
struct VariedKey {
    std::string key;
    std::vector<std::string> values;
};

struct TradeoffOptions {
    std::string scenePath;
    /// One or more keys with the same number of values, zipped: setting i sets every key to its
    /// i-th value (e.g. movie.width and movie.height together for a resolution).
    std::vector<VariedKey> vary;
    std::vector<int> seeds{1, 2, 3};
    int reference = 0;              ///< index of the reference setting
    std::string outputDir;          ///< default out/tradeoff-<first key>
    bool keepPictures = false;      ///< keep [[movie]]/[[snapshots]] (implied for picture keys)
    std::vector<std::string> sets;  ///< further --set overrides for every run
    int jobs = 1;                   ///< runs at once (--jobs); wall seconds then share the cores
    int task = -1;                  ///< --task I: run I of the study only (a Slurm array task)
    bool gather = false;            ///< --gather: compare the runs in the output folder, run none
    SlurmOptions slurm;             ///< --slurm: the runs as a job array, the comparison after it

    std::size_t settings() const { return vary.empty() ? 0 : vary.front().values.size(); }
};

/// A key of a picture table: `movie.KEY` / `snapshots.KEY` (every such table of the scene) or
/// `movie[i].KEY` / `snapshots[i].KEY` (one, counted from 0).
bool isPictureKey(const std::string& key);

/// Checks every setting (throws scene::SceneError or std::invalid_argument naming the key before
/// anything runs), runs them and writes tradeoff.csv, tradeoff.md and pareto.png/.svg in the
/// output folder; returns the exit status (0, or 1 if any run failed).
int runTradeoff(const TradeoffOptions& options, const std::string& selfExecutable);

}  // namespace grainreel::app
