#pragma once
/// Slurm through its own `sbatch`: batch scripts and job arrays with dependencies, for grainreel
/// sweep and grainreel tradeoff (docs/sweep.md, "Slurm"). No scheduler of grainreel's.

#include <filesystem>
#include <string>
#include <vector>

namespace grainreel::app {

struct SlurmOptions {
    bool enabled = false;
    std::string partition, time, mem;
    int arrayMax = 0;  ///< an array's % limit: tasks at once (0: none)
    std::vector<std::string> sbatchArgs;
    bool dryRun = false;  ///< print the scripts and the sbatch lines, submit nothing
};

/// The text as one shell word (single-quoted).
std::string shellQuoted(const std::string& text);

/// Submits batch scripts (or, with dryRun, prints them and their sbatch lines). Throws
/// std::runtime_error naming sbatch when it is not on PATH, or sbatch's answer when it refuses.
class SlurmSubmitter {
public:
    /// folder: where the scripts and the tasks' outputs go (DIR/slurm).
    SlurmSubmitter(std::filesystem::path folder, SlurmOptions options);

    /// Writes folder/<name>.sbatch, a script that runs `command` (exec'd, so that Slurm's SIGTERM
    /// at the time limit reaches it) with its output in folder/<output>, and submits it: as a job
    /// array over `array` (task ids, e.g. "0,3,4"; empty: one job) after the jobs in `afterAny`.
    /// `setup`: shell lines before the command (e.g. a table the task id indexes).
    /// Returns the job id; in a dry run "<what>".
    std::string submit(const std::string& what, const std::string& name, const std::string& output,
                       const std::string& comment, const std::string& command, const std::string& array,
                       const std::vector<std::string>& afterAny = {}, const std::string& setup = "");

private:
    std::filesystem::path m_folder;
    SlurmOptions m_options;
    std::string m_sbatch;
};

}  // namespace grainreel::app
