/// Scene files (TOML) -> validated SceneSpec. Each key's name, default and range come from its row
/// of the schema table (scene/Schema.hpp), which also writes docs/scene.md's key tables; the rules
/// across keys are the code here. Pattern (pbrt): read everything into a plain spec, collect every
/// problem with its source location, then fail once with the whole list.

#include "scene/SceneParser.hpp"
#include "scene/Limits.hpp"
#include "scene/OverrideValue.hpp"
#include "scene/Schema.hpp"
#include "scene/TomlText.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cassert>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <span>
#include <sstream>
#include <typeindex>
#include <utility>

namespace grainreel::scene {

namespace {

constexpr std::int64_t kSupportedVersion = 1;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::int64_t kIntMax = std::numeric_limits<int>::max();
constexpr std::int64_t kInt64Max = std::numeric_limits<std::int64_t>::max();

// ---------------------------------------------------------------------------------------------
// Formatting helpers

const char* typeName(toml::node_type type) {
    switch (type) {
    case toml::node_type::table: return "table";
    case toml::node_type::array: return "array";
    case toml::node_type::string: return "string";
    case toml::node_type::integer: return "integer";
    case toml::node_type::floating_point: return "float";
    case toml::node_type::boolean: return "boolean";
    case toml::node_type::date: return "date";
    case toml::node_type::time: return "time";
    case toml::node_type::date_time: return "date-time";
    case toml::node_type::none: return "nothing";
    }
    return "?";
}

/// "string \"abc\"", "float 2.5", "table": what the user wrote, for "expected X, got Y".
std::string describeValue(const toml::node& node) {
    std::string text = typeName(node.type());
    if (auto v = node.as_integer()) return text + " " + std::to_string(v->get());
    if (auto v = node.as_floating_point()) return text + " " + formatReal(v->get());
    if (auto v = node.as_boolean()) return text + (v->get() ? " true" : " false");
    if (auto v = node.as_string()) return text + " " + tomlString(v->get());
    return text;
}

/// Text the user gave (a --set key path or value) as a message quotes it: the first 80 bytes and
/// "...", cut before a UTF-8 continuation byte, so that a huge argument gives a short message.
std::string shortText(std::string_view text) {
    constexpr std::size_t kShown = 80;
    if (text.size() <= kShown) return std::string(text);
    std::size_t cut = kShown;
    while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
    return std::string(text.substr(0, cut)) + "...";
}

std::string joinLines(const std::vector<std::string>& lines) {
    std::string text;
    for (const auto& line : lines) {
        if (!text.empty()) text += '\n';
        text += line;
    }
    return text;
}

/// TOML bare-key characters; --set key paths use only these, split by '.'.
bool isBareKey(std::string_view segment) {
    if (segment.empty()) return false;
    return std::all_of(segment.begin(), segment.end(), [](char c) {
        return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    });
}

/// [A-Za-z_][A-Za-z0-9_./-]*: a --set value that may stand for a string without quotes.
bool isBareWord(std::string_view text) {
    if (text.empty()) return false;
    auto isAlpha = [](char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; };
    if (!isAlpha(text.front())) return false;
    return std::all_of(text.begin() + 1, text.end(), [&](char c) {
        return isAlpha(c) || (c >= '0' && c <= '9') || c == '.' || c == '/' || c == '-';
    });
}

std::vector<std::string> splitKeyPath(std::string_view path) {
    std::vector<std::string> segments;
    std::size_t start = 0;
    while (true) {
        std::size_t dot = path.find('.', start);
        segments.emplace_back(path.substr(start, dot == std::string_view::npos ? dot : dot - start));
        if (dot == std::string_view::npos) break;
        start = dot + 1;
    }
    return segments;
}

std::string_view trim(std::string_view text) {
    const char* space = " \t\r\n";
    std::size_t first = text.find_first_not_of(space);
    if (first == std::string_view::npos) return {};
    std::size_t last = text.find_last_not_of(space);
    return text.substr(first, last - first + 1);
}

// ---------------------------------------------------------------------------------------------
// Limits checked before toml++ sees the text

// toml++ 3.3.0 builds the tables of a [header] or dotted key by recursion and frees them the same
// way, so a header of 60,000 segments exhausts the stack; its own limit (TOML_MAX_NESTED_VALUES,
// 256) covers nested arrays and inline tables only. The scenes of docs/scene.md nest at most 3 key
// segments and 2 levels of values, so these limits leave a factor of 20 or more, and with them
// toml++'s recursion stays under 200 frames (header, dotted key and values added up).
constexpr std::size_t kMaxKeySegments = 64;
constexpr std::size_t kMaxNesting = 64;
// The paper's scenes are a few kB; 10^5 per-particle diameters take about 1 MB. A file past this
// belongs in a [start] file, and the limit keeps toml++'s node tree (about 100 B per value) within
// a few hundred MB.
constexpr std::size_t kMaxSceneBytes = std::size_t{8} << 20;
// Command-line key paths: 64 segments of up to 16 characters are far beyond any schema key.
constexpr std::size_t kMaxKeyPathLength = 1024;

/// A problem of the text itself, found before TOML parsing: 1-based line and column (in code
/// points) and the message, "problem (allowed: ...)".
struct TextProblem {
    std::uint32_t line = 1;
    std::uint32_t column = 1;
    std::string text;
};

/// The length of the UTF-8 sequence at text[at], or 0 when it is not valid UTF-8 (overlong
/// forms, surrogates and code points past U+10FFFF included; RFC 3629, section 4).
std::size_t utf8Length(std::string_view text, std::size_t at) {
    auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[i]); };
    const unsigned char lead = byte(at);
    if (lead < 0x80) return 1;
    std::size_t length = 0;
    unsigned char lo = 0x80, hi = 0xBF;  // the allowed range of the second byte
    if (lead >= 0xC2 && lead <= 0xDF)
        length = 2;
    else if (lead == 0xE0)
        length = 3, lo = 0xA0;
    else if (lead == 0xED)
        length = 3, hi = 0x9F;
    else if (lead >= 0xE1 && lead <= 0xEF)
        length = 3;
    else if (lead == 0xF0)
        length = 4, lo = 0x90;
    else if (lead == 0xF4)
        length = 4, hi = 0x8F;
    else if (lead >= 0xF1 && lead <= 0xF3)
        length = 4;
    else
        return 0;
    if (at + length > text.size()) return 0;
    if (byte(at + 1) < lo || byte(at + 1) > hi) return 0;
    for (std::size_t i = 2; i < length; ++i)
        if (byte(at + i) < 0x80 || byte(at + i) > 0xBF) return 0;
    return length;
}

/// The first NUL byte or invalid UTF-8 sequence: binary files end here, not in toml++.
std::optional<TextProblem> checkEncoding(std::string_view text) {
    std::uint32_t line = 1, column = 1;
    for (std::size_t at = 0; at < text.size();) {
        if (text[at] == '\0') return TextProblem{line, column, "not a text file: NUL byte (allowed: UTF-8 text)"};
        const std::size_t length = utf8Length(text, at);
        if (length == 0) {
            char byte[8];
            std::snprintf(byte, sizeof(byte), "0x%02X", static_cast<unsigned char>(text[at]));
            return TextProblem{line, column,
                               std::string("not UTF-8 text: invalid byte ") + byte + " (allowed: UTF-8 text)"};
        }
        if (text[at] == '\n')
            ++line, column = 1;
        else
            ++column;
        at += length;
    }
    return std::nullopt;
}

/// TOML bare-key characters (also the characters of numbers, dates and words like inf).
bool isBareKeyChar(char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
}

/// Counts key segments and nesting the way toml++ recurses over them, knowing only TOML's
/// lexical rules: strings, comments, and runs of "segment . segment". That is enough to bound
/// every key and value: a dotted run outside strings is either a key or a number or date (at most
/// 2 segments), and brackets outside strings balance in any valid file. In an invalid file the
/// counts may come out high; toml++ would reject such a file anyway.
class StructureScan {
public:
    explicit StructureScan(std::string_view text) : m_text(text) {}

    std::optional<TextProblem> run() {
        if (m_text.starts_with("\xEF\xBB\xBF")) m_at = 3;  // a byte-order mark
        while (m_at < m_text.size() && !m_problem) {
            const char c = m_text[m_at];
            if (c == ' ' || c == '\t') {
                ++m_at;  // whitespace may stand around the dots of a key: the run goes on
            } else if (c == '#') {
                endRun();
                while (m_at < m_text.size() && m_text[m_at] != '\n') ++m_at;
            } else if (c == '"' || c == '\'') {
                segment();
                skipString(c);
            } else if (isBareKeyChar(c)) {
                segment();
                while (m_at < m_text.size() && isBareKeyChar(m_text[m_at])) ++m_at;
            } else if (c == '.') {
                if (m_run == Run::None) m_dots = 0;
                ++m_dots;
                m_run = Run::Dot;
                if (m_dots + 1 > kMaxKeySegments)
                    fail("key of more than " + std::to_string(kMaxKeySegments) + " segments (allowed: at most " +
                         std::to_string(kMaxKeySegments) + " dot-separated segments per key or [table] header)");
                ++m_at;
            } else {
                symbol(c);
                ++m_at;
            }
        }
        return m_problem;
    }

private:
    enum class Run { None, Segment, Dot };

    /// A bare run or a string: continues a dotted run after a dot, else starts a new one.
    void segment() {
        if (m_run != Run::Dot) {
            endRun();
            m_dots = 0;
        }
        m_run = Run::Segment;
        m_afterEquals = false;
    }

    void endRun() {
        if (m_run != Run::None) m_lastRunDots = m_dots;
        m_run = Run::None;
        m_dots = 0;
    }

    void symbol(char c) {
        endRun();
        const bool afterEquals = std::exchange(m_afterEquals, false);
        if (c == '\n') {
            ++m_line;
            m_lineStart = m_at + 1;
        } else if (c == '=') {
            m_afterEquals = true;
            m_keyDots = m_lastRunDots;
        } else if (c == '[' || c == '{') {
            // A value under a dotted key sits one table deeper per dot.
            const std::size_t weight = 1 + (afterEquals ? m_keyDots : 0);
            m_open.push_back(weight);
            m_depth += weight;
            if (m_depth > kMaxNesting)
                fail("values nested more than " + std::to_string(kMaxNesting) + " levels deep (allowed: at most " +
                     std::to_string(kMaxNesting) +
                     " levels of arrays and inline tables, each segment of a dotted key counting one)");
        } else if ((c == ']' || c == '}') && !m_open.empty()) {
            m_depth -= m_open.back();
            m_open.pop_back();
        }
    }

    /// Skips a basic ("), literal ('), or multi-line string starting at m_at, counting lines.
    /// An unterminated string ends at the end of its line (single-line) or of the text.
    void skipString(char quote) {
        const std::string triple(3, quote);
        const bool escapes = quote == '"';
        if (m_text.compare(m_at, 3, triple) == 0) {
            m_at += 3;
            while (m_at < m_text.size()) {
                const char c = m_text[m_at];
                if (escapes && c == '\\') {
                    ++m_at;
                    if (m_at < m_text.size() && m_text[m_at] == '\n') newLine();
                    ++m_at;
                } else if (c == '\n') {
                    newLine();
                    ++m_at;
                } else if (m_text.compare(m_at, 3, triple) == 0) {
                    m_at += 3;
                    // Up to two quotes may stand right before the closing three: """a""""".
                    for (int extra = 0; extra < 2 && m_at < m_text.size() && m_text[m_at] == quote; ++extra) ++m_at;
                    return;
                } else {
                    ++m_at;
                }
            }
            return;
        }
        ++m_at;
        while (m_at < m_text.size() && m_text[m_at] != '\n') {
            const char c = m_text[m_at++];
            if (c == quote) return;
            if (escapes && c == '\\' && m_at < m_text.size() && m_text[m_at] != '\n') ++m_at;
        }
    }

    void newLine() {
        ++m_line;
        m_lineStart = m_at + 1;
    }

    void fail(std::string text) {
        // Columns count code points, as toml++'s do.
        std::string_view before = m_text.substr(m_lineStart, m_at - m_lineStart);
        auto column = static_cast<std::uint32_t>(
            1 + std::count_if(before.begin(), before.end(), [](char c) { return (c & 0xC0) != 0x80; }));
        m_problem = TextProblem{m_line, column, std::move(text)};
    }

    std::string_view m_text;
    std::size_t m_at = 0;
    std::uint32_t m_line = 1;
    std::size_t m_lineStart = 0;
    Run m_run = Run::None;
    std::size_t m_dots = 0;           ///< dots of the current run
    std::size_t m_lastRunDots = 0;    ///< dots of the run that ended last
    std::size_t m_keyDots = 0;        ///< dots of the key before the last '='
    bool m_afterEquals = false;       ///< nothing but whitespace since that '='
    std::vector<std::size_t> m_open;  ///< the weight of each open bracket
    std::size_t m_depth = 0;          ///< the sum of m_open
    std::optional<TextProblem> m_problem;
};

/// Everything toml++ must not see: a text too large, not UTF-8, with a NUL byte, a key of too
/// many segments or values nested too deep. The first such problem, or nothing.
std::optional<TextProblem> prescanText(std::string_view text) {
    if (text.size() > kMaxSceneBytes) {
        return TextProblem{1, 1,
                           "text of " + std::to_string(text.size()) + " bytes is too large (allowed: at most " +
                               std::to_string(kMaxSceneBytes) + " bytes; per-particle data belongs in a [start] file)"};
    }
    if (auto problem = checkEncoding(text)) return problem;
    return StructureScan(text).run();
}

/// Why a --set key path is refused, or nothing: bare keys separated by '.', within the limits.
std::optional<std::string> keyPathProblem(std::string_view path) {
    if (path.size() > kMaxKeyPathLength)
        return "key path of " + std::to_string(path.size()) + " characters is too long (allowed: at most " +
               std::to_string(kMaxKeyPathLength) + " characters)";
    const auto dots = static_cast<std::size_t>(std::count(path.begin(), path.end(), '.'));
    if (dots + 1 > kMaxKeySegments)
        return "key path of " + std::to_string(dots + 1) + " segments is too deep (allowed: at most " +
               std::to_string(kMaxKeySegments) + " segments)";
    return std::nullopt;
}

// ---------------------------------------------------------------------------------------------
// Ranges: each knows how to test a value and how to say what it allows

/// An interval of floats with open or closed ends; infinite ends are written "inf".
struct RealRange {
    double lo = -kInf;
    double hi = kInf;
    bool loOpen = true;
    bool hiOpen = true;
    const char* unit = "";  ///< SI unit for messages, "" for pure numbers

    /// NaN fails every comparison, so it is never contained.
    bool contains(double v) const {
        bool aboveLo = loOpen ? v > lo : v >= lo;
        bool belowHi = hiOpen ? v < hi : v <= hi;
        return aboveLo && belowHi;
    }
    std::string interval() const {
        auto end = [](double x) { return std::isinf(x) ? std::string(x > 0 ? "inf" : "-inf") : formatShort(x); };
        return std::string(loOpen ? "(" : "[") + end(lo) + ", " + end(hi) + (hiOpen ? ")" : "]");
    }
    std::string describe() const {
        std::string text = "float in " + interval();
        if (*unit) text += std::string(", unit ") + unit;
        return text;
    }
};

