/// The scene parser never crashes, hangs or throws anything but SceneError: thousands of
/// generated bad scenes (wrong types, NaN and infinities, huge and tiny numbers, deep nesting,
/// long keys, truncated and byte-flipped paper scenes, binary garbage, unknown and duplicated
/// keys, bad --set overrides) go through parseSceneText in-process. Each must end in a SceneError
/// whose every problem names its place (FILE:LINE or --set key.path), or in a valid scene whose
/// resolved TOML reads back to the same scene. The inputs come from a fixed random stream, so
/// every run tries the same ones; GRAINREEL_FUZZ_TRACE=1 prints each case's name before it is
/// parsed, to find the one that crashed.

#include "scene/SceneParser.hpp"

#include <gtest/gtest.h>

#include <cctype>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <typeinfo>
#include <vector>

namespace grainreel::scene {
namespace {

namespace fs = std::filesystem;

/// splitmix64 (Steele, Lea & Flood 2014): a small, portable stream, the same on every platform.
class Random {
public:
    explicit Random(std::uint64_t seed) : m_state(seed) {}
    std::uint64_t next() {
        std::uint64_t z = (m_state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    /// Uniform in [0, n), n > 0 (the modulo bias is irrelevant here).
    std::size_t below(std::size_t n) { return static_cast<std::size_t>(next() % n); }

private:
    std::uint64_t m_state;
};

std::string readText(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    EXPECT_TRUE(in.good()) << "cannot read " << path;
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// The paper's scenes, the seeds of the mutations.
std::vector<std::string> paperScenes() {
    const fs::path folder = fs::path(GRAINREEL_SOURCE_DIR) / "examples" / "paper";
    return {readText(folder / "fig1a.toml"), readText(folder / "fig1b.toml")};
}

/// A small scene with every kind of table, for the type and value substitutions.
constexpr const char* kAllTables = R"(version = 1
name = "all"
seed = 7
[particles]
count = 40
diameter = 1.0e-3
density = 3900.0
inertia_factor = 0.4
[lattice]
row = 10
gap = 0.01
[container]
width = 12.0e-3
height = 0.0
periodic_x = false
walls = ["left", "right", "bottom"]
[gravity]
g = [0.0, -9.81]
[material.particle]
restitution = 0.9
friction = 0.5
tangential_restitution = 0.2
[material.wall_bottom]
friction = 1.0
[relax]
mode = "steady"
duration = 0.05
mean_speed = 0.05
check_interval = 0.01
tolerance = 0.05
stable_checks = 3
max_duration = 1.0
bin_height = 0.0
[run]
duration = 0.1
remove_bottom_at = 0.0
tc = "auto"
sample_interval = 1.0e-4
dump_times = [0.0, 0.05]
stall_rate = 1.0e6
[engine]
cell_size = 0.0
resort_interval = 20.0
[render]
backend = "auto"
[[movie]]
name = "m"
colour = "dv"
view = [0.0, 0.0, 0.012, 0.02]
frame_interval = 1.0e-3
start = 0.0
end = 0.1
fps = 25
crf = 20
preset = "veryfast"
[[snapshots]]
name = "s"
particles = [1, 2, 3]
times = [0.0, 0.05]
msaa = 4
[[figure]]
name = "f"
kind = "particle_series"
particles = [1]
quantities = ["vz", "omega_r"]
[[figure]]
name = "p"
kind = "profile"
quantity = "pressure"
times = [0.05]
)";

/// Values that no key takes, or only some: wrong types, NaN, infinities, the ends of double and
/// int64, denormals, dates, nesting.
const std::vector<std::string> kBadValues = {
    "nan",
    "+nan",
    "-nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "1e-320",
    "-1e-320",
    "4.9e-324",
    "0.0",
    "-0.0",
    "0",
    "-1",
    "9223372036854775807",
    "-9223372036854775808",
    "2147483648",
    "9223372036854775808",
    "0x7FFFFFFFFFFFFFFF",
    "1e999",
    "\"text\"",
    "\"\"",
    "''",
    "true",
    "false",
    "[]",
    "[[]]",
    "[1, \"a\"]",
    "[nan, inf]",
    "[1e308, -1e308]",
    "{}",
    "{ a = 1 }",
    "1979-05-27",
    "07:32:00",
    "1979-05-27T07:32:00Z",
    "[[[[[[[[1]]]]]]]]",
    "{ a = { b = { c = [1] } } }",
    "\"\\u0000\"",
};

/// The lines "key = value" of a scene, by index.
std::vector<std::size_t> keyLines(const std::vector<std::string>& lines) {
    std::vector<std::size_t> indices;
    for (std::size_t i = 0; i < lines.size(); ++i) {
        const std::string& line = lines[i];
        if (!line.empty() && line[0] != '#' && line[0] != '[' && line.find(" = ") != std::string::npos)
            indices.push_back(i);
    }
    return indices;
}

std::vector<std::string> splitLines(const std::string& text) {
    std::vector<std::string> lines;
    std::size_t start = 0;
    while (start < text.size()) {
        std::size_t end = text.find('\n', start);
        if (end == std::string::npos) end = text.size();
        lines.push_back(text.substr(start, end - start));
        start = end + 1;
    }
    return lines;
}

std::string joinLines(const std::vector<std::string>& lines) {
    std::string text;
    for (const auto& line : lines) text += line + "\n";
    return text;
}

std::string repeated(const std::string& part, std::size_t count, const std::string& separator = "") {
    std::string text;
    for (std::size_t i = 0; i < count; ++i) text += (i ? separator : "") + part;
    return text;
}

/// Runs the cases and counts them; each failure names its case.
class SceneFuzz : public ::testing::Test {
protected:
    /// One case: the outcome must be a valid scene that round-trips, or a SceneError whose every
    /// problem is located, within a second.
    void expectHandled(const std::string& name, const std::string& text, const std::vector<Override>& overrides = {}) {
        static const bool trace = std::getenv("GRAINREEL_FUZZ_TRACE") != nullptr;
        if (trace) std::fprintf(stderr, "fuzz case %s (%zu bytes)\n", name.c_str(), text.size());
        ++m_cases;
        const std::string source = "fuzz/" + name + ".toml";
        const auto begin = std::chrono::steady_clock::now();
        try {
            SceneSpec spec = parseSceneText(text, source, overrides);
            ++m_valid;
            SceneSpec again = parseSceneText(resolvedSceneToml(spec), source);
            spec.warnings.clear();
            EXPECT_EQ(again, spec) << name << ": the resolved scene reads back differently";
        } catch (const SceneError& error) {
            EXPECT_FALSE(error.problems().empty()) << name << ": SceneError without problems";
            for (const std::string& problem : error.problems()) {
                const bool fileLine = problem.size() > source.size() + 1 && problem.starts_with(source + ":") &&
                                      std::isdigit(static_cast<unsigned char>(problem[source.size() + 1]));
                EXPECT_TRUE(fileLine || problem.starts_with("--set "))
                    << name << ": a problem without its place: " << problem.substr(0, 300);
            }
        } catch (const std::exception& error) {
            ADD_FAILURE() << name << ": " << typeid(error).name() << ": " << error.what();
        } catch (...) {
            ADD_FAILURE() << name << ": an exception of unknown type";
        }
        // A second is a thousand times a normal parse: anything near it would be a hang in a loop.
        EXPECT_LT(std::chrono::steady_clock::now() - begin, std::chrono::seconds(1)) << name << " took too long";
    }

    /// Prints how many cases ran; each test must run at least `minimum`.
    void expectAtLeast(std::size_t minimum) {
        EXPECT_GE(m_cases, minimum);
        std::printf("%zu cases, %zu valid scenes\n", m_cases, m_valid);
    }

    std::size_t m_cases = 0;
    std::size_t m_valid = 0;
};

// Every bad value in every key of the scene with every table; 8 of them, drawn, in each key of
// the paper's scenes (all of them there would triple the test's time for little more).
TEST_F(SceneFuzz, BadValuesInEveryKey) {
    Random random(4);
    std::vector<std::string> scenes = paperScenes();
    scenes.emplace_back(kAllTables);
    for (std::size_t s = 0; s < scenes.size(); ++s) {
        const bool allValues = s + 1 == scenes.size();
        const std::vector<std::string> lines = splitLines(scenes[s]);
        for (std::size_t index : keyLines(lines)) {
            const std::string key = lines[index].substr(0, lines[index].find(" = "));
            for (std::size_t draw = 0; draw < (allValues ? kBadValues.size() : 8); ++draw) {
                const std::size_t v = allValues ? draw : random.below(kBadValues.size());
                std::vector<std::string> changed = lines;
                changed[index] = key + " = " + kBadValues[v];
                expectHandled("value-" + std::to_string(s) + "-" + std::to_string(index) + "-" + std::to_string(v),
                              joinLines(changed));
            }
        }
    }
    expectAtLeast(2000);
}

TEST_F(SceneFuzz, TruncatedPaperScenes) {
    Random random(1);
    std::vector<std::string> scenes = paperScenes();
    scenes.emplace_back(kAllTables);
    for (std::size_t s = 0; s < scenes.size(); ++s) {
        for (int i = 0; i < 150; ++i) {
            const std::size_t length = random.below(scenes[s].size());
            expectHandled("truncated-" + std::to_string(s) + "-at-" + std::to_string(length),
                          scenes[s].substr(0, length));
        }
    }
    expectAtLeast(450);
}

TEST_F(SceneFuzz, ByteFlipsOfPaperScenes) {
    Random random(2);
    // Bytes that TOML gives meaning, beside random ones.
    const std::string special = std::string("[]{}=.,\"'#\\\n\r\t +-_eE0") + '\0' + "\xFF\xC3\x80";
    std::vector<std::string> scenes = paperScenes();
    scenes.emplace_back(kAllTables);
    for (std::size_t s = 0; s < scenes.size(); ++s) {
        for (int i = 0; i < 200; ++i) {
            std::string text = scenes[s];
            const std::size_t flips = 1 + random.below(8);
            for (std::size_t f = 0; f < flips; ++f) {
                const std::size_t at = random.below(text.size());
                text[at] =
                    random.below(2) ? special[random.below(special.size())] : static_cast<char>(random.below(256));
            }
            expectHandled("flipped-" + std::to_string(s) + "-" + std::to_string(i), text);
        }
    }
    expectAtLeast(600);
}

TEST_F(SceneFuzz, BinaryAndTomlLikeGarbage) {
    Random random(3);
    const std::string alphabet = "[]{}=.,\"'#\n ab1_-";
    for (int i = 0; i < 150; ++i) {
        std::string bytes(1 + random.below(4096), '\0');
        for (char& c : bytes) c = static_cast<char>(random.below(256));
        expectHandled("binary-" + std::to_string(i), bytes);
        std::string toml(1 + random.below(2048), ' ');
        for (char& c : toml) c = alphabet[random.below(alphabet.size())];
        expectHandled("toml-like-" + std::to_string(i), "version = 1\n" + toml);
    }
    expectHandled("empty", "");
    expectHandled("only-nul", std::string(100, '\0'));
    expectHandled("only-bom", "\xEF\xBB\xBF");
    expectAtLeast(300);
}

TEST_F(SceneFuzz, DeepNestingAndLongKeys) {
    const std::string head = "version = 1\n[particles]\ncount = 10\n[lattice]\n";
    // What crashed toml++ 3.3.0 by stack exhaustion: a header or dotted key of 60,000 to 10^6 segments.
    expectHandled("header-1000000", head + "[" + repeated("a", 1000000, ".") + "]\n");
    expectHandled("dotted-key-1000000", head + repeated("a", 1000000, ".") + " = 1\n");
    for (std::size_t depth : {1u, 2u, 32u, 63u, 64u, 65u, 100u, 256u, 257u, 1000u, 60000u}) {
        const std::string d = std::to_string(depth);
        expectHandled("header-" + d, head + "[" + repeated("a", depth, ".") + "]\n");
        expectHandled("table-array-header-" + d, head + "[[" + repeated("a", depth, ".") + "]]\n");
        expectHandled("dotted-key-" + d, head + repeated("a", depth, ".") + " = 1\n");
        expectHandled("quoted-dotted-key-" + d, head + repeated("'a'", depth, ".") + " = 1\n");
        expectHandled("arrays-" + d, head + "x = " + repeated("[", depth) + repeated("]", depth) + "\n");
        expectHandled("open-arrays-" + d, head + "x = " + repeated("[", depth) + "\n");
        expectHandled("inline-tables-" + d,
                      head + "x = " + repeated("{ a = ", depth) + "1" + repeated("}", depth) + "\n");
        expectHandled("open-inline-tables-" + d, head + "x = " + repeated("{a=", depth));
        expectHandled("mixed-" + d,
                      head + "x = " + repeated("[{ a.b.c = ", depth) + "1" + repeated("}]", depth) + "\n");
        // Header depth, then a dotted key, then values: the three add up in the tree.
        if (depth <= 64) {
            expectHandled("stacked-" + d, head + "[" + repeated("a", depth, ".") + "]\n" + repeated("b", depth, ".") +
                                              " = " + repeated("{ c = ", depth) + "1" + repeated("}", depth) + "\n");
        }
    }
    for (std::size_t length : {1000u, 100000u}) {
        const std::string l = std::to_string(length);
        expectHandled("long-bare-key-" + l, head + std::string(length, 'k') + " = 1\n");
        expectHandled("long-quoted-key-" + l, head + "\"" + std::string(length, 'k') + "\" = 1\n");
        expectHandled("long-header-" + l, head + "[" + std::string(length, 'k') + "]\n");
        expectHandled("long-string-" + l, head + "[run]\ntc = \"" + std::string(length, 's') + "\"\n");
        expectHandled("long-number-" + l, head + "[run]\nduration = 0." + std::string(length, '1') + "\n");
        expectHandled("long-array-" + l, head + "[run]\ndump_times = [" + repeated("0.0", length / 10, ",") + "]\n");
    }
    expectAtLeast(110);
}

TEST_F(SceneFuzz, UnknownAndDuplicatedKeysAndTables) {
    const std::string scene = kAllTables;
    const std::vector<std::string> lines = splitLines(scene);
    for (std::size_t i = 0; i < lines.size(); ++i) {
        const std::string n = std::to_string(i);
        std::vector<std::string> changed = lines;
        changed.insert(changed.begin() + static_cast<std::ptrdiff_t>(i) + 1, "bogus_key = 1");
        expectHandled("unknown-after-" + n, joinLines(changed));
        changed = lines;
        changed.insert(changed.begin() + static_cast<std::ptrdiff_t>(i) + 1, lines[i]);
        expectHandled("duplicated-" + n, joinLines(changed));
        changed = lines;
        changed.insert(changed.begin() + static_cast<std::ptrdiff_t>(i) + 1, "[bogus_table]");
        expectHandled("unknown-table-after-" + n, joinLines(changed));
        changed = lines;
        changed.erase(changed.begin() + static_cast<std::ptrdiff_t>(i));
        expectHandled("without-" + n, joinLines(changed));
    }
    expectAtLeast(250);
}

TEST_F(SceneFuzz, BadOverrides) {
    const std::string scene = paperScenes()[1];
    const std::vector<std::string> keys = {"run.duration",
                                           "run.dump_times",
                                           "particles.count",
                                           "gravity.g",
                                           "material.particle.restitution",
                                           "relax.mode",
                                           "run",
                                           "container",
                                           "movie",
                                           "snapshots",
                                           "render.backend",
                                           "run.duration.x",
                                           "a.b.c.d",
                                           "version",
                                           "seed",
                                           "lattice.row"};
    std::size_t i = 0;
    for (const std::string& key : keys) {
        for (const std::string& value : kBadValues) {
            expectHandled("set-" + std::to_string(i++), scene, {Override{key, value}});
        }
    }
    // Shortened runs of every length, to the smallest double.
    for (const char* duration : {"0.0", "1e-320", "4.9e-324", "1e-9", "0.001", "0.039", "0.04", "0.05", "1e308", "inf"})
        expectHandled(std::string("shortened-") + duration, scene, {Override{"run.duration", duration}});
    // Key paths and values past the limits; the value as --set gives it, unquoted.
    expectHandled("set-deep-key", scene, {Override{repeated("a", 100000, "."), "1"}});
    expectHandled("set-long-key", scene, {Override{std::string(100000, 'k'), "1"}});
    expectHandled("set-deep-value", scene, {Override{"run.dump_times", repeated("[", 100000)}});
    expectHandled("set-deep-table", scene, {Override{"run", repeated("{a=", 100000)}});
    expectHandled("set-binary", scene, {Override{"name", "\"\xFF\xFE\""}});
    expectHandled("set-two-keys", scene, {Override{"seed", "1\nrun.duration = 5"}});
    expectAtLeast(600);
}

}  // namespace
}  // namespace grainreel::scene
