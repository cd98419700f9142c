// The grainreel command's exit statuses and stderr, run as a separate process (README, "The
// command"): 2 with the usage line for every command-line error, 0 for --help and --version, 1
// for a bad scene, and the parser's warnings as "grainreel: warning: ...".

#include "common/TempDir.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <sys/wait.h>

namespace grainreel {
namespace {

namespace fs = std::filesystem;

struct Outcome {
    int status = -1;
    std::string out, err;
};

std::string readText(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

const std::string kPaperScene = std::string("'") + GRAINREEL_SOURCE_DIR + "/examples/paper/fig1b.toml'";

class Command : public ::testing::Test {
protected:
    /// Runs `grainreel ARGS` in the test's folder, capturing stdout and stderr.
    Outcome grainreel(const std::string& args) {
        const std::string command =
            "cd '" + m_dir.path().string() + "' && '" + GRAINREEL_BINARY + "' " + args + " >stdout.txt 2>stderr.txt";
        const int raw = std::system(command.c_str());
        Outcome o;
        o.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
        o.out = readText(m_dir / "stdout.txt");
        o.err = readText(m_dir / "stderr.txt");
        return o;
    }

    void write(const std::string& name, const std::string& text) { std::ofstream(m_dir / name) << text; }

    test::TempDir m_dir{"grainreel-command"};
};

TEST_F(Command, UsageErrorsExitTwoWithTheUsageLineOfTheirCommand) {
    struct Case {
        const char* args;
        const char* usage;
    };
    for (const Case& c : {Case{"", "Usage: grainreel [OPTIONS] SUBCOMMAND"},
                          Case{"frobnicate", "Usage: grainreel [OPTIONS] SUBCOMMAND"},
                          Case{"--frobnicate", "Usage: grainreel [OPTIONS] SUBCOMMAND"},
                          Case{"check", "Usage: grainreel check [OPTIONS] SCENE"},
                          Case{"run scene.toml --frobnicate", "Usage: grainreel run [OPTIONS] SCENE"},
                          Case{"run scene.toml --gl vulkan", "Usage: grainreel run [OPTIONS] SCENE"},
                          Case{"bench --queue heap", "Usage: grainreel bench [OPTIONS]"},
                          Case{"tradeoff scene.toml", "Usage: grainreel tradeoff [OPTIONS] SCENE"},
                          Case{"compare a.png", "Usage: grainreel compare [OPTIONS] A B"}}) {
        const Outcome o = grainreel(c.args);
        EXPECT_EQ(o.status, 2) << c.args << "\n" << o.err;
        EXPECT_TRUE(o.err.starts_with("grainreel: ")) << c.args << "\n" << o.err;
        EXPECT_NE(o.err.find(std::string(c.usage) + "\n"), std::string::npos) << c.args << "\n" << o.err;
        EXPECT_EQ(o.out, "") << c.args;
    }
}

TEST_F(Command, HelpAndVersionExitZero) {
    for (const char* args : {"--help", "run --help", "check --help", "compare --help", "bench --help"}) {
        const Outcome o = grainreel(args);
        EXPECT_EQ(o.status, 0) << args << "\n" << o.err;
        EXPECT_NE(o.out.find("Usage: "), std::string::npos) << args << "\n" << o.out;  // with argv[0]
    }
    const Outcome o = grainreel("--version");
    EXPECT_EQ(o.status, 0) << o.err;
    EXPECT_TRUE(o.out.starts_with("grainreel ")) << o.out;
}

TEST_F(Command, SchemaRewritesOnlyTheTablesBetweenItsMarkersAndChecksThem) {
    // A page of every table's markers around stale rows: --update-docs writes --markdown's tables.
    const Outcome markdown = grainreel("schema --markdown");
    ASSERT_EQ(markdown.status, 0) << markdown.err;
    std::string page = "# Prose\n";
    std::string stale = markdown.out;
    for (std::size_t at = stale.find("\n| key |"); at != std::string::npos; at = stale.find("\n| key |", at + 1)) {
        const std::size_t end = stale.find("<!-- schema:end -->", at);
        stale.replace(at + 1, end - at - 1, "| stale |\n");
    }
    write("page.md", page + stale + "Prose after.\n");
    const Outcome check = grainreel("schema --check-docs page.md");
    EXPECT_EQ(check.status, 1);
    EXPECT_NE(check.err.find("page.md:3: the key tables differ from the schema"), std::string::npos) << check.err;

    const Outcome update = grainreel("schema --update-docs page.md");
    EXPECT_EQ(update.status, 0) << update.err;
    EXPECT_EQ(readText(m_dir / "page.md"), page + markdown.out + "Prose after.\n");
    EXPECT_EQ(grainreel("schema --check-docs page.md").status, 0);

    // One line per key: path, type, unit, default, allowed, meaning.
    const Outcome text = grainreel("schema");
    EXPECT_EQ(text.status, 0);
    EXPECT_NE(text.out.find("\nrelax.duration\tfloat\ts\t`0.05`\t[0, inf)\t"), std::string::npos) << text.out;
}

TEST_F(Command, BadSceneExitsOneNotTwo) {
    write("bad.toml", "version = 1\n[particles]\ncount = 10\ncolour = \"red\"\n[lattice]\n");
    const Outcome o = grainreel("check bad.toml");
    EXPECT_EQ(o.status, 1) << o.err;
    EXPECT_NE(o.err.find("bad.toml:4: particles.colour: unknown key"), std::string::npos) << o.err;
    EXPECT_EQ(grainreel("check absent.toml").status, 1);
}

// What made `grainreel check` segfault in toml++: a header of 100,000 segments.
TEST_F(Command, SceneNestedTooDeepExitsOneNamingItsLine) {
    std::string header = "[a";
    for (int i = 1; i < 100000; ++i) header += ".a";
    write("deep.toml", "version = 1\n" + header + "]\n");
    const Outcome o = grainreel("check deep.toml");
    EXPECT_EQ(o.status, 1) << o.err;
    EXPECT_NE(o.err.find("deep.toml:2:129: key of more than 64 segments"), std::string::npos) << o.err;
}

TEST_F(Command, ShortenedCheckPrintsOneWarning) {
    const Outcome o = grainreel("check " + kPaperScene + " --set run.duration=0.03");
    EXPECT_EQ(o.status, 0) << o.err;
    EXPECT_NE(o.out.find("valid scene 'fig1b'"), std::string::npos) << o.out;
    EXPECT_TRUE(o.err.starts_with("grainreel: warning: run.duration = 0.03 (from --set): dropped 30 times beyond "
                                  "it: 16 snapshot panels, 5 dump times and 9 figure times; "))
        << o.err;
    EXPECT_EQ(o.err.find('\n'), o.err.size() - 1) << "one line: " << o.err;
    const Outcome quiet = grainreel("check --quiet " + kPaperScene + " --set run.duration=0.03");
    EXPECT_EQ(quiet.status, 0) << quiet.err;
    EXPECT_EQ(quiet.err, "");
}

TEST_F(Command, ShortenedRunPrintsOneWarningAndRuns) {
    write("small.toml", "version = 1\n[particles]\ncount = 20\n[lattice]\nrow = 10\n[container]\nwidth = 11e-3\n"
                        "[relax]\nduration = 0.001\n[run]\nduration = 0.02\nsample_interval = 0.0\n"
                        "dump_times = [0.0, 0.01]\n");
    const Outcome o = grainreel("run small.toml -o out --set run.duration=0.002");
    EXPECT_EQ(o.status, 0) << o.err;
    // The progress lines follow on stderr.
    EXPECT_TRUE(o.err.starts_with(
        "grainreel: warning: run.duration = 0.002 (from --set): dropped 1 time beyond it: 1 dump time\n"))
        << o.err;
    EXPECT_EQ(o.err.find("warning:"), o.err.rfind("warning:")) << "one warning: " << o.err;
    EXPECT_TRUE(fs::exists(m_dir / "out" / "state_t0.csv"));
}

}  // namespace
}  // namespace grainreel
