// grainreel: event-driven simulations of dense granular flow (Luding et al.), headless.
// The command line: one class per subcommand, which declares its options and runs the tool.
#include "app/bench/Bench.hpp"
#include "app/bench/Compare.hpp"
#include "app/run/SceneBuilder.hpp"
#include "app/run/SceneRunner.hpp"
#include "app/sweep/Sweep.hpp"
#include "app/sweep/Tradeoff.hpp"
#include "scene/SceneParser.hpp"
#include "scene/Schema.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

using namespace grainreel;

namespace {

constexpr int kExitError = 1;    // bad input or a failed run
constexpr int kExitUsage = 2;    // the command line itself: unknown subcommand or option, missing argument
constexpr int kExitStalled = 3;  // the run stopped at a stall; outputs up to it were written

/// A command-line error: the message, the usage line of the (sub)command the arguments reached
/// and where to read more, on stderr.
void printUsageError(const CLI::App& cli, const CLI::ParseError& error) {
    const CLI::App* app = &cli;
    std::string name = "grainreel";
    while (!app->get_subcommands().empty()) {
        app = app->get_subcommands().front();
        name += " " + app->get_name();
    }
    std::fprintf(stderr, "grainreel: %s\n", error.what());
    if (const auto formatter = std::dynamic_pointer_cast<CLI::Formatter>(app->get_formatter()))
        std::fprintf(stderr, "%s", formatter->make_usage(app, name).c_str());
    std::fprintf(stderr, "Run '%s --help' for more information.\n", name.c_str());
}

/// The parser's notes (e.g. the times a shortened run dropped), on stderr.
void printWarnings(const scene::SceneSpec& spec) {
    for (const std::string& warning : spec.warnings) std::fprintf(stderr, "grainreel: warning: %s\n", warning.c_str());
}

/// A subcommand: its constructor declares its options on the command line, which CLI11 fills;
/// execute() then does the work and returns the exit status.
class Command {
public:
    virtual ~Command() = default;
    virtual int execute() = 0;
    /// The file errors are reported against (the scene, the sweep); empty: none.
    virtual std::string subject() const { return {}; }
    bool chosen() const { return m_app->parsed(); }

protected:
    CLI::App* m_app = nullptr;
};

/// SCENE, --set and --quiet, as run, relax and check take them.
struct SceneArguments {
    std::string path;
    std::vector<std::string> sets;
    bool quiet = false;

    void addTo(CLI::App* command) {
        command->add_option("SCENE", path, "Scene file (TOML)")->required();
        command->add_option("--set", sets, "Override a scene key (repeatable)")->allow_extra_args(false);
        command->add_flag("-q,--quiet", quiet, "Print nothing but errors");
    }
    /// The scene with its overrides; its warnings on stderr unless quiet.
    scene::SceneSpec parse() const {
        scene::SceneSpec spec = scene::parseSceneFile(path, scene::parseOverrides(sets));
        if (!quiet) printWarnings(spec);
        return spec;
    }
};

class RunCommand final : public Command {
public:
    RunCommand(CLI::App& cli, app::Interrupts& interrupts) : m_interrupts(interrupts) {
        m_app = cli.add_subcommand("run", "Run a scene and write its outputs");
        m_app->footer(
            "Outputs (in DIR, default out/<scene name>/), written under temporary names and renamed at the end:\n"
            "  scene.resolved.toml  the scene with every default filled in\n"
            "  summary.json         counts, timings, energies, largest overlap, status\n"
            "  timeseries.csv       energies, momentum, collisions, pressure, wall impulses\n"
            "                       every run.sample_interval\n"
            "  state_t<T>.csv       per-particle state at each of run.dump_times (and run.dump_interval)\n"
            "  checkpoint-N.ckpt    what --resume continues from (docs/checkpoints.md)\n"
            "Exit status: 0 done, 1 error (nothing written), 3 stalled (outputs up to the stall),\n"
            "130 / 143 stopped by SIGINT / SIGTERM (outputs up to the stop; a second signal aborts).");
        m_app->add_option("SCENE", m_scene.path, "Scene file (TOML)")->required();
        m_app->add_option("-o,--output", m_outputDir, "Output folder (default: out/<scene name>)");
        m_app
            ->add_option("--set", m_scene.sets,
                         "Override a scene key, e.g. --set material.particle.restitution=0.8 (repeatable)")
            ->allow_extra_args(false);
        m_app->add_flag("-q,--quiet", m_scene.quiet, "Print nothing but errors");
        m_app->add_flag("--resume", m_resume,
                        "Continue from the newest valid checkpoint in the output folder (docs/checkpoints.md); the "
                        "outputs are those of an uninterrupted run");
        m_app->add_option("--relaxed", m_relaxedState,
                          "Start at t = 0 from this relaxed state (written by grainreel relax) instead of relaxing");
        m_app
            ->add_option("--checkpoint-every", m_checkpointEvery,
                         "Also write a checkpoint every MINUTES of wall time (besides run.checkpoint_interval and at "
                         "an interrupt)")
            ->check(CLI::PositiveNumber);
        m_app->add_flag("--no-movies", m_noMovies,
                        "Skip the scene's [[movie]] and [[snapshots]] requests (figures stay), e.g. for timing");
        m_app
            ->add_option("--gl", m_glBackend,
                         "OpenGL backend for pictures: osmesa, egl or auto (default: the scene's [render] backend)")
            ->check(CLI::IsMember({"osmesa", "egl", "auto"}));
    }
    std::string subject() const override { return m_scene.path; }

