// Plots (render/Plot.hpp): nice ticks, the layout (clipping, breaks, legend, styles), the Frame
// and the SVG made from one layout (well-formed, the same texts and runs, escaping), and golden
// PNGs of two paper-like plots (tests/golden/plot-*.png, see its README.md).
#include "common/TempDir.hpp"
#include "render/Plot.hpp"
#include "render/Renderer.hpp"

#include "GoldenImage.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

namespace grainreel::render {
namespace {

using golden::expectMatchesGolden;
using golden::kShapes;

const std::string kMinus = "\xE2\x88\x92";  // U+2212

// ------------------------------------------------------------------ a minimal XML checker

struct XmlElement {
    std::string name;
    std::map<std::string, std::string> attributes;
    std::string text;  ///< the element's own character data, entities decoded
    int depth = 0;
};

struct XmlDocument {
    std::string error;                 ///< empty: well-formed
    std::vector<XmlElement> elements;  ///< in document order
};

bool nameStart(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_' || c == ':'; }
bool nameChar(char c) { return nameStart(c) || std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '.'; }
bool space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

/// Decodes the five predefined entities and character references; false for a bare '&' or '<'.
bool decodeCharacterData(const std::string& raw, std::string& out) {
    out.clear();
    for (std::size_t i = 0; i < raw.size(); ++i) {
        if (raw[i] == '<') return false;
        if (raw[i] != '&') {
            out += raw[i];
            continue;
        }
        const std::size_t semicolon = raw.find(';', i);
        if (semicolon == std::string::npos) return false;
        const std::string entity = raw.substr(i + 1, semicolon - i - 1);
        static const std::map<std::string, std::string> named{
            {"amp", "&"}, {"lt", "<"}, {"gt", ">"}, {"quot", "\""}, {"apos", "'"}};
        if (auto it = named.find(entity); it != named.end()) {
            out += it->second;
        } else if (entity.size() > 1 && entity[0] == '#') {
            const bool hexadecimal = entity[1] == 'x';
            const std::string digits = entity.substr(hexadecimal ? 2 : 1);
            if (digits.empty() ||
                digits.find_first_not_of(hexadecimal ? "0123456789abcdefABCDEF" : "0123456789") != std::string::npos)
                return false;
            out += "?";  // the code point does not matter here
        } else {
            return false;
        }
        i = semicolon;
    }
    return true;
}

/// Well-formedness as far as these tests need it: an optional <?xml ...?> prolog, comments, one
/// root element, balanced tags, quoted unique attributes, no bare '&' or '<' in character data.
XmlDocument parseXml(const std::string& s) {
    XmlDocument doc;
    std::vector<std::size_t> open;  // indices into elements
    std::size_t i = 0;
    int roots = 0;
    const auto fail = [&](const std::string& why) {
        doc.error = why + " at byte " + std::to_string(i);
        return doc;
    };
    if (s.compare(0, 5, "<?xml") == 0) {
        const std::size_t end = s.find("?>");
        if (end == std::string::npos) return fail("unterminated prolog");
        i = end + 2;
    }
    while (i < s.size()) {
        if (s[i] != '<') {
            const std::size_t next = s.find('<', i);
            const std::string raw = s.substr(i, next == std::string::npos ? std::string::npos : next - i);
            std::string decoded;
            if (!decodeCharacterData(raw, decoded)) return fail("bad character data");
            if (open.empty()) {
                if (raw.find_first_not_of(" \t\r\n") != std::string::npos) return fail("text outside the root");
            } else {
                doc.elements[open.back()].text += decoded;
            }
            if (next == std::string::npos) break;
            i = next;
            continue;
        }
        if (s.compare(i, 4, "<!--") == 0) {
            const std::size_t end = s.find("-->", i);
            if (end == std::string::npos) return fail("unterminated comment");
            i = end + 3;
            continue;
        }
        if (s.compare(i, 2, "</") == 0) {
            std::size_t j = i + 2;
            const std::size_t start = j;
            while (j < s.size() && nameChar(s[j])) ++j;
            const std::string name = s.substr(start, j - start);
            while (j < s.size() && space(s[j])) ++j;
            if (j >= s.size() || s[j] != '>') return fail("bad end tag");
            if (open.empty() || doc.elements[open.back()].name != name) return fail("unbalanced </" + name + ">");
            open.pop_back();
            i = j + 1;
            continue;
        }
        // A start tag.
        std::size_t j = i + 1;
        if (j >= s.size() || !nameStart(s[j])) return fail("bad tag name");
        const std::size_t start = j;
        while (j < s.size() && nameChar(s[j])) ++j;
        XmlElement element;
        element.name = s.substr(start, j - start);
        element.depth = int(open.size());
        bool selfClosing = false;
        for (;;) {
            const std::size_t before = j;
            while (j < s.size() && space(s[j])) ++j;
            if (j >= s.size()) return fail("unterminated tag");
            if (s[j] == '>') {
                ++j;
                break;
            }
            if (s.compare(j, 2, "/>") == 0) {
                selfClosing = true;
                j += 2;
                break;
            }
            if (j == before || !nameStart(s[j])) return fail("bad attribute in <" + element.name + ">");
            const std::size_t nameBegin = j;
            while (j < s.size() && nameChar(s[j])) ++j;
            const std::string attribute = s.substr(nameBegin, j - nameBegin);
            if (j >= s.size() || s[j] != '=') return fail("attribute " + attribute + " without a value");
            ++j;
            if (j >= s.size() || (s[j] != '"' && s[j] != '\'')) return fail("unquoted attribute " + attribute);
            const char quote = s[j];
            const std::size_t valueEnd = s.find(quote, j + 1);
            if (valueEnd == std::string::npos) return fail("unterminated attribute " + attribute);
            std::string value;
            if (!decodeCharacterData(s.substr(j + 1, valueEnd - j - 1), value))
                return fail("bad attribute value of " + attribute);
            if (!element.attributes.emplace(attribute, value).second) return fail("duplicate attribute " + attribute);
            j = valueEnd + 1;
        }
        if (open.empty()) {
            if (++roots > 1) return fail("a second root element <" + element.name + ">");
        }
        doc.elements.push_back(element);
        if (!selfClosing) open.push_back(doc.elements.size() - 1);
        i = j;
    }
    if (!open.empty()) return fail("<" + doc.elements[open.back()].name + "> not closed");
    if (roots != 1) return fail("no root element");
    return doc;
}

std::vector<const XmlElement*> elementsNamed(const XmlDocument& doc, const std::string& name,
                                             const std::string& cls = "") {
    std::vector<const XmlElement*> out;
    for (const XmlElement& e : doc.elements) {
        if (e.name != name) continue;
        if (!cls.empty()) {
            auto it = e.attributes.find("class");
            if (it == e.attributes.end() || it->second != cls) continue;
        }
        out.push_back(&e);
    }
    return out;
}

TEST(PlotSvgTest, TheXmlCheckerRejectsMalformedText) {
    EXPECT_EQ(parseXml("<svg><g/></svg>").error, "");
    EXPECT_EQ(parseXml("<?xml version=\"1.0\"?>\n<svg a='1' b=\"2\">x &amp; y</svg>\n").error, "");
    EXPECT_NE(parseXml("<svg><g></svg>").error, "");
    EXPECT_NE(parseXml("<svg><g></h></svg>").error, "");
    EXPECT_NE(parseXml("<svg a=1/>").error, "");
    EXPECT_NE(parseXml("<svg a=\"1\" a=\"2\"/>").error, "");
    EXPECT_NE(parseXml("<svg>a & b</svg>").error, "");
    EXPECT_NE(parseXml("<svg>a > b <</svg>").error, "");
    EXPECT_NE(parseXml("<svg/><svg/>").error, "");
    EXPECT_NE(parseXml("text<svg/>").error, "");
    EXPECT_NE(parseXml("").error, "");
}

// --------------------------------------------------------------------------- two plots

constexpr double kG = 9.81;

/// Like the paper's Fig. 2: velocities after release against free fall, a zero line.
PlotSpec freeFallSpec() {
    PlotSpec spec;
    spec.width = 400;
    spec.height = 300;
    spec.xLabel = "t (s)";
    spec.yLabel = "v (m/s)";
    PlotSeries centre{"centre of mass"};
    PlotSeries top{"top layer"};
    top.dash = Dash::Dashed;
    for (int k = 0; k <= 120; ++k) {
        const double t = 0.1 * k / 120.0;
        centre.x.push_back(t);
        const double impact = 0.035;
        centre.y.push_back(t < impact ? -0.8 * kG * t
                                      : -0.8 * kG * impact * std::exp(-(t - impact) / 0.018) *
                                            std::cos(2.0 * std::numbers::pi * (t - impact) / 0.05));
        top.x.push_back(t);
        const double delay = 0.012, stop = 0.05;
        const double tt = std::clamp(t - delay, 0.0, stop - delay);
        top.y.push_back(t < stop ? -kG * tt : -kG * (stop - delay) * std::exp(-(t - stop) / 0.008));
    }
    spec.series = {centre, top};
    spec.lines.push_back({0.0, false, "", Dash::Solid, {140, 140, 140, 255}, 1.0});
    spec.segments.push_back({0.0, 0.0, 0.1, -kG * 0.1, "free fall \xE2\x88\x92g t", Dash::Dotted, {0, 0, 0, 255}, 1.5});
    return spec;
}

/// Like the paper's Figs. 4 and 6: three decays over four decades on a log axis, with a
/// vertical marker (Fig. 5's bottom line) and markers on one series.
PlotSpec decaySpec() {
    PlotSpec spec;
    spec.width = 400;
    spec.height = 300;
    spec.xLabel = "t (s)";
    spec.yLabel = "E / E\xE2\x82\x80";  // E / E₀
    spec.logY = true;
    spec.yMin = 1e-4;
    spec.yMax = 1.0;
    const double taus[] = {0.5, 0.3, 0.22};
    const char* labels[] = {"e = 0.9", "e = 0.8", "e = 0.7"};
    for (int s = 0; s < 3; ++s) {
        PlotSeries series{labels[s]};
        const int n = s == 2 ? 20 : 100;
        for (int k = 0; k <= n; ++k) {
            const double t = 2.0 * k / n;
            series.x.push_back(t);
            series.y.push_back(std::exp(-t / taus[s]) * (1.0 + 0.3 * std::sin(8.0 * t + s) * std::exp(-t)));
        }
        series.markers = s == 2;
        spec.series.push_back(series);
    }
    spec.lines.push_back({1.5, true, "bottom removed", Dash::Dashed, {90, 90, 90, 255}, 1.0});
    return spec;
}

// ---------------------------------------------------------------------------- ticks

TEST(PlotTicksTest, NiceStepsAreOneTwoFive) {
    EXPECT_DOUBLE_EQ(niceStep(0.02), 0.02);
    EXPECT_DOUBLE_EQ(niceStep(0.013), 0.02);
    EXPECT_DOUBLE_EQ(niceStep(0.3), 0.5);
    EXPECT_DOUBLE_EQ(niceStep(0.7), 1.0);
    EXPECT_DOUBLE_EQ(niceStep(1.0), 1.0);
    EXPECT_DOUBLE_EQ(niceStep(4.2), 5.0);
    EXPECT_DOUBLE_EQ(niceStep(1500.0), 2000.0);
    EXPECT_DOUBLE_EQ(niceStep(0.0), 1.0);
}

TEST(PlotTicksTest, ZeroToATenthInStepsOfTwoHundredths) {
    const AxisTicks t = linearTicks(0.0, 0.1, 0.0, 0.1, 5);
    ASSERT_EQ(t.major.size(), 6u);
    for (int k = 0; k <= 5; ++k) EXPECT_NEAR(t.major[k], 0.02 * k, 1e-15);
    EXPECT_EQ(t.labels, (std::vector<std::string>{"0.00", "0.02", "0.04", "0.06", "0.08", "0.10"}));
    EXPECT_TRUE(t.minor.empty());
    // From data only: rounded out to the step.
    const AxisTicks a = linearTicks(0.013, 0.087);
    EXPECT_DOUBLE_EQ(a.min, 0.0);
    EXPECT_NEAR(a.max, 0.1, 1e-15);
    EXPECT_EQ(a.labels.front(), "0.00");
    EXPECT_EQ(a.labels.back(), "0.10");
}

TEST(PlotTicksTest, LinearLimitsAndLabels) {
    const AxisTicks t = linearTicks(-0.93, 0.12, {}, {}, 6);
    EXPECT_NEAR(t.min, -1.0, 1e-12);
    EXPECT_NEAR(t.max, 0.2, 1e-12);
    EXPECT_EQ(t.labels.front(), kMinus + "1.0");
    EXPECT_NE(std::find(t.labels.begin(), t.labels.end(), "0.0"), t.labels.end()) << "zero, not -0.0";
    // User limits are kept as given, ticks inside.
    const AxisTicks u = linearTicks(0.0, 1.0, 0.05, 0.95, 4);
    EXPECT_DOUBLE_EQ(u.min, 0.05);
    EXPECT_DOUBLE_EQ(u.max, 0.95);
    EXPECT_EQ(u.labels, (std::vector<std::string>{"0.2", "0.4", "0.6", "0.8"}));
    // Large numbers: a power of ten.
    const AxisTicks big = linearTicks(0.0, 6e5, {}, {}, 3);
    EXPECT_EQ(big.labels, (std::vector<std::string>{"0",
                                                    "2\xC3\x97"
                                                    "10\xE2\x81\xB5",
                                                    "4\xC3\x97"
                                                    "10\xE2\x81\xB5",
                                                    "6\xC3\x97"
                                                    "10\xE2\x81\xB5"}));
    // Degenerate data ranges.
    const AxisTicks none = linearTicks(INFINITY, -INFINITY);
    EXPECT_DOUBLE_EQ(none.min, 0.0);
    EXPECT_DOUBLE_EQ(none.max, 1.0);
    const AxisTicks one = linearTicks(5.0, 5.0);
    EXPECT_LT(one.min, 5.0);
    EXPECT_GT(one.max, 5.0);
    EXPECT_THROW(linearTicks(0.0, 1.0, 1.0, 1.0), std::invalid_argument);
}

TEST(PlotTicksTest, LogDecadesWithMinorTicks) {
    const AxisTicks t = logTicks(1e-3, 7.0);
    EXPECT_DOUBLE_EQ(t.min, 1e-3);
    EXPECT_DOUBLE_EQ(t.max, 10.0);
    ASSERT_EQ(t.major.size(), 5u);
    for (int k = 0; k < 5; ++k) EXPECT_NEAR(std::log10(t.major[k]), k - 3, 1e-12);
    EXPECT_EQ(t.labels, (std::vector<std::string>{"10\xE2\x81\xBB\xC2\xB3", "10\xE2\x81\xBB\xC2\xB2",
                                                  "10\xE2\x81\xBB\xC2\xB9", "10\xE2\x81\xB0", "10\xC2\xB9"}));
    ASSERT_EQ(t.minor.size(), 32u) << "2..9 in each of the four decades";
    EXPECT_NEAR(t.minor.front(), 2e-3, 1e-15);
    EXPECT_NEAR(t.minor.back(), 9.0, 1e-12);
    EXPECT_TRUE(std::is_sorted(t.minor.begin(), t.minor.end()));
}

TEST(PlotTicksTest, LogManyDecadesLabelEveryOther) {
    const AxisTicks t = logTicks(1e-8, 1.0, {}, {}, 5);
    EXPECT_EQ(t.major.size(), 5u);
    EXPECT_EQ(t.labels.front(), "10\xE2\x81\xBB\xE2\x81\xB8");  // 10⁻⁸
    EXPECT_EQ(t.labels.back(), "10\xE2\x81\xB0");
    EXPECT_EQ(t.minor.size(), 4u) << "the odd decades, no 2..9";
}

TEST(PlotTicksTest, LogWithinADecadeLabelsDigits) {
    const AxisTicks t = logTicks(0.0, 0.0, 2.0, 8.0);
    EXPECT_EQ(t.labels, (std::vector<std::string>{"2", "5"}));
    EXPECT_EQ(t.minor, (std::vector<double>{3.0, 4.0, 6.0, 7.0, 8.0}));
    const AxisTicks a = logTicks(0.3, 0.45, 0.3, 0.45);
    EXPECT_GE(a.major.size(), 2u);
}

TEST(PlotTicksTest, LogLimitsMustBePositive) {
    EXPECT_THROW(logTicks(1.0, 10.0, 0.0, 10.0), std::invalid_argument);
    EXPECT_THROW(logTicks(1.0, 10.0, {}, -1.0), std::invalid_argument);
    const AxisTicks empty = logTicks(INFINITY, -INFINITY);  // no positive data
    EXPECT_DOUBLE_EQ(empty.min, 1.0);
    EXPECT_DOUBLE_EQ(empty.max, 10.0);
}

TEST(PlotTicksTest, PowersOfTen) {
    EXPECT_EQ(powerOfTenLabel(-3), "10\xE2\x81\xBB\xC2\xB3");
    EXPECT_EQ(powerOfTenLabel(0), "10\xE2\x81\xB0");
    EXPECT_EQ(powerOfTenLabel(12), "10\xC2\xB9\xC2\xB2");
}

// --------------------------------------------------------------------------- layout

std::vector<const PlotStroke*> strokesOf(const PlotLayout& layout, PlotStroke::Role role) {
    std::vector<const PlotStroke*> out;
    for (const PlotStroke& s : layout.strokes)
        if (s.role == role) out.push_back(&s);
    return out;
}

TEST(PlotLayoutTest, SeriesAreClippedToTheAxesBox) {
    PlotSpec spec;
    spec.width = 300;
    spec.height = 200;
    spec.xMin = 0.0, spec.xMax = 1.0, spec.yMin = -1.0, spec.yMax = 1.0;
    PlotSeries s;
    for (int k = 0; k <= 100; ++k) {
        s.x.push_back(-0.2 + 1.4 * k / 100.0);
        s.y.push_back(2.0 * std::sin(6.0 * s.x.back()));
    }
    spec.series = {s};
    spec.segments.push_back({-1.0, -3.0, 2.0, 3.0});
    const PlotLayout layout = layoutPlot(spec);
    const PixelBox& box = layout.axes;
    int onEdge = 0;
    for (PlotStroke::Role role : {PlotStroke::Role::Series, PlotStroke::Role::Segment}) {
        const auto strokes = strokesOf(layout, role);
        ASSERT_FALSE(strokes.empty());
        for (const PlotStroke* stroke : strokes)
            for (Point p : stroke->points) {
                EXPECT_GE(p.x, box.left - 1e-9);
                EXPECT_LE(p.x, box.right + 1e-9);
                EXPECT_GE(p.y, box.top - 1e-9);
                EXPECT_LE(p.y, box.bottom + 1e-9);
                onEdge += std::abs(p.y - box.top) < 1e-6 || std::abs(p.y - box.bottom) < 1e-6;
            }
    }
    EXPECT_GE(onEdge, 4) << "the sine leaves and re-enters through the top and bottom";
    EXPECT_EQ(strokesOf(layout, PlotStroke::Role::Series).size(), 3u);
    // The Frame keeps every point inside too (its y is up: world y = height - pixel y).
    const Frame f = plotFrame(layout);
    for (const Polyline& p : f.polylines)
        for (Point q : p.points) {
            EXPECT_GE(q.x, box.left - 1e-9);
            EXPECT_LE(q.x, box.right + 1e-9);
            EXPECT_GE(spec.height - q.y, box.top - 1e-9);
            EXPECT_LE(spec.height - q.y, box.bottom + 1e-9);
        }
}

TEST(PlotLayoutTest, NonFiniteAndNonPositiveValuesBreakTheLine) {
    PlotSpec spec;
    spec.logY = true;
    spec.legend = false;
    PlotSeries s{"", {0, 1, 2, 3, 4, 5, 6, 7, 8}, {1, 2, 0, 3, 4, -1, 5, 6, NAN}};
    spec.series = {s};
    const PlotLayout layout = layoutPlot(spec);
    const auto runs = strokesOf(layout, PlotStroke::Role::Series);
    ASSERT_EQ(runs.size(), 3u);
    for (const PlotStroke* r : runs) EXPECT_EQ(r->points.size(), 2u);
    EXPECT_DOUBLE_EQ(layout.y.min, 1.0) << "decades around the positive values";
    EXPECT_DOUBLE_EQ(layout.y.max, 10.0);
    // Linear: NaN breaks, an isolated point stays (a dot).
    PlotSpec linear;
    linear.series = {PlotSeries{"", {0, 1, 2, 3, 4}, {1, NAN, 2, INFINITY, 3}}};
    linear.series[0].x.push_back(5);
    linear.series[0].y.push_back(4);
    const auto pieces = strokesOf(layoutPlot(linear), PlotStroke::Role::Series);
    ASSERT_EQ(pieces.size(), 3u);
    EXPECT_EQ(pieces[0]->points.size(), 1u);
    EXPECT_EQ(pieces[1]->points.size(), 1u);
    EXPECT_EQ(pieces[2]->points.size(), 2u);
}

TEST(PlotLayoutTest, LegendTakesTheCornerWithLeastData) {
    PlotSpec spec;
    spec.width = 320;
    spec.height = 240;
    PlotSeries s{"rising"};
    for (int k = 0; k <= 50; ++k) {
        s.x.push_back(k / 50.0);
        s.y.push_back(std::pow(k / 50.0, 6.0));  // along the bottom, then up the right side
    }
    spec.series = {s};
    const PlotLayout layout = layoutPlot(spec);
    ASSERT_TRUE(layout.legend);
    const double cx = 0.5 * (layout.axes.left + layout.axes.right), cy = 0.5 * (layout.axes.top + layout.axes.bottom);
    EXPECT_LT(layout.legend->right, cx) << "top-left";
    EXPECT_LT(layout.legend->bottom, cy) << "top-left";
    // Nothing of the data is drawn under the legend.
    for (const PlotStroke* st : strokesOf(layout, PlotStroke::Role::Series))
        for (Point p : st->points) EXPECT_FALSE(layout.legend->contains(p));
    // Explicit corners are kept.
    spec.legendPosition = LegendPosition::BottomRight;
    const PlotLayout bottomRight = layoutPlot(spec);
    EXPECT_GT(bottomRight.legend->left, cx);
    EXPECT_GT(bottomRight.legend->top, cy);
    // No labels, or legend off: no legend.
    spec.series[0].label.clear();
    EXPECT_FALSE(layoutPlot(spec).legend);
}

TEST(PlotLayoutTest, PointLabelsSitBesideTheirPointsWithoutOverlapping) {
    PlotSpec spec;
    spec.width = 400;
    spec.height = 300;
    PlotSeries s{"cost"};
    s.markers = true;
    s.x = {1.0, 2.0, 2.05, 3.0};
    s.y = {4.0, 2.0, 2.0, 1.0};
    s.pointLabels = {"1e-9", "1e-8", "1e-7", ""};
    spec.series = {s};
    spec.xMin = 0.0, spec.xMax = 4.0, spec.yMin = 0.0, spec.yMax = 5.0;  // no point in a corner
    const PlotLayout layout = layoutPlot(spec);
    std::vector<const PlotText*> labels;
    for (const PlotText& t : layout.texts)
        if (t.role == PlotText::Role::PointLabel) labels.push_back(&t);
    // The empty label gives none; the two points almost on top of each other both get theirs,
    // on different sides, so no two label boxes overlap.
    ASSERT_EQ(labels.size(), 3u);
    std::vector<PixelBox> boxes;
    for (const PlotText* t : labels) {
        const PixelBox b = textBox(t->text, t->at, t->size, t->anchor);
        EXPECT_GE(b.left, layout.axes.left);
        EXPECT_LE(b.right, layout.axes.right);
        for (const PixelBox& o : boxes)
            EXPECT_FALSE(b.left < o.right && o.left < b.right && b.top < o.bottom && o.top < b.bottom) << t->text;
        boxes.push_back(b);
    }
    // Each label is within a few pixels of its point.
    const double sx = (layout.axes.right - layout.axes.left) / (layout.x.max - layout.x.min);
    const double px = layout.axes.left + (1.0 - layout.x.min) * sx;
    EXPECT_NEAR(labels[0]->at.x, px, 20.0);
    EXPECT_EQ(labels[0]->text, "1e-9");
}

TEST(PlotLayoutTest, DefaultStylesAreColourBlindSafeAndDashed) {
    PlotSpec spec;
    for (int i = 0; i < 8; ++i) spec.series.push_back({"s" + std::to_string(i), {0, 1}, {double(i), i + 1.0}});
    const PlotLayout layout = layoutPlot(spec);
    const Dash expected[] = {Dash::Solid, Dash::Dashed, Dash::Dotted, Dash::DashDot};
    std::map<int, const PlotStroke*> byIndex;
    for (const PlotStroke* s : strokesOf(layout, PlotStroke::Role::Series)) byIndex[s->index] = s;
    ASSERT_EQ(byIndex.size(), 8u);
    // Okabe & Ito's colours, black first, seven apart; dashes as well, for print in grey.
    EXPECT_EQ(byIndex[0]->colour, (Rgba{0, 0, 0, 255}));
    EXPECT_EQ(byIndex[2]->colour, (Rgba{0, 114, 178, 255})) << "Okabe-Ito blue";
    for (int i = 0; i < 8; ++i) {
        EXPECT_EQ(byIndex[i]->dash, expected[i % 4]) << i;
        for (int j = 0; j < i && i < 7; ++j) EXPECT_NE(byIndex[i]->colour, byIndex[j]->colour) << i << " " << j;
    }
    EXPECT_EQ(byIndex[7]->colour, byIndex[0]->colour) << "the eighth starts over, with another dash";
    EXPECT_TRUE(dashPattern(Dash::Solid, 1.5).empty());
    EXPECT_EQ(dashPattern(Dash::Dashed, 1.5).size(), 2u);
    EXPECT_EQ(dashPattern(Dash::Dotted, 1.5)[0], 0.0) << "dots: round caps only";
    EXPECT_EQ(dashPattern(Dash::DashDot, 1.5).size(), 4u);
}

TEST(PlotLayoutTest, DashedStrokesAreManyPolylinesInTheFrame) {
    PlotSpec spec;
    spec.legend = false;
    spec.series = {PlotSeries{"", {0, 1}, {0, 1}}};
    spec.series[0].dash = Dash::Dashed;
    const PlotLayout layout = layoutPlot(spec);
    ASSERT_EQ(strokesOf(layout, PlotStroke::Role::Series).size(), 1u);
    const PlotStroke& stroke = *strokesOf(layout, PlotStroke::Role::Series)[0];
    const double length = std::hypot(stroke.points[1].x - stroke.points[0].x, stroke.points[1].y - stroke.points[0].y);
    const std::vector<double> pattern = dashPattern(Dash::Dashed, stroke.width);
    const Frame f = plotFrame(layout);
    const auto dashes = double(f.polylines.size());
    EXPECT_NEAR(dashes, length / (pattern[0] + pattern[1]), 1.0);
    double on = 0.0;
    for (const Polyline& p : f.polylines) {
        ASSERT_GE(p.points.size(), 2u);
        on += std::hypot(p.points.back().x - p.points.front().x, p.points.back().y - p.points.front().y);
    }
    EXPECT_NEAR(on / length, pattern[0] / (pattern[0] + pattern[1]), 0.05);
    // Axes and ticks are butt-capped segments; the SVG has the dashed line as one polyline.
    EXPECT_GE(f.segments.size(), 4u);
    for (const Segment& s : f.segments) EXPECT_EQ(s.cap, LineCap::Butt);
    const XmlDocument svg = parseXml(plotSvg(layout));
    ASSERT_EQ(svg.error, "");
    const auto series = elementsNamed(svg, "polyline", "series");
    ASSERT_EQ(series.size(), 1u);
    EXPECT_EQ(series[0]->attributes.at("stroke-dasharray"), "5.25 4.5");
    // Dots are 0.01 px dashes in the SVG (renderers drop zero-length ones), the period kept.
    spec.series[0].dash = Dash::DashDot;
    const XmlDocument dashDotSvg = parseXml(plotSvg(spec));
    const auto dashDot = elementsNamed(dashDotSvg, "polyline", "series");
    ASSERT_EQ(dashDot.size(), 1u);
    EXPECT_EQ(dashDot[0]->attributes.at("stroke-dasharray"), "5.25 4 0.01 3.99");
}

TEST(PlotLayoutTest, RejectsBadSpecs) {
    PlotSpec spec;
    spec.series = {PlotSeries{"packing fraction", {0, 1, 2}, {1, 2}}};
    try {
        layoutPlot(spec);
        FAIL() << "no exception";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("packing fraction"), std::string::npos) << e.what();
    }
    PlotSpec small;
    small.width = 10;
    EXPECT_THROW(layoutPlot(small), std::invalid_argument);
    PlotSpec limits;
    limits.xMin = 2.0, limits.xMax = 1.0;
    EXPECT_THROW(layoutPlot(limits), std::invalid_argument);
    PlotSpec log;
    log.logY = true;
    log.yMin = 0.0;
    EXPECT_THROW(layoutPlot(log), std::invalid_argument);
    PlotSpec nan;
    nan.yMax = NAN;
    EXPECT_THROW(layoutPlot(nan), std::invalid_argument);
    EXPECT_NO_THROW(layoutPlot(PlotSpec{})) << "an empty plot is fine";
}

// ------------------------------------------------------------------------------ SVG

TEST(PlotSvgTest, IsWellFormedWithOneSvgRoot) {
    for (const PlotSpec& spec : {freeFallSpec(), decaySpec(), PlotSpec{}}) {
        const std::string svg = plotSvg(spec);
        const XmlDocument doc = parseXml(svg);
        ASSERT_EQ(doc.error, "") << svg.substr(0, 2000);
        ASSERT_FALSE(doc.elements.empty());
        const XmlElement& root = doc.elements.front();
        EXPECT_EQ(root.name, "svg");
        EXPECT_EQ(root.depth, 0);
        EXPECT_EQ(root.attributes.at("xmlns"), "http://www.w3.org/2000/svg");
        EXPECT_EQ(root.attributes.at("version"), "1.1");
        EXPECT_EQ(root.attributes.at("width"), std::to_string(spec.width));
        EXPECT_EQ(root.attributes.at("viewBox"),
                  "0 0 " + std::to_string(spec.width) + " " + std::to_string(spec.height));
        for (const XmlElement* t : elementsNamed(doc, "text"))
            EXPECT_EQ(t->attributes.at("font-family"), "DejaVu Sans, sans-serif");
    }
}

TEST(PlotSvgTest, OnePolylinePerSeriesRun) {
    for (const PlotSpec& spec : {freeFallSpec(), decaySpec()}) {
        const PlotLayout layout = layoutPlot(spec);
        const XmlDocument doc = parseXml(plotSvg(layout));
        ASSERT_EQ(doc.error, "");
        const auto runs = strokesOf(layout, PlotStroke::Role::Series);
        const auto polylines = elementsNamed(doc, "polyline", "series");
        ASSERT_EQ(polylines.size(), runs.size());
        EXPECT_GE(runs.size(), spec.series.size());
        // The same pixel coordinates (two decimals) in the same order.
        for (std::size_t k = 0; k < runs.size(); ++k) {
            std::istringstream points(polylines[k]->attributes.at("points"));
            std::vector<Point> parsed;
            double x, y;
            char comma;
            while (points >> x >> comma >> y) parsed.push_back({x, y});
            ASSERT_EQ(parsed.size(), std::max<std::size_t>(2, runs[k]->points.size()));
            for (std::size_t j = 0; j < runs[k]->points.size(); ++j) {
                EXPECT_NEAR(parsed[j].x, runs[k]->points[j].x, 0.006);
                EXPECT_NEAR(parsed[j].y, runs[k]->points[j].y, 0.006);
            }
        }
    }
    // Three runs of a series broken by non-positive values on a log axis: three polylines.
    PlotSpec broken;
    broken.logY = true;
    broken.series = {PlotSeries{"", {0, 1, 2, 3, 4, 5, 6, 7}, {1, 2, 0, 3, 4, -1, 5, 6}}};
    const XmlDocument brokenSvg = parseXml(plotSvg(broken));
    EXPECT_EQ(elementsNamed(brokenSvg, "polyline", "series").size(), 3u);
}

std::multiset<std::string> frameTexts(const Frame& f) {
    std::multiset<std::string> out;
    for (const Label& l : f.labels) out.insert(l.text);
    return out;
}

std::multiset<std::string> svgTexts(const XmlDocument& doc) {
    std::multiset<std::string> out;
    for (const XmlElement* t : elementsNamed(doc, "text")) out.insert(t->text);
    return out;
}

TEST(PlotSvgTest, TextsMatchTheFrameLabels) {
    const PlotSpec fall = freeFallSpec();
    const PlotLayout layout = layoutPlot(fall);
    const Frame f = plotFrame(layout);
    const XmlDocument doc = parseXml(plotSvg(layout));
    ASSERT_EQ(doc.error, "");
    EXPECT_EQ(svgTexts(doc), frameTexts(f));
    const std::multiset<std::string> texts = frameTexts(f);
    for (const std::string& s :
         {std::string("0.00"), std::string("0.02"), std::string("0.10"), kMinus + "0.4", std::string("t (s)"),
          std::string("v (m/s)"), std::string("centre of mass"), "free fall " + kMinus + "g t"})
        EXPECT_EQ(texts.count(s), 1u) << s;
    // Tick labels are exactly the axes' labels, in both.
    std::multiset<std::string> ticks;
    for (const std::string& s : layout.x.labels) ticks.insert(s);
    for (const std::string& s : layout.y.labels) ticks.insert(s);
    std::multiset<std::string> svgTicks;
    for (const char* cls : {"x-tick", "y-tick"})
        for (const XmlElement* t : elementsNamed(doc, "text", cls)) svgTicks.insert(t->text);
    EXPECT_EQ(svgTicks, ticks);

    const PlotSpec decay = decaySpec();
    const Frame g = plotFrame(decay);
    const XmlDocument logDoc = parseXml(plotSvg(decay));
    ASSERT_EQ(logDoc.error, "");
    EXPECT_EQ(svgTexts(logDoc), frameTexts(g));
    for (const std::string& s :
         {powerOfTenLabel(-4), powerOfTenLabel(-2), powerOfTenLabel(0), std::string("bottom removed")})
        EXPECT_EQ(frameTexts(g).count(s), 1u) << s;
}

TEST(PlotSvgTest, EscapesMarkupInLabels) {
    PlotSpec spec = freeFallSpec();
    spec.title = "a <b> & \"c\" 'd'";
    spec.series[0].label = "x<&>y";
    const std::string svg = plotSvg(spec);
    const XmlDocument doc = parseXml(svg);
    ASSERT_EQ(doc.error, "");
    EXPECT_EQ(svg.find("<b>"), std::string::npos);
    EXPECT_NE(svg.find("a &lt;b&gt; &amp; &quot;c&quot; &apos;d&apos;"), std::string::npos);
    EXPECT_NE(svg.find("x&lt;&amp;&gt;y"), std::string::npos);
    EXPECT_EQ(elementsNamed(doc, "title").at(0)->text, spec.title);
    EXPECT_EQ(elementsNamed(doc, "text", "title").at(0)->text, spec.title);
    EXPECT_EQ(svgTexts(doc), frameTexts(plotFrame(spec)));
}

TEST(PlotSvgTest, ControlCharactersAndBadUtf8BecomeSafeText) {
    PlotSpec spec;
    spec.title = "two\nlines\x01 and bad \xFF utf-8";
    const XmlDocument doc = parseXml(plotSvg(spec));
    ASSERT_EQ(doc.error, "");
    const std::string title = elementsNamed(doc, "text", "title").at(0)->text;
    EXPECT_EQ(title, "two lines  and bad \xEF\xBF\xBD utf-8");
    EXPECT_EQ(frameTexts(plotFrame(spec)).count(title), 1u) << "the same text in the Frame";
}

TEST(PlotSvgTest, WritesTheFileAtomicallyAndNamesItOnError) {
    const grainreel::test::TempDir temp("grainreel-plot");
    const std::filesystem::path& dir = temp.path();
    const std::string path = (dir / "fig2.svg").string();
    const PlotSpec spec = freeFallSpec();
    writePlotSvg(path, spec);
    std::ifstream in(path, std::ios::binary);
    const std::string written((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(written, plotSvg(spec));
    EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()), 1)
        << "no temporary file left";
    const std::string bad = (dir / "no-such-dir" / "fig.svg").string();
    try {
        writePlotSvg(bad, spec);
        FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
}

// ------------------------------------------------------------------- Frame, rendered

/// Ink bounds (pixels darker than mid-grey) of an image.
struct Ink {
    int x0 = 1 << 30, x1 = -1, y0 = 1 << 30, y1 = -1;
};
Ink inkBounds(const Image& image) {
    Ink ink;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
            if (image.at(x, y).r < 128) {
                ink.x0 = std::min(ink.x0, x), ink.x1 = std::max(ink.x1, x);
                ink.y0 = std::min(ink.y0, y), ink.y1 = std::max(ink.y1, y);
            }
    return ink;
}

TEST(PlotTextTest, WidthsAreTheRenderersOwn) {
    // A label anchored at its right end at x is drawn where one anchored at its left end at
    // x - textWidth is: the layout's width is the renderer's, kerning ("AV", "To") included.
    Renderer renderer;
    for (const std::string& text : {std::string("AVATAR To Ty"), std::string("ω r (m/s)"), powerOfTenLabel(-12),
                                    std::string("collisions per ms"), kMinus + "0.25"}) {
        for (int size : {11, 16, 33}) {
            const auto drawn = [&](Point at, Anchor anchor) {
                Frame f;
                f.width = 400;
                f.height = 60;
                f.view = {0, 0, 400, 60};
                f.labels.push_back({text, at, true, double(size), Rgba{0, 0, 0, 255}, anchor});
                return renderer.render(f);
            };
            const Image right = drawn({390, 5}, Anchor::TopRight);
            const Image left = drawn({390 - textWidth(text, size), 5}, Anchor::TopLeft);
            EXPECT_TRUE(right.pixels == left.pixels) << text << " at " << size << " px";
        }
    }
}

TEST(PlotTextTest, WidthsMatchTheRenderer) {
    // textWidth against the ink of the rendered label: the ink lies within the advance box,
    // short of it by at most the side bearings.
    Renderer renderer;
    for (const std::string& text : {std::string("0.02"), std::string("centre of mass"), powerOfTenLabel(-3),
                                    kMinus + "0.4", std::string("E / E\xE2\x82\x80"), std::string("t (s)")}) {
        for (int size : {11, 13, 16}) {
            Frame f;
            f.width = 300;
            f.height = 40;
            f.view = {0, 0, 300, 40};
            f.labels.push_back({text, {10, 5}, true, double(size)});
            const Ink ink = inkBounds(renderer.render(f));
            ASSERT_GE(ink.x1, 0) << text;
            const double w = textWidth(text, size);
            EXPECT_GE(ink.x0, 10 - 1) << text;
            EXPECT_LE(ink.x1 + 1, 10 + w + 2.0) << text << " at " << size;
            EXPECT_GE(ink.x1 + 1, 10 + w - 0.25 * size) << text << " at " << size;
        }
    }
}

TEST(PlotTextTest, SubAndSuperscriptsAreRunsAtASmallerSizeOnShiftedBaselines) {
    const std::vector<TextRun> runs = textRuns("V_{z} (m/s)");
    ASSERT_EQ(runs.size(), 3u);
    EXPECT_EQ(runs[0].text, "V");
    EXPECT_EQ(runs[1].text, "z");
    EXPECT_EQ(runs[1].script, -1);
    EXPECT_EQ(runs[2].text, " (m/s)");
    EXPECT_EQ(textRuns("10^{-3}")[1].script, 1);
    // Without braces '_' and '^' are themselves (file names, "a^b").
    ASSERT_EQ(textRuns("fig1b_cracks a^b").size(), 1u);
    EXPECT_EQ(textRuns("fig1b_cracks a^b")[0].text, "fig1b_cracks a^b");
    EXPECT_EQ(textWidth("V_{z}", 16), textWidth("V", 16) + textWidth("z", scriptPixelSize(16)));

    PlotSpec spec;
    spec.width = 320;
    spec.height = 240;
    spec.yLabel = "V_{z} (m/s)";
    spec.series.push_back({"", {0, 1}, {0, 1}});
    const PlotLayout layout = layoutPlot(spec);
    const Frame f = plotFrame(layout);
    const Label *v = nullptr, *z = nullptr, *unit = nullptr;
    for (const Label& l : f.labels) {
        if (l.text == "V") v = &l;
        if (l.text == "z") z = &l;
        if (l.text == " (m/s)") unit = &l;
    }
    ASSERT_TRUE(v && z && unit);
    EXPECT_LT(z->size, v->size);
    EXPECT_EQ(z->size, double(scriptPixelSize(int(v->size))));
    EXPECT_EQ(unit->size, v->size);
    EXPECT_GT(z->position.x, v->position.x);
    EXPECT_GT(unit->position.x, z->position.x);
    // The subscript's baseline is below the letter's: top + ascender lower by scriptShiftPixels.
    EXPECT_NE(z->position.y, v->position.y);
    const std::string svg = plotSvg(layout);
    EXPECT_NE(svg.find("V<tspan dy=\"" + std::to_string(scriptShiftPixels(int(v->size), -1)) + "\" font-size=\"" +
                       std::to_string(scriptPixelSize(int(v->size))) + "\">z</tspan><tspan dy=\"-"),
              std::string::npos)
        << svg;
}

/// Two crossing diagonals: every corner of the axes has data in it.
PlotSpec crossSpec() {
    PlotSpec spec;
    spec.width = 360;
    spec.height = 240;
    spec.xLabel = "t (s)";
    spec.yLabel = "V_{z}, \xCF\x89 r (m/s)";
    PlotSeries up{"#371 V_{z}"}, down{"#371 \xCF\x89 r"};
    for (int k = 0; k <= 40; ++k) {
        up.x.push_back(k / 40.0), up.y.push_back(k / 40.0);
        down.x.push_back(k / 40.0), down.y.push_back(1.0 - k / 40.0);
    }
    down.markers = true;
    spec.series = {up, down};
    return spec;
}

TEST(PlotLayoutTest, LegendGoesOutsideWhereEveryCornerHasData) {
    const PlotLayout layout = layoutPlot(crossSpec());
    ASSERT_TRUE(layout.legend);
    EXPECT_GT(layout.legend->left, layout.axes.right) << "beside the axes";
    EXPECT_LE(layout.legend->right, layout.width);
    EXPECT_TRUE(strokesOf(layout, PlotStroke::Role::LegendFrame).empty()) << "it covers nothing";
    // A corner asked for is kept, covering data or not.
    PlotSpec corner = crossSpec();
    corner.legendPosition = LegendPosition::TopRight;
    EXPECT_LT(layoutPlot(corner).legend->right, layoutPlot(corner).axes.right);
}

TEST(PlotPdfTest, WritesAPdfOfThePhysicalSizeAndNamesTheFileOnError) {
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("grainreel-pdf-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    PlotSpec spec = crossSpec();
    spec.width = 1020, spec.height = 780, spec.dpi = 300.0;  // 3.4 x 2.6 in
    writePlotPdf((dir / "a.pdf").string(), spec);
    std::ifstream in(dir / "a.pdf", std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(bytes.substr(0, 5), "%PDF-");
    EXPECT_NE(bytes.find("244.8 187.2"), std::string::npos) << "MediaBox of 3.4 x 2.6 in, in points";
    EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()), 1)
        << "no temporary left";
    try {
        writePlotPdf((dir / "missing" / "b.pdf").string(), spec);
        ADD_FAILURE() << "no error";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("b.pdf"), std::string::npos) << e.what();
    }
    std::filesystem::remove_all(dir);
}

TEST(PlotFrameTest, IsTheImageInPixelsWithYUp) {
    const PlotLayout layout = layoutPlot(freeFallSpec());
    const Frame f = plotFrame(layout);
    EXPECT_EQ(f.width, 400);
    EXPECT_EQ(f.height, 300);
    const PixelFromWorld t = pixelFromWorld(f);
    EXPECT_DOUBLE_EQ(t.scale, 1.0);
    EXPECT_DOUBLE_EQ(t.offsetX, 0.0);
    EXPECT_DOUBLE_EQ(t.offsetY, 300.0);
    // The axes box is where the layout says: its frame line is dark in the rendering.
    Renderer renderer;
    const Image image = renderer.render(f);
    const int left = int(layout.axes.left), top = int(layout.axes.top), bottom = int(layout.axes.bottom);
    EXPECT_LT(image.at(left, (top + bottom) / 2).r, 60);
    EXPECT_LT(image.at(int(layout.axes.right), (top + bottom) / 2).r, 60);
    EXPECT_LT(image.at(left + 30, bottom).r, 60);
    EXPECT_EQ(image.at(left - 2, (top + bottom) / 2).r, 255) << "outside the box, between tick labels";
}

class GoldenPlotTest : public testing::Test {
protected:
    Renderer renderer;  // Auto: OSMesa here
};

TEST_F(GoldenPlotTest, LinearWithFreeFallLine) {
    expectMatchesGolden(renderer.render(plotFrame(freeFallSpec())), "plot-free-fall", kShapes);
}

TEST_F(GoldenPlotTest, LogLinearFourDecades) {
    expectMatchesGolden(renderer.render(plotFrame(decaySpec())), "plot-log-decay", kShapes);
}

TEST_F(GoldenPlotTest, SubscriptsAndLegendBesideTheAxes) {
    expectMatchesGolden(renderer.render(plotFrame(crossSpec())), "plot-subscripts-legend-outside", kShapes);
}

}  // namespace
}  // namespace grainreel::render
