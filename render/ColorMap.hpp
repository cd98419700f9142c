#pragma once
/// Colour maps as data: piecewise-linear through listed stops (or stepped), sampled on [0, 1].

#include "render/Image.hpp"

#include <string>
#include <vector>

namespace grainreel::render {

struct ColorMap {
    std::string name;
    std::vector<Rgba> stops;  ///< evenly spaced on [0, 1]
    bool stepped = false;     ///< true: n equal bins, one colour each (no interpolation)

    /// Colour at t, clamped to [0, 1] (NaN gives the colour at 0); channels rounded to nearest.
    Rgba at(double t) const;

    static const ColorMap& greyscale();  ///< black (0) to white (1)
    static const ColorMap& twoTone();    ///< t < 0.5: black; else grey (the paper's Fig. 7a)
    static const ColorMap& viridis();    ///< perceptually uniform sequential (matplotlib's viridis)
    static const ColorMap& diverging();  ///< blue (0) - white (0.5) - red (1), Moreland's cool-warm
    /// Throws std::invalid_argument listing the names for an unknown one.
    static const ColorMap& byName(const std::string& name);
};

}  // namespace grainreel::render