RealRange positive(const char* unit) { return {0.0, kInf, true, true, unit}; }
RealRange nonNegative(const char* unit) { return {0.0, kInf, false, true, unit}; }
RealRange finite(const char* unit) { return {-kInf, kInf, true, true, unit}; }

struct IntRange {
    std::int64_t lo = std::numeric_limits<std::int64_t>::min();
    std::int64_t hi = kInt64Max;

    bool contains(std::int64_t v) const { return v >= lo && v <= hi; }
    std::string describe() const {
        if (hi == kInt64Max) return "integer >= " + std::to_string(lo);
        return "integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    }
};

// ---------------------------------------------------------------------------------------------
// Diagnostics: locations and the collected problems

/// Where a problem is: "FILE:LINE" for the scene file, "--set key.path" for an override.
struct Location {
    std::string text;
    bool fromOverride = false;
    std::uint32_t line = 0;  ///< for sorting file problems into reading order
    std::uint32_t column = 0;
};

/// Collects every problem of one scene and maps TOML nodes to locations.
class Diagnostics {
public:
    explicit Diagnostics(std::string fileName) : m_fileName(std::move(fileName)) {}

    /// Nodes from the file carry the file name as source path; nodes parsed from a --set value
    /// carry "--set key.path"; tables that --set created carry nothing and are looked up.
    Location locate(const toml::node* node) const {
        if (node) {
            if (auto it = m_created.find(node); it != m_created.end()) return {it->second, true, 0};
            const auto& source = node->source();
            if (source.path && *source.path != m_fileName) return {*source.path, true, 0};
            if (source.begin.line > 0) return fileLine(source.begin.line, source.begin.column);
        }
        return fileLine(1, 1);
    }
    /// Prefer the key's own line (a value may start lines later, e.g. a multi-line array), unless
    /// --set replaced the file's value: the key keeps the file's line, the value is the override's.
    Location locate(const toml::key& key, const toml::node* value) const {
        if (value && fromOverride(*value)) return locate(value);
        const auto& source = key.source();
        if (source.path && *source.path == m_fileName && source.begin.line > 0)
            return fileLine(source.begin.line, source.begin.column);
        return locate(value);
    }

    void noteCreated(const toml::node* node, std::string label) { m_created[node] = std::move(label); }
    bool fromOverride(const toml::node& node) const {
        const auto& source = node.source();
        return m_created.contains(&node) || (source.path && *source.path != m_fileName);
    }

    /// One problem: "WHERE: key.path: problem (allowed: ...)".
    void report(const Location& where, std::string_view keyPath, std::string_view problem, std::string_view allowed) {
        std::string text = where.text + ": " + std::string(keyPath) + ": " + std::string(problem);
        if (!allowed.empty()) text += " (allowed: " + std::string(allowed) + ")";
        m_problems.push_back({where, std::move(text)});
    }

    bool empty() const { return m_problems.empty(); }

    /// File problems in reading order, then override problems in the order given.
    std::vector<std::string> sortedProblems() const {
        auto sorted = m_problems;
        std::stable_sort(sorted.begin(), sorted.end(), [](const Entry& a, const Entry& b) {
            if (a.where.fromOverride != b.where.fromOverride) return !a.where.fromOverride;
            if (a.where.line != b.where.line) return a.where.line < b.where.line;
            return a.where.column < b.where.column;
        });
        std::vector<std::string> lines;
        for (auto& entry : sorted) lines.push_back(entry.text);
        return lines;
    }

private:
    Location fileLine(std::uint32_t line, std::uint32_t column) const {
        return {m_fileName + ":" + std::to_string(line), false, line, column};
    }

    struct Entry {
        Location where;
        std::string text;
    };
    std::string m_fileName;
    std::map<const toml::node*, std::string> m_created;
    std::vector<Entry> m_problems;
};

/// Refuses a key whose value makes more than `limit` of something (frames, samples, dumps):
/// "KEY: value V gives N WHAT (HOW) (allowed: at most LIMIT WHAT: ALLOWED)".
void checkCount(Diagnostics& diag, const Location& where, std::string_view keyPath, double value, double count,
                double limit, std::string_view what, std::string_view how, const std::string& allowed) {
    if (!(count > limit)) return;
    diag.report(where, keyPath,
                "value " + formatShort(value) + " gives " + formatShort(count) + " " + std::string(what) + " (" +
                    std::string(how) + ")",
                "at most " + formatShort(limit) + " " + std::string(what) + ": " + allowed);
}

// ---------------------------------------------------------------------------------------------
// TableReader: typed, range-checked reads that remember which keys were consumed

/// The result of reading one key: the value (the default when absent or invalid), whether the
/// key was present, whether it passed its checks, and where it is (for cross-field messages).
template <class T>
struct Field {
    T value{};
    bool given = false;
    bool ok = true;  ///< false when a problem was reported for this key
    Location where;
};

/// Reads one TOML table. Every read marks its key consumed; finish() reports the rest as unknown,
/// naming the keys this table does know. An absent table reads as empty, so callers need no
/// special case: every key then takes its default.
class TableReader {
public:
    TableReader(const toml::table* table, std::string path, Location where, Diagnostics& diag)
        : m_table(table ? table : &emptyTable()), m_present(table != nullptr), m_path(std::move(path)),
          m_where(std::move(where)), m_diag(diag) {}

    bool present() const { return m_present; }
    const Location& where() const { return m_where; }
    std::string pathOf(std::string_view key) const {
        return m_path.empty() ? std::string(key) : m_path + "." + std::string(key);
    }

    /// The key's location, or the table's when the key is absent.
    Location locationOf(std::string_view key) const {
        auto it = m_table->find(key);
        return it == m_table->end() ? m_where : m_diag.locate(it->first, &it->second);
    }

    /// Marks the key consumed and returns its node (nullptr when absent), for mixed-type keys.
    const toml::node* node(std::string_view key) {
        noteKnown(key);
        return m_table->get(key);
    }

    /// A sub-table; reports a problem when the key holds something else.
    TableReader table(std::string_view key) {
        const toml::node* n = node(key);
        if (n && !n->is_table()) {
            m_diag.report(m_diag.locate(n), pathOf(key), "expected a table, got " + describeValue(*n),
                          "table [" + pathOf(key) + "]");
            n = nullptr;
        }
        return TableReader(n ? n->as_table() : nullptr, pathOf(key), n ? m_diag.locate(n) : m_where, m_diag);
    }

    /// A float; integers are accepted (duration = 1 means 1.0).
    Field<double> real(std::string_view key, double fallback, const RealRange& range) {
        Field<double> field{fallback, false, true, locationOf(key)};
        const toml::node* n = node(key);
        if (!n) return field;
        field.given = true;
        field.ok = readReal(*n, pathOf(key), range, field.value);
        if (!field.ok) field.value = fallback;
        return field;
    }

    /// A key that holds either one word or a number (integers accepted), as run.tc = "auto"
    /// or run.remove_bottom_at = "never". A wrong type or another word is reported against
    /// `allowed`; the number's range is the caller's to check.
    struct WordOrReal {
        bool word = false;             ///< the word was given
        std::optional<double> number;  ///< a number was given
        Location where;
    };
    WordOrReal wordOrReal(std::string_view key, std::string_view word, const std::string& allowed) {
        WordOrReal field{false, std::nullopt, locationOf(key)};
        const toml::node* n = node(key);
        if (!n) return field;
        if (auto s = n->as_string()) {
            if (s->get() == word)
                field.word = true;
            else
                m_diag.report(field.where, pathOf(key), "unknown value " + tomlString(s->get()), allowed);
        } else if (auto f = n->as_floating_point()) {
            field.number = f->get();
        } else if (auto i = n->as_integer()) {
            field.number = static_cast<double>(i->get());
        } else {
            m_diag.report(field.where, pathOf(key),
                          "expected a float or \"" + std::string(word) + "\", got " + describeValue(*n), allowed);
        }
        return field;
    }

    /// An integer; floats are rejected, even 2.0, so that a typo never truncates silently.
    Field<std::int64_t> integer(std::string_view key, std::int64_t fallback, const IntRange& range) {
        Field<std::int64_t> field{fallback, false, true, locationOf(key)};
        const toml::node* n = node(key);
        if (!n) return field;
        field.given = true;
        auto v = n->as_integer();
        if (!v) {
            typeProblem(*n, pathOf(key), "an integer", range.describe());
            field.ok = false;
        } else if (!range.contains(v->get())) {
            m_diag.report(field.where, pathOf(key), "value " + std::to_string(v->get()) + " is out of range",
                          range.describe());
            field.ok = false;
        } else {
            field.value = v->get();
        }
        return field;
    }

    Field<bool> boolean(std::string_view key, bool fallback) {
        Field<bool> field{fallback, false, true, locationOf(key)};
        const toml::node* n = node(key);
        if (!n) return field;
        field.given = true;
        if (auto v = n->as_boolean()) {
            field.value = v->get();
        } else {
            typeProblem(*n, pathOf(key), "a boolean", "true or false");
            field.ok = false;
        }
        return field;
    }

    /// A simple key of the schema (scene/Schema.hpp): its name, default and range from its row.
    Field<double> real(const SchemaKey& row) { return real(row, row.realDefault); }
    /// Same, with the default of another key (per-wall materials inherit from [material.wall]).
    Field<double> real(const SchemaKey& row, double fallback) {
        assert(row.type == KeyType::Float && "TableReader::real: not a float row");
        return real(row.key, fallback, RealRange{row.lo, row.hi, row.loOpen, row.hiOpen, row.unit.c_str()});
    }
    Field<std::int64_t> integer(const SchemaKey& row) { return integer(row, row.intDefault); }
    /// Same, with a default that depends on other keys (a figure sized in pixels).
    Field<std::int64_t> integer(const SchemaKey& row, std::int64_t fallback) {
        assert(row.type == KeyType::Integer && "TableReader::integer: not an integer row");
        return integer(row.key, fallback, IntRange{row.intLo, row.intHi});
    }
    Field<bool> boolean(const SchemaKey& row) {
        assert(row.type == KeyType::Boolean && "TableReader::boolean: not a boolean row");
        return boolean(row.key, row.boolDefault);
    }
    Field<std::string> string(const SchemaKey& row) {
        assert(row.type == KeyType::String && "TableReader::string: not a string row");
        return string(row.key, row.stringDefault, row.choices);
    }

    /// A string; with `choices`, one of them.
    Field<std::string> string(std::string_view key, std::string fallback,
                              std::span<const std::string_view> choices = {}) {
        Field<std::string> field{std::move(fallback), false, true, locationOf(key)};
        const toml::node* n = node(key);
        if (!n) return field;
        field.given = true;
        std::string allowed = choices.empty() ? "a string" : choiceList(choices);
        auto v = n->as_string();
        if (!v) {
            typeProblem(*n, pathOf(key), "a string", allowed);
            field.ok = false;
        } else if (!choices.empty() && std::find(choices.begin(), choices.end(), v->get()) == choices.end()) {
            m_diag.report(field.where, pathOf(key), "unknown value " + tomlString(v->get()), allowed);
            field.ok = false;
        } else {
            field.value = v->get();
        }
        return field;
    }

    /// The array under `key` for the array readers: nullptr when the key is absent, or when it
    /// holds no array (reported, field.ok = false); marks the field given when present.
    template <class T>
    const toml::array* arrayOf(std::string_view key, Field<T>& field, const std::string& allowed) {
        const toml::node* n = node(key);
        if (!n) return nullptr;
        field.given = true;
        const toml::array* array = n->as_array();
        if (!array) {
            typeProblem(*n, pathOf(key), "an array", allowed);
            field.ok = false;
        }
        return array;
    }

    /// key[i], as messages name an element.
    std::string elementPath(std::string_view key, std::size_t i) { return pathOf(key) + "[" + std::to_string(i) + "]"; }

    /// An array of floats, each in `range`; with `length`, exactly that many. Problems in single
    /// elements are reported at the element, as key[i].
    Field<std::vector<double>> realArray(std::string_view key, std::vector<double> fallback, const RealRange& range,
                                         std::optional<std::size_t> length = {}) {
        Field<std::vector<double>> field{fallback, false, true, locationOf(key)};
        const std::string allowed =
            "array of " + (length ? std::to_string(*length) + " " : std::string()) + "floats, each " + range.describe();
        const toml::array* array = arrayOf(key, field, allowed);
        if (!array) return field;
        if (length && array->size() != *length) {
            m_diag.report(field.where, pathOf(key),
                          "expected " + std::to_string(*length) + " elements, got " + std::to_string(array->size()),
                          allowed);
            field.ok = false;
        }
        std::vector<double> values;
        for (std::size_t i = 0; i < array->size(); ++i) {
            double v = 0.0;
            if (readReal((*array)[i], elementPath(key, i), range, v))
                values.push_back(v);
            else
                field.ok = false;
        }
        field.value = field.ok ? std::move(values) : std::move(fallback);
        return field;
    }

    /// An array of integers, each in `range`; problems in single elements are reported at the
    /// element, as key[i]. `allowed` describes the whole array for messages.
    Field<std::vector<std::int64_t>> intArray(std::string_view key, const IntRange& range, const std::string& allowed) {
        Field<std::vector<std::int64_t>> field{{}, false, true, locationOf(key)};
        const toml::array* array = arrayOf(key, field, allowed);
        if (!array) return field;
        std::vector<std::int64_t> values;
        for (std::size_t i = 0; i < array->size(); ++i) {
            const toml::node& element = (*array)[i];
            auto v = element.as_integer();
            if (!v) {
                typeProblem(element, elementPath(key, i), "an integer", allowed);
                field.ok = false;
            } else if (!range.contains(v->get())) {
                m_diag.report(m_diag.locate(&element), elementPath(key, i),
                              "value " + std::to_string(v->get()) + " is out of range", allowed);
                field.ok = false;
            } else {
                values.push_back(v->get());
            }
        }
        if (field.ok) field.value = std::move(values);
        return field;
    }

    /// An array of strings, each one of `choices`; returns the elements with their locations.
    Field<std::vector<std::pair<std::string, Location>>> choiceArray(std::string_view key,
                                                                     std::span<const std::string_view> choices) {
        Field<std::vector<std::pair<std::string, Location>>> field{{}, false, true, locationOf(key)};
        const std::string allowed = "array of strings from " + choiceList(choices);
        const toml::array* array = arrayOf(key, field, allowed);
        if (!array) return field;
        for (std::size_t i = 0; i < array->size(); ++i) {
            const toml::node& element = (*array)[i];
            auto v = element.as_string();
            if (!v) {
                typeProblem(element, elementPath(key, i), "a string", allowed);
                field.ok = false;
            } else if (std::find(choices.begin(), choices.end(), v->get()) == choices.end()) {
                m_diag.report(m_diag.locate(&element), elementPath(key, i), "unknown value " + tomlString(v->get()),
                              allowed);
                field.ok = false;
            } else {
                field.value.emplace_back(v->get(), m_diag.locate(&element));
            }
        }
        return field;
    }

