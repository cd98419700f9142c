#include "app/RunLock.hpp"

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <thread>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

namespace grainreel::app {

namespace {

/// The pid in a lock file's text ("pid 1234\nstarted ...\n"), or "unknown".
std::string holderPid(int fd) {
    // The holder writes its text just after locking: give it a moment (50 x 2 ms) to do so.
    for (int attempt = 0; attempt < 50; ++attempt) {
        char text[256] = {};
        const ssize_t n = ::pread(fd, text, sizeof text - 1, 0);
        long pid = 0;
        if (n > 0 && std::sscanf(text, "pid %ld", &pid) == 1 && pid > 0) return std::to_string(pid);
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return "unknown";
}

}  // namespace

std::string utcTimestamp() {
    const std::time_t now = std::time(nullptr);
    std::tm utc{};
    ::gmtime_r(&now, &utc);
    char text[32];
    std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
    return text;
}

RunLock::RunLock(const std::filesystem::path& dir) : m_path(dir / kFileName) {
    for (;;) {
        // No O_TRUNC: the file may be a live holder's, and its text names that holder.
        const int fd = ::open(m_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
        if (fd < 0) throw std::runtime_error("cannot create " + m_path.string() + ": " + std::strerror(errno));
        if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
            const int error = errno;
            if (error == EWOULDBLOCK) {
                const std::string pid = holderPid(fd);
                ::close(fd);
                throw std::runtime_error(dir.string() + " is in use by grainreel run (pid " + pid +
                                         "); wait for it or choose another -o");
            }
            ::close(fd);
            throw std::runtime_error("cannot lock " + m_path.string() + ": " + std::strerror(error));
        }
        // The previous holder removes the file before it unlocks it: if that happened between
        // our open and our flock, we hold a file nobody else can find. Lock the file that is at
        // the path, or try again.
        struct stat opened {
        }, named{};
        if (::fstat(fd, &opened) == 0 && ::stat(m_path.c_str(), &named) == 0 && opened.st_dev == named.st_dev &&
            opened.st_ino == named.st_ino) {
            m_fd = fd;
            break;
        }
        ::close(fd);
    }

    // Who holds it, for the message of a run that is refused.
    m_started = utcTimestamp();
    const std::string text = "pid " + std::to_string(::getpid()) + "\nstarted " + m_started + "\n";
    errno = 0;
    if (::ftruncate(m_fd, 0) != 0 || ::pwrite(m_fd, text.data(), text.size(), 0) != static_cast<ssize_t>(text.size())) {
        const int error = errno;
        ::unlink(m_path.c_str());
        ::close(m_fd);
        throw std::runtime_error("cannot write " + m_path.string() + ": " +
                                 (error ? std::strerror(error) : "short write"));
    }
}

RunLock::~RunLock() {
    // Removed while still locked: see the inode check in the constructor.
    ::unlink(m_path.c_str());
    ::close(m_fd);
}

}  // namespace grainreel::app
