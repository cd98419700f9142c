// Regression tests of the application: runScene on small scenes (the paper's falling pile,
// reduced) and the grainreel command line. Every test works in its own temporary folder.

#include "common/TempDir.hpp"
#include "app/OutputFiles.hpp"
#include "app/run/Pictures.hpp"
#include "app/run/SceneRunner.hpp"
#include "render/ColorMap.hpp"
#include "render/Png.hpp"
#include "render/VideoEncoder.hpp"
#include "scene/SceneParser.hpp"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

namespace grainreel {
namespace {

namespace fs = std::filesystem;

constexpr double kG = 9.81;
constexpr double kDiameter = 1.0e-3;
constexpr double kDensity = 3900.0;
constexpr double kInertiaFactor = 0.4;
constexpr double kMeanSpeed = 0.05;
constexpr int kCount = 200;

/// Luding et al.'s Fig. 1(b) set-up (examples/paper/fig1b.toml) with 200 particles and short
/// times, so that a run takes milliseconds.
std::string pileScene(const std::string& dumpTimes = "[0.0, 0.01, 0.02]") {
    return R"(version = 1
name = "pile"
seed = 1

[particles]
count = 200
diameter = 1.0e-3
density = 3900.0
inertia_factor = 0.4

[lattice]
row = 20
gap = 0.01

[container]
width = 20.2e-3

[gravity]
g = [0.0, -9.81]

[material.particle]
restitution = 0.9
friction = 0.5
tangential_restitution = 0.2

[material.wall]
restitution = 0.9
friction = 0.5
tangential_restitution = 0.2

[relax]
mode = "fixed"
duration = 0.01
mean_speed = 0.05

[run]
duration = 0.02
remove_bottom_at = 0.0
tc = 1.0e-5
sample_interval = 1.0e-3
dump_times = )" +
           dumpTimes + "\n";
}

/// A start-file scene: the particles come from start.csv beside the scene.
constexpr const char* kStartScene = R"(version = 1
name = "fromfile"
[start]
file = "start.csv"
[relax]
duration = 0.001
[run]
duration = 0.002
sample_interval = 1.0e-3
)";

std::string readText(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// A CSV file of numbers with a header row.
struct Table {
    std::vector<std::string> header;
    std::vector<std::vector<double>> rows;
    int column(const std::string& name) const {
        const auto it = std::find(header.begin(), header.end(), name);
        return it == header.end() ? -1 : static_cast<int>(it - header.begin());
    }
    double at(std::size_t row, const std::string& name) const { return rows.at(row).at(column(name)); }
};

Table readTable(const fs::path& path) {
    Table table;
    std::istringstream in(readText(path));
    std::string line;
    const auto split = [](const std::string& text) {
        std::vector<std::string> cells;
        std::istringstream row(text);
        for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
        return cells;
    };
    if (std::getline(in, line)) table.header = split(line);
    while (std::getline(in, line)) {
        std::vector<double> row;
        for (const std::string& cell : split(line)) row.push_back(std::strtod(cell.c_str(), nullptr));
        EXPECT_EQ(row.size(), table.header.size()) << path << ": " << line;
        table.rows.push_back(std::move(row));
    }
    return table;
}

/// The horizontal resolution of a PNG's pHYs chunk in pixels per metre; 0 without one.
long pngPixelsPerMetre(const fs::path& path) {
    const std::string bytes = readText(path);
    const auto at = bytes.find("pHYs");
    if (at == std::string::npos || at + 13 > bytes.size() || bytes[at + 12] != 1) return 0;  // unit 1: metre
    long value = 0;
    for (int i = 4; i < 8; ++i) value = value * 256 + static_cast<unsigned char>(bytes[at + i]);
    return value;
}

double particleMass(double d) { return kDensity * std::numbers::pi * d * d * d / 6.0; }

/// Energies of a state dump (id,x,z,vx,vz,omega,d) with the scene's density and inertia factor.
struct DumpEnergies {
    double translational = 0.0, rotational = 0.0, potential = 0.0;
};
DumpEnergies energiesOf(const Table& dump) {
    DumpEnergies e;
    for (std::size_t k = 0; k < dump.rows.size(); ++k) {
        const double d = dump.at(k, "d"), m = particleMass(d);
        const double vx = dump.at(k, "vx"), vz = dump.at(k, "vz"), w = dump.at(k, "omega");
        e.translational += 0.5 * m * (vx * vx + vz * vz);
        e.rotational += 0.5 * kInertiaFactor * m * 0.25 * d * d * w * w;
        e.potential += m * kG * dump.at(k, "z");
    }
    return e;
}

/// Each test gets a fresh folder under the system temp folder, removed afterwards.
class RunScene : public ::testing::Test {
protected:
    fs::path scenePath() const { return m_dir / "pile.toml"; }

    scene::SceneSpec parse(const std::string& text, const std::vector<scene::Override>& overrides = {}) {
        return scene::parseSceneText(text, scenePath().string(), overrides);
    }

    /// Runs spec into dir/name as the application does (with the resolved scene).
    app::RunReport run(const scene::SceneSpec& spec, const std::string& name = "out") {
        app::RunOptions options;
        options.outputDir = m_dir / name;
        options.progress = app::ProgressStyle::Quiet;
        options.resolvedScene = scene::resolvedSceneToml(spec);
        return app::runScene(spec, options);
    }

    void write(const std::string& name, const std::string& text) { std::ofstream(m_dir / name) << text; }

    /// Names of the files in a folder (none if it does not exist).
    static std::set<std::string> filesIn(const fs::path& dir) {
        std::set<std::string> names;
        if (!fs::exists(dir)) return names;
        for (const auto& entry : fs::directory_iterator(dir)) names.insert(entry.path().filename().string());
        return names;
    }

    test::TempDir m_temp{"grainreel-app"};
    fs::path m_dir = m_temp.path();
};

/// The message of the exception `body` throws as E; fails the test if it throws nothing or else.
template <class E, class F>
std::string messageOf(F body) {
    try {
        body();
    } catch (const E& e) {
        return e.what();
    } catch (const std::exception& e) {
        ADD_FAILURE() << "threw another exception: " << e.what();
        return {};
    }
    ADD_FAILURE() << "threw nothing";
    return {};
}

}  // namespace

