#include "app/Checkpoint.hpp"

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

std::uint64_t fnv1a(std::string_view bytes, std::uint64_t hash = 0xcbf29ce484222325ull) {
    for (const unsigned char c : bytes) {
        hash ^= c;
        hash *= 0x100000001b3ull;  // the FNV-1a 64-bit prime
    }
    return hash;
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
    std::ifstream in(file, std::ios::binary);
    if (!in) throw std::runtime_error("cannot open it");
    std::ostringstream all;
    all << in.rdbuf();
    const std::string bytes = all.str();
    if (bytes.size() < kMagicBytes || bytes.compare(0, kMagicBytes, kMagic, kMagicBytes) != 0)
        throw std::runtime_error("not a grainreel checkpoint");
    // magic, header length, header, state length, state, checksum of everything before it
    if (bytes.size() < kMagicBytes + 8 + 8) throw std::runtime_error("truncated");
    const std::uint64_t checksum = [&] {
        std::uint64_t c;
        std::memcpy(&c, bytes.data() + bytes.size() - 8, 8);
        return c;
    }();
    if (fnv1a(std::string_view(bytes).substr(0, bytes.size() - 8)) != checksum)
        throw std::runtime_error("truncated or damaged (checksum mismatch)");
    std::istringstream body(bytes.substr(kMagicBytes, bytes.size() - kMagicBytes - 8));
    sim::StateReader reader(body);
    LoadedCheckpoint loaded;
    loaded.file = file;
    const std::string header = reader.getString("checkpoint header");
    std::istringstream headerStream(header);
    sim::StateReader h(headerStream);
    loaded.header.format = h.get<std::uint32_t>("format");
    if (loaded.header.format != kCheckpointFormat)
        throw std::runtime_error("checkpoint format " + std::to_string(loaded.header.format) + ", this build reads format " +
                                 std::to_string(kCheckpointFormat));
    loaded.header.build = h.getString("build");
    loaded.header.sceneName = h.getString("scene name");
    loaded.header.sceneHash = h.get<std::uint64_t>("scene hash");
    loaded.header.sequence = h.get<std::uint64_t>("sequence");
    loaded.header.simTime = h.get<double>("time");
    loaded.header.needs.resize(h.getLength("needed files", 8));
    for (std::string& name : loaded.header.needs) name = h.getString("needed file");
    loaded.state = reader.getString("checkpoint state");
    return loaded;
}

} // namespace

std::uint64_t sceneHash(const std::string& resolvedScene, const std::string& startFile) {
    std::uint64_t hash = fnv1a(resolvedScene);
    if (!startFile.empty()) {
        std::ifstream in(startFile, std::ios::binary);
        if (!in) throw std::runtime_error(startFile + ": cannot open start file");
        std::ostringstream bytes;
        bytes << in.rdbuf();
        hash = fnv1a(bytes.str(), hash ^ 0x5354415254ull);  // "START": the two parts never run together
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

std::string packCheckpoint(const CheckpointHeader& header, const std::string& state) {
    std::ostringstream bytes;
    bytes.write(kMagic, kMagicBytes);
    sim::StateWriter out(bytes);
    out.putString(headerBytes(header));
    out.putString(state);
    std::string all = bytes.str();
    const std::uint64_t checksum = fnv1a(all);
    all.append(reinterpret_cast<const char*>(&checksum), 8);
    return all;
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

} // namespace grainreel::app
