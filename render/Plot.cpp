// Line plots: PlotSpec -> PlotLayout (pixels) -> Frame | SVG. See Plot.hpp.
//
// Text is measured with a table of DejaVu Sans advance widths (font units, 2048 per em, taken
// from DejaVuSans.ttf 2.37 with FreeType) rounded to whole pixels as the renderer's light
// hinting does, and the vertical metrics (ascender 1901, descender -483) rounded outwards as
// FreeType does: so the layout needs no font file and the SVG text sits on the renderer's
// baselines.

#include "render/Plot.hpp"
#include "render/Xml.hpp"
#include "render/Utf8.hpp"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

namespace grainreel::render {
namespace {

// ------------------------------------------------------------------------------- text

struct Advance {
    char32_t cp;
    std::uint16_t units;
};

// DejaVu Sans advance widths (font units, 2048 per em) of ASCII, Latin-1, Greek, super- and
// subscripts, punctuation and the mathematical operators U+2200-2265; sorted by code point.
constexpr Advance kAdvances[] = {
    {0x0020, 651},  {0x0021, 821},  {0x0022, 942},  {0x0023, 1716}, {0x0024, 1303}, {0x0025, 1946}, {0x0026, 1597},
    {0x0027, 563},  {0x0028, 799},  {0x0029, 799},  {0x002A, 1024}, {0x002B, 1716}, {0x002C, 651},  {0x002D, 739},
    {0x002E, 651},  {0x002F, 690},  {0x0030, 1303}, {0x0031, 1303}, {0x0032, 1303}, {0x0033, 1303}, {0x0034, 1303},
    {0x0035, 1303}, {0x0036, 1303}, {0x0037, 1303}, {0x0038, 1303}, {0x0039, 1303}, {0x003A, 690},  {0x003B, 690},
    {0x003C, 1716}, {0x003D, 1716}, {0x003E, 1716}, {0x003F, 1087}, {0x0040, 2048}, {0x0041, 1401}, {0x0042, 1405},
    {0x0043, 1430}, {0x0044, 1577}, {0x0045, 1294}, {0x0046, 1178}, {0x0047, 1587}, {0x0048, 1540}, {0x0049, 604},
    {0x004A, 604},  {0x004B, 1343}, {0x004C, 1141}, {0x004D, 1767}, {0x004E, 1532}, {0x004F, 1612}, {0x0050, 1235},
    {0x0051, 1612}, {0x0052, 1423}, {0x0053, 1300}, {0x0054, 1251}, {0x0055, 1499}, {0x0056, 1401}, {0x0057, 2025},
    {0x0058, 1403}, {0x0059, 1251}, {0x005A, 1403}, {0x005B, 799},  {0x005C, 690},  {0x005D, 799},  {0x005E, 1716},
    {0x005F, 1024}, {0x0060, 1024}, {0x0061, 1255}, {0x0062, 1300}, {0x0063, 1126}, {0x0064, 1300}, {0x0065, 1260},
    {0x0066, 721},  {0x0067, 1300}, {0x0068, 1298}, {0x0069, 569},  {0x006A, 569},  {0x006B, 1186}, {0x006C, 569},
    {0x006D, 1995}, {0x006E, 1298}, {0x006F, 1253}, {0x0070, 1300}, {0x0071, 1300}, {0x0072, 842},  {0x0073, 1067},
    {0x0074, 803},  {0x0075, 1298}, {0x0076, 1212}, {0x0077, 1675}, {0x0078, 1212}, {0x0079, 1212}, {0x007A, 1075},
    {0x007B, 1303}, {0x007C, 690},  {0x007D, 1303}, {0x007E, 1716}, {0x00A0, 651},  {0x00A1, 821},  {0x00A2, 1303},
    {0x00A3, 1303}, {0x00A4, 1303}, {0x00A5, 1303}, {0x00A6, 690},  {0x00A7, 1024}, {0x00A8, 1024}, {0x00A9, 2048},
    {0x00AA, 965},  {0x00AB, 1253}, {0x00AC, 1716}, {0x00AD, 739},  {0x00AE, 2048}, {0x00AF, 1024}, {0x00B0, 1024},
    {0x00B1, 1716}, {0x00B2, 821},  {0x00B3, 821},  {0x00B4, 1024}, {0x00B5, 1303}, {0x00B6, 1303}, {0x00B7, 651},
    {0x00B8, 1024}, {0x00B9, 821},  {0x00BA, 965},  {0x00BB, 1253}, {0x00BC, 1985}, {0x00BD, 1985}, {0x00BE, 1985},
    {0x00BF, 1087}, {0x00C0, 1401}, {0x00C1, 1401}, {0x00C2, 1401}, {0x00C3, 1401}, {0x00C4, 1401}, {0x00C5, 1401},
    {0x00C6, 1995}, {0x00C7, 1430}, {0x00C8, 1294}, {0x00C9, 1294}, {0x00CA, 1294}, {0x00CB, 1294}, {0x00CC, 604},
    {0x00CD, 604},  {0x00CE, 604},  {0x00CF, 604},  {0x00D0, 1587}, {0x00D1, 1532}, {0x00D2, 1612}, {0x00D3, 1612},
    {0x00D4, 1612}, {0x00D5, 1612}, {0x00D6, 1612}, {0x00D7, 1716}, {0x00D8, 1612}, {0x00D9, 1499}, {0x00DA, 1499},
    {0x00DB, 1499}, {0x00DC, 1499}, {0x00DD, 1251}, {0x00DE, 1239}, {0x00DF, 1290}, {0x00E0, 1255}, {0x00E1, 1255},
    {0x00E2, 1255}, {0x00E3, 1255}, {0x00E4, 1255}, {0x00E5, 1255}, {0x00E6, 2011}, {0x00E7, 1126}, {0x00E8, 1260},
    {0x00E9, 1260}, {0x00EA, 1260}, {0x00EB, 1260}, {0x00EC, 569},  {0x00ED, 569},  {0x00EE, 569},  {0x00EF, 569},
    {0x00F0, 1253}, {0x00F1, 1298}, {0x00F2, 1253}, {0x00F3, 1253}, {0x00F4, 1253}, {0x00F5, 1253}, {0x00F6, 1253},
    {0x00F7, 1716}, {0x00F8, 1253}, {0x00F9, 1298}, {0x00FA, 1298}, {0x00FB, 1298}, {0x00FC, 1298}, {0x00FD, 1212},
    {0x00FE, 1300}, {0x00FF, 1212}, {0x0391, 1401}, {0x0392, 1405}, {0x0393, 1141}, {0x0394, 1401}, {0x0395, 1294},
    {0x0396, 1403}, {0x0397, 1540}, {0x0398, 1612}, {0x0399, 604},  {0x039A, 1343}, {0x039B, 1401}, {0x039C, 1767},
    {0x039D, 1532}, {0x039E, 1294}, {0x039F, 1612}, {0x03A0, 1540}, {0x03A1, 1235}, {0x03A3, 1294}, {0x03A4, 1251},
    {0x03A5, 1251}, {0x03A6, 1612}, {0x03A7, 1403}, {0x03A8, 1612}, {0x03A9, 1565}, {0x03B1, 1350}, {0x03B2, 1307},
    {0x03B3, 1212}, {0x03B4, 1253}, {0x03B5, 1107}, {0x03B6, 1114}, {0x03B7, 1298}, {0x03B8, 1253}, {0x03B9, 693},
    {0x03BA, 1207}, {0x03BB, 1212}, {0x03BC, 1303}, {0x03BD, 1144}, {0x03BE, 1142}, {0x03BF, 1253}, {0x03C0, 1233},
    {0x03C1, 1300}, {0x03C2, 1202}, {0x03C3, 1298}, {0x03C4, 1233}, {0x03C5, 1185}, {0x03C6, 1351}, {0x03C7, 1183},
    {0x03C8, 1351}, {0x03C9, 1715}, {0x2010, 739},  {0x2011, 739},  {0x2012, 1303}, {0x2013, 1024}, {0x2014, 2048},
    {0x2015, 2048}, {0x2016, 1024}, {0x2017, 1024}, {0x2018, 651},  {0x2019, 651},  {0x201A, 651},  {0x201B, 651},
    {0x201C, 1061}, {0x201D, 1061}, {0x201E, 1061}, {0x201F, 1061}, {0x2020, 1024}, {0x2021, 1024}, {0x2022, 1208},
    {0x2023, 1208}, {0x2024, 685},  {0x2025, 1367}, {0x2026, 2048}, {0x2027, 651},  {0x2032, 465},  {0x2033, 765},
    {0x2070, 821},  {0x2071, 366},  {0x2074, 821},  {0x2075, 821},  {0x2076, 821},  {0x2077, 821},  {0x2078, 821},
    {0x2079, 821},  {0x207A, 1081}, {0x207B, 1081}, {0x207C, 1081}, {0x207D, 503},  {0x207E, 503},  {0x207F, 816},
    {0x2080, 821},  {0x2081, 821},  {0x2082, 821},  {0x2083, 821},  {0x2084, 821},  {0x2085, 821},  {0x2086, 821},
    {0x2087, 821},  {0x2088, 821},  {0x2089, 821},  {0x208A, 1081}, {0x208B, 1081}, {0x208C, 1081}, {0x208D, 503},
    {0x208E, 503},  {0x2190, 1716}, {0x2191, 1716}, {0x2192, 1716}, {0x2193, 1716}, {0x2200, 1401}, {0x2201, 1303},
    {0x2202, 1059}, {0x2203, 1294}, {0x2204, 1294}, {0x2205, 1784}, {0x2206, 1370}, {0x2207, 1370}, {0x2208, 1784},
    {0x2209, 1784}, {0x220A, 1470}, {0x220B, 1784}, {0x220C, 1784}, {0x220D, 1470}, {0x220E, 1303}, {0x220F, 1550},
    {0x2210, 1550}, {0x2211, 1380}, {0x2212, 1716}, {0x2213, 1716}, {0x2214, 1716}, {0x2215, 690},  {0x2216, 1304},
    {0x2217, 1716}, {0x2218, 1282}, {0x2219, 1282}, {0x221A, 1305}, {0x221B, 1305}, {0x221C, 1305}, {0x221D, 1463},
    {0x221E, 1706}, {0x221F, 1716}, {0x2220, 1836}, {0x2221, 1836}, {0x2222, 1716}, {0x2223, 1024}, {0x2224, 1024},
    {0x2225, 1024}, {0x2226, 1024}, {0x2227, 1499}, {0x2228, 1499}, {0x2229, 1499}, {0x222A, 1499}, {0x222B, 1067},
    {0x222C, 1616}, {0x222D, 2165}, {0x222E, 1067}, {0x222F, 1616}, {0x2230, 2165}, {0x2231, 1067}, {0x2232, 1067},
    {0x2233, 1067}, {0x2234, 1303}, {0x2235, 1303}, {0x2236, 533},  {0x2237, 1303}, {0x2238, 1716}, {0x2239, 1716},
    {0x223A, 1716}, {0x223B, 1716}, {0x223C, 1716}, {0x223D, 1716}, {0x223E, 1716}, {0x223F, 1716}, {0x2240, 768},
    {0x2241, 1716}, {0x2242, 1716}, {0x2243, 1716}, {0x2244, 1716}, {0x2245, 1716}, {0x2246, 1716}, {0x2247, 1716},
    {0x2248, 1716}, {0x2249, 1716}, {0x224A, 1716}, {0x224B, 1716}, {0x224C, 1716}, {0x224D, 1716}, {0x224E, 1716},
    {0x224F, 1716}, {0x2250, 1716}, {0x2251, 1716}, {0x2252, 1718}, {0x2253, 1718}, {0x2254, 2048}, {0x2255, 2048},
    {0x2256, 1716}, {0x2257, 1716}, {0x2258, 1716}, {0x2259, 1716}, {0x225A, 1716}, {0x225B, 1716}, {0x225C, 1716},
    {0x225D, 1716}, {0x225E, 1716}, {0x225F, 1716}, {0x2260, 1716}, {0x2261, 1716}, {0x2262, 1716}, {0x2263, 1716},
    {0x2264, 1716}, {0x2265, 1716},
};

constexpr bool sortedAdvances() {
    for (std::size_t k = 1; k < std::size(kAdvances); ++k)
        if (kAdvances[k - 1].cp >= kAdvances[k].cp) return false;
    return true;
}
static_assert(sortedAdvances(), "kAdvances must be sorted by code point (binary search)");

constexpr int kUnitsPerEm = 2048;
constexpr int kAscenderUnits = 1901;
constexpr int kDescenderUnits = 483;  // below the baseline
constexpr int kMissingGlyphUnits = 1229;

/// The renderer's pixel size for a label size (GlyphAtlas::pixelSize).
int pixelSize(double size) {
    if (!std::isfinite(size)) return 14;
    return int(std::clamp(std::lround(size), 1L, 1024L));
}
/// FreeType's scaled, hinted size metrics: the ascender rounded up, the descender down.
int ascenderPx(int px) { return (kAscenderUnits * px + kUnitsPerEm - 1) / kUnitsPerEm; }
int descenderPx(int px) { return (kDescenderUnits * px + kUnitsPerEm - 1) / kUnitsPerEm; }
/// Height of a one-line label's box (what the anchors refer to).
double textHeight(int px) { return ascenderPx(px) + descenderPx(px); }

int advanceUnits(char32_t cp) {
    const auto* end = std::end(kAdvances);
    const auto* it =
        std::lower_bound(std::begin(kAdvances), end, cp, [](const Advance& a, char32_t c) { return a.cp < c; });
    return it != end && it->cp == cp ? it->units : kMissingGlyphUnits;
}

void appendUtf8(std::string& out, char32_t cp) {
    if (cp < 0x80) {
        out += char(cp);
    } else if (cp < 0x800) {
        out += char(0xC0 | (cp >> 6));
        out += char(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
        out += char(0xE0 | (cp >> 12));
        out += char(0x80 | ((cp >> 6) & 0x3F));
        out += char(0x80 | (cp & 0x3F));
    } else {
        out += char(0xF0 | (cp >> 18));
        out += char(0x80 | ((cp >> 12) & 0x3F));
        out += char(0x80 | ((cp >> 6) & 0x3F));
        out += char(0x80 | (cp & 0x3F));
    }
}

/// One line of text both pictures can hold: valid UTF-8, control characters (newlines too)
/// and the XML-forbidden U+FFFE, U+FFFF as spaces / U+FFFD.
std::string sanitizeText(const std::string& text) {
    std::string out;
    out.reserve(text.size());
    for (char32_t cp : decodeUtf8(text)) {
        if (cp < 0x20 || cp == 0x7F)
            cp = U' ';
        else if (cp == 0xFFFE || cp == 0xFFFF)
            cp = 0xFFFD;
        appendUtf8(out, cp);
    }
    return out;
}

// ------------------------------------------------------------------------------ ticks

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

/// A number on a log axis that is not a decade: "%g" with the minus sign.
std::string plainNumber(double v) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.6g", v);
    return withMinusSign(buffer);
}

bool validLimit(const std::optional<double>& v) { return !v || std::isfinite(*v); }

}  // namespace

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

namespace {

/// Width of plain text (no markup) at a whole pixel size.
double plainWidth(const std::string& text, int px) {
    long width = 0;
    for (char32_t cp : decodeUtf8(text)) width += (long(advanceUnits(cp)) * px + kUnitsPerEm / 2) / kUnitsPerEm;
    return double(width);
}

}  // namespace

std::vector<TextRun> textRuns(const std::string& text) {
    std::vector<TextRun> runs;
    const auto add = [&runs](std::string piece, int script) {
        if (piece.empty()) return;
        if (!runs.empty() && runs.back().script == script)
            runs.back().text += piece;
        else
            runs.push_back({std::move(piece), script});
    };
    std::string plain;
    for (std::size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        const std::size_t close = (c == '_' || c == '^') && i + 1 < text.size() && text[i + 1] == '{'
                                      ? text.find('}', i + 2)
                                      : std::string::npos;
        if (close == std::string::npos) {
            plain += c;
            continue;
        }
        add(std::move(plain), 0);
        plain.clear();
        add(text.substr(i + 2, close - i - 2), c == '_' ? -1 : 1);
        i = close;
    }
    add(std::move(plain), 0);
    return runs;
}

int scriptPixelSize(int px) { return std::max(1, int(std::lround(0.7 * px))); }

int scriptShiftPixels(int px, int script) {
    // Down a fifth of an em for a subscript, up two fifths for a superscript (TeX's are close).
    return script < 0 ? int(std::lround(0.2 * px)) : script > 0 ? -int(std::lround(0.4 * px)) : 0;
}

double textWidth(const std::string& text, double size) {
    const int px = pixelSize(size);
    double width = 0.0;
    for (const TextRun& run : textRuns(text)) width += plainWidth(run.text, run.script ? scriptPixelSize(px) : px);
    return width;
}

std::vector<double> dashPattern(Dash dash, double width) {
    const double w = std::max(width, 1.0);
    const double dashOn = std::max(3.5 * w, 5.0);
    switch (dash) {
    case Dash::Solid: return {};
    case Dash::Dashed: return {dashOn, std::max(2.0 * w, 3.0) + w};
    case Dash::Dotted: return {0.0, std::max(1.4 * w, 2.2) + w};
    case Dash::DashDot: {
        const double gap = std::max(1.6 * w, 2.5) + w;
        return {dashOn, gap, 0.0, gap};
    }
    }
    return {};
}

namespace {

// ----------------------------------------------------------------------------- layout

bool finitePoint(Point p) { return std::isfinite(p.x) && std::isfinite(p.y); }

Point lerp(Point a, Point b, double t) { return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)}; }

