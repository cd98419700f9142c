#pragma once
/// GRAINREEL_CHECK(condition, message): an internal invariant, a bug of ours when it fails (not
/// bad input, which gets an error naming the file and key). Checked in debug and sanitizer
/// builds (CMake defines GRAINREEL_CHECKS there), where a failure prints the condition, the
/// message and the place and aborts; compiled out of release builds, where the engine's speed is
/// measured. The condition must have no side effects.

#include <cstdio>
#include <cstdlib>

namespace grainreel {

[[noreturn]] inline void checkFailed(const char* condition, const char* message, const char* file, int line) {
    std::fprintf(stderr, "%s:%d: internal check failed: %s (%s)\n", file, line, condition, message);
    std::abort();
}

}  // namespace grainreel

#if defined(GRAINREEL_CHECKS)
#define GRAINREEL_CHECK(condition, message)                                                                            \
    ((condition) ? static_cast<void>(0) : ::grainreel::checkFailed(#condition, message, __FILE__, __LINE__))
#else
#define GRAINREEL_CHECK(condition, message) static_cast<void>(sizeof(static_cast<bool>(condition)))
#endif
