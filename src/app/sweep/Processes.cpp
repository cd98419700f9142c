#include "app/sweep/Processes.hpp"

#include <cerrno>
#include <chrono>
#include <csignal>
#include <memory>

#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace grainreel::app {

namespace {

using Clock = std::chrono::steady_clock;

/// posix_spawn with the log as stdout and stderr, and the signal mask cleared: grainreel blocks
/// SIGINT and SIGTERM in its threads (app/Interrupts.hpp), and a child would inherit that.
pid_t spawn(const std::vector<std::string>& argv, const std::filesystem::path& log) {
    std::vector<std::string> copy = argv;
    std::vector<char*> args;
    for (std::string& a : copy) args.push_back(a.data());
    args.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    const int logFd = log.empty() ? -1 : openChildLog(log);
    if (logFd >= 0) {
        posix_spawn_file_actions_adddup2(&actions, logFd, 1);
        posix_spawn_file_actions_adddup2(&actions, logFd, 2);
    }
    posix_spawnattr_t attributes;
    posix_spawnattr_init(&attributes);
    sigset_t none;
    sigemptyset(&none);
    posix_spawnattr_setsigmask(&attributes, &none);
    posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGMASK);
    pid_t pid = -1;
    const int error = posix_spawn(&pid, args[0], &actions, &attributes, args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attributes);
    if (logFd >= 0) ::close(logFd);
    return error == 0 ? pid : -1;
}

ChildResult resultOf(int status, const rusage& usage, Clock::time_point began) {
    ChildResult r;
    r.exitStatus = WIFEXITED(status) ? WEXITSTATUS(status) : WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -1;
    r.seconds = std::chrono::duration<double>(Clock::now() - began).count();
    r.cpuSeconds =
        usage.ru_utime.tv_sec + usage.ru_stime.tv_sec + 1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
    r.peakMiB = usage.ru_maxrss / 1024.0;
    return r;
}

}  // namespace

int openChildLog(const std::filesystem::path& log) {
    constexpr off_t kLastWords = 64 * 1024;  // a stall's diagnosis or an error, many times over
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    // Blocks held past the end of the file, which appends then use (best effort: not every
    // file system can).
    if (fd >= 0) (void)::fallocate(fd, FALLOC_FL_KEEP_SIZE, 0, kLastWords);
    return fd;
}

ChildResult runChild(const std::vector<std::string>& argv, const std::filesystem::path& log) {
    const auto began = Clock::now();
    const pid_t pid = spawn(argv, log);
    if (pid < 0) return {};
    int status = 0;
    rusage usage{};
    while (wait4(pid, &status, 0, &usage) < 0)
        if (errno != EINTR) return {};
    return resultOf(status, usage, began);
}

struct ProcessPool::Child {
    Clock::time_point began;
    std::function<void(const ChildResult&)> done;
};

ProcessPool::ProcessPool(int slots) : m_slots(slots < 1 ? 1 : slots) {}

ProcessPool::~ProcessPool() {
    signalAll(SIGTERM);
    while (reapOne()) {}
}

void ProcessPool::start(const std::vector<std::string>& argv, const std::filesystem::path& log,
                        std::function<void(const ChildResult&)> done) {
    while (running() >= m_slots && reapOne()) {}
    const auto began = Clock::now();
    const pid_t pid = spawn(argv, log);
    if (pid < 0) {
        done(ChildResult{});
        return;
    }
    m_children.emplace(pid, std::make_unique<Child>(Child{began, std::move(done)}));
}

void ProcessPool::wait() {
    while (reapOne()) {}
}

void ProcessPool::signalAll(int signal) {
    for (const auto& [pid, child] : m_children) ::kill(pid, signal);
}

bool ProcessPool::reapOne() {
    if (m_children.empty()) return false;
    int status = 0;
    rusage usage{};
    pid_t pid;
    while ((pid = wait4(-1, &status, 0, &usage)) < 0)
        if (errno != EINTR) return false;
    const auto it = m_children.find(pid);
    if (it == m_children.end()) return true;  // not one of ours
    const std::unique_ptr<Child> child = std::move(it->second);
    m_children.erase(it);
    child->done(resultOf(status, usage, child->began));
    return true;
}

}  // namespace grainreel::app