/// The parameter interval [t0, t1] of a -> b inside the box (Liang-Barsky); false when none.
bool clipInterval(Point a, Point b, const PixelBox& box, double& t0, double& t1) {
    t0 = 0.0, t1 = 1.0;
    const double dx = b.x - a.x, dy = b.y - a.y;
    const double p[4] = {-dx, dx, -dy, dy};
    const double q[4] = {a.x - box.left, box.right - a.x, a.y - box.top, box.bottom - a.y};
    for (int i = 0; i < 4; ++i) {
        if (p[i] == 0.0) {
            if (q[i] < 0.0) return false;
            continue;
        }
        const double r = q[i] / p[i];
        if (p[i] < 0.0) {
            if (r > t1) return false;
            t0 = std::max(t0, r);
        } else {
            if (r < t0) return false;
            t1 = std::min(t1, r);
        }
    }
    return t0 <= t1;
}

using Run = std::vector<Point>;

/// Cuts a polyline (non-finite points break it) to the parts inside `box` and outside every
/// hole: one run per unbroken visible part. An isolated point stays a one-point run.
std::vector<Run> clipPolyline(const std::vector<Point>& points, const PixelBox& box,
                              const std::vector<PixelBox>& holes) {
    std::vector<Run> runs;
    bool open = false;  // the last run ends at the previous vertex and may go on
    const auto piece = [&](Point a, Point b, bool fromVertex, bool toVertex) {
        if (!(open && fromVertex)) runs.push_back({a});
        runs.back().push_back(b);
        open = toVertex;
    };
    const auto inHole = [&](Point p) {
        return std::any_of(holes.begin(), holes.end(), [&](const PixelBox& h) { return h.contains(p); });
    };
    const std::size_t n = points.size();
    for (std::size_t i = 0; i < n; ++i) {
        const Point a = points[i];
        if (!finitePoint(a)) {
            open = false;
            continue;
        }
        const bool previous = i > 0 && finitePoint(points[i - 1]);
        const bool next = i + 1 < n && finitePoint(points[i + 1]);
        if (!previous && !next) {
            if (box.contains(a) && !inHole(a)) runs.push_back({a});
            open = false;
            continue;
        }
        if (!next) continue;
        const Point b = points[i + 1];
        double t0, t1;
        if (!clipInterval(a, b, box, t0, t1)) {
            open = false;
            continue;
        }
        // The parameter intervals outside the holes; zero-length parts of a real segment (a
        // corner touched) are dropped.
        const bool degenerate = a.x == b.x && a.y == b.y;
        std::vector<std::pair<double, double>> kept;
        if (degenerate) {
            if (!inHole(a)) kept.push_back({0.0, 1.0});
        } else {
            kept.push_back({t0, t1});
            for (const PixelBox& hole : holes) {
                double h0, h1;
                if (!clipInterval(a, b, hole, h0, h1) || !(h1 > h0)) continue;
                std::vector<std::pair<double, double>> rest;
                for (const auto& [u0, u1] : kept) {
                    if (h1 <= u0 || h0 >= u1) {
                        rest.push_back({u0, u1});
                        continue;
                    }
                    if (h0 > u0) rest.push_back({u0, h0});
                    if (h1 < u1) rest.push_back({h1, u1});
                }
                kept = std::move(rest);
            }
        }
        bool any = false;
        for (const auto& [u0, u1] : kept) {
            if (!degenerate && !(u1 > u0)) continue;
            piece(lerp(a, b, u0), lerp(a, b, u1), u0 == 0.0, u1 == 1.0);
            any = true;
        }
        if (!any) open = false;
    }
    return runs;
}

