#pragma once
/// SIGINT and SIGTERM for a run: the first stops it at the current event so that everything
/// computed so far is written (exit 130 or 143); a second aborts at once, removing this
/// process's temporary files. Signals are taken by a thread of their own (sigtimedwait), not in
/// a handler, so stopping and cleaning up may lock and allocate.
/// The same thread raises the wall-clock checkpoint alarm (--checkpoint-every).

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace grainreel::app {

class Interrupts {
public:
    /// Blocks SIGINT and SIGTERM in the calling thread, so every thread made after it inherits
    /// the block and only the watcher receives them. Make it before any other thread.
    Interrupts();
    ~Interrupts();
    Interrupts(const Interrupts&) = delete;
    Interrupts& operator=(const Interrupts&) = delete;

    /// The first signal's number, or 0.
    int signal() const { return m_signal.load(); }
    /// Called from the watcher thread at the first signal and at each alarm: it must only
    /// request a stop (sim::Engine::requestStop is safe from another thread). While none is
    /// set, a signal ends the process at once (exit 128 + signal), as by default.
    void setStopAction(std::function<void()> action);
    /// Calls the stop action every `every` of wall time (zero: never); alarmDue() is then true
    /// until takeAlarm().
    void setAlarm(std::chrono::steady_clock::duration every);
    bool alarmDue() const { return m_alarm.load(); }
    void takeAlarm() { m_alarm = false; }
    /// Folders whose temporaries (".NAME.tmp-<this pid>...") a second signal removes.
    void addOutputFolder(const std::filesystem::path& dir);

    /// The exit status of a run stopped by `signal` (128 + its number: 130, 143).
    static int exitStatus(int signal) { return 128 + signal; }

private:
    void watch();
    [[noreturn]] void abortNow(int signal);

    std::atomic<int> m_signal{0};
    std::atomic<bool> m_alarm{false};
    std::atomic<bool> m_quit{false};
    std::mutex m_mutex;
    std::function<void()> m_stop;
    std::chrono::steady_clock::duration m_every{};
    std::chrono::steady_clock::time_point m_nextAlarm{};
    std::vector<std::filesystem::path> m_folders;
    std::thread m_thread;
};

/// Removes this process's temporaries (".NAME.tmp-<pid>" and ".NAME.tmp-<pid>-<n>") in dir.
void removeOwnTemporaries(const std::filesystem::path& dir);

}  // namespace grainreel::app
