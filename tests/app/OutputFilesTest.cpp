// The output folder (app/OutputFiles, app/RunLock): one run at a time, atomic outputs, a
// manifest, and a folder that holds the last run's outputs only. Each test works in its own
// temporary folder; processes of other runs are forked children.

#include "common/TempDir.hpp"
#include "app/OutputFiles.hpp"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

namespace grainreel::app {
namespace {

namespace fs = std::filesystem;

std::string readText(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeText(const fs::path& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

/// The names in a folder, hidden ones included.
std::set<std::string> filesIn(const fs::path& dir) {
    std::set<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir)) names.insert(entry.path().filename().string());
    return names;
}

nlohmann::json manifestOf(const fs::path& dir) {
    return nlohmann::json::parse(readText(dir / OutputFiles::kManifestName));
}

std::set<std::string> listedIn(const fs::path& dir) {
    const nlohmann::json manifest = manifestOf(dir);
    std::set<std::string> names;
    for (const auto& name : manifest["outputs"]) names.insert(name.get<std::string>());
    return names;
}

/// The message of the std::runtime_error body throws; fails the test if it throws nothing.
template <class F>
std::string messageOf(F body) {
    try {
        body();
    } catch (const std::runtime_error& e) {
        return e.what();
    }
    ADD_FAILURE() << "threw nothing";
    return {};
}

/// A run that committed `names` (each holding its own name as text) into dir.
void committedRun(const fs::path& dir, const std::vector<std::string>& names) {
    OutputFiles out(dir);
    for (const std::string& name : names) out.open(name) << name;
    out.commit();
}

/// A pid that no live process has: a child's, once it has exited and been waited for.
pid_t deadPid() {
    const pid_t child = ::fork();
    if (child == 0) ::_exit(0);
    ::waitpid(child, nullptr, 0);
    return child;
}

class OutputFolder : public ::testing::Test {
protected:
    test::TempDir m_temp{"grainreel-output"};
    fs::path m_dir = m_temp.path() / "out";
};

}  // namespace

TEST_F(OutputFolder, SecondRunInTheSameProcessIsRefusedNamingThePid) {
    const OutputFiles first(m_dir);
    const std::string message = messageOf([&] { OutputFiles second(m_dir); });
    EXPECT_EQ(message, m_dir.string() + " is in use by grainreel run (pid " + std::to_string(::getpid()) +
                           "); wait for it or choose another -o");
}

TEST_F(OutputFolder, RunOfAnotherProcessIsRefusedNamingItsPid) {
    int locked[2], release[2];
    ASSERT_EQ(::pipe(locked), 0);
    ASSERT_EQ(::pipe(release), 0);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
        {
            OutputFiles out(m_dir);
            (void)!::write(locked[1], "x", 1);
            char c;
            (void)!::read(release[0], &c, 1);
        }
        ::_exit(0);
    }
    char c;
    ASSERT_EQ(::read(locked[0], &c, 1), 1);
    const std::string message = messageOf([&] { OutputFiles second(m_dir); });
    EXPECT_NE(message.find(m_dir.string() + " is in use by grainreel run (pid " + std::to_string(child) + ")"),
              std::string::npos)
        << message;
    (void)!::write(release[1], "x", 1);
    int status = 0;
    ::waitpid(child, &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    // Released with the child's exit.
    EXPECT_NO_THROW(OutputFiles after(m_dir));
    for (int fd : {locked[0], locked[1], release[0], release[1]}) ::close(fd);
}

TEST_F(OutputFolder, LockFileOfAKilledRunDoesNotBlock) {
    int locked[2];
    ASSERT_EQ(::pipe(locked), 0);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
        OutputFiles out(m_dir);
        out.open("timeseries.csv") << "t\n";
        (void)!::write(locked[1], "x", 1);
        ::pause();
        ::_exit(0);
    }
    char c;
    ASSERT_EQ(::read(locked[0], &c, 1), 1);
    ::kill(child, SIGKILL);
    ::waitpid(child, nullptr, 0);
    ASSERT_TRUE(fs::exists(m_dir / RunLock::kFileName));  // left behind, as SIGKILL does

    OutputFiles out(m_dir);
    EXPECT_NE(readText(m_dir / RunLock::kFileName).find("pid " + std::to_string(::getpid()) + "\n"), std::string::npos);
    // The killed run's temporary went with the new run's start.
    EXPECT_EQ(filesIn(m_dir), std::set<std::string>{RunLock::kFileName});
    for (int fd : locked) ::close(fd);
}

