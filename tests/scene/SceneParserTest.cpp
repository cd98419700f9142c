/// Scene parser: schema, defaults, error messages, --set overrides and the resolved round trip.

#include "common/TempDir.hpp"
#include "scene/SceneParser.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <limits>
#include <string>
#include <vector>

#include <unistd.h>

namespace grainreel::scene {
namespace {

namespace fs = std::filesystem;

/// A lattice scene with only the required keys.
constexpr const char* kMinimal = R"(version = 1
[particles]
count = 10
[lattice]
)";

/// Each test writes its files into a fresh directory under the system temp folder.
class SceneParser : public ::testing::Test {
protected:
    /// Writes `text` to dir/name and returns the path.
    std::string write(const std::string& name, const std::string& text) {
        fs::path path = m_dir / name;
        fs::create_directories(path.parent_path());
        std::ofstream(path) << text;
        return path.string();
    }

    /// The problems that parsing `text` (as dir/scene.toml) reports; fails the test if none.
    std::vector<std::string> problemsOf(const std::string& text, const std::vector<Override>& overrides = {}) {
        try {
            parseSceneText(text, scenePath(), overrides);
        } catch (const SceneError& error) {
            return error.problems();
        }
        ADD_FAILURE() << "expected a SceneError for:\n" << text;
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

    std::string scenePath() const { return (m_dir / "scene.toml").string(); }

    test::TempDir m_temp{"grainreel-scene"};
    fs::path m_dir = m_temp.path();
};

/// True when `text` contains every one of `parts`; prints the text otherwise.
::testing::AssertionResult contains(const std::string& text, std::initializer_list<std::string> parts) {
    for (const auto& part : parts)
        if (text.find(part) == std::string::npos)
            return ::testing::AssertionFailure() << "'" << part << "' not in: " << text;
    return ::testing::AssertionSuccess();
}

/// True when there is exactly one problem and it contains every one of `parts`.
::testing::AssertionResult oneProblem(const std::vector<std::string>& problems,
                                      std::initializer_list<std::string> parts) {
    if (problems.size() != 1) {
        auto failure = ::testing::AssertionFailure() << problems.size() << " problems, not 1:";
        for (const auto& problem : problems) failure << "\n  " << problem;
        return failure;
    }
    return contains(problems[0], parts);
}

// ---------------------------------------------------------------------------------------------
// Defaults and types

TEST_F(SceneParser, MinimalSceneTakesEveryDefault) {
    SceneSpec spec = parse(kMinimal);
    EXPECT_EQ(spec.version, 1);
    EXPECT_EQ(spec.name, "scene");
    EXPECT_EQ(spec.sourcePath, scenePath());
    EXPECT_EQ(spec.seed, 1u);
    EXPECT_EQ(spec.particles.count, 10);
    EXPECT_DOUBLE_EQ(spec.particles.diameter, 1.0e-3);
    EXPECT_TRUE(spec.particles.diameters.empty());
    EXPECT_DOUBLE_EQ(spec.particles.density, 3900.0);
    EXPECT_DOUBLE_EQ(spec.particles.inertiaFactor, 0.4);
    ASSERT_TRUE(spec.lattice.has_value());
    EXPECT_EQ(spec.lattice->row, 20);
    EXPECT_DOUBLE_EQ(spec.lattice->gap, 0.01);
    EXPECT_FALSE(spec.start.has_value());
    EXPECT_DOUBLE_EQ(spec.container.width, 20.2e-3);
    EXPECT_DOUBLE_EQ(spec.container.height, 0.0);
    EXPECT_FALSE(spec.container.periodicX);
    EXPECT_FALSE(spec.container.periodicZ);
    EXPECT_EQ(spec.container.walls, (std::vector<WallSide>{WallSide::Left, WallSide::Right, WallSide::Bottom}));
    EXPECT_DOUBLE_EQ(spec.gravity.gx, 0.0);
    EXPECT_DOUBLE_EQ(spec.gravity.gz, -9.81);
    EXPECT_EQ(spec.particleMaterial, MaterialSpec{});
    EXPECT_EQ(spec.wallMaterial, MaterialSpec{});
    EXPECT_EQ(spec.wallTopMaterial, MaterialSpec{});
    EXPECT_EQ(spec.relax, RelaxSpec{});
    EXPECT_EQ(spec.run.duration, 0.1);
    ASSERT_TRUE(spec.run.removeBottomAt.has_value());
    EXPECT_EQ(*spec.run.removeBottomAt, 0.0);
    EXPECT_EQ(spec.run, RunSpec{});
    EXPECT_EQ(spec.engine, EngineSpec{});
}

TEST_F(SceneParser, ParseSceneFileReadsTheFileAndNamesItByStem) {
    std::string path = write("sub/hopper.toml", kMinimal);
    SceneSpec spec = parseSceneFile(path);
    EXPECT_EQ(spec.name, "hopper");
    EXPECT_EQ(spec.sourcePath, path);
}

TEST_F(SceneParser, MissingFileIsASceneError) {
    EXPECT_THROW(parseSceneFile((m_dir / "absent.toml").string()), SceneError);
}

TEST_F(SceneParser, IntegerIsAcceptedWhereAFloatIsExpected) {
    SceneSpec spec = parse(std::string(kMinimal) + "[run]\nduration = 1\n");
    EXPECT_EQ(spec.run.duration, 1.0);
}

TEST_F(SceneParser, FloatWhereAnIntegerIsExpectedIsAnError) {
    auto problems = problemsOf("version = 1\n[particles]\ncount = 10.0\n[lattice]\n");
    EXPECT_TRUE(oneProblem(
        problems, {"scene.toml:3: particles.count: expected an integer, got float 10", "allowed: integer in [1, "}));
}

TEST_F(SceneParser, WrongTypeNamesExpectedAndGivenType) {
    auto problems = problemsOf(std::string(kMinimal) + "[container]\nwidth = \"wide\"\nperiodic_x = 1\n");
    ASSERT_EQ(problems.size(), 2u);
    EXPECT_TRUE(contains(problems[0], {"scene.toml:6: container.width: expected a float, got string",
                                       "(allowed: float in (0, inf), unit m)"}));
    EXPECT_TRUE(contains(problems[1], {"scene.toml:7: container.periodic_x: expected a boolean, got integer 1"}));
}

TEST_F(SceneParser, FrictionAcceptsInfinity) {
    SceneSpec spec = parse(std::string(kMinimal) + "[material.particle]\nfriction = inf\n");
    EXPECT_TRUE(std::isinf(spec.particleMaterial.friction));
}

TEST_F(SceneParser, InfinityIsRejectedWhereTheRangeIsOpen) {
    auto problems = problemsOf(std::string(kMinimal) + "[run]\nduration = inf\n");
    EXPECT_TRUE(oneProblem(problems, {"run.duration: value inf is out of range (allowed: float in (0, inf)"}));
}

TEST_F(SceneParser, NanIsOutOfEveryRange) {
    auto problems = problemsOf(std::string(kMinimal) + "[material.wall]\nrestitution = nan\n");
    EXPECT_TRUE(oneProblem(problems, {"material.wall.restitution: value nan is out of range"}));
}

// ---------------------------------------------------------------------------------------------
// Error reporting

TEST_F(SceneParser, UnknownKeyNamesLineAndFullPath) {
    auto problems = problemsOf(std::string(kMinimal) + "[material.particle]\nrestitution = 0.5\nfricton = 0.3\n");
    EXPECT_TRUE(oneProblem(problems, {scenePath() + ":7: material.particle.fricton: unknown key",
                                      "allowed: restitution, friction, tangential_restitution"}));
}

TEST_F(SceneParser, UnknownTopLevelTableIsAnError) {
    auto problems = problemsOf(std::string(kMinimal) + "[partcles]\ncount = 3\n");
    EXPECT_TRUE(oneProblem(problems, {"scene.toml:5: partcles: unknown key", "particles, lattice, start"}));
}

TEST_F(SceneParser, OutOfRangeRestitutionNamesTheAllowedRange) {
    auto problems = problemsOf(std::string(kMinimal) + "[material.particle]\nrestitution = 1.5\n");
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0], scenePath() + ":6: material.particle.restitution: value 1.5 is out of range "
                                         "(allowed: float in [0, 1])");
}

TEST_F(SceneParser, ReportsAllErrorsAtOnce) {
    const std::string text = R"(version = 1
seed = -1
[particles]
count = 10
density = 0
[lattice]
colour = "red"
)";
    try {
        parseSceneText(text, scenePath());
        FAIL() << "expected a SceneError";
    } catch (const SceneError& error) {
        ASSERT_EQ(error.problems().size(), 3u) << error.what();
        // In line order, and what() lists them all.
        EXPECT_TRUE(contains(error.problems()[0], {":2: seed: value -1 is out of range (allowed: integer >= 0)"}));
        EXPECT_TRUE(contains(error.problems()[1], {":5: particles.density: value 0 is out of range"}));
        EXPECT_TRUE(contains(error.problems()[2], {":7: lattice.colour: unknown key (allowed: row, gap)"}));
        EXPECT_TRUE(contains(error.what(), {"seed", "particles.density", "lattice.colour"}));
    }
}

TEST_F(SceneParser, ArrayElementProblemsNameTheElement) {
    auto problems = problemsOf(std::string(kMinimal) + "[run]\ndump_times = [0.01,\n  0.5]\n");
    EXPECT_TRUE(oneProblem(
        problems, {":7: run.dump_times[1]: value 0.5 is out of range", "(allowed: float in [0, 0.1], unit s)"}));
}

TEST_F(SceneParser, SyntaxErrorReportsLineAndColumn) {
    auto problems = problemsOf("version = 1\n[particles]\ncount = = 3\n");
    EXPECT_TRUE(oneProblem(problems, {scenePath() + ":3:", "TOML syntax error"}));
    // toml++'s description follows, e.g. "Error while parsing key-value pair: ..."
    EXPECT_GT(problems[0].size(), (scenePath() + ":3:9: TOML syntax error: ").size());
}

TEST_F(SceneParser, OtherVersionsAreRejectedNamingTheSupportedOne) {
    auto problems = problemsOf("version = 2\n[particles]\ncount = 10\n[lattice]\nbogus = 1\n");
    // Another version's keys mean other things: only the version is reported.
    EXPECT_TRUE(oneProblem(problems, {":1: version: unsupported scene version 2", "(allowed: 1)"}));
}

TEST_F(SceneParser, MissingVersionIsAnError) {
    auto problems = problemsOf("[particles]\ncount = 10\n[lattice]\n");
    EXPECT_TRUE(oneProblem(problems, {"version: missing required key (allowed: 1)"}));
}

// ---------------------------------------------------------------------------------------------
// --set overrides