    /// Whether the table has the key; does not mark it consumed.
    bool has(std::string_view key) const { return m_table->contains(key); }

    /// Marks a key dealt with (its problem reported by the caller) without listing it among the
    /// known keys of finish()'s "unknown key" messages.
    void skip(std::string_view key) {
        if (std::find(m_skipped.begin(), m_skipped.end(), key) == m_skipped.end()) m_skipped.emplace_back(key);
    }

    /// The keys read so far, in schema order, comma-separated (as finish() lists them).
    std::string knownKeys() const {
        std::string known;
        for (const auto& k : m_known) known += (known.empty() ? "" : ", ") + k;
        return known;
    }

    /// Reports every key nobody read. Call after all reads of this table.
    void finish() {
        for (const auto& [key, value] : *m_table) {
            if (std::find(m_known.begin(), m_known.end(), key.str()) != m_known.end()) continue;
            if (std::find(m_skipped.begin(), m_skipped.end(), key.str()) != m_skipped.end()) continue;
            std::string known = knownKeys();
            m_diag.report(m_diag.locate(key, &value), pathOf(key.str()), "unknown key",
                          known.empty() ? "no keys" : known);
        }
    }

    /// "\"a\", \"b\"": choices as they are written in a scene, for messages.
    static std::string choiceList(std::span<const std::string_view> choices) {
        std::string text;
        for (auto c : choices) text += (text.empty() ? "" : ", ") + tomlString(std::string(c));
        return text;
    }

private:
    static const toml::table& emptyTable() {
        static const toml::table empty;
        return empty;
    }

    void noteKnown(std::string_view key) {
        if (std::find(m_known.begin(), m_known.end(), key) == m_known.end()) m_known.emplace_back(key);
    }

    void typeProblem(const toml::node& n, const std::string& keyPath, const char* expected,
                     const std::string& allowed) {
        m_diag.report(m_diag.locate(&n), keyPath, std::string("expected ") + expected + ", got " + describeValue(n),
                      allowed);
    }

    bool readReal(const toml::node& n, const std::string& keyPath, const RealRange& range, double& out) {
        std::optional<double> v;
        if (auto f = n.as_floating_point())
            v = f->get();
        else if (auto i = n.as_integer())
            v = static_cast<double>(i->get());
        if (!v) {
            typeProblem(n, keyPath, "a float", range.describe());
            return false;
        }
        if (!range.contains(*v)) {
            m_diag.report(m_diag.locate(&n), keyPath, "value " + formatReal(*v) + " is out of range", range.describe());
            return false;
        }
        out = *v;
        return true;
    }

    const toml::table* m_table;
    bool m_present;
    std::string m_path;
    Location m_where;
    Diagnostics& m_diag;
    std::vector<std::string> m_known;    ///< keys read so far, in schema order, for "unknown key" messages
    std::vector<std::string> m_skipped;  ///< keys the caller reported itself (e.g. of another figure kind)
};

// ---------------------------------------------------------------------------------------------
// --set overrides

/// Inserts each override into the parsed document, creating sub-tables and replacing values.
void applyOverrides(toml::table& doc, const std::vector<Override>& overrides, Diagnostics& diag) {
    for (const auto& override : overrides) {
        if (auto problem = keyPathProblem(override.keyPath)) {
            const std::string path = shortText(override.keyPath);
            diag.report(Location{"--set " + path, true, 0}, path, *problem, "");
            continue;
        }
        std::string label = "--set " + override.keyPath;
        Location where{label, true, 0};
        auto segments = splitKeyPath(override.keyPath);
        if (!std::all_of(segments.begin(), segments.end(), [](const std::string& s) { return isBareKey(s); })) {
            diag.report(where, override.keyPath, "not a key path",
                        "keys of letters, digits, '_' and '-', separated by '.'");
            continue;
        }

        std::string syntaxProblem;
        std::optional<toml::table> parsed = parseOverrideValue(override.value, syntaxProblem, label);
        if (!parsed) {
            diag.report(where, override.keyPath,
                        "value '" + shortText(override.value) + "' is not TOML (" + syntaxProblem + ")",
                        "a TOML value such as 0.9, [0.0, -9.81], \"text\", true, or a bare word "
                        "matching [A-Za-z_][A-Za-z0-9_./-]*");
            continue;
        }

        // Walk to the parent table, creating missing tables on the way.
        toml::table* parent = &doc;
        bool reachable = true;
        for (std::size_t i = 0; i + 1 < segments.size(); ++i) {
            toml::node* child = parent->get(segments[i]);
            if (!child) {
                child = &parent->insert_or_assign(segments[i], toml::table{}).first->second;
                diag.noteCreated(child, label);
            }
            if (!child->is_table()) {
                std::string prefix;
                for (std::size_t j = 0; j <= i; ++j) prefix += (j ? "." : "") + segments[j];
                diag.report(where, override.keyPath, prefix + " holds " + describeValue(*child) + ", not a table",
                            "a key path through tables");
                reachable = false;
                break;
            }
            parent = child->as_table();
        }
        if (!reachable) continue;

        // Moving the node keeps its source path "--set key.path" for later messages.
        parsed->get("v")->visit([&](auto& value) { parent->insert_or_assign(segments.back(), std::move(value)); });
    }
}

// ---------------------------------------------------------------------------------------------
// Shortened runs: run.duration from --set

/// "1 snapshot panel", "3 snapshot panels".
std::string countOf(std::size_t count, std::string_view noun) {
    return std::to_string(count) + " " + std::string(noun) + (count == 1 ? "" : "s");
}

/// "a", "a and b", "a, b and c".
std::string listOf(const std::vector<std::string>& items) {
    std::string text;
    for (std::size_t i = 0; i < items.size(); ++i)
        text += (i == 0 ? "" : i + 1 == items.size() ? " and " : ", ") + items[i];
    return text;
}

/// A number (integer or float) as a double; nothing for other types.
std::optional<double> numberOf(const toml::node* node) {
    if (!node) return std::nullopt;
    if (auto f = node->as_floating_point()) return f->get();
    if (auto i = node->as_integer()) return static_cast<double>(i->get());
    return std::nullopt;
}

/// run.duration as the file gives it, before --set replaces it: the default when absent, and
/// infinity when it is no valid duration (the override then decides alone).
double fileDuration(const toml::table& doc) {
    const toml::node* node = doc["run"]["duration"].node();
    if (!node) return RunSpec{}.duration;
    const std::optional<double> duration = numberOf(node);
    return duration && *duration > 0.0 ? *duration : kInf;
}

/// A shortened run: when run.duration comes from --set, the times beyond it are dropped instead
/// of reported, so that `--set run.duration=0.03` gives a quick look at any scene (docs/scene.md,
/// "Shortened runs"). Snapshot, dump, profile-figure and trajectory times beyond the duration go;
/// a strip, profile figure or trajectory left without times goes too, as does a movie that would start after
/// the end; a movie's end beyond it is removed (so it ends at run.duration). Times beyond
/// `fileDuration` as well stay: they are errors of the file itself. Runs on the document before
/// validation, which then checks what is left as usual. Returns one warning line, or none when
/// nothing was dropped or the overriding duration is itself invalid (validation reports it).
std::vector<std::string> dropTimesBeyondOverriddenDuration(toml::table& doc, const Diagnostics& diag,
                                                           double fileDuration) {
    toml::table* run = doc["run"].as_table();
    const toml::node* durationNode = run ? run->get("duration") : nullptr;
    if (!durationNode || !diag.locate(durationNode).fromOverride) return {};
    const std::optional<double> duration = numberOf(durationNode);
    if (!duration || !(*duration > 0.0) || std::isinf(*duration)) return {};
    auto beyond = [&](std::optional<double> t) { return t && *t > *duration && *t <= fileDuration; };

    // Removes the numbers beyond the duration from `times`; others stay for validation to check.
    auto dropBeyond = [&](toml::array& times) {
        std::size_t dropped = 0;
        for (std::size_t i = times.size(); i-- > 0;) {
            if (beyond(numberOf(times.get(i)))) {
                times.erase(times.cbegin() + static_cast<std::ptrdiff_t>(i));
                ++dropped;
            }
        }
        return dropped;
    };
    auto nameOf = [](const toml::table& table, const std::string& fallback) {
        const std::optional<std::string> name = table["name"].value<std::string>();
        return tomlString(name.value_or(fallback));
    };

    std::size_t dumpTimes = 0, panels = 0, figureTimes = 0, frameTimes = 0;
    std::vector<std::string> strips, figures, movies, clampedMovies, trajectories;
    if (toml::array* times = run->get_as<toml::array>("dump_times")) dumpTimes = dropBeyond(*times);

    // The tables of [[key]] for which drop(table, name) returns true are removed.
    auto eachTable = [&](const char* key, const char* fallbackName, auto drop) {
        toml::array* tables = doc[key].as_array();
        if (!tables) return;
        for (std::size_t i = tables->size(); i-- > 0;) {
            toml::table* table = tables->get_as<toml::table>(i);
            if (table && drop(*table, nameOf(*table, fallbackName)))
                tables->erase(tables->cbegin() + static_cast<std::ptrdiff_t>(i));
        }
    };
    // A table whose times were all beyond the duration (not one given empty: validation reports that).
    auto dropTimesOf = [&](toml::table& table, std::size_t& count) {
        toml::array* times = table.get_as<toml::array>("times");
        if (!times || times->empty()) return false;
        count += dropBeyond(*times);
        return times->empty();
    };
    eachTable("snapshots", "snapshots", [&](toml::table& table, const std::string& name) {
        if (!dropTimesOf(table, panels)) return false;
        strips.insert(strips.begin(), name);
        return true;
    });
    eachTable("figure", "figure", [&](toml::table& table, const std::string& name) {
        // Only profiles have times; another kind's "times" is an error that validation reports.
        if (table["kind"].value<std::string>() != "profile" || !dropTimesOf(table, figureTimes)) return false;
        figures.insert(figures.begin(), name);
        return true;
    });
    eachTable("trajectory", "trajectory", [&](toml::table& table, const std::string& name) {
        if (!dropTimesOf(table, frameTimes)) return false;
        trajectories.insert(trajectories.begin(), name);
        return true;
    });
    eachTable("movie", "movie", [&](toml::table& table, const std::string& name) {
        if (beyond(numberOf(table.get("start")))) {
            movies.insert(movies.begin(), name);
            return true;
        }
        if (beyond(numberOf(table.get("end")))) {
            table.erase("end");
            clampedMovies.insert(clampedMovies.begin(), name);
        }
        return false;
    });

    // One line for all of it.
    std::vector<std::string> parts;
    if (const std::size_t total = dumpTimes + panels + figureTimes + frameTimes) {
        std::vector<std::string> kinds;
        if (panels) kinds.push_back(countOf(panels, "snapshot panel"));
        if (dumpTimes) kinds.push_back(countOf(dumpTimes, "dump time"));
        if (figureTimes) kinds.push_back(countOf(figureTimes, "figure time"));
        if (frameTimes) kinds.push_back(countOf(frameTimes, "trajectory time"));
        parts.push_back("dropped " + countOf(total, "time") + " beyond it: " + listOf(kinds));
    }
    if (!strips.empty())
        parts.push_back(std::string(strips.size() == 1 ? "dropped snapshot strip " : "dropped snapshot strips ") +
                        listOf(strips) + " (no times left)");
    if (!figures.empty())
        parts.push_back(std::string(figures.size() == 1 ? "dropped figure " : "dropped figures ") + listOf(figures) +
                        " (no times left)");
    if (!trajectories.empty())
        parts.push_back(std::string(trajectories.size() == 1 ? "dropped trajectory " : "dropped trajectories ") +
                        listOf(trajectories) + " (no times left)");
    if (!movies.empty())
        parts.push_back(std::string(movies.size() == 1 ? "dropped movie " : "dropped movies ") + listOf(movies) +
                        " (starting after it)");
    if (!clampedMovies.empty())
        parts.push_back(std::string(clampedMovies.size() == 1 ? "movie " : "movies ") + listOf(clampedMovies) +
                        (clampedMovies.size() == 1 ? " now ends at it" : " now end at it"));
    if (parts.empty()) return {};
    std::string warning = "run.duration = " + formatReal(*duration) + " (from --set): ";
    for (std::size_t i = 0; i < parts.size(); ++i) warning += (i ? "; " : "") + parts[i];
    return {warning};
}

// ---------------------------------------------------------------------------------------------
// Validation

/// A schema enum's value by its name in `names`, which lists the enum's names in the order of its
/// values; `unknown` for a name not in the list (callers report those themselves).
template <class E>
E enumFromName(std::span<const std::string_view> names, std::string_view name, E unknown) {
    const auto it = std::find(names.begin(), names.end(), name);
    return it == names.end() ? unknown : static_cast<E>(it - names.begin());
}

/// The schema name of an enum value (see enumFromName).
template <class E>
const char* enumName(std::span<const std::string_view> names, E value) {
    return names[static_cast<std::size_t>(value)].data();  // string literals: terminated
}

// The name lists of enums follow the order of the enum values (WallSide, ColourMode, ...).
// kWallSideNames and kParticleQuantityNames are in SceneSpec.hpp, for the other modules.
WallSide wallFromName(std::string_view name) { return enumFromName(kWallSideNames, name, WallSide::Top); }

bool hasWall(const std::vector<WallSide>& walls, WallSide side) {
    return std::find(walls.begin(), walls.end(), side) != walls.end();
}

/// Contact parameters (Luding et al., Eq. (1)-(3)); unset keys take `defaults`.
MaterialSpec readMaterial(TableReader reader, const MaterialSpec& defaults) {
    MaterialSpec material;
    material.restitution = reader.real(schemaKey("material.restitution"), defaults.restitution).value;
    material.friction = reader.real(schemaKey("material.friction"), defaults.friction).value;
    material.tangentialRestitution =
        reader.real(schemaKey("material.tangential_restitution"), defaults.tangentialRestitution).value;
    reader.finish();
    return material;
}

/// Rows of a triangular lattice of `count` particles: rows alternate row, row-1, or all hold
/// `row` when x is periodic (Luding et al., section "Results").
std::int64_t latticeRows(std::int64_t count, std::int64_t row, bool periodicX) {
    if (periodicX) return (count + row - 1) / row;
    std::int64_t pair = 2 * row - 1;
    std::int64_t rows = 2 * (count / pair);
    std::int64_t rest = count % pair;
    if (rest > 0) rows += rest <= row ? 1 : 2;
    return rows;
}

// Rounding only: a lattice that fits on paper (19 * 1.01 mm + 1 mm = 20.19 mm) must not fail by
// one ulp; 1e-12 relative is far below any length that matters.
constexpr double kFitTolerance = 1e-12;

// ---------------------------------------------------------------------------------------------
// Outputs: [[movie]], [[snapshots]], [render]

ColourMode colourFromName(std::string_view name) { return enumFromName(kColourNames, name, ColourMode::Collisions); }
const char* colourModeName(ColourMode mode) { return enumName(kColourNames, mode); }

/// What the output tables need from the rest of the scene.
struct OutputContext {
    std::optional<std::int64_t> particleCount;  ///< particles.count when given and valid
    std::optional<double> duration;             ///< run.duration when valid
};

/// [A-Za-z0-9_.-]+: the name becomes a file name in the output folder.
bool isOutputName(std::string_view name) {
    return !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
        return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '.' ||
               c == '-';
    });
}

