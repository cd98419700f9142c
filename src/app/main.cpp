// grainreel: event-driven simulations of dense granular flow (Luding et al.), headless.
#include "app/bench/Bench.hpp"
#include "app/sweep/Sweep.hpp"
#include "app/bench/Compare.hpp"
#include "app/sweep/Tradeoff.hpp"
#include "app/run/SceneBuilder.hpp"
#include "app/run/SceneRunner.hpp"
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
#include <iostream>
#include <string>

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

/// `grainreel schema`: the scene keys as text or Markdown (scene/Schema.hpp), or docs/scene.md's
/// key tables rewritten (`updateDocs`) or compared (`checkDocs`) between their markers.
int schemaCommand(bool markdown, const std::string& updateDocs, const std::string& checkDocs) {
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

    std::string scenePath, outputDir;
    std::vector<std::string> sets;
    bool quiet = false;

    CLI::App* run = cli.add_subcommand("run", "Run a scene and write its outputs");
    run->footer("Outputs (in DIR, default out/<scene name>/), written under temporary names and renamed at the end:\n"
                "  scene.resolved.toml  the scene with every default filled in\n"
                "  summary.json         counts, timings, energies, largest overlap, status\n"
                "  timeseries.csv       energies, momentum, collisions, pressure, wall impulses\n"
                "                       every run.sample_interval\n"
                "  state_t<T>.csv       per-particle state at each of run.dump_times (and run.dump_interval)\n"
                "  checkpoint-N.ckpt    what --resume continues from (docs/checkpoints.md)\n"
                "Exit status: 0 done, 1 error (nothing written), 3 stalled (outputs up to the stall),\n"
                "130 / 143 stopped by SIGINT / SIGTERM (outputs up to the stop; a second signal aborts).");
    run->add_option("SCENE", scenePath, "Scene file (TOML)")->required();
    run->add_option("-o,--output", outputDir, "Output folder (default: out/<scene name>)");
    run->add_option("--set", sets, "Override a scene key, e.g. --set material.particle.restitution=0.8 (repeatable)")
        ->allow_extra_args(false);
    run->add_flag("-q,--quiet", quiet, "Print nothing but errors");
    bool resume = false;
    run->add_flag("--resume", resume,
                  "Continue from the newest valid checkpoint in the output folder (docs/checkpoints.md); the outputs "
                  "are those of an uninterrupted run");
    std::string relaxedState;
    run->add_option("--relaxed", relaxedState,
                    "Start at t = 0 from this relaxed state (written by grainreel relax) instead of relaxing");
    double checkpointEvery = 0.0;
    run->add_option("--checkpoint-every", checkpointEvery,
                    "Also write a checkpoint every MINUTES of wall time (besides run.checkpoint_interval and at an "
                    "interrupt)")
        ->check(CLI::PositiveNumber);
    bool noMovies = false;
    run->add_flag("--no-movies", noMovies,
                  "Skip the scene's [[movie]] and [[snapshots]] requests (figures stay), e.g. for timing");
    std::string glBackend;
    run->add_option("--gl", glBackend,
                    "OpenGL backend for pictures: osmesa, egl or auto (default: the scene's [render] backend)")
        ->check(CLI::IsMember({"osmesa", "egl", "auto"}));

    std::string relaxOutput;
    CLI::App* relaxCmd = cli.add_subcommand(
        "relax", "Relax a scene's pile and write its state at t = 0 (a [start] file, and grainreel run --relaxed)");
    relaxCmd->add_option("SCENE", scenePath, "Scene file (TOML)")->required();
    relaxCmd->add_option("-o,--output", relaxOutput, "The state's file (CSV; its record beside it as FILE.json)")
        ->required();
    relaxCmd->add_option("--set", sets, "Override a scene key (repeatable)")->allow_extra_args(false);
    relaxCmd->add_flag("-q,--quiet", quiet, "Print nothing but errors");

    CLI::App* check = cli.add_subcommand("check", "Validate a scene without running it");
    check->add_option("SCENE", scenePath, "Scene file (TOML)")->required();
    check->add_option("--set", sets, "Override a scene key (repeatable)")->allow_extra_args(false);
    check->add_flag("-q,--quiet", quiet, "Print nothing but errors");

    bool schemaMarkdown = false;
    std::string updateDocs, checkDocs;
    CLI::App* schemaCmd = cli.add_subcommand(
        "schema", "Print every scene key: path, type, unit, default, allowed values and meaning (tab-separated)");
    schemaCmd->add_flag("--markdown", schemaMarkdown, "Print docs/scene.md's key tables, each between its markers");
    CLI::Option* updateOption = schemaCmd->add_option(
        "--update-docs", updateDocs, "Rewrite the key tables between the schema markers of FILE (docs/scene.md)");
    updateOption->option_text("FILE");
    schemaCmd
        ->add_option("--check-docs", checkDocs,
                     "Exit 1 when the key tables of FILE differ from the schema's (a test runs it on docs/scene.md)")
        ->option_text("FILE")
        ->excludes(updateOption);

    app::BenchOptions bench;
    CLI::App* benchCmd = cli.add_subcommand("bench", "Print engine speed: events/s and collisions/s");
    benchCmd->add_option("--sizes", bench.gasSizes, "Elastic-gas sizes N (area fraction 0.5)")->delimiter(',');
    benchCmd->add_option("--collisions", bench.collisionsPerParticle,
                         "Measured collisions per particle (after 10 per particle of warm-up)");
    benchCmd->add_option("--min-collisions", bench.minimumCollisions, "Measure at least this many collisions");
    benchCmd->add_option("--scene", bench.scenePath, "Scene to time (default examples/paper/fig1b.toml)");
    benchCmd->add_option("--queue", bench.queue, "Event queue: ladder, tree or both")
        ->check(CLI::IsMember({"ladder", "tree", "both"}));
    benchCmd->add_flag(
        "--render", bench.render,
        "Also time pictures: draw, readback, PNG, encode per 1080p frame, and the paper scene's movie end to end");
    benchCmd->add_option("--render-sizes", bench.renderSizes, "Disc counts for --render")->delimiter(',');
    benchCmd->add_flag("--checkpoints", bench.checkpoints,
                       "Also time checkpoints: the scene's (every 0.01 s, no pictures) and the largest gas's engine");
    benchCmd
        ->add_option("--drop-rounds", bench.dropRounds,
                     "Rounds in which the smallest and largest gas run in turns, for their speed ratio (0: none)")
        ->check(CLI::NonNegativeNumber);
    benchCmd->add_option(
        "--long", bench.longRunCollisions,
        "Also run this many collisions on an N = 10^4 gas; report energy drift and speed at start and end");

    std::string compareA, compareB, compareDiff;
    int compareMaxDiff = 0;
    double compareMeanDiff = 0.0;
    CLI::App* compare = cli.add_subcommand(
        "compare", "Compare two PNG images (for image regression tests): exit 0 within tolerance, 1 not, 2 on error");
    compare->add_option("A", compareA, "First PNG")->required();
    compare->add_option("B", compareB, "Second PNG")->required();
    compare->add_option("--max-diff", compareMaxDiff,
                        "Largest allowed per-pixel difference (max over R, G, B, A; 0-255; default 0)");
    compare->add_option("--mean-diff", compareMeanDiff, "Largest allowed mean per-pixel difference (default 0)");
    compare->add_option("--diff", compareDiff, "Write a picture of the differences here");
    compare->footer("Metric: per pixel, the largest absolute difference over the channels; the images pass when\n"
                    "they have the same size, max <= --max-diff and mean <= --mean-diff.");

    app::SweepOptions sweep;
    std::vector<std::string> grid;
    CLI::App* sweepCmd = cli.add_subcommand(
        "sweep", "Run a scene over a grid of parameters and seeds, on all cores or on Slurm (docs/sweep.md)");
    sweepCmd
        ->add_option("TARGET", sweep.target,
                     "Scene or sweep file; with --resume, --status, --task, --gather: the sweep's DIR")
        ->required();
    sweepCmd
        ->add_option("--grid", grid,
                     "KEY=V1,V2,... an axis (repeatable; the product of the axes, or zipped with --zip)")
        ->allow_extra_args(false);
    sweepCmd->add_flag("--zip", sweep.zip, "The axes vary together (each the same number of values)");
    sweepCmd->add_option("--seeds", sweep.seeds, "Seeds of every point, e.g. 1-8 or 1,3,5 (default 1)");
    sweepCmd->add_option("-o,--output", sweep.outputDir, "Sweep folder (default out/sweep)");
    sweepCmd->add_option("--set", sweep.sets, "Override a scene key in every run (repeatable)")
        ->allow_extra_args(false);
    sweepCmd
        ->add_option("--pictures", sweep.pictures,
                     "Which runs render movies and strips: none (default), first-seed, all")
        ->check(CLI::IsMember({"none", "first-seed", "all"}));
    sweepCmd->add_option("--jobs", sweep.jobs, "Runs at once (default: every core)")->check(CLI::PositiveNumber);
    sweepCmd->add_flag("--resume", sweep.resume,
                       "Go on with the sweep in DIR: complete runs are skipped, interrupted ones resumed");
    sweepCmd->add_flag("--retry-failed", sweep.retryFailed, "Run failed runs again");
    sweepCmd->add_flag("--status", sweep.status, "Print the counts of DIR's runs and each failure's reason");
    sweepCmd->add_option("--task", sweep.task,
                         "Run the sweep's runs I[,J,...] only, one after another (a Slurm array task)");
    sweepCmd
        ->add_option("--runs-per-task", sweep.runsPerTask,
                     "With --slurm: runs an array task runs, one after another (default 1)")
        ->check(CLI::PositiveNumber);
    sweepCmd
        ->add_option("--relax-task", sweep.relaxTask, "Relax the sweep's K-th preparation only (a Slurm array task)")
        ->check(CLI::NonNegativeNumber);
    sweepCmd->add_flag("--gather", sweep.gather, "Write DIR/sweep.csv from the runs there");
    sweepCmd->add_flag("-q,--quiet", sweep.quiet, "Print nothing but errors");
    bool noSharedRelax = false;
    sweepCmd->add_flag("--no-shared-relax", noSharedRelax,
                       "Relax every run on its own (the results are the same; for measuring what sharing saves)");
    addSlurmOptions(sweepCmd, sweep.slurm);

    app::TradeoffOptions tradeoff;
    std::vector<std::string> vary;
    CLI::App* tradeoffCmd = cli.add_subcommand(
        "tradeoff", "Measure a speed/accuracy knob: run a scene at several settings over several seeds");
    tradeoffCmd->add_option("SCENE", tradeoff.scenePath, "Scene file (TOML)")->required();
    tradeoffCmd
        ->add_option("--vary", vary,
                     "KEY=V1,V2,... the scene key and its settings (TOML values); repeat to vary several keys "
                     "together (zipped), e.g. movie.width and movie.height")
        ->required()
        ->allow_extra_args(false);
    tradeoffCmd->add_option("--seeds", tradeoff.seeds, "Seeds to repeat each setting with (default 1,2,3)")
        ->delimiter(',');
    tradeoffCmd->add_option("--reference", tradeoff.reference, "Index of the reference setting in --vary (default 0)");
    tradeoffCmd->add_option("-o,--output", tradeoff.outputDir, "Output folder (default out/tradeoff-KEY)");
    tradeoffCmd->add_option("--set", tradeoff.sets, "Further overrides for every run (repeatable)")
        ->allow_extra_args(false);
    tradeoffCmd
        ->add_option("--jobs", tradeoff.jobs,
                     "Runs at once, each a process of its own (default 1: wall seconds then measure one run alone)")
        ->check(CLI::PositiveNumber);
    tradeoffCmd->add_option("--task", tradeoff.task, "Run the study's run I only (a Slurm array task)")
        ->check(CLI::NonNegativeNumber);
    tradeoffCmd->add_flag("--gather", tradeoff.gather, "Compare the runs already in the output folder; run none");
    addSlurmOptions(tradeoffCmd, tradeoff.slurm);
    tradeoffCmd->add_flag("--keep-movies", tradeoff.keepPictures,
                          "Keep the scene's movies and snapshot strips (implied when a picture key is varied)");
    tradeoffCmd->footer(
        "Physics knobs (any --set key). Cost: wall seconds, events, collisions, peak memory (each run is its\n"
        "own process), output bytes. Error: centre-of-mass height and velocity and the pile's bottom over\n"
        "time, the K(z) and pp(z) profiles of the scene's figures, energy dissipated, crack count and\n"
        "heights against the reference setting, each beside the reference's seed-to-seed spread.\n"
        "Picture knobs (movie.KEY, movie[i].KEY, snapshots.KEY, snapshots[i].KEY): cost is wall and CPU\n"
        "seconds and bytes per picture; error is the PSNR and largest difference of every frame against\n"
        "the reference setting's lossless frames of the same seed (runs are bit-identical).\n"
        "Writes tradeoff.csv, tradeoff.md and pareto.png/.svg.");

    try {
        cli.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return cli.exit(e);  // --help, --version
        // CLI11's own codes (106 and others) would leak out; README promises 2 for every usage error.
        printUsageError(cli, e);
        return kExitUsage;
    }

    try {
        if (*check) {
            const scene::SceneSpec spec = scene::parseSceneFile(scenePath, scene::parseOverrides(sets));
            if (!quiet) printWarnings(spec);  // --quiet: nothing but errors
            app::initialState(spec);          // the start file and every particle, as a run reads them
            if (!quiet) std::printf("%s: valid scene '%s'\n", scenePath.c_str(), spec.name.c_str());
            return 0;
        }
        if (*run) {
            scene::SceneSpec spec = scene::parseSceneFile(scenePath, scene::parseOverrides(sets));
            if (!quiet) printWarnings(spec);  // --quiet: nothing but errors
            if (noMovies) {
                spec.movies.clear();
                spec.snapshots.clear();
                // A trajectory's collision count is a picture's: without pictures there is none.
                for (scene::TrajectorySpec& t : spec.trajectories)
                    std::erase(t.fields, scene::TrajectoryField::Collisions);
            }
            app::RunOptions options;
            options.interrupts = &interrupts;
            options.resume = resume;
            options.checkpointEveryMinutes = checkpointEvery;
            options.relaxedState = relaxedState;
            options.outputDir = outputDir;
            options.progress = app::defaultProgressStyle(quiet);
            options.resolvedScene = scene::resolvedSceneToml(spec);
            options.glBackend = glBackend;
            const app::RunReport report = app::runScene(spec, options);
            if (report.interruptedBy != 0) {
                std::fprintf(stderr, "grainreel: %s: interrupted at t = %.6g s; outputs so far in %s\n",
                             scenePath.c_str(), report.summary["sim_time"].get<double>(),
                             report.outputDir.string().c_str());
                return app::Interrupts::exitStatus(report.interruptedBy);
            }
            if (report.stalled) {
                std::fprintf(stderr, "grainreel: %s: %s\n", scenePath.c_str(), report.stallMessage.c_str());
                return kExitStalled;
            }
            if (!quiet) {
                std::printf("%s: %s events, %s collisions in %.3g s; outputs in %s\n", spec.name.c_str(),
                            report.summary["events"].dump().c_str(), report.summary["collisions"].dump().c_str(),
                            report.summary["wall_seconds"].get<double>(), report.outputDir.string().c_str());
                // Where the movies and figures are: the main command's answer.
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
                if (!pictures.empty())
                    std::printf("figures (PNG; SVG and CSV beside the plots):\n%s", pictures.c_str());
            }
            return 0;
        }
        if (*relaxCmd) {
            const scene::SceneSpec spec = scene::parseSceneFile(scenePath, scene::parseOverrides(sets));
            if (!quiet) printWarnings(spec);
            app::RunOptions options;
            options.interrupts = &interrupts;
            options.progress = app::defaultProgressStyle(quiet);
            const double seconds = app::relaxScene(spec, relaxOutput, options);
            if (!quiet)
                std::printf("%s: relaxed in %.3g s; the state at t = 0 is %s\n", spec.name.c_str(), seconds,
                            relaxOutput.c_str());
            return 0;
        }
        if (*schemaCmd) return schemaCommand(schemaMarkdown, updateDocs, checkDocs);
        if (*benchCmd) return app::runBench(bench);
        if (*sweepCmd) {
            for (const std::string& text : grid) sweep.axes.push_back(app::parseSweepAxis(text));
            sweep.sharedRelaxation = !noSharedRelax;
            scenePath = sweep.target;
            return app::runSweep(sweep, std::filesystem::read_symlink("/proc/self/exe").string(), &interrupts);
        }
        if (*tradeoffCmd) {
            for (const std::string& text : vary) {
                const auto eq = text.find('=');
                if (eq == std::string::npos || eq == 0) throw std::invalid_argument("--vary wants KEY=V1,V2,...");
                app::VariedKey v{text.substr(0, eq), {}};
                std::istringstream values(text.substr(eq + 1));
                for (std::string item; std::getline(values, item, ',');) v.values.push_back(item);
                if (v.values.empty()) throw std::invalid_argument("--vary " + v.key + ": no values after '='");
                tradeoff.vary.push_back(std::move(v));
            }
            scenePath = tradeoff.scenePath;
            return app::runTradeoff(tradeoff, std::filesystem::read_symlink("/proc/self/exe").string());
        }
        if (*compare) return app::compareCommand(compareA, compareB, compareMaxDiff, compareMeanDiff, compareDiff);
    } catch (const scene::SceneError& e) {
        for (const std::string& p : e.problems()) std::fprintf(stderr, "%s\n", p.c_str());
        std::fprintf(stderr, "grainreel: %zu problem%s in %s\n", e.problems().size(),
                     e.problems().size() == 1 ? "" : "s", scenePath.c_str());
        return kExitError;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "grainreel: %s%s%s\n", scenePath.empty() ? "" : scenePath.c_str(),
                     scenePath.empty() ? "" : ": ", e.what());
        return kExitError;
    }
    return 0;
}
