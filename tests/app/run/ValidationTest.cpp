// The check before a run: start files (restart from a dump, ids, rows outside the box or
// overlapping, limits), what `grainreel check` refuses, and the figure height the plot needs.

#include "common/TempDir.hpp"
#include "app/run/SceneBuilder.hpp"
#include "app/run/SceneRunner.hpp"
#include "render/Plot.hpp"
#include "scene/Limits.hpp"
#include "scene/SceneParser.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>

namespace grainreel {
namespace {

namespace fs = std::filesystem;

/// A 200-particle falling pile (tests/app/run/RunSceneTest.cpp's, shortened) dumping every 10 ms.
constexpr const char* kPile = R"(version = 1
name = "pile"
[particles]
count = 200
[lattice]
row = 20
[relax]
duration = 0.01
[run]
duration = 0.02
tc = 1.0e-5
sample_interval = 0
dump_interval = 0.01
)";

/// Particles from start.csv; no bottom wall, so a falling pile's dump is inside the box.
constexpr const char* kRestart = R"(version = 1
name = "restart"
[start]
file = "start.csv"
[container]
walls = ["left", "right"]
[relax]
duration = 0.0
[run]
duration = 0.001
sample_interval = 0
)";

std::string readText(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

class Validation : public ::testing::Test {
protected:
    void write(const std::string& name, const std::string& text) { std::ofstream(m_dir / name) << text; }
    scene::SceneSpec parse(const std::string& text) {
        return scene::parseSceneText(text, (m_dir / "scene.toml").string());
    }
    /// The problems that preparing the scene reports (none: a test failure).
    std::vector<std::string> problemsOf(const std::string& text) {
        try {
            app::initialState(parse(text));
        } catch (const scene::SceneError& e) {
            return e.problems();
        }
        ADD_FAILURE() << "no problem reported";
        return {};
    }
    int grainreel(const std::string& args, std::string& err) {
        const std::string command =
            "cd '" + m_dir.string() + "' && '" + GRAINREEL_BINARY + "' " + args + " >/dev/null 2>stderr.txt";
        const int raw = std::system(command.c_str());
        err = readText(m_dir / "stderr.txt");
        return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    }
    std::string startFile() const { return (m_dir / "start.csv").string(); }

    test::TempDir m_temp{"grainreel-validation"};
    fs::path m_dir = m_temp.path();
};

}  // namespace

TEST_F(Validation, ADumpReadBackAsAStartFileGivesTheSameParticlesWhateverTheRowOrder) {
    app::RunOptions options;
    options.outputDir = m_dir / "out";
    const scene::SceneSpec pile = parse(kPile);
    options.resolvedScene = scene::resolvedSceneToml(pile);
    app::runScene(pile, options);
    ASSERT_TRUE(fs::exists(m_dir / "out" / "state_t0.01.csv"));
    ASSERT_TRUE(fs::exists(m_dir / "out" / "state_t0.02.csv"));

    // Rows reversed: the ids put them back.
    std::istringstream dump(readText(m_dir / "out" / "state_t0.02.csv"));
    std::string header, line;
    std::getline(dump, header);
    std::vector<std::string> rows;
    while (std::getline(dump, line)) rows.push_back(line);
    ASSERT_EQ(rows.size(), 200u);
    std::string reversed = header + "\n";
    for (auto it = rows.rbegin(); it != rows.rend(); ++it) reversed += *it + "\n";
    write("start.csv", reversed);

    const app::InitialState state = app::initialState(parse(kRestart));
    EXPECT_TRUE(state.velocitiesGiven);
    ASSERT_EQ(state.particles.size(), 200u);
    for (std::size_t k = 0; k < rows.size(); ++k) {
        std::vector<double> v;
        std::istringstream cells(rows[k]);
        for (std::string cell; std::getline(cells, cell, ',');) v.push_back(std::strtod(cell.c_str(), nullptr));
        ASSERT_EQ(v[0], static_cast<double>(k + 1));
        const sim::ParticleState& p = state.particles[k];
        EXPECT_EQ(p.position.x(), v[1]) << "particle #" << k + 1;
        EXPECT_EQ(p.position.y(), v[2]);
        EXPECT_EQ(p.velocity.x(), v[3]);
        EXPECT_EQ(p.velocity.y(), v[4]);
        EXPECT_EQ(p.omega, v[5]);
        EXPECT_EQ(p.diameter, v[6]);
        EXPECT_EQ(state.lines[k], static_cast<int>(201 - k));  // reversed: #1 is the last row
    }
}

