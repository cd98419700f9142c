#pragma once
/// Numbers in the CSV outputs: the shortest text that reads back as the same double
/// (std::to_chars guarantees the round trip), so a time k x 0.001 is written 0.06, not
/// 0.060000000000000005.

#include <charconv>
#include <ostream>

namespace grainreel::observe {

inline void writeNumber(std::ostream& out, double x) {
    char buf[32];  // the shortest form of any double takes at most 24 characters
    const auto result = std::to_chars(buf, buf + sizeof buf, x);
    out.write(buf, result.ptr - buf);
}

}  // namespace grainreel::observe