/// Points every 2 px along the visible runs: what a legend or a label would hide.
void sampleRuns(const std::vector<Run>& runs, std::vector<Point>& samples) {
    for (const Run& run : runs) {
        samples.push_back(run.front());
        for (std::size_t k = 1; k < run.size(); ++k) {
            const double length = std::hypot(run[k].x - run[k - 1].x, run[k].y - run[k - 1].y);
            const int n = int(std::ceil(length / 2.0));
            for (int j = 1; j <= n; ++j) samples.push_back(lerp(run[k - 1], run[k], double(j) / n));
        }
    }
}

std::size_t covered(const std::vector<Point>& samples, const PixelBox& b) {
    return std::size_t(std::count_if(samples.begin(), samples.end(), [&](Point p) { return b.contains(p); }));
}

PixelBox grown(const PixelBox& b, double by) { return {b.left - by, b.top - by, b.right + by, b.bottom + by}; }

struct DefaultStyle {
    Rgba colour;
    Dash dash;
};

/// Series without a colour or dash: the Okabe-Ito colours (Okabe & Ito 2008, told apart with
/// every common colour-vision deficiency; their yellow left out, too faint on white) and, so
/// that the plot also reads in black and white, solid, dashed, dotted and dash-dot.
DefaultStyle defaultStyle(std::size_t index) {
    static const Dash dashes[] = {Dash::Solid, Dash::Dashed, Dash::Dotted, Dash::DashDot};
    static const Rgba colours[] = {{0, 0, 0, 255},     {213, 94, 0, 255},    {0, 114, 178, 255}, {0, 158, 115, 255},
                                   {230, 159, 0, 255}, {204, 121, 167, 255}, {86, 180, 233, 255}};
    return {colours[index % std::size(colours)], dashes[index % 4]};
}

}  // namespace

