#pragma once
/// Text inside SVG elements and attributes (Plot, HeatMap).

#include <string>

namespace grainreel::render {

/// s with XML's five special characters escaped.
inline std::string escapeXml(const std::string& s) {
    std::string out;
    out.reserve(s.size());
    for (char c : s) {
        switch (c) {
        case '&': out += "&amp;"; break;
        case '<': out += "&lt;"; break;
        case '>': out += "&gt;"; break;
        case '"': out += "&quot;"; break;
        case '\'': out += "&apos;"; break;
        default: out += c;
        }
    }
    return out;
}

}  // namespace grainreel::render