TEST_F(SceneParser, SetReplacesAValueAndCreatesTables) {
    SceneSpec spec = parse(std::string(kMinimal) + "[material.particle]\nrestitution = 0.5\n",
                           {parseOverride("material.particle.restitution=0.9"), parseOverride("gravity.g=[0.0, -1.62]"),
                            parseOverride("name=\"moon\""), parseOverride("container.periodic_x=true"),
                            parseOverride("lattice.row = 19")});
    EXPECT_EQ(spec.particleMaterial.restitution, 0.9);
    EXPECT_EQ(spec.gravity.gz, -1.62);
    EXPECT_EQ(spec.name, "moon");
    EXPECT_TRUE(spec.container.periodicX);
    EXPECT_EQ(spec.lattice->row, 19);
}

TEST_F(SceneParser, SetAcceptsABareWordAsString) {
    SceneSpec spec = parse(kMinimal, {parseOverride("relax.mode=steady")});
    EXPECT_EQ(spec.relax.mode, RelaxMode::Steady);
}

TEST_F(SceneParser, SetRejectsAValueThatIsNeitherTomlNorABareWord) {
    auto problems = problemsOf(kMinimal, {parseOverride("run.duration=1.0.0 x"), parseOverride("name=a b")});
    ASSERT_EQ(problems.size(), 2u);
    EXPECT_TRUE(contains(problems[0], {"--set run.duration: run.duration: value '1.0.0 x' is not TOML"}));
    EXPECT_TRUE(contains(problems[1], {"--set name: name: value 'a b' is not TOML"}));
}

TEST_F(SceneParser, SetProblemsNameTheOverrideInsteadOfALine) {
    auto problems =
        problemsOf(kMinimal, {parseOverride("material.wall_top.restitution=2"), parseOverride("relax.speed=3")});
    ASSERT_EQ(problems.size(), 2u);
    EXPECT_EQ(problems[0], "--set material.wall_top.restitution: material.wall_top.restitution: value 2 is out "
                           "of range (allowed: float in [0, 1])");
    EXPECT_TRUE(contains(problems[1], {"--set relax.speed: relax.speed: unknown key"}));
}

// A value --set puts under a key the file already has is the override's, whatever its type:
// the key's line in the file is not where the bad value is.
TEST_F(SceneParser, SetReplacingAFileKeyNamesTheOverride) {
    const std::string scene = std::string(kMinimal) + "[relax]\nmode = \"fixed\"\n";
    auto problems = problemsOf(scene, {parseOverride("particles.count=0"), parseOverride("relax.mode=\"x\"")});
    ASSERT_EQ(problems.size(), 2u);
    EXPECT_TRUE(contains(problems[0], {"--set particles.count: particles.count: value 0 is out of range"}))
        << problems[0];
    EXPECT_TRUE(contains(problems[1], {"--set relax.mode: relax.mode: unknown value \"x\""})) << problems[1];
    // A bad value in the file still names its line.
    auto inFile = problemsOf("version = 1\n[particles]\ncount = 0\n[lattice]\n");
    ASSERT_EQ(inFile.size(), 1u);
    EXPECT_TRUE(contains(inFile[0], {"scene.toml:3: particles.count: value 0 is out of range"})) << inFile[0];
}

TEST_F(SceneParser, SetThroughANonTableIsAnError) {
    auto problems = problemsOf(kMinimal, {parseOverride("particles.count.x=1")});
    EXPECT_TRUE(oneProblem(problems, {"--set particles.count.x:", "particles.count holds integer 10, not a table"}));
}

TEST_F(SceneParser, ParseOverrideNeedsKeyAndEquals) {
    EXPECT_THROW(parseOverride("relax.mode"), SceneError);
    EXPECT_THROW(parseOverride("=3"), SceneError);
    EXPECT_THROW(parseOverride("a..b=3"), SceneError);
    Override override = parseOverride("gravity.g=[0, -9.81]");
    EXPECT_EQ(override.keyPath, "gravity.g");
    EXPECT_EQ(override.value, "[0, -9.81]");
}

// ---------------------------------------------------------------------------------------------
// Start: lattice or file

TEST_F(SceneParser, NeedsExactlyOneOfLatticeAndStart) {
    write("start.csv", "x,z\n0.001,0.001\n");
    auto neither = problemsOf("version = 1\n[particles]\ncount = 10\n");
    ASSERT_EQ(neither.size(), 1u);
    EXPECT_TRUE(contains(neither[0], {"neither [lattice] nor [start]", "exactly one of [lattice] or [start]"}));

    auto both = problemsOf(std::string(kMinimal) + "[start]\nfile = \"start.csv\"\n");
    ASSERT_EQ(both.size(), 1u);
    EXPECT_TRUE(contains(both[0], {":5: start: given together with [lattice]"}));
}

TEST_F(SceneParser, LatticeNeedsAParticleCount) {
    auto problems = problemsOf("version = 1\n[lattice]\nrow = 5\n");
    EXPECT_TRUE(oneProblem(problems, {":2: particles.count: missing"}));
}

TEST_F(SceneParser, StartFileIsResolvedAgainstTheSceneFolder) {
    std::string csv = write("data/start.csv", "x,z\n0.001,0.001\n");
    SceneSpec spec = parse("version = 1\n[start]\nfile = \"data/../data/start.csv\"\n");
    ASSERT_TRUE(spec.start.has_value());
    EXPECT_FALSE(spec.lattice.has_value());
    EXPECT_EQ(fs::path(spec.start->file), fs::absolute(csv).lexically_normal());
    EXPECT_TRUE(fs::path(spec.start->file).is_absolute());
    EXPECT_EQ(spec.particles.count, 0);  // from the file
}

TEST_F(SceneParser, MissingStartFileIsAnError) {
    auto problems = problemsOf("version = 1\n[start]\nfile = \"nowhere.csv\"\n");
    EXPECT_TRUE(oneProblem(problems, {":3: start.file: no such file: ", "nowhere.csv"}));
}

TEST_F(SceneParser, DiametersNeedOneEntryPerParticle) {
    auto problems = problemsOf("version = 1\n[particles]\ncount = 3\ndiameters = [1e-3, 2e-3]\n[lattice]\nrow = 3\n");
    EXPECT_TRUE(oneProblem(problems, {":4: particles.diameters: has 2 entries for 3 particles"}));
}

// ---------------------------------------------------------------------------------------------
// Container and cross-field checks

TEST_F(SceneParser, LatticeThatDoesNotFitTheWidthIsAnError) {
    // 21 particles: 20 * 1.01 mm + 1 mm = 21.2 mm > 20.2 mm; 20 fit exactly (20.19 mm).
    auto problems = problemsOf(std::string(kMinimal) + "row = 21\n");
    EXPECT_TRUE(oneProblem(problems, {":5: lattice.row: lattice row of 21 particles (0.0212 m) does not fit width "
                                      "0.0202 m",
                                      "allowed: row <= 20"}));
    parse(std::string(kMinimal) + "row = 20\n");
}

TEST_F(SceneParser, PeriodicLatticeMustFitThePeriod) {
    // Periodic in x: 20 * 1.01 mm = 20.2 mm fits, 21 do not.
    parse(std::string(kMinimal) + "row = 20\n[container]\nperiodic_x = true\n");
    auto problems = problemsOf(std::string(kMinimal) + "row = 21\n[container]\nperiodic_x = true\n");
    EXPECT_TRUE(oneProblem(problems, {"lattice.row: lattice row of 21 particles", "allowed: row <= 20"}));
}

TEST_F(SceneParser, PeriodicZLatticeMustFitTheHeight) {
    // 18 particles in rows of 4, 3, 4, 3, 4 -> 5 rows of 1.01 mm * sqrt(3)/2 = 4.373 mm (and
    // the period at least three diameters, as the engine's grid needs).
    const std::string base =
        "version = 1\n[particles]\ncount = 18\n[lattice]\nrow = 4\n[container]\nperiodic_z = true\n";
    parse(base + "height = 4.4e-3\n");
    auto problems = problemsOf(base + "height = 4.3e-3\n");
    EXPECT_TRUE(oneProblem(problems, {":8: container.height: lattice of 5 rows (0.00437343 m) does not fit height "
                                      "0.0043 m"}));
}

TEST_F(SceneParser, PeriodicZNeedsAHeight) {
    auto problems = problemsOf(std::string(kMinimal) + "[container]\nperiodic_z = true\n");
    EXPECT_TRUE(oneProblem(problems, {"container.periodic_z: needs container.height > 0"}));
}

TEST_F(SceneParser, PlateFrictionIsOffByDefaultAndNeverNegative) {
    EXPECT_EQ(parse(std::string(kMinimal)).container.plateFriction, 0.0);
    EXPECT_EQ(parse(std::string(kMinimal) + "[container]\nplate_friction = 0.3\n").container.plateFriction, 0.3);
    auto problems = problemsOf(std::string(kMinimal) + "[container]\nplate_friction = -0.1\n");
    EXPECT_TRUE(oneProblem(problems, {"container.plate_friction: value -0.1 is out of range", "[0, inf)"}));
}

TEST_F(SceneParser, DefaultWallsFollowPeriodicityAndHeight) {
    auto walls = [&](const std::string& container) { return parse(std::string(kMinimal) + container).container.walls; };
    using W = std::vector<WallSide>;
    EXPECT_EQ(walls("[container]\nheight = 0.1\n"),
              (W{WallSide::Left, WallSide::Right, WallSide::Bottom, WallSide::Top}));
    EXPECT_EQ(walls("[container]\nperiodic_x = true\n"), (W{WallSide::Bottom}));
    EXPECT_EQ(walls("[container]\nheight = 0.1\nperiodic_z = true\n"), (W{WallSide::Left, WallSide::Right}));
    EXPECT_EQ(walls("[container]\nwalls = [\"bottom\", \"left\"]\n"), (W{WallSide::Left, WallSide::Bottom}));
}

TEST_F(SceneParser, WallListErrorsNameTheElement) {
    auto problems =
        problemsOf(std::string(kMinimal) +
                   "[container]\nperiodic_x = true\nwalls = [\"bottom\", \"left\", \"top\", \"bottom\", \"roof\"]\n");
    ASSERT_EQ(problems.size(), 4u);
    EXPECT_TRUE(contains(problems[0], {"container.walls: wall \"left\" on the periodic x axis"}));
    EXPECT_TRUE(contains(problems[1], {"container.walls: a top wall needs container.height > 0"}));
    EXPECT_TRUE(contains(problems[2], {"container.walls: wall \"bottom\" is listed twice"}));
    EXPECT_TRUE(contains(problems[3], {"container.walls[4]: unknown value \"roof\"",
                                       "allowed: array of strings from \"left\", \"right\", \"bottom\", \"top\""}));
}

TEST_F(SceneParser, GravityNeedsTwoFiniteComponents) {
    auto problems = problemsOf(std::string(kMinimal) + "[gravity]\ng = [0.0, -9.81, 0.0]\n");
    EXPECT_TRUE(oneProblem(problems, {"gravity.g: expected 2 elements, got 3"}));
    problems = problemsOf(std::string(kMinimal) + "[gravity]\ng = [0.0, -inf]\n");
    EXPECT_TRUE(oneProblem(problems, {"gravity.g[1]: value -inf is out of range"}));
}

