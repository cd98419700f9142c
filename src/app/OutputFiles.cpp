#include "app/OutputFiles.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <sstream>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <system_error>

#include <fcntl.h>
#include <unistd.h>

namespace grainreel::app {

namespace fs = std::filesystem;

namespace {

/// ".NAME.tmp-PID": hidden, and marked as this process's.
std::string temporaryName(const std::string& name) { return "." + name + ".tmp-" + std::to_string(::getpid()); }

/// fsyncs one file or folder (not what is in it). Returns 0 or the errno.
int syncOne(const fs::path& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return errno;
    const int result = ::fsync(fd) == 0 ? 0 : errno;
    ::close(fd);
    return result;
}

/// fsyncs a file, or a folder and everything in it (a movie's frames). Returns 0 or the errno.
int syncTree(const fs::path& path) {
    std::error_code ec;
    if (fs::is_directory(fs::symlink_status(path, ec))) {
        for (const auto& entry : fs::directory_iterator(path, ec))
            if (const int error = syncTree(entry.path())) return error;
        if (ec) return ec.value();
    }
    return syncOne(path);
}

/// A name an output may have: a plain name in the folder, and not grainreel's bookkeeping.
bool isOutputName(const std::string& name) {
    return !name.empty() && name != "." && name != ".." && name.find('/') == std::string::npos &&
           name != RunLock::kFileName && name != OutputFiles::kManifestName && !OutputFiles::isTemporaryName(name);
}

bool contains(const std::vector<std::string>& names, const std::string& name) {
    return std::find(names.begin(), names.end(), name) != names.end();
}

/// a, then the names of b not in a.
std::vector<std::string> unite(std::vector<std::string> a, const std::vector<std::string>& b) {
    for (const std::string& name : b)
        if (!contains(a, name)) a.push_back(name);
    return a;
}

/// dir made to exist, for the member initialisers: the lock needs the folder.
fs::path createdFolder(fs::path dir) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir))
        throw std::runtime_error("cannot create output folder " + dir.string() + ": " +
                                 (ec ? ec.message() : "not a folder"));
    return dir;
}

}  // namespace

std::string readFile(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    return bytes.str();
}

void writeFileAtomically(const fs::path& path, std::string_view bytes) {
    const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
    const fs::path temporary = folder / temporaryName(path.filename().string());
    const auto failure = [&path, &temporary](int error) {
        ::unlink(temporary.c_str());
        return std::runtime_error("cannot write " + path.string() + ": " + std::strerror(error));
    };
    const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw failure(errno);
    for (std::size_t done = 0; done < bytes.size();) {
        const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            const int error = n < 0 ? errno : EIO;
            ::close(fd);
            throw failure(error);
        }
        done += static_cast<std::size_t>(n);
    }
    // The data reach the disk before the name does: a crash leaves the old file or the new one.
    if (::fsync(fd) != 0) {
        const int error = errno;
        ::close(fd);
        throw failure(error);
    }
    if (::close(fd) != 0) throw failure(errno);
    if (::rename(temporary.c_str(), path.c_str()) != 0) throw failure(errno);
    if (const int error = syncOne(folder)) throw failure(error);
}

