// Plot axes: limits and 1-2-5 or decade ticks with their labels (Plot.hpp, linearTicks, logTicks).

#include "render/Plot.hpp"
#include "render/PlotDetail.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace grainreel::render {
namespace {

const char* const kMinus = "\xE2\x88\x92";  // U+2212

/// Replaces a leading '-' by U+2212 and writes "-0.00" as "0.00".
std::string withMinusSign(std::string s) {
    if (s.empty() || s[0] != '-') return s;
    if (s.find_first_of("123456789") == std::string::npos) return s.substr(1);
    return kMinus + s.substr(1);
}

std::string fixed(double value, int decimals) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.*f", std::clamp(decimals, 0, 17), value);
    return withMinusSign(buffer);
}

/// Decimals that show a multiple of step exactly (step a 1-2-5 x 10^k).
int decimalsFor(double step) { return std::max(0, -int(std::floor(std::log10(step) + 1e-9))); }

std::string superscript(int n) {
    static const char* const digits[] = {"\xE2\x81\xB0", "\xC2\xB9",     "\xC2\xB2",     "\xC2\xB3",
                                         "\xE2\x81\xB4", "\xE2\x81\xB5", "\xE2\x81\xB6", "\xE2\x81\xB7",
                                         "\xE2\x81\xB8", "\xE2\x81\xB9"};
    std::string out = n < 0 ? "\xE2\x81\xBB" : "";  // U+207B superscript minus
    const std::string decimal = std::to_string(n < 0 ? -static_cast<long long>(n) : n);
    for (char c : decimal) out += digits[c - '0'];
    return out;
}

std::vector<std::string> linearLabels(const std::vector<double>& ticks, double step) {
    double largest = 0.0;
    for (double v : ticks) largest = std::max(largest, std::abs(v));
    const int decimals = decimalsFor(step);
    std::vector<std::string> labels;
    if (decimals <= 4 && largest < 1e5) {
        for (double v : ticks) labels.push_back(fixed(v, decimals));
        return labels;
    }
    // m×10ⁿ with n from the largest tick; the mantissa shows multiples of step / 10^n.
    const int n = int(std::floor(std::log10(largest) + 1e-9));
    const double scale = std::pow(10.0, n);
    const int mantissaDecimals = decimalsFor(step / scale);
    for (double v : ticks)
        labels.push_back(v == 0.0 ? std::string("0")
                                  : fixed(v / scale, mantissaDecimals) + "\xC3\x97" + "10" + superscript(n));
    return labels;
}

bool validLimit(const std::optional<double>& v) { return !v || std::isfinite(*v); }

}  // namespace

/// A number on a log axis that is not a decade: "%g" with the minus sign.
std::string plotdetail::plainNumber(double v) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.6g", v);
    return withMinusSign(buffer);
}

using plotdetail::plainNumber;

double niceStep(double rough) {
    if (!(rough > 0.0) || !std::isfinite(rough)) return 1.0;
    const double e = std::floor(std::log10(rough));
    const double p = std::pow(10.0, e);
    const double f = rough / p;
    const double m = f <= 1.0 + 1e-9 ? 1.0 : f <= 2.0 + 1e-9 ? 2.0 : f <= 5.0 + 1e-9 ? 5.0 : 10.0;
    // Divide by the inverse power for negative exponents: 2 / 100 is 0.02 exactly rounded.
    return e < 0 ? m / std::pow(10.0, -e) : m * p;
}

std::string powerOfTenLabel(int exponent) { return "10" + superscript(exponent); }

AxisTicks linearTicks(double dataMin, double dataMax, std::optional<double> min, std::optional<double> max,
                      int maxIntervals) {
    if (!validLimit(min) || !validLimit(max)) throw std::invalid_argument("plot: axis limits must be finite");
    if (min && max && !(*min < *max))
        throw std::invalid_argument("plot: axis minimum " + plainNumber(*min) + " is not below the maximum " +
                                    plainNumber(*max));
    const int intervals = std::max(1, maxIntervals);
    const bool haveData = std::isfinite(dataMin) && std::isfinite(dataMax) && dataMin <= dataMax;
    double lo, hi;
    if (min && max) {
        lo = *min, hi = *max;
    } else if (min) {
        lo = *min;
        hi = haveData && dataMax > lo ? dataMax : lo + (lo != 0.0 ? std::abs(lo) : 1.0);
    } else if (max) {
        hi = *max;
        lo = haveData && dataMin < hi ? dataMin : hi - (hi != 0.0 ? std::abs(hi) : 1.0);
    } else if (!haveData) {
        lo = 0.0, hi = 1.0;
    } else {
        lo = dataMin, hi = dataMax;
        if (lo == hi) {
            const double half = lo != 0.0 ? 0.1 * std::abs(lo) : 1.0;
            lo -= half, hi += half;
        }
    }
    if (!std::isfinite(hi - lo) || !(hi > lo))
        throw std::invalid_argument("plot: axis range " + plainNumber(lo) + " .. " + plainNumber(hi) +
                                    " cannot be divided into ticks");
    // The smallest 1-2-5 step that gives at most `intervals` steps between the outer ticks.
    double step = niceStep((hi - lo) / (2.5 * intervals));
    double k0 = 0.0, k1 = 0.0;
    for (int attempt = 0; attempt < 64; ++attempt, step = niceStep(step * 1.5)) {
        // Unset ends are rounded out to a multiple of the step (a tolerance keeps 0.1 at 0.1).
        k0 = min ? std::ceil(lo / step - 1e-9) : std::floor(lo / step + 1e-9);
        k1 = max ? std::floor(hi / step + 1e-9) : std::ceil(hi / step - 1e-9);
        if (k1 - k0 <= intervals) break;
    }
    if (!(k1 - k0 <= intervals))  // a range too narrow for its magnitude (1e9 .. 1e9 + 1e-9)
        throw std::invalid_argument("plot: axis range " + plainNumber(lo) + " .. " + plainNumber(hi) +
                                    " cannot be divided into ticks");
    AxisTicks t;
    t.min = min ? lo : k0 * step;
    t.max = max ? hi : k1 * step;
    t.log = false;
    for (double k = k0; k <= k1; k += 1.0) t.major.push_back(k == 0.0 ? 0.0 : k * step);
    t.labels = linearLabels(t.major, step);
    return t;
}

