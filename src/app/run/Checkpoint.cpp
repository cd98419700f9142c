#include "app/run/Checkpoint.hpp"

#include "sim/BinaryState.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace grainreel::app {

namespace fs = std::filesystem;

namespace {

constexpr char kMagic[] = "GRAINREEL CHECKPOINT\n";  // 21 bytes, the NUL left out
constexpr std::size_t kMagicBytes = sizeof(kMagic) - 1;

/// The checksum of a checkpoint: FNV-1a over 64-bit words (the tail bytewise), eight times
/// faster than bytewise on a checkpoint of megabytes, and as sensitive to any changed bit.
std::uint64_t checksum(std::string_view bytes) {
    std::uint64_t hash = sim::kFnvOffsetBasis;
    const std::size_t words = bytes.size() / 8;
    for (std::size_t k = 0; k < words; ++k) {
        std::uint64_t word;
        std::memcpy(&word, bytes.data() + 8 * k, 8);
        hash ^= word;
        hash *= sim::kFnvPrime;
    }
    return sim::fnv1a(bytes.substr(8 * words), hash);
}

std::string hex(std::uint64_t value) {
    char buf[24];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(value));
    return buf;
}

std::string headerBytes(const CheckpointHeader& h) {
    std::ostringstream bytes;
    sim::StateWriter out(bytes);
    out.put(h.format);
    out.putString(h.build);
    out.putString(h.sceneName);
    out.put(h.sceneHash);
    out.put(h.sequence);
    out.put(h.simTime);
    out.put<std::uint64_t>(h.needs.size());
    for (const std::string& name : h.needs) out.putString(name);
    return bytes.str();
}

/// Parses a whole file; throws std::runtime_error saying what is wrong with it.
LoadedCheckpoint unpack(const fs::path& file) {
    std::ifstream in(file, std::ios::binary | std::ios::ate);
    if (!in) throw std::runtime_error("cannot open it");
    const auto size = static_cast<std::size_t>(in.tellg());
    std::string bytes(size, '\0');
    in.seekg(0);
    if (!in.read(bytes.data(), static_cast<std::streamsize>(size))) throw std::runtime_error("cannot read it");
    if (bytes.size() < kMagicBytes || bytes.compare(0, kMagicBytes, kMagic, kMagicBytes) != 0)
        throw std::runtime_error("not a grainreel checkpoint");
    // magic, header (its length, its bytes), state, the state's length, checksum of all before it
    if (bytes.size() < kMagicBytes + 8 + 16) throw std::runtime_error("truncated");
    const auto word = [&bytes](std::size_t at) {
        std::uint64_t w;
        std::memcpy(&w, bytes.data() + at, 8);
        return w;
    };
    if (app::checksum(std::string_view(bytes).substr(0, bytes.size() - 8)) != word(bytes.size() - 8))
        throw std::runtime_error("truncated or damaged (checksum mismatch)");
    const std::uint64_t headerLength = word(kMagicBytes);
    const std::uint64_t stateLength = word(bytes.size() - 16);
    const std::uint64_t stateStart = kMagicBytes + 8 + headerLength;
    if (headerLength > bytes.size() || stateLength > bytes.size() || stateStart + stateLength + 16 != bytes.size())
        throw std::runtime_error("damaged (its lengths do not add up)");
    LoadedCheckpoint loaded;
    loaded.file = file;
    std::istringstream headerStream(bytes.substr(kMagicBytes + 8, headerLength));
    sim::StateReader h(headerStream);
    loaded.header.format = h.get<std::uint32_t>("format");
    if (loaded.header.format != kCheckpointFormat)
        throw ForeignCheckpoint(file.string() + " is a checkpoint of format " + std::to_string(loaded.header.format) +
                                "; this build (" + buildIdentity() + ") reads format " +
                                std::to_string(kCheckpointFormat) + ": run without --resume to start again");
    loaded.header.build = h.getString("build");
    loaded.header.sceneName = h.getString("scene name");
    loaded.header.sceneHash = h.get<std::uint64_t>("scene hash");
    loaded.header.sequence = h.get<std::uint64_t>("sequence");
    loaded.header.simTime = h.get<double>("time");
    loaded.header.needs.resize(h.getLength("needed files", 8));
    for (std::string& name : loaded.header.needs) name = h.getString("needed file");
    bytes.erase(0, stateStart);  // in place: a state of 150 MB is not copied
    bytes.resize(stateLength);
    loaded.state = std::move(bytes);
    return loaded;
}

}  // namespace

std::uint64_t sceneHash(const std::string& resolvedScene, const std::string& startFile) {
    std::uint64_t hash = sim::fnv1a(resolvedScene);
    if (!startFile.empty()) {
        std::ifstream in(startFile, std::ios::binary);
        if (!in) throw std::runtime_error(startFile + ": cannot open start file");
        std::ostringstream bytes;
        bytes << in.rdbuf();
        hash = sim::fnv1a(bytes.str(), hash ^ 0x5354415254ull);  // "START": the two parts never run together
    }
    return hash;
}

std::string buildIdentity() {
    return "grainreel " GRAINREEL_VERSION ", state format " + std::to_string(kCheckpointFormat) + ", " +
           std::to_string(sizeof(void*) * 8) + "-bit";
}

std::string checkpointName(std::uint64_t sequence) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "checkpoint-%06llu.ckpt", static_cast<unsigned long long>(sequence));
    return buf;
}