Rgba defaultSeriesColour(std::size_t index) { return defaultStyle(index).colour; }

namespace {

struct LegendEntry {
    std::string label;
    Rgba colour;
    Dash dash;
    double width;
    bool marker;
    double markerRadius;
};

double markerRadius(double width) { return std::max(2.0, 1.3 * width); }

}  // namespace

/// Pixel box of a one-line text anchored at `at` (as the renderer places it).
PixelBox textBox(const std::string& text, Point at, int size, Anchor anchor) {
    const double w = textWidth(text, size), h = textHeight(size);
    double left = at.x, top = at.y;
    switch (anchor) {
    case Anchor::TopLeft: break;
    case Anchor::TopCentre: left -= 0.5 * w; break;
    case Anchor::TopRight: left -= w; break;
    case Anchor::CentreLeft: top -= 0.5 * h; break;
    case Anchor::Centre: left -= 0.5 * w, top -= 0.5 * h; break;
    case Anchor::CentreRight: left -= w, top -= 0.5 * h; break;
    case Anchor::BottomLeft: top -= h; break;
    case Anchor::BottomCentre: left -= 0.5 * w, top -= h; break;
    case Anchor::BottomRight: left -= w, top -= h; break;
    }
    return {left, top, left + w, top + h};
}

namespace {

/// Pixel centre of the pixel holding v: crisp 1 px lines.
double snap(double v) { return std::floor(v) + 0.5; }

void validate(const PlotSpec& spec) {
    if (spec.width < 64 || spec.width > 16384 || spec.height < 64 || spec.height > 16384)
        throw std::invalid_argument("plot: size " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                                    " outside 64..16384 pixels");
    for (std::size_t i = 0; i < spec.series.size(); ++i) {
        const PlotSeries& s = spec.series[i];
        if (s.x.size() != s.y.size())
            throw std::invalid_argument(
                "plot: series " + std::to_string(i) + (s.label.empty() ? std::string() : " '" + s.label + "'") +
                " has " + std::to_string(s.x.size()) + " x values but " + std::to_string(s.y.size()) + " y values");
        if (!(s.width > 0.0) || !std::isfinite(s.width))
            throw std::invalid_argument("plot: series " + std::to_string(i) + " has line width " +
                                        plainNumber(s.width));
    }
    if (!(spec.fontSize >= 0.0) || !std::isfinite(spec.fontSize))
        throw std::invalid_argument("plot: font size " + plainNumber(spec.fontSize));
}

}  // namespace

