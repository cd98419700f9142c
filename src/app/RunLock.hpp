#pragma once
/// One run per output folder: an exclusive flock(2) on DIR/.grainreel.lock, held from the
/// constructor to the destructor. The lock file holds the holder's pid and start time as text,
/// so that a refused run can say whose the folder is.
///
/// The kernel drops a flock when its holder dies, SIGKILL included, so a lock file left by a
/// killed run blocks nothing: the next run locks the same file and rewrites its text.

#include <filesystem>
#include <string>

namespace grainreel::app {

/// The current time, UTC, ISO 8601 to the second ("2025-06-01T12:00:03Z"): the lock file's and
/// the manifest's time stamps.
std::string utcTimestamp();

class RunLock {
public:
    /// The lock file's name inside the folder.
    static constexpr const char* kFileName = ".grainreel.lock";

    /// Locks dir (which must exist) without waiting. Throws std::runtime_error if another run
    /// holds it ("DIR is in use by grainreel run (pid N); wait for it or choose another -o") or
    /// if the lock file cannot be created or locked (naming it and the system's reason).
    explicit RunLock(const std::filesystem::path& dir);
    /// Removes the lock file and unlocks it.
    ~RunLock();
    RunLock(const RunLock&) = delete;
    RunLock& operator=(const RunLock&) = delete;

    /// When the lock was taken (utcTimestamp()).
    const std::string& started() const { return m_started; }

private:
    std::filesystem::path m_path;
    int m_fd = -1;
    std::string m_started;
};

}  // namespace grainreel::app