/// Passes bytes on to the file in blocks of a megabyte, hashing them on the way with checksum()'s
/// word-wise FNV-1a: every block is a whole number of words, so the hash equals checksum() of
/// the whole file.
class CheckpointStream::ChecksumBuf : public std::streambuf {
public:
    explicit ChecksumBuf(std::ostream& file) : m_file(file), m_block(kBlockBytes) {
        setp(m_block.data(), m_block.data() + m_block.size());
    }
    std::uint64_t written() const { return m_flushed + static_cast<std::uint64_t>(pptr() - pbase()); }
    /// Hashes and writes what is buffered, the tail bytewise; returns the hash.
    std::uint64_t close() {
        const std::size_t n = static_cast<std::size_t>(pptr() - pbase());
        const std::size_t words = n / 8 * 8;
        hashWords(m_block.data(), words);
        m_hash = sim::fnv1a(std::string_view(m_block.data() + words, n - words), m_hash);
        m_file.write(m_block.data(), static_cast<std::streamsize>(n));
        m_flushed += n;
        setp(m_block.data(), m_block.data() + m_block.size());
        return m_hash;
    }

protected:
    int_type overflow(int_type c) override {
        flushBlock();
        if (c != traits_type::eof()) {
            *pptr() = traits_type::to_char_type(c);
            pbump(1);
        }
        return traits_type::not_eof(c);
    }

private:
    static constexpr std::size_t kBlockBytes = std::size_t(1) << 20;
    void hashWords(const char* data, std::size_t bytes) {
        for (std::size_t k = 0; k < bytes; k += 8) {
            std::uint64_t word;
            std::memcpy(&word, data + k, 8);
            m_hash ^= word;
            m_hash *= sim::kFnvPrime;
        }
    }
    void flushBlock() {  // only ever called with the block full: a whole number of words
        hashWords(m_block.data(), m_block.size());
        m_file.write(m_block.data(), static_cast<std::streamsize>(m_block.size()));
        m_flushed += m_block.size();
        setp(m_block.data(), m_block.data() + m_block.size());
    }
    std::ostream& m_file;
    std::vector<char> m_block;
    std::uint64_t m_hash = sim::kFnvOffsetBasis;
    std::uint64_t m_flushed = 0;
};

CheckpointStream::CheckpointStream(std::ostream& file, const CheckpointHeader& header)
    : m_buffer(std::make_unique<ChecksumBuf>(file)), m_stream(std::make_unique<std::ostream>(m_buffer.get())),
      m_writer(*m_stream) {
    m_stream->write(kMagic, kMagicBytes);
    m_writer.putString(headerBytes(header));
    m_stateStart = m_buffer->written();
}

CheckpointStream::~CheckpointStream() = default;

std::uint64_t CheckpointStream::finish() {
    m_writer.put<std::uint64_t>(m_buffer->written() - m_stateStart);
    const std::uint64_t sum = m_buffer->close();
    m_buffer->sputn(reinterpret_cast<const char*>(&sum), 8);
    m_buffer->close();  // the checksum itself is not hashed again: only written
    return m_buffer->written();
}

std::string packCheckpoint(const CheckpointHeader& header, const std::string& state) {
    std::ostringstream file;
    CheckpointStream stream(file, header);
    stream.state().writeBytes(state.data(), state.size());
    stream.finish();
    return file.str();
}

std::vector<std::pair<std::uint64_t, std::string>> checkpointFiles(const fs::path& dir) {
    std::vector<std::pair<std::uint64_t, std::string>> found;
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        unsigned long long sequence = 0;
        int consumed = 0;
        if (std::sscanf(name.c_str(), "checkpoint-%llu.ckpt%n", &sequence, &consumed) == 1 &&
            consumed == static_cast<int>(name.size()) && name == checkpointName(sequence))
            found.emplace_back(sequence, name);
    }
    std::sort(found.begin(), found.end());
    return found;
}

std::optional<LoadedCheckpoint> newestCheckpoint(const fs::path& dir, std::uint64_t hash, const std::string& sceneName,
                                                 std::vector<std::string>& warnings) {
    auto files = checkpointFiles(dir);
    std::reverse(files.begin(), files.end());
    const std::string build = buildIdentity();
    for (const auto& [sequence, name] : files) {
        LoadedCheckpoint loaded;
        try {
            loaded = unpack(dir / name);
        } catch (const ForeignCheckpoint&) {
            throw;
        } catch (const std::exception& e) {
            warnings.push_back((dir / name).string() + ": " + e.what() + "; using the one before it");
            continue;
        }
        const CheckpointHeader& h = loaded.header;
        const auto missing = std::find_if(h.needs.begin(), h.needs.end(),
                                          [&dir](const std::string& name) { return !fs::exists(dir / name); });
        if (missing != h.needs.end()) {
            warnings.push_back((dir / name).string() + ": " + *missing + ", which it needs, is missing (the run was " +
                               "stopped before it was written); using the one before it");
            continue;
        }
        if (h.sceneHash != hash)
            throw std::runtime_error((dir / name).string() + " is a checkpoint of scene '" + h.sceneName + "' (hash " +
                                     hex(h.sceneHash) + "), not of this scene '" + sceneName + "' (hash " + hex(hash) +
                                     "): a changed scene, override or start file cannot resume it; run without "
                                     "--resume to start again, or choose another -o");
        if (h.build != build)
            throw std::runtime_error((dir / name).string() + " was written by " + h.build + "; this is " + build +
                                     ": run without --resume to start again");
        return loaded;
    }
    return std::nullopt;
}

}  // namespace grainreel::app
