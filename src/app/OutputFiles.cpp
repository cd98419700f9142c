#include "app/OutputFiles.hpp"

#include <algorithm>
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
        if (e.committed) continue;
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

void OutputFiles::discard(const std::string& name) {
    const auto it = std::find_if(m_entries.begin(), m_entries.end(), [&](const Entry& e) { return e.name == name; });
    if (it == m_entries.end()) return;
    it->stream.reset();
    std::error_code ec;
    fs::remove_all(it->temporary, ec);
    m_entries.erase(it);
}

void OutputFiles::close(Entry& e) {
    if (!e.stream) {
        if (!fs::exists(e.temporary))
            throw std::runtime_error("cannot write " + (m_dir / e.name).string() + ": it was never written");
        return;
    }
    errno = 0;
    e.stream->flush();
    e.stream->close();
    if (e.stream->fail())
        throw std::runtime_error("cannot write " + (m_dir / e.name).string() + ": " +
                                 (errno ? std::strerror(errno) : "write failed"));
}

void OutputFiles::rename(Entry& e) {
    std::error_code ec;
    if (fs::is_directory(e.temporary) && fs::exists(m_dir / e.name)) fs::remove_all(m_dir / e.name, ec);
    fs::rename(e.temporary, m_dir / e.name, ec);
    if (ec) throw std::runtime_error("cannot write " + (m_dir / e.name).string() + ": " + ec.message());
    e.committed = true;
}

void OutputFiles::commitFile(const std::string& name) {
    const auto it = std::find_if(m_entries.begin(), m_entries.end(), [&](const Entry& e) { return e.name == name; });
    if (it == m_entries.end()) throw std::logic_error("OutputFiles::commitFile: " + name + " was never opened");
    close(*it);
    rename(*it);
}

void OutputFiles::commit() {
    for (Entry& e : m_entries)
        if (!e.committed) close(e);
    for (Entry& e : m_entries)
        if (!e.committed) rename(e);
    m_committed = true;
}

} // namespace grainreel::app
