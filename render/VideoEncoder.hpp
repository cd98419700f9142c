#pragma once
/// Movies through FFmpeg's libraries in-process (no ffmpeg subprocess): H.264 in MP4, yuv420p,
/// BT.709 tagged; odd sizes are padded to even. Falls back to another encoder the build has
/// when libx264 is missing. Frames are streamed: memory stays bounded whatever the length.
/// The file is written under a temporary name and renamed by finish(); a failed or abandoned
/// encoder (destroyed without finish) leaves no movie behind.

#include "render/Image.hpp"
#include "render/VideoDecoder.hpp"  // VideoInfo, probeVideo: reading movies back

#include <memory>
#include <string>
#include <vector>

namespace grainreel::render {

struct VideoOptions {
    int fps = 25;
    int crf = 20;                     ///< x264 constant rate factor, 0-51 (lower = better)
    std::string preset = "veryfast";  ///< x264 preset
};

class VideoEncoder {
public:
    /// Opens the output for width x height frames. Throws std::runtime_error naming the file.
    /// An odd width or height is padded to even by repeating the last column / row, so the
    /// movie is (width rounded up to even) x (height rounded up to even).
    VideoEncoder(const std::string& path, int width, int height, const VideoOptions& options = {});
    ~VideoEncoder();
    VideoEncoder(const VideoEncoder&) = delete;
    VideoEncoder& operator=(const VideoEncoder&) = delete;

    /// Adds one frame (same size as given to the constructor).
    void addFrame(const Image& frame);
    /// Flushes the encoder, writes the trailer and renames the file into place.
    void finish();

    std::string codecName() const;  ///< e.g. "libx264"
    long framesWritten() const;

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

/// Joins movies that VideoEncoder wrote with the same size and options into one at path, in
/// order, by copying their packets (nothing is encoded again: each part starts with a key frame
/// and the parts' timestamps follow on). Written under a temporary name and renamed into place.
/// Throws std::runtime_error naming the part that cannot be read or does not match the first.
void concatenateMovies(const std::vector<std::string>& parts, const std::string& path);

}  // namespace grainreel::render