TEST_F(SceneParser, PerWallMaterialInheritsFromWallAfterOverrides) {
    SceneSpec spec = parse(std::string(kMinimal) + "[material.wall]\nrestitution = 0.7\nfriction = 0.1\n"
                                                   "[material.wall_left]\nfriction = 0.0\n",
                           {parseOverride("material.wall.tangential_restitution=-0.5")});
    EXPECT_EQ(spec.wallMaterial, (MaterialSpec{0.7, 0.1, -0.5}));
    EXPECT_EQ(spec.wallLeftMaterial, (MaterialSpec{0.7, 0.0, -0.5}));
    EXPECT_EQ(spec.wallRightMaterial, spec.wallMaterial);
    EXPECT_EQ(spec.wallBottomMaterial, spec.wallMaterial);
    EXPECT_EQ(spec.wallTopMaterial, spec.wallMaterial);
    EXPECT_EQ(spec.particleMaterial, MaterialSpec{});
}

TEST_F(SceneParser, CellSmallerThanTheLargestDiameterIsAnError) {
    auto problems = problemsOf(std::string(kMinimal) + "[engine]\ncell_size = 0.5e-3\n");
    EXPECT_TRUE(oneProblem(problems, {"engine.cell_size: cell 0.0005 m is smaller than the largest diameter"}));
}

// ---------------------------------------------------------------------------------------------
// [run]

TEST_F(SceneParser, RemoveBottomAtAcceptsNeverAndChecksTheDuration) {
    EXPECT_FALSE(parse(std::string(kMinimal) + "[run]\nremove_bottom_at = \"never\"\n").run.removeBottomAt);
    EXPECT_EQ(parse(std::string(kMinimal) + "[run]\nremove_bottom_at = 0.05\n").run.removeBottomAt, 0.05);
    auto problems = problemsOf(std::string(kMinimal) + "[run]\nremove_bottom_at = 0.2\n");
    EXPECT_TRUE(oneProblem(problems, {"run.remove_bottom_at: value 0.2 is out of range", "[0, 0.1]"}));
    problems = problemsOf(std::string(kMinimal) + "[run]\nremove_bottom_at = \"later\"\n");
    EXPECT_TRUE(oneProblem(problems, {"run.remove_bottom_at: unknown value \"later\""}));
    problems = problemsOf(std::string(kMinimal) + "[run]\nremove_bottom_at = true\n");
    EXPECT_TRUE(oneProblem(problems, {"run.remove_bottom_at: expected a float or \"never\", got boolean true",
                                      "\"never\" or float in [0, run.duration]"}));
}

TEST_F(SceneParser, TcIsAutoByDefaultOrNonNegativeSeconds) {
    EXPECT_FALSE(parse(std::string(kMinimal)).run.tc);
    EXPECT_FALSE(parse(std::string(kMinimal) + "[run]\ntc = \"auto\"\n").run.tc);
    EXPECT_EQ(parse(std::string(kMinimal) + "[run]\ntc = 1e-8\n").run.tc, 1e-8);
    EXPECT_EQ(parse(std::string(kMinimal) + "[run]\ntc = 0\n").run.tc, 0.0);
    EXPECT_EQ(parse(std::string(kMinimal), {{"run.tc", "auto"}}).run.tc, std::nullopt);
    auto problems = problemsOf(std::string(kMinimal) + "[run]\ntc = -1e-9\n");
    EXPECT_TRUE(
        oneProblem(problems, {"scene.toml:", "run.tc: value -1e-09 is out of range", "\"auto\" or float in [0, inf)"}));
    problems = problemsOf(std::string(kMinimal) + "[run]\ntc = \"small\"\n");
    EXPECT_TRUE(oneProblem(problems, {"run.tc: unknown value \"small\""}));
    problems = problemsOf(std::string(kMinimal) + "[run]\ntc = [1]\n");
    EXPECT_TRUE(oneProblem(problems, {"run.tc: expected a float or \"auto\""}));
}

TEST_F(SceneParser, WithoutABottomWallTheBottomIsNeverRemoved) {
    const std::string noBottom = std::string(kMinimal) + "[container]\nwalls = [\"left\", \"right\"]\n";
    EXPECT_FALSE(parse(noBottom).run.removeBottomAt);
    EXPECT_FALSE(parse(noBottom + "[run]\nremove_bottom_at = \"never\"\n").run.removeBottomAt);
    auto problems = problemsOf(noBottom + "[run]\nremove_bottom_at = 0.0\n");
    EXPECT_TRUE(oneProblem(problems, {"run.remove_bottom_at: the container has no bottom wall to remove"}));
}

TEST_F(SceneParser, DumpTimesAreSortedAndMustBeDistinct) {
    EXPECT_EQ(parse(std::string(kMinimal) + "[run]\ndump_times = [0.05, 0, 0.1]\n").run.dumpTimes,
              (std::vector<double>{0.0, 0.05, 0.1}));
    auto problems = problemsOf(std::string(kMinimal) + "[run]\ndump_times = [0.05, 0.01, 0.05]\n");
    EXPECT_TRUE(oneProblem(problems, {"run.dump_times: time 0.05 is listed twice"}));
}

// ---------------------------------------------------------------------------------------------
// Outputs: [[movie]], [[snapshots]], [render]

TEST_F(SceneParser, NoOutputTablesMeanNoPicturesAndTheAutoBackend) {
    SceneSpec spec = parse(kMinimal);
    EXPECT_TRUE(spec.movies.empty());
    EXPECT_TRUE(spec.snapshots.empty());
    EXPECT_EQ(spec.glBackend, "auto");
}

TEST_F(SceneParser, MinimalMovieTakesEveryDefault) {
    SceneSpec spec = parse(std::string(kMinimal) + "[[movie]]\n");
    ASSERT_EQ(spec.movies.size(), 1u);
    const MovieSpec& movie = spec.movies[0];
    EXPECT_EQ(movie, MovieSpec{});
    EXPECT_EQ(movie.name, "movie");
    EXPECT_EQ(movie.style.colour, ColourMode::Collisions);
    EXPECT_EQ(movie.style.collisionWindow, 1.0e-3);
    EXPECT_EQ(movie.style.maxCollisions, 10.0);
    EXPECT_EQ(movie.style.dvInterval, 1.0e-3);
    EXPECT_EQ(movie.style.dvScale, 0.0);
    EXPECT_EQ(movie.style.maxSpeed, 0.0);
    EXPECT_EQ(movie.style.maxOmega, 0.0);
    EXPECT_TRUE(movie.style.particles.empty());
    EXPECT_TRUE(movie.style.walls);
    EXPECT_TRUE(movie.style.timeLabel);
    EXPECT_TRUE(movie.style.view.empty());
    EXPECT_EQ(movie.style.msaa, 0);
    EXPECT_EQ(movie.frameInterval, 1.0e-3);
    EXPECT_EQ(movie.start, 0.0);
    EXPECT_FALSE(movie.end.has_value());  // run.duration
    EXPECT_EQ(movie.fps, 25);
    EXPECT_EQ(movie.width, 360);
    EXPECT_EQ(movie.height, 1080);
    EXPECT_EQ(movie.crf, 20);
    EXPECT_EQ(movie.preset, "veryfast");
    EXPECT_FALSE(movie.pngFrames);
    EXPECT_EQ(movie.pngCompression, 2);
    EXPECT_TRUE(spec.snapshots.empty());
}

TEST_F(SceneParser, MinimalSnapshotsTakeEveryDefaultAndSortTheirTimes) {
    SceneSpec spec = parse(std::string(kMinimal) + "[[snapshots]]\ntimes = [0.1, 0, 0.05]\n");
    ASSERT_EQ(spec.snapshots.size(), 1u);
    const SnapshotsSpec& snapshots = spec.snapshots[0];
    EXPECT_EQ(snapshots.name, "snapshots");
    EXPECT_EQ(snapshots.style, PictureStyle{});
    EXPECT_EQ(snapshots.times, (std::vector<double>{0.0, 0.05, 0.1}));
    EXPECT_EQ(snapshots.panelWidth, 200);
    EXPECT_EQ(snapshots.height, 900);
    EXPECT_EQ(snapshots.pngCompression, 6);
}

TEST_F(SceneParser, EveryColourModeAndBackendIsAccepted) {
    const std::vector<std::pair<std::string, ColourMode>> modes = {
        {"collisions", ColourMode::Collisions}, {"spin", ColourMode::Spin},   {"dv", ColourMode::Dv},
        {"speed", ColourMode::Speed},           {"omega", ColourMode::Omega}, {"plain", ColourMode::Plain}};
    for (const auto& [name, mode] : modes) {
        SceneSpec spec = parse(std::string(kMinimal) + "[[movie]]\ncolour = \"" + name + "\"\n");
        ASSERT_EQ(spec.movies.size(), 1u);
        EXPECT_EQ(spec.movies[0].style.colour, mode) << name;
    }
    for (std::string backend : {"auto", "osmesa", "egl"})
        EXPECT_EQ(parse(std::string(kMinimal) + "[render]\nbackend = \"" + backend + "\"\n").glBackend, backend);
}

TEST_F(SceneParser, UnknownKeyInAMovieNamesTheElementAndLine) {
    auto problems = problemsOf(std::string(kMinimal) + "[[movie]]\nname = \"a\"\n[[movie]]\nname = \"b\"\nfsp = 30\n");
    EXPECT_TRUE(oneProblem(problems, {scenePath() + ":9: movie[1].fsp: unknown key",
                                      "allowed: name, colour, collision_window,", "fps", "png_compression, key)"}));
}

TEST_F(SceneParser, BadColourListsTheModes) {
    auto problems = problemsOf(std::string(kMinimal) + "[[snapshots]]\ntimes = [0.0]\ncolour = \"rainbow\"\n");
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0], scenePath() + ":7: snapshots[0].colour: unknown value \"rainbow\" (allowed: "
                                         "\"collisions\", \"spin\", \"dv\", \"speed\", \"omega\", \"plain\")");
}

TEST_F(SceneParser, SnapshotsNeedTimes) {
    auto problems = problemsOf(std::string(kMinimal) + "[[snapshots]]\nname = \"strip\"\n");
    EXPECT_TRUE(oneProblem(problems, {":5: snapshots[0].times: missing required key",
                                      "allowed: non-empty array of distinct floats, each float in [0, 0.1]"}));
    problems = problemsOf(std::string(kMinimal) + "[[snapshots]]\ntimes = []\n");
    EXPECT_TRUE(oneProblem(problems, {":6: snapshots[0].times: no times given"}));
}

TEST_F(SceneParser, SnapshotTimesMustLieInTheRunAndBeDistinct) {
    auto problems =
        problemsOf(std::string(kMinimal) +
                   "[run]\nduration = 0.2\n"
                   "[[snapshots]]\ntimes = [0.0]\n[[snapshots]]\nname = \"late\"\ntimes = [0.1, 0.2, 0.3, -0.1]\n");
    ASSERT_EQ(problems.size(), 2u);
    EXPECT_EQ(problems[0], scenePath() + ":11: snapshots[1].times[2]: value 0.3 is out of range "
                                         "(allowed: float in [0, 0.2], unit s)");
    EXPECT_TRUE(contains(problems[1], {":11: snapshots[1].times[3]: value -0.1 is out of range"}));
    problems = problemsOf(std::string(kMinimal) + "[[snapshots]]\ntimes = [0.05, 0.01, 0.05]\n");
    EXPECT_TRUE(oneProblem(problems, {"snapshots[0].times: time 0.05 is listed twice"}));
}