namespace {

/// The layout; with outsideLegend, the legend goes right of the axes box, which narrows for it.
PlotLayout layoutPlotWith(const PlotSpec& spec, bool outsideLegend) {
    PlotLayout out;
    out.width = spec.width;
    out.height = spec.height;
    out.dpi = spec.dpi;
    out.background = spec.background;
    const int W = spec.width, H = spec.height;

    const int fs =
        spec.fontSize > 0.0 ? pixelSize(spec.fontSize) : int(std::lround(std::clamp(8.0 + W / 80.0, 10.0, 20.0)));
    const int titleSize = int(std::lround(1.1 * fs));
    const int legendSize = std::max(6, int(std::lround(0.92 * fs)));
    const int lineLabelSize = std::max(6, int(std::lround(0.85 * fs)));
    const double pad = std::round(0.5 * fs);
    const double majorLength = std::round(0.45 * fs), minorLength = std::round(0.25 * fs);
    const Rgba black{0, 0, 0, 255};
    const std::string title = sanitizeText(spec.title), xLabel = sanitizeText(spec.xLabel),
                      yLabel = sanitizeText(spec.yLabel);

    // Data ranges of the points that can be drawn.
    double xLo = std::numeric_limits<double>::infinity(), xHi = -xLo, yLo = xLo, yHi = -xLo;
    for (const PlotSeries& s : spec.series)
        for (std::size_t k = 0; k < s.x.size(); ++k) {
            const double x = s.x[k], y = s.y[k];
            if (!std::isfinite(x) || !std::isfinite(y) || (spec.logY && !(y > 0.0))) continue;
            xLo = std::min(xLo, x), xHi = std::max(xHi, x);
            yLo = std::min(yLo, y), yHi = std::max(yHi, y);
        }

    // Vertical layout: title, the y label above the axes, the axes box, x tick labels, x label.
    double top = pad;
    const double titleTop = top;
    if (!title.empty()) top += textHeight(titleSize) + 0.35 * fs;
    const double yLabelBottom = top + textHeight(fs);
    if (!yLabel.empty())
        top = yLabelBottom + 0.7 * fs;
    else
        top += 0.6 * fs;  // half the top tick label
    double bottom = H - pad - textHeight(fs) - 0.3 * fs;
    if (!xLabel.empty()) bottom -= textHeight(fs) + 0.25 * fs;
    PixelBox& box = out.axes;
    box.top = snap(top);
    box.bottom = snap(bottom);
    const double boxHeight = box.bottom - box.top;
    if (boxHeight < 2.0 * fs) throw std::invalid_argument("plot: " + std::to_string(H) + " pixels are too short");

    // y axis (its labels fix the left margin).
    if (spec.logY) {
        out.y = logTicks(yLo, yHi, spec.yMin, spec.yMax, std::max(2, int(boxHeight / (1.8 * fs))));
        const double perDecade = boxHeight / (std::log10(out.y.max) - std::log10(out.y.min));
        if (perDecade < 1.5 * fs)  // minor ticks too dense
            out.y = logTicks(yLo, yHi, spec.yMin, spec.yMax, std::max(2, int(boxHeight / (1.8 * fs))), false);
    } else {
        out.y = linearTicks(yLo, yHi, spec.yMin, spec.yMax, std::clamp(int(boxHeight / (2.4 * fs)), 2, 10));
    }
    double yLabelsWidth = 0.0;
    for (const std::string& s : out.y.labels) yLabelsWidth = std::max(yLabelsWidth, textWidth(s, fs));
    box.left = snap(pad + yLabelsWidth + 0.4 * fs);

    // x axis: fewer intervals while the labels crowd; the right margin holds the last label
    // (and the legend, when it goes outside).
    box.right = snap(W - std::max(pad, 1.2 * fs));
    const double sampleLength = std::round(2.4 * fs);
    double outsideWidth = 0.0;
    if (outsideLegend) {
        double widest = 0.0;
        for (const PlotSeries& s : spec.series)
            if (!s.label.empty()) widest = std::max(widest, textWidth(sanitizeText(s.label), legendSize));
        for (const PlotSegmentLine& s : spec.segments)
            if (!s.label.empty()) widest = std::max(widest, textWidth(sanitizeText(s.label), legendSize));
        outsideWidth = sampleLength + 0.5 * fs + widest;
        box.right = snap(W - pad - outsideWidth - 0.8 * fs);
    }
    int xIntervals = std::clamp(int((box.right - box.left) / (3.5 * fs)), 2, 10);
    for (int attempt = 0; attempt < 8; ++attempt) {
        out.x = linearTicks(xLo, xHi, spec.xMin, spec.xMax, xIntervals);
        double widest = 0.0;
        for (const std::string& s : out.x.labels) widest = std::max(widest, textWidth(s, fs));
        if (!out.x.labels.empty()) {
            const double lastHalf = 0.5 * textWidth(out.x.labels.back(), fs);
            const double lastX =
                box.left + (out.x.major.back() - out.x.min) / (out.x.max - out.x.min) * (box.right - box.left);
            if (lastX + lastHalf > W - 2.0) box.right = snap(box.right - (lastX + lastHalf - (W - 2.0)));
        }
        const double spacing = (box.right - box.left) / std::max<std::size_t>(1, out.x.major.size() - 1);
        if (out.x.major.size() <= 2 || spacing >= widest + 1.0 * fs || xIntervals <= 1) break;
        --xIntervals;
    }
    if (box.right - box.left < 2.0 * fs)
        throw std::invalid_argument("plot: " + std::to_string(W) + " pixels are too narrow");

    const double xSpan = out.x.max - out.x.min;
    const double yBase = spec.logY ? std::log10(out.y.min) : out.y.min;
    const double ySpan = (spec.logY ? std::log10(out.y.max) : out.y.max) - yBase;
    const auto X = [&](double x) { return box.left + (x - out.x.min) / xSpan * (box.right - box.left); };
    const auto Y = [&](double y) {
        if (spec.logY) y = y > 0.0 ? std::log10(y) : std::numeric_limits<double>::quiet_NaN();
        return box.bottom - (y - yBase) / ySpan * (box.bottom - box.top);
    };
    const auto toPixel = [&](double x, double y) -> Point {
        if (!std::isfinite(x) || !std::isfinite(y)) return {std::numeric_limits<double>::quiet_NaN(), 0.0};
        return {X(x), Y(y)};
    };

    // Axes box (butt caps, ends extended by half the width to close the corners) and ticks.
    const double frameWidth = 1.0;
    const auto axesLine = [&](PlotStroke::Role role, Point a, Point b) {
        out.strokes.push_back({role, -1, {a, b}, frameWidth, black, Dash::Solid, LineCap::Butt});
    };
    const double e = 0.5 * frameWidth;
    axesLine(PlotStroke::Role::Axes, {box.left - e, box.bottom}, {box.right + e, box.bottom});
    axesLine(PlotStroke::Role::Axes, {box.left - e, box.top}, {box.right + e, box.top});
    axesLine(PlotStroke::Role::Axes, {box.left, box.top}, {box.left, box.bottom});
    axesLine(PlotStroke::Role::Axes, {box.right, box.top}, {box.right, box.bottom});
    const auto xTick = [&](double px, double length) {
        if (px < box.left + 1.0 || px > box.right - 1.0) return;  // on the frame itself
        axesLine(PlotStroke::Role::Tick, {px, box.bottom - e}, {px, box.bottom - e - length});
        axesLine(PlotStroke::Role::Tick, {px, box.top + e}, {px, box.top + e + length});
    };
    const auto yTick = [&](double py, double length) {
        if (py < box.top + 1.0 || py > box.bottom - 1.0) return;
        axesLine(PlotStroke::Role::Tick, {box.left + e, py}, {box.left + e + length, py});
        axesLine(PlotStroke::Role::Tick, {box.right - e, py}, {box.right - e - length, py});
    };
    const auto tickX = [&](double v) { return std::clamp(snap(X(v)), box.left, box.right); };
    const auto tickY = [&](double v) { return std::clamp(snap(Y(v)), box.top, box.bottom); };
    for (double v : out.x.major) xTick(tickX(v), majorLength);
    for (double v : out.x.minor) xTick(tickX(v), minorLength);
    for (double v : out.y.major) yTick(tickY(v), majorLength);
    for (double v : out.y.minor) yTick(tickY(v), minorLength);

    // Texts around the axes.
    const auto text = [&](PlotText::Role role, const std::string& s, Point at, int size, Anchor anchor) {
        if (!s.empty()) out.texts.push_back({role, s, at, size, anchor, black});
    };
    for (std::size_t k = 0; k < out.x.major.size(); ++k)
        text(PlotText::Role::XTick, out.x.labels[k], {tickX(out.x.major[k]), box.bottom + 0.3 * fs}, fs,
             Anchor::TopCentre);
    for (std::size_t k = 0; k < out.y.major.size(); ++k)
        text(PlotText::Role::YTick, out.y.labels[k], {box.left - 0.4 * fs, tickY(out.y.major[k])}, fs,
             Anchor::CentreRight);
    const double centreX = 0.5 * (box.left + box.right);
    text(PlotText::Role::Title, title, {centreX, titleTop}, titleSize, Anchor::TopCentre);
    text(PlotText::Role::YLabel, yLabel, {pad, yLabelBottom}, fs, Anchor::BottomLeft);
    text(PlotText::Role::XLabel, xLabel, {centreX, box.bottom + 0.3 * fs + textHeight(fs) + 0.25 * fs}, fs,
         Anchor::TopCentre);

    // Data geometry in pixels, before clipping: reference lines, segments, series.
    struct Path {
        PlotStroke::Role role;
        int index;
        std::vector<Point> points;
        double width;
        Rgba colour;
        Dash dash;
        bool markers = false;
    };
    std::vector<Path> paths;
    struct LineLabel {
        std::string text;
        Rgba colour;
        bool vertical;
        double at;  // the line's pixel x (vertical) or y
    };
    std::vector<LineLabel> lineLabels;
    for (std::size_t i = 0; i < spec.lines.size(); ++i) {
        const PlotLine& l = spec.lines[i];
        if (!std::isfinite(l.value) || !(l.width > 0.0)) continue;
        double position;
        if (l.vertical) {
            if (l.value < out.x.min || l.value > out.x.max) continue;
            position = snap(X(l.value));
            paths.push_back({PlotStroke::Role::Reference,
                             int(i),
                             {{position, box.top}, {position, box.bottom}},
                             l.width,
                             l.colour,
                             l.dash});
        } else {
            const double py = Y(l.value);
            if (!std::isfinite(py) || py < box.top - 1e-9 || py > box.bottom + 1e-9) continue;
            position = snap(py);
            paths.push_back({PlotStroke::Role::Reference,
                             int(i),
                             {{box.left, position}, {box.right, position}},
                             l.width,
                             l.colour,
                             l.dash});
        }
        const std::string label = sanitizeText(l.label);
        if (!label.empty()) lineLabels.push_back({label, l.colour, l.vertical, position});
    }
    std::vector<LegendEntry> legendSeries, legendSegments;
    for (std::size_t i = 0; i < spec.segments.size(); ++i) {
        const PlotSegmentLine& s = spec.segments[i];
        if (!(s.width > 0.0)) continue;
        Path p{PlotStroke::Role::Segment, int(i), {}, s.width, s.colour, s.dash};
        // Straight in data space: on a log axis, a curve of 64 pieces.
        const int pieces = spec.logY ? 64 : 1;
        for (int k = 0; k <= pieces; ++k) {
            const double t = double(k) / pieces;
            p.points.push_back(toPixel(s.x0 + t * (s.x1 - s.x0), s.y0 + t * (s.y1 - s.y0)));
        }
        paths.push_back(std::move(p));
        if (!s.label.empty()) legendSegments.push_back({sanitizeText(s.label), s.colour, s.dash, s.width, false, 0.0});
    }
    for (std::size_t i = 0; i < spec.series.size(); ++i) {
        const PlotSeries& s = spec.series[i];
        const DefaultStyle style = defaultStyle(i);
        Path p{PlotStroke::Role::Series,    int(i),   {}, s.width, s.colour.value_or(style.colour),
               s.dash.value_or(style.dash), s.markers};
        for (std::size_t k = 0; k < s.x.size(); ++k) p.points.push_back(toPixel(s.x[k], s.y[k]));
        if (!s.label.empty())
            legendSeries.push_back(
                {sanitizeText(s.label), p.colour, p.dash, p.width, s.markers, markerRadius(p.width)});
        paths.push_back(std::move(p));
    }

    // What labels and the legend would hide: samples along the visible data.
    std::vector<Point> samples;
    for (const Path& p : paths) sampleRuns(clipPolyline(p.points, box, {}), samples);
    // Labels and the legend are opaque: the data is cut away around them.
    std::vector<PixelBox> holes;
    const double clearance = std::round(0.2 * fs);

    // Legend: series, then segments; its corner is the one that hides least of the data.
    std::vector<LegendEntry> entries = legendSeries;
    entries.insert(entries.end(), legendSegments.begin(), legendSegments.end());
    const double rowHeight = std::round(1.3 * legendSize);
    const double legendPad = std::round(0.4 * fs);
    if (spec.legend && !entries.empty()) {
        double widest = 0.0;
        for (const LegendEntry& entry : entries) widest = std::max(widest, textWidth(entry.label, legendSize));
        const double w = sampleLength + 0.5 * fs + widest, h = rowHeight * double(entries.size());
        const double inset = majorLength + legendPad + 0.2 * fs;
        const auto at = [&](LegendPosition p) {
            const bool left = p == LegendPosition::TopLeft || p == LegendPosition::BottomLeft;
            const bool topSide = p == LegendPosition::TopLeft || p == LegendPosition::TopRight;
            const double x0 = std::round(left ? box.left + inset : box.right - inset - w);
            const double y0 = std::round(topSide ? box.top + inset : box.bottom - inset - h);
            return PixelBox{x0, y0, x0 + w, y0 + h};
        };
        LegendPosition where = spec.legendPosition;
        if (outsideLegend) {
            const double x0 = std::round(box.right + 0.8 * fs);
            out.legend = PixelBox{x0, box.top, x0 + w, box.top + h};
        } else if (where == LegendPosition::Auto) {
            std::size_t best = std::numeric_limits<std::size_t>::max();
            for (LegendPosition p : {LegendPosition::TopRight, LegendPosition::TopLeft, LegendPosition::BottomRight,
                                     LegendPosition::BottomLeft}) {
                const std::size_t n = covered(samples, grown(at(p), legendPad));
                if (n < best) best = n, where = p;
            }
        }
        if (!outsideLegend) out.legend = at(where);
        const PixelBox hole = grown(*out.legend, legendPad);
        holes.push_back(hole);
        // Data cut away behind the legend: a thin grey frame says it is covered, not missing.
        if (covered(samples, hole) > 0) {
            const PixelBox r{snap(hole.left), snap(hole.top), snap(hole.right), snap(hole.bottom)};
            const Rgba grey{150, 150, 150, 255};
            const auto side = [&](Point a, Point b) {
                out.strokes.push_back(
                    {PlotStroke::Role::LegendFrame, -1, {a, b}, 1.0, grey, Dash::Solid, LineCap::Butt});
            };
            side({r.left - 0.5, r.top}, {r.right + 0.5, r.top});
            side({r.left - 0.5, r.bottom}, {r.right + 0.5, r.bottom});
            side({r.left, r.top}, {r.left, r.bottom});
            side({r.right, r.top}, {r.right, r.bottom});
        }
    }

    // Reference line labels beside their line: the end and side that hide least of the data,
    // off the legend.
    for (const LineLabel& l : lineLabels) {
        const int size = lineLabelSize;
        const double gap = 0.3 * fs, inset = majorLength + 0.2 * fs;
        struct Candidate {
            Point at;
            Anchor anchor;
        };
        std::vector<Candidate> candidates;
        if (l.vertical) {
            candidates = {{{l.at + gap, box.top + inset}, Anchor::TopLeft},
                          {{l.at - gap, box.top + inset}, Anchor::TopRight},
                          {{l.at + gap, box.bottom - inset}, Anchor::BottomLeft},
                          {{l.at - gap, box.bottom - inset}, Anchor::BottomRight}};
        } else {
            candidates = {{{box.left + inset, l.at - 0.15 * fs}, Anchor::BottomLeft},
                          {{box.right - inset, l.at - 0.15 * fs}, Anchor::BottomRight},
                          {{box.left + inset, l.at + 0.15 * fs}, Anchor::TopLeft},
                          {{box.right - inset, l.at + 0.15 * fs}, Anchor::TopRight}};
        }
        std::size_t best = std::numeric_limits<std::size_t>::max();
        Candidate chosen = candidates.front();
        for (const Candidate& c : candidates) {
            const PixelBox b = textBox(l.text, c.at, size, c.anchor);
            if (!box.holds(b, 1.0)) continue;  // does not fit inside the axes
            // Never over the legend or another label: a candidate there counts as all data hidden.
            const PixelBox g = grown(b, clearance);
            const bool blocked =
                std::any_of(holes.begin(), holes.end(), [&](const PixelBox& h) { return g.intersects(h); });
            const std::size_t n = covered(samples, g) + (blocked ? samples.size() + 1 : 0);
            if (n < best) best = n, chosen = c;
        }
        out.texts.push_back({PlotText::Role::LineLabel, l.text, chosen.at, size, chosen.anchor, l.colour});
        const PixelBox b = textBox(l.text, chosen.at, size, chosen.anchor);
        holes.push_back(grown(b, clearance));
    }

    // Point labels beside their points: right, left, above or below, whichever fits inside the
    // axes, clears the legend and the labels placed so far, and hides least of the data. They
    // do not cut the data away (unlike the legend): they are small and sit beside it.
    std::vector<PixelBox> taken = holes;
    for (std::size_t i = 0; i < spec.series.size(); ++i) {
        const PlotSeries& s = spec.series[i];
        const Rgba colour = s.colour.value_or(defaultStyle(i).colour);
        const double reach = markerRadius(s.width) + 0.25 * fs;
        for (std::size_t k = 0; k < std::min(s.pointLabels.size(), s.x.size()); ++k) {
            const std::string label = sanitizeText(s.pointLabels[k]);
            const Point q = toPixel(s.x[k], s.y[k]);
            if (label.empty() || !finitePoint(q) || !box.contains(q)) continue;
            const std::pair<Point, Anchor> candidates[] = {{{q.x + reach, q.y}, Anchor::CentreLeft},
                                                           {{q.x - reach, q.y}, Anchor::CentreRight},
                                                           {{q.x, q.y - reach}, Anchor::BottomCentre},
                                                           {{q.x, q.y + reach}, Anchor::TopCentre}};
            std::size_t best = std::numeric_limits<std::size_t>::max();
            std::optional<std::pair<Point, Anchor>> chosen;
            for (const auto& [at, anchor] : candidates) {
                const PixelBox b = textBox(label, at, lineLabelSize, anchor);
                if (!box.holds(b, 1.0)) continue;
                const PixelBox g = grown(b, clearance);
                if (std::any_of(taken.begin(), taken.end(), [&](const PixelBox& h) { return g.intersects(h); }))
                    continue;
                const std::size_t n = covered(samples, g);
                if (n < best) best = n, chosen = std::pair{at, anchor};
            }
            if (!chosen) continue;
            out.texts.push_back(
                {PlotText::Role::PointLabel, label, chosen->first, lineLabelSize, chosen->second, colour});
            taken.push_back(grown(textBox(label, chosen->first, lineLabelSize, chosen->second), clearance));
        }
    }

    // Clipped strokes (reference lines, segments, series) and markers.
    for (const Path& p : paths) {
        for (Run& run : clipPolyline(p.points, box, holes))
            out.strokes.push_back({p.role, p.index, std::move(run), p.width, p.colour, p.dash, LineCap::Round});
        if (p.markers)
            for (Point q : p.points)
                if (finitePoint(q) && box.contains(q) &&
                    std::none_of(holes.begin(), holes.end(),
                                 [&](const PixelBox& h) { return grown(h, markerRadius(p.width)).contains(q); }))
                    out.markers.push_back({q, markerRadius(p.width), p.colour});
    }
    if (out.legend) {
        const PixelBox& legend = *out.legend;
        for (std::size_t k = 0; k < entries.size(); ++k) {
            const LegendEntry& entry = entries[k];
            const double yc = legend.top + (double(k) + 0.5) * rowHeight;
            const double sy = snap(yc);
            out.strokes.push_back({PlotStroke::Role::LegendSample,
                                   int(k),
                                   {{legend.left, sy}, {legend.left + sampleLength, sy}},
                                   entry.width,
                                   entry.colour,
                                   entry.dash,
                                   LineCap::Round});
            if (entry.marker)
                out.markers.push_back({{legend.left + 0.5 * sampleLength, sy}, entry.markerRadius, entry.colour});
            text(PlotText::Role::Legend, entry.label, {legend.left + sampleLength + 0.5 * fs, yc}, legendSize,
                 Anchor::CentreLeft);
        }
    }
    if (spec.strokeScale != 1.0) {
        for (PlotStroke& stroke : out.strokes) stroke.width *= spec.strokeScale;
        for (PlotMarker& marker : out.markers) marker.radius *= spec.strokeScale;
    }
    return out;
}

}  // namespace

