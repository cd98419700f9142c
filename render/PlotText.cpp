// Plot text: DejaVu Sans measured as the renderer sets it (Plot.hpp, textWidth and textBox).
//
// Text is measured with a table of DejaVu Sans advance widths (font units, 2048 per em, taken
// from DejaVuSans.ttf 2.37 with FreeType) rounded to whole pixels as the renderer's light
// hinting does, and the vertical metrics (ascender 1901, descender -483) rounded outwards as
// FreeType does: so the layout needs no font file and the SVG text sits on the renderer's
// baselines.

#include "render/Plot.hpp"
#include "render/PlotDetail.hpp"
#include "render/Utf8.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <string>
#include <vector>

namespace grainreel::render {
namespace {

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

}  // namespace

namespace plotdetail {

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

/// Width of plain text (no markup) at a whole pixel size.
double plainWidth(const std::string& text, int px) {
    long width = 0;
    for (char32_t cp : decodeUtf8(text)) width += (long(advanceUnits(cp)) * px + kUnitsPerEm / 2) / kUnitsPerEm;
    return double(width);
}

}  // namespace plotdetail

using namespace plotdetail;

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

}  // namespace grainreel::render