TEST_F(OutputFolder, LockIsReleasedAndItsFileRemovedAtTheEnd) {
    { const OutputFiles first(m_dir); }
    EXPECT_FALSE(fs::exists(m_dir / RunLock::kFileName));
    EXPECT_NO_THROW(OutputFiles second(m_dir));
}

TEST_F(OutputFolder, CommitWritesAManifestOfEveryOutput) {
    {
        OutputFiles out(m_dir);
        out.open("summary.json") << "{}";
        writeText(out.reservePath("strip.png"), "png");
        writeText(out.reservePath("crack_frames", true) / "00000.png", "png");
        out.commit();
    }
    EXPECT_EQ(filesIn(m_dir),
              (std::set<std::string>{"summary.json", "strip.png", "crack_frames", OutputFiles::kManifestName}));
    const nlohmann::json m = manifestOf(m_dir);
    EXPECT_EQ(m["outputs"], nlohmann::json::array({"summary.json", "strip.png", "crack_frames"}));
    EXPECT_EQ(m["pid"], ::getpid());
    EXPECT_EQ(m["complete"], true);
    EXPECT_EQ(m["written"].get<std::string>().size(), std::string("2025-06-01T12:00:03Z").size());
}

TEST_F(OutputFolder, OutputsOfAnEarlierRunThatThisRunDoesNotWriteAreRemoved) {
    committedRun(m_dir, {"summary.json", "state_t0.csv", "state_t0.01.csv"});
    committedRun(m_dir, {"summary.json", "state_t0.csv", "state_t0.02.csv"});
    EXPECT_EQ(filesIn(m_dir),
              (std::set<std::string>{"summary.json", "state_t0.csv", "state_t0.02.csv", OutputFiles::kManifestName}));
    EXPECT_EQ(listedIn(m_dir), (std::set<std::string>{"summary.json", "state_t0.csv", "state_t0.02.csv"}));
}

TEST_F(OutputFolder, FolderOfAnEarlierRunIsReplacedWhole) {
    for (const char* frame : {"old.png", "new.png"}) {
        OutputFiles out(m_dir);
        writeText(out.reservePath("crack_frames", true) / frame, "png");
        out.commit();
    }
    EXPECT_EQ(filesIn(m_dir / "crack_frames"), std::set<std::string>{"new.png"});
    EXPECT_EQ(filesIn(m_dir), (std::set<std::string>{"crack_frames", OutputFiles::kManifestName}));
}

TEST_F(OutputFolder, FilesNotWrittenByGrainreelAreKeptAndNamedInOneWarning) {
    committedRun(m_dir, {"summary.json"});
    writeText(m_dir / "notes.txt", "mine");
    writeText(m_dir / "plot.py", "mine");
    fs::create_directories(m_dir / "drafts");
    OutputFiles out(m_dir);
    out.open("summary.json") << "{}";
    out.commit();
    EXPECT_EQ(readText(m_dir / "notes.txt"), "mine");
    EXPECT_TRUE(fs::exists(m_dir / "plot.py"));
    EXPECT_TRUE(fs::is_directory(m_dir / "drafts"));
    EXPECT_EQ(out.warnings(), std::vector<std::string>{m_dir.string() + ": 3 files not written by grainreel left in "
                                                                        "place: drafts/, notes.txt, plot.py"});
    EXPECT_EQ(listedIn(m_dir), std::set<std::string>{"summary.json"});
}

TEST_F(OutputFolder, NoWarningWhenTheFolderHoldsOnlyGrainreelsFiles) {
    committedRun(m_dir, {"a.csv", "b.csv"});
    OutputFiles out(m_dir);
    out.open("a.csv") << "a";
    out.commit();
    EXPECT_TRUE(out.warnings().empty()) << out.warnings().front();
}

TEST_F(OutputFolder, TemporariesOfADeadRunAreRemovedAtTheStart) {
    fs::create_directories(m_dir);
    const std::string pid = std::to_string(deadPid());
    writeText(m_dir / (".timeseries.csv.tmp-" + pid), "half");
    fs::create_directories(m_dir / (".crack_frames.tmp-" + pid));
    writeText(m_dir / (".crack_frames.tmp-" + pid) / "00000.png", "half");
    writeText(m_dir / (".grainreel-manifest.json.tmp-" + pid), "{");
    writeText(m_dir / ".notes.tmp-draft", "mine: not a grainreel temporary");
    const OutputFiles out(m_dir);
    EXPECT_EQ(filesIn(m_dir), (std::set<std::string>{".notes.tmp-draft", RunLock::kFileName}));
}