PlotLayout layoutPlot(const PlotSpec& spec) {
    validate(spec);
    const bool outside = spec.legendPosition == LegendPosition::Outside;
    PlotLayout out = layoutPlotWith(spec, outside);
    // Auto: a corner that covers data (the legend then has its frame) gives way to the outside,
    // when the axes keep at least half the width.
    const auto covers = [](const PlotLayout& l) {
        return std::any_of(l.strokes.begin(), l.strokes.end(),
                           [](const PlotStroke& s) { return s.role == PlotStroke::Role::LegendFrame; });
    };
    if (spec.legendPosition == LegendPosition::Auto && out.legend && covers(out)) {
        try {
            PlotLayout beside = layoutPlotWith(spec, true);
            if (beside.axes.right - beside.axes.left >= 0.5 * (out.axes.right - out.axes.left)) return beside;
        } catch (const std::invalid_argument&) {
            // Too narrow for the legend beside the axes: it stays in its corner.
        }
    }
    return out;
}

// ------------------------------------------------------------------------------ Frame

namespace {

/// Cuts a stroke's centre line into dashes (each a polyline; a dot is a one-point line).
std::vector<Run> dashes(const Run& points, const std::vector<double>& pattern) {
    if (pattern.empty() || points.size() < 2) return {points};
    std::vector<Run> out;
    std::size_t element = 0;
    double left = pattern[0];
    bool on = true;
    Run current{points[0]};
    for (std::size_t k = 1; k < points.size(); ++k) {
        const Point a = points[k - 1], b = points[k];
        const double length = std::hypot(b.x - a.x, b.y - a.y);
        double position = 0.0;
        while (length - position > left) {
            position += left;
            const Point p = lerp(a, b, position / length);
            if (on) {
                current.push_back(p);
                out.push_back(std::move(current));
                current.clear();
            } else {
                current = {p};
            }
            on = !on;
            element = (element + 1) % pattern.size();
            left = pattern[element];
        }
        left -= length - position;
        if (on) current.push_back(b);
    }
    if (on && !current.empty()) out.push_back(std::move(current));
    return out;
}

}  // namespace

