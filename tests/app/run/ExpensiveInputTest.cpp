/// Scenes that would cost hours or gigabytes if they were run (a grid of 10^19 cells, 10^308
/// frames, energies near the end of double, 10^5 coincident particles) are refused at once,
/// naming the key or the start-file row and the limit of scene/Limits.hpp, by the path of
/// `grainreel check` and `run`: scene::parseSceneFile, then app::initialState.

#include "app/run/SceneBuilder.hpp"
#include "common/TempDir.hpp"
#include "scene/SceneParser.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <sys/resource.h>

namespace grainreel::app {
namespace {

namespace fs = std::filesystem;

#if defined(__SANITIZE_ADDRESS__)
// scripts/test-sanitizers.sh's build runs these 5 to 10 times slower (10^5 rows: 50 ms, 530 ms).
constexpr int kSlowdown = 10;
#else
constexpr int kSlowdown = 1;
#endif

/// 24 particles of 1 mm in a box 10 mm wide, from start.csv without velocities (relax.mean_speed
/// gives them) and without masses (particles.density gives them).
constexpr const char* kStartScene = R"(version = 1
name = "expensive"
[particles]
diameter = 1.0e-3
[start]
file = "start.csv"
[container]
width = 10.0e-3
walls = ["left", "right", "bottom"]
[relax]
duration = 0.0
[run]
duration = 0.001
sample_interval = 0
)";

std::string gridStartFile() {
    std::string text = "x,z\n";
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 6; ++i) {
            char row[64];
            std::snprintf(row, sizeof row, "%.4g,%.4g\n", 1.0e-3 + 1.5e-3 * i, 1.0e-3 + 1.5e-3 * j);
            text += row;
        }
    return text;
}

std::string readText(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Peak resident memory of this process so far, bytes (Linux reports ru_maxrss in KiB).
long long peakResidentBytes() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return static_cast<long long>(usage.ru_maxrss) * 1024;
}

class ExpensiveInput : public ::testing::Test {
protected:
    /// Prepares the scene at `path` as `grainreel check` does and expects a SceneError with a
    /// problem that names `key` and what is allowed, within `limit`.
    void expectRefused(const std::string& name, const std::string& path, const std::vector<scene::Override>& overrides,
                       const std::string& key, std::chrono::milliseconds limit = std::chrono::milliseconds(500)) {
        const auto begin = std::chrono::steady_clock::now();
        std::vector<std::string> problems;
        try {
            initialState(scene::parseSceneFile(path, overrides));
            ADD_FAILURE() << name << ": accepted";
        } catch (const scene::SceneError& error) {
            problems = error.problems();
        }
        const auto elapsed = std::chrono::steady_clock::now() - begin;
        const double ms = std::chrono::duration<double, std::milli>(elapsed).count();
        std::printf("%-28s refused in %7.2f ms: %s\n", name.c_str(), ms,
                    problems.empty() ? "" : problems.front().substr(0, 160).c_str());
        EXPECT_LT(elapsed, kSlowdown * limit) << name;
        bool named = false;
        for (const std::string& problem : problems)
            named = named || (problem.find(key) != std::string::npos && problem.find("allowed") != std::string::npos);
        EXPECT_TRUE(named) << name << ": no problem names " << key << " and what is allowed:\n"
                           << (problems.empty() ? std::string() : problems.front());
    }

    std::string paperScene() const { return fs::path(GRAINREEL_SOURCE_DIR) / "examples" / "paper" / "fig1b.toml"; }
    std::string writeStartScene(const std::string& start) {
        std::ofstream(m_dir / "scene.toml") << kStartScene;
        std::ofstream(m_dir / "start.csv") << start;
        return m_dir.file("scene.toml");
    }
    std::string startPath() const { return fs::absolute(m_dir / "start.csv").lexically_normal().string(); }

    test::TempDir m_dir{"grainreel-expensive"};
};

TEST_F(ExpensiveInput, PaperSceneOverridesAreRefusedAtTheirKeys) {
    const std::string paper = paperScene();
    using O = scene::Override;
    expectRefused("width-2147483647", paper, {O{"container.width", "2147483647"}}, "container.width");
    expectRefused("width-1e19", paper, {O{"container.width", "1e19"}}, "container.width");
    expectRefused("width-max-double", paper, {O{"container.width", "1.7976931348623157e308"}}, "container.width");
    expectRefused("bin-height-5e-324", paper, {O{"relax.bin_height", "5e-324"}}, "relax.bin_height");
    expectRefused("sample-interval-1e-12", paper, {O{"run.sample_interval", "1e-12"}}, "run.sample_interval");
    expectRefused("density-1e308", paper, {O{"particles.density", "1e308"}}, "particles.density");
    expectRefused("density-max-double", paper, {O{"particles.density", "1.7976931348623157e308"}}, "particles.density");
    expectRefused("mean-speed-1e308", paper, {O{"relax.mean_speed", "1e308"}}, "relax.mean_speed");
    expectRefused("mean-speed-max-double", paper, {O{"relax.mean_speed", "1.7976931348623157e308"}},
                  "relax.mean_speed");
    expectRefused("gravity-1e308", paper, {O{"gravity.g", "[0.0, -1e308]"}}, "gravity.g");
    expectRefused("gravity-max-double", paper, {O{"gravity.g", "[1.7976931348623157e308, -1.7976931348623157e308]"}},
                  "gravity.g");

    // [[movie]] keys cannot be overridden: the scene's own line is changed instead.
    std::string text = readText(paper);
    const std::size_t at = text.find("frame_interval = 5.0e-4");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, std::string("frame_interval = 5.0e-4").size(), "frame_interval = 1e-308");
    std::ofstream(m_dir / "fig1b.toml") << text;
    expectRefused("frame-interval-1e-308", m_dir.file("fig1b.toml"), {}, "frame_interval");
}

