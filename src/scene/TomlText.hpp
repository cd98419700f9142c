#pragma once
/// Values as TOML text and numbers as messages quote them: shared by the parser, the resolved
/// scene and the schema's documentation (scene/Schema.hpp), so that all three write a value alike.

#include <string>
#include <vector>

namespace grainreel::scene {

/// Shortest text that reads back as the same double (std::to_chars guarantees the round trip);
/// fixed notation for everyday magnitudes (0.0005 rather than 5e-04), scientific otherwise.
std::string formatReal(double value);
/// A double as a TOML float literal: formatReal, always with '.' or an exponent so that it reads
/// back as a float, not an integer.
std::string tomlReal(double value);
/// Computed quantities in messages: 6 significant digits are plenty to see what went wrong.
std::string formatShort(double value);
/// A string as a TOML basic string: "...", with backslash escapes.
std::string tomlString(const std::string& text);
const char* tomlBool(bool value);
/// TOML arrays: [0.001, 0.002], [1, 2], ["a", "b"].
std::string realList(const std::vector<double>& values);
std::string intList(const std::vector<int>& values);
std::string stringList(const std::vector<std::string>& values);

}  // namespace grainreel::scene