TEST_F(Validation, IdsMustBeAPermutationNamedAtTheirLines) {
    write("start.csv", "id,x,z\n1,0.002,0.001\n1,0.005,0.001\n7,0.008,0.001\n");
    const auto problems = problemsOf(kRestart);
    ASSERT_EQ(problems.size(), 2u);
    EXPECT_EQ(problems[0], startFile() + ":3: column id: 1 is given twice (also at line 2)");
    EXPECT_EQ(problems[1], startFile() + ":4: column id: 7 is out of range (allowed: 1..3, one per row of the 3 rows)");
}

TEST_F(Validation, RowsOutsideTheBoxNameTheLineTheWallAndTheRange) {
    write("start.csv", "x,z\n0.002,0.001\n0.0200,0.001\n");
    const auto problems = problemsOf(kRestart);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0], startFile() + ":3: particle #2 at x = 0.02 m (d = 0.001 m) lies beyond the right wall at "
                                         "container.width = 0.0202 m (allowed: x in [0.0005, 0.0197] m)");
}

TEST_F(Validation, CheckReadsTheStartFileAndRefusesWhatRunRefuses) {
    write("scene.toml", kRestart);
    write("start.csv", "x,z\n0.002,0.001\n0.0200,0.001\n");
    std::string err;
    EXPECT_EQ(grainreel("check scene.toml", err), 1);
    EXPECT_NE(err.find(startFile() + ":3: particle #2"), std::string::npos) << err;
    EXPECT_EQ(grainreel("run -q scene.toml -o out", err), 1);
    EXPECT_NE(err.find(startFile() + ":3: particle #2"), std::string::npos) << err;
    EXPECT_FALSE(fs::exists(m_dir / "out"));
}

TEST_F(Validation, AMillionCoincidentParticlesAreRefusedAtTheFirstPair) {
    std::string text = "x,z\n";
    for (int k = 0; k < 1000000; ++k) text += "0.01,0.01\n";
    write("start.csv", text);
    const auto problems = problemsOf(kRestart);
    ASSERT_FALSE(problems.empty());
    EXPECT_EQ(problems[0].rfind(startFile() + ":3: particle #2 overlaps particle #1 (" + startFile() + ":2) by 1 ", 0),
              0u)
        << problems[0];
    EXPECT_LE(problems.size(), 21u);  // listed up to 20, then a count
}

TEST_F(Validation, StartFileBeyondTheLimitsIsRefusedNamingTheLimit) {
    // An open box: positions far out overflow the engine's int cell coordinates.
    write("start.csv", "x,z\n0.002,0.001\n1e19,0.001\n");
    const std::string open = "version = 1\n[start]\nfile = \"start.csv\"\n[container]\nwalls = []\n"
                             "[gravity]\ng = [0.0, 0.0]\n[run]\nsample_interval = 0\n";
    auto problems = problemsOf(open);
    ASSERT_FALSE(problems.empty());
    EXPECT_NE(problems[0].find(startFile() + ":3: particle #2 at x = 1e+19 m"), std::string::npos) << problems[0];
    EXPECT_NE(problems[0].find("1e+09 largest diameters"), std::string::npos) << problems[0];

    // A mass near overflow: the energies are not finite.
    write("start.csv", "x,z,m\n0.002,0.001,1e308\n");
    problems = problemsOf(kRestart);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_NE(problems[0].find(startFile() + ":2: particle #1 (m = 1e+308 kg"), std::string::npos) << problems[0];
    EXPECT_NE(problems[0].find("at most 1e+30 J each"), std::string::npos) << problems[0];
}

// scene::kMinFigureHeight and kMinFigureWidth are the documented minima: the plot must draw
// them at every size the parser allows, with a title and both axis labels (the most a figure
// asks for) and tick labels of small, large and negative data.
TEST(FigureHeight, TheDocumentedMinimumIsDrawnAtEveryWidth) {
    for (int width = scene::kMinFigureWidth; width <= 7680; ++width)
        for (bool logY : {false, true})
            for (double low : {1e-3, 1e-12, -1234.5678}) {
                render::PlotSpec plot;
                plot.width = width;
                plot.height = scene::kMinFigureHeight;
                plot.title = "Cracks (b): height against time (no crack detected)";
                plot.xLabel = "t (s)";
                plot.yLabel = "crack height z (m)";
                plot.logY = logY;
                render::PlotSeries series;
                series.x = {0.0, 0.1};
                series.y = {low, 20.0 * low + 1.23456e-3};
                plot.series.push_back(series);
                ASSERT_NO_THROW(render::layoutPlot(plot)) << "width " << width << ", y from " << low;
            }
}

}  // namespace grainreel