Frame plotFrame(const PlotLayout& layout) {
    Frame f;
    f.width = layout.width;
    f.height = layout.height;
    f.background = layout.background;
    f.view = {0.0, 0.0, double(layout.width), double(layout.height)};  // 1 unit = 1 px
    f.margin = 0;
    const double h = layout.height;
    const auto world = [h](Point p) { return Point{p.x, h - p.y}; };
    for (const PlotMarker& m : layout.markers) f.discs.push_back({world(m.centre), m.radius, m.colour});
    for (const PlotStroke& s : layout.strokes) {
        if (s.cap == LineCap::Butt && s.dash == Dash::Solid) {
            for (std::size_t k = 1; k < s.points.size(); ++k)
                f.segments.push_back(
                    {world(s.points[k - 1]), world(s.points[k]), s.width, s.colour, false, LineCap::Butt});
            continue;
        }
        for (const Run& piece : dashes(s.points, dashPattern(s.dash, s.width))) {
            Polyline p;
            p.width = s.width;
            p.colour = s.colour;
            for (Point q : piece) p.points.push_back(world(q));
            f.polylines.push_back(std::move(p));
        }
    }
    for (const PlotText& t : layout.texts) {
        const std::vector<TextRun> runs = textRuns(t.text);
        if (runs.size() <= 1 && (runs.empty() || runs[0].script == 0)) {
            f.labels.push_back(
                {runs.empty() ? std::string() : runs[0].text, t.at, true, double(t.size), t.colour, t.anchor});
            continue;
        }
        // Sub- and superscripts: one label per run, at a smaller size, on a shifted baseline
        // (the renderer puts a top-left label's baseline at its top plus the ascender).
        const PixelBox box = textBox(t.text, t.at, t.size, t.anchor);
        const long baseline = std::lround(box.top + ascenderPx(t.size));
        double x = box.left;
        for (const TextRun& run : runs) {
            const int px = run.script ? scriptPixelSize(t.size) : t.size;
            const double top = double(baseline + scriptShiftPixels(t.size, run.script) - ascenderPx(px));
            f.labels.push_back({run.text, {x, top}, true, double(px), t.colour, Anchor::TopLeft});
            x += plainWidth(run.text, px);
        }
    }
    return f;
}

Frame plotFrame(const PlotSpec& spec) { return plotFrame(layoutPlot(spec)); }

// -------------------------------------------------------------------------------- SVG

namespace {

/// A coordinate: two decimals at most (`decimals`), no trailing zeros, no "-0".
std::string number(double v, int decimals = 2) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.*f", decimals, v);
    std::string s = buffer;
    if (s.find('.') != std::string::npos) {
        while (s.back() == '0') s.pop_back();
        if (s.back() == '.') s.pop_back();
    }
    if (s == "-0") s = "0";
    return s;
}

std::string hex(Rgba c) {
    char buffer[8];
    std::snprintf(buffer, sizeof buffer, "#%02x%02x%02x", c.r, c.g, c.b);
    return buffer;
}

std::string paint(const char* what, Rgba c) {
    std::string s = std::string(" ") + what + "=\"" + hex(c) + "\"";
    if (c.a != 255) s += std::string(" ") + what + "-opacity=\"" + number(c.a / 255.0) + "\"";
    return s;
}