TEST_F(SceneParser, OutputNamesMustBeDistinctFileNames) {
    // Two unnamed movies both default to "movie"; a movie and a strip may not share a name either.
    auto problems = problemsOf(std::string(kMinimal) + "[[movie]]\n[[movie]]\nfps = 30\n"
                                                       "[[snapshots]]\nname = \"movie\"\ntimes = [0.0]\n");
    ASSERT_EQ(problems.size(), 2u);
    EXPECT_EQ(problems[0], scenePath() + ":6: movie[1].name: name \"movie\" is already used by movie[0] (" +
                               scenePath() +
                               ":5) (allowed: a name that no other [[movie]], [[snapshots]], "
                               "[[figure]] or [[trajectory]] has)");
    EXPECT_TRUE(contains(problems[1], {":9: snapshots[0].name: name \"movie\" is already used by movie[0]"}));

    problems = problemsOf(std::string(kMinimal) + "[[movie]]\nname = \"../up\"\n[[movie]]\nname = \"\"\n");
    ASSERT_EQ(problems.size(), 2u);
    EXPECT_TRUE(contains(problems[0], {":6: movie[0].name: name \"../up\" is not a file name",
                                       "allowed: one or more of A-Z a-z 0-9 _ . -"}));
    EXPECT_TRUE(contains(problems[1], {":8: movie[1].name: name \"\" is not a file name"}));

    SceneSpec spec = parse(std::string(kMinimal) + "[[movie]]\n[[movie]]\nname = \"Fig_7.b-2\"\n");
    ASSERT_EQ(spec.movies.size(), 2u);
    EXPECT_EQ(spec.movies[1].name, "Fig_7.b-2");
}

TEST_F(SceneParser, ParticleNumbersMustExistAndBeDistinct) {
    // kMinimal's lattice has 10 particles, numbered 1 to 10.
    EXPECT_EQ(parse(std::string(kMinimal) + "[[movie]]\nparticles = [10, 1, 5]\n").movies[0].style.particles,
              (std::vector<int>{10, 1, 5}));
    auto problems = problemsOf(std::string(kMinimal) + "[[movie]]\nparticles = [1, 11, 0, 2.0]\n");
    ASSERT_EQ(problems.size(), 3u);
    EXPECT_EQ(problems[0], scenePath() + ":6: movie[0].particles[1]: value 11 is out of range (allowed: array of "
                                         "distinct particle numbers, each integer in [1, 10] (particles.count))");
    EXPECT_TRUE(contains(problems[1], {"movie[0].particles[2]: value 0 is out of range"}));
    EXPECT_TRUE(contains(problems[2], {"movie[0].particles[3]: expected an integer, got float 2"}));
    problems = problemsOf(std::string(kMinimal) + "[[movie]]\nparticles = [3, 4, 3]\n");
    EXPECT_TRUE(oneProblem(problems, {":6: movie[0].particles: particle 3 is listed twice"}));
}

TEST_F(SceneParser, ViewIsEmptyOrAnOrderedRectangle) {
    EXPECT_EQ(parse(std::string(kMinimal) + "[[movie]]\nview = [0, -0.05, 0.0202, 0.03]\n").movies[0].style.view,
              (std::vector<double>{0.0, -0.05, 0.0202, 0.03}));
    EXPECT_TRUE(parse(std::string(kMinimal) + "[[movie]]\nview = []\n").movies[0].style.view.empty());
    auto problems = problemsOf(std::string(kMinimal) + "[[movie]]\nview = [0.02, 0.0, 0.02, 0.03]\n");
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0], scenePath() + ":6: movie[0].view: xmin 0.02 is not below xmax 0.02 (allowed: [] "
                                         "(automatic) or [xmin, zmin, xmax, zmax] in m with xmin < xmax and "
                                         "zmin < zmax)");
    problems = problemsOf(std::string(kMinimal) + "[[movie]]\nview = [0.0, 0.05, 0.02, 0.03]\n");
    EXPECT_TRUE(oneProblem(problems, {"movie[0].view: zmin 0.05 is not below zmax 0.03"}));
    problems = problemsOf(std::string(kMinimal) + "[[movie]]\nview = [0.0, 0.0, 0.02]\n");
    EXPECT_TRUE(oneProblem(problems, {"movie[0].view: expected 4 elements or none, got 3"}));
}

TEST_F(SceneParser, MsaaIsZeroOrFour) {
    EXPECT_EQ(parse(std::string(kMinimal) + "[[movie]]\nmsaa = 4\n").movies[0].style.msaa, 4);
    auto problems = problemsOf(std::string(kMinimal) + "[[movie]]\nmsaa = 2\n");
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0], scenePath() + ":6: movie[0].msaa: value 2 is not supported (allowed: 0 or 4)");
    problems = problemsOf(std::string(kMinimal) + "[[snapshots]]\ntimes = [0.0]\nmsaa = 4.0\n");
    EXPECT_TRUE(oneProblem(problems, {"snapshots[0].msaa: expected an integer, got float 4 (allowed: 0 or 4)"}));
}

TEST_F(SceneParser, MovieStartAndEndLieInTheRun) {
    SceneSpec spec = parse(std::string(kMinimal) + "[[movie]]\nstart = 0.02\nend = 0.02\n");
    EXPECT_EQ(spec.movies[0].start, 0.02);
    EXPECT_EQ(spec.movies[0].end, 0.02);
    auto problems = problemsOf(std::string(kMinimal) + "[[movie]]\nstart = 0.05\nend = 0.01\n");
    EXPECT_TRUE(oneProblem(problems, {":7: movie[0].end: value 0.01 is out of range (allowed: float in [0.05, 0.1]"}));
    problems = problemsOf(std::string(kMinimal) + "[[movie]]\nstart = 0.2\nend = 0.11\n");
    ASSERT_EQ(problems.size(), 2u);
    EXPECT_TRUE(contains(problems[0], {":6: movie[0].start: value 0.2 is out of range (allowed: float in [0, 0.1]"}));
    EXPECT_TRUE(contains(problems[1], {":7: movie[0].end: value 0.11 is out of range (allowed: float in [0, 0.1]"}));
}

TEST_F(SceneParser, MovieEncoderSettingsAreChecked) {
    auto problems =
        problemsOf(std::string(kMinimal) + "[[movie]]\nfps = 0\nwidth = 15\nheight = 7681\ncrf = 52\n"
                                           "preset = \"placebo\"\npng_compression = 10\nframe_interval = 0\n");
    ASSERT_EQ(problems.size(), 7u);
    EXPECT_TRUE(contains(problems[0], {"movie[0].fps: value 0 is out of range (allowed: integer in [1, 240])"}));
    EXPECT_TRUE(contains(problems[1], {"movie[0].width: value 15 is out of range (allowed: integer in [16, 7680])"}));
    EXPECT_TRUE(contains(problems[2], {"movie[0].height: value 7681 is out of range"}));
    EXPECT_TRUE(contains(problems[3], {"movie[0].crf: value 52 is out of range (allowed: integer in [0, 51])"}));
    EXPECT_TRUE(contains(problems[4], {"movie[0].preset: unknown value \"placebo\"", "\"ultrafast\"", "\"veryslow\""}));
    EXPECT_TRUE(contains(problems[5], {"movie[0].png_compression: value 10 is out of range"}));
    EXPECT_TRUE(
        contains(problems[6], {"movie[0].frame_interval: value 0 is out of range (allowed: float in (0, inf)"}));
}

TEST_F(SceneParser, MovieMustBeAnArrayOfTables) {
    auto problems = problemsOf(std::string("version = 1\nmovie = 3\n") + "[particles]\ncount = 10\n[lattice]\n");
    EXPECT_TRUE(
        oneProblem(problems, {":2: movie: expected an array of tables, got integer 3 (allowed: [[movie]] tables)"}));
    problems = problemsOf(std::string(kMinimal) + "[movie]\nfps = 30\n");
    EXPECT_TRUE(oneProblem(problems, {":5: movie: expected an array of tables, got table"}));
    problems = problemsOf(std::string("version = 1\nsnapshots = [{ times = [0.0] }, 1]\n") +
                          "[particles]\ncount = 10\n[lattice]\n");
    EXPECT_TRUE(oneProblem(problems, {":2: snapshots[1]: expected a table, got integer 1"}));
    // Inline tables are tables too.
    EXPECT_EQ(parse(std::string("version = 1\nmovie = [{ fps = 30 }]\n") + "[particles]\ncount = 10\n[lattice]\n")
                  .movies[0]
                  .fps,
              30);
}

TEST_F(SceneParser, RenderBackendIsOneOfTheKnownOnes) {
    auto problems = problemsOf(std::string(kMinimal) + "[render]\nbackend = \"vulkan\"\n");
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0], scenePath() + ":6: render.backend: unknown value \"vulkan\" (allowed: \"auto\", "
                                         "\"osmesa\", \"egl\")");
    problems = problemsOf(std::string(kMinimal) + "[render]\nbackends = \"egl\"\n");
    EXPECT_TRUE(oneProblem(problems, {"render.backends: unknown key (allowed: backend)"}));
}

// ---------------------------------------------------------------------------------------------
// [[figure]]

TEST_F(SceneParser, MinimalFigureOfEachKindTakesTheDefaults) {
    SceneSpec spec =
        parse(std::string(kMinimal) + "[[figure]]\nname = \"series\"\nkind = \"particle_series\"\nparticles = [7]\n"
                                      "quantities = [\"vz\"]\n"
                                      "[[figure]]\nname = \"profile\"\nkind = \"profile\"\ntimes = [0.05]\n"
                                      "[[figure]]\nkind = \"crack_diagram\"\n");
    ASSERT_EQ(spec.figures.size(), 3u);
    FigureSpec series;
    series.name = "series";
    series.particles = {7};
    series.quantities = {ParticleQuantity::Vz};
    EXPECT_EQ(spec.figures[0], series);
    const FigureSpec& f = spec.figures[0];
    EXPECT_EQ(f.kind, FigureKind::ParticleSeries);
    EXPECT_EQ(f.title, "");
    EXPECT_EQ(f.width, 1020) << "one column, 3.4 x 2.6 in at 300 dpi";
    EXPECT_EQ(f.height, 780);
    EXPECT_EQ(f.sizeIn, (std::vector<double>{3.4, 2.6}));
    EXPECT_EQ(f.dpi, 300);
    EXPECT_FALSE(f.logY);
    EXPECT_EQ(f.sampleInterval, 1.0e-4);
    EXPECT_EQ(f.collisionWindow, 1.0e-3);
    EXPECT_FALSE(f.freeFallLine);

    FigureSpec profile;
    profile.name = "profile";
    profile.kind = FigureKind::Profile;
    profile.times = {0.05};
    EXPECT_EQ(spec.figures[1], profile);
    EXPECT_EQ(spec.figures[1].profile, ProfileQuantity::KineticEnergy);
    EXPECT_EQ(spec.figures[1].binHeight, 0.0);
    EXPECT_EQ(spec.figures[1].integrationTime, 5.0e-3);
    EXPECT_TRUE(spec.figures[1].bottomMarker);

    FigureSpec crack;
    crack.kind = FigureKind::CrackDiagram;
    EXPECT_EQ(spec.figures[2], crack);
    EXPECT_EQ(spec.figures[2].name, "figure");
}

