#pragma once
/// `grainreel tradeoff SCENE --vary KEY=V1,V2,...`: the price of a speed/accuracy knob, measured.
/// Runs the scene at each setting over several seeds (each run its own process, so its peak
/// memory is its own), then compares coarse physical observables with the reference setting and
/// sets each difference against the reference's seed-to-seed spread.

#include <string>
#include <vector>

namespace grainreel::app {

struct TradeoffOptions {
    std::string scenePath;
    std::string key;                        ///< the scene key varied (any --set path)
    std::vector<std::string> values;        ///< its settings, as TOML values
    std::vector<int> seeds{1, 2, 3};
    int reference = 0;                      ///< index into values of the reference setting
    std::string outputDir;                  ///< default out/tradeoff-<key>
    bool keepPictures = false;              ///< keep [[movie]]/[[snapshots]]/[[figure]] (else removed)
    std::vector<std::string> sets;          ///< further --set overrides for every run
};

/// Writes tradeoff.csv, tradeoff.md and pareto.png/.svg in the output folder; returns the exit
/// status (0, or 1 if any run failed).
int runTradeoff(const TradeoffOptions& options, const std::string& selfExecutable);

} // namespace grainreel::app