const char* roleName(PlotStroke::Role role) {
    switch (role) {
    case PlotStroke::Role::Axes: return "axes";
    case PlotStroke::Role::Tick: return "tick";
    case PlotStroke::Role::Reference: return "reference";
    case PlotStroke::Role::Segment: return "segment";
    case PlotStroke::Role::Series: return "series";
    case PlotStroke::Role::LegendSample: return "legend-sample";
    case PlotStroke::Role::LegendFrame: return "legend-frame";
    }
    return "line";
}

const char* roleName(PlotText::Role role) {
    switch (role) {
    case PlotText::Role::Title: return "title";
    case PlotText::Role::XLabel: return "x-label";
    case PlotText::Role::YLabel: return "y-label";
    case PlotText::Role::XTick: return "x-tick";
    case PlotText::Role::YTick: return "y-tick";
    case PlotText::Role::Legend: return "legend";
    case PlotText::Role::LineLabel: return "line-label";
    case PlotText::Role::PointLabel: return "point-label";
    }
    return "text";
}

}  // namespace

std::string plotSvg(const PlotLayout& layout) {
    std::ostringstream os;
    os << "<?xml version=\"1.0\" encoding=\"UTF-8\" standalone=\"no\"?>\n"
       << "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"";
    // With a resolution the SVG has the physical size; its coordinates stay the PNG's pixels.
    if (layout.dpi > 0.0)
        // (four decimals: 640 px at 96 dpi is 6.6667 in, within 0.005 px)
        os << number(layout.width / layout.dpi, 4) << "in\" height=\"" << number(layout.height / layout.dpi, 4) << "in";
    else
        os << layout.width << "\" height=\"" << layout.height;
    os << "\" viewBox=\"0 0 " << layout.width << ' ' << layout.height << "\">\n";
    for (const PlotText& t : layout.texts)
        if (t.role == PlotText::Role::Title) os << "<title>" << escapeXml(t.text) << "</title>\n";
    if (layout.background.a != 0)
        os << "<rect x=\"0\" y=\"0\" width=\"" << layout.width << "\" height=\"" << layout.height << "\""
           << paint("fill", layout.background) << "/>\n";
    // The renderer's order: discs, segments, polylines, labels.
    for (const PlotMarker& m : layout.markers)
        os << "<circle class=\"marker\" cx=\"" << number(m.centre.x) << "\" cy=\"" << number(m.centre.y) << "\" r=\""
           << number(m.radius) << "\"" << paint("fill", m.colour) << "/>\n";
    for (int pass = 0; pass < 2; ++pass) {
        for (const PlotStroke& s : layout.strokes) {
            const bool butt = s.cap == LineCap::Butt && s.dash == Dash::Solid;
            if (butt != (pass == 0) || s.points.empty()) continue;
            std::ostringstream style;
            style << paint("stroke", s.colour) << " stroke-width=\"" << number(s.width) << "\" stroke-linecap=\""
                  << (butt ? "butt" : "round") << "\"";
            std::vector<double> pattern = dashPattern(s.dash, s.width);
            // A dot as a 0.01 px dash (taken from the gap after it): cairo (librsvg) drops
            // zero-length dashes except at the start of the pattern.
            for (std::size_t k = 0; k + 1 < pattern.size(); ++k)
                if (pattern[k] == 0.0) pattern[k] = 0.01, pattern[k + 1] -= 0.01;
            if (!pattern.empty()) {
                style << " stroke-dasharray=\"";
                for (std::size_t k = 0; k < pattern.size(); ++k) style << (k ? " " : "") << number(pattern[k]);
                style << "\"";
            }
            if (s.points.size() == 2 && s.role != PlotStroke::Role::Series) {
                os << "<line class=\"" << roleName(s.role) << "\" x1=\"" << number(s.points[0].x) << "\" y1=\""
                   << number(s.points[0].y) << "\" x2=\"" << number(s.points[1].x) << "\" y2=\""
                   << number(s.points[1].y) << "\"" << style.str() << "/>\n";
                continue;
            }
            os << "<polyline class=\"" << roleName(s.role) << "\" points=\"";
            for (std::size_t k = 0; k < s.points.size(); ++k)
                os << (k ? " " : "") << number(s.points[k].x) << ',' << number(s.points[k].y);
            if (s.points.size() == 1) os << ' ' << number(s.points[0].x) << ',' << number(s.points[0].y);  // a dot
            os << "\" fill=\"none\"" << style.str() << " stroke-linejoin=\"round\"/>\n";
        }
    }
    for (const PlotText& t : layout.texts) {
        // The renderer's placement: the anchor picks the box's top, the baseline is the top plus
        // the ascender on a whole pixel; horizontally SVG's text-anchor does the same.
        const double h = textHeight(t.size);
        double boxTop = t.at.y;
        const char* anchor = "start";
        switch (t.anchor) {
        case Anchor::TopLeft: break;
        case Anchor::TopCentre: anchor = "middle"; break;
        case Anchor::TopRight: anchor = "end"; break;
        case Anchor::CentreLeft: boxTop -= 0.5 * h; break;
        case Anchor::Centre: anchor = "middle", boxTop -= 0.5 * h; break;
        case Anchor::CentreRight: anchor = "end", boxTop -= 0.5 * h; break;
        case Anchor::BottomLeft: boxTop -= h; break;
        case Anchor::BottomCentre: anchor = "middle", boxTop -= h; break;
        case Anchor::BottomRight: anchor = "end", boxTop -= h; break;
        }
        const double baseline = double(std::lround(boxTop + ascenderPx(t.size)));
        os << "<text class=\"" << roleName(t.role) << "\" x=\"" << number(t.at.x) << "\" y=\"" << number(baseline)
           << "\" font-family=\"DejaVu Sans, sans-serif\" font-size=\"" << t.size << "\" text-anchor=\"" << anchor
           << "\"" << paint("fill", t.colour) << ">";
        // Sub- and superscripts as <tspan>s with their own size, each shifted from the baseline
        // and back (dy is relative to the last glyph).
        int shift = 0;
        for (const TextRun& run : textRuns(t.text)) {
            const int wanted = scriptShiftPixels(t.size, run.script);
            if (run.script == 0 && wanted == shift) {
                os << escapeXml(run.text);
                continue;
            }
            os << "<tspan dy=\"" << (wanted - shift) << "\"";
            if (run.script) os << " font-size=\"" << scriptPixelSize(t.size) << "\"";
            os << ">" << escapeXml(run.text) << "</tspan>";
            shift = wanted;
        }
        os << "</text>\n";
    }
    os << "</svg>\n";
    return os.str();
}

std::string plotSvg(const PlotSpec& spec) { return plotSvg(layoutPlot(spec)); }

void writePlotSvg(const std::string& path, const PlotSpec& spec) {
    const std::string svg = plotSvg(spec);
    static std::atomic<unsigned> counter{0};
    const std::string temporary =
        path + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter.fetch_add(1));
    std::FILE* file = std::fopen(temporary.c_str(), "wb");
    if (!file) {
        const int e = errno;
        throw std::runtime_error("SVG '" + path + "': cannot create '" + temporary + "': " + std::strerror(e));
    }
    int error = 0;
    if (std::fwrite(svg.data(), 1, svg.size(), file) != svg.size()) error = errno ? errno : EIO;
    if (!error && std::fflush(file) != 0) error = errno ? errno : EIO;
    if (std::fclose(file) != 0 && !error) error = errno ? errno : EIO;
    if (!error && std::rename(temporary.c_str(), path.c_str()) != 0) error = errno ? errno : EIO;
    if (error) {
        std::remove(temporary.c_str());
        throw std::runtime_error("SVG '" + path + "': " + std::strerror(error));
    }
}

}  // namespace grainreel::render
