// grainreel sweep on this machine's cores (docs/sweep.md), run as a user would: the runs and
// their table, a second invocation that does nothing, bad points refused before anything runs,
// another sweep in the same folder refused, a sweep file, and an interrupted sweep resumed.
// The runs are the paper's Fig. 1(b) pile cut to its first 20 ms (about 1.5 s a run).

#include "app/sweep/Sweep.hpp"
#include "common/TempDir.hpp"

#include <gtest/gtest.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <utility>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

namespace grainreel {
namespace {

namespace fs = std::filesystem;

const std::string kScene = std::string(GRAINREEL_SOURCE_DIR) + "/examples/paper/fig1b.toml";

std::string readText(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// sweep.csv as rows of cells (no quoted commas in these tests' values).
std::vector<std::vector<std::string>> table(const fs::path& file) {
    std::vector<std::vector<std::string>> rows;
    std::istringstream in(readText(file));
    for (std::string line; std::getline(in, line);) {
        std::vector<std::string> cells;
        std::istringstream cellsIn(line);
        for (std::string cell; std::getline(cellsIn, cell, ',');) cells.push_back(cell);
        rows.push_back(cells);
    }
    return rows;
}

struct Outcome {
    int status = -1;
    std::string err;
};

class Sweep : public ::testing::Test {
protected:
    Outcome grainreel(const std::string& args) {
        const std::string command = "'" + std::string(GRAINREEL_BINARY) + "' " + args + " >'" +
                                    (m_dir / "out.txt").string() + "' 2>'" + (m_dir / "err.txt").string() + "'";
        const int raw = std::system(command.c_str());
        return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, readText(m_dir / "err.txt")};
    }
    std::string sweepArgs(const std::string& out, const std::string& more = "") const {
        return "sweep '" + kScene +
               "' --grid material.wall.friction=0.5,2 --grid material.particle.restitution=0.9,0.96 "
               "--seeds 1-2 --set run.duration=0.02 -q --jobs 2 -o '" +
               (m_dir / out).string() + "' " + more;
    }
    test::TempDir m_temp{"grainreel-sweep"};
    fs::path m_dir = m_temp.path();
};

TEST(SweepSeeds, RangesListsAndBadSeeds) {
    EXPECT_EQ(app::parseSeeds("1-4"), (std::vector<int>{1, 2, 3, 4}));
    EXPECT_EQ(app::parseSeeds("3,1,2-3"), (std::vector<int>{3, 1, 2}));
    for (const char* bad : {"", "x", "4-2", "-3", "1,,2", "1-2-3"})
        EXPECT_THROW(app::parseSeeds(bad), std::invalid_argument) << bad;
}

TEST(SweepAxes, ValuesSplitAtTopLevelCommasOnly) {
    const app::SweepAxis axis = app::parseSweepAxis("gravity.g=[0, -9.81],[0, -1],\"a,b\"");
    EXPECT_EQ(axis.key, "gravity.g");
    EXPECT_EQ(axis.values, (std::vector<std::string>{"[0, -9.81]", "[0, -1]", "\"a,b\""}));
    EXPECT_THROW(app::parseSweepAxis("=1,2"), std::invalid_argument);
    EXPECT_THROW(app::parseSweepAxis("material.wall.friction=1,,2"), std::invalid_argument);
}

TEST_F(Sweep, RunsEveryPointAndSeedAndGathersOneRowEach) {
    const Outcome first = grainreel(sweepArgs("s"));
    ASSERT_EQ(first.status, 0) << first.err;
    const auto rows = table(m_dir / "s" / "sweep.csv");
    ASSERT_EQ(rows.size(), 9u);  // header + 2 x 2 points x 2 seeds
    const auto& header = rows[0];
    const auto column = [&header](const std::string& name) {
        return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
    };
    for (const char* name : {"run", "point", "seed", "material.wall.friction", "material.particle.restitution",
                             "status", "events", "collisions", "momentum_over_free_fall", "fig1b_cracks_cracks"})
        EXPECT_LT(column(name), header.size()) << name;
    for (std::size_t r = 1; r < rows.size(); ++r) {
        EXPECT_EQ(rows[r][column("status")], "completed");
        EXPECT_TRUE(fs::exists(m_dir / "s" / "runs" / rows[r][column("run")] / "summary.json"));
    }
    EXPECT_EQ(rows[1][column("run")], "p000-s1");
    EXPECT_EQ(rows[8][column("material.wall.friction")], "2");
    EXPECT_EQ(rows[8][column("material.particle.restitution")], "0.96");
    // A falling pile held by the walls: slower than free fall.
    const double ratio = std::stod(rows[1][column("momentum_over_free_fall")]);
    EXPECT_GT(ratio, 0.0);
    EXPECT_LT(ratio, 1.0);
    // The sweep's figures: an observable against each numeric axis, seed means.
    for (const char* figure :
         {"momentum_over_free_fall_vs_material.wall.friction", "collisions_vs_material.particle.restitution"})
        for (const char* ext : {".png", ".svg", ".pdf", ".csv"})
            EXPECT_TRUE(fs::exists(m_dir / "s" / "figures" / (std::string(figure) + ext))) << figure << ext;
    // The crack columns from each run's timeline, and the crack phase diagram over the two axes:
    // a cell pools its point's two seeds, and P(diffuse) is the mean of the runs' 0/1 column.
    for (const char* name : {"fig1b_cracks_open", "fig1b_cracks_diffuse", "fig1b_cracks_max_bottleneck_d",
                             "fig1b_cracks_min_phi", "fig1b_cracks_first_crack_t"})
        EXPECT_LT(column(name), header.size()) << name;
    const std::string map = "map_p_diffuse_material.wall.friction_material.particle.restitution";
    for (const char* ext : {".png", ".svg", ".csv"})
        EXPECT_TRUE(fs::exists(m_dir / "s" / "figures" / (map + ext))) << map << ext;
    const auto cells = table(m_dir / "s" / "figures" / (map + ".csv"));
    ASSERT_EQ(cells.size(), 5u);  // header + 2 x 2 cells
    for (std::size_t c = 1; c < cells.size(); ++c) {
        double sum = 0.0;
        int runs = 0;
        for (std::size_t r = 1; r < rows.size(); ++r)
            if (rows[r][column("material.wall.friction")] == cells[c][0] &&
                rows[r][column("material.particle.restitution")] == cells[c][1])
                sum += std::stod(rows[r][column("fig1b_cracks_diffuse")]), ++runs;
        EXPECT_EQ(cells[c][3], "2");
        EXPECT_NEAR(std::stod(cells[c][2]), sum / runs, 1e-12) << cells[c][0] << ", " << cells[c][1];
    }
    // No pictures by default: a sweep is for numbers.
    EXPECT_FALSE(fs::exists(m_dir / "s" / "runs" / "p000-s1" / "fig1b_collisions.mp4"));

    // The same command again: every run is complete, nothing runs again.
    const auto modified = fs::last_write_time(m_dir / "s" / "runs" / "p000-s1" / "summary.json");
    const Outcome again = grainreel(sweepArgs("s"));
    EXPECT_EQ(again.status, 0) << again.err;
    EXPECT_EQ(fs::last_write_time(m_dir / "s" / "runs" / "p000-s1" / "summary.json"), modified);

    const Outcome status = grainreel("sweep --status '" + (m_dir / "s").string() + "'");
    EXPECT_EQ(status.status, 0);
    EXPECT_NE(readText(m_dir / "out.txt").find("8 completed"), std::string::npos) << readText(m_dir / "out.txt");

    // Another sweep in the same folder is refused, never mixed.
    const Outcome other =
        grainreel("sweep '" + kScene + "' --grid material.wall.friction=1 -q -o '" + (m_dir / "s").string() + "'");
    EXPECT_EQ(other.status, 1);
    EXPECT_NE(other.err.find("holds another sweep"), std::string::npos) << other.err;
}

TEST_F(Sweep, RunsOfOnePreparationShareItsRelaxationAndEqualRunsThatRelaxOnTheirOwn) {
    // Four points (wall friction x restitution: materials only) and two seeds: two preparations.
    const Outcome sweep = grainreel(sweepArgs("shared"));
    ASSERT_EQ(sweep.status, 0) << sweep.err;
    int states = 0;
    for (const auto& e : fs::directory_iterator(m_dir / "shared" / "relaxed")) states += e.path().extension() == ".csv";
    EXPECT_EQ(states, 2);
    EXPECT_NE(readText(m_dir / "shared" / "runs" / "p003-s2" / "summary.json").find("\"relaxed_from\""),
              std::string::npos);
    // p003 is friction 2, restitution 0.96; seed 2: the same run alone, relaxing itself.
    const Outcome alone = grainreel("run '" + kScene +
                                    "' --set run.duration=0.02 --set seed=2 --set material.wall.friction=2 "
                                    "--set material.particle.restitution=0.96 --no-movies -q -o '" +
                                    (m_dir / "alone").string() + "'");
    ASSERT_EQ(alone.status, 0) << alone.err;
    for (const char* file : {"timeseries.csv", "fig2b.csv", "fig4b.csv", "fig1b_cracks.csv"})
        EXPECT_TRUE(readText(m_dir / "alone" / file) == readText(m_dir / "shared" / "runs" / "p003-s2" / file)) << file;
    // A relaxed state is refused by a scene of another preparation, naming both hashes.
    fs::path csv;
    for (const auto& e : fs::directory_iterator(m_dir / "shared" / "relaxed"))
        if (e.path().extension() == ".csv") csv = e.path();
    const Outcome other = grainreel("run '" + kScene + "' --set seed=9 --no-movies -q --relaxed '" + csv.string() +
                                    "' -o '" + (m_dir / "other").string() + "'");
    EXPECT_EQ(other.status, 1);
    EXPECT_NE(other.err.find("is the relaxed state of another preparation"), std::string::npos) << other.err;
}

TEST_F(Sweep, BadValueAtAnyPointFailsTheWholeSweepNamingPointAndKeyAndWritesNothing) {
    const Outcome bad = grainreel("sweep '" + kScene +
                                  "' --grid material.wall.friction=0.5,-1 --grid material.particle.restitution=0.9,1.5 "
                                  "-q -o '" +
                                  (m_dir / "bad").string() + "'");
    EXPECT_EQ(bad.status, 1);
    EXPECT_NE(bad.err.find("point p001 (material.wall.friction=0.5, material.particle.restitution=1.5)"),
              std::string::npos)
        << bad.err;
    EXPECT_NE(bad.err.find("point p002 (material.wall.friction=-1, material.particle.restitution=0.9)"),
              std::string::npos)
        << bad.err;
    EXPECT_NE(bad.err.find("allowed"), std::string::npos) << bad.err;
    EXPECT_FALSE(fs::exists(m_dir / "bad"));
    const Outcome unknown =
        grainreel("sweep '" + kScene + "' --grid material.wall.frition=1 -q -o '" + (m_dir / "bad").string() + "'");
    EXPECT_EQ(unknown.status, 1);
    EXPECT_NE(unknown.err.find("frition"), std::string::npos) << unknown.err;
    const Outcome empty =
        grainreel("sweep '" + kScene + "' --grid material.wall.friction= -q -o '" + (m_dir / "bad").string() + "'");
    EXPECT_EQ(empty.status, 1);
    const Outcome zip = grainreel("sweep '" + kScene +
                                  "' --grid material.wall.friction=1,2 --grid material.particle.restitution=0.9 "
                                  "--zip -q -o '" +
                                  (m_dir / "bad").string() + "'");
    EXPECT_EQ(zip.status, 1);
    EXPECT_NE(zip.err.find("--zip"), std::string::npos) << zip.err;
    EXPECT_FALSE(fs::exists(m_dir / "bad"));
    EXPECT_EQ(grainreel("sweep --status '" + (m_dir / "nothing").string() + "'").status, 1);
}

TEST_F(Sweep, SweepFileIsTheSameSweepAsTheCommandLine) {
    std::ofstream(m_dir / "study.toml") << "scene = \"" << kScene << "\"\n"
                                        << "seeds = \"1-2\"\nzip = true\nset = [\"run.duration=0.02\"]\n"
                                        << "[[axis]]\nkey = \"material.wall.friction\"\nvalues = [0.5, 2]\n"
                                        << "[[axis]]\nkey = \"material.particle.restitution\"\nvalues = [0.9, 0.96]\n";
    const Outcome fromFile =
        grainreel("sweep '" + (m_dir / "study.toml").string() + "' -q --jobs 2 -o '" + (m_dir / "file").string() + "'");
    ASSERT_EQ(fromFile.status, 0) << fromFile.err;
    const auto rows = table(m_dir / "file" / "sweep.csv");
    EXPECT_EQ(rows.size(), 5u);  // zipped: 2 points x 2 seeds
    // --seeds on the command line wins over the file's.
    const Outcome oneSeed = grainreel("sweep '" + (m_dir / "study.toml").string() + "' --seeds 2 -q --jobs 2 -o '" +
                                      (m_dir / "one").string() + "'");
    ASSERT_EQ(oneSeed.status, 0) << oneSeed.err;
    EXPECT_EQ(table(m_dir / "one" / "sweep.csv").size(), 3u);  // 2 points x seed 2
    std::ofstream(m_dir / "typo.toml") << "scene = \"" << kScene
                                       << "\"\nseed = 3\n[[axis]]\nkey = \"seed\"\nvalues = [1]\n";
    const Outcome typo =
        grainreel("sweep '" + (m_dir / "typo.toml").string() + "' -q -o '" + (m_dir / "typo").string() + "'");
    EXPECT_EQ(typo.status, 1);
    EXPECT_NE(typo.err.find("typo.toml:2: unknown key 'seed'"), std::string::npos) << typo.err;
}

TEST_F(Sweep, InterruptedSweepResumesItsRunsFromTheirCheckpoints) {
    const std::string args =
        "sweep '" + kScene + "' --grid material.wall.friction=0.5,2 -q --jobs 2 -o '" + (m_dir / "i").string() + "'";
    const pid_t pid = ::fork();
    if (pid == 0) {
        ::execl("/bin/sh", "sh", "-c",
                ("exec '" + std::string(GRAINREEL_BINARY) + "' " + args + " 2>/dev/null").c_str(), nullptr);
        ::_exit(127);
    }
    // Both runs past their relaxation: their time series have begun.
    const auto begun = [this](const char* run) {
        std::error_code ec;
        for (fs::directory_iterator it(m_dir / "i" / "runs" / run, ec), end; !ec && it != end; it.increment(ec))
            if (it->path().filename().string().starts_with(".timeseries.csv.tmp-")) return true;
        return false;
    };
    for (int k = 0; k < 6000 && !(begun("p000-s1") && begun("p001-s1")); ++k)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    ::kill(pid, SIGINT);
    int raw = 0;
    ::waitpid(pid, &raw, 0);
    EXPECT_EQ(WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, 130);
    EXPECT_NE(readText(m_dir / "i" / "runs" / "p000-s1" / "summary.json").find("\"interrupted\""), std::string::npos);
    const Outcome resumed = grainreel("sweep --resume '" + (m_dir / "i").string() + "' -q");
    ASSERT_EQ(resumed.status, 0) << resumed.err;
    for (const char* run : {"p000-s1", "p001-s1"}) {
        const std::string summary = readText(m_dir / "i" / "runs" / run / "summary.json");
        EXPECT_NE(summary.find("\"completed\""), std::string::npos) << run;
        EXPECT_NE(summary.find("\"resumed_from\""), std::string::npos) << run;
    }
}

// What a run leaves when it stops after a checkpoint, set up by hand so that each case is certain
// (tests/app/sweep/disk_full_sweep_test.sh fills a real disk): an error on the log's last line is a
// failure, a full disk's one that --resume runs again from the checkpoint; a silent log is a run
// killed, interrupted and resumed.
TEST_F(Sweep, RunStoppedAfterACheckpointIsFailedOnlyWhenItsLogSaysSo) {
    const std::string out = (m_dir / "c").string();
    const Outcome first = grainreel("sweep '" + kScene +
                                    "' --grid material.wall.friction=0.5 --set run.duration=0.02 "
                                    "--set run.checkpoint_interval=0.005 -q -o '" +
                                    out + "'");
    ASSERT_EQ(first.status, 0) << first.err;
    const fs::path run = m_dir / "c" / "runs" / "p000-s1";
    const fs::path log = m_dir / "c" / "logs" / "p000-s1.log";
    // The physics of the run, which a resumed run reproduces (timings and checkpoint counts differ).
    const auto physics = [this] {
        const auto rows = table(m_dir / "c" / "sweep.csv");
        std::vector<std::string> cells;
        for (const char* column : {"events", "collisions", "e_trans", "e_rot", "momentum_over_free_fall"})
            for (std::size_t k = 0; k < rows.at(0).size(); ++k)
                if (rows[0][k] == column) cells.push_back(rows.at(1).at(k));
        return cells;
    };
    const auto before = physics();
    ASSERT_EQ(before.size(), 5u);
    const auto stopAfterCheckpoint = [&](const std::string& lastWords) {
        fs::remove(run / "summary.json");
        std::ofstream(log) << lastWords;
    };
    const auto status = [&] {
        const Outcome o = grainreel("sweep --status '" + out + "'");
        return std::pair{o.status, readText(m_dir / "out.txt")};
    };

    stopAfterCheckpoint("grainreel: warning: a warning the run printed\n");
    auto [code, text] = status();
    EXPECT_EQ(code, 0) << text;
    EXPECT_NE(text.find("1 interrupted, 0 failed"), std::string::npos) << text;

    stopAfterCheckpoint("grainreel: scene.toml: cannot write " + (run / "fig2b.svg").string() + ": Bad things\n");
    std::tie(code, text) = status();
    EXPECT_EQ(code, 1) << text;
    EXPECT_NE(text.find("0 interrupted, 1 failed"), std::string::npos) << text;
    EXPECT_NE(text.find("p000-s1 failed: grainreel: scene.toml: cannot write"), std::string::npos) << text;
    EXPECT_EQ(text.find("lack of room"), std::string::npos) << text;

    stopAfterCheckpoint("grainreel: scene.toml: cannot write " + (run / "fig2b.svg").string() + ": " +
                        std::strerror(ENOSPC) + "\n");
    std::tie(code, text) = status();
    EXPECT_EQ(code, 1) << text;
    EXPECT_NE(text.find("1 of the failures for lack of room"), std::string::npos) << text;
    const Outcome resumed = grainreel("sweep --resume '" + out + "' -q");
    ASSERT_EQ(resumed.status, 0) << resumed.err;
    EXPECT_NE(readText(run / "summary.json").find("\"resumed_from\""), std::string::npos);
    EXPECT_EQ(physics(), before);
}

TEST_F(Sweep, SlurmDryRunPrintsTheRelaxationRunAndGatherJobsAndWritesNothing) {
    const Outcome dry = grainreel(sweepArgs("dry", "--slurm --dry-run --array-max 3 --time 1:00:00"));
    ASSERT_EQ(dry.status, 0) << dry.err;
    const std::string out = readText(m_dir / "out.txt");
    // Two preparations (one a seed), each shared by its four runs: a relaxation array of two.
    EXPECT_NE(out.find("sweep --relax-task \"$SLURM_ARRAY_TASK_ID\""), std::string::npos) << out;
    EXPECT_NE(out.find("--array=0,1%3"), std::string::npos) << out;
    EXPECT_NE(out.find("--array=0,1,2,3,4,5,6,7%3 --dependency=afterany:<relaxation array>"), std::string::npos) << out;
    EXPECT_NE(out.find("sweep --task \"$SLURM_ARRAY_TASK_ID\""), std::string::npos) << out;
    EXPECT_NE(out.find("--dependency=afterany:<job array>"), std::string::npos) << out;
    EXPECT_NE(out.find("#SBATCH --time=1:00:00"), std::string::npos) << out;
    EXPECT_FALSE(fs::exists(m_dir / "dry"));
    // Without relaxation sharing the runs depend on nothing.
    const Outcome own = grainreel(sweepArgs("dry", "--slurm --dry-run --no-shared-relax"));
    ASSERT_EQ(own.status, 0) << own.err;
    EXPECT_EQ(readText(m_dir / "out.txt").find("--relax-task"), std::string::npos);
}

TEST_F(Sweep, SlurmWithoutSbatchSaysSoNamingIt) {
    const std::string command = "PATH=/nonexistent '" + std::string(GRAINREEL_BINARY) + "' sweep '" + kScene +
                                "' --grid material.wall.friction=0.5,2 -q --slurm -o '" + (m_dir / "n").string() +
                                "' 2>'" + (m_dir / "err.txt").string() + "'";
    const int raw = std::system(command.c_str());
    EXPECT_EQ(WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, 1);
    EXPECT_NE(readText(m_dir / "err.txt").find("sbatch not found on PATH"), std::string::npos)
        << readText(m_dir / "err.txt");
}

}  // namespace
}  // namespace grainreel
