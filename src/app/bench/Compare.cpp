#include "app/bench/Compare.hpp"

#include "render/ImageCompare.hpp"
#include "render/Png.hpp"

#include <cstdio>
#include <exception>

namespace grainreel::app {

int compareCommand(const std::string& a, const std::string& b, int maxDiff, double meanDiff,
                   const std::string& diffPath) {
    constexpr int kWithin = 0, kOutside = 1, kError = 2;
    try {
        const render::Image first = render::readPng(a);
        const render::Image second = render::readPng(b);
        const render::ImageDifference d = render::compareImages(first, second);
        if (!d.sameSize) {
            std::printf("%s (%dx%d) and %s (%dx%d) differ in size\n", a.c_str(), first.width, first.height, b.c_str(),
                        second.width, second.height);
            return kOutside;
        }
        std::printf("max diff %d (allowed %d), mean diff %.4f (allowed %.4f), %ld of %ld pixels differ\n", d.maxDiff,
                    maxDiff, d.meanDiff, meanDiff, d.differingPixels, long(first.width) * first.height);
        if (!diffPath.empty()) {
            render::writePng(diffPath, render::differenceImage(first, second));
            std::printf("difference picture: %s\n", diffPath.c_str());
        }
        return (d.maxDiff <= maxDiff && d.meanDiff <= meanDiff) ? kWithin : kOutside;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "grainreel compare: %s\n", e.what());
        return kError;
    }
}

}  // namespace grainreel::app