TEST_F(RunScene, WritesEveryRequestedOutputAndNoTemporaryFiles) {
    const app::RunReport report = run(parse(pileScene()));
    EXPECT_FALSE(report.stalled);
    EXPECT_EQ(report.outputDir, m_dir / "out");
    const std::set<std::string> expected{"scene.resolved.toml", "summary.json",    "timeseries.csv",
                                         "state_t0.csv",        "state_t0.01.csv", "state_t0.02.csv"};
    // Exactly these and the manifest: in particular no ".name.tmp-PID" left over from the
    // atomic write, and no lock file.
    std::set<std::string> onDisk = filesIn(m_dir / "out");
    EXPECT_EQ(onDisk.erase(app::OutputFiles::kManifestName), 1u);
    EXPECT_EQ(onDisk, expected);
    // The summary lists every output but itself; the manifest lists every one.
    std::set<std::string> listed{"summary.json"};
    for (const auto& name : report.summary["outputs"]) listed.insert(name.get<std::string>());
    EXPECT_EQ(listed, expected);
    const auto manifest = nlohmann::json::parse(readText(m_dir / "out" / app::OutputFiles::kManifestName));
    std::set<std::string> manifestListed;
    for (const auto& name : manifest["outputs"]) manifestListed.insert(name.get<std::string>());
    EXPECT_EQ(manifestListed, expected);
}

TEST_F(RunScene, RerunLeavesOnlyItsOwnOutputsAndNamesForeignFiles) {
    run(parse(pileScene()));
    write("out/notes.txt", "mine\n");
    ::testing::internal::CaptureStderr();
    run(parse(pileScene("[0.0]")));
    const std::string err = ::testing::internal::GetCapturedStderr();
    // The dumps at 0.01 and 0.02 s were the first run's only: they go.
    EXPECT_EQ(filesIn(m_dir / "out"),
              (std::set<std::string>{"scene.resolved.toml", "summary.json", "timeseries.csv", "state_t0.csv",
                                     "notes.txt", app::OutputFiles::kManifestName}));
    EXPECT_EQ(err, "grainreel: " + (m_dir / "out").string() +
                       ": 1 file not written by grainreel left in place: notes.txt\n");
}

TEST_F(RunScene, SummaryAgreesWithTimeSeriesAndStateDumps) {
    run(parse(pileScene()));
    const fs::path out = m_dir / "out";
    const auto summary = nlohmann::json::parse(readText(out / "summary.json"));
    EXPECT_EQ(summary["status"], "completed");
    EXPECT_EQ(summary["n_particles"], kCount);

    const Table series = readTable(out / "timeseries.csv");
    ASSERT_EQ(series.rows.size(), 21u);  // t = 0 and every 1 ms up to 20 ms
    const std::size_t last = series.rows.size() - 1;
    EXPECT_EQ(series.at(0, "t"), 0.0);
    EXPECT_EQ(series.at(last, "t"), summary["sim_time"].get<double>());
    EXPECT_EQ(series.at(last, "collisions"), summary["collisions"].get<double>());
    EXPECT_EQ(series.at(last, "wall_collisions"), summary["wall_collisions"].get<double>());
    // Both print every double so that it reads back exactly.
    EXPECT_EQ(series.at(last, "e_trans"), summary["e_trans"].get<double>());
    EXPECT_EQ(series.at(last, "e_rot"), summary["e_rot"].get<double>());
    EXPECT_EQ(series.at(last, "e_pot"), summary["e_pot"].get<double>());
    EXPECT_EQ(series.at(0, "e_trans"), summary["e_trans_initial"].get<double>());
    EXPECT_EQ(series.at(0, "e_rot"), summary["e_rot_initial"].get<double>());
    EXPECT_EQ(series.at(0, "e_pot"), summary["e_pot_initial"].get<double>());
    EXPECT_GT(summary["collisions"].get<double>(), 0.0);

    // The dumps: one row per particle, ids 1..N in order, energies those of the summary.
    for (const char* name : {"state_t0.csv", "state_t0.01.csv", "state_t0.02.csv"}) {
        const Table dump = readTable(out / name);
        EXPECT_EQ(dump.header, (std::vector<std::string>{"id", "x", "z", "vx", "vz", "omega", "d"})) << name;
        ASSERT_EQ(dump.rows.size(), static_cast<std::size_t>(kCount)) << name;
        for (int k = 0; k < kCount; ++k) EXPECT_EQ(dump.at(k, "id"), k + 1) << name;
    }
    const auto near = [](double a, double b) { return std::abs(a - b) <= 1e-12 * std::max(std::abs(a), std::abs(b)); };
    const DumpEnergies start = energiesOf(readTable(out / "state_t0.csv"));
    EXPECT_PRED2(near, start.translational, summary["e_trans_initial"].get<double>());
    EXPECT_PRED2(near, start.potential, summary["e_pot_initial"].get<double>());
    const DumpEnergies end = energiesOf(readTable(out / "state_t0.02.csv"));
    EXPECT_PRED2(near, end.translational, summary["e_trans"].get<double>());
    EXPECT_PRED2(near, end.rotational, summary["e_rot"].get<double>());
    EXPECT_PRED2(near, end.potential, summary["e_pot"].get<double>());
}

TEST_F(RunScene, ResolvedSceneParsesBackToTheSameScene) {
    // Overrides make the scene differ from the text; the resolved file must carry them.
    const scene::SceneSpec spec =
        parse(pileScene(), {{"seed", "7"}, {"material.wall_left.friction", "0.3"}, {"run.tc", "2.0e-5"}});
    run(spec);
    const std::string resolved = readText(m_dir / "out" / "scene.resolved.toml");
    EXPECT_EQ(resolved, scene::resolvedSceneToml(spec));
    EXPECT_EQ(scene::parseSceneText(resolved, spec.sourcePath), spec);
}

