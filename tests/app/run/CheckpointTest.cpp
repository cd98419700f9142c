// Runs that never lose work (docs/checkpoints.md), tried on the grainreel command as a user
// would: killed by SIGKILL, stopped by SIGINT or SIGTERM, then resumed. A resumed run's data
// outputs equal an uninterrupted run's byte for byte, and its movie holds every frame once.
// The paper's Fig. 1(b) scene with a small movie: about 3 s a run.

#include "common/TempDir.hpp"
#include "render/VideoDecoder.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

namespace grainreel {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::string kPaperScene = std::string(GRAINREEL_SOURCE_DIR) + "/examples/paper/fig1b.toml";

/// Every file a run writes whose bytes do not depend on the wall clock or the encoder's parts.
const std::vector<std::string> kDataFiles{"timeseries.csv",
                                          "state_t0.04.csv",
                                          "state_t0.048.csv",
                                          "state_t0.056.csv",
                                          "state_t0.06.csv",
                                          "state_t0.068.csv",
                                          "fig2b.csv",
                                          "fig3b.csv",
                                          "fig4b.csv",
                                          "fig5b.csv",
                                          "fig6b.csv",
                                          "fig1b_cracks.csv",
                                          "fig1b_cracks_summary.csv",
                                          "fig1b_cracks_arches.csv",
                                          "fig1b_cracks_timeline.csv",
                                          "fig1b_cracks_bands.csv",
                                          "fig1b_cracks_band_tracks.csv",
                                          "fig1b_wall_pressure.csv",
                                          "fig1b_snapshots.png",
                                          "fig1c_particles.png",
                                          "fig7b_dv.png",
                                          "fig2b.png",
                                          "fig1b_cracks.png"};

std::string readText(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// The paper's scene with a small movie, so that rendering does not dominate; written into dir.
std::string smallMovieScene(const fs::path& dir) {
    std::string text = readText(kPaperScene);
    const std::string size = "width = 360\nheight = 1080";
    const auto at = text.find(size);
    EXPECT_NE(at, std::string::npos) << "the paper scene's movie size changed";
    if (at != std::string::npos) text.replace(at, size.size(), "width = 120\nheight = 360");
    const fs::path path = dir / "fig1b.toml";
    std::ofstream(path) << text;
    return path.string();
}

/// The value of a number or string key in summary.json's text (enough for these tests).
std::string summaryValue(const fs::path& dir, const std::string& key) {
    const std::string text = readText(dir / "summary.json");
    const auto at = text.find("\"" + key + "\": ");
    if (at == std::string::npos) return "";
    const auto begin = at + key.size() + 4;
    std::string value = text.substr(begin, text.find_first_of(",\n", begin) - begin);
    if (!value.empty() && value.front() == '"') value = value.substr(1, value.size() - 2);
    return value;
}

/// grainreel as a child process, so that a test can signal it.
class Child {
public:
    Child(const fs::path& dir, std::vector<std::string> args) {
        args.insert(args.begin(), GRAINREEL_BINARY);
        m_pid = ::fork();
        if (m_pid == 0) {
            const int err = ::open((dir / "stderr.txt").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
            ::dup2(err, 2);
            std::vector<char*> argv;
            for (std::string& a : args) argv.push_back(a.data());
            argv.push_back(nullptr);
            ::execv(argv[0], argv.data());
            ::_exit(127);
        }
        m_stderr = dir / "stderr.txt";
    }
    ~Child() {
        if (m_pid > 0 && !m_waited) {
            ::kill(m_pid, SIGKILL);
            ::waitpid(m_pid, nullptr, 0);
        }
    }
    void signal(int sig) const { ::kill(m_pid, sig); }
    /// The exit status; 128 + N for death by signal N.
    int wait() {
        int raw = 0;
        ::waitpid(m_pid, &raw, 0);
        m_waited = true;
        return WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
    }
    std::string errors() const { return readText(m_stderr); }

private:
    pid_t m_pid = -1;
    bool m_waited = false;
    fs::path m_stderr;
};

/// Waits until `ready` holds (checked every 5 ms), at most a minute.
template <class F>
bool waitFor(F ready) {
    const auto deadline = Clock::now() + std::chrono::minutes(1);
    while (Clock::now() < deadline) {
        if (ready()) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
}

/// The run got past its relaxation: the time series' temporary appears at t = 0.
bool pastRelaxation(const fs::path& dir) {
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
        if (it->path().filename().string().starts_with(".timeseries.csv.tmp-")) return true;
    return false;
}

bool hasTemporaries(const fs::path& dir) {
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().filename().string().find(".tmp-") != std::string::npos) return true;
    return false;
}

class Checkpoints : public ::testing::Test {
protected:
    /// Runs to completion; the exit status.
    int run(const std::string& out, std::vector<std::string> extra = {}) {
        Child child(m_temp.path(), arguments(out, extra));
        return child.wait();
    }
    std::vector<std::string> arguments(const std::string& out, const std::vector<std::string>& extra) const {
        std::vector<std::string> args{"run", m_scene, "-o", (m_temp.path() / out).string(), "--quiet"};
        args.insert(args.end(), extra.begin(), extra.end());
        return args;
    }
    fs::path dir(const std::string& out) const { return m_temp.path() / out; }

    /// `scene` into "whole" uninterrupted, and into "killed" killed (SIGKILL) as its second
    /// checkpoint appears, then resumed; checkpoints every 0.02 s. The resumed run's stderr.
    void runWholeAndKilledAndResumed(const std::string& scene, std::string& resumedErrors) {
        const auto args = [&](const std::string& out, std::vector<std::string> extra) {
            std::vector<std::string> a{
                "run", scene, "-o", dir(out).string(), "--quiet", "--set", "run.checkpoint_interval=0.02"};
            a.insert(a.end(), extra.begin(), extra.end());
            return a;
        };
        {
            Child whole(m_temp.path(), args("whole", {}));
            ASSERT_EQ(whole.wait(), 0) << whole.errors();
        }
        {
            Child killed(m_temp.path(), args("killed", {}));
            ASSERT_TRUE(waitFor([&] { return fs::exists(dir("killed") / "checkpoint-000002.ckpt"); }))
                << killed.errors();
            killed.signal(SIGKILL);
            killed.wait();
        }
        Child resumed(m_temp.path(), args("killed", {"--resume"}));
        ASSERT_EQ(resumed.wait(), 0) << resumed.errors();
        resumedErrors = resumed.errors();
    }

    /// The data outputs of two folders are the same bytes; the movies have the same frames.
    void expectSameRun(const std::string& a, const std::string& b) {
        for (const std::string& file : kDataFiles)
            EXPECT_TRUE(readText(dir(a) / file) == readText(dir(b) / file)) << file << " differs";
        for (const char* key :
             {"events", "collisions", "wall_collisions", "tc_collisions", "stale_events", "cell_crossings", "sim_time",
              "e_trans", "e_rot", "e_pot", "max_overlap", "relax_events", "frames_rendered"})
            EXPECT_EQ(summaryValue(dir(a), key), summaryValue(dir(b), key)) << key;
        EXPECT_EQ(summaryValue(dir(b), "status"), "completed");
        EXPECT_EQ(render::probeVideo((dir(a) / "fig1b_collisions.mp4").string()).frames,
                  render::probeVideo((dir(b) / "fig1b_collisions.mp4").string()).frames);
        EXPECT_FALSE(hasTemporaries(dir(b)));
    }

    /// The uninterrupted reference, run once for the whole suite.
    static const std::string& reference() {
        static const std::string name = [] {
            static test::TempDir keep{"grainreel-checkpoint-reference"};
            Child child(keep.path(),
                        {"run", smallMovieScene(keep.path()), "-o", (keep.path() / "ref").string(), "--quiet"});
            EXPECT_EQ(child.wait(), 0) << child.errors();
            return (keep.path() / "ref").string();
        }();
        return name;
    }
    void copyReference(const std::string& to) { fs::copy(reference(), dir(to), fs::copy_options::recursive); }

    test::TempDir m_temp{"grainreel-checkpoints"};
    std::string m_scene = smallMovieScene(m_temp.path());
};

TEST_F(Checkpoints, RunKilledBySigkillResumesToTheSameOutputs) {
    copyReference("reference");
    const std::vector<std::string> every{"--set", "run.checkpoint_interval=0.02"};
    {
        Child child(m_temp.path(), arguments("killed", every));
        ASSERT_TRUE(waitFor([&] { return fs::exists(dir("killed") / "checkpoint-000002.ckpt"); })) << child.errors();
        child.signal(SIGKILL);
        child.wait();
    }
    std::vector<std::string> resume = every;
    resume.push_back("--resume");
    Child resumed(m_temp.path(), arguments("killed", resume));
    ASSERT_EQ(resumed.wait(), 0) << resumed.errors();
    expectSameRun("reference", "killed");
    EXPECT_NE(summaryValue(dir("killed"), "resumed_from"), "");
    // The last two checkpoints are kept, no more; the movie's parts are gone into the movie.
    int checkpoints = 0;
    for (const auto& e : fs::directory_iterator(dir("killed"))) {
        const std::string name = e.path().filename().string();
        checkpoints += name.starts_with("checkpoint-");
        EXPECT_EQ(name.find(".part"), std::string::npos) << name;
    }
    EXPECT_EQ(checkpoints, 2);
}

TEST_F(Checkpoints, SigtermWritesTheOutputsSoFarAndACheckpointThenExits143) {
    copyReference("reference");
    Child child(m_temp.path(), arguments("stopped", {}));
    ASSERT_TRUE(waitFor([&] { return pastRelaxation(dir("stopped")); }));
    std::this_thread::sleep_for(std::chrono::milliseconds(700));
    const auto signalled = Clock::now();
    child.signal(SIGTERM);
    EXPECT_EQ(child.wait(), 143) << child.errors();
    EXPECT_LT(std::chrono::duration<double>(Clock::now() - signalled).count(), 10.0);
    EXPECT_EQ(summaryValue(dir("stopped"), "status"), "interrupted");
    EXPECT_EQ(summaryValue(dir("stopped"), "signal"), "SIGTERM");
    EXPECT_FALSE(hasTemporaries(dir("stopped")));
    EXPECT_TRUE(fs::exists(dir("stopped") / "checkpoint-000001.ckpt"));
    EXPECT_TRUE(fs::exists(dir("stopped") / "fig1b_collisions.mp4"));  // playable, with the frames so far
    const long framesSoFar = render::probeVideo((dir("stopped") / "fig1b_collisions.mp4").string()).frames;
    EXPECT_GT(framesSoFar, 0);
    EXPECT_LT(framesSoFar, 201);

    Child resumed(m_temp.path(), arguments("stopped", {"--resume"}));
    ASSERT_EQ(resumed.wait(), 0) << resumed.errors();
    expectSameRun("reference", "stopped");
}

TEST_F(Checkpoints, SigintExits130AndASecondSignalAbortsAtOnceLeavingNoTemporaries) {
    {
        Child child(m_temp.path(), arguments("once", {}));
        ASSERT_TRUE(waitFor([&] { return fs::exists(dir("once") / ".grainreel.lock"); }));
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
        child.signal(SIGINT);
        EXPECT_EQ(child.wait(), 130) << child.errors();
        EXPECT_EQ(summaryValue(dir("once"), "status"), "interrupted");
        EXPECT_FALSE(hasTemporaries(dir("once")));
    }
    Child child(m_temp.path(), arguments("twice", {}));
    ASSERT_TRUE(waitFor([&] { return pastRelaxation(dir("twice")); }));
    child.signal(SIGINT);
    child.signal(SIGINT);
    const int status = child.wait();
    EXPECT_EQ(status, 130) << child.errors();
    EXPECT_FALSE(hasTemporaries(dir("twice")));
}

TEST_F(Checkpoints, DamagedNewestCheckpointIsPassedOverWithAWarning) {
    copyReference("reference");
    const std::vector<std::string> every{"--set", "run.checkpoint_interval=0.02"};
    {
        Child child(m_temp.path(), arguments("damaged", every));
        ASSERT_TRUE(waitFor([&] { return fs::exists(dir("damaged") / "checkpoint-000003.ckpt"); }));
        child.signal(SIGKILL);
        child.wait();
    }
    // The newest one cut short (as by a full disk): the one before it is used.
    const fs::path newest = dir("damaged") / "checkpoint-000003.ckpt";
    fs::resize_file(newest, fs::file_size(newest) / 2);
    std::vector<std::string> resume = every;
    resume.push_back("--resume");
    Child resumed(m_temp.path(), arguments("damaged", resume));
    ASSERT_EQ(resumed.wait(), 0) << resumed.errors();
    EXPECT_NE(resumed.errors().find("checkpoint-000003.ckpt: truncated or damaged"), std::string::npos)
        << resumed.errors();
    EXPECT_EQ(summaryValue(dir("damaged"), "resumed_from"), "checkpoint-000002.ckpt");
    expectSameRun("reference", "damaged");
}

TEST_F(Checkpoints, ResumingAnotherSceneIsRefusedNamingBoth) {
    {
        Child child(m_temp.path(), arguments("other", {}));
        ASSERT_TRUE(waitFor([&] { return pastRelaxation(dir("other")); }));
        child.signal(SIGTERM);
        ASSERT_EQ(child.wait(), 143);
    }
    Child resumed(m_temp.path(), arguments("other", {"--set", "material.particle.restitution=0.8", "--resume"}));
    EXPECT_EQ(resumed.wait(), 1);
    const std::string errors = resumed.errors();
    EXPECT_NE(errors.find("is a checkpoint of scene 'fig1b' (hash "), std::string::npos) << errors;
    EXPECT_NE(errors.find("not of this scene 'fig1b' (hash "), std::string::npos) << errors;
    // Nothing of the interrupted run was thrown away.
    EXPECT_TRUE(fs::exists(dir("other") / "checkpoint-000001.ckpt"));
    EXPECT_TRUE(fs::exists(dir("other") / "timeseries.csv"));
}

TEST_F(Checkpoints, WallClockCheckpointsLeaveTheRunAsItWas) {
    copyReference("reference");
    Child child(m_temp.path(), arguments("wall", {"--checkpoint-every", "0.004"}));  // every 0.24 s
    ASSERT_EQ(child.wait(), 0) << child.errors();
    EXPECT_GE(std::stoi(summaryValue(dir("wall"), "checkpoints")), 1);
    expectSameRun("reference", "wall");
}

TEST_F(Checkpoints, StalledRunWritesEveryPictureWithThePanelsItReached) {
    // A resting pile without t_c collapses at once (docs/checkpoints.md: exit 3).
    Child child(m_temp.path(), arguments("stalled", {"--set", "run.remove_bottom_at=never", "--set", "run.tc=0",
                                                     "--set", "material.particle.restitution=0.5"}));
    EXPECT_EQ(child.wait(), 3);
    EXPECT_NE(child.errors().find("stall at t = "), std::string::npos) << child.errors();
    EXPECT_EQ(summaryValue(dir("stalled"), "status"), "stalled");
    EXPECT_NE(summaryValue(dir("stalled"), "stall"), "");
    for (const char* file : {"summary.json", "timeseries.csv", "fig1b_collisions.mp4", "fig1b_snapshots.png",
                             "fig1c_particles.png", "fig7b_dv.png", "fig2b.png", "fig1b_cracks.csv"})
        EXPECT_TRUE(fs::exists(dir("stalled") / file)) << file;
    EXPECT_FALSE(hasTemporaries(dir("stalled")));
}

TEST_F(Checkpoints, PngFramesBeforeTheCheckpointOutliveASigkill) {
    // The movie's PNG frames too: those drawn before a checkpoint are kept where a killed run
    // leaves them, so the resumed run's frames folder is the uninterrupted run's.
    std::string text = readText(m_scene);
    const std::string size = "width = 120\nheight = 360";
    text.replace(text.find(size), size.size(), "width = 90\nheight = 270\npng_frames = true");
    const std::string scene = (m_temp.path() / "frames.toml").string();
    std::ofstream(scene) << text;
    std::string resumedErrors;
    ASSERT_NO_FATAL_FAILURE(runWholeAndKilledAndResumed(scene, resumedErrors));
    // (Killed as the checkpoint appeared, its movie part may not be in place yet: the run then
    // resumes from the one before, saying so; no frame is lost either way.)
    EXPECT_EQ(resumedErrors.find("PNG frames before the checkpoint are missing"), std::string::npos) << resumedErrors;
    int frames = 0;
    for (const auto& e : fs::directory_iterator(dir("whole") / "fig1b_collisions_frames")) {
        ++frames;
        EXPECT_TRUE(readText(e.path()) == readText(dir("killed") / "fig1b_collisions_frames" / e.path().filename()))
            << e.path().filename();
    }
    EXPECT_EQ(frames, 201);
    EXPECT_FALSE(fs::exists(dir("killed") / ".fig1b_collisions_frames.kept"));
}

TEST_F(Checkpoints, MovieScaleOverTheRunIsKeptAcrossAResume) {
    // scale = "run": a first pass measures the movie's range; the checkpoint keeps it, so the
    // resumed run draws its frames on the range the uninterrupted run drew them on.
    std::string text = readText(m_scene);
    const std::string movie = "name = \"fig1b_collisions\"\n";
    const std::string size = "width = 120\nheight = 360";
    text.replace(text.find(movie), movie.size(), movie + "scale = \"run\"\n");
    text.replace(text.find(size), size.size(), "width = 90\nheight = 270\npng_frames = true");
    const std::string scene = (m_temp.path() / "run_scale.toml").string();
    std::ofstream(scene) << text;
    std::string resumedErrors;
    ASSERT_NO_FATAL_FAILURE(runWholeAndKilledAndResumed(scene, resumedErrors));
    EXPECT_NE(summaryValue(dir("killed"), "resumed_from"), "");
    const auto rangeOf = [&](const std::string& out) {
        const std::string json = readText(dir(out) / "summary.json");
        const auto at = json.find("\"colour_scale\"");
        return at == std::string::npos ? std::string() : json.substr(at, json.find(']', at) - at);
    };
    EXPECT_NE(rangeOf("whole"), "");
    EXPECT_EQ(rangeOf("whole"), rangeOf("killed"));
    int frames = 0;
    for (const auto& e : fs::directory_iterator(dir("whole") / "fig1b_collisions_frames")) {
        ++frames;
        EXPECT_TRUE(readText(e.path()) == readText(dir("killed") / "fig1b_collisions_frames" / e.path().filename()))
            << e.path().filename();
    }
    EXPECT_EQ(frames, 201);
}

TEST_F(Checkpoints, NothingToResumeSaysWhy) {
    fs::create_directories(dir("empty"));
    Child none(m_temp.path(), arguments("empty", {"--resume"}));
    EXPECT_EQ(none.wait(), 1);
    EXPECT_NE(none.errors().find("no valid checkpoint to resume from"), std::string::npos) << none.errors();

    copyReference("done");
    Child done(m_temp.path(), arguments("done", {"--resume"}));
    EXPECT_EQ(done.wait(), 1);
    EXPECT_NE(done.errors().find("the run there is complete"), std::string::npos) << done.errors();
}

}  // namespace
}  // namespace grainreel
