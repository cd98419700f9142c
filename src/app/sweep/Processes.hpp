#pragma once
/// Child processes: the one launcher of the project (grainreel sweep, grainreel tradeoff). Each
/// run is a process of its own, so a crash fails that run only and its peak memory and CPU time
/// are its own (wait4's rusage).

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <sys/types.h>

namespace grainreel::app {

struct ChildResult {
    int exitStatus = -1;      ///< the exit status; 128 + N when killed by signal N; -1: did not start
    double seconds = 0.0;     ///< wall time
    double cpuSeconds = 0.0;  ///< user + system
    double peakMiB = 0.0;     ///< peak resident memory
};

/// Runs argv (argv[0] a path) with stdout and stderr to `log` (empty: inherited), and waits.
ChildResult runChild(const std::vector<std::string>& argv, const std::filesystem::path& log = {});

/// Opens (truncates) a child's log, close-on-exec, with room for its last words set aside: on a
/// disk that fills up, the message saying so must still fit (sweep --status reads it). -1 when
/// the file cannot be opened.
int openChildLog(const std::filesystem::path& log);

/// At most `slots` children at a time; each one's result goes to its callback, in the thread that
/// calls start() or wait().
class ProcessPool {
public:
    explicit ProcessPool(int slots);
    ~ProcessPool();
    ProcessPool(const ProcessPool&) = delete;
    ProcessPool& operator=(const ProcessPool&) = delete;

    /// Starts argv once a slot is free (waiting for a child to end if none is).
    void start(const std::vector<std::string>& argv, const std::filesystem::path& log,
               std::function<void(const ChildResult&)> done);
    /// Waits for every child.
    void wait();
    /// Sends signal to every running child (a sweep interrupted: each writes its checkpoint).
    void signalAll(int signal);
    int running() const { return static_cast<int>(m_children.size()); }

private:
    struct Child;
    /// Waits for one child; false if there is none.
    bool reapOne();
    int m_slots;
    std::map<pid_t, std::unique_ptr<Child>> m_children;
};

}  // namespace grainreel::app
