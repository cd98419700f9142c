#include "app/Interrupts.hpp"

#include <csignal>
#include <cstdio>
#include <ctime>
#include <string>
#include <system_error>

#include <pthread.h>
#include <unistd.h>

namespace grainreel::app {

namespace fs = std::filesystem;

namespace {

sigset_t stopSignals() {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    return set;
}

}  // namespace

void removeOwnTemporaries(const fs::path& dir) {
    const std::string mine = ".tmp-" + std::to_string(::getpid());
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        const auto at = name.find(mine);
        if (name.empty() || name[0] != '.' || at == std::string::npos) continue;
        const char after = at + mine.size() < name.size() ? name[at + mine.size()] : '\0';
        if (after >= '0' && after <= '9') continue;  // another pid that starts with ours
        std::error_code ignored;
        fs::remove_all(it->path(), ignored);
    }
}

Interrupts::Interrupts() {
    const sigset_t set = stopSignals();
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
    m_thread = std::thread([this] { watch(); });
}

Interrupts::~Interrupts() {
    m_quit = true;
    if (m_thread.joinable()) m_thread.join();
    // Signals that came after the watcher stopped are still pending: deliver them as the
    // default action would, so the process does not outlive a kill.
    const sigset_t set = stopSignals();
    sigset_t pending;
    sigpending(&pending);
    if (sigismember(&pending, SIGINT) || sigismember(&pending, SIGTERM)) pthread_sigmask(SIG_UNBLOCK, &set, nullptr);
}

void Interrupts::setStopAction(std::function<void()> action) {
    std::lock_guard lock(m_mutex);
    m_stop = std::move(action);
}

void Interrupts::setAlarm(std::chrono::steady_clock::duration every) {
    std::lock_guard lock(m_mutex);
    m_every = every;
    m_nextAlarm = std::chrono::steady_clock::now() + every;
}

void Interrupts::addOutputFolder(const fs::path& dir) {
    std::lock_guard lock(m_mutex);
    m_folders.push_back(dir);
}

void Interrupts::watch() {
    const sigset_t set = stopSignals();
    const timespec tick{0, 100'000'000};  // 0.1 s: how late a quit or an alarm may be
    while (!m_quit) {
        const int got = sigtimedwait(&set, nullptr, &tick);
        std::lock_guard lock(m_mutex);
        if (got == SIGINT || got == SIGTERM) {
            // Nothing to stop (another subcommand, or a run before its engine exists), or the
            // second signal: end now, as the default action would.
            if (m_signal.load() != 0 || !m_stop) abortNow(got);
            m_signal = got;
            std::fprintf(stderr,
                         "\ngrainreel: %s: stopping at the current event and writing the outputs so far "
                         "(again to abort)\n",
                         got == SIGINT ? "SIGINT" : "SIGTERM");
            if (m_stop) m_stop();
            continue;
        }
        if (m_every.count() > 0 && std::chrono::steady_clock::now() >= m_nextAlarm) {
            m_nextAlarm += m_every;
            m_alarm = true;
            if (m_stop) m_stop();
        }
    }
}

void Interrupts::abortNow(int signal) {
    // Called with m_mutex held, which it never releases: nothing registers a folder after this.
    for (const fs::path& dir : m_folders) removeOwnTemporaries(dir);
    if (m_signal.load() != 0)
        std::fprintf(stderr, "grainreel: second %s: aborted; temporary files removed\n",
                     signal == SIGINT ? "SIGINT" : "SIGTERM");
    std::_Exit(exitStatus(signal));
}

}  // namespace grainreel::app