TEST_F(RunScene, AutoTcIsAFixedFractionOfTheCharacteristicTime) {
    // "auto" scales with d / v, v = max(v_mean, sqrt(g d)); the summary reports the value used,
    // and the resolved scene keeps "auto", so it reproduces the run at another scale too.
    const scene::SceneSpec spec = parse(pileScene(), {{"run.tc", "auto"}});
    run(spec, "auto");
    const auto summary = nlohmann::json::parse(readText(m_dir / "auto" / "summary.json"));
    const double expected =
        scene::kAutoTcPerCharacteristicTime * kDiameter / std::max(kMeanSpeed, std::sqrt(kG * kDiameter));
    EXPECT_DOUBLE_EQ(summary["tc"].get<double>(), expected);
    EXPECT_NE(readText(m_dir / "auto" / "scene.resolved.toml").find("tc = \"auto\""), std::string::npos);
    run(parse(pileScene(), {{"run.tc", "3e-6"}}), "fixed");
    EXPECT_EQ(nlohmann::json::parse(readText(m_dir / "fixed" / "summary.json"))["tc"].get<double>(), 3e-6);
}

TEST_F(RunScene, SameSceneAndSeedGiveByteIdenticalOutputs) {
    const scene::SceneSpec spec = parse(pileScene());
    run(spec, "a");
    run(spec, "b");
    for (const char* name : {"timeseries.csv", "state_t0.csv", "state_t0.01.csv", "state_t0.02.csv"}) {
        const std::string a = readText(m_dir / "a" / name);
        EXPECT_FALSE(a.empty()) << name;
        EXPECT_TRUE(a == readText(m_dir / "b" / name)) << name << " differs between two identical runs";
    }
}

TEST_F(RunScene, DifferentSeedGivesDifferentOutputs) {
    run(parse(pileScene()), "a");
    run(parse(pileScene(), {{"seed", "2"}}), "b");
    for (const char* name : {"timeseries.csv", "state_t0.csv", "state_t0.01.csv", "state_t0.02.csv"})
        EXPECT_FALSE(readText(m_dir / "a" / name) == readText(m_dir / "b" / name)) << name;
}

TEST_F(RunScene, FallingPileNeverGainsEnergy) {
    // After t = 0 the walls are still and every contact is dissipative or elastic (Luding et al.,
    // Eq. 1-3; the TC model only makes contacts elastic), and flights conserve kinetic + potential
    // energy: the total may only fall.
    run(parse(pileScene()));
    const Table series = readTable(m_dir / "out" / "timeseries.csv");
    double scale = 0.0;
    for (std::size_t k = 0; k < series.rows.size(); ++k)
        scale = std::max(scale, series.at(k, "e_trans") + series.at(k, "e_rot") + std::abs(series.at(k, "e_pot")));
    const auto total = [&](std::size_t k) {
        return series.at(k, "e_trans") + series.at(k, "e_rot") + series.at(k, "e_pot");
    };
    for (std::size_t k = 1; k < series.rows.size(); ++k)
        EXPECT_LE(total(k), total(k - 1) + 1e-12 * scale) << "at t = " << series.at(k, "t");
    EXPECT_LT(total(series.rows.size() - 1), total(0));  // and it does dissipate
}

TEST_F(RunScene, PileFallsNoFasterThanFreeFallFromItsStartSpeeds) {
    // The bottom goes at t = 0. Pushed by the pile's weight, the bottom layer may outrun free fall
    // from rest, but not by more than a speed far above the thermal one: the lowest centre obeys
    // z_min(t) >= z_min(0) - v_max t - g t^2 / 2 with v_max = 10 x relax.mean_speed. The centre of
    // mass obeys the sharper z_cm(t) >= z_cm(0) + v_cm(0) t - g t^2 / 2 (the side walls' friction
    // only holds the pile back), and it does fall.
    run(parse(pileScene()));
    const Table start = readTable(m_dir / "out" / "state_t0.csv");
    const double vMax = 10.0 * kMeanSpeed;
    const auto lowest = [](const Table& dump) {
        double z = INFINITY;
        for (std::size_t k = 0; k < dump.rows.size(); ++k) z = std::min(z, dump.at(k, "z"));
        return z;
    };
    const auto centre = [](const Table& dump, const char* column) {  // equal masses
        double sum = 0.0;
        for (std::size_t k = 0; k < dump.rows.size(); ++k) sum += dump.at(k, column);
        return sum / dump.rows.size();
    };
    for (std::size_t k = 0; k < start.rows.size(); ++k)
        ASSERT_LE(std::hypot(start.at(k, "vx"), start.at(k, "vz")), vMax);  // the bound's premise
    const double zMin0 = lowest(start), zCm0 = centre(start, "z"), vCm0 = centre(start, "vz");
    for (double t : {0.01, 0.02}) {
        char name[32];
        std::snprintf(name, sizeof name, "state_t%g.csv", t);
        const Table dump = readTable(m_dir / "out" / name);
        const double fall = 0.5 * kG * t * t;
        EXPECT_GE(lowest(dump), zMin0 - vMax * t - fall - 1e-9) << "t = " << t;
        EXPECT_GE(centre(dump, "z"), zCm0 + vCm0 * t - fall - 1e-9) << "t = " << t;
        EXPECT_LT(centre(dump, "z"), zCm0 - 0.5 * fall) << "t = " << t << ": the pile did not fall";
    }
}

TEST_F(RunScene, VerticalMomentumChangesOnlyByWeightAndSideWallFriction) {
    // Newton for the whole pile once the bottom has gone: dP_z = -M g dt + the side walls'
    // vertical impulse, which the series records as -(wall_*_tangential) per interval. Friction
    // opposes the fall, so P_z(t) >= P_z(0) - M g t.
    run(parse(pileScene()));
    const Table series = readTable(m_dir / "out" / "timeseries.csv");
    ASSERT_EQ(series.column("wall_bottom_normal"), -1);  // removed at t = 0, before the first row
    ASSERT_GE(series.column("wall_left_tangential"), 0);
    ASSERT_GE(series.column("wall_right_tangential"), 0);
    const double mass = kCount * particleMass(kDiameter);
    const double pz0 = series.at(0, "momentum_z");
    for (std::size_t k = 1; k < series.rows.size(); ++k) {
        const double t = series.at(k, "t"), dt = t - series.at(k - 1, "t");
        const double walls = -(series.at(k, "wall_left_tangential") + series.at(k, "wall_right_tangential"));
        const double dp = series.at(k, "momentum_z") - series.at(k - 1, "momentum_z");
        EXPECT_NEAR(dp, -mass * kG * dt + walls, 1e-11 * mass * kG * dt) << "interval ending at t = " << t;
        EXPECT_GE(series.at(k, "momentum_z") - pz0, -mass * kG * t * (1.0 + 1e-9)) << "t = " << t;
    }
}