TEST_F(ExpensiveInput, StartFileScenesAreRefusedAtTheKeyOrTheRow) {
    using O = scene::Override;
    const std::string scene = writeStartScene(gridStartFile());
    ASSERT_NO_THROW(initialState(scene::parseSceneFile(scene)));
    expectRefused("start-width-2147483647", scene, {O{"container.width", "2147483647"}}, "container.width");
    expectRefused("start-width-1e19", scene, {O{"container.width", "1e19"}}, "container.width");
    expectRefused("start-bin-height-5e-324", scene, {O{"relax.mode", "steady"}, O{"relax.bin_height", "5e-324"}},
                  "relax.bin_height");
    expectRefused("start-sample-interval-1e-12", scene, {O{"run.sample_interval", "1e-12"}}, "run.sample_interval");
    // The energies of a start file's particles are the rows' (named at their lines) or, where the
    // file gives no velocities, relax.mean_speed's.
    expectRefused("start-density-1e308", scene, {O{"particles.density", "1e308"}}, "particles.density");
    expectRefused("start-density-1e300", scene, {O{"particles.density", "1e300"}}, "particles.density = 1e+300");
    expectRefused("start-mean-speed-1e308", scene, {O{"relax.mean_speed", "1e308"}}, "relax.mean_speed");
    expectRefused("start-mean-speed-max-double", scene, {O{"relax.mean_speed", "1.7976931348623157e308"}},
                  "relax.mean_speed");
    expectRefused("start-gravity-1e308", scene, {O{"gravity.g", "[0.0, -1e308]"}}, "gravity.g");
    expectRefused("start-gravity-max-double", scene,
                  {O{"gravity.g", "[1.7976931348623157e308, -1.7976931348623157e308]"}}, "gravity.g");
}

// The overlap check stops at the first 20 pairs: the error comes in milliseconds, with memory for
// the particles and the hashed grid (about 100 bytes a particle), not for the 5 * 10^9 pairs.
TEST_F(ExpensiveInput, AHundredThousandCoincidentParticlesAreRefusedFastAndSmall) {
    std::string text = "x,z\n";
    for (int k = 0; k < 100000; ++k) text += "0.005,0.003\n";
    const std::string scene = writeStartScene(text);
    const long long before = peakResidentBytes();
    expectRefused("coincident-100000", scene, {}, startPath() + ":3: particle #2 overlaps particle #1");
    const long long growth = peakResidentBytes() - before;
    std::printf("peak resident memory grew by %.1f MiB\n", static_cast<double>(growth) / (1 << 20));
#if defined(__SANITIZE_ADDRESS__)
    // AddressSanitizer's shadow memory and quarantine multiply what a run holds.
    constexpr long long kLimit = 256ll << 20;  // 47 MB measured with GCC 12
#else
    constexpr long long kLimit = 128ll << 20;  // 12 MB of particles, lines and grid, and the row strings
#endif
    EXPECT_LT(growth, kLimit);
}

// One grain of 1 mm beside 4 * 10^4 of 2 um packed into less than one of its cells: a single
// grid of the largest diameter would compare them all with each other (8 * 10^8 pairs).
TEST_F(ExpensiveInput, AWideSpreadOfSizesIsCheckedFast) {
    std::string text = "x,z,d,m\n0.008,0.003,0.001,2e-6\n";
    for (int i = 0; i < 200; ++i)
        for (int j = 0; j < 200; ++j) {
            char row[96];
            std::snprintf(row, sizeof row, "%.9g,%.9g,2e-6,1e-14\n", 2.0e-4 + 4.0e-6 * i, 2.0e-4 + 4.0e-6 * j);
            text += row;
        }
    const std::string scene = writeStartScene(text);
    const auto begin = std::chrono::steady_clock::now();
    EXPECT_EQ(initialState(scene::parseSceneFile(scene)).particles.size(), 40001u);
    const auto elapsed = std::chrono::steady_clock::now() - begin;
    std::printf("40001 particles of two sizes 500 apart checked in %.1f ms\n",
                std::chrono::duration<double, std::milli>(elapsed).count());
    EXPECT_LT(elapsed, kSlowdown * std::chrono::milliseconds(500));
}

}  // namespace
}  // namespace grainreel::app