Field<std::string> readOutputName(TableReader& reader, const std::string& fallback, Diagnostics& diag) {
    auto name = reader.string("name", fallback);
    if (name.given && name.ok && !isOutputName(name.value)) {
        diag.report(name.where, reader.pathOf("name"), "name " + tomlString(name.value) + " is not a file name",
                    "one or more of A-Z a-z 0-9 _ . -");
        name.ok = false;
        name.value = fallback;
    }
    // The run's own files share the output folder: timeseries.csv, summary.json,
    // scene.resolved.toml and the dumps state_t<T>.csv.
    const std::string& n = name.value;
    if (name.given && name.ok &&
        (n == "timeseries" || n == "summary" || n == "scene.resolved" || n.starts_with("state_t"))) {
        diag.report(name.where, reader.pathOf("name"), "name " + tomlString(n) + " is taken by the run's own files",
                    "a name other than \"timeseries\", \"summary\", \"scene.resolved\" and \"state_t...\"");
        name.ok = false;
    }
    return name;
}

/// The picture-style keys shared by [[movie]] and [[snapshots]].
PictureStyle readStyle(TableReader& reader, const OutputContext& context, Diagnostics& diag) {
    PictureStyle style;
    style.colour = colourFromName(reader.string(schemaKey("picture.colour")).value);
    style.collisionWindow = reader.real(schemaKey("picture.collision_window")).value;
    style.maxCollisions = reader.real(schemaKey("picture.max_collisions")).value;
    style.dvInterval = reader.real(schemaKey("picture.dv_interval")).value;
    style.dvScale = reader.real(schemaKey("picture.dv_scale")).value;
    style.maxSpeed = reader.real(schemaKey("picture.max_speed")).value;
    style.maxOmega = reader.real(schemaKey("picture.max_omega")).value;

    IntRange numbers{1, context.particleCount.value_or(kIntMax)};
    auto particles = reader.intArray("particles", numbers,
                                     "array of distinct particle numbers, each " + numbers.describe() +
                                         (context.particleCount ? " (particles.count)" : ""));
    if (particles.ok) {
        auto sorted = particles.value;
        std::sort(sorted.begin(), sorted.end());
        if (auto twin = std::adjacent_find(sorted.begin(), sorted.end()); twin != sorted.end()) {
            diag.report(particles.where, reader.pathOf("particles"),
                        "particle " + std::to_string(*twin) + " is listed twice", "distinct particle numbers");
        } else {
            for (auto number : particles.value) style.particles.push_back(static_cast<int>(number));
        }
    }

    auto marks = reader.intArray("mark_particles", numbers,
                                 "array of particle numbers, each " + numbers.describe() +
                                     (context.particleCount ? " (particles.count)" : ""));
    if (marks.ok)
        for (auto number : marks.value) style.markParticles.push_back(static_cast<int>(number));

    // scale: [] (automatic), [min, max] with min < max, or "run".
    const std::string scaleAllowed = "[] (automatic), [min, max] of finite floats with min < max, or \"run\"";
    const Location scaleWhere = reader.locationOf("scale");
    if (const toml::node* scale = reader.node("scale")) {
        if (auto text = scale->as_string()) {
            if (text->get() == "run")
                style.scaleOverRun = true;
            else
                diag.report(scaleWhere, reader.pathOf("scale"), "value " + tomlString(text->get()) + " is not allowed",
                            scaleAllowed);
        } else if (const toml::array* range = scale->as_array()) {
            std::vector<double> v;
            for (const toml::node& element : *range) {
                const auto x = element.value<double>();
                if (!x || !std::isfinite(*x)) break;
                v.push_back(*x);
            }
            if (v.size() != range->size() || (!v.empty() && (v.size() != 2 || !(v[0] < v[1]))))
                diag.report(scaleWhere, reader.pathOf("scale"),
                            "expected [] or [min, max], got " + describeValue(*scale), scaleAllowed);
            else
                style.scale = v;
        } else {
            diag.report(scaleWhere, reader.pathOf("scale"),
                        "expected an array or a string, got " + describeValue(*scale), scaleAllowed);
        }
    }

    style.shadeCracks = reader.boolean(schemaKey("picture.shade_cracks")).value;
    style.walls = reader.boolean(schemaKey("picture.walls")).value;
    style.timeLabel = reader.boolean(schemaKey("picture.time_label")).value;

    const std::string viewAllowed = "[] (automatic) or [xmin, zmin, xmax, zmax] in m with xmin < xmax and zmin < zmax";
    auto view = reader.realArray("view", {}, finite("m"));
    if (view.given && view.ok && !view.value.empty()) {
        const auto& v = view.value;
        if (v.size() != 4) {
            diag.report(view.where, reader.pathOf("view"),
                        "expected 4 elements or none, got " + std::to_string(v.size()), viewAllowed);
        } else if (!(v[0] < v[2]) || !(v[1] < v[3])) {
            diag.report(view.where, reader.pathOf("view"),
                        !(v[0] < v[2]) ? "xmin " + formatReal(v[0]) + " is not below xmax " + formatReal(v[2])
                                       : "zmin " + formatReal(v[1]) + " is not below zmax " + formatReal(v[3]),
                        viewAllowed);
        } else {
            style.view = v;
        }
    }

    Location msaaWhere = reader.locationOf("msaa");
    if (const toml::node* msaa = reader.node("msaa")) {
        auto v = msaa->as_integer();
        if (!v) {
            diag.report(msaaWhere, reader.pathOf("msaa"), "expected an integer, got " + describeValue(*msaa), "0 or 4");
        } else if (v->get() != 0 && v->get() != 4) {
            diag.report(msaaWhere, reader.pathOf("msaa"), "value " + std::to_string(v->get()) + " is not supported",
                        "0 or 4");
        } else {
            style.msaa = static_cast<int>(v->get());
        }
    }
    return style;
}

/// [0, run.duration] when the duration is valid, else only [0, inf).
RealRange withinDuration(const OutputContext& context) {
    return context.duration ? RealRange{0.0, *context.duration, false, false, "s"} : nonNegative("s");
}

MovieSpec readMovie(TableReader& reader, const OutputContext& context, Diagnostics& diag, Field<std::string>& name) {
    MovieSpec movie;
    name = readOutputName(reader, "movie", diag);
    movie.name = name.value;
    movie.style = readStyle(reader, context, diag);
    movie.frameInterval = reader.real(schemaKey("movie.frame_interval")).value;
    auto start = reader.real("start", 0.0, withinDuration(context));
    movie.start = start.value;
    RealRange endRange = withinDuration(context);
    if (start.ok) endRange.lo = start.value;  // the last frame comes no earlier than the first
    auto end = reader.real("end", 0.0, endRange);
    if (end.given && end.ok) movie.end = end.value;
    if (start.ok && (end.given ? end.ok : context.duration.has_value())) {
        const double span = (end.given ? end.value : *context.duration) - start.value;
        checkCount(diag, reader.locationOf("frame_interval"), reader.pathOf("frame_interval"), movie.frameInterval,
                   std::floor(span / movie.frameInterval) + 1.0, kMaxFramesPerMovie, "frames",
                   "(end - start) / frame_interval + 1",
                   "frame_interval >= " + formatShort(span / (kMaxFramesPerMovie - 1.0)) + " s");
    }
    movie.fps = static_cast<int>(reader.integer(schemaKey("movie.fps")).value);
    movie.width = static_cast<int>(reader.integer(schemaKey("movie.width")).value);
    movie.height = static_cast<int>(reader.integer(schemaKey("movie.height")).value);
    movie.crf = static_cast<int>(reader.integer(schemaKey("movie.crf")).value);
    movie.preset = reader.string(schemaKey("movie.preset")).value;
    movie.pngFrames = reader.boolean(schemaKey("movie.png_frames")).value;
    movie.pngCompression = static_cast<int>(reader.integer(schemaKey("movie.png_compression")).value);
    movie.key = reader.boolean(schemaKey("movie.key")).value;
    reader.finish();
    return movie;
}

/// "times" of [[snapshots]] and [[figure]]: a non-empty array of distinct times in
/// [0, run.duration], returned sorted; empty after a problem. Missing is a problem when `required`.
std::vector<double> readTimes(TableReader& reader, const OutputContext& context, Diagnostics& diag, bool required) {
    std::vector<double> sorted;
    auto times = reader.realArray("times", {}, withinDuration(context));
    std::string timesAllowed = "non-empty array of distinct floats, each " + withinDuration(context).describe() +
                               (context.duration ? " (run.duration)" : "");
    if (!times.given) {
        if (required) diag.report(reader.where(), reader.pathOf("times"), "missing required key", timesAllowed);
    } else if (times.ok && times.value.empty()) {
        diag.report(times.where, reader.pathOf("times"), "no times given", timesAllowed);
    } else if (times.ok) {
        sorted = times.value;
        std::sort(sorted.begin(), sorted.end());
        if (auto twin = std::adjacent_find(sorted.begin(), sorted.end()); twin != sorted.end()) {
            diag.report(times.where, reader.pathOf("times"), "time " + formatReal(*twin) + " is listed twice",
                        "distinct times");
        }
    }
    return sorted;
}

SnapshotsSpec readSnapshots(TableReader& reader, const OutputContext& context, Diagnostics& diag,
                            Field<std::string>& name) {
    SnapshotsSpec snapshots;
    name = readOutputName(reader, "snapshots", diag);
    snapshots.name = name.value;
    snapshots.style = readStyle(reader, context, diag);
    snapshots.times = readTimes(reader, context, diag, true);
    snapshots.panelWidth = static_cast<int>(reader.integer(schemaKey("snapshots.panel_width")).value);
    snapshots.height = static_cast<int>(reader.integer(schemaKey("snapshots.height")).value);
    snapshots.pngCompression = static_cast<int>(reader.integer(schemaKey("snapshots.png_compression")).value);
    snapshots.key = reader.boolean(schemaKey("snapshots.key")).value;
    reader.finish();
    return snapshots;
}

// [[figure]]: line plots of the paper's kinds. Each kind has the common keys and its own; a key
// of another kind is an error that names the kind.

const std::vector<std::string_view> kFigureCommonKeys = {"name",   "kind",  "title",   "width",
                                                         "height", "log_y", "size_in", "dpi"};
const std::vector<std::string_view> kSeriesKeys = {"particles", "quantities", "sample_interval", "collision_window",
                                                   "free_fall_line"};
const std::vector<std::string_view> kProfileKeys = {"quantity", "times", "bin_height", "integration_time",
                                                    "bottom_marker"};
const std::vector<std::string_view> kCrackKeys = {"open_gap", "diffuse_phi", "min_part_rows"};

FigureKind figureKindFromName(std::string_view name) {
    return enumFromName(kFigureKindNames, name, FigureKind::ParticleSeries);
}
const char* figureKindName(FigureKind kind) { return enumName(kFigureKindNames, kind); }
ParticleQuantity particleQuantityFromName(std::string_view name) {
    return enumFromName(kParticleQuantityNames, name, ParticleQuantity::X);
}
ProfileQuantity profileQuantityFromName(std::string_view name) {
    return enumFromName(kProfileQuantityNames, name, ProfileQuantity::KineticEnergy);
}
const char* profileQuantityName(ProfileQuantity quantity) { return enumName(kProfileQuantityNames, quantity); }

/// The keys of one kind's figure, in schema order, for messages.
std::vector<std::string_view> figureKeysOf(FigureKind kind) {
    std::vector<std::string_view> keys = kFigureCommonKeys;
    if (kind == FigureKind::ParticleSeries) keys.insert(keys.end(), kSeriesKeys.begin(), kSeriesKeys.end());
    if (kind == FigureKind::Profile) keys.insert(keys.end(), kProfileKeys.begin(), kProfileKeys.end());
    if (kind == FigureKind::CrackDiagram) keys.insert(keys.end(), kCrackKeys.begin(), kCrackKeys.end());
    return keys;
}

/// Keys of kind particle_series. `required`: particles and quantities must be given (false while
/// the kind is unknown: the keys are then only checked, so that all problems show at once).
void readSeriesKeys(TableReader& reader, const OutputContext& context, Diagnostics& diag, FigureSpec& figure,
                    bool required) {
    IntRange numbers{1, context.particleCount.value_or(kIntMax)};
    std::string particlesAllowed = "non-empty array of distinct particle numbers, each " + numbers.describe() +
                                   (context.particleCount ? " (particles.count)" : "");
    auto particles = reader.intArray("particles", numbers, particlesAllowed);
    if (!particles.given) {
        if (required) diag.report(reader.where(), reader.pathOf("particles"), "missing required key", particlesAllowed);
    } else if (particles.ok && particles.value.empty()) {
        diag.report(particles.where, reader.pathOf("particles"), "no particles given", particlesAllowed);
    } else if (particles.ok) {
        auto sorted = particles.value;
        std::sort(sorted.begin(), sorted.end());
        if (auto twin = std::adjacent_find(sorted.begin(), sorted.end()); twin != sorted.end()) {
            diag.report(particles.where, reader.pathOf("particles"),
                        "particle " + std::to_string(*twin) + " is listed twice", "distinct particle numbers");
        } else {
            for (auto number : particles.value) figure.particles.push_back(static_cast<int>(number));
        }
    }

    auto quantities = reader.choiceArray("quantities", kParticleQuantityNames);
    std::string quantitiesAllowed =
        "non-empty array of distinct strings from " + TableReader::choiceList(kParticleQuantityNames);
    if (!quantities.given) {
        if (required)
            diag.report(reader.where(), reader.pathOf("quantities"), "missing required key", quantitiesAllowed);
    } else if (quantities.ok && quantities.value.empty()) {
        diag.report(quantities.where, reader.pathOf("quantities"), "no quantities given", quantitiesAllowed);
    } else if (quantities.ok) {
        for (const auto& [quantityName, where] : quantities.value) {
            ParticleQuantity quantity = particleQuantityFromName(quantityName);
            if (std::find(figure.quantities.begin(), figure.quantities.end(), quantity) != figure.quantities.end()) {
                diag.report(where, reader.pathOf("quantities"),
                            "quantity " + tomlString(quantityName) + " is listed twice", "distinct quantities");
            } else {
                figure.quantities.push_back(quantity);
            }
        }
    }

    figure.sampleInterval = reader.real(schemaKey("figure.particle_series.sample_interval")).value;
    if (context.duration)
        checkCount(diag, reader.locationOf("sample_interval"), reader.pathOf("sample_interval"), figure.sampleInterval,
                   std::floor(*context.duration / figure.sampleInterval), kMaxSamples, "samples",
                   "run.duration / sample_interval",
                   "sample_interval >= " + formatShort(*context.duration / kMaxSamples) + " s");
    figure.collisionWindow = reader.real(schemaKey("figure.particle_series.collision_window")).value;
    figure.freeFallLine = reader.boolean(schemaKey("figure.particle_series.free_fall_line")).value;
}

