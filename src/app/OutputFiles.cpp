#include "app/OutputFiles.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <unistd.h>

namespace grainreel::app {

namespace fs = std::filesystem;

OutputFiles::OutputFiles(fs::path dir) : m_dir(std::move(dir)) {
    std::error_code ec;
    fs::create_directories(m_dir, ec);
    if (ec || !fs::is_directory(m_dir))
        throw std::runtime_error("cannot create output folder " + m_dir.string() + ": " +
                                 (ec ? ec.message() : "not a folder"));
}

OutputFiles::~OutputFiles() {
    if (m_committed) return;
    for (Entry& e : m_entries) {
        e.stream.reset();
        std::error_code ec;
        fs::remove_all(e.temporary, ec);
    }
}

std::ofstream& OutputFiles::open(const std::string& name) {
    for (const Entry& e : m_entries)
        if (e.name == name) throw std::logic_error("OutputFiles::open: " + name + " opened twice");
    Entry e;
    e.name = name;
    e.temporary = m_dir / ("." + name + ".tmp-" + std::to_string(::getpid()));
    e.stream = std::make_unique<std::ofstream>(e.temporary, std::ios::binary | std::ios::trunc);
    if (!*e.stream)
        throw std::runtime_error("cannot write " + (m_dir / name).string() + ": " + std::strerror(errno));
    m_entries.push_back(std::move(e));
    return *m_entries.back().stream;
}

fs::path OutputFiles::reservePath(const std::string& name, bool directory) {
    for (const Entry& e : m_entries)
        if (e.name == name) throw std::logic_error("OutputFiles::reservePath: " + name + " reserved twice");
    Entry e;
    e.name = name;
    e.temporary = m_dir / ("." + name + ".tmp-" + std::to_string(::getpid()));
    if (directory) {
        std::error_code ec;
        fs::create_directories(e.temporary, ec);
        if (ec) throw std::runtime_error("cannot create " + (m_dir / name).string() + ": " + ec.message());
    }
    m_entries.push_back(std::move(e));
    return m_entries.back().temporary;
}

void OutputFiles::commit() {
    for (Entry& e : m_entries) {
        if (!e.stream) {
            if (!fs::exists(e.temporary))
                throw std::runtime_error("cannot write " + (m_dir / e.name).string() + ": it was never written");
            continue;
        }
        errno = 0;
        e.stream->flush();
        e.stream->close();
        if (e.stream->fail())
            throw std::runtime_error("cannot write " + (m_dir / e.name).string() + ": " +
                                     (errno ? std::strerror(errno) : "write failed"));
    }
    for (Entry& e : m_entries) {
        std::error_code ec;
        if (fs::is_directory(e.temporary) && fs::exists(m_dir / e.name)) fs::remove_all(m_dir / e.name, ec);
        fs::rename(e.temporary, m_dir / e.name, ec);
        if (ec) throw std::runtime_error("cannot write " + (m_dir / e.name).string() + ": " + ec.message());
    }
    m_committed = true;
}

} // namespace grainreel::app
