#include "render/ColorMap.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace grainreel::render {

Rgba ColorMap::at(double t) const {
    if (stops.empty()) return {0, 0, 0, 255};
    if (stops.size() == 1) return stops.front();
    if (!(t >= 0.0)) t = 0.0;  // also NaN
    if (t > 1.0) t = 1.0;
    const std::size_t n = stops.size();
    if (stepped) {
        // n equal bins over [0, 1]; t = 1 falls in the last.
        const auto bin = std::min(n - 1, std::size_t(t * double(n)));
        return stops[bin];
    }
    const double x = t * double(n - 1);
    const auto k = std::min(n - 2, std::size_t(x));
    const double f = x - double(k);
    const Rgba& a = stops[k];
    const Rgba& b = stops[k + 1];
    auto mix = [f](std::uint8_t p, std::uint8_t q) {
        return std::uint8_t(std::lround(double(p) + f * (double(q) - double(p))));
    };
    return {mix(a.r, b.r), mix(a.g, b.g), mix(a.b, b.b), mix(a.a, b.a)};
}

namespace {

constexpr Rgba hex(unsigned rgb) {
    return {std::uint8_t(rgb >> 16), std::uint8_t((rgb >> 8) & 0xFF), std::uint8_t(rgb & 0xFF), 255};
}

}  // namespace

const ColorMap& ColorMap::greyscale() {
    static const ColorMap map{"greyscale", {hex(0x000000), hex(0xFFFFFF)}};
    return map;
}

const ColorMap& ColorMap::twoTone() {
    // Two bins: black below 0.5, grey 0.6 (153) from 0.5 on.
    static const ColorMap map{"two-tone", {hex(0x000000), hex(0x999999)}, true};
    return map;
}

const ColorMap& ColorMap::viridis() {
    // matplotlib's viridis sampled at 10 evenly spaced points (van der Walt & Smith, 2015).
    static const ColorMap map{"viridis",
                              {hex(0x440154), hex(0x482878), hex(0x3E4A89), hex(0x31688E), hex(0x26828E), hex(0x1F9E89),
                               hex(0x35B779), hex(0x6DCD59), hex(0xB4DE2C), hex(0xFDE725)}};
    return map;
}

const ColorMap& ColorMap::diverging() {
    // Moreland's cool-warm (2009), his 33-entry table sampled every 1/8.
    static const ColorMap map{"diverging",
                              {{59, 76, 192, 255},
                               {98, 130, 234, 255},
                               {141, 176, 254, 255},
                               {184, 208, 249, 255},
                               {221, 221, 221, 255},
                               {245, 196, 173, 255},
                               {244, 154, 123, 255},
                               {222, 96, 77, 255},
                               {180, 4, 38, 255}}};
    return map;
}

const ColorMap& ColorMap::byName(const std::string& name) {
    for (const ColorMap* map : {&greyscale(), &twoTone(), &viridis(), &diverging()})
        if (map->name == name) return *map;
    throw std::invalid_argument("unknown colour map '" + name +
                                "' (expected greyscale, two-tone, viridis or diverging)");
}

}  // namespace grainreel::render