/// Keys of kind profile; `required` as for readSeriesKeys (times).
void readProfileKeys(TableReader& reader, const OutputContext& context, Diagnostics& diag, FigureSpec& figure,
                     bool required) {
    figure.profile = profileQuantityFromName(reader.string(schemaKey("figure.profile.quantity")).value);
    figure.times = readTimes(reader, context, diag, required);
    figure.binHeight = reader.real(schemaKey("figure.profile.bin_height")).value;
    figure.integrationTime = reader.real(schemaKey("figure.profile.integration_time")).value;
    figure.bottomMarker = reader.boolean(schemaKey("figure.profile.bottom_marker")).value;
}

/// Keys of kind crack_diagram: the thresholds of the crack classes (observe::CrackMeasureCriteria).
/// open_gap stays below the graph's link range (3 d) and diffuse_phi below the dense 0.7.
void readCrackKeys(TableReader& reader, FigureSpec& figure) {
    figure.openGap = reader.real(schemaKey("figure.crack_diagram.open_gap")).value;
    figure.diffusePhi = reader.real(schemaKey("figure.crack_diagram.diffuse_phi")).value;
    figure.minPartRows = reader.real(schemaKey("figure.crack_diagram.min_part_rows")).value;
}

FigureSpec readFigure(TableReader& reader, const OutputContext& context, Diagnostics& diag, Field<std::string>& name) {
    FigureSpec figure;
    name = readOutputName(reader, "figure", diag);
    figure.name = name.value;
    auto kind = reader.string("kind", "", kFigureKindNames);
    if (!kind.given)
        diag.report(reader.where(), reader.pathOf("kind"), "missing required key",
                    TableReader::choiceList(kFigureKindNames));
    std::optional<FigureKind> known;
    if (kind.given && kind.ok) known = figureKindFromName(kind.value);
    if (known) figure.kind = *known;
    figure.title = reader.string(schemaKey("figure.title")).value;
    // Sized in pixels, a figure is 640 x 480 unless given (and 96 dpi, below).
    const auto width = reader.integer(schemaKey("figure.width"), 640);
    const auto height = reader.integer(schemaKey("figure.height"), 480);
    figure.width = static_cast<int>(width.value);
    figure.height = static_cast<int>(height.value);
    figure.logY = reader.boolean(schemaKey("figure.log_y")).value;
    // A print figure (size_in, by default one column at 300 dpi), unless sized in pixels: width
    // or height given without size_in, or size_in = []; pixels are then CSS's, 96 per inch.
    auto sizeIn = reader.realArray("size_in", {}, RealRange{0.5, 40.0, false, false, "in"});
    if (!sizeIn.given && !width.given && !height.given) sizeIn.value = FigureSpec{}.sizeIn;
    const bool inPixels = sizeIn.value.empty();
    const SchemaKey& dpi = schemaKey("figure.dpi");
    figure.dpi = static_cast<int>(reader.integer(dpi, inPixels ? 96 : dpi.intDefault).value);
    if (inPixels) figure.sizeIn.clear();
    if (sizeIn.ok && !inPixels) {
        const std::string allowed = "[] or [width, height] in inches, each in [0.5, 40], giving " +
                                    std::to_string(kMinFigureWidth) + "-7680 by " + std::to_string(kMinFigureHeight) +
                                    "-7680 pixels at dpi";
        const auto& v = sizeIn.value;
        const long w = v.size() == 2 ? std::lround(v[0] * figure.dpi) : 0,
                   h = v.size() == 2 ? std::lround(v[1] * figure.dpi) : 0;
        if (v.size() != 2) {
            diag.report(sizeIn.where, reader.pathOf("size_in"),
                        "expected 2 elements or none, got " + std::to_string(v.size()), allowed);
        } else if (w < kMinFigureWidth || w > 7680 || h < kMinFigureHeight || h > 7680) {
            diag.report(sizeIn.where, reader.pathOf("size_in"),
                        "gives " + std::to_string(w) + " x " + std::to_string(h) +
                            " pixels at dpi = " + std::to_string(figure.dpi),
                        allowed);
        } else {
            // The pixel size follows from the physical one.
            figure.sizeIn = v;
            figure.width = static_cast<int>(w);
            figure.height = static_cast<int>(h);
        }
    }

    // Without a valid kind every kind's keys are checked, none required, and none is "unknown".
    if (!known || *known == FigureKind::ParticleSeries)
        readSeriesKeys(reader, context, diag, figure, known.has_value());
    if (!known || *known == FigureKind::Profile) readProfileKeys(reader, context, diag, figure, known.has_value());
    if (!known || *known == FigureKind::CrackDiagram) readCrackKeys(reader, figure);
    if (known) {
        std::vector<std::string_view> own = figureKeysOf(*known);
        std::string allowed;
        for (auto key : own) allowed += (allowed.empty() ? "" : ", ") + std::string(key);
        for (const auto* keys : {&kSeriesKeys, &kProfileKeys, &kCrackKeys}) {
            for (auto key : *keys) {
                if (!reader.has(key) || std::find(own.begin(), own.end(), key) != own.end()) continue;
                diag.report(reader.locationOf(key), reader.pathOf(key), "not a key of kind " + tomlString(kind.value),
                            allowed);
                reader.skip(key);
            }
        }
    }
    reader.finish();
    return figure;
}

/// [[trajectory]]: frames every `interval` from t = 0, or at the listed `times`.
TrajectorySpec readTrajectory(TableReader& reader, const OutputContext& context, const SceneSpec& spec,
                              Diagnostics& diag, Field<std::string>& name) {
    TrajectorySpec trajectory;
    name = readOutputName(reader, "trajectory", diag);
    trajectory.name = name.value;
    trajectory.format = enumFromName(kTrajectoryFormatNames, reader.string(schemaKey("trajectory.format")).value,
                                     TrajectoryFormat::Extxyz);
    auto interval = reader.real(schemaKey("trajectory.interval"));
    trajectory.interval = interval.value;
    if (reader.has("times")) {
        if (interval.given)
            diag.report(interval.where, reader.pathOf("interval"), "interval and times are both given",
                        "one of interval (frames every interval from t = 0) and times");
        trajectory.times = readTimes(reader, context, diag, false);
    } else if (interval.ok && context.duration) {
        checkCount(diag, interval.where, reader.pathOf("interval"), trajectory.interval,
                   std::floor(*context.duration / trajectory.interval) + 1.0, kMaxTrajectoryFrames, "frames",
                   "run.duration / interval + 1",
                   "interval >= " + formatShort(*context.duration / (kMaxTrajectoryFrames - 1.0)) + " s");
    }

    const std::string fieldsAllowed =
        "non-empty array of distinct strings from " + TableReader::choiceList(kTrajectoryFieldNames);
    auto fields = reader.choiceArray("fields", kTrajectoryFieldNames);
    if (fields.given && fields.ok && fields.value.empty()) {
        diag.report(fields.where, reader.pathOf("fields"), "no fields given", fieldsAllowed);
    } else if (fields.given && fields.ok) {
        trajectory.fields.clear();
        for (const auto& [fieldName, where] : fields.value) {
            const auto field = enumFromName(kTrajectoryFieldNames, fieldName, TrajectoryField::Position);
            if (std::find(trajectory.fields.begin(), trajectory.fields.end(), field) != trajectory.fields.end()) {
                diag.report(where, reader.pathOf("fields"), "field " + tomlString(fieldName) + " is listed twice",
                            "distinct fields");
                continue;
            }
            // The collision count is the one a picture already keeps: a trajectory measures nothing of its own.
            const auto counts = [](const PictureStyle& style) { return style.colour == ColourMode::Collisions; };
            const bool measured = std::any_of(spec.movies.begin(), spec.movies.end(),
                                              [&](const MovieSpec& m) { return counts(m.style); }) ||
                                  std::any_of(spec.snapshots.begin(), spec.snapshots.end(),
                                              [&](const SnapshotsSpec& s) { return counts(s.style); });
            if (field == TrajectoryField::Collisions && !measured) {
                diag.report(where, reader.pathOf("fields"),
                            "field \"collisions\" needs a [[movie]] or [[snapshots]] with colour = \"collisions\"",
                            "fields without \"collisions\" in a scene without such a picture");
                continue;
            }
            trajectory.fields.push_back(field);
        }
        std::sort(trajectory.fields.begin(), trajectory.fields.end());
    }

    IntRange numbers{1, context.particleCount.value_or(kIntMax)};
    auto particles = reader.intArray("particles", numbers,
                                     "array of distinct particle numbers, each " + numbers.describe() +
                                         (context.particleCount ? " (particles.count)" : "") + "; [] = all");
    if (particles.ok) {
        auto sorted = particles.value;
        std::sort(sorted.begin(), sorted.end());
        if (auto twin = std::adjacent_find(sorted.begin(), sorted.end()); twin != sorted.end())
            diag.report(particles.where, reader.pathOf("particles"),
                        "particle " + std::to_string(*twin) + " is listed twice", "distinct particle numbers");
        else
            for (auto number : sorted) trajectory.particles.push_back(static_cast<int>(number));
    }
    reader.finish();
    return trajectory;
}

/// An array of tables ([[key]]): calls read(reader, index) for each element.
template <class Read>
void readTableArray(TableReader& root, const std::string& key, Diagnostics& diag, Read read) {
    Location where = root.locationOf(key);
    const toml::node* n = root.node(key);
    if (!n) return;
    std::string allowed = "[[" + key + "]] tables";
    auto array = n->as_array();
    if (!array) {
        diag.report(where, key, "expected an array of tables, got " + describeValue(*n), allowed);
        return;
    }
    bool tables = true;
    for (std::size_t i = 0; i < array->size(); ++i) {
        const toml::node& element = (*array)[i];
        if (!element.is_table()) {
            diag.report(diag.locate(&element), key + "[" + std::to_string(i) + "]",
                        "expected a table, got " + describeValue(element), allowed);
            tables = false;
        }
    }
    if (!tables) return;
    for (std::size_t i = 0; i < array->size(); ++i) {
        const toml::node& element = (*array)[i];
        TableReader reader(element.as_table(), key + "[" + std::to_string(i) + "]", diag.locate(&element), diag);
        read(reader, i);
    }
}

/// [[movie]], [[snapshots]], [[figure]] and [render]; output names must be distinct across all
/// of them (one name space: they share the output folder).
void readOutputs(TableReader& root, const OutputContext& context, SceneSpec& spec, Diagnostics& diag) {
    TableReader render = root.table("render");
    spec.glBackend = render.string(schemaKey("render.backend")).value;
    render.finish();

    struct Taken {
        std::string name;
        std::string path;
        Location where;
    };
    std::vector<Taken> taken;
    auto claim = [&](const Field<std::string>& name, const std::string& path) {
        if (!name.ok) return;
        for (const auto& other : taken) {
            if (other.name == name.value) {
                diag.report(name.where, path + ".name",
                            "name " + tomlString(name.value) + " is already used by " + other.path + " (" +
                                other.where.text + ")",
                            "a name that no other [[movie]], [[snapshots]], [[figure]] or [[trajectory]] has");
                return;
            }
        }
        taken.push_back({name.value, path, name.where});
    };
    readTableArray(root, "movie", diag, [&](TableReader& reader, std::size_t i) {
        Field<std::string> name;
        spec.movies.push_back(readMovie(reader, context, diag, name));
        claim(name, "movie[" + std::to_string(i) + "]");
    });
    readTableArray(root, "snapshots", diag, [&](TableReader& reader, std::size_t i) {
        Field<std::string> name;
        spec.snapshots.push_back(readSnapshots(reader, context, diag, name));
        claim(name, "snapshots[" + std::to_string(i) + "]");
    });
    readTableArray(root, "figure", diag, [&](TableReader& reader, std::size_t i) {
        Field<std::string> name;
        spec.figures.push_back(readFigure(reader, context, diag, name));
        claim(name, "figure[" + std::to_string(i) + "]");
    });
    readTableArray(root, "trajectory", diag, [&](TableReader& reader, std::size_t i) {
        Field<std::string> name;
        spec.trajectories.push_back(readTrajectory(reader, context, spec, diag, name));
        claim(name, "trajectory[" + std::to_string(i) + "]");
    });
}

// ---------------------------------------------------------------------------------------------
// The scene's tables, in reading order. Problems at one place (one line and column, or one --set
// override) are listed in the order reported, so the order of the calls in validate() shows.

/// `version` (required): false for another version, whose other keys mean other things, so that
/// their problems would be noise.
bool readVersion(TableReader& root, Diagnostics& diag) {
    if (const toml::node* version = root.node("version")) {
        auto v = version->as_integer();
        if (!v) {
            diag.report(root.locationOf("version"), "version", "expected an integer, got " + describeValue(*version),
                        "1");
        } else if (v->get() != kSupportedVersion) {
            diag.report(
                root.locationOf("version"), "version",
                "unsupported scene version " + std::to_string(v->get()) + "; this grainreel reads version 1 only", "1");
            return false;
        }
    } else {
        diag.report(root.where(), "version", "missing required key", "1");
    }
    return true;
}

/// The keys outside any table but version: the name (by default the file's stem) and the seed.
void readNameAndSeed(TableReader& root, const std::string& sourceName, SceneSpec& spec) {
    spec.name = root.string("name", std::filesystem::path(sourceName).stem().string()).value;
    spec.seed = static_cast<std::uint64_t>(root.integer(schemaKey("seed")).value);
}

/// What the rules across tables need of [particles].
struct ParticleKeys {
    Field<std::int64_t> count;
    Field<double> diameter;
    Field<std::vector<double>> diameters;
    Field<double> spread;
    Field<double> density;
    bool present = false;
    Location where;            ///< the table's, or the scene's when it has no [particles]
    double maxDiameter = 0.0;  ///< of the listed diameters, else `diameter`
};

/// [particles]; a list of diameters must have one per particle.
ParticleKeys readParticles(TableReader& root, SceneSpec& spec, Diagnostics& diag) {
    TableReader particles = root.table("particles");
    auto count = particles.integer(schemaKey("particles.count"));
    auto diameter = particles.real(schemaKey("particles.diameter"));
    auto diameters = particles.realArray("diameters", {}, positive("m"));
    spec.particles.count = static_cast<int>(count.value);
    spec.particles.diameter = diameter.value;
    spec.particles.diameters = diameters.value;
    auto spread = particles.real(schemaKey("particles.diameter_spread"));
    spec.particles.diameterSpread = spread.value;
    auto density = particles.real(schemaKey("particles.density"));
    spec.particles.density = density.value;
    spec.particles.inertiaFactor = particles.real(schemaKey("particles.inertia_factor")).value;
    particles.finish();
    if (count.given && count.ok && diameters.given && diameters.ok &&
        diameters.value.size() != static_cast<std::size_t>(count.value)) {
        diag.report(diameters.where, particles.pathOf("diameters"),
                    "has " + std::to_string(diameters.value.size()) + " entries for " + std::to_string(count.value) +
                        " particles",
                    "one diameter per particle, " + std::to_string(count.value) + " entries");
    }
    double maxDiameter = diameter.value;
    if (!spec.particles.diameters.empty())
        maxDiameter = *std::max_element(spec.particles.diameters.begin(), spec.particles.diameters.end());
    return {count, diameter, diameters, spread, density, particles.present(), particles.where(), maxDiameter};
}