    int execute() override {
        scene::SceneSpec spec = m_scene.parse();
        if (m_noMovies) {
            spec.movies.clear();
            spec.snapshots.clear();
            // A trajectory's collision count is a picture's: without pictures there is none.
            for (scene::TrajectorySpec& t : spec.trajectories) std::erase(t.fields, scene::TrajectoryField::Collisions);
        }
        app::RunOptions options;
        options.interrupts = &m_interrupts;
        options.resume = m_resume;
        options.checkpointEveryMinutes = m_checkpointEvery;
        options.relaxedState = m_relaxedState;
        options.outputDir = m_outputDir;
        options.progress = app::defaultProgressStyle(m_scene.quiet);
        options.resolvedScene = scene::resolvedSceneToml(spec);
        options.glBackend = m_glBackend;
        const app::RunReport report = app::runScene(spec, options);
        if (report.interruptedBy != 0) {
            std::fprintf(stderr, "grainreel: %s: interrupted at t = %.6g s; outputs so far in %s\n",
                         m_scene.path.c_str(), report.summary["sim_time"].get<double>(),
                         report.outputDir.string().c_str());
            return app::Interrupts::exitStatus(report.interruptedBy);
        }
        if (report.stalled) {
            std::fprintf(stderr, "grainreel: %s: %s\n", m_scene.path.c_str(), report.stallMessage.c_str());
            return kExitStalled;
        }
        if (!m_scene.quiet) printWhereTheOutputsAre(spec, report);
        return 0;
    }

private:
    /// Counts, and where the movies and figures are: the main command's answer.
    static void printWhereTheOutputsAre(const scene::SceneSpec& spec, const app::RunReport& report) {
        std::printf("%s: %s events, %s collisions in %.3g s; outputs in %s\n", spec.name.c_str(),
                    report.summary["events"].dump().c_str(), report.summary["collisions"].dump().c_str(),
                    report.summary["wall_seconds"].get<double>(), report.outputDir.string().c_str());
        std::string movies, pictures;
        for (const auto& name : report.summary["outputs"]) {
            const std::string file = name.get<std::string>();
            const std::string path = (report.outputDir / file).string();
            if (file.size() > 4 && file.ends_with(".mp4"))
                movies += "  " + path + "\n";
            else if (file.size() > 4 && file.ends_with(".png"))
                pictures += "  " + path + "\n";
        }
        if (!movies.empty()) std::printf("movies:\n%s", movies.c_str());
        if (!pictures.empty()) std::printf("figures (PNG; SVG and CSV beside the plots):\n%s", pictures.c_str());
    }

    app::Interrupts& m_interrupts;
    SceneArguments m_scene;
    std::string m_outputDir, m_relaxedState, m_glBackend;
    bool m_resume = false, m_noMovies = false;
    double m_checkpointEvery = 0.0;
};

class RelaxCommand final : public Command {
public:
    RelaxCommand(CLI::App& cli, app::Interrupts& interrupts) : m_interrupts(interrupts) {
        m_app = cli.add_subcommand(
            "relax", "Relax a scene's pile and write its state at t = 0 (a [start] file, and grainreel run --relaxed)");
        m_app->add_option("SCENE", m_scene.path, "Scene file (TOML)")->required();
        m_app->add_option("-o,--output", m_output, "The state's file (CSV; its record beside it as FILE.json)")
            ->required();
        m_app->add_option("--set", m_scene.sets, "Override a scene key (repeatable)")->allow_extra_args(false);
        m_app->add_flag("-q,--quiet", m_scene.quiet, "Print nothing but errors");
    }
    std::string subject() const override { return m_scene.path; }