TEST_F(RunScene, OverlappingStartFileIsRejectedNamingBothParticlesAndWritesNothing) {
    // #1 is clear of the others; #2 and #3 are 0.5 d apart.
    write("start.csv", "x,z\n0.002,0.001\n0.010,0.001\n0.0105,0.001\n");
    const scene::SceneSpec spec = scene::parseSceneText(kStartScene, (m_dir / "scene.toml").string());
    const std::string message = messageOf<scene::SceneError>([&] { run(spec); });
    EXPECT_NE(message.find(spec.start->file + ":4: particle #3 overlaps particle #2 (" + spec.start->file + ":3)"),
              std::string::npos)
        << message;
    EXPECT_EQ(message.find("#1"), std::string::npos) << message;
    EXPECT_TRUE(filesIn(m_dir / "out").empty());
}

TEST_F(RunScene, MalformedNumberInStartFileNamesFileAndLine) {
    write("start.csv", "x,z\n0.002,0.001\n0.010,1.0e-3x\n");
    const scene::SceneSpec spec = scene::parseSceneText(kStartScene, (m_dir / "scene.toml").string());
    const std::string message = messageOf<std::runtime_error>([&] { run(spec); });
    EXPECT_NE(message.find(spec.start->file + ":3:"), std::string::npos) << message;
    EXPECT_NE(message.find("1.0e-3x"), std::string::npos) << message;
    EXPECT_TRUE(filesIn(m_dir / "out").empty());
}

TEST_F(RunScene, UnwritableOutputFolderIsReportedWithItsPath) {
    write("plain-file", "not a folder\n");
    app::RunOptions options;
    options.outputDir = m_dir / "plain-file" / "out";
    const scene::SceneSpec spec = parse(pileScene());
    const std::string message = messageOf<std::runtime_error>([&] { app::runScene(spec, options); });
    EXPECT_NE(message.find(options.outputDir.string()), std::string::npos) << message;
}

TEST_F(RunScene, RelaxationThatNeverSettlesLeavesNoFiles) {
    // The error comes after the output folder was opened: the temporary files must go.
    const scene::SceneSpec spec = parse(
        pileScene(), {{"relax.mode", "\"steady\""}, {"relax.tolerance", "1e-12"}, {"relax.max_duration", "0.02"}});
    const std::string message = messageOf<std::runtime_error>([&] { run(spec); });
    EXPECT_NE(message.find("relax.max_duration"), std::string::npos) << message;
    EXPECT_TRUE(filesIn(m_dir / "out").empty());
}

// With run.duration = 0.009 and sample_interval = 0.001, 9 * 0.001 = 0.009000000000000001 lies
// past the end: the last sample must still be taken, at the end.
TEST_F(RunScene, TimeSeriesEndsAtRunDurationWhateverTheRounding) {
    run(parse(pileScene("[]"), {{"run.duration", "0.009"}}));
    const auto summary = nlohmann::json::parse(readText(m_dir / "out" / "summary.json"));
    const Table series = readTable(m_dir / "out" / "timeseries.csv");
    ASSERT_EQ(series.rows.size(), 10u);
    EXPECT_EQ(series.at(9, "t"), summary["sim_time"].get<double>());
    EXPECT_EQ(series.at(9, "collisions"), summary["collisions"].get<double>());
}

// Dump times that differ only beyond 9 significant digits must still get a file each (or an
// error that leaves nothing behind).
TEST_F(RunScene, DumpTimesThatPrintAlikeGiveOneFileEachOrAnErrorThatWritesNothing) {
    const scene::SceneSpec spec = parse(pileScene("[0.01, 0.0100000000001]"));
    try {
        run(spec);
    } catch (const std::exception& e) {
        EXPECT_TRUE(filesIn(m_dir / "out").empty()) << "failed (" << e.what() << ") but left files behind";
        return;
    }
    const std::set<std::string> files = filesIn(m_dir / "out");
    EXPECT_EQ(std::count_if(files.begin(), files.end(), [](const std::string& f) { return f.starts_with("state_t"); }),
              2);
}

// ---------------------------------------------------------------------------------------------
// The command line, run as a separate process.

namespace {

struct Outcome {
    int status = -1;
    std::string out, err;
};

class Cli : public RunScene {
protected:
    /// Runs `grainreel ARGS` in the test's folder, capturing stdout and stderr.
    Outcome grainreel(const std::string& args) {
        const std::string command =
            "cd '" + m_dir.string() + "' && '" + GRAINREEL_BINARY + "' " + args + " >stdout.txt 2>stderr.txt";
        const int raw = std::system(command.c_str());
        Outcome o;
        o.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
        o.out = readText(m_dir / "stdout.txt");
        o.err = readText(m_dir / "stderr.txt");
        return o;
    }
};

}  // namespace

TEST_F(Cli, CheckAcceptsThePaperScene) {
    const Outcome o = grainreel("check '" GRAINREEL_SOURCE_DIR "/examples/paper/fig1b.toml'");
    EXPECT_EQ(o.status, 0) << o.err;
    EXPECT_NE(o.out.find("fig1b"), std::string::npos) << o.out;
}

TEST_F(Cli, QuietRunPrintsNothingAndAppliesOverrides) {
    write("pile.toml", pileScene("[0.0]"));
    const Outcome o = grainreel("run pile.toml -o result --set run.duration=0.005 --set relax.duration=0.001 --quiet");
    EXPECT_EQ(o.status, 0) << o.err;
    EXPECT_EQ(o.out, "");
    EXPECT_EQ(o.err, "");
    const auto summary = nlohmann::json::parse(readText(m_dir / "result" / "summary.json"));
    EXPECT_EQ(summary["sim_time"].get<double>(), 0.005);
    EXPECT_EQ(summary["relax_duration"].get<double>(), 0.001);
    EXPECT_TRUE(fs::exists(m_dir / "result" / "state_t0.csv"));
}

