#pragma once
/// `grainreel compare A.png B.png`: the golden-image comparison, for other projects' CI.

#include <string>

namespace grainreel::app {

/// Prints the metric; returns 0 within tolerance, 1 outside it, 2 on error (unreadable file).
int compareCommand(const std::string& a, const std::string& b, int maxDiff, double meanDiff,
                   const std::string& diffPath);

}  // namespace grainreel::app