TEST_F(SceneParser, ResolvedFiguresOfEveryKindRoundTrip) {
    const std::string text = std::string(kMinimal) + R"toml([run]
duration = 0.2
[[figure]]
name = "fig2"
kind = "particle_series"
title = "Fig. 2: \"#7\"\tv_z"
width = 160
height = 7680
log_y = true
particles = [7, 1, 10]
quantities = ["omega_r", "vz", "x", "z", "vx", "omega", "collisions"]
sample_interval = 2.5e-5
collision_window = 0.30000000000000004
free_fall_line = true
[[figure]]
name = "fig6"
kind = "profile"
title = "pp(z, t)"
width = 7680
height = 200
log_y = true
quantity = "pressure"
times = [0.2, 0.0, 0.1]
bin_height = 1.7320508075688772e-3
integration_time = 1e-2
bottom_marker = false
[[figure]]
name = "walls"
kind = "profile"
quantity = "wall_pressure"
times = [0.01]
[[figure]]
name = "cracks"
kind = "crack_diagram"
title = "cracks"
width = 1000
height = 300
log_y = true
)toml";
    SceneSpec spec = parse(text);
    ASSERT_EQ(spec.figures.size(), 4u);
    const FigureSpec& series = spec.figures[0];
    EXPECT_EQ(series.title, "Fig. 2: \"#7\"\tv_z");
    EXPECT_EQ(series.particles, (std::vector<int>{7, 1, 10}));
    EXPECT_EQ(series.quantities,
              (std::vector<ParticleQuantity>{ParticleQuantity::OmegaR, ParticleQuantity::Vz, ParticleQuantity::X,
                                             ParticleQuantity::Z, ParticleQuantity::Vx, ParticleQuantity::Omega,
                                             ParticleQuantity::Collisions}));
    EXPECT_EQ(series.width, 160);
    EXPECT_EQ(series.height, 7680);
    EXPECT_TRUE(series.logY);
    EXPECT_EQ(series.sampleInterval, 2.5e-5);
    EXPECT_TRUE(series.freeFallLine);
    EXPECT_EQ(series.times, std::vector<double>{});  // not a key of this kind: the default
    const FigureSpec& profile = spec.figures[1];
    EXPECT_EQ(profile.kind, FigureKind::Profile);
    EXPECT_EQ(profile.profile, ProfileQuantity::Pressure);
    EXPECT_EQ(profile.times, (std::vector<double>{0.0, 0.1, 0.2}));
    EXPECT_EQ(profile.integrationTime, 1e-2);
    EXPECT_FALSE(profile.bottomMarker);
    EXPECT_TRUE(profile.particles.empty());
    EXPECT_EQ(spec.figures[2].profile, ProfileQuantity::WallPressure);
    EXPECT_EQ(spec.figures[3].kind, FigureKind::CrackDiagram);
    EXPECT_EQ(spec.figures[3].width, 1000);

    std::string resolved = resolvedSceneToml(spec);
    EXPECT_TRUE(
        contains(resolved, {"[[figure]]\nname = \"fig2\"\nkind = \"particle_series\"\n",
                            "quantities = [\"omega_r\", \"vz\", \"x\", \"z\", \"vx\", \"omega\", \"collisions\"]",
                            "particles = [7, 1, 10]", "collision_window = 0.30000000000000004",
                            "[[figure]]\nname = \"fig6\"\nkind = \"profile\"\n", "quantity = \"pressure\"",
                            "times = [0.0, 0.1, 0.2]", "bin_height = 0.0017320508075688772",
                            "quantity = \"wall_pressure\"\ntimes = [0.01]\nbin_height = 0.0\n"
                            "integration_time = 0.005\nbottom_marker = true\n",
                            "[[figure]]\nname = \"cracks\"\nkind = \"crack_diagram\"\ntitle = \"cracks\"\n"
                            "width = 1000\nheight = 300\nlog_y = true\nsize_in = []\ndpi = 96\nopen_gap = 0.5\n"}));
    // Only the keys of each kind: the crack diagram is the last table and ends with its own.
    const std::string crackKeys = "open_gap = 0.5\ndiffuse_phi = 0.4\nmin_part_rows = 3.0\n";
    EXPECT_EQ(resolved.substr(resolved.size() - crackKeys.size()), crackKeys);
    SceneSpec again = parse(resolved);
    EXPECT_EQ(again, spec) << resolved;
    EXPECT_EQ(resolvedSceneToml(again), resolved);
}

TEST_F(SceneParser, FigureKindIsRequiredAndKnown) {
    auto problems = problemsOf(std::string(kMinimal) + "[[figure]]\nname = \"f\"\n");
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0], scenePath() + ":5: figure[0].kind: missing required key (allowed: \"particle_series\", "
                                         "\"profile\", \"crack_diagram\")");
    // An unknown kind: every kind's keys are still checked, none is required or "unknown".
    problems = problemsOf(std::string(kMinimal) + "[[figure]]\nkind = \"histogram\"\ntimes = [0.0]\n"
                                                  "particles = [11]\nbins = 3\n");
    ASSERT_EQ(problems.size(), 3u);
    EXPECT_EQ(problems[0], scenePath() + ":6: figure[0].kind: unknown value \"histogram\" (allowed: "
                                         "\"particle_series\", \"profile\", \"crack_diagram\")");
    EXPECT_TRUE(contains(problems[1], {":8: figure[0].particles[0]: value 11 is out of range"}));
    EXPECT_TRUE(contains(problems[2], {":9: figure[0].bins: unknown key (allowed: name, kind, title, width, height, "
                                       "log_y, size_in, dpi, particles, quantities, sample_interval, collision_window, "
                                       "free_fall_line, quantity, times, bin_height, integration_time, "
                                       "bottom_marker, open_gap, diffuse_phi, min_part_rows)"}));
}

TEST_F(SceneParser, FigureKeyOfAnotherKindIsRejectedNamingIt) {
    auto problems = problemsOf(std::string(kMinimal) +
                               "[[figure]]\nkind = \"particle_series\"\nparticles = [1]\nquantities = [\"z\"]\n"
                               "times = [0.0]\nbottom_marker = true\nlines = 2\n");
    ASSERT_EQ(problems.size(), 3u);
    EXPECT_EQ(problems[0], scenePath() + ":9: figure[0].times: not a key of kind \"particle_series\" (allowed: name, "
                                         "kind, title, width, height, log_y, size_in, dpi, particles, quantities, "
                                         "sample_interval, collision_window, free_fall_line)");
    EXPECT_TRUE(contains(problems[1], {":10: figure[0].bottom_marker: not a key of kind \"particle_series\""}));
    // A key of no kind is unknown, and the message lists this kind's keys only.
    EXPECT_EQ(problems[2], scenePath() + ":11: figure[0].lines: unknown key (allowed: name, kind, title, width, "
                                         "height, log_y, size_in, dpi, particles, quantities, sample_interval, "
                                         "collision_window, free_fall_line)");

    problems = problemsOf(std::string(kMinimal) + "[[figure]]\nkind = \"profile\"\ntimes = [0.0]\n"
                                                  "sample_interval = 1e-3\n");
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0], scenePath() + ":8: figure[0].sample_interval: not a key of kind \"profile\" (allowed: "
                                         "name, kind, title, width, height, log_y, size_in, dpi, quantity, times, "
                                         "bin_height, integration_time, bottom_marker)");

    problems = problemsOf(std::string(kMinimal) + "[[figure]]\nkind = \"crack_diagram\"\nparticles = [1]\n"
                                                  "bin_height = 0.002\n");
    ASSERT_EQ(problems.size(), 2u);
    EXPECT_EQ(problems[0], scenePath() + ":7: figure[0].particles: not a key of kind \"crack_diagram\" (allowed: "
                                         "name, kind, title, width, height, log_y, size_in, dpi, open_gap, "
                                         "diffuse_phi, min_part_rows)");
    EXPECT_TRUE(contains(problems[1], {":8: figure[0].bin_height: not a key of kind \"crack_diagram\""}));
}

TEST_F(SceneParser, CrackDiagramThresholdsAreReadAndRangeChecked) {
    SceneSpec spec = parse(std::string(kMinimal) + "[[figure]]\nkind = \"crack_diagram\"\nopen_gap = 0.3\n"
                                                   "diffuse_phi = 0.35\nmin_part_rows = 2\n");
    ASSERT_EQ(spec.figures.size(), 1u);
    EXPECT_EQ(spec.figures[0].openGap, 0.3);
    EXPECT_EQ(spec.figures[0].diffusePhi, 0.35);
    EXPECT_EQ(spec.figures[0].minPartRows, 2.0);
    EXPECT_EQ(parse(resolvedSceneToml(spec)), spec);
    auto problems = problemsOf(std::string(kMinimal) + "[[figure]]\nkind = \"crack_diagram\"\nopen_gap = 3\n"
                                                       "diffuse_phi = 0.7\nmin_part_rows = 0\n");
    ASSERT_EQ(problems.size(), 3u);
    EXPECT_TRUE(
        contains(problems[0], {":7: figure[0].open_gap: value 3 is out of range (allowed: float in (0, 3), unit d)"}));
    EXPECT_TRUE(
        contains(problems[1], {":8: figure[0].diffuse_phi: value 0.7 is out of range (allowed: float in (0, 0.7))"}));
    EXPECT_TRUE(contains(problems[2], {":9: figure[0].min_part_rows: value 0 is out of range"}));
}

TEST_F(SceneParser, DiameterSpreadNeedsALatticeWithoutListedDiameters) {
    SceneSpec spec = parse("version = 1\n[particles]\ncount = 4\ndiameter_spread = 0.2\n[lattice]\n");
    EXPECT_EQ(spec.particles.diameterSpread, 0.2);
    EXPECT_EQ(parse(resolvedSceneToml(spec)), spec);
    auto problems = problemsOf("version = 1\n[particles]\ncount = 2\ndiameters = [1e-3, 1e-3]\n"
                               "diameter_spread = 0.1\n[lattice]\n");
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_TRUE(contains(problems[0], {":5: particles.diameter_spread: given together with particles.diameters"}));
    problems = problemsOf("version = 1\n[particles]\ncount = 4\ndiameter_spread = 0.6\n[lattice]\n");
    EXPECT_TRUE(contains(problems.back(),
                         {"particles.diameter_spread: value 0.6 is out of range (allowed: float in [0, 0.5])"}));
}

