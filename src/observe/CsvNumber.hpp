#pragma once
/// Numbers in the CSV outputs: enough digits that every double reads back exactly.

#include <cstdio>
#include <ostream>

namespace grainreel::observe {

inline void writeNumber(std::ostream& out, double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", x);
    out << buf;
}

} // namespace grainreel::observe
