#pragma once
/// Output files written under temporary names and renamed together when the run is complete,
/// so a failed run (bad input, full disk, crash) leaves nothing half-written behind.

#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

namespace grainreel::app {

class OutputFiles {
public:
    /// Creates dir (and parents). Throws std::runtime_error naming the folder if it cannot.
    explicit OutputFiles(std::filesystem::path dir);
    ~OutputFiles();
    OutputFiles(const OutputFiles&) = delete;
    OutputFiles& operator=(const OutputFiles&) = delete;

    const std::filesystem::path& dir() const { return m_dir; }

    /// Opens dir/name for writing, under a temporary name until commit().
    std::ofstream& open(const std::string& name);

    /// A temporary path for dir/name that someone else writes (a movie, a folder of frames);
    /// renamed into place by commit(), removed if the run fails.
    std::filesystem::path reservePath(const std::string& name, bool directory = false);

    /// Closes dir/name, opened with open(), and renames it into place now (a state dump taken
    /// during the run): a run that fails later keeps it. Throws like commit().
    void commitFile(const std::string& name);

    /// Forgets an output that will not be written after all (a movie that got no frame), and
    /// removes its temporary.
    void discard(const std::string& name);

    /// Closes every file, checks that each was written in full (else throws, naming the file
    /// and the system's reason, e.g. "No space left on device") and renames them into place.
    void commit();

private:
    struct Entry;
    void close(Entry& e);
    void rename(Entry& e);
    struct Entry {
        std::string name;
        std::filesystem::path temporary;
        std::unique_ptr<std::ofstream> stream;  ///< null for a reserved path
        bool committed = false;                 ///< renamed into place already (commitFile)
    };
    std::filesystem::path m_dir;
    std::vector<Entry> m_entries;
    bool m_committed = false;
};

} // namespace grainreel::app