TEST_F(Cli, RunIntoAFolderInUseIsRefusedNamingTheOtherRun) {
    write("pile.toml", pileScene("[0.0]"));
    const app::OutputFiles other(m_dir / "result");  // a run under way, in this process
    const Outcome o = grainreel("run pile.toml -o result --quiet");
    EXPECT_EQ(o.status, 1);
    EXPECT_NE(o.err.find("result is in use by grainreel run (pid " + std::to_string(::getpid()) +
                         "); wait for it or choose another -o"),
              std::string::npos)
        << o.err;
}

TEST_F(Cli, SceneWithTwoBadKeysExitsOneNamingBothWithFileAndLine) {
    write("bad.toml", "version = 1\n[particles]\ncount = 200\ncolour = \"red\"\n[lattice]\n[run]\nduraton = 0.1\n");
    const Outcome o = grainreel("run bad.toml -o result --quiet");
    EXPECT_EQ(o.status, 1);
    EXPECT_NE(o.err.find("bad.toml:4: particles.colour"), std::string::npos) << o.err;
    EXPECT_NE(o.err.find("bad.toml:7: run.duraton"), std::string::npos) << o.err;
    EXPECT_FALSE(fs::exists(m_dir / "result"));
}

TEST_F(Cli, RunHelpExitsZeroAndDescribesSet) {
    const Outcome o = grainreel("run --help");
    EXPECT_EQ(o.status, 0) << o.err;
    EXPECT_NE(o.out.find("--set"), std::string::npos) << o.out;
}

TEST_F(Cli, TopLevelHelpExitsZeroAndListsSubcommands) {
    const Outcome o = grainreel("--help");
    EXPECT_EQ(o.status, 0) << o.err;
    for (const char* word : {"run", "check", "bench"}) EXPECT_NE(o.out.find(word), std::string::npos) << word;
}

// The bench's drop from the smallest to the largest gas: one figure per round, in turns.
TEST_F(Cli, BenchPrintsTheDropWithOneFigurePerRound) {
    const std::string small = "bench --scene '' --sizes 400,100 --collisions 1 --min-collisions 2e4";
    const Outcome o = grainreel(small + " --drop-rounds 3");
    ASSERT_EQ(o.status, 0) << o.err;
    const std::size_t at = o.out.find("drop (ladder) from N = 100 to N = 400, 3 rounds in turns: ");
    ASSERT_NE(at, std::string::npos) << o.out;
    std::istringstream rounds(o.out.substr(o.out.find("by round:", at) + 9));
    double drop = 0.0;
    int count = 0;
    while (rounds >> drop) {
        EXPECT_GT(drop, 0.0);
        ++count;
    }
    EXPECT_EQ(count, 3) << o.out;
    EXPECT_EQ(grainreel(small + " --drop-rounds 0").out.find("drop ("), std::string::npos);
}

// A user who reads only `grainreel --help` learns about --set.
TEST_F(Cli, TopLevelHelpMentionsSet) {
    const Outcome o = grainreel("--help");
    EXPECT_EQ(o.status, 0) << o.err;
    EXPECT_NE(o.out.find("--set"), std::string::npos) << o.out;
}

// ---------------------------------------------------------------------------------------------
// Pictures of a run, and `grainreel compare`.

namespace {

const char* kPictures = R"(
[[movie]]
name = "crack"
colour = "collisions"
frame_interval = 0.002
width = 121
height = 241
png_frames = true

[[snapshots]]
name = "strip"
colour = "dv"
times = [0.01, 0.02]
panel_width = 64
height = 160
key = false
)";

/// K(z) at two times, pp(z) log-lin at one, and the crack diagram.
const char* kProfileFigures = R"(
[[figure]]
name = "energy"
kind = "profile"
quantity = "kinetic_energy"
times = [0.01, 0.02]

[[figure]]
name = "pressure"
kind = "profile"
quantity = "pressure"
times = [0.02]
integration_time = 0.005
log_y = true

[[figure]]
name = "cracks"
kind = "crack_diagram"
)";

}  // namespace

TEST_F(RunScene, MovieAndSnapshotStripAreWrittenWithTheRequestedFrames) {
    const scene::SceneSpec spec = parse(pileScene("[]") + kPictures);
    const app::RunReport report = run(spec);
    const std::filesystem::path out = m_dir / "out";
    // 0.02 s at 2 ms a frame, both ends included: 11 frames; odd sizes padded to even.
    const render::VideoInfo info = render::probeVideo((out / "crack.mp4").string());
    EXPECT_EQ(info.frames, 11);
    EXPECT_EQ(info.width, 122);
    EXPECT_EQ(info.height, 242);
    long pngFrames = 0;
    for (const auto& entry : std::filesystem::directory_iterator(out / "crack_frames"))
        pngFrames += entry.is_regular_file();
    EXPECT_EQ(pngFrames, 11);
    const render::Image strip = render::readPng((out / "strip.png").string());
    EXPECT_EQ(strip.width, 128);  // two panels of 64
    EXPECT_EQ(strip.height, 160);
    EXPECT_EQ(report.summary["frames_rendered"].get<long>(), 12);
    for (const auto& entry : std::filesystem::directory_iterator(out))
        if (entry.path().filename() != app::OutputFiles::kManifestName) {
            EXPECT_NE(entry.path().filename().string()[0], '.') << "temporary left: " << entry.path();
        }
}

TEST_F(RunScene, PicturesDoNotChangeThePhysics) {
    // Observers and picture captures only read the engine: the run is bit-identical with them.
    const app::RunReport plain = run(parse(pileScene("[0.02]")));
    const std::string withoutPictures = readText(m_dir / "out" / "state_t0.02.csv");
    std::filesystem::remove_all(m_dir / "out");
    run(parse(pileScene("[0.02]") + kPictures));
    EXPECT_EQ(readText(m_dir / "out" / "state_t0.02.csv"), withoutPictures);
}

