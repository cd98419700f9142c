#pragma once
/// A run's output folder. One run at a time writes there (RunLock). Outputs are written under
/// temporary names (".NAME.tmp-PID") and renamed into place when the run is complete, so a
/// failed run (bad input, full disk, crash) leaves nothing half-written behind. A completed run
/// leaves only its own outputs: it removes the outputs of an earlier run that it did not write,
/// keeps files grainreel did not write and names them in a warning.
///
/// Which files are grainreel's is recorded in DIR/.grainreel-manifest.json, rewritten
/// atomically at every commit:
///
///     {"format": "grainreel output manifest", "version": 1, "pid": 1234,
///      "started": "2025-06-01T12:00:03Z", "written": "2025-06-01T12:04:41Z",
///      "complete": true, "outputs": ["scene.resolved.toml", "timeseries.csv", ...]}
///
/// "complete" is false while a run is under way (after commitFile, or during commit); the list
/// then also holds the earlier run's outputs, so that every file grainreel put in the folder is
/// listed at every moment, whenever the run stops.

#include "app/RunLock.hpp"

#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace grainreel::app {

/// Writes bytes to path atomically: to ".NAME.tmp-PID" beside it, fsynced, renamed over path,
/// then the folder fsynced. path then holds its old or its new content, never a mix, even after
/// a crash or a power cut. Throws std::runtime_error naming path and the system's reason (e.g.
/// "No space left on device"); the temporary is removed then.
void writeFileAtomically(const std::filesystem::path& path, std::string_view bytes);
/// The whole of a file's bytes; empty if it cannot be read.
std::string readFile(const std::filesystem::path& path);

class OutputFiles {
public:
    /// The manifest's name inside the folder.
    static constexpr const char* kManifestName = ".grainreel-manifest.json";

    /// Creates dir (and parents), locks it for this object's lifetime, removes the temporaries a
    /// killed earlier run left there (no other run can be writing them: the lock is ours) and
    /// reads the earlier run's manifest. Throws std::runtime_error naming the folder if it cannot
    /// be created or another run holds it.
    explicit OutputFiles(std::filesystem::path dir);
    /// Without commit(): removes the temporaries of everything not committed; the files put in
    /// place by commitFile stay, listed in the manifest.
    ~OutputFiles();
    OutputFiles(const OutputFiles&) = delete;
    OutputFiles& operator=(const OutputFiles&) = delete;

    const std::filesystem::path& dir() const { return m_dir; }

    /// Opens dir/name for writing, under a temporary name until commit() or commitFile(name).
    /// name is a plain file name (no '/'). Don't close the stream: commit does, and checks it.
    /// A name already committed may be opened again, to replace it (a checkpoint); a name open
    /// and not committed may not.
    std::ofstream& open(const std::string& name);

    /// A temporary path for dir/name that someone else writes (a movie, a folder of frames);
    /// renamed into place by commit() or commitFile(name), removed if the run fails.
    std::filesystem::path reservePath(const std::string& name, bool directory = false);

    /// Puts dir/name in place now, before the other outputs (a state dump written when it
    /// happens, a checkpoint): checks and closes it, fsyncs it, renames it and fsyncs the folder.
    /// It is listed in the manifest from then on, and stays if the run later fails. Throws
    /// std::runtime_error naming the file and the system's reason; std::logic_error if name is
    /// not open or reserved.
    void commitFile(const std::string& name);

    /// What has been written to dir/name (open, not yet committed) so far: a checkpoint keeps
    /// the rows of a time series written during the run.
    std::string writtenSoFar(const std::string& name);

    /// Takes dir/name, already in place (an earlier run's checkpoint, movie part or state dump
    /// that a resumed run continues from), as one of this run's outputs. False if it is missing.
    bool adopt(const std::string& name);

    /// Lists dir/name as one of this run's outputs that another thread puts in place itself
    /// (a movie part, renamed into place by the render thread before commit() returns).
    void expect(const std::string& name);

    /// Removes dir/name, committed by this run (an older checkpoint), and unlists it.
    void removeCommitted(const std::string& name);

    /// Forgets an output that will not be written after all (a movie that got no frame), and
    /// removes its temporary.
    void discard(const std::string& name);

    /// Closes every file, checks that each was written in full (else throws, naming the file
    /// and the system's reason, e.g. "No space left on device"), fsyncs them, renames them into
    /// place, removes the earlier run's outputs this run did not write and writes the manifest.
    void commit();

    /// What the user should hear about that did not stop the run, one line each, without a
    /// trailing newline: an unreadable earlier manifest; after commit(), the files not written by
    /// grainreel that were left in place ("DIR: 2 files not written by grainreel left in place:
    /// notes.txt, plot.py"), and any earlier output that could not be removed.
    const std::vector<std::string>& warnings() const { return m_warnings; }

    /// Whether name has the form of an output's temporary: ".NAME.tmp-PID", PID all digits.
    static bool isTemporaryName(std::string_view name);

private:
    /// A buffer that keeps the reason its first write failed: std::ofstream only says that one did.
    class CheckedFileBuf : public std::filebuf {
    public:
        int error() const { return m_error; }

    protected:
        int_type overflow(int_type c) override;
        std::streamsize xsputn(const char* text, std::streamsize count) override;
        int sync() override;

    private:
        void note();
        int m_error = 0;
    };

    struct Entry {
        std::string name;
        std::filesystem::path temporary;         ///< empty once committed
        std::unique_ptr<CheckedFileBuf> buffer;  ///< null for a reserved path and once closed
        std::unique_ptr<std::ofstream> stream;   ///< writes to buffer; destroyed before it
        bool committed = false;
        bool replacing = false;  ///< reopened after commitFile: a committed version is in place
    };

    Entry& newEntry(const std::string& name, const char* caller);
    std::filesystem::path temporaryFor(const std::string& name) const;
    void forget(Entry& e);
    void finish(Entry& e);
    void moveIntoPlace(Entry& e);
    void writeManifest(bool complete, const std::vector<std::string>& outputs);
    std::vector<std::string> committedNames() const;
    void removeEarlierOutputs(const std::vector<std::string>& kept);
    void noteForeignFiles(const std::vector<std::string>& ours);
    std::runtime_error failure(const std::string& name, const std::string& reason) const;

    std::filesystem::path m_dir;
    RunLock m_lock;
    std::vector<std::string> m_earlier;  ///< the outputs in the earlier manifest
    std::vector<Entry> m_entries;
    std::vector<std::string> m_warnings;
    bool m_committed = false;
};

}  // namespace grainreel::app
