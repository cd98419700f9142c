// Plot text: DejaVu Sans measured as the renderer sets it (Plot.hpp, textWidth and textBox).
//
// The advances, kerning and vertical metrics come from the font through FreeType, loaded as the
// renderer's glyph atlas loads it (light hinting, 26.6 pixels, default kerning), so a label's
// box in the layout is the renderer's and the SVG and PDF text sits on its baselines.

#include "render/Plot.hpp"
#include "render/PlotDetail.hpp"
#include "render/Utf8.hpp"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

namespace grainreel::render {
namespace {

/// The plot font (GRAINREEL_DEFAULT_FONT, the renderer's default) for measuring only; one face
/// for the process behind a mutex, since layouts may be made on several threads.
class FontMetrics {
public:
    static FontMetrics& instance() {
        static FontMetrics metrics(GRAINREEL_DEFAULT_FONT);
        return metrics;
    }
    FontMetrics(const FontMetrics&) = delete;
    FontMetrics& operator=(const FontMetrics&) = delete;

    /// Ascender and descender (below the baseline, > 0) of the size in whole pixels.
    std::pair<int, int> vertical(int px) {
        std::lock_guard lock(m_mutex);
        select(px);
        const FT_Size_Metrics& m = m_face->size->metrics;
        return {int((m.ascender + 63) / 64), int((-m.descender + 63) / 64)};
    }

    /// Width in 26.6 pixels of one line: the glyphs' advances and the kerning between them, as
    /// the renderer adds them up.
    long width(const std::u32string& text, int px) {
        std::lock_guard lock(m_mutex);
        long width = 0;
        FT_UInt previous = 0;
        for (char32_t cp : text) {
            const Glyph& g = glyph(px, cp);
            if (previous != 0 && g.index != 0 && FT_HAS_KERNING(m_face)) {
                select(px);
                FT_Vector delta{0, 0};
                if (FT_Get_Kerning(m_face, previous, g.index, FT_KERNING_DEFAULT, &delta) == 0) width += delta.x;
            }
            width += g.advance;
            previous = g.index;
        }
        return width;
    }

private:
    struct Glyph {
        FT_UInt index = 0;  // 0: the font's "missing" glyph
        long advance = 0;   // 26.6 pixels
    };

    explicit FontMetrics(const std::string& path) : m_path(path) {
        if (FT_Init_FreeType(&m_library) != 0) throw std::runtime_error("FreeType: FT_Init_FreeType failed");
        if (FT_New_Face(m_library, path.c_str(), 0, &m_face) != 0) {
            FT_Done_FreeType(m_library);
            throw std::runtime_error("font '" + path +
                                     "': FreeType could not open it to measure plot text; install fonts-dejavu-core");
        }
    }
    ~FontMetrics() {
        FT_Done_Face(m_face);
        FT_Done_FreeType(m_library);
    }

    void select(int px) {
        if (px == m_selected) return;
        if (FT_Set_Pixel_Sizes(m_face, 0, FT_UInt(px)) != 0)
            throw std::runtime_error("font '" + m_path + "': cannot set size " + std::to_string(px) + " px");
        m_selected = px;
    }

    const Glyph& glyph(int px, char32_t cp) {
        const std::uint64_t key = (std::uint64_t(px) << 32) | cp;
        const auto it = m_glyphs.find(key);
        if (it != m_glyphs.end()) return it->second;
        select(px);
        Glyph g;
        g.index = FT_Get_Char_Index(m_face, cp);
        if (FT_Load_Glyph(m_face, g.index, FT_LOAD_TARGET_LIGHT) == 0) g.advance = m_face->glyph->advance.x;
        return m_glyphs.emplace(key, g).first->second;
    }

    std::string m_path;
    std::mutex m_mutex;
    FT_Library m_library = nullptr;
    FT_Face m_face = nullptr;
    int m_selected = 0;
    std::unordered_map<std::uint64_t, Glyph> m_glyphs;
};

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

int pixelSize(double size) {
    if (!std::isfinite(size)) return 14;
    return int(std::clamp(std::lround(size), 1L, 1024L));
}
int ascenderPx(int px) { return FontMetrics::instance().vertical(px).first; }
int descenderPx(int px) { return FontMetrics::instance().vertical(px).second; }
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

double plainWidth(const std::string& text, int px) {
    return FontMetrics::instance().width(decodeUtf8(text), px) / 64.0;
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

double plotdetail::widestText(const std::vector<std::string>& texts, double size) {
    double widest = 0.0;
    for (const std::string& text : texts) widest = std::max(widest, textWidth(text, size));
    return widest;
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