TEST_F(RunScene, MovieScaleOverTheRunIsTheLargestSpeedOfItsFramesAndTheSameInEveryFrame) {
    // A dump at every frame time (the same k x 0.002 s), a view that holds every particle.
    const scene::SceneSpec spec = parse(pileScene("[0.0]") + "dump_interval = 0.002\n" + R"(
[[movie]]
name = "fall"
colour = "speed"
scale = "run"
key = true
frame_interval = 0.002
view = [-0.002, -0.01, 0.0222, 0.02]
width = 241
height = 481
png_frames = true
)");
    const app::RunReport report = run(spec);
    const fs::path out = m_dir / "out";

    // The largest |v| over the frames' instants, and where it is.
    double fastest = 0.0, fastestX = 0.0, fastestZ = 0.0;
    long fastestFrame = -1;
    for (const auto& entry : fs::directory_iterator(out)) {
        const std::string name = entry.path().filename().string();
        if (!name.starts_with("state_t")) continue;
        const double t = std::strtod(name.c_str() + 7, nullptr);
        const Table dump = readTable(entry.path());
        for (std::size_t k = 0; k < dump.rows.size(); ++k) {
            const double speed = std::hypot(dump.at(k, "vx"), dump.at(k, "vz"));
            if (speed > fastest) {
                fastest = speed;
                fastestX = dump.at(k, "x");
                fastestZ = dump.at(k, "z");
                fastestFrame = std::lround(t / 0.002);
            }
        }
    }
    ASSERT_GE(fastestFrame, 0);
    const auto& range = report.summary["movies"]["fall"]["colour_scale"];
    EXPECT_EQ(range[0].get<double>(), 0.0);
    EXPECT_NEAR(range[1].get<double>(), fastest, 1e-12 * fastest);
    EXPECT_GT(std::abs(range[1].get<double>() - kG * 0.02), 0.01) << "not the automatic free-fall bound";

    // Every frame shows the same key; the fastest particle is drawn in the map's top colour.
    const auto frame = [&](long k) {
        char name[32];
        std::snprintf(name, sizeof name, "%06ld.png", k);
        return render::readPng((out / "fall_frames" / name).string());
    };
    const render::Image first = frame(0);
    const int keyWidth = app::keyWidthPixels(481.0 / 1080.0);
    for (long k = 1; k <= 10; ++k) {
        const render::Image image = frame(k);
        ASSERT_EQ(image.width, first.width);
        bool same = true;
        for (int y = 0; y < image.height; ++y)
            for (int x = image.width - keyWidth; x < image.width; ++x) same = same && image.at(x, y) == first.at(x, y);
        EXPECT_TRUE(same) << "the key of frame " << k << " differs from frame 0's";
    }
    const render::Frame layout = app::movieLayout(spec.movies[0], render::Rect{-0.002, -0.01, 0.0222, 0.02});
    const render::Point centre = render::pixelFromWorld(layout).apply({fastestX, fastestZ});
    const render::Rgba drawn = frame(fastestFrame).at(int(centre.x), int(centre.y));
    const render::Rgba top = render::ColorMap::viridis().at(1.0);
    EXPECT_LE(std::abs(drawn.r - top.r) + std::abs(drawn.g - top.g) + std::abs(drawn.b - top.b), 6)
        << "the fastest particle's centre is (" << int(drawn.r) << ", " << int(drawn.g) << ", " << int(drawn.b) << ")";
}

TEST_F(RunScene, FiguresWriteTheirPlottedNumbersSvgAndPng) {
    const std::string figures = R"(
[[figure]]
name = "series"
kind = "particle_series"
particles = [150, 151]
quantities = ["vz", "omega_r", "collisions"]
sample_interval = 0.002
free_fall_line = true
)" + std::string(kProfileFigures);
    const app::RunReport report = run(parse(pileScene("[0.01, 0.02]") + figures));
    const std::filesystem::path out = m_dir / "out";
    for (const char* name : {"series", "energy", "pressure", "cracks"})
        for (const char* ext : {".csv", ".svg", ".png"})
            EXPECT_TRUE(std::filesystem::exists(out / (std::string(name) + ext))) << name << ext;

    // The series CSV: t = 0, 0.002, ..., 0.02 and one column per particle and quantity.
    const Table series = readTable(out / "series.csv");
    ASSERT_EQ(series.rows.size(), 11u);
    EXPECT_EQ(series.at(10, "t"), 0.02);
    // Its values are the engine's: the dump at t = 0.02 holds the same vz and omega.
    const Table dump = readTable(out / "state_t0.02.csv");
    EXPECT_EQ(series.at(10, "p150_vz"), dump.at(149, "vz"));
    EXPECT_EQ(series.at(10, "p151_omega_r"), -0.5 * dump.at(150, "d") * dump.at(150, "omega"));

    // K(z): every particle of the dump at t = 0.02 is in exactly one layer.
    const Table energy = readTable(out / "energy.csv");
    double counted = 0.0;
    for (std::size_t r = 0; r < energy.rows.size(); ++r)
        if (energy.at(r, "t") == 0.02) counted += energy.at(r, "count");
    EXPECT_EQ(counted, 200.0);

    const std::string svg = readText(out / "series.svg");
    EXPECT_EQ(svg.rfind("<?xml", 0) == 0 || svg.find("<svg") != std::string::npos, true);
    EXPECT_NE(svg.find("</svg>"), std::string::npos);
    // By default a one-column print figure: 3.4 x 2.6 in at 300 dpi, in every output.
    const render::Image png = render::readPng((out / "series.png").string());
    EXPECT_EQ(png.width, 1020);
    EXPECT_EQ(png.height, 780);
    EXPECT_EQ(pngPixelsPerMetre(out / "series.png"), 11811);  // 300 / 0.0254
    EXPECT_NE(svg.find("width=\"3.4in\" height=\"2.6in\""), std::string::npos);
}

