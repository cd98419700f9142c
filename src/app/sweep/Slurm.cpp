#include "app/sweep/Slurm.hpp"

#include "app/OutputFiles.hpp"
#include "app/sweep/Processes.hpp"

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include <unistd.h>

namespace grainreel::app {

namespace fs = std::filesystem;

namespace {

/// Where a program is on PATH, or empty.
std::string onPath(const std::string& program) {
    const char* path = std::getenv("PATH");
    std::istringstream dirs(path ? path : "");
    for (std::string d; std::getline(dirs, d, ':');)
        if (!d.empty() && ::access((fs::path(d) / program).c_str(), X_OK) == 0) return (fs::path(d) / program).string();
    return "";
}

std::string lastLineOf(const std::string& text) {
    std::istringstream lines(text);
    std::string last;
    for (std::string line; std::getline(lines, line);)
        if (!line.empty()) last = line;
    return last;
}

}  // namespace

std::string shellQuoted(const std::string& text) {
    std::string quoted = "'";
    for (char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return quoted + "'";
}

SlurmSubmitter::SlurmSubmitter(fs::path folder, SlurmOptions options)
    : m_folder(fs::absolute(folder)), m_options(std::move(options)) {
    if (m_options.dryRun) return;
    m_sbatch = onPath("sbatch");
    if (m_sbatch.empty())
        throw std::runtime_error("--slurm: sbatch not found on PATH (Slurm's client, Debian package slurm-client)");
}

std::string SlurmSubmitter::submit(const std::string& what, const std::string& name, const std::string& output,
                                   const std::string& comment, const std::string& command, const std::string& array,
                                   const std::vector<std::string>& afterAny, const std::string& setup) {
    std::string script = "#!/bin/bash\n";
    const auto directive = [&script](const std::string& line) { script += "#SBATCH " + line + "\n"; };
    if (!m_options.partition.empty()) directive("--partition=" + m_options.partition);
    if (!m_options.time.empty()) directive("--time=" + m_options.time);
    if (!m_options.mem.empty()) directive("--mem=" + m_options.mem);
    directive("--job-name=grainreel-" + name);
    directive("--output=" + (m_folder / output).string());
    script += "# " + comment + "\n" + setup + "exec " + command + "\n";

    const fs::path file = m_folder / (name + ".sbatch");
    std::vector<std::string> line{m_options.dryRun ? "sbatch" : m_sbatch, "--parsable"};
    if (!array.empty()) {
        std::string option = "--array=" + array;
        if (m_options.arrayMax > 0) option.append("%").append(std::to_string(m_options.arrayMax));
        line.push_back(option);
    }
    if (!afterAny.empty()) {
        std::string jobs;
        for (const std::string& job : afterAny) jobs += (jobs.empty() ? "" : ":") + job;
        line.push_back("--dependency=afterany:" + jobs);
    }
    if (!array.empty()) line.insert(line.end(), m_options.sbatchArgs.begin(), m_options.sbatchArgs.end());
    line.push_back(file.string());

    if (m_options.dryRun) {
        std::string shown;
        for (const std::string& word : line) shown += (shown.empty() ? "" : " ") + word;
        std::printf("# %s\n%s%s\n\n", file.string().c_str(), script.c_str(), shown.c_str());
        return "<" + what + ">";
    }
    fs::create_directories(m_folder);
    writeFileAtomically(file, script);
    const fs::path answer = m_folder / "sbatch.out";
    const ChildResult r = runChild(line, answer);
    const std::string text = readFile(answer);
    if (r.exitStatus != 0)
        throw std::runtime_error("sbatch refused the " + what + " (exit " + std::to_string(r.exitStatus) +
                                 "): " + lastLineOf(text));
    return text.substr(0, text.find_first_of(";\n"));
}

}  // namespace grainreel::app