    int execute() override {
        const scene::SceneSpec spec = m_scene.parse();
        app::RunOptions options;
        options.interrupts = &m_interrupts;
        options.progress = app::defaultProgressStyle(m_scene.quiet);
        const double seconds = app::relaxScene(spec, m_output, options);
        if (!m_scene.quiet)
            std::printf("%s: relaxed in %.3g s; the state at t = 0 is %s\n", spec.name.c_str(), seconds,
                        m_output.c_str());
        return 0;
    }

private:
    app::Interrupts& m_interrupts;
    SceneArguments m_scene;
    std::string m_output;
};

class CheckCommand final : public Command {
public:
    explicit CheckCommand(CLI::App& cli) {
        m_app = cli.add_subcommand("check", "Validate a scene without running it");
        m_scene.addTo(m_app);
    }
    std::string subject() const override { return m_scene.path; }

    int execute() override {
        const scene::SceneSpec spec = m_scene.parse();
        app::initialState(spec);  // the start file and every particle, as a run reads them
        if (!m_scene.quiet) std::printf("%s: valid scene '%s'\n", m_scene.path.c_str(), spec.name.c_str());
        return 0;
    }

private:
    SceneArguments m_scene;
};

/// `grainreel schema`: the scene keys as text or Markdown (scene/Schema.hpp), or docs/scene.md's
/// key tables rewritten (`updateDocs`) or compared (`checkDocs`) between their markers.
int printOrWriteSchema(bool markdown, const std::string& updateDocs, const std::string& checkDocs) {
    if (updateDocs.empty() && checkDocs.empty()) {
        std::fputs((markdown ? scene::schemaMarkdown() : scene::schemaText()).c_str(), stdout);
        return 0;
    }
    const std::string& path = updateDocs.empty() ? checkDocs : updateDocs;
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path + ": cannot read");
    const std::string doc((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::string generated;
    try {
        generated = scene::withSchemaTables(doc);
    } catch (const std::runtime_error& error) {
        throw std::runtime_error(path + ": " + error.what());
    }
    if (!checkDocs.empty()) {
        if (generated == doc) return 0;
        std::size_t at = 0;
        while (at < doc.size() && at < generated.size() && doc[at] == generated[at]) ++at;
        const auto line = 1 + std::count(doc.begin(), doc.begin() + static_cast<std::ptrdiff_t>(at), '\n');
        std::fprintf(stderr,
                     "grainreel: %s:%td: the key tables differ from the schema (src/scene/Schema.cpp); run "
                     "grainreel schema --update-docs %s\n",
                     path.c_str(), line, path.c_str());
        return kExitError;
    }
    if (generated == doc) return 0;
    // Under a temporary name, then renamed: never a half-written page.
    const std::string temporary = path + ".tmp";
    {
        std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
        out << generated;
        if (!out.flush()) throw std::runtime_error(temporary + ": cannot write");
    }
    std::filesystem::rename(temporary, path);
    return 0;
}

class SchemaCommand final : public Command {
public:
    explicit SchemaCommand(CLI::App& cli) {
        m_app = cli.add_subcommand(
            "schema", "Print every scene key: path, type, unit, default, allowed values and meaning (tab-separated)");
        m_app->add_flag("--markdown", m_markdown, "Print docs/scene.md's key tables, each between its markers");
        CLI::Option* update = m_app->add_option(
            "--update-docs", m_updateDocs, "Rewrite the key tables between the schema markers of FILE (docs/scene.md)");
        update->option_text("FILE");
        m_app
            ->add_option(
                "--check-docs", m_checkDocs,
                "Exit 1 when the key tables of FILE differ from the schema's (a test runs it on docs/scene.md)")
            ->option_text("FILE")
            ->excludes(update);
    }
    int execute() override { return printOrWriteSchema(m_markdown, m_updateDocs, m_checkDocs); }

private:
    bool m_markdown = false;
    std::string m_updateDocs, m_checkDocs;
};

class BenchCommand final : public Command {
public:
    explicit BenchCommand(CLI::App& cli) {
        m_app = cli.add_subcommand("bench", "Print engine speed: events/s and collisions/s");
        m_app->add_option("--sizes", m_options.gasSizes, "Elastic-gas sizes N (area fraction 0.5)")->delimiter(',');
        m_app->add_option("--collisions", m_options.collisionsPerParticle,
                          "Measured collisions per particle (after 10 per particle of warm-up)");
        m_app->add_option("--min-collisions", m_options.minimumCollisions, "Measure at least this many collisions");
        m_app->add_option("--scene", m_options.scenePath, "Scene to time (default examples/paper/fig1b.toml)");
        m_app->add_option("--queue", m_options.queue, "Event queue: ladder, tree or both")
            ->check(CLI::IsMember({"ladder", "tree", "both"}));
        m_app->add_flag("--render", m_options.render,
                        "Also time pictures: draw, readback, PNG, encode per 1080p frame, and the paper scene's "
                        "movie end to end");
        m_app->add_option("--render-sizes", m_options.renderSizes, "Disc counts for --render")->delimiter(',');
        m_app->add_flag("--checkpoints", m_options.checkpoints,
                        "Also time checkpoints: the scene's (every 0.01 s, no pictures) and the largest gas's engine");
        m_app
            ->add_option("--drop-rounds", m_options.dropRounds,
                         "Rounds in which the smallest and largest gas run in turns, for their speed ratio (0: none)")
            ->check(CLI::NonNegativeNumber);
        m_app->add_option(
            "--long", m_options.longRunCollisions,
            "Also run this many collisions on an N = 10^4 gas; report energy drift and speed at start and end");
    }
    int execute() override { return app::runBench(m_options); }

private:
    app::BenchOptions m_options;
};

class CompareCommand final : public Command {
public:
    explicit CompareCommand(CLI::App& cli) {
        m_app = cli.add_subcommand(
            "compare",
            "Compare two PNG images (for image regression tests): exit 0 within tolerance, 1 not, 2 on error");
        m_app->add_option("A", m_a, "First PNG")->required();
        m_app->add_option("B", m_b, "Second PNG")->required();
        m_app->add_option("--max-diff", m_maxDiff,
                          "Largest allowed per-pixel difference (max over R, G, B, A; 0-255; default 0)");
        m_app->add_option("--mean-diff", m_meanDiff, "Largest allowed mean per-pixel difference (default 0)");
        m_app->add_option("--diff", m_diff, "Write a picture of the differences here");
        m_app->footer("Metric: per pixel, the largest absolute difference over the channels; the images pass when\n"
                      "they have the same size, max <= --max-diff and mean <= --mean-diff.");
    }
    int execute() override { return app::compareCommand(m_a, m_b, m_maxDiff, m_meanDiff, m_diff); }

private:
    std::string m_a, m_b, m_diff;
    int m_maxDiff = 0;
    double m_meanDiff = 0.0;
};

/// The Slurm options of sweep and tradeoff (docs/sweep.md, "Slurm").
void addSlurmOptions(CLI::App* command, app::SlurmOptions& slurm) {
    command->add_flag("--slurm", slurm.enabled, "Submit the runs as a Slurm job array, and a gather job after it");
    command->add_option("--partition", slurm.partition, "Slurm partition");
    command->add_option("--time", slurm.time, "Slurm time limit of a run, e.g. 2:00:00");
    command->add_option("--mem", slurm.mem, "Slurm memory of a run, e.g. 2G");
    command->add_option("--array-max", slurm.arrayMax, "Runs at once on Slurm (the array's % limit)")
        ->check(CLI::PositiveNumber);
    command->add_option("--sbatch-arg", slurm.sbatchArgs, "An argument passed to sbatch as it is (repeatable)")
        ->allow_extra_args(false);
    command->add_flag("--dry-run", slurm.dryRun,
                      "With --slurm: print the batch scripts and sbatch lines, submit nothing");
}

/// This executable, for the child processes of sweeps and studies.
std::string selfExecutable() { return std::filesystem::read_symlink("/proc/self/exe").string(); }

class SweepCommand final : public Command {
public:
    SweepCommand(CLI::App& cli, app::Interrupts& interrupts) : m_interrupts(interrupts) {
        m_app = cli.add_subcommand(
            "sweep", "Run a scene over a grid of parameters and seeds, on all cores or on Slurm (docs/sweep.md)");
        m_app
            ->add_option("TARGET", m_options.target,
                         "Scene or sweep file; with --resume, --status, --task, --gather: the sweep's DIR")
            ->required();
        m_app
            ->add_option("--grid", m_grid,
                         "KEY=V1,V2,... an axis (repeatable; the product of the axes, or zipped with --zip)")
            ->allow_extra_args(false);
        m_app->add_flag("--zip", m_options.zip, "The axes vary together (each the same number of values)");
        m_app->add_option("--seeds", m_options.seeds, "Seeds of every point, e.g. 1-8 or 1,3,5 (default 1)");
        m_app->add_option("-o,--output", m_options.outputDir, "Sweep folder (default out/sweep)");
        m_app->add_option("--set", m_options.sets, "Override a scene key in every run (repeatable)")
            ->allow_extra_args(false);
        m_app
            ->add_option("--pictures", m_options.pictures,
                         "Which runs render movies and strips: none (default), first-seed, all")
            ->check(CLI::IsMember({"none", "first-seed", "all"}));
        m_app->add_option("--jobs", m_options.jobs, "Runs at once (default: every core)")->check(CLI::PositiveNumber);
        m_app->add_flag("--resume", m_options.resume,
                        "Go on with the sweep in DIR: complete runs are skipped, interrupted ones resumed");
        m_app->add_flag("--retry-failed", m_options.retryFailed, "Run failed runs again");
        m_app->add_flag("--status", m_options.status, "Print the counts of DIR's runs and each failure's reason");
        m_app->add_option("--task", m_options.task,
                          "Run the sweep's runs I[,J,...] only, one after another (a Slurm array task)");
        m_app
            ->add_option("--runs-per-task", m_options.runsPerTask,
                         "With --slurm: runs an array task runs, one after another (default 1)")
            ->check(CLI::PositiveNumber);
        m_app
            ->add_option("--relax-task", m_options.relaxTask,
                         "Relax the sweep's K-th preparation only (a Slurm array task)")
            ->check(CLI::NonNegativeNumber);
        m_app->add_flag("--gather", m_options.gather, "Write DIR/sweep.csv from the runs there");
        m_app->add_flag("-q,--quiet", m_options.quiet, "Print nothing but errors");
        m_app->add_flag("--no-shared-relax", m_noSharedRelax,
                        "Relax every run on its own (the results are the same; for measuring what sharing saves)");
        addSlurmOptions(m_app, m_options.slurm);
    }
    std::string subject() const override { return m_options.target; }

    int execute() override {
        for (const std::string& text : m_grid) m_options.axes.push_back(app::parseSweepAxis(text));
        m_options.sharedRelaxation = !m_noSharedRelax;
        return app::runSweep(m_options, selfExecutable(), &m_interrupts);
    }

private:
    app::Interrupts& m_interrupts;
    app::SweepOptions m_options;
    std::vector<std::string> m_grid;
    bool m_noSharedRelax = false;
};

class TradeoffCommand final : public Command {
public:
    explicit TradeoffCommand(CLI::App& cli) {
        m_app = cli.add_subcommand("tradeoff",
                                   "Measure a speed/accuracy knob: run a scene at several settings over several seeds");
        m_app->add_option("SCENE", m_options.scenePath, "Scene file (TOML)")->required();
        m_app
            ->add_option("--vary", m_vary,
                         "KEY=V1,V2,... the scene key and its settings (TOML values); repeat to vary several keys "
                         "together (zipped), e.g. movie.width and movie.height")
            ->required()
            ->allow_extra_args(false);
        m_app->add_option("--seeds", m_options.seeds, "Seeds to repeat each setting with (default 1,2,3)")
            ->delimiter(',');
        m_app->add_option("--reference", m_options.reference, "Index of the reference setting in --vary (default 0)");
        m_app->add_option("-o,--output", m_options.outputDir, "Output folder (default out/tradeoff-KEY)");
        m_app->add_option("--set", m_options.sets, "Further overrides for every run (repeatable)")
            ->allow_extra_args(false);
        m_app
            ->add_option("--jobs", m_options.jobs,
                         "Runs at once, each a process of its own (default 1: wall seconds then measure one run "
                         "alone)")
            ->check(CLI::PositiveNumber);
        m_app->add_option("--task", m_options.task, "Run the study's run I only (a Slurm array task)")
            ->check(CLI::NonNegativeNumber);
        m_app->add_flag("--gather", m_options.gather, "Compare the runs already in the output folder; run none");
        addSlurmOptions(m_app, m_options.slurm);
        m_app->add_flag("--keep-movies", m_options.keepPictures,
                        "Keep the scene's movies and snapshot strips (implied when a picture key is varied)");
        m_app->footer(
            "Physics knobs (any --set key). Cost: wall seconds, events, collisions, peak memory (each run is its\n"
            "own process), output bytes. Error: centre-of-mass height and velocity and the pile's bottom over\n"
            "time, the K(z) and pp(z) profiles of the scene's figures, energy dissipated, crack count and\n"
            "heights against the reference setting, each beside the reference's seed-to-seed spread.\n"
            "Picture knobs (movie.KEY, movie[i].KEY, snapshots.KEY, snapshots[i].KEY): cost is wall and CPU\n"
            "seconds and bytes per picture; error is the PSNR and largest difference of every frame against\n"
            "the reference setting's lossless frames of the same seed (runs are bit-identical).\n"
            "Writes tradeoff.csv, tradeoff.md and pareto.png/.svg.");
    }
    std::string subject() const override { return m_options.scenePath; }

    int execute() override {
        for (const std::string& text : m_vary) m_options.vary.push_back(variedKey(text));
        return app::runTradeoff(m_options, selfExecutable());
    }

private:
    /// "KEY=V1,V2,...": the key and its settings.
    static app::VariedKey variedKey(const std::string& text) {
        const auto eq = text.find('=');
        if (eq == std::string::npos || eq == 0) throw std::invalid_argument("--vary wants KEY=V1,V2,...");
        app::VariedKey v{text.substr(0, eq), {}};
        std::istringstream values(text.substr(eq + 1));
        for (std::string item; std::getline(values, item, ',');) v.values.push_back(item);
        if (v.values.empty()) throw std::invalid_argument("--vary " + v.key + ": no values after '='");
        return v;
    }

    app::TradeoffOptions m_options;
    std::vector<std::string> m_vary;
};

/// Runs the chosen command; bad input ends in one message on stderr that names the file, and exit 1.
int execute(Command& command) {
    const std::string subject = command.subject();
    try {
        return command.execute();
    } catch (const scene::SceneError& e) {
        for (const std::string& p : e.problems()) std::fprintf(stderr, "%s\n", p.c_str());
        std::fprintf(stderr, "grainreel: %zu problem%s in %s\n", e.problems().size(),
                     e.problems().size() == 1 ? "" : "s", subject.c_str());
    } catch (const std::exception& e) {
        // Named once: a message that starts with the file already names it.
        const std::string message = e.what();
        const bool named = subject.empty() || message.starts_with(subject + ":");
        std::fprintf(stderr, "grainreel: %s%s%s\n", named ? "" : subject.c_str(), named ? "" : ": ", message.c_str());
    }
    return kExitError;
}

}  // namespace

int main(int argc, char** argv) {
    // Before any other thread: they all inherit its signal mask (app/Interrupts.hpp).
    app::Interrupts interrupts;
    CLI::App cli{"grainreel: event-driven (ED) hard-sphere simulations of dense granular flow,\n"
                 "after Luding, Duran, Clement & Rajchenbach. Scenes are TOML files (docs/scene.md)."};
    cli.require_subcommand(1);
    cli.footer("Examples:\n"
               "  grainreel run examples/paper/fig1b.toml\n"
               "  grainreel run SCENE [-o DIR] [--set key.path=value]... [--quiet]\n"
               "  grainreel check SCENE --set material.particle.restitution=0.8\n"
               "  grainreel bench --sizes 1000,10000\n"
               "  grainreel schema --markdown\n"
               "'grainreel run --help' lists the outputs; docs/scene.md every scene key.");
    cli.set_version_flag("--version", "grainreel " GRAINREEL_VERSION);

    // In the order `grainreel --help` lists them.
    std::vector<std::unique_ptr<Command>> commands;
    commands.push_back(std::make_unique<RunCommand>(cli, interrupts));
    commands.push_back(std::make_unique<RelaxCommand>(cli, interrupts));
    commands.push_back(std::make_unique<CheckCommand>(cli));
    commands.push_back(std::make_unique<SchemaCommand>(cli));
    commands.push_back(std::make_unique<BenchCommand>(cli));
    commands.push_back(std::make_unique<CompareCommand>(cli));
    commands.push_back(std::make_unique<SweepCommand>(cli, interrupts));
    commands.push_back(std::make_unique<TradeoffCommand>(cli));

    try {
        cli.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return cli.exit(e);  // --help, --version
        // CLI11's own codes (106 and others) would leak out; README promises 2 for every usage error.
        printUsageError(cli, e);
        return kExitUsage;
    }
    for (const auto& command : commands)
        if (command->chosen()) return execute(*command);
    return 0;
}
