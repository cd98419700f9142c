#pragma once
/// Reading movies back in-process through libavformat/libavcodec/libswscale: what a file holds
/// (probeVideo) and its frames as RGBA images (VideoDecoder), for tests and for measuring what an
/// encoder setting costs in picture quality (grainreel tradeoff).

#include "render/Image.hpp"

#include <memory>
#include <string>

namespace grainreel::render {

/// What a movie file holds, read back through libavformat.
struct VideoInfo {
    std::string codec;
    int width = 0, height = 0;
    long frames = 0;  ///< decoded frame count (probeVideo; 0 from VideoDecoder::info)
    double fps = 0.0;
    std::string pixelFormat;     ///< e.g. "yuv420p"
    std::string colorSpace;      ///< matrix, e.g. "bt709"
    std::string colorPrimaries;  ///< e.g. "bt709"
    std::string colorTransfer;   ///< e.g. "bt709"
    std::string colorRange;      ///< "tv" (limited) or "pc" (full)
};

/// Decodes every frame (without converting it) to count them. Throws std::runtime_error naming
/// the file.
VideoInfo probeVideo(const std::string& path);

/// Streams the frames of a movie's first video stream, one at a time (memory stays bounded for
/// any length). Each frame is converted to full-range 8-bit RGBA (alpha 255) with the matrix
/// and range the stream is tagged with (untagged: BT.709, limited range, as VideoEncoder writes),
/// chroma upsampled bilinearly with accurate rounding: the inverse of VideoEncoder's conversion
/// up to the chroma subsampling of yuv420p and 8-bit rounding.
class VideoDecoder {
public:
    /// Opens the file. Throws std::runtime_error naming it (missing, not a movie, no decoder).
    explicit VideoDecoder(const std::string& path);
    ~VideoDecoder();
    VideoDecoder(const VideoDecoder&) = delete;
    VideoDecoder& operator=(const VideoDecoder&) = delete;

    /// The stream's codec, size (the coded size: a padded odd size reads back even), fps and
    /// colour tags; frames is 0 (unknown until decoded).
    const VideoInfo& info() const;
    /// Decodes the next frame into `frame` (resized as needed). Returns false after the last.
    bool next(Image& frame);
    /// Decodes the next frame without converting it. Returns false after the last.
    bool skip();

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

}  // namespace grainreel::render
