#include "scene/TomlText.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace grainreel::scene {

std::string formatReal(double value) {
    char buffer[400];  // fixed notation of 1e-5 .. 1e6 needs far less; scientific at most ~25
    double magnitude = std::fabs(value);
    bool fixed = value == 0.0 || (magnitude >= 1e-5 && magnitude < 1e6);
    auto result = fixed ? std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::fixed)
                        : std::to_chars(buffer, buffer + sizeof(buffer), value);
    return std::string(buffer, result.ptr);
}

std::string tomlReal(double value) {
    std::string text = formatReal(value);
    if (text.find_first_of(".eEn") == std::string::npos)  // 'n' covers inf and nan
        text += ".0";
    return text;
}

std::string formatShort(double value) {
    char buffer[64];
    std::snprintf(buffer, sizeof(buffer), "%.6g", value);
    return buffer;
}

std::string tomlString(const std::string& text) {
    std::string quoted = "\"";
    for (unsigned char c : text) {
        if (c == '"' || c == '\\') {
            quoted += '\\';
            quoted += static_cast<char>(c);
        } else if (c < 0x20 || c == 0x7f) {
            char escape[8];
            std::snprintf(escape, sizeof(escape), "\\u%04X", c);
            quoted += escape;
        } else {
            quoted += static_cast<char>(c);
        }
    }
    return quoted + "\"";
}

std::string realList(const std::vector<double>& values) {
    std::string text = "[";
    for (std::size_t i = 0; i < values.size(); ++i) text += (i ? ", " : "") + tomlReal(values[i]);
    return text + "]";
}

std::string intList(const std::vector<int>& values) {
    std::string text = "[";
    for (std::size_t i = 0; i < values.size(); ++i) text += (i ? ", " : "") + std::to_string(values[i]);
    return text + "]";
}

const char* tomlBool(bool value) { return value ? "true" : "false"; }

std::string stringList(const std::vector<std::string>& values) {
    std::string text = "[";
    for (std::size_t i = 0; i < values.size(); ++i) text += (i ? ", " : "") + tomlString(values[i]);
    return text + "]";
}

}  // namespace grainreel::scene