TEST_F(SceneParser, FigureRequiredKeysMustBeGiven) {
    auto problems = problemsOf(std::string(kMinimal) + "[[figure]]\nkind = \"particle_series\"\n");
    ASSERT_EQ(problems.size(), 2u);
    EXPECT_EQ(problems[0], scenePath() + ":5: figure[0].particles: missing required key (allowed: non-empty array "
                                         "of distinct particle numbers, each integer in [1, 10] (particles.count))");
    EXPECT_EQ(problems[1], scenePath() + ":5: figure[0].quantities: missing required key (allowed: non-empty array "
                                         "of distinct strings from \"x\", \"z\", \"vx\", \"vz\", \"omega\", "
                                         "\"omega_r\", \"collisions\")");
    problems = problemsOf(std::string(kMinimal) + "[[figure]]\nkind = \"particle_series\"\nparticles = []\n"
                                                  "quantities = []\n");
    ASSERT_EQ(problems.size(), 2u);
    EXPECT_TRUE(contains(problems[0], {":7: figure[0].particles: no particles given"}));
    EXPECT_TRUE(contains(problems[1], {":8: figure[0].quantities: no quantities given"}));

    problems = problemsOf(std::string(kMinimal) + "[[figure]]\nkind = \"profile\"\n");
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0], scenePath() + ":5: figure[0].times: missing required key (allowed: non-empty array of "
                                         "distinct floats, each float in [0, 0.1], unit s (run.duration))");
    problems = problemsOf(std::string(kMinimal) + "[[figure]]\nkind = \"profile\"\ntimes = []\n");
    EXPECT_TRUE(oneProblem(problems, {":7: figure[0].times: no times given"}));
}

TEST_F(SceneParser, FigureParticlesMustExistAndBeDistinct) {
    auto problems = problemsOf(std::string(kMinimal) + "[[figure]]\nkind = \"particle_series\"\n"
                                                       "quantities = [\"omega\"]\nparticles = [1, 11, 0]\n");
    ASSERT_EQ(problems.size(), 2u);
    EXPECT_EQ(problems[0], scenePath() + ":8: figure[0].particles[1]: value 11 is out of range (allowed: non-empty "
                                         "array of distinct particle numbers, each integer in [1, 10] "
                                         "(particles.count))");
    EXPECT_TRUE(contains(problems[1], {"figure[0].particles[2]: value 0 is out of range"}));
    problems = problemsOf(std::string(kMinimal) + "[[figure]]\nkind = \"particle_series\"\n"
                                                  "quantities = [\"omega\"]\nparticles = [4, 2, 4]\n");
    EXPECT_TRUE(oneProblem(problems, {":8: figure[0].particles: particle 4 is listed twice"}));
    // With a start file and no count, only >= 1 is checked here.
    write("start.csv", "x,z\n0.001,0.001\n");
    SceneSpec spec = parse("version = 1\n[start]\nfile = \"start.csv\"\n[[figure]]\nkind = \"particle_series\"\n"
                           "particles = [428]\nquantities = [\"omega\"]\n");
    EXPECT_EQ(spec.figures[0].particles, std::vector<int>{428});
}

TEST_F(SceneParser, BadFigureQuantityListsTheAllowed) {
    auto problems = problemsOf(std::string(kMinimal) + "[[figure]]\nkind = \"particle_series\"\nparticles = [1]\n"
                                                       "quantities = [\"vz\", \"vy\"]\n");
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0], scenePath() + ":8: figure[0].quantities[1]: unknown value \"vy\" (allowed: array of "
                                         "strings from \"x\", \"z\", \"vx\", \"vz\", \"omega\", \"omega_r\", "
                                         "\"collisions\")");
    problems = problemsOf(std::string(kMinimal) + "[[figure]]\nkind = \"particle_series\"\nparticles = [1]\n"
                                                  "quantities = [\"vz\", \"omega_r\", \"vz\"]\n");
    EXPECT_TRUE(oneProblem(problems, {":8: figure[0].quantities: quantity \"vz\" is listed twice"}));
    problems = problemsOf(std::string(kMinimal) + "[[figure]]\nkind = \"profile\"\ntimes = [0.0]\n"
                                                  "quantity = \"density\"\n");
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0], scenePath() + ":8: figure[0].quantity: unknown value \"density\" (allowed: "
                                         "\"kinetic_energy\", \"pressure\", \"wall_pressure\")");
}

TEST_F(SceneParser, FigureValuesAreRangeChecked) {
    auto problems =
        problemsOf(std::string(kMinimal) + "[[figure]]\nkind = \"profile\"\n"
                                           "times = [0.05, 0.2, 0.05]\nwidth = 159\nheight = 7681\nbin_height = -1e-3\n"
                                           "integration_time = 0\nlog_y = 1\n"
                                           "[[figure]]\nname = \"s\"\nkind = \"particle_series\"\nparticles = [1]\n"
                                           "quantities = \"vz\"\nsample_interval = 0\ncollision_window = -1\n"
                                           "free_fall_line = \"yes\"\ntitle = 3\n");
    ASSERT_EQ(problems.size(), 11u);
    EXPECT_TRUE(
        contains(problems[0], {":7: figure[0].times[1]: value 0.2 is out of range (allowed: float in [0, 0.1]"}));
    EXPECT_TRUE(
        contains(problems[1], {":8: figure[0].width: value 159 is out of range (allowed: integer in [160, 7680])"}));
    EXPECT_TRUE(contains(problems[2], {":9: figure[0].height: value 7681 is out of range"}));
    EXPECT_TRUE(
        contains(problems[3], {":10: figure[0].bin_height: value -0.001 is out of range (allowed: float in [0, inf)"}));
    EXPECT_TRUE(contains(problems[4],
                         {":11: figure[0].integration_time: value 0 is out of range (allowed: float in (0, inf)"}));
    EXPECT_TRUE(contains(problems[5], {":12: figure[0].log_y: expected a boolean, got integer 1"}));
    EXPECT_TRUE(contains(problems[6], {":17: figure[1].quantities: expected an array, got string \"vz\""}));
    EXPECT_TRUE(contains(problems[7], {":18: figure[1].sample_interval: value 0 is out of range"}));
    EXPECT_TRUE(contains(problems[8], {":19: figure[1].collision_window: value -1 is out of range"}));
    EXPECT_TRUE(contains(problems[9], {":20: figure[1].free_fall_line: expected a boolean"}));
    EXPECT_TRUE(contains(problems[10], {":21: figure[1].title: expected a string, got integer 3"}));
    problems = problemsOf(std::string(kMinimal) + "[[figure]]\nkind = \"profile\"\ntimes = [0.05, 0.01, 0.05]\n");
    EXPECT_TRUE(oneProblem(problems, {":7: figure[0].times: time 0.05 is listed twice (allowed: distinct times)"}));
}

TEST_F(SceneParser, FigureNamesShareOneNameSpaceWithMoviesAndStrips) {
    auto problems = problemsOf(std::string(kMinimal) +
                               "[[movie]]\nname = \"fig2\"\n"
                               "[[figure]]\nname = \"fig2\"\nkind = \"crack_diagram\"\n"
                               "[[figure]]\nkind = \"crack_diagram\"\n[[figure]]\nkind = \"crack_diagram\"\n"
                               "[[snapshots]]\nname = \"figure\"\ntimes = [0.0]\n"
                               "[[figure]]\nname = \"a/b\"\nkind = \"crack_diagram\"\n");
    ASSERT_EQ(problems.size(), 4u);
    EXPECT_EQ(problems[0], scenePath() + ":8: figure[0].name: name \"fig2\" is already used by movie[0] (" +
                               scenePath() +
                               ":6) (allowed: a name that no other [[movie]], [[snapshots]], "
                               "[[figure]] or [[trajectory]] has)");
    // Snapshots are read before figures: the unnamed figures collide with the strip and each other.
    EXPECT_TRUE(contains(problems[1], {":10: figure[1].name: name \"figure\" is already used by snapshots[0]"}));
    EXPECT_TRUE(contains(problems[2], {":12: figure[2].name: name \"figure\" is already used by snapshots[0]"}));
    EXPECT_TRUE(contains(problems[3], {":18: figure[3].name: name \"a/b\" is not a file name"}));
}

TEST_F(SceneParser, FigureMustBeAnArrayOfTables) {
    auto problems = problemsOf(std::string(kMinimal) + "[figure]\nkind = \"profile\"\n");
    EXPECT_TRUE(
        oneProblem(problems, {":5: figure: expected an array of tables, got table (allowed: [[figure]] tables)"}));
}

// ---------------------------------------------------------------------------------------------
// Resolved scene

TEST_F(SceneParser, ResolvedSceneOfTheDefaultsRoundTrips) {
    SceneSpec spec = parse(kMinimal);
    std::string resolved = resolvedSceneToml(spec);
    EXPECT_TRUE(contains(resolved, {"remove_bottom_at = 0.0", "[material.wall_top]", "stable_checks = 3"}));
    EXPECT_EQ(parse(resolved), spec) << resolved;
}

TEST_F(SceneParser, ResolvedSceneWithEveryKeySetRoundTrips) {
    const std::string text = R"(version = 1
name = "full"
seed = 1234567890123
[particles]
count = 3
diameter = 0.1
diameters = [1.1e-3, 0.30000000000000004, 1e-3]
density = 2500
inertia_factor = 0.5
[lattice]
row = 2
gap = 0.3333333333333333
[container]
width = 2.0
height = 5.0
periodic_x = true
periodic_z = true
walls = []
[gravity]
g = [1e-300, -9.80665]
[material.particle]
restitution = 1
friction = inf
tangential_restitution = -1
[material.wall]
restitution = 0.25
[material.wall_bottom]
friction = 0.123456789012345678
[relax]
mode = "steady"
duration = 0
mean_speed = 0.1
check_interval = 0.01
tolerance = 0.02
stable_checks = 5
max_duration = 2
bin_height = 3e-3
[run]
duration = 0.7
remove_bottom_at = "never"
tc = 0
sample_interval = 0
dump_times = [0.7, 0.1, 0.2]
stall_rate = 1e9
[engine]
cell_size = 0.5
resort_interval = 0
[render]
backend = "egl"
[[movie]]
name = "fig1a"
colour = "dv"
collision_window = 2e-3
max_collisions = 20
dv_interval = 0.1000000000000001
dv_scale = 0.01
max_speed = 0.3
max_omega = 250
particles = [3, 1]
walls = false
time_label = false
view = [-0.001, -0.25, 2.001, 5.5]
msaa = 4
frame_interval = 5e-4
start = 0.1
end = 0.6
fps = 60
width = 720
height = 2160
crf = 0
preset = "veryslow"
png_frames = true
png_compression = 9
[[movie]]
name = "whole"
colour = "omega"
[[snapshots]]
name = "fig7"
colour = "spin"
collision_window = 1
max_collisions = 1e-3
dv_interval = 0.002
dv_scale = 0
max_speed = 1
max_omega = 1
particles = [2]
walls = false
time_label = false
view = [0, 0, 2, 5]
msaa = 4
times = [0.7, 0.0, 0.35]
panel_width = 4096
height = 16
png_compression = 0
[[snapshots]]
name = "speed.strip"
colour = "speed"
times = [0.1]
)";
    SceneSpec spec = parse(text);
    ASSERT_EQ(spec.movies.size(), 2u);
    ASSERT_EQ(spec.snapshots.size(), 2u);
    EXPECT_EQ(spec.glBackend, "egl");
    EXPECT_EQ(spec.movies[0].style.particles, (std::vector<int>{3, 1}));
    EXPECT_EQ(spec.movies[0].end, 0.6);
    EXPECT_FALSE(spec.movies[1].end.has_value());
    EXPECT_EQ(spec.snapshots[0].times, (std::vector<double>{0.0, 0.35, 0.7}));
    std::string resolved = resolvedSceneToml(spec);
    EXPECT_TRUE(
        contains(resolved, {"remove_bottom_at = \"never\"", "walls = []", "friction = inf",
                            "[[movie]]\nname = \"fig1a\"\ncolour = \"dv\"", "particles = [3, 1]",
                            "view = [-0.001, -0.25, 2.001, 5.5]", "end = 0.6", "max_collisions = 20.0",
                            "[[snapshots]]\nname = \"fig7\"", "times = [0.0, 0.35, 0.7]", "backend = \"egl\""}));
    SceneSpec again = parse(resolved);
    EXPECT_EQ(again, spec) << resolved;
    EXPECT_EQ(resolvedSceneToml(again), resolved);
}