TEST_F(RunScene, FigureSizedInPixelsIsAtCssResolution) {
    const app::RunReport report = run(parse(pileScene("[]") + R"(
[[figure]]
name = "cracks"
kind = "crack_diagram"
width = 640
height = 480
)"));
    const fs::path out = m_dir / "out";
    const render::Image png = render::readPng((out / "cracks.png").string());
    EXPECT_EQ(png.width, 640);
    EXPECT_EQ(png.height, 480);
    EXPECT_EQ(pngPixelsPerMetre(out / "cracks.png"), 3780);  // 96 / 0.0254
    EXPECT_NE(readText(out / "cracks.svg").find("width=\"6.6667in\" height=\"5in\""), std::string::npos);
    EXPECT_EQ(pngPixelsPerMetre(out / "cracks_bottleneck.png"), 3780);
}

// The scene's speed twice: the engine alone, and with the scene's figures (their observers are
// part of what a run costs), each run to its end.
TEST_F(Cli, BenchTimesTheSceneAloneAndWithItsFigures) {
    write("pile.toml", pileScene("[]") + kProfileFigures);
    const Outcome o =
        grainreel("bench --scene pile.toml --sizes 100 --collisions 1 --min-collisions 1e3 --drop-rounds 0");
    ASSERT_EQ(o.status, 0) << o.err;
    const std::size_t alone = o.out.find("scene pile.toml");
    ASSERT_NE(alone, std::string::npos) << o.out;
    EXPECT_NE(o.out.find("run 0.02 s simulated, engine alone: ", alone), std::string::npos) << o.out;
    EXPECT_NE(o.out.find("run 0.02 s simulated, with its figures: ", alone), std::string::npos) << o.out;
}

TEST_F(Cli, TradeoffTablesCostAndErrorOfEachSetting) {
    write("pile.toml", pileScene("[]") + kProfileFigures);
    const Outcome o = grainreel("tradeoff pile.toml --vary run.tc=0,1e-5 --seeds 1,2 -o trade");
    ASSERT_EQ(o.status, 0) << o.err;
    const Table table = readTable(m_dir / "trade" / "tradeoff.csv");
    ASSERT_EQ(table.rows.size(), 2u);
    EXPECT_EQ(table.at(0, "runs"), 2.0);
    EXPECT_EQ(table.at(0, "err_z_cm"), 0.0);     // the reference against itself
    EXPECT_GT(table.at(0, "spread_z_cm"), 0.0);  // two seeds differ
    EXPECT_GT(table.at(1, "wall_seconds"), 0.0);
    EXPECT_GT(table.at(1, "peak_mib"), 1.0);
    EXPECT_EQ(table.at(0, "err_z_bottom"), 0.0);
    EXPECT_GT(table.at(0, "spread_z_bottom"), 0.0);
    // The profiles of the scene's figures: compared over their common layers, seeds differ.
    for (const char* fig : {"energy", "pressure"}) {
        EXPECT_EQ(table.at(0, std::string("err_") + fig), 0.0) << fig;
        EXPECT_GT(table.at(0, std::string("spread_") + fig), 0.0) << fig;
        EXPECT_GT(table.at(1, std::string("bins_") + fig), 2.0) << fig;
        EXPECT_GT(table.at(1, std::string("err_") + fig), 0.0) << fig;
    }
    EXPECT_GE(table.column("crack_height"), 0);
    EXPECT_GE(table.column("err_cracks"), 0);
    EXPECT_TRUE(std::filesystem::exists(m_dir / "trade" / "pareto.png"));
    EXPECT_TRUE(std::filesystem::exists(m_dir / "trade" / "tradeoff.md"));
    // The same study as a Slurm array runs it, one task at a time, then gathered: the same errors
    // (the costs are the processes' own).
    for (int task = 0; task < 4; ++task) {
        const Outcome one =
            grainreel("tradeoff pile.toml --vary run.tc=0,1e-5 --seeds 1,2 -o tasks --task " + std::to_string(task));
        ASSERT_EQ(one.status, 0) << one.err;
    }
    EXPECT_FALSE(std::filesystem::exists(m_dir / "tasks" / "tradeoff.csv"));
    const Outcome gathered = grainreel("tradeoff pile.toml --vary run.tc=0,1e-5 --seeds 1,2 -o tasks --gather");
    ASSERT_EQ(gathered.status, 0) << gathered.err;
    const Table tasks = readTable(m_dir / "tasks" / "tradeoff.csv");
    ASSERT_EQ(tasks.rows.size(), 2u);
    for (const char* column : {"runs", "events", "collisions", "err_z_cm", "spread_z_cm", "err_energy", "err_pressure",
                               "dissipated", "cracks"})
        for (std::size_t r = 0; r < 2; ++r) EXPECT_EQ(tasks.at(r, column), table.at(r, column)) << column << " " << r;
    const Outcome beyond = grainreel("tradeoff pile.toml --vary run.tc=0,1e-5 --seeds 1,2 -o tasks --task 4");
    EXPECT_EQ(beyond.status, 1);
    EXPECT_NE(beyond.err.find("--task 4: the study has runs 0..3"), std::string::npos) << beyond.err;
    // A setting that is not a valid scene is refused before anything runs.
    const Outcome bad = grainreel("tradeoff pile.toml --vary material.particle.restitution=0.5,2 -o bad");
    EXPECT_EQ(bad.status, 1);
    EXPECT_NE(bad.err.find("restitution"), std::string::npos) << bad.err;
}

TEST_F(Cli, TradeoffOverAPictureKnobComparesFramesExactly) {
    // The movie of kPictures, without PNG frames and with its key (frames wider than
    // movie.width), at crf 0 (reference), 20 and 45; one seed is enough, since pictures never
    // change the physics.
    std::string scene = pileScene("[]") + kPictures;
    scene.replace(scene.find("png_frames = true"), 17, "png_frames = false\nkey = true");
    write("pile.toml", scene);
    const Outcome o = grainreel("tradeoff pile.toml --vary movie.crf=0,20,45 --seeds 1 -o crf");
    ASSERT_EQ(o.status, 0) << o.err;
    const Table table = readTable(m_dir / "crf" / "tradeoff.csv");
    ASSERT_EQ(table.rows.size(), 3u);  // one movie; the strip is left out for a movie knob
    for (std::size_t r = 0; r < 3; ++r) {
        EXPECT_EQ(table.at(r, "frames"), 11.0);
        EXPECT_EQ(table.at(r, "err_z_cm"), 0.0);  // the physics is bit-identical
        EXPECT_GT(table.at(r, "cpu_seconds"), 0.0);
    }
    // Against the lossless PNG frames: crf 0 is near-exact, and quality and size fall with crf.
    EXPECT_GT(table.at(0, "psnr_db"), 45.0);
    EXPECT_GT(table.at(0, "psnr_db"), table.at(1, "psnr_db"));
    EXPECT_GT(table.at(1, "psnr_db"), table.at(2, "psnr_db"));
    EXPECT_GE(table.at(1, "psnr_db"), table.at(1, "worst_frame_psnr_db"));
    EXPECT_GT(table.at(0, "picture_mib"), table.at(1, "picture_mib"));
    EXPECT_GT(table.at(1, "picture_mib"), table.at(2, "picture_mib"));
    EXPECT_TRUE(std::filesystem::exists(m_dir / "crf" / "pareto.png"));

    // A lossless knob: PNG levels of the strip differ in size only.
    const Outcome png = grainreel("tradeoff pile.toml --vary snapshots.png_compression=0,9 --seeds 1 -o png");
    ASSERT_EQ(png.status, 0) << png.err;
    const Table strips = readTable(m_dir / "png" / "tradeoff.csv");
    ASSERT_EQ(strips.rows.size(), 2u);
    EXPECT_EQ(strips.at(1, "max_diff"), 0.0);
    EXPECT_TRUE(std::isinf(strips.at(1, "psnr_db")));
    EXPECT_LT(strips.at(1, "picture_mib"), strips.at(0, "picture_mib"));

    // Bad picture knobs are refused before anything runs, naming the key and what is allowed.
    write("bare.toml", pileScene("[]"));
    const Outcome none = grainreel("tradeoff bare.toml --vary movie.crf=0,20 -o none");
    EXPECT_EQ(none.status, 1);
    EXPECT_NE(none.err.find("movie.crf"), std::string::npos) << none.err;
    EXPECT_NE(none.err.find("no [[movie]]"), std::string::npos) << none.err;
    const Outcome msaa = grainreel("tradeoff pile.toml --vary movie.msaa=0,3 -o msaa");
    EXPECT_EQ(msaa.status, 1);
    EXPECT_NE(msaa.err.find("allowed: 0 or 4"), std::string::npos) << msaa.err;
    const Outcome aspect = grainreel("tradeoff pile.toml --vary movie.width=121,60 -o aspect");
    EXPECT_EQ(aspect.status, 1);
    EXPECT_NE(aspect.err.find("aspect ratio"), std::string::npos) << aspect.err;
    EXPECT_FALSE(std::filesystem::exists(m_dir / "aspect" / "runs"));
}

TEST_F(Cli, TradeoffAcrossResolutionsConvergesToTheFinerPicture) {
    // kPictures' movie with its key at 60 x 120, 120 x 240 and 240 x 480 against 240 x 480's PNG
    // frames: every pixel size scales with the height, so over the view (without the time stamp
    // and the key, whose hinted text cannot scale) each setting's own lossless frames come closer
    // to the reference as they get finer.
    std::string scene = pileScene("[]") + kPictures;
    scene.replace(scene.find("png_frames = true"), 17, "png_frames = false\nkey = true");
    scene.replace(scene.find("width = 121"), 11, "width = 120");
    scene.replace(scene.find("height = 241"), 12, "height = 240");
    write("pile.toml", scene);
    const Outcome o = grainreel("tradeoff pile.toml --vary movie.width=60,120,240 --vary movie.height=120,240,480 "
                                "--reference 2 --seeds 1 -o res");
    ASSERT_EQ(o.status, 0) << o.err;
    const Table t = readTable(m_dir / "res" / "tradeoff.csv");
    ASSERT_EQ(t.rows.size(), 3u);
    EXPECT_TRUE(std::isinf(t.at(2, "lossless_view_psnr_db")));  // the reference's own frames
    EXPECT_GT(t.at(0, "lossless_view_psnr_db"), 25.0);
    EXPECT_GT(t.at(1, "lossless_view_psnr_db"), t.at(0, "lossless_view_psnr_db") + 1.0);
    for (std::size_t r = 0; r < 2; ++r) {
        // Lossless beats the encoded movie.
        EXPECT_GT(t.at(r, "lossless_view_psnr_db"), t.at(r, "view_psnr_db"));
        EXPECT_TRUE(std::isfinite(t.at(r, "psnr_db")));
    }
    std::cout << "lossless, the view alone: " << t.at(0, "lossless_view_psnr_db") << ", "
              << t.at(1, "lossless_view_psnr_db") << " dB\n";
}

TEST_F(Cli, CompareTellsAShiftedDiscFromItself) {
    // A known pair: the same picture with one disc moved by 6 pixels.
    render::Image a(64, 64, render::Rgba{255, 255, 255, 255}), b = a;
    const auto discAt = [](render::Image& img, int cx, int cy) {
        for (int y = 0; y < img.height; ++y)
            for (int x = 0; x < img.width; ++x)
                if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= 36) img.set(x, y, render::Rgba{0, 0, 0, 255});
    };
    discAt(a, 20, 32);
    discAt(b, 26, 32);
    render::writePng((m_dir / "a.png").string(), a);
    render::writePng((m_dir / "b.png").string(), b);

    EXPECT_EQ(grainreel("compare a.png a.png").status, 0);
    const Outcome differ = grainreel("compare a.png b.png --max-diff 10 --diff diff.png");
    EXPECT_EQ(differ.status, 1) << differ.out << differ.err;
    EXPECT_NE(differ.out.find("max diff 255"), std::string::npos) << differ.out;
    EXPECT_TRUE(std::filesystem::exists(m_dir / "diff.png"));
    // Within a generous tolerance it passes: the mean over 64 x 64 pixels is small.
    EXPECT_EQ(grainreel("compare a.png b.png --max-diff 255 --mean-diff 20").status, 0);
    EXPECT_EQ(grainreel("compare a.png missing.png").status, 2);
    EXPECT_EQ(grainreel("compare a.png").status, 2);
}

}  // namespace grainreel