bool OutputFiles::isTemporaryName(std::string_view name) {
    if (name.size() < 2 || name[0] != '.') return false;
    const std::size_t at = name.rfind(".tmp-");
    if (at == std::string_view::npos || at < 2) return false;  // NAME is not empty
    // PID, or PID-N: the video encoder's own temporary beside the movie's
    // ("..NAME.mp4.tmp-PID.tmp-PID-N").
    std::string_view pid = name.substr(at + 5);
    if (const auto dash = pid.find('-'); dash != std::string_view::npos) {
        const std::string_view serial = pid.substr(dash + 1);
        if (serial.empty() || !std::all_of(serial.begin(), serial.end(), [](char c) { return c >= '0' && c <= '9'; }))
            return false;
        pid = pid.substr(0, dash);
    }
    return !pid.empty() && std::all_of(pid.begin(), pid.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// CheckedFileBuf: every path by which std::filebuf writes to the file records the first errno.

OutputFiles::CheckedFileBuf::int_type OutputFiles::CheckedFileBuf::overflow(int_type c) {
    errno = 0;
    const int_type result = std::filebuf::overflow(c);
    if (traits_type::eq_int_type(result, traits_type::eof())) note();
    return result;
}

std::streamsize OutputFiles::CheckedFileBuf::xsputn(const char* text, std::streamsize count) {
    errno = 0;
    const std::streamsize written = std::filebuf::xsputn(text, count);
    if (written < count) note();
    return written;
}

int OutputFiles::CheckedFileBuf::sync() {
    errno = 0;
    const int result = std::filebuf::sync();
    if (result != 0) note();
    return result;
}

void OutputFiles::CheckedFileBuf::note() {
    if (m_error == 0) m_error = errno;
}

OutputFiles::OutputFiles(fs::path dir) : m_dir(createdFolder(std::move(dir))), m_lock(m_dir) {
    // Temporaries of a run killed before its commit. The lock is ours, so no live run is
    // writing any of them, whatever the pid in their name.
    std::vector<fs::path> stale;
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(m_dir, ec))
        if (isTemporaryName(entry.path().filename().string())) stale.push_back(entry.path());
    for (const fs::path& path : stale) fs::remove_all(path, ec);

    // The earlier run's outputs: the ones this run does not write go at commit.
    const fs::path manifest = m_dir / kManifestName;
    if (!fs::exists(manifest)) return;
    try {
        std::ifstream in(manifest);
        if (!in) throw std::runtime_error(std::strerror(errno));
        const nlohmann::json m = nlohmann::json::parse(in);
        for (const auto& name : m.at("outputs"))
            if (name.is_string() && isOutputName(name.get<std::string>())) m_earlier.push_back(name.get<std::string>());
    } catch (const std::exception& e) {
        m_earlier.clear();
        m_warnings.push_back(manifest.string() + " is unreadable (" + e.what() +
                             "): the files it lists are taken as not written by grainreel");
    }
}

OutputFiles::~OutputFiles() {
    if (m_committed) return;
    for (Entry& e : m_entries) {
        if (e.committed) continue;
        e.stream.reset();
        e.buffer.reset();
        std::error_code ec;
        fs::remove_all(e.temporary, ec);
    }
}

fs::path OutputFiles::temporaryFor(const std::string& name) const { return m_dir / temporaryName(name); }

std::runtime_error OutputFiles::failure(const std::string& name, const std::string& reason) const {
    return std::runtime_error("cannot write " + (m_dir / name).string() + ": " + reason);
}

OutputFiles::Entry& OutputFiles::newEntry(const std::string& name, const char* caller) {
    if (m_committed) throw std::logic_error(std::string(caller) + ": " + name + " after commit()");
    if (!isOutputName(name)) throw std::logic_error(std::string(caller) + ": '" + name + "' is not an output's name");
    for (Entry& e : m_entries) {
        if (e.name != name) continue;
        if (!e.committed) throw std::logic_error(std::string(caller) + ": " + name + " opened twice");
        // A replacement: the committed file stays in place until this one is committed.
        e.committed = false;
        e.replacing = true;
        e.temporary = temporaryFor(name);
        return e;
    }
    Entry& e = m_entries.emplace_back();
    e.name = name;
    e.replacing = false;
    e.temporary = temporaryFor(name);
    return e;
}

std::ofstream& OutputFiles::open(const std::string& name) {
    Entry& e = newEntry(name, "OutputFiles::open");
    e.buffer = std::make_unique<CheckedFileBuf>();
    if (!e.buffer->open(e.temporary, std::ios::out | std::ios::binary | std::ios::trunc)) {
        const int error = errno;
        forget(e);
        throw failure(name, std::strerror(error));
    }
    e.stream = std::make_unique<std::ofstream>();
    e.stream->std::ios::rdbuf(e.buffer.get());
    return *e.stream;
}

fs::path OutputFiles::reservePath(const std::string& name, bool directory) {
    Entry& e = newEntry(name, "OutputFiles::reservePath");
    if (directory) {
        std::error_code ec;
        fs::create_directories(e.temporary, ec);
        if (ec) {
            forget(e);
            throw failure(name, ec.message());
        }
    }
    return e.temporary;
}

void OutputFiles::forget(Entry& e) {
    std::error_code ec;
    fs::remove_all(e.temporary, ec);
    if (!e.replacing) {
        m_entries.pop_back();  // newEntry added it last
        return;
    }
    // The committed file it was to replace is still in place.
    e.buffer.reset();
    e.temporary.clear();
    e.committed = true;
}

void OutputFiles::finish(Entry& e) {
    if (!e.buffer) {
        if (!fs::exists(e.temporary)) throw failure(e.name, "it was never written");
        return;
    }
    e.stream->flush();
    const bool failed = e.stream->fail();
    const bool closed = e.buffer->close() != nullptr;
    const int error = e.buffer->error();
    e.stream.reset();
    e.buffer.reset();
    if (failed || !closed) throw failure(e.name, error ? std::strerror(error) : "write failed");
}

void OutputFiles::moveIntoPlace(Entry& e) {
    const fs::path target = m_dir / e.name;
    std::error_code ec;
    const fs::file_status existing = fs::symlink_status(target, ec);
    // rename(2) replaces a file by a file in one step, but not a folder, nor a file by a folder:
    // the old one moves aside first.
    fs::path aside;
    if (fs::exists(existing) && (fs::is_directory(existing) || fs::is_directory(e.temporary))) {
        aside = temporaryFor(e.name + ".old");
        fs::remove_all(aside, ec);
        fs::rename(target, aside, ec);
        if (ec) throw failure(e.name, ec.message());
    }
    fs::rename(e.temporary, target, ec);
    if (ec) {
        std::error_code ignored;
        if (!aside.empty()) fs::rename(aside, target, ignored);
        throw failure(e.name, ec.message());
    }
    if (!aside.empty()) fs::remove_all(aside, ec);  // one left behind goes with the next run's temporaries
    e.temporary.clear();
    e.committed = true;
}

std::vector<std::string> OutputFiles::committedNames() const {
    std::vector<std::string> names;
    for (const Entry& e : m_entries)
        if (e.committed) names.push_back(e.name);
    return names;
}

void OutputFiles::writeManifest(bool complete, const std::vector<std::string>& outputs) {
    nlohmann::ordered_json m;
    m["format"] = "grainreel output manifest";
    m["version"] = 1;
    m["pid"] = ::getpid();
    m["started"] = m_lock.started();
    m["written"] = utcTimestamp();
    m["complete"] = complete;
    m["outputs"] = outputs;
    writeFileAtomically(m_dir / kManifestName, m.dump(2) + "\n");
}

std::string OutputFiles::writtenSoFar(const std::string& name) {
    const auto it = std::find_if(m_entries.begin(), m_entries.end(),
                                 [&](const Entry& e) { return e.name == name && !e.committed && e.stream; });
    if (it == m_entries.end()) throw std::logic_error("OutputFiles::writtenSoFar: " + name + " is not open");
    it->stream->flush();
    if (it->stream->fail())
        throw failure(name, it->buffer->error() ? std::strerror(it->buffer->error()) : "write failed");
    std::ifstream in(it->temporary, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    if (!in && !in.eof()) throw failure(name, "cannot read it back");
    return text.str();
}

bool OutputFiles::adopt(const std::string& name) {
    if (!isOutputName(name)) throw std::logic_error("OutputFiles::adopt: '" + name + "' is not an output's name");
    for (const Entry& e : m_entries)
        if (e.name == name) return true;
    std::error_code ec;
    if (!fs::exists(m_dir / name, ec)) return false;
    Entry& e = m_entries.emplace_back();
    e.name = name;
    e.committed = true;
    return true;
}

void OutputFiles::expect(const std::string& name) {
    if (!isOutputName(name)) throw std::logic_error("OutputFiles::expect: '" + name + "' is not an output's name");
    for (const Entry& e : m_entries)
        if (e.name == name) throw std::logic_error("OutputFiles::expect: " + name + " listed twice");
    Entry& e = m_entries.emplace_back();
    e.name = name;
    e.committed = true;
}

void OutputFiles::removeCommitted(const std::string& name) {
    const auto it =
        std::find_if(m_entries.begin(), m_entries.end(), [&](const Entry& e) { return e.name == name && e.committed; });
    if (it == m_entries.end()) return;
    std::error_code ec;
    fs::remove_all(m_dir / name, ec);
    m_entries.erase(it);
}

void OutputFiles::discard(const std::string& name) {
    const auto it = std::find_if(m_entries.begin(), m_entries.end(),
                                 [&](const Entry& e) { return e.name == name && !e.committed; });
    if (it == m_entries.end()) return;
    it->stream.reset();
    it->buffer.reset();
    std::error_code ec;
    if (!it->temporary.empty()) fs::remove_all(it->temporary, ec);
    if (it->replacing) {  // the committed version stays
        it->temporary.clear();
        it->committed = true;
        return;
    }
    m_entries.erase(it);
}

void OutputFiles::commitFile(const std::string& name) {
    if (m_committed) throw std::logic_error("OutputFiles::commitFile: " + name + " after commit()");
    const auto it = std::find_if(m_entries.begin(), m_entries.end(),
                                 [&name](const Entry& e) { return e.name == name && !e.committed; });
    if (it == m_entries.end()) throw std::logic_error("OutputFiles::commitFile: " + name + " is not open");
    finish(*it);
    if (const int error = syncTree(it->temporary)) throw failure(name, std::strerror(error));
    // Listed before it appears, so that the folder never holds an output of ours unlisted.
    writeManifest(false, unite(unite(m_earlier, committedNames()), {name}));
    moveIntoPlace(*it);
    if (const int error = syncOne(m_dir)) throw failure(name, std::strerror(error));
}

void OutputFiles::commit() {
    if (m_committed) throw std::logic_error("OutputFiles::commit: called twice");
    // Every file checked before any is renamed: a failure leaves the earlier outputs alone.
    std::vector<Entry*> pending;
    for (Entry& e : m_entries) {
        if (e.committed) continue;
        finish(e);
        pending.push_back(&e);
    }
    for (Entry* e : pending)
        if (const int error = syncTree(e->temporary)) throw failure(e->name, std::strerror(error));

    std::vector<std::string> ours;
    for (const Entry& e : m_entries) ours.push_back(e.name);
    writeManifest(false, unite(m_earlier, ours));
    for (Entry* e : pending) moveIntoPlace(*e);
    if (const int error = syncOne(m_dir))
        throw std::runtime_error("cannot write " + m_dir.string() + ": " + std::strerror(error));

    removeEarlierOutputs(ours);
    writeManifest(true, ours);
    noteForeignFiles(ours);
    m_committed = true;
}

void OutputFiles::removeEarlierOutputs(const std::vector<std::string>& kept) {
    for (const std::string& name : m_earlier) {
        if (contains(kept, name)) continue;
        std::error_code ec;
        fs::remove_all(m_dir / name, ec);
        if (ec)
            m_warnings.push_back("cannot remove " + (m_dir / name).string() +
                                 ", an earlier run's output: " + ec.message());
    }
}

void OutputFiles::noteForeignFiles(const std::vector<std::string>& ours) {
    std::vector<std::string> foreign;
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(m_dir, ec)) {
        const std::string name = entry.path().filename().string();
        // An earlier output still here could not be removed, and has its own warning.
        if (!isOutputName(name) || contains(ours, name) || contains(m_earlier, name)) continue;
        foreign.push_back(entry.is_directory(ec) ? name + "/" : name);
    }
    if (foreign.empty()) return;
    std::sort(foreign.begin(), foreign.end());
    std::string list;
    for (const std::string& name : foreign) list += (list.empty() ? "" : ", ") + name;
    m_warnings.push_back(m_dir.string() + ": " + std::to_string(foreign.size()) +
                         (foreign.size() == 1 ? " file" : " files") +
                         " not written by grainreel left in place: " + list);
}

}  // namespace grainreel::app