TEST_F(OutputFolder, FailedRunLeavesNoTemporariesAndTheEarlierRunUntouched) {
    committedRun(m_dir, {"summary.json", "state_t0.01.csv"});
    const std::string manifest = readText(m_dir / OutputFiles::kManifestName);
    {
        OutputFiles out(m_dir);
        out.open("summary.json") << "new";
        out.open("state_t0.02.csv") << "new";
        writeText(out.reservePath("strip.png"), "png");
        writeText(out.reservePath("crack_frames", true) / "00000.png", "png");
        // No commit: the run failed.
    }
    EXPECT_EQ(filesIn(m_dir), (std::set<std::string>{"summary.json", "state_t0.01.csv", OutputFiles::kManifestName}));
    EXPECT_EQ(readText(m_dir / "summary.json"), "summary.json");
    EXPECT_EQ(readText(m_dir / OutputFiles::kManifestName), manifest);
}

TEST_F(OutputFolder, CommitThatFindsAReservedFileUnwrittenChangesNothing) {
    committedRun(m_dir, {"summary.json"});
    const std::string manifest = readText(m_dir / OutputFiles::kManifestName);
    {
        OutputFiles out(m_dir);
        out.open("summary.json") << "new";
        out.reservePath("crack.mp4");
        const std::string message = messageOf([&] { out.commit(); });
        EXPECT_NE(message.find((m_dir / "crack.mp4").string()), std::string::npos) << message;
    }
    EXPECT_EQ(filesIn(m_dir), (std::set<std::string>{"summary.json", OutputFiles::kManifestName}));
    EXPECT_EQ(readText(m_dir / "summary.json"), "summary.json");
    EXPECT_EQ(readText(m_dir / OutputFiles::kManifestName), manifest);
}

TEST_F(OutputFolder, FileCommittedEarlyIsListedAndOutlivesAFailedRun) {
    committedRun(m_dir, {"state_t0.csv"});
    {
        OutputFiles out(m_dir);
        out.open("state_t0.01.csv") << "early";
        out.open("summary.json") << "late";
        out.commitFile("state_t0.01.csv");
        EXPECT_EQ(readText(m_dir / "state_t0.01.csv"), "early");
        EXPECT_FALSE(fs::exists(m_dir / "summary.json"));
        EXPECT_EQ(manifestOf(m_dir)["complete"], false);
        // The earlier run's outputs stay listed until this run is complete.
        EXPECT_EQ(listedIn(m_dir), (std::set<std::string>{"state_t0.csv", "state_t0.01.csv"}));
        // No commit: the run failed after the early file.
    }
    EXPECT_EQ(filesIn(m_dir), (std::set<std::string>{"state_t0.csv", "state_t0.01.csv", OutputFiles::kManifestName}));
    // Listed, so the next run takes it for grainreel's: it goes, without a warning.
    OutputFiles out(m_dir);
    out.open("state_t0.csv") << "again";
    out.commit();
    EXPECT_EQ(filesIn(m_dir), (std::set<std::string>{"state_t0.csv", OutputFiles::kManifestName, RunLock::kFileName}));
    EXPECT_TRUE(out.warnings().empty());
}

TEST_F(OutputFolder, CommittedFileCanBeReplacedLater) {
    OutputFiles out(m_dir);
    out.open("checkpoint.bin") << "first";
    out.commitFile("checkpoint.bin");
    out.open("checkpoint.bin") << "second";
    EXPECT_EQ(readText(m_dir / "checkpoint.bin"), "first");  // until the replacement is committed
    out.commitFile("checkpoint.bin");
    EXPECT_EQ(readText(m_dir / "checkpoint.bin"), "second");
    out.open("summary.json") << "{}";
    out.commit();
    EXPECT_EQ(manifestOf(m_dir)["outputs"], nlohmann::json::array({"checkpoint.bin", "summary.json"}));
    EXPECT_EQ(filesIn(m_dir), (std::set<std::string>{"checkpoint.bin", "summary.json", OutputFiles::kManifestName,
                                                     RunLock::kFileName}));
}

TEST_F(OutputFolder, MisuseIsAProgrammerError) {
    OutputFiles out(m_dir);
    out.open("a.csv");
    EXPECT_THROW(out.open("a.csv"), std::logic_error);
    EXPECT_THROW(out.open("sub/a.csv"), std::logic_error);
    EXPECT_THROW(out.open(OutputFiles::kManifestName), std::logic_error);
    EXPECT_THROW(out.commitFile("b.csv"), std::logic_error);
}