AxisTicks logTicks(double dataMin, double dataMax, std::optional<double> min, std::optional<double> max, int maxDecades,
                   bool minorTicks) {
    if (!validLimit(min) || !validLimit(max)) throw std::invalid_argument("plot: axis limits must be finite");
    if ((min && !(*min > 0.0)) || (max && !(*max > 0.0)))
        throw std::invalid_argument("plot: a log axis needs positive limits, not " +
                                    plainNumber(min && !(*min > 0.0) ? *min : *max));
    if (min && max && !(*min < *max))
        throw std::invalid_argument("plot: axis minimum " + plainNumber(*min) + " is not below the maximum " +
                                    plainNumber(*max));
    maxDecades = std::max(1, maxDecades);
    const bool haveData = std::isfinite(dataMin) && std::isfinite(dataMax) && dataMin > 0.0 && dataMin <= dataMax;
    double eLo = haveData ? std::floor(std::log10(dataMin) + 1e-9) : 0.0;
    double eHi = haveData ? std::ceil(std::log10(dataMax) - 1e-9) : 1.0;
    if (eHi <= eLo) eHi = eLo + 1.0;
    double lo = min ? *min : std::pow(10.0, eLo);
    double hi = max ? *max : std::pow(10.0, eHi);
    if (lo >= hi) {  // one limit set beyond the data
        if (min)
            hi = std::pow(10.0, std::floor(std::log10(lo) + 1e-9) + 1.0);
        else
            lo = std::pow(10.0, std::ceil(std::log10(hi) - 1e-9) - 1.0);
    }
    AxisTicks t;
    t.min = lo, t.max = hi, t.log = true;
    const double logLo = std::log10(lo), logHi = std::log10(hi);
    const int k0 = int(std::ceil(logLo - 1e-9)), k1 = int(std::floor(logHi + 1e-9));
    const auto inside = [&](double v) {
        const double l = std::log10(v);
        return l >= logLo - 1e-9 && l <= logHi + 1e-9;
    };
    if (k1 - k0 + 1 >= 2) {
        int stride = 1;
        for (int s : {1, 2, 3, 5, 10, 20, 50, 100}) {
            stride = s;
            if ((k1 - k0) / s + 1 <= maxDecades) break;
        }
        for (int k = k0; k <= k1; ++k) {
            if (k % stride == 0) {
                t.major.push_back(std::pow(10.0, k));
                t.labels.push_back(powerOfTenLabel(k));
            } else {
                t.minor.push_back(std::pow(10.0, k));
            }
        }
        if (minorTicks && stride == 1) {
            for (int k = k0 - 1; k <= k1; ++k)
                for (int m = 2; m <= 9; ++m) {
                    const double v = m * std::pow(10.0, k);
                    if (inside(v)) t.minor.push_back(v);
                }
        }
        std::sort(t.minor.begin(), t.minor.end());
        return t;
    }
    // Less than two decades inside: 1, 2, 5 x 10^k labelled, the other digits minor; then
    // every digit; then linear ticks.
    std::vector<double> all, nice;
    for (int k = int(std::floor(logLo)) - 1; k <= int(std::ceil(logHi)); ++k)
        for (int m = 1; m <= 9; ++m) {
            const double v = m * std::pow(10.0, k);
            if (!inside(v)) continue;
            all.push_back(v);
            if (m == 1 || m == 2 || m == 5) nice.push_back(v);
        }
    if (nice.size() >= 2) {
        t.major = nice;
        if (minorTicks)
            for (double v : all)
                if (std::find(nice.begin(), nice.end(), v) == nice.end()) t.minor.push_back(v);
    } else if (all.size() >= 2) {
        t.major = all;
    } else {
        t.major = linearTicks(lo, hi, lo, hi, 3).major;
        t.major.erase(std::remove_if(t.major.begin(), t.major.end(), [](double v) { return !(v > 0.0); }),
                      t.major.end());
    }
    for (double v : t.major) t.labels.push_back(plainNumber(v));
    return t;
}

}  // namespace grainreel::render
