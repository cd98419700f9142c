#pragma once
/// `grainreel sweep`: a scene over a grid of parameters and seeds (docs/sweep.md). Every point x
/// seed is one `grainreel run` in DIR/runs/<point>-s<seed>/, on all cores (one process a run) or
/// as a Slurm job array; DIR/sweep.json is the manifest and DIR/sweep.csv gathers one row per run.
/// A sweep is resumable and idempotent: running it again skips what is complete, resumes what was
/// interrupted from its checkpoint and reruns failures only when asked.

#include "app/sweep/Slurm.hpp"

#include <string>
#include <vector>

namespace grainreel::app {

/// One axis: a scene key and its values (TOML values, as --set takes them).
struct SweepAxis {
    std::string key;
    std::vector<std::string> values;
};

struct SweepOptions {
    std::string target;             ///< the scene or sweep file; with resume/status/task/gather: DIR
    std::string outputDir;          ///< -o
    std::vector<SweepAxis> axes;    ///< --grid KEY=V1,V2,...
    bool zip = false;               ///< --zip: the axes vary together
    std::string seeds;              ///< --seeds, e.g. "1-8" or "1,2,5"; default "1"
    std::vector<std::string> sets;  ///< --set, for every run
    std::string pictures;           ///< none | first-seed | all; default none
    int jobs = 0;                   ///< 0: every core
    bool resume = false;            ///< --resume DIR
    bool retryFailed = false;
    bool status = false;  ///< --status DIR
    std::string task;     ///< --task I[,J,...] DIR: these runs only, one after another (a Slurm array task)
    int runsPerTask = 1;  ///< --runs-per-task K: on Slurm, K runs an array task
    int relaxTask = -1;   ///< --relax-task K DIR: relax the K-th shared preparation only
    bool gather = false;  ///< --gather DIR: write sweep.csv only
    bool quiet = false;
    bool sharedRelaxation = true;  ///< relax each distinct preparation once (--no-shared-relax: every run)
    SlurmOptions slurm;
};

/// Returns the exit status: 0 all runs complete (or stalled: a stall is a result), 1 a failure
/// (bad input: nothing written; a failed run: the others go on), 130/143 interrupted.
/// interrupts: SIGINT/SIGTERM send SIGTERM to every run, which writes what it has and a
/// checkpoint; the sweep then gathers and exits 130/143, resumable.
int runSweep(const SweepOptions& options, const std::string& selfExecutable, class Interrupts* interrupts);

/// KEY=V1,V2,... (--grid); commas inside brackets or quotes do not split. Throws
/// std::invalid_argument.
SweepAxis parseSweepAxis(const std::string& text);

/// "1-8", "1,3,5", "1-3,7": the seeds, in order, each once. Throws std::invalid_argument.
std::vector<int> parseSeeds(const std::string& text);

}  // namespace grainreel::app