/// What the rules across tables need of [lattice].
struct LatticeKeys {
    Field<std::int64_t> row;
    Field<double> gap;
    bool present = false;
    Location where;  ///< the table's, or the scene's when it has no [lattice]
};

/// [lattice], one of the two starts.
LatticeKeys readLattice(TableReader& root, SceneSpec& spec) {
    TableReader lattice = root.table("lattice");
    auto row = lattice.integer(schemaKey("lattice.row"));
    auto gap = lattice.real(schemaKey("lattice.gap"));
    lattice.finish();
    if (lattice.present()) spec.lattice = LatticeSpec{static_cast<int>(row.value), gap.value};
    return {row, gap, lattice.present(), lattice.where()};
}

/// [start] as read; its file is resolved and checked by resolveStartFile.
struct StartKeys {
    Field<std::string> file;
    bool present = false;
    Location where;  ///< the table's, or the scene's when it has no [start]
};

/// [start], the other start.
StartKeys readStart(TableReader& root) {
    TableReader start = root.table("start");
    auto file = start.string(schemaKey("start.file"));
    start.finish();
    return {file, start.present(), start.where()};
}

/// Exactly one of [lattice] and [start] places the particles.
void checkOneStart(const TableReader& root, const LatticeKeys& lattice, const StartKeys& start, Diagnostics& diag) {
    if (lattice.present && start.present) {
        diag.report(start.where, "start", "given together with [lattice] (" + lattice.where.text + ")",
                    "exactly one of [lattice] or [start]");
    } else if (!lattice.present && !start.present) {
        diag.report(root.where(), "lattice", "the scene has neither [lattice] nor [start]",
                    "exactly one of [lattice] or [start]");
    }
}

/// The spread draws diameters for a lattice; listed diameters or a start file's are given.
void checkDiameterSpread(const ParticleKeys& particles, const StartKeys& start, Diagnostics& diag) {
    const auto& spread = particles.spread;
    if (spread.given && spread.ok && spread.value > 0.0 && (particles.diameters.given || start.present))
        diag.report(spread.where, "particles.diameter_spread",
                    particles.diameters.given ? "given together with particles.diameters" : "given with a [start] file",
                    "0 unless the start is a [lattice] without particles.diameters");
}

/// A lattice is built from particles.count; a start file's rows may give the count instead.
void checkLatticeCount(const ParticleKeys& particles, const LatticeKeys& lattice, Diagnostics& diag) {
    if (lattice.present && !particles.count.given) {
        diag.report(particles.present ? particles.where : lattice.where, "particles.count",
                    "missing; a [lattice] start needs the number of particles", IntRange{1, kIntMax}.describe());
    }
}

/// start.file as an absolute path ("" when missing or empty). Relative to the scene file, not the
/// working directory, so that scenes can move.
StartFileSpec resolveStartFile(const StartKeys& start, const std::string& sourceName, Diagnostics& diag) {
    const auto& file = start.file;
    std::string resolved;
    if (!file.given) {
        diag.report(start.where, "start.file", "missing required key",
                    "path of a CSV file, relative to the scene file's folder");
    } else if (file.ok) {
        if (file.value.empty()) {
            diag.report(file.where, "start.file", "empty path",
                        "path of a CSV file, relative to the scene file's folder");
        } else {
            auto folder = std::filesystem::path(sourceName).parent_path();
            auto path = std::filesystem::absolute(folder / file.value).lexically_normal();
            resolved = path.string();
            std::error_code error;
            if (!std::filesystem::is_regular_file(path, error)) {
                diag.report(file.where, "start.file", "no such file: " + resolved,
                            "path of an existing CSV file, relative to the scene file's folder");
            }
        }
    }
    return StartFileSpec{resolved};
}

/// What the rules across tables need of [container].
struct ContainerKeys {
    Field<double> width;
    Field<double> height;
    Field<bool> periodicX;
    Field<bool> periodicZ;
    bool hasTopSpace = false;  ///< height > 0: room for a top wall or a period along z
};

/// container.walls: each side at most once, none on a periodic axis, a top only with a height.
/// Absent, every side that is neither periodic nor open.
void readWalls(const Field<std::vector<std::pair<std::string, Location>>>& walls, const ContainerKeys& container,
               std::vector<WallSide>& wallList, Diagnostics& diag) {
    const auto& height = container.height;
    const bool periodicX = container.periodicX.value, periodicZ = container.periodicZ.value;
    if (walls.given) {
        std::vector<WallSide> given;
        for (const auto& [name, where] : walls.value) {
            WallSide side = wallFromName(name);
            std::string path = "container.walls";
            if (hasWall(given, side)) {
                diag.report(where, path, "wall " + tomlString(name) + " is listed twice", "each wall at most once");
            } else if ((side == WallSide::Left || side == WallSide::Right) && periodicX) {
                diag.report(where, path, "wall " + tomlString(name) + " on the periodic x axis",
                            "no left or right wall with periodic_x");
            } else if ((side == WallSide::Bottom || side == WallSide::Top) && periodicZ) {
                diag.report(where, path, "wall " + tomlString(name) + " on the periodic z axis",
                            "no bottom or top wall with periodic_z");
            } else if (side == WallSide::Top && height.ok && !container.hasTopSpace) {
                diag.report(where, path, "a top wall needs container.height > 0", "\"top\" only with height > 0");
            }
            given.push_back(side);
        }
        // Stored in a fixed order, so that equal wall sets compare equal.
        for (WallSide side : {WallSide::Left, WallSide::Right, WallSide::Bottom, WallSide::Top})
            if (hasWall(given, side)) wallList.push_back(side);
    } else {
        if (!periodicX) wallList = {WallSide::Left, WallSide::Right};
        if (!periodicZ) wallList.push_back(WallSide::Bottom);
        if (container.hasTopSpace && !periodicZ) wallList.push_back(WallSide::Top);
    }
}

/// [container]; a period along z needs a height.
ContainerKeys readContainer(TableReader& root, SceneSpec& spec, Diagnostics& diag) {
    TableReader container = root.table("container");
    auto width = container.real(schemaKey("container.width"));
    auto height = container.real(schemaKey("container.height"));
    auto periodicX = container.boolean(schemaKey("container.periodic_x"));
    auto periodicZ = container.boolean(schemaKey("container.periodic_z"));
    auto walls = container.choiceArray("walls", kWallSideNames);
    auto plateFriction = container.real(schemaKey("container.plate_friction"));
    container.finish();
    spec.container.width = width.value;
    spec.container.height = height.value;
    spec.container.periodicX = periodicX.value;
    spec.container.periodicZ = periodicZ.value;
    spec.container.plateFriction = plateFriction.value;
    bool hasTopSpace = height.value > 0.0;
    if (periodicZ.value && height.ok && !hasTopSpace) {
        diag.report(periodicZ.where, "container.periodic_z", "needs container.height > 0 as the period",
                    "false, or true with container.height > 0");
    }
    const ContainerKeys keys{width, height, periodicX, periodicZ, hasTopSpace};
    readWalls(walls, keys, spec.container.walls, diag);
    return keys;
}

/// [gravity]; returns g for the rules across tables.
Field<std::vector<double>> readGravity(TableReader& root, SceneSpec& spec) {
    TableReader gravity = root.table("gravity");
    auto g = gravity.realArray("g", {0.0, -9.81}, finite("m/s^2"), 2);
    gravity.finish();
    spec.gravity = GravitySpec{g.value[0], g.value[1]};
    return g;
}

/// [material.*]: per-wall tables inherit from [material.wall] (after overrides).
void readMaterials(TableReader& root, SceneSpec& spec) {
    TableReader material = root.table("material");
    spec.particleMaterial = readMaterial(material.table("particle"), MaterialSpec{});
    spec.wallMaterial = readMaterial(material.table("wall"), MaterialSpec{});
    spec.wallLeftMaterial = readMaterial(material.table("wall_left"), spec.wallMaterial);
    spec.wallRightMaterial = readMaterial(material.table("wall_right"), spec.wallMaterial);
    spec.wallBottomMaterial = readMaterial(material.table("wall_bottom"), spec.wallMaterial);
    spec.wallTopMaterial = readMaterial(material.table("wall_top"), spec.wallMaterial);
    material.finish();
}

/// What the rules across tables need of [relax].
struct RelaxKeys {
    Field<double> meanSpeed;
    Field<double> binHeight;
};

/// [relax]; mode steady's profile samples are bounded.
RelaxKeys readRelax(TableReader& root, SceneSpec& spec, Diagnostics& diag) {
    TableReader relax = root.table("relax");
    auto mode = relax.string(schemaKey("relax.mode"));
    spec.relax.mode = mode.value == "steady" ? RelaxMode::Steady : RelaxMode::Fixed;
    spec.relax.duration = relax.real(schemaKey("relax.duration")).value;
    auto meanSpeed = relax.real(schemaKey("relax.mean_speed"));
    spec.relax.meanSpeed = meanSpeed.value;
    auto checkInterval = relax.real(schemaKey("relax.check_interval"));
    spec.relax.checkInterval = checkInterval.value;
    spec.relax.tolerance = relax.real(schemaKey("relax.tolerance")).value;
    spec.relax.stableChecks = static_cast<int>(relax.integer(schemaKey("relax.stable_checks")).value);
    spec.relax.maxDuration = relax.real(schemaKey("relax.max_duration")).value;
    // Mode steady samples the profiles ten times per check (sim/Preparation.cpp).
    if (spec.relax.mode == RelaxMode::Steady)
        checkCount(diag, checkInterval.where, "relax.check_interval", checkInterval.value,
                   10.0 * std::ceil(spec.relax.maxDuration / checkInterval.value), kMaxSamples, "samples",
                   "10 per check, relax.max_duration / relax.check_interval checks",
                   "relax.check_interval >= " + formatShort(10.0 * spec.relax.maxDuration / kMaxSamples) + " s");
    auto binHeight = relax.real(schemaKey("relax.bin_height"));
    spec.relax.binHeight = binHeight.value;
    relax.finish();
    return {meanSpeed, binHeight};
}

/// run.remove_bottom_at: "never" or a time within the run; the default, 0, only with a bottom wall
/// (without one there is nothing to remove, so the default is "never").
void readRemoveBottomAt(TableReader& run, const Field<double>& duration, bool hasBottom, RunSpec& spec,
                        Diagnostics& diag) {
    RealRange withinRun{0.0, duration.value, false, false, "s"};
    spec.removeBottomAt = hasBottom ? std::optional<double>(0.0) : std::nullopt;
    const std::string removeAllowed = "\"never\" or float in [0, run.duration], unit s";
    const auto removeAt = run.wordOrReal("remove_bottom_at", "never", removeAllowed);
    if (removeAt.word) spec.removeBottomAt = std::nullopt;
    if (const auto seconds = removeAt.number) {
        if (!hasBottom) {
            diag.report(removeAt.where, "run.remove_bottom_at", "the container has no bottom wall to remove",
                        "\"never\" or absent when container.walls has no \"bottom\"");
        } else if (!(*seconds >= 0.0) || (duration.ok && !(*seconds <= duration.value)) || std::isinf(*seconds)) {
            diag.report(removeAt.where, "run.remove_bottom_at", "value " + formatReal(*seconds) + " is out of range",
                        duration.ok ? "\"never\" or " + withinRun.describe() + " (run.duration)" : removeAllowed);
        } else {
            spec.removeBottomAt = seconds;
        }
    }
}

/// run.tc: "auto" (the default) or a finite time.
void readTc(TableReader& run, RunSpec& spec, Diagnostics& diag) {
    const std::string tcAllowed = "\"auto\" or float in [0, inf), unit s";
    const auto tc = run.wordOrReal("tc", "auto", tcAllowed);
    spec.tc = std::nullopt;  // "auto"
    if (const auto seconds = tc.number) {
        if (!(*seconds >= 0.0) || std::isinf(*seconds))
            diag.report(tc.where, "run.tc", "value " + formatReal(*seconds) + " is out of range", tcAllowed);
        else
            spec.tc = seconds;
    }
}

/// The run's state files: dumps at run.dump_times and every run.dump_interval (at most kMaxDumps
/// in all), checkpoints every run.checkpoint_interval.
void readDumpsAndCheckpoints(TableReader& run, const Field<double>& duration, RunSpec& spec, Diagnostics& diag) {
    RealRange withinRun{0.0, duration.value, false, false, "s"};
    // With an invalid duration, check dump times only for sign, not against the duration.
    auto dumpTimes = run.realArray("dump_times", {}, duration.ok ? withinRun : nonNegative("s"));
    spec.dumpTimes = dumpTimes.value;
    std::sort(spec.dumpTimes.begin(), spec.dumpTimes.end());
    if (auto twin = std::adjacent_find(spec.dumpTimes.begin(), spec.dumpTimes.end()); twin != spec.dumpTimes.end()) {
        diag.report(dumpTimes.where, "run.dump_times", "time " + formatReal(*twin) + " is listed twice",
                    "distinct times");
    }
    const auto checkpointInterval = run.real("checkpoint_interval", 0.0, positive("s"));
    if (checkpointInterval.given && checkpointInterval.ok) spec.checkpointInterval = checkpointInterval.value;
    auto dumpInterval = run.real("dump_interval", 0.0, positive("s"));
    if (dumpInterval.given && dumpInterval.ok) spec.dumpInterval = dumpInterval.value;
    const double listedDumps = static_cast<double>(spec.dumpTimes.size());
    if (spec.dumpInterval && duration.ok) {
        checkCount(diag, dumpInterval.where, "run.dump_interval", dumpInterval.value,
                   std::floor(duration.value / dumpInterval.value) + listedDumps, kMaxDumps, "dumps",
                   "run.duration / run.dump_interval, plus run.dump_times",
                   "run.dump_interval >= " + formatShort(duration.value / std::max(1.0, kMaxDumps - listedDumps)) +
                       " s");
    } else {
        checkCount(diag, dumpTimes.where, "run.dump_times", listedDumps, listedDumps, kMaxDumps, "dumps",
                   "times listed", "fewer times");
    }
}

/// [run], after [container]: the bottom wall decides remove_bottom_at. Returns run.duration for
/// the output tables and the rules across tables.
Field<double> readRun(TableReader& root, SceneSpec& spec, Diagnostics& diag) {
    TableReader run = root.table("run");
    auto duration = run.real(schemaKey("run.duration"));
    spec.run.duration = duration.value;
    readRemoveBottomAt(run, duration, hasWall(spec.container.walls, WallSide::Bottom), spec.run, diag);
    readTc(run, spec.run, diag);
    auto sampleInterval = run.real(schemaKey("run.sample_interval"));
    spec.run.sampleInterval = sampleInterval.value;
    if (duration.ok && sampleInterval.value > 0.0)
        checkCount(diag, sampleInterval.where, "run.sample_interval", sampleInterval.value,
                   std::floor(duration.value / sampleInterval.value), kMaxSamples, "samples",
                   "run.duration / run.sample_interval",
                   "0 (none) or >= " + formatShort(duration.value / kMaxSamples) + " s");
    readDumpsAndCheckpoints(run, duration, spec.run, diag);
    spec.run.stallRate = run.real(schemaKey("run.stall_rate")).value;
    run.finish();
    return duration;
}

