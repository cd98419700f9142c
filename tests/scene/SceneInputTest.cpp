/// Scene input that is not a scene: the limits checked before toml++ sees the text (key segments,
/// nesting, size, encoding), --set key paths and values past them, and shortened runs (run.duration
/// from --set drops the times beyond it, with one warning).

#include "common/TempDir.hpp"
#include "scene/SceneParser.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace grainreel::scene {
namespace {

namespace fs = std::filesystem;

/// A lattice scene with only the required keys.
constexpr const char* kMinimal = "version = 1\n[particles]\ncount = 10\n[lattice]\n";

/// `count` copies of `part` joined by `separator`.
std::string repeated(const std::string& part, std::size_t count, const std::string& separator = "") {
    std::string text;
    for (std::size_t i = 0; i < count; ++i) text += (i ? separator : "") + part;
    return text;
}

class SceneInput : public ::testing::Test {
protected:
    /// The problems that parsing `text` (as dir/scene.toml) reports; fails the test if none.
    std::vector<std::string> problemsOf(const std::string& text, const std::vector<Override>& overrides = {}) {
        try {
            parseSceneText(text, scenePath(), overrides);
        } catch (const SceneError& error) {
            return error.problems();
        }
        ADD_FAILURE() << "expected a SceneError for:\n" << text.substr(0, 200);
        return {};
    }

    SceneSpec parse(const std::string& text, const std::vector<Override>& overrides = {}) {
        try {
            return parseSceneText(text, scenePath(), overrides);
        } catch (const SceneError& error) {
            ADD_FAILURE() << "unexpected SceneError:\n" << error.what();
            return {};
        }
    }

    /// Exactly one problem, starting with `start` (e.g. the location) and containing `part`.
    ::testing::AssertionResult oneProblem(const std::vector<std::string>& problems, const std::string& start,
                                          const std::string& part) {
        if (problems.size() != 1) {
            auto failure = ::testing::AssertionFailure() << problems.size() << " problems, not 1:";
            for (const auto& problem : problems) failure << "\n  " << problem.substr(0, 300);
            return failure;
        }
        if (!problems[0].starts_with(start) || problems[0].find(part) == std::string::npos)
            return ::testing::AssertionFailure() << "not '" << start << "...' with '" << part << "': " << problems[0];
        return ::testing::AssertionSuccess();
    }

    std::string scenePath() const { return (m_dir / "scene.toml").string(); }