TEST_F(SceneParser, PictureKeysScaleMarksKeyAndShadingAreReadAndRoundTrip) {
    const SceneSpec spec =
        parse(std::string(kMinimal) +
              "[[movie]]\ncolour = \"speed\"\nscale = [0, 0.5]\nmark_particles = [10, 2]\nkey = true\n"
              "[[snapshots]]\ncolour = \"omega\"\nscale = \"run\"\nshade_cracks = true\ntimes = [0.0]\n"
              "[[movie]]\nname = \"whole\"\ncolour = \"omega\"\nscale = \"run\"\n");
    EXPECT_EQ(spec.movies[0].style.scale, (std::vector<double>{0.0, 0.5}));
    EXPECT_EQ(spec.movies[0].style.markParticles, (std::vector<int>{10, 2}));
    EXPECT_TRUE(spec.movies[0].key);
    EXPECT_TRUE(spec.snapshots[0].style.scaleOverRun);
    EXPECT_TRUE(spec.movies[1].style.scaleOverRun) << "a movie measures its range in a first pass";
    EXPECT_TRUE(spec.snapshots[0].style.shadeCracks);
    EXPECT_TRUE(spec.snapshots[0].key) << "a strip has its key by default";
    EXPECT_FALSE(parse(std::string(kMinimal) + "[[movie]]\n").movies[0].key) << "a movie keeps its width by default";
    EXPECT_EQ(parse(resolvedSceneToml(spec)), spec) << resolvedSceneToml(spec);
}

TEST_F(SceneParser, BadPictureScalesAndMarksNameTheKeyAndWhatIsAllowed) {
    const std::string movie = std::string(kMinimal) + "[[movie]]\n";
    EXPECT_TRUE(oneProblem(problemsOf(movie + "scale = \"all\"\n"),
                           {"scene.toml:6: movie[0].scale: value \"all\" is not allowed", "or \"run\""}));
    EXPECT_TRUE(oneProblem(problemsOf(movie + "scale = [2, 1]\n"),
                           {"scene.toml:6: movie[0].scale: expected [] or [min, max]", "min < max"}));
    EXPECT_TRUE(oneProblem(problemsOf(movie + "scale = [0, 1, 2]\n"), {"movie[0].scale: expected [] or [min, max]"}));
    EXPECT_TRUE(oneProblem(problemsOf(movie + "scale = 3\n"), {"movie[0].scale: expected an array or a string"}));
    EXPECT_TRUE(oneProblem(problemsOf(movie + "mark_particles = [11]\n"),
                           {"scene.toml:6: movie[0].mark_particles[0]: value 11 is out of range", "[1, 10]"}));
    parse(std::string(kMinimal) + "[[snapshots]]\ntimes = [0.0]\nscale = []\n");
}

TEST_F(SceneParser, FigureSizeInInchesSetsThePixelsAtTheResolution) {
    const std::string figure = std::string(kMinimal) + "[[figure]]\nkind = \"crack_diagram\"\n";
    const SceneSpec spec = parse(figure + "size_in = [3.4, 2.6]\n");
    EXPECT_EQ(spec.figures[0].width, 1020);
    EXPECT_EQ(spec.figures[0].height, 780);
    EXPECT_EQ(spec.figures[0].dpi, 300);
    EXPECT_EQ(parse(resolvedSceneToml(spec)), spec);
    EXPECT_EQ(parse(figure + "size_in = [3.4, 2.6]\ndpi = 600\n").figures[0].width, 2040);
    EXPECT_EQ(parse(figure).figures[0], spec.figures[0]) << "one column at 300 dpi by default";
    const FigureSpec pixels = parse(figure + "width = 800\n").figures[0];
    EXPECT_EQ(pixels.width, 800) << "width or height without size_in: sized in pixels";
    EXPECT_EQ(pixels.height, 480);
    EXPECT_TRUE(pixels.sizeIn.empty());
    EXPECT_EQ(pixels.dpi, 96) << "CSS's pixel";
    EXPECT_EQ(parse(resolvedSceneToml(parse(figure + "width = 800\n"))).figures[0], pixels);
    EXPECT_EQ(parse(figure + "size_in = []\n").figures[0].width, 640) << "size_in = []: the pixel defaults";
    EXPECT_EQ(parse(figure + "height = 400\ndpi = 150\n").figures[0].dpi, 150);
    EXPECT_TRUE(oneProblem(problemsOf(figure + "size_in = [1, 0.5]\ndpi = 100\n"),
                           {"scene.toml:7: figure[0].size_in: gives 100 x 50 pixels at dpi = 100"}));
    EXPECT_TRUE(
        oneProblem(problemsOf(figure + "dpi = 50\n"), {"figure[0].dpi: value 50 is out of range", "[72, 1200]"}));
}

TEST_F(SceneParser, ResolvedStartFileSceneRoundTrips) {
    write("start.csv", "x,z\n0.001,0.001\n");
    SceneSpec spec = parse("version = 1\n[start]\nfile = \"start.csv\"\n[container]\nwalls = [\"left\"]\n");
    EXPECT_EQ(parse(resolvedSceneToml(spec)), spec) << resolvedSceneToml(spec);
}

// ---------------------------------------------------------------------------------------------
// docs/scene.md stays in step with the parser

