#pragma once
/// UTF-8 decoding shared by the renderer's text and the plot layout, so both see the same code
/// points (malformed sequences become U+FFFD in both).

#include <string>

namespace grainreel::render {

/// Code points of a UTF-8 string; malformed or truncated sequences, overlong forms and
/// surrogates give U+FFFD.
std::u32string decodeUtf8(const std::string& text);

}  // namespace grainreel::render