/// [engine]; returns engine.cell_size for the rules across tables.
Field<double> readEngine(TableReader& root, SceneSpec& spec) {
    TableReader engine = root.table("engine");
    auto cellSize = engine.real(schemaKey("engine.cell_size"));
    spec.engine.cellSize = cellSize.value;
    spec.engine.resortInterval = engine.real(schemaKey("engine.resort_interval")).value;
    engine.finish();
    return cellSize;
}

/// The particle count and duration, where valid, for the output tables' ranges.
OutputContext outputContextOf(const ParticleKeys& particles, const Field<double>& duration) {
    OutputContext outputs;
    if (particles.count.given && particles.count.ok) outputs.particleCount = particles.count.value;
    if (duration.ok) outputs.duration = duration.value;
    return outputs;
}

// ---------------------------------------------------------------------------------------------
// Rules across tables, for a lattice start: only a lattice knows every particle (and its
// diameters) before the run; a start file's rows are checked when the file is read.

/// The keys the rules across tables check against each other, as the tables' readers left them.
struct SceneKeys {
    ParticleKeys particles;
    LatticeKeys lattice;
    ContainerKeys container;
    Field<std::vector<double>> g;
    RelaxKeys relax;
    Field<double> duration;
    Field<double> cellSize;
};

/// A lattice row, walls or period: "lattice row of N particles (W m) does not fit width L m".
void reportRowTooWide(const SceneKeys& keys, double rowWidth, std::int64_t fits, Diagnostics& diag) {
    const auto& row = keys.lattice.row;
    const auto& width = keys.container.width;
    diag.report(row.where, "lattice.row",  // the [lattice] header when row is defaulted
                "lattice row of " + std::to_string(row.value) + " particles (" + formatShort(rowWidth) +
                    " m) does not fit width " + formatShort(width.value) + " m",
                fits >= 2 ? "row <= " + std::to_string(fits) + " for this width, diameter and gap"
                          : std::string("a wider container or smaller particles"));
}

/// The bottom row between the side walls, or within the period along x.
void checkRowFits(const SceneKeys& keys, const std::vector<WallSide>& wallList, double spacing, Diagnostics& diag) {
    const double maxDiameter = keys.particles.maxDiameter;
    const auto& row = keys.lattice.row;
    const auto& width = keys.container.width;
    if (hasWall(wallList, WallSide::Left) && hasWall(wallList, WallSide::Right)) {
        double rowWidth = static_cast<double>(row.value - 1) * spacing + maxDiameter;
        if (rowWidth > width.value * (1.0 + kFitTolerance)) {
            auto fits = static_cast<std::int64_t>(std::floor((width.value - maxDiameter) / spacing)) + 1;
            reportRowTooWide(keys, rowWidth, fits, diag);
        }
    } else if (keys.container.periodicX.value) {
        double rowWidth = static_cast<double>(row.value) * spacing;
        if (rowWidth > width.value * (1.0 + kFitTolerance)) {
            auto fits = static_cast<std::int64_t>(std::floor(width.value / spacing));
            reportRowTooWide(keys, rowWidth, fits, diag);
        }
    }
}

/// The whole lattice within the period along z.
void checkPeriodicHeightFits(const SceneKeys& keys, double spacing, Diagnostics& diag) {
    const auto& height = keys.container.height;
    const auto& count = keys.particles.count;
    if (keys.container.periodicZ.value && keys.container.hasTopSpace && count.given && count.ok) {
        std::int64_t rows = latticeRows(count.value, keys.lattice.row.value, keys.container.periodicX.value);
        double latticeHeight = static_cast<double>(rows) * spacing * std::sqrt(3.0) / 2.0;
        if (latticeHeight > height.value * (1.0 + kFitTolerance)) {
            diag.report(height.where, "container.height",
                        "lattice of " + std::to_string(rows) + " rows (" + formatShort(latticeHeight) +
                            " m) does not fit height " + formatShort(height.value) + " m",
                        "height >= " + formatShort(latticeHeight) + " m for this lattice");
        }
    }
}

/// engine.cell_size, when given, holds the largest particle.
void checkCellSize(const SceneKeys& keys, Diagnostics& diag) {
    const auto& cellSize = keys.cellSize;
    const double maxDiameter = keys.particles.maxDiameter;
    if (cellSize.ok && cellSize.value > 0.0 && cellSize.value < maxDiameter) {
        diag.report(cellSize.where, "engine.cell_size",
                    "cell " + formatReal(cellSize.value) + " m is smaller than the largest diameter " +
                        formatShort(maxDiameter) + " m",
                    "0 (automatic) or >= the largest diameter");
    }
}

/// The lattice in the container, and the cells that hold its particles.
void checkLatticeFits(const SceneKeys& keys, const SceneSpec& spec, Diagnostics& diag) {
    const ParticleKeys& particles = keys.particles;
    const LatticeKeys& lattice = keys.lattice;
    if (!(spec.lattice && lattice.row.ok && lattice.gap.ok && keys.container.width.ok && particles.diameter.ok &&
          particles.diameters.ok))
        return;
    double spacing = particles.maxDiameter * (1.0 + lattice.gap.value);
    checkRowFits(keys, spec.container.walls, spacing, diag);
    checkPeriodicHeightFits(keys, spacing, diag);
    checkCellSize(keys, diag);
}

/// Where a lattice start's particles are at t = 0, and what bounds them (sim::triangularLattice).
struct LatticeExtent {
    double d = 0.0;  ///< the largest diameter
    double rowHeight = 0.0;
    std::int64_t rows = 0;
    double z0 = 0.0;     ///< the first row's centres
    double top = 0.0;    ///< the top row's upper edge
    double width = 0.0;  ///< the bottom row's width, or its period
    bool topWall = false;
    bool boundedX = false;  ///< by walls or a period
    bool boundedZ = false;
};

/// The extent for the keys that passed checkLatticeLimits' guard.
LatticeExtent latticeExtentOf(const SceneKeys& keys, const std::vector<WallSide>& wallList) {
    const auto& row = keys.lattice.row;
    const bool periodicX = keys.container.periodicX.value;
    LatticeExtent extent;
    extent.d = keys.particles.maxDiameter;
    const double spacing = extent.d * (1.0 + keys.lattice.gap.value);
    extent.rowHeight = spacing * std::sqrt(3.0) / 2.0;
    extent.rows = latticeRows(keys.particles.count.value, row.value, periodicX);
    // sim::triangularLattice puts the first row's centres at d (1 + gap) / 2.
    extent.z0 = 0.5 * spacing;
    extent.top = extent.z0 + static_cast<double>(extent.rows - 1) * extent.rowHeight + 0.5 * extent.d;
    extent.width =
        periodicX ? static_cast<double>(row.value) * spacing : static_cast<double>(row.value - 1) * spacing + extent.d;
    extent.topWall = hasWall(wallList, WallSide::Top);
    extent.boundedX = periodicX || (hasWall(wallList, WallSide::Left) && hasWall(wallList, WallSide::Right));
    extent.boundedZ = keys.container.periodicZ.value || (hasWall(wallList, WallSide::Bottom) && extent.topWall);
    return extent;
}

/// The lattice below the top wall; a top wall without a height is reported with container.walls.
void checkBelowTopWall(const SceneKeys& keys, const LatticeExtent& extent, Diagnostics& diag) {
    const auto& height = keys.container.height;
    const auto& count = keys.particles.count;
    const auto& row = keys.lattice.row;
    const double d = extent.d;
    const std::int64_t rows = extent.rows;
    if (extent.topWall && keys.container.hasTopSpace && extent.top > height.value * (1.0 + kFitTolerance)) {
        const double fitRows = std::clamp(std::floor((height.value - extent.z0 - 0.5 * d) / extent.rowHeight) + 1.0,
                                          0.0, static_cast<double>(rows));
        const auto full = static_cast<std::int64_t>(fitRows);
        const std::int64_t fits = keys.container.periodicX.value
                                      ? full * row.value
                                      : (full / 2) * (2 * row.value - 1) + (full % 2) * row.value;
        diag.report(count.where, "particles.count",
                    std::to_string(count.value) + " particles fill " + std::to_string(rows) +
                        " lattice rows (lattice.row = " + std::to_string(row.value) +
                        "), reaching z = " + formatShort(extent.top) +
                        " m, above the top wall at container.height = " + formatShort(height.value) + " m",
                    fits > 0 ? "count <= " + std::to_string(fits) + " (" + std::to_string(full) +
                                   " rows) for this height, lattice.row, diameter and gap"
                             : std::string("a taller container: no lattice row fits"));
    }
}

/// The engine's neighbour grid: cells of the largest diameter (or engine.cell_size) over the box,
/// or over twice the lattice along an open axis (sim/Engine.cpp, buildGrid); a periodic axis at
/// least 3 cells long.
void checkNeighbourGrid(const SceneKeys& keys, const LatticeExtent& extent, Diagnostics& diag) {
    const auto& width = keys.container.width;
    const auto& height = keys.container.height;
    const bool boundedX = extent.boundedX, boundedZ = extent.boundedZ;
    const double side = std::max(keys.cellSize.value, extent.d);
    const double ex = boundedX ? width.value : 2.0 * extent.width;
    const double ez = boundedZ ? height.value : 2.0 * extent.top;
    const double cells = gridCellsFor(ex, ez, side);
    if (cells > kMaxGridCells) {
        const bool alongX = ex >= ez;
        const char* key = alongX ? (boundedX ? "container.width" : "lattice.row")
                                 : (boundedZ ? "container.height" : "particles.count");
        const Location& where = alongX ? (boundedX ? width.where : keys.lattice.row.where)
                                       : (boundedZ ? height.where : keys.particles.count.where);
        diag.report(where, key,
                    "the neighbour grid needs " + formatShort(cells) + " cells of " + formatShort(side) +
                        " m (the largest diameter or engine.cell_size) for " + formatShort(ex) + " m x " +
                        formatShort(ez) + " m",
                    "at most " + formatShort(kMaxGridCells) + " (2^26) cells");
    }
    const auto periodicCells = [&](bool periodic, const Field<double>& period, const char* key) {
        if (periodic && period.value > 0.0 && std::floor(period.value / side) < 3.0)  // 0: reported above
            diag.report(period.where, key,
                        "the periodic axis is " + formatShort(period.value / side) + " cells of " + formatShort(side) +
                            " m (the largest diameter or engine.cell_size) long",
                        ">= 3 cells: " + formatShort(3.0 * side) + " m");
    };
    periodicCells(keys.container.periodicX.value, width, "container.width");
    periodicCells(keys.container.periodicZ.value, height, "container.height");
}

/// How far the pile falls over the run, |g| T^2 / 2 + v T, where nothing holds it; else 0.
double pileFall(const SceneKeys& keys, const SceneSpec& spec, const LatticeExtent& extent) {
    const auto& wallList = spec.container.walls;
    const double gravityNorm = std::hypot(spec.gravity.gx, spec.gravity.gz);
    const bool falls =
        (!keys.container.periodicZ.value && (!hasWall(wallList, WallSide::Bottom) || spec.run.removeBottomAt)) ||
        (spec.gravity.gx != 0.0 && !extent.boundedX);
    return falls && keys.duration.ok ? fallDistance(gravityNorm, keys.relax.meanSpeed.value, keys.duration.value) : 0.0;
}

/// The fall within the engine's cell coordinates, which are ints.
void checkFall(const SceneKeys& keys, const LatticeExtent& extent, double fall, Diagnostics& diag) {
    const auto& duration = keys.duration;
    if (fall > kMaxExtentInDiameters * extent.d) {
        diag.report(duration.where, "run.duration",
                    "value " + formatShort(duration.value) + " s: the pile falls |g| T^2 / 2 + v T = " +
                        formatShort(fall) + " m, " + formatShort(fall / extent.d) + " largest diameters",
                    "a fall of at most " + formatShort(kMaxExtentInDiameters) +
                        " diameters (the engine's cell coordinates are ints)");
    }
}

/// Energies of the heaviest particle (Limits.hpp, kMaxParticleEnergy), the potential one over the
/// box or pile height and the fall.
void checkParticleEnergies(const SceneKeys& keys, const SceneSpec& spec, const LatticeExtent& extent, double fall,
                           Diagnostics& diag) {
    const auto& density = keys.particles.density;
    const auto& meanSpeed = keys.relax.meanSpeed;
    const auto& height = keys.container.height;
    const double d = extent.d;
    const double gravityNorm = std::hypot(spec.gravity.gx, spec.gravity.gz);
    const double mass = density.value * std::numbers::pi * d * d * d / 6.0;
    const double kinetic = mass * meanSpeed.value * meanSpeed.value;
    const double heightReached = (extent.boundedZ ? std::max(height.value, extent.top) : extent.top) + fall;
    const double potential = mass * gravityNorm * heightReached;
    const std::string massText = "m = " + formatShort(mass) +
                                 " kg from particles.density = " + formatShort(density.value) +
                                 " kg/m^3 and d = " + formatShort(d) + " m";
    const std::string energyAllowed = "at most " + formatShort(kMaxParticleEnergy) + " J per particle";
    // Blame the density where the energy would be within the bound at the default density.
    const double defaultMass = 3900.0 * std::numbers::pi * d * d * d / 6.0;
    const auto blame = [&](double withDefaultDensity, const Location& where, const char* key) {
        const bool dense = density.given && withDefaultDensity <= kMaxParticleEnergy;
        return std::pair<const Location&, const char*>(dense ? density.where : where,
                                                       dense ? "particles.density" : key);
    };
    if (!(kinetic <= kMaxParticleEnergy)) {
        const auto [where, key] =
            blame(defaultMass * meanSpeed.value * meanSpeed.value, meanSpeed.where, "relax.mean_speed");
        diag.report(where, key,
                    "the kinetic energy m v^2 = " + formatShort(kinetic) + " J (" + massText +
                        ", v = relax.mean_speed = " + formatShort(meanSpeed.value) + " m/s)",
                    energyAllowed);
    }
    if (!(potential <= kMaxParticleEnergy)) {
        const auto [where, key] = blame(defaultMass * gravityNorm * heightReached, keys.g.where, "gravity.g");
        diag.report(where, key,
                    "the potential energy m |g| h = " + formatShort(potential) + " J (" + massText +
                        ", |g| = " + formatShort(gravityNorm) + " m/s^2, h = " + formatShort(heightReached) +
                        " m: the box or pile height and the fall)",
                    energyAllowed);
    }
}

/// Steady relaxation's profile bins over the box or the pile (sim/Preparation.cpp, Profiles).
void checkProfileBins(const SceneKeys& keys, const SceneSpec& spec, const LatticeExtent& extent, Diagnostics& diag) {
    const auto& binHeight = keys.relax.binHeight;
    if (spec.relax.mode == RelaxMode::Steady && binHeight.ok && binHeight.value > 0.0) {
        const double extentZ = extent.boundedZ ? keys.container.height.value : extent.top;
        checkCount(diag, binHeight.where, "relax.bin_height", binHeight.value, std::ceil(extentZ / binHeight.value),
                   kMaxProfileBins, "profile bins", "the box's or the pile's height / relax.bin_height",
                   "0 (5 d) or >= " + formatShort(extentZ / kMaxProfileBins) + " m");
    }
}

