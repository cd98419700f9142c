#pragma once
/// Helpers shared by the video encoder and decoder (private to render/): libav's logging kept
/// quiet, error codes as text, and failures as exceptions naming the file.

extern "C" {
#include <libavutil/avutil.h>
#include <libavutil/error.h>
}

#include <mutex>
#include <stdexcept>
#include <string>

namespace grainreel::render::libav {

/// The first encoder, decoder or probe sets AV_LOG_ERROR, so libav and x264 stay quiet.
inline void quietOnce() {
    static std::once_flag once;
    std::call_once(once, [] { av_log_set_level(AV_LOG_ERROR); });
}

inline std::string errorText(int code) {
    char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
    if (av_strerror(code, buf, sizeof buf) < 0) return "libav error " + std::to_string(code);
    return buf;
}

[[noreturn]] inline void fail(const std::string& path, const std::string& what, int code) {
    throw std::runtime_error("video '" + path + "': " + what + ": " + errorText(code));
}

}  // namespace grainreel::render::libav