    test::TempDir m_temp{"grainreel-scene-input"};
    fs::path m_dir = m_temp.path();
};

const char* kTooManySegments = "key of more than 64 segments (allowed: at most 64 dot-separated segments per key or "
                               "[table] header)";
const char* kTooDeep = "values nested more than 64 levels deep";

// ---------------------------------------------------------------------------------------------
// Limits before TOML parsing

// toml++ 3.3.0 recurses once per segment and exhausts the stack at some 60,000: the text is
// refused before it gets there, at the first segment past the limit.
TEST_F(SceneInput, TableHeaderOfTooManySegmentsIsRefusedAtItsLine) {
    auto problems = problemsOf(std::string(kMinimal) + "[" + repeated("a", 100000, ".") + "]\n");
    // The 64th dot, past 64 segments: "[" + 64 x "a." puts it at column 129.
    EXPECT_TRUE(oneProblem(problems, scenePath() + ":5:129: ", kTooManySegments));
    problems = problemsOf(std::string(kMinimal) + "[[" + repeated("b", 1000000, ".") + "]]\n");
    EXPECT_TRUE(oneProblem(problems, scenePath() + ":5:", kTooManySegments));
}

TEST_F(SceneInput, DottedKeyOfTooManySegmentsIsRefused) {
    auto problems = problemsOf(std::string(kMinimal) + repeated("a", 60000, ".") + " = 1\n");
    EXPECT_TRUE(oneProblem(problems, scenePath() + ":5:", kTooManySegments));
    // Quoted segments and spaces around the dots count alike.
    problems = problemsOf(std::string(kMinimal) + repeated("\"q\"", 100, " . ") + " = 1\n");
    EXPECT_TRUE(oneProblem(problems, scenePath() + ":5:", kTooManySegments));
}

TEST_F(SceneInput, KeysAtTheLimitReachTheSchemaChecks) {
    // 64 segments are allowed: the key is then only unknown.
    auto problems = problemsOf(std::string(kMinimal) + "[" + repeated("a", 64, ".") + "]\nx = 1\n");
    EXPECT_TRUE(oneProblem(problems, scenePath() + ":5: a: ", "unknown key"));
    problems = problemsOf(std::string(kMinimal) + repeated("a", 64, ".") + " = 1\n");
    EXPECT_TRUE(oneProblem(problems, scenePath() + ":5: lattice.a: ", "unknown key"));
}

TEST_F(SceneInput, ArraysAndInlineTablesNestedTooDeepAreRefused) {
    auto problems = problemsOf(std::string(kMinimal) + "x = " + repeated("[", 100000) + "\n");
    EXPECT_TRUE(oneProblem(problems, scenePath() + ":5:69: ", kTooDeep));
    problems = problemsOf(std::string(kMinimal) + "x = " + repeated("{ a = ", 1000) + "1" + repeated("}", 1000) + "\n");
    EXPECT_TRUE(oneProblem(problems, scenePath() + ":5:", kTooDeep));
    // 64 levels are allowed: the key is then only unknown.
    problems = problemsOf(std::string(kMinimal) + "x = " + repeated("[", 64) + repeated("]", 64) + "\n");
    EXPECT_TRUE(oneProblem(problems, scenePath() + ":5: lattice.x: ", "unknown key"));
}

// Each inline table under a dotted key of k segments sits k tables deeper: 40 x 2 levels of
// "a.b... = {" are 80 > 64, though no key and no bracket run alone exceeds its limit.
TEST_F(SceneInput, DottedKeysInsideInlineTablesCountTowardsTheNesting) {
    auto problems =
        problemsOf(std::string(kMinimal) + "x = " + repeated("{ a.b = ", 40) + "1" + repeated("}", 40) + "\n");
    EXPECT_TRUE(oneProblem(problems, scenePath() + ":5:", kTooDeep));
}

TEST_F(SceneInput, DotsAndBracketsInStringsAndCommentsDoNotCount) {
    const std::string dots = repeated("a", 200, ".");
    const std::string brackets = repeated("[{", 200);
    SceneSpec spec =
        parse(std::string(kMinimal) + "# " + dots + brackets + "\n[run]\n" + "dump_times = [0.0, # " + brackets +
              "\n 0.01]\n[[figure]]\nkind = \"crack_diagram\"\ntitle = \"" + dots + brackets + "\\\"" + brackets +
              "\"\n[[figure]]\nname = 'b'\nkind = \"crack_diagram\"\ntitle = '" + dots +
              "'\n[[figure]]\nname = \"c\"\nkind = \"crack_diagram\"\ntitle = \"\"\"\n" + brackets +
              "\n\"\"\"\n[[figure]]\nname = \"d\"\nkind = \"crack_diagram\"\ntitle = '''" + dots + "'''\n");
    ASSERT_EQ(spec.figures.size(), 4u);
    EXPECT_EQ(spec.figures[0].title, dots + brackets + "\"" + brackets);
    EXPECT_EQ(spec.figures[2].title, brackets + "\n");
    EXPECT_EQ(spec.run.dumpTimes, (std::vector<double>{0.0, 0.01}));
}

TEST_F(SceneInput, NulBytesAndInvalidUtf8AreRefusedAtTheirPlace) {
    auto problems = problemsOf(std::string(kMinimal) + "[run]\nname = \"a" + std::string(1, '\0') + "b\"\n");
    EXPECT_TRUE(oneProblem(problems, scenePath() + ":6:10: ", "not a text file: NUL byte (allowed: UTF-8 text)"));
    problems = problemsOf(std::string(kMinimal) + "name = \"\xC3\xA9\xFF\"\n");
    EXPECT_TRUE(
        oneProblem(problems, scenePath() + ":5:10: ", "not UTF-8 text: invalid byte 0xFF (allowed: UTF-8 text)"));
    // Overlong forms, surrogates and a sequence cut off by the end of the file.
    for (const char* bad : {"\xC0\xAF", "\xED\xA0\x80", "\xF4\x90\x80\x80", "\xE2\x82"}) {
        problems = problemsOf(std::string(kMinimal) + "# " + bad);
        EXPECT_TRUE(oneProblem(problems, scenePath() + ":5:3: ", "not UTF-8 text"));
    }
    // Valid UTF-8 and a byte-order mark are fine.
    EXPECT_EQ(parse("\xEF\xBB\xBFname = \"\xC3\xA9\xE2\x82\xAC\xF0\x9F\x8E\x9E\"\n" + std::string(kMinimal)).name,
              "\xC3\xA9\xE2\x82\xAC\xF0\x9F\x8E\x9E");
}

TEST_F(SceneInput, TruncatedSceneIsASyntaxErrorWithALine) {
    const std::string scene = std::string(kMinimal) + "[[movie]]\nname = \"crack\"\nview = [0.0, 0.0, 0.02, 0.05]\n";
    for (std::size_t length : {scene.size() - 3, scene.size() - 12, std::size_t{60}, std::size_t{46}}) {
        auto problems = problemsOf(scene.substr(0, length));
        ASSERT_EQ(problems.size(), 1u) << length;
        EXPECT_TRUE(problems[0].starts_with(scenePath() + ":")) << problems[0];
        EXPECT_NE(problems[0].find("TOML syntax error"), std::string::npos) << problems[0];
    }
}

TEST_F(SceneInput, OversizedTextIsRefused) {
    auto problems = problemsOf(std::string(kMinimal) + std::string((8u << 20) + 1, ' '));
    EXPECT_TRUE(oneProblem(problems, scenePath() + ":1:1: ",
                           "bytes is too large (allowed: at most 8388608 bytes; per-particle data belongs in a "
                           "[start] file)"));
    std::ofstream(m_dir / "huge.toml") << std::string(kMinimal) << std::string(9u << 20, '#');
    try {
        parseSceneFile((m_dir / "huge.toml").string());
        ADD_FAILURE() << "a 9 MiB scene was read";
    } catch (const SceneError& error) {
        EXPECT_TRUE(oneProblem(error.problems(), (m_dir / "huge.toml").string() + ": file is too large", "8388608"));
    }
}

TEST_F(SceneInput, FolderIsNotASceneFile) {
    try {
        parseSceneFile(m_dir.string());
        ADD_FAILURE() << "a folder was read";
    } catch (const SceneError& error) {
        EXPECT_TRUE(oneProblem(error.problems(), m_dir.string() + ": ", "is a folder, not a scene file"));
    }
}

// ---------------------------------------------------------------------------------------------
// --set past the limits

TEST_F(SceneInput, SetKeyPathOfTooManySegmentsIsRefusedQuickly) {
    const auto begin = std::chrono::steady_clock::now();
    try {
        parseOverride(repeated("a", 30000, ".") + "=1");
        ADD_FAILURE() << "a key path of 30000 segments was taken";
    } catch (const SceneError& error) {
        EXPECT_TRUE(oneProblem(error.problems(), "--set a.a.a", "is too long (allowed: at most 1024 characters)"));
        EXPECT_LT(error.problems()[0].size(), 200u) << "the key path is shortened in the message";
    }
    try {
        parseOverride(repeated("a", 65, ".") + "=1");
        ADD_FAILURE() << "a key path of 65 segments was taken";
    } catch (const SceneError& error) {
        EXPECT_TRUE(oneProblem(error.problems(), "--set a.a.a",
                               ": key path of 65 segments is too deep (allowed: at most 64 segments)"));
    }
    // An Override made without parseOverride is checked when applied.
    auto problems = problemsOf(kMinimal, {Override{repeated("a", 30000, "."), "1"}});
    EXPECT_TRUE(oneProblem(problems, "--set a.a.a", "is too long"));
    EXPECT_LT(problems.at(0).size(), 300u);
    EXPECT_LT(std::chrono::steady_clock::now() - begin, std::chrono::seconds(2));
}

TEST_F(SceneInput, SetValueNestedTooDeepIsRefused) {
    auto problems = problemsOf(kMinimal, {parseOverride("run.dump_times=" + repeated("[", 100000))});
    EXPECT_TRUE(oneProblem(problems, "--set run.dump_times: run.dump_times: value '[[[[",
                           "...' is not TOML (values nested more than 64 levels deep"));
    problems = problemsOf(kMinimal, {parseOverride("run=" + repeated("{ a.a = ", 40) + "1" + repeated("}", 40))});
    EXPECT_TRUE(oneProblem(problems, "--set run: run: value '{ a.a", kTooDeep));
}

// ---------------------------------------------------------------------------------------------
// Shortened runs: run.duration from --set drops the times beyond it

std::string paperScene() {
    std::ifstream in(fs::path(GRAINREEL_SOURCE_DIR) / "examples" / "paper" / "fig1b.toml");
    EXPECT_TRUE(in.good());
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST_F(SceneInput, ShortenedPaperSceneDropsTheLaterTimesWithOneWarning) {
    SceneSpec spec = parse(paperScene(), {parseOverride("run.duration=0.03")});
    EXPECT_EQ(spec.run.duration, 0.03);
    ASSERT_EQ(spec.warnings.size(), 1u);
    EXPECT_EQ(spec.warnings[0],
              "run.duration = 0.03 (from --set): dropped 30 times beyond it: 16 snapshot panels, 5 dump times and 9 "
              "figure times; dropped snapshot strips \"fig1b_snapshots\", \"fig1c_particles\" and \"fig7b_dv\" (no "
              "times left); dropped figure \"fig5b\" (no times left)");
    EXPECT_TRUE(spec.run.dumpTimes.empty());
    EXPECT_TRUE(spec.snapshots.empty());
    ASSERT_EQ(spec.movies.size(), 1u);
    EXPECT_FALSE(spec.movies[0].end.has_value());
    ASSERT_EQ(spec.figures.size(), 6u);
    for (const FigureSpec& figure : spec.figures) {
        EXPECT_NE(figure.name, "fig5b");
        if (figure.kind == FigureKind::Profile) {
            EXPECT_EQ(figure.times, std::vector<double>{0.02}) << figure.name;
        }
    }
    // The resolved scene is a plain scene of the shorter run: no warnings when read back.
    SceneSpec again = parse(resolvedSceneToml(spec));
    EXPECT_TRUE(again.warnings.empty());
    spec.warnings.clear();
    EXPECT_EQ(again, spec);
}

TEST_F(SceneInput, ShortenedRunEndsMoviesAtTheDurationAndDropsLateOnes) {
    SceneSpec spec = parse(std::string(kMinimal) + "[run]\ndump_times = [0.01]\n"
                                                   "[[movie]]\nname = \"whole\"\nend = 0.08\n"
                                                   "[[movie]]\nname = \"late\"\nstart = 0.05\n"
                                                   "[[movie]]\nname = \"early\"\nend = 0.02\n",
                           {parseOverride("run.duration=0.04")});
    ASSERT_EQ(spec.warnings.size(), 1u);
    EXPECT_EQ(spec.warnings[0], "run.duration = 0.04 (from --set): dropped movie \"late\" (starting after it); movie "
                                "\"whole\" now ends at it");
    ASSERT_EQ(spec.movies.size(), 2u);
    EXPECT_EQ(spec.movies[0].name, "whole");
    EXPECT_FALSE(spec.movies[0].end.has_value());
    EXPECT_EQ(spec.movies[1].end, 0.02);
    EXPECT_EQ(spec.run.dumpTimes, std::vector<double>{0.01});
}

TEST_F(SceneInput, NothingDroppedMeansNoWarning) {
    EXPECT_TRUE(parse(paperScene(), {parseOverride("run.duration=0.2")}).warnings.empty());
    EXPECT_TRUE(parse(paperScene(), {parseOverride("run.duration=0.1")}).warnings.empty());
    EXPECT_TRUE(parse(paperScene()).warnings.empty());
}

TEST_F(SceneInput, TimesBeyondTheDurationOfTheFileItselfStayErrors) {
    const std::string scene = std::string(kMinimal) + "[run]\nduration = 0.03\ndump_times = [0.04]\n";
    EXPECT_TRUE(oneProblem(problemsOf(scene), scenePath() + ":7: run.dump_times[0]: ", "value 0.04 is out of range"));
    // An override of another key shortens nothing.
    EXPECT_TRUE(oneProblem(problemsOf(scene, {parseOverride("seed=2")}),
                           scenePath() + ":7: run.dump_times[0]: ", "value 0.04 is out of range"));
    // A shorter run drops what lay within the file's duration only; the rest stays an error.
    auto problems = problemsOf(std::string(kMinimal) + "[run]\ndump_times = [0.05, 0.2]\n[[movie]]\nstart = 0.3\n",
                               {parseOverride("run.duration=0.02")});
    ASSERT_EQ(problems.size(), 2u);
    EXPECT_TRUE(problems[0].starts_with(scenePath() + ":6: run.dump_times[0]: value 0.2 is out of range"))
        << problems[0];
    EXPECT_TRUE(problems[1].starts_with(scenePath() + ":8: movie[0].start: value 0.3 is out of range")) << problems[1];
}

TEST_F(SceneInput, ShortenedRunWithAnInvalidDurationReportsTheDuration) {
    auto problems = problemsOf(paperScene(), {parseOverride("run.duration=-1")});
    EXPECT_TRUE(oneProblem(problems, "--set run.duration: run.duration: ", "value -1 is out of range"));
    problems = problemsOf(paperScene(), {parseOverride("run.duration=nan")});
    EXPECT_TRUE(oneProblem(problems, "--set run.duration: run.duration: ", "value nan is out of range"));
}

// Times the shortening leaves in place are still checked: a wrong type is not "beyond" anything.
TEST_F(SceneInput, ShortenedRunStillChecksTheTimesItKeeps) {
    auto problems = problemsOf(std::string(kMinimal) + "[[snapshots]]\ntimes = [0.05, \"x\"]\n",
                               {parseOverride("run.duration=0.03")});
    EXPECT_TRUE(oneProblem(problems, scenePath() + ":6: snapshots[0].times[0]: ", "expected a float, got string"));
}

}  // namespace
}  // namespace grainreel::scene
