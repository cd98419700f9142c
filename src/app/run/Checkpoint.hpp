#pragma once
/// Checkpoint files (docs/checkpoints.md): `checkpoint-NNNNNN.ckpt` in a run's output folder.
/// A header names the format, the scene (its name and the hash of its resolved text and start
/// file) and the build; then comes the run's state, and a checksum over both, so that a
/// truncated or damaged file is recognised and the one before it used.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <ostream>
#include <optional>
#include <stdexcept>
#include <streambuf>
#include <string>
#include <vector>

#include "sim/BinaryState.hpp"

namespace grainreel::app {

/// The layout of the state a checkpoint holds; a checkpoint of another is refused.
inline constexpr std::uint32_t kCheckpointFormat = 2;

struct CheckpointHeader {
    std::uint32_t format = kCheckpointFormat;
    std::string build;  ///< buildIdentity() of the program that wrote it
    std::string sceneName;
    std::uint64_t sceneHash = 0;  ///< sceneHash() of the run
    std::uint64_t sequence = 0;   ///< 1, 2, ... within the run, resumed runs included
    double simTime = 0.0;         ///< s
    /// Files of the folder it needs (movie parts): one missing makes it unusable (a run killed
    /// before its render thread put them in place).
    std::vector<std::string> needs;
};

/// FNV-1a 64 of the resolved scene's text and of the start file's bytes (a start file changed
/// under the same path is another scene). Throws std::runtime_error if the start file cannot
/// be read.
std::uint64_t sceneHash(const std::string& resolvedScene, const std::string& startFile);
/// The grainreel version and the engine's state layout.
std::string buildIdentity();
std::string checkpointName(std::uint64_t sequence);

/// Writes a checkpoint file as it goes: the header at once, then whatever is written to
/// state(), then, at finish(), the state's length and the checksum of everything before it.
/// Nothing is held in memory beyond a buffer of a megabyte (an N = 10^6 engine is 150 MB).
class CheckpointStream {
public:
    CheckpointStream(std::ostream& file, const CheckpointHeader& header);
    ~CheckpointStream();
    CheckpointStream(const CheckpointStream&) = delete;
    CheckpointStream& operator=(const CheckpointStream&) = delete;

    sim::StateWriter& state() { return m_writer; }
    /// Writes the trailer and flushes to the file; returns the file's size in bytes.
    std::uint64_t finish();

private:
    class ChecksumBuf;
    std::unique_ptr<ChecksumBuf> m_buffer;
    std::unique_ptr<std::ostream> m_stream;
    sim::StateWriter m_writer;
    std::uint64_t m_stateStart = 0;
};

/// The file's bytes: header, state, checksum (CheckpointStream, in memory).
std::string packCheckpoint(const CheckpointHeader& header, const std::string& state);

/// A whole checkpoint of another format: refused, not passed over.
struct ForeignCheckpoint : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// An input stream over a loaded state, without copying it.
class StateView : public std::streambuf {
public:
    explicit StateView(std::string& bytes) { setg(bytes.data(), bytes.data(), bytes.data() + bytes.size()); }
};

struct LoadedCheckpoint {
    CheckpointHeader header;
    std::string state;
    std::filesystem::path file;
};

/// The newest checkpoint in dir that reads back whole and belongs to this scene and build.
/// Truncated or damaged ones are skipped with one warning line each. A whole checkpoint of
/// another scene or build throws std::runtime_error naming both. None at all: nullopt.
std::optional<LoadedCheckpoint> newestCheckpoint(const std::filesystem::path& dir, std::uint64_t sceneHash,
                                                 const std::string& sceneName, std::vector<std::string>& warnings);

/// The checkpoints in dir, oldest first, by their sequence numbers.
std::vector<std::pair<std::uint64_t, std::string>> checkpointFiles(const std::filesystem::path& dir);

}  // namespace grainreel::app