/// The limits of docs/scene.md ("Limits"), each at the key that sets it.
void checkLatticeLimits(const SceneKeys& keys, const SceneSpec& spec, Diagnostics& diag) {
    const ParticleKeys& particles = keys.particles;
    if (!(spec.lattice && particles.count.given && particles.count.ok && keys.lattice.row.ok && keys.lattice.gap.ok &&
          keys.container.width.ok && keys.container.height.ok && particles.diameter.ok && particles.diameters.ok &&
          particles.density.ok && keys.relax.meanSpeed.ok && keys.g.ok && keys.cellSize.ok))
        return;
    const LatticeExtent extent = latticeExtentOf(keys, spec.container.walls);
    checkBelowTopWall(keys, extent, diag);
    checkNeighbourGrid(keys, extent, diag);
    const double fall = pileFall(keys, spec, extent);
    checkFall(keys, extent, fall, diag);
    checkParticleEnergies(keys, spec, extent, fall, diag);
    checkProfileBins(keys, spec, extent, diag);
}

/// Reads and checks the whole document; problems go to `diag`.
SceneSpec validate(const toml::table& doc, const std::string& sourceName, Diagnostics& diag) {
    SceneSpec spec;
    spec.sourcePath = sourceName;
    TableReader root(&doc, "", diag.locate(&doc), diag);
    if (!readVersion(root, diag)) return spec;
    spec.version = static_cast<int>(kSupportedVersion);
    readNameAndSeed(root, sourceName, spec);

    SceneKeys keys;
    keys.particles = readParticles(root, spec, diag);
    keys.lattice = readLattice(root, spec);
    const StartKeys start = readStart(root);
    checkOneStart(root, keys.lattice, start, diag);
    checkDiameterSpread(keys.particles, start, diag);
    checkLatticeCount(keys.particles, keys.lattice, diag);
    if (start.present) spec.start = resolveStartFile(start, sourceName, diag);
    keys.container = readContainer(root, spec, diag);
    keys.g = readGravity(root, spec);
    readMaterials(root, spec);
    keys.relax = readRelax(root, spec, diag);
    keys.duration = readRun(root, spec, diag);
    keys.cellSize = readEngine(root, spec);
    readOutputs(root, outputContextOf(keys.particles, keys.duration), spec, diag);
    root.finish();

    checkLatticeFits(keys, spec, diag);
    checkLatticeLimits(keys, spec, diag);
    return spec;
}

/// Line "key = value".
void writeKey(std::ostringstream& out, std::string_view key, const std::string& value) {
    out << key << " = " << value << '\n';
}

/// Writes the keys of the schema's `table` in its order: a key bound to a member of Spec from
/// `spec` (scene/Schema.hpp), any other through `written(row)`, which returns its text, or nothing
/// for a key left out (it may also write rows of its own, as a note row does).
template <class Spec, class Written>
void writeTable(std::ostringstream& out, std::string_view table, const Spec& spec, Written written) {
    for (const SchemaKey* row : schemaTable(table)) {
        const bool bound = row->valueOf && row->owner == std::type_index(typeid(Spec));
        if (const std::optional<std::string> value = bound ? row->valueIn(spec) : written(*row))
            writeKey(out, row->key, *value);
    }
}

/// For tables whose every key is bound.
template <class Spec>
void writeTable(std::ostringstream& out, std::string_view table, const Spec& spec) {
    writeTable(out, table, spec, [](const SchemaKey& row) -> std::optional<std::string> {
        assert(false && "writeTable: a key of the table is not bound to its spec");
        return "\"" + row.key + "\"";
    });
}

void writeStyle(std::ostringstream& out, const PictureStyle& style) {
    writeTable(out, "picture", style, [&](const SchemaKey& row) -> std::optional<std::string> {
        if (row.key == "colour") return tomlString(colourModeName(style.colour));
        if (row.key == "scale") return style.scaleOverRun ? tomlString("run") : realList(style.scale);
        assert(false && "writeStyle: a picture key without a writer");
        return std::nullopt;
    });
}

/// A [[movie]] or [[snapshots]] table: its note row *picture style* stands for the style's keys.
template <class Spec>
void writePicture(std::ostringstream& out, std::string_view table, const Spec& picture) {
    out << "\n[[" << table << "]]\n";
    writeTable(out, table, picture, [&](const SchemaKey& row) -> std::optional<std::string> {
        if (row.isNote()) writeStyle(out, picture.style);
        return std::nullopt;
    });
}

/// One [[figure]] with the keys of its kind; the other kinds' fields stay at their defaults.
void writeFigure(std::ostringstream& out, const FigureSpec& figure) {
    out << "\n[[figure]]\n";
    const auto written = [&](const SchemaKey& row) -> std::optional<std::string> {
        if (row.key == "kind") return tomlString(figureKindName(figure.kind));
        if (row.key == "quantities") {
            std::vector<std::string> quantities;
            for (auto quantity : figure.quantities) quantities.emplace_back(particleQuantityName(quantity));
            return stringList(quantities);
        }
        if (row.key == "quantity") return tomlString(profileQuantityName(figure.profile));
        assert(false && "writeFigure: a figure key without a writer");
        return std::nullopt;
    };
    writeTable(out, "figure", figure, written);
    writeTable(out, "figure." + std::string(figureKindName(figure.kind)), figure, written);
}

void writeTrajectory(std::ostringstream& out, const TrajectorySpec& trajectory) {
    out << "\n[[trajectory]]\n";
    writeTable(out, "trajectory", trajectory, [&](const SchemaKey& row) -> std::optional<std::string> {
        if (row.key == "format") return tomlString(trajectoryFormatName(trajectory.format));
        // One of the two schedules, as given, so that the round trip reads the same one.
        if (row.key == "interval")
            return trajectory.times.empty() ? std::optional(tomlReal(trajectory.interval)) : std::nullopt;
        if (row.key == "times")
            return trajectory.times.empty() ? std::nullopt : std::optional(realList(trajectory.times));
        if (row.key == "fields") {
            std::vector<std::string> fields;
            for (auto field : trajectory.fields) fields.emplace_back(trajectoryFieldName(field));
            return stringList(fields);
        }
        assert(false && "writeTrajectory: a trajectory key without a writer");
        return std::nullopt;
    });
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Public API

SceneError::SceneError(std::vector<std::string> problems)
    : std::runtime_error(joinLines(problems)), m_problems(std::move(problems)) {}

std::optional<toml::table> parseOverrideValue(std::string_view text, std::string& problem, std::string_view source) {
    // TOML first; a bare word stands for a string (--set relax.mode=steady).
    const std::string_view valueText = trim(text);
    const std::string assignment = "v = " + std::string(valueText);
    if (auto textProblem = prescanText(assignment)) {
        problem = textProblem->text;
        return std::nullopt;
    }
    std::optional<toml::table> parsed;
    try {
        parsed = toml::parse(assignment, source);
    } catch (const toml::parse_error& error) {
        problem = std::string(error.description());
    }
    if (!parsed && isBareWord(valueText)) {
        // Quoting is safe: a bare word has no quotes or backslashes.
        parsed = toml::parse("v = \"" + std::string(valueText) + "\"", source);
    }
    // Exactly one key: "1\nother = 2" must not smuggle in a second key.
    if (parsed && (parsed->size() != 1 || !parsed->contains("v"))) {
        parsed.reset();
        problem = "more than one value";
    }
    return parsed;
}

std::vector<Override> parseOverrides(const std::vector<std::string>& texts) {
    std::vector<Override> overrides;
    for (const std::string& text : texts) overrides.push_back(parseOverride(text));
    return overrides;
}

Override parseOverride(std::string_view text) {
    std::size_t equals = text.find('=');
    if (equals == std::string_view::npos) {
        throw SceneError({"--set " + std::string(text) +
                          ": expected key.path=value (allowed: e.g. "
                          "--set material.particle.restitution=0.9)"});
    }
    Override override{std::string(trim(text.substr(0, equals))), std::string(text.substr(equals + 1))};
    if (auto problem = keyPathProblem(override.keyPath))
        throw SceneError({"--set " + shortText(override.keyPath) + ": " + *problem});
    auto segments = splitKeyPath(override.keyPath);
    if (!std::all_of(segments.begin(), segments.end(), [](const std::string& s) { return isBareKey(s); })) {
        throw SceneError({"--set " + shortText(text) + ": '" + override.keyPath +
                          "' is not a key path (allowed: keys of letters, digits, '_' and '-', separated by '.')"});
    }
    return override;
}

std::string tomlTextProblem(std::string_view text, const std::string& sourceName) {
    const auto problem = prescanText(text);
    if (!problem) return "";
    return sourceName + ":" + std::to_string(problem->line) + ":" + std::to_string(problem->column) + ": " +
           problem->text;
}

SceneSpec parseSceneText(std::string_view text, const std::string& sourceName, const std::vector<Override>& overrides) {
    // Limits first: toml++ must never see what could exhaust its stack.
    if (auto problem = prescanText(text)) {
        throw SceneError({sourceName + ":" + std::to_string(problem->line) + ":" + std::to_string(problem->column) +
                          ": " + problem->text});
    }
    try {
        toml::table doc;
        try {
            doc = toml::parse(text, std::string_view(sourceName));
        } catch (const toml::parse_error& error) {
            // toml++ reports a few errors (e.g. at the end of the text) at line 0.
            const auto& begin = error.source().begin;
            throw SceneError({sourceName + ":" + std::to_string(std::max<std::uint32_t>(begin.line, 1)) + ":" +
                              std::to_string(std::max<std::uint32_t>(begin.column, 1)) +
                              ": TOML syntax error: " + std::string(error.description())});
        }
        Diagnostics diag(sourceName);
        const double durationOfFile = fileDuration(doc);
        applyOverrides(doc, overrides, diag);
        std::vector<std::string> warnings = dropTimesBeyondOverriddenDuration(doc, diag, durationOfFile);
        SceneSpec spec = validate(doc, sourceName, diag);
        if (!diag.empty()) throw SceneError(diag.sortedProblems());
        spec.warnings = std::move(warnings);
        return spec;
    } catch (const SceneError&) {
        throw;
    } catch (const std::exception& error) {
        // Anything else (e.g. std::bad_alloc) still ends as a problem of this scene, not a crash.
        throw SceneError({sourceName + ": cannot read the scene: " + error.what()});
    }
}

SceneSpec parseSceneFile(const std::string& path, const std::vector<Override>& overrides) {
    std::error_code error;
    if (std::filesystem::is_directory(path, error)) throw SceneError({path + ": is a folder, not a scene file"});
    std::ifstream in(path, std::ios::binary);
    if (!in) throw SceneError({path + ": cannot open the scene file"});
    // Read at most one byte past the limit, so that a huge file or a device is never read whole.
    std::string text;
    char chunk[1 << 16];
    while (text.size() <= kMaxSceneBytes) {
        in.read(chunk, sizeof(chunk));
        if (in.gcount() <= 0) break;
        text.append(chunk, static_cast<std::size_t>(in.gcount()));
    }
    if (in.bad()) throw SceneError({path + ": cannot read the scene file"});
    if (text.size() > kMaxSceneBytes) {
        throw SceneError({path + ": file is too large (allowed: at most " + std::to_string(kMaxSceneBytes) +
                          " bytes; per-particle data belongs in a [start] file)"});
    }
    return parseSceneText(text, path, overrides);
}

std::string resolvedSceneToml(const SceneSpec& spec) {
    std::ostringstream out;
    out << "# Resolved scene: every key with its value in use (schema: docs/scene.md).\n";
    writeTable(out, "", spec, [&]([[maybe_unused]] const SchemaKey& row) -> std::optional<std::string> {
        assert(row.key == "version");
        return std::to_string(spec.version);
    });

    out << "\n[particles]\n";
    writeTable(out, "particles", spec.particles, [&](const SchemaKey& row) -> std::optional<std::string> {
        // count 0 means "from the start file"; an absent key says so, 0 would not validate.
        if (row.key == "count")
            return spec.particles.count > 0 ? std::optional(std::to_string(spec.particles.count)) : std::nullopt;
        assert(row.key == "diameters");
        return spec.particles.diameters.empty() ? std::nullopt : std::optional(realList(spec.particles.diameters));
    });
    if (spec.lattice) {
        out << "\n[lattice]\n";
        writeTable(out, "lattice", *spec.lattice);
    }
    if (spec.start) {
        out << "\n[start]\n";
        writeTable(out, "start", *spec.start);
    }

    out << "\n[container]\n";
    writeTable(out, "container", spec.container,
               [&]([[maybe_unused]] const SchemaKey& row) -> std::optional<std::string> {
                   assert(row.key == "walls");
                   std::vector<std::string> walls;
                   for (WallSide side : spec.container.walls) walls.emplace_back(wallSideName(side));
                   return stringList(walls);
               });

    out << "\n[gravity]\n";
    writeTable(out, "gravity", spec.gravity, [&]([[maybe_unused]] const SchemaKey& row) -> std::optional<std::string> {
        assert(row.key == "g");
        return realList({spec.gravity.gx, spec.gravity.gz});
    });

    const std::pair<const char*, const MaterialSpec*> materials[] = {
        {"particle", &spec.particleMaterial},      {"wall", &spec.wallMaterial},
        {"wall_left", &spec.wallLeftMaterial},     {"wall_right", &spec.wallRightMaterial},
        {"wall_bottom", &spec.wallBottomMaterial}, {"wall_top", &spec.wallTopMaterial}};
    for (const auto& [name, material] : materials) {
        out << "\n[material." << name << "]\n";
        writeTable(out, "material", *material);
    }

    out << "\n[relax]\n";
    writeTable(out, "relax", spec.relax, [&]([[maybe_unused]] const SchemaKey& row) -> std::optional<std::string> {
        assert(row.key == "mode");
        return tomlString(enumName(kRelaxModeNames, spec.relax.mode));
    });

    out << "\n[run]\n";
    writeTable(out, "run", spec.run, [&](const SchemaKey& row) -> std::optional<std::string> {
        if (row.key == "remove_bottom_at")
            return spec.run.removeBottomAt ? tomlReal(*spec.run.removeBottomAt) : "\"never\"";
        assert(row.key == "tc");
        return spec.run.tc ? tomlReal(*spec.run.tc) : "\"auto\"";
    });

    out << "\n[engine]\n";
    writeTable(out, "engine", spec.engine);

    out << "\n[render]\n";
    writeTable(out, "render", spec);

    for (const auto& movie : spec.movies) writePicture(out, "movie", movie);
    for (const auto& snapshots : spec.snapshots) writePicture(out, "snapshots", snapshots);
    for (const auto& figure : spec.figures) writeFigure(out, figure);
    for (const auto& trajectory : spec.trajectories) writeTrajectory(out, trajectory);
    return out.str();
}

}  // namespace grainreel::scene