/// docs/scene.md of this checkout (GRAINREEL_SOURCE_DIR from CMake; else found from this file).
std::string schemaDoc() {
#ifdef GRAINREEL_SOURCE_DIR
    fs::path path = fs::path(GRAINREEL_SOURCE_DIR) / "docs" / "scene.md";
#else
    fs::path path = fs::path(__FILE__).parent_path().parent_path().parent_path() / "docs" / "scene.md";
#endif
    std::ifstream in(path);
    EXPECT_TRUE(in.good()) << "cannot read " << path;
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST_F(SceneParser, DocumentedExampleParses) {
    std::string doc = schemaDoc();
    std::size_t begin = doc.rfind("```toml\n");
    ASSERT_NE(begin, std::string::npos);
    begin += 8;
    std::size_t end = doc.find("```", begin);
    ASSERT_NE(end, std::string::npos);
    SceneSpec spec = parse(doc.substr(begin, end - begin));
    EXPECT_EQ(spec.name, "box");
    EXPECT_EQ(spec.particles.count, 390);
    EXPECT_EQ(spec.wallBottomMaterial.friction, 1.0);
    EXPECT_EQ(spec.wallBottomMaterial.restitution, spec.wallMaterial.restitution);
    EXPECT_EQ(spec.glBackend, "auto");
    ASSERT_EQ(spec.movies.size(), 1u);
    EXPECT_EQ(spec.movies[0], MovieSpec{});
    ASSERT_EQ(spec.snapshots.size(), 1u);
    EXPECT_EQ(spec.snapshots[0].name, "spin");
    EXPECT_EQ(spec.snapshots[0].style.colour, ColourMode::Spin);
    EXPECT_EQ(spec.snapshots[0].times, (std::vector<double>{0.0, 0.05, 0.1}));
    ASSERT_EQ(spec.figures.size(), 6u);
    EXPECT_EQ(spec.figures[0].name, "fig2");
    EXPECT_EQ(spec.figures[0].quantities,
              (std::vector<ParticleQuantity>{ParticleQuantity::Vz, ParticleQuantity::OmegaR}));
    EXPECT_TRUE(spec.figures[0].freeFallLine);
    EXPECT_EQ(spec.figures[1].quantities, std::vector<ParticleQuantity>{ParticleQuantity::Omega});
    EXPECT_EQ(spec.figures[2].quantities, std::vector<ParticleQuantity>{ParticleQuantity::Collisions});
    EXPECT_TRUE(spec.figures[2].logY);
    EXPECT_EQ(spec.figures[3].kind, FigureKind::Profile);
    EXPECT_EQ(spec.figures[3].profile, ProfileQuantity::KineticEnergy);
    EXPECT_EQ(spec.figures[3].times, (std::vector<double>{0.02, 0.04, 0.06}));
    EXPECT_EQ(spec.figures[4].profile, ProfileQuantity::Pressure);
    EXPECT_TRUE(spec.figures[4].logY);
    EXPECT_EQ(spec.figures[5].kind, FigureKind::CrackDiagram);
    EXPECT_EQ(parse(resolvedSceneToml(spec)), spec);
}

TEST_F(SceneParser, DocumentsEveryResolvedKey) {
    std::string doc = schemaDoc();
    write("start.csv", "x,z\n0.001,0.001\n");
    // Between them the two scenes write every key: diameters, lattice, start, a movie's end and
    // the [[movie]] / [[snapshots]] tables and a [[figure]] of each kind included.
    std::string resolved =
        resolvedSceneToml(parse("version = 1\n[particles]\ncount = 2\ndiameters = [1e-3, 1e-3]\n[lattice]\n"
                                "[[movie]]\nend = 0.1\n[[snapshots]]\ntimes = [0.0]\n"
                                "[[figure]]\nname = \"a\"\nkind = \"particle_series\"\n"
                                "particles = [1]\nquantities = [\"vz\"]\n"
                                "[[figure]]\nname = \"b\"\nkind = \"profile\"\ntimes = [0.0]\n"
                                "[[figure]]\nname = \"c\"\nkind = \"crack_diagram\"\n"
                                "[[trajectory]]\n")) +
        resolvedSceneToml(parse("version = 1\n[start]\nfile = \"start.csv\"\n"));
    std::istringstream lines(resolved);
    std::string line;
    int keys = 0;
    while (std::getline(lines, line)) {
        std::size_t equals = line.find(" = ");
        if (line.empty() || line[0] == '#' || line[0] == '[' || equals == std::string::npos) continue;
        std::string key = line.substr(0, equals);
        EXPECT_NE(doc.find("| `" + key + "` |"), std::string::npos) << key << " is not documented in docs/scene.md";
        ++keys;
    }
    // [[movie]] with end: 27 keys, [[snapshots]]: 21, [[figure]]: 13, 13 and 8 by kind, [[trajectory]]: 5
    EXPECT_GE(keys, 2 * 30 + 27 + 21 + 13 + 13 + 8 + 5);
}

// ---------------------------------------------------------------------------------------------
// Limits (scene/Limits.hpp): what a run would refuse or could not afford, refused at the key

TEST_F(SceneParser, TrajectoriesAreReadRoundTripAndRefuseWhatTheyCannotWrite) {
    const std::string text = std::string(kMinimal) +
                             "[run]\nduration = 0.1\n[[snapshots]]\ntimes = [0.0]\n"
                             "[[trajectory]]\nname = \"a\"\nformat = \"gsd\"\ninterval = 0.002\n"
                             "fields = [\"id\", \"position\", \"collisions\"]\nparticles = [5, 2]\n"
                             "[[trajectory]]\nname = \"b\"\nformat = \"vtp\"\ntimes = [0.05, 0.0]\n";
    const SceneSpec spec = parse(text);
    ASSERT_EQ(spec.trajectories.size(), 2u);
    EXPECT_EQ(spec.trajectories[0].format, TrajectoryFormat::Gsd);
    EXPECT_EQ(spec.trajectories[0].interval, 0.002);
    EXPECT_EQ(spec.trajectories[0].fields, (std::vector<TrajectoryField>{TrajectoryField::Position, TrajectoryField::Id,
                                                                         TrajectoryField::Collisions}));
    EXPECT_EQ(spec.trajectories[0].particles, (std::vector<int>{2, 5}));
    EXPECT_EQ(spec.trajectories[1].times, (std::vector<double>{0.0, 0.05}));
    EXPECT_EQ(spec.trajectories[1].fields.size(), 5u);  // the default: all but collisions
    EXPECT_EQ(parseSceneText(resolvedSceneToml(spec), scenePath()), spec);

    const std::string trajectory = std::string(kMinimal) + "[run]\nduration = 0.1\n[[trajectory]]\n";
    EXPECT_TRUE(oneProblem(problemsOf(trajectory + "interval = 0.01\ntimes = [0.0]\n"),
                           {":8: trajectory[0].interval: interval and times are both given"}));
    EXPECT_TRUE(oneProblem(problemsOf(trajectory + "fields = [\"collisions\"]\n"),
                           {"trajectory[0].fields: field \"collisions\" needs a [[movie]] or [[snapshots]]"}));
    EXPECT_TRUE(oneProblem(problemsOf(trajectory + "format = \"pdb\"\n"),
                           {":8: trajectory[0].format: unknown value \"pdb\"", "\"extxyz\", \"gsd\", \"vtp\""}));
    EXPECT_TRUE(oneProblem(problemsOf(trajectory + "fields = [\"spin\"]\n"), {"trajectory[0].fields[0]"}));
    EXPECT_TRUE(oneProblem(problemsOf(trajectory + "particles = [11]\n"), {"trajectory[0].particles[0]: value 11"}));
    EXPECT_TRUE(oneProblem(problemsOf(trajectory + "times = [0.2]\n"), {"trajectory[0].times[0]"}));
    EXPECT_TRUE(oneProblem(problemsOf(trajectory + "interval = 1e-8\n"),
                           {":8: trajectory[0].interval: value 1e-08 gives 1e+07 frames", "at most 1e+06 frames"}));
    EXPECT_TRUE(
        oneProblem(problemsOf(trajectory + "name = \"x\"\n[[figure]]\nname = \"x\"\nkind = \"crack_diagram\"\n"),
                   {"trajectory[0].name: name \"x\" is already used by figure[0]"}));
    // A shortened run drops the times beyond it, and a trajectory left without times.
    const SceneSpec shortened =
        parse(std::string(kMinimal) + "[run]\nduration = 0.1\n[[trajectory]]\nname = \"c\"\n"
                                      "times = [0.0, 0.08]\n[[trajectory]]\nname = \"d\"\ntimes = [0.09]\n",
              {{"run.duration", "0.05"}});
    ASSERT_EQ(shortened.trajectories.size(), 1u);
    EXPECT_EQ(shortened.trajectories[0].times, std::vector<double>{0.0});
}

TEST_F(SceneParser, DumpIntervalIsReadRoundTripsAndCountsWithTheDumpTimes) {
    const std::string text =
        std::string(kMinimal) + "[run]\nduration = 0.1\ndump_interval = 0.01\ndump_times = [0.005]\n";
    const SceneSpec spec = parse(text);
    ASSERT_TRUE(spec.run.dumpInterval.has_value());
    EXPECT_EQ(*spec.run.dumpInterval, 0.01);
    EXPECT_EQ(parseSceneText(resolvedSceneToml(spec), scenePath()), spec);
    EXPECT_FALSE(parse(kMinimal).run.dumpInterval.has_value());
    EXPECT_TRUE(oneProblem(problemsOf(std::string(kMinimal) + "[run]\ndump_interval = 0\n"),
                           {":6: run.dump_interval: value 0 is out of range (allowed: float in (0, inf)"}));
    // 0.1 / 1e-6 = 1e5 dumps > 1e4.
    EXPECT_TRUE(oneProblem(problemsOf(std::string(kMinimal) + "[run]\nduration = 0.1\ndump_interval = 1e-6\n"),
                           {":7: run.dump_interval: value 1e-06 gives 100000 dumps", "allowed: at most 10000 dumps"}));
}

TEST_F(SceneParser, CountsOfFramesAndSamplesAreBoundedNamingTheLimitAndTheKey) {
    auto problems = problemsOf(std::string(kMinimal) + "[run]\nduration = 0.1\nsample_interval = 1e-12\n"
                                                       "[[movie]]\nframe_interval = 1e-308\n");
    ASSERT_EQ(problems.size(), 2u);
    EXPECT_TRUE(contains(problems[0], {":7: run.sample_interval: value 1e-12 gives 1e+11 samples",
                                       "allowed: at most 1e+07 samples: 0 (none) or >= 1e-08 s"}));
    EXPECT_TRUE(contains(problems[1], {":9: movie[0].frame_interval: value 1e-308 gives 1e+307 frames",
                                       "allowed: at most 1e+07 frames"}));
    parse(std::string(kMinimal) + "[run]\nduration = 0.1\nsample_interval = 1e-8\n[[movie]]\nframe_interval = 2e-8\n");
}

TEST_F(SceneParser, OutputNamesOfTheRunsOwnFilesAreRefused) {
    for (const char* name : {"timeseries", "summary", "scene.resolved", "state_t0.01"}) {
        auto problems = problemsOf(std::string(kMinimal) + "[[snapshots]]\nname = \"" + name + "\"\ntimes = [0.0]\n");
        EXPECT_TRUE(oneProblem(
            problems, {":6: snapshots[0].name: name \"" + std::string(name) + "\" is taken by the run's own files"}));
    }
}

TEST_F(SceneParser, FigureHeightBelowWhatThePlotDrawsIsRefused) {
    const std::string figure = std::string(kMinimal) + "[[figure]]\nkind = \"crack_diagram\"\nheight = ";
    parse(figure + "200\n");
    EXPECT_TRUE(oneProblem(problemsOf(figure + "199\n"),
                           {"figure[0].height: value 199 is out of range (allowed: integer in [200, 7680])"}));
}

TEST_F(SceneParser, LatticeAboveTheTopWallNamesTheCountAndHowManyFit) {
    // Rows of 20 and 19 at 1.01 mm * sqrt(3)/2 = 0.875 mm: 22 rows (429 particles) reach
    // 0.505 + 21 * 0.875 + 0.5 = 19.4 mm < 20 mm.
    const std::string base = "version = 1\n[particles]\ncount = ";
    const std::string rest = "\n[lattice]\n[container]\nheight = 0.02\n";
    parse(base + "429" + rest);
    EXPECT_TRUE(oneProblem(problemsOf(base + "430" + rest),
                           {":3: particles.count: 430 particles fill 23 lattice rows (lattice.row = 20)",
                            "above the top wall at container.height = 0.02 m",
                            "allowed: count <= 429 (22 rows) for this height"}));
}

TEST_F(SceneParser, HugeBoxesPeriodsAndFallsAreRefusedBeforeTheGridOverflows) {
    EXPECT_TRUE(
        oneProblem(problemsOf(std::string(kMinimal) + "[container]\nwidth = 2147483647\n"),
                   {":6: container.width: the neighbour grid needs", "allowed: at most 6.71089e+07 (2^26) cells"}));
    EXPECT_TRUE(
        oneProblem(problemsOf(std::string(kMinimal) + "row = 2\n[container]\nperiodic_x = true\nwidth = 2.5e-3\n"),
                   {"container.width: the periodic axis is 2.5 cells", "allowed: >= 3 cells: 0.003 m"}));
    // 9.81 * 1e5^2 / 2 = 4.9e10 m: 4.9e13 diameters of fall.
    EXPECT_TRUE(oneProblem(problemsOf(std::string(kMinimal) + "[run]\nduration = 1e5\nsample_interval = 0\n"),
                           {":6: run.duration: value 100000 s: the pile falls", "allowed: a fall of at most 1e+09"}));
}

TEST_F(SceneParser, EnergiesBeyondTheBoundAreRefusedNamingTheKeyAndTheLimit) {
    EXPECT_TRUE(oneProblem(
        problemsOf(std::string(kMinimal) + "[gravity]\ng = [0.0, -1e300]\n[run]\nremove_bottom_at = \"never\"\n"),
        {":6: gravity.g: the potential energy m |g| h = ", "|g| = 1e+300 m/s^2",
         "allowed: at most 1e+30 J per particle"}));
    // m = 1e308 * pi d^3 / 6 overflows: both energies are infinite.
    auto problems = problemsOf("version = 1\n[particles]\ncount = 10\ndensity = 1e308\n[lattice]\n");
    ASSERT_EQ(problems.size(), 2u);
    EXPECT_TRUE(contains(problems[0], {"scene.toml:4: particles.density: ", "m v^2 = inf J"}));
    EXPECT_TRUE(contains(problems[1], {"scene.toml:4: particles.density: ", "m |g| h = inf J"}));
}

TEST_F(SceneParser, ProfileBinsAreBoundedLikeTheGrid) {
    EXPECT_TRUE(oneProblem(problemsOf(std::string(kMinimal) + "[relax]\nmode = \"steady\"\nbin_height = 5e-324\n"),
                           {":7: relax.bin_height: value 4.94066e-324 gives inf profile bins",
                            "allowed: at most 6.71089e+07 profile bins"}));
}

}  // namespace
}  // namespace grainreel::scene