// A full disk, by the file size limit: the writes fail (EFBIG) as they would with ENOSPC. In a
// child process, whose limit and signal disposition go with it.
TEST_F(OutputFolder, FullDiskIsReportedNamingTheFileAndReasonAndLeavesNothing) {
    committedRun(m_dir, {"summary.json"});
    int pipeFds[2];
    ASSERT_EQ(::pipe(pipeFds), 0);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
        std::signal(SIGXFSZ, SIG_IGN);  // the write returns EFBIG instead of killing the process
        const rlimit limit{64 * 1024, 64 * 1024};
        ::setrlimit(RLIMIT_FSIZE, &limit);
        std::string message = "threw nothing";
        std::string atomic = "threw nothing";
        try {
            OutputFiles out(m_dir);
            out.open("summary.json") << "{}";
            out.open("state_t0.csv") << std::string(1 << 20, 'x');
            out.commit();
        } catch (const std::exception& e) {
            message = e.what();
        }
        try {
            writeFileAtomically(m_dir / "checkpoint.bin", std::string(1 << 20, 'x'));
        } catch (const std::exception& e) {
            atomic = e.what();
        }
        const std::string both = message + "\n" + atomic;
        (void)!::write(pipeFds[1], both.data(), both.size());
        ::_exit(0);
    }
    ::close(pipeFds[1]);
    std::string both;
    char buffer[512];
    for (ssize_t n; (n = ::read(pipeFds[0], buffer, sizeof buffer)) > 0;) both.append(buffer, n);
    ::close(pipeFds[0]);
    ::waitpid(child, nullptr, 0);
    const std::string message = both.substr(0, both.find('\n'));
    const std::string atomic = both.substr(both.find('\n') + 1);
    EXPECT_EQ(message, "cannot write " + (m_dir / "state_t0.csv").string() + ": File too large");
    EXPECT_EQ(atomic, "cannot write " + (m_dir / "checkpoint.bin").string() + ": File too large");
    EXPECT_EQ(filesIn(m_dir), (std::set<std::string>{"summary.json", OutputFiles::kManifestName}));
    EXPECT_EQ(readText(m_dir / "summary.json"), "summary.json");
}

TEST_F(OutputFolder, UncreatableFolderIsReportedWithItsPath) {
    fs::create_directories(m_temp.path());
    writeText(m_temp.path() / "plain-file", "not a folder\n");
    const fs::path dir = m_temp.path() / "plain-file" / "out";
    const std::string message = messageOf([&] { OutputFiles out(dir); });
    EXPECT_NE(message.find("cannot create output folder " + dir.string()), std::string::npos) << message;
}

TEST_F(OutputFolder, WriteFileAtomicallyReplacesTheWholeFile) {
    fs::create_directories(m_dir);
    writeFileAtomically(m_dir / "checkpoint.bin", "a long first version");
    writeFileAtomically(m_dir / "checkpoint.bin", "short");
    EXPECT_EQ(readText(m_dir / "checkpoint.bin"), "short");
    EXPECT_EQ(filesIn(m_dir), std::set<std::string>{"checkpoint.bin"});
    const std::string message = messageOf([&] { writeFileAtomically(m_dir / "missing" / "x.bin", "x"); });
    EXPECT_EQ(message, "cannot write " + (m_dir / "missing" / "x.bin").string() + ": No such file or directory");
}

TEST(OutputFilesNames, TemporariesAreDotNameDotTmpDashDigits) {
    EXPECT_TRUE(OutputFiles::isTemporaryName(".timeseries.csv.tmp-1234"));
    EXPECT_TRUE(OutputFiles::isTemporaryName(".crack_frames.old.tmp-7"));
    EXPECT_TRUE(OutputFiles::isTemporaryName("..movie.mp4.tmp-1234.tmp-1234-3"));  // the video encoder's
    EXPECT_FALSE(OutputFiles::isTemporaryName(".notes.tmp-12-"));
    EXPECT_FALSE(OutputFiles::isTemporaryName(".notes.tmp-12-x"));
    EXPECT_FALSE(OutputFiles::isTemporaryName("timeseries.csv.tmp-1234"));  // not hidden
    EXPECT_FALSE(OutputFiles::isTemporaryName(".tmp-1234"));                // no name
    EXPECT_FALSE(OutputFiles::isTemporaryName(".notes.tmp-"));
    EXPECT_FALSE(OutputFiles::isTemporaryName(".notes.tmp-12a"));
    EXPECT_FALSE(OutputFiles::isTemporaryName(".grainreel.lock"));
}

}  // namespace grainreel::app
