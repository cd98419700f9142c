#include "app/sweep/Sweep.hpp"

#include "app/run/Checkpoint.hpp"
#include "app/Interrupts.hpp"
#include "app/OutputFiles.hpp"
#include "app/sweep/Processes.hpp"
#include "app/run/RelaxedState.hpp"
#include "app/sweep/Slurm.hpp"
#include "observe/Csv.hpp"
#include "render/HeatMap.hpp"
#include "render/Plot.hpp"
#include "render/Png.hpp"
#include "render/Renderer.hpp"
#include "scene/SceneParser.hpp"

#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <optional>
#include <chrono>
#include <csignal>
#include <cerrno>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <fcntl.h>
#include <unistd.h>

namespace grainreel::app {

namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

constexpr int kManifestVersion = 1;

/// The last non-empty line of a log: a failed run's one-line reason.
std::string lastLine(const fs::path& log) {
    std::istringstream in(readFile(log));
    std::string line, last;
    while (std::getline(in, line))
        if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
    return last;
}

std::string joined(const std::vector<std::string>& items, const char* separator) {
    std::string out;
    for (const std::string& s : items) out += (out.empty() ? "" : separator) + s;
    return out;
}

struct Run {
    std::string name;  ///< p003-s2
    int point = 0;
    int seed = 0;
    std::vector<std::string> sets;  ///< every --set of its `grainreel run`
    bool pictures = false;
    std::string resolved;           ///< its scene.resolved.toml, as `grainreel run` writes it
    std::uint64_t preparation = 0;  ///< its preparation's hash: runs of one share a relaxation
};

/// A sweep's definition and its runs, validated.
struct Plan {
    std::string scenePath;
    std::vector<SweepAxis> axes;
    bool zip = false;
    std::vector<int> seeds;
    std::vector<std::string> sets;
    std::string pictures = "none";
    std::vector<std::vector<std::string>> points;  ///< per point, a value per axis
    std::vector<Run> runs;
    std::uint64_t sceneHash = 0;  ///< of the scene file and its start file

    std::string pointName(std::size_t p) const {
        char buf[32];
        std::snprintf(buf, sizeof buf, "p%03zu", p);
        return buf;
    }
    Json manifest() const {
        Json m;
        m["format"] = "grainreel sweep";
        m["version"] = kManifestVersion;
        m["grainreel"] = GRAINREEL_VERSION;
        m["scene"] = scenePath;
        char hash[24];
        std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(sceneHash));
        m["scene_hash"] = hash;
        m["sets"] = sets;
        m["axes"] = Json::array();
        for (const SweepAxis& a : axes) m["axes"].push_back({{"key", a.key}, {"values", a.values}});
        m["zip"] = zip;
        m["seeds"] = seeds;
        m["pictures"] = pictures;
        m["points"] = Json::array();
        for (std::size_t p = 0; p < points.size(); ++p) {
            Json values = Json::object();
            for (std::size_t a = 0; a < axes.size(); ++a) values[axes[a].key] = points[p][a];
            m["points"].push_back({{"name", pointName(p)}, {"values", values}});
        }
        m["runs"] = Json::array();
        for (const Run& r : runs)
            m["runs"].push_back({{"name", r.name}, {"point", pointName(r.point)}, {"seed", r.seed}});
        return m;
    }
};

}  // namespace

SweepAxis parseSweepAxis(const std::string& text) {
    const auto eq = text.find('=');
    if (eq == std::string::npos || eq == 0) throw std::invalid_argument("--grid " + text + ": wants KEY=V1,V2,...");
    SweepAxis axis{text.substr(0, eq), {}};
    std::string item;
    int depth = 0;
    char quote = 0;
    for (char c : text.substr(eq + 1)) {
        if (quote) {
            if (c == quote) quote = 0;
        } else if (c == '"' || c == '\'') {
            quote = c;
        } else if (c == '[' || c == '{') {
            ++depth;
        } else if (c == ']' || c == '}') {
            --depth;
        } else if (c == ',' && depth == 0) {
            axis.values.push_back(item);
            item.clear();
            continue;
        }
        item += c;
    }
    axis.values.push_back(item);
    for (const std::string& v : axis.values)
        if (v.find_first_not_of(" \t") == std::string::npos)
            throw std::invalid_argument("--grid " + axis.key +
                                        ": an empty value (allowed: TOML values separated by commas)");
    return axis;
}

namespace {

/// A sweep file: scene, seeds, zip, pictures, set and [[axis]] (key, values), docs/sweep.md.
void readSweepFile(const std::string& path, SweepOptions& o, std::string& scene) {
    const std::string text = readFile(path);
    if (const std::string problem = scene::tomlTextProblem(text, path); !problem.empty())
        throw std::runtime_error(problem);
    toml::table doc;
    try {
        doc = toml::parse(text, std::string_view(path));
    } catch (const toml::parse_error& e) {
        throw std::runtime_error(path + ":" + std::to_string(std::max<std::uint32_t>(e.source().begin.line, 1)) +
                                 ": TOML syntax error: " + std::string(e.description()));
    }
    const auto fail = [&path](const toml::node* node, const std::string& what) {
        const int line = node ? static_cast<int>(node->source().begin.line) : 1;
        throw std::runtime_error(path + ":" + std::to_string(line) + ": " + what);
    };
    static const std::set<std::string> known{"scene", "seeds", "zip", "pictures", "set", "axis", "jobs"};
    for (const auto& [key, node] : doc)
        if (!known.count(std::string(key.str())))
            fail(&node, "unknown key '" + std::string(key.str()) +
                            "' (allowed: scene, seeds, zip, pictures, set, jobs, [[axis]])");
    const auto* sceneNode = doc.get_as<std::string>("scene");
    if (!sceneNode) fail(doc.get("scene"), "scene: a string naming the scene file is required");
    scene = sceneNode->get();
    if (fs::path(scene).is_relative()) scene = (fs::path(path).parent_path() / scene).lexically_normal().string();
    // --seeds and --jobs on the command line win over the file's (a quick check of a study).
    if (const toml::node* seeds = doc.get("seeds")) {
        std::string fileSeeds;
        if (const auto* text = seeds->as_string())
            fileSeeds = text->get();
        else if (const auto* list = seeds->as_array()) {
            for (const auto& s : *list) {
                if (!s.is_integer()) fail(&s, "seeds: integers, or a string like \"1-8\"");
                fileSeeds += (fileSeeds.empty() ? "" : ",") + std::to_string(s.as_integer()->get());
            }
        } else
            fail(seeds, "seeds: integers, or a string like \"1-8\"");
        if (o.seeds.empty()) o.seeds = fileSeeds;
    }
    if (const toml::node* zip = doc.get("zip")) {
        if (!zip->is_boolean()) fail(zip, "zip: true or false");
        o.zip = zip->as_boolean()->get();
    }
    if (const toml::node* pictures = doc.get("pictures")) {
        if (!pictures->is_string()) fail(pictures, "pictures: \"none\", \"first-seed\" or \"all\"");
        o.pictures = pictures->as_string()->get();
    }
    if (const toml::node* jobs = doc.get("jobs")) {
        if (!jobs->is_integer() || jobs->as_integer()->get() < 1) fail(jobs, "jobs: an integer >= 1");
        if (o.jobs == 0) o.jobs = static_cast<int>(jobs->as_integer()->get());
    }
    if (const toml::node* sets = doc.get("set")) {
        const auto* list = sets->as_array();
        if (!list) fail(sets, "set: a list of \"key.path=value\" strings");
        for (const auto& s : *list) {
            if (!s.is_string()) fail(&s, "set: a list of \"key.path=value\" strings");
            o.sets.push_back(s.as_string()->get());
        }
    }
    const auto* axes = doc.get_as<toml::array>("axis");
    if (!axes && doc.get("axis")) fail(doc.get("axis"), "[[axis]]: tables, each with key and values");
    static const toml::array kNoAxes;
    const toml::array* list = axes;
    if (!list) list = &kNoAxes;
    for (const auto& a : *list) {
        const auto* table = a.as_table();
        if (!table) fail(&a, "[[axis]]: a table with key and values");
        const auto* key = table->get_as<std::string>("key");
        const auto* values = table->get_as<toml::array>("values");
        if (!key || !values || values->empty()) fail(&a, "[[axis]]: key (a scene key) and values (a non-empty list)");
        SweepAxis axis{key->get(), {}};
        for (const auto& v : *values) {
            std::ostringstream text;
            if (const auto* s = v.as_string())
                text << toml::value<std::string>(s->get());
            else if (const auto* arr = v.as_array())
                text << *arr;
            else if (const auto* t = v.as_table())
                text << *t;
            else if (const auto* d = v.as_floating_point())
                text << d->get();
            else if (const auto* i = v.as_integer())
                text << i->get();
            else if (const auto* b = v.as_boolean())
                text << (b->get() ? "true" : "false");
            else
                fail(&v, "[[axis]] values: TOML values");
            axis.values.push_back(text.str());
        }
        o.axes.push_back(std::move(axis));
    }
}

/// A sweep file names its scene and axes; a scene file has neither key at the top.
bool isSweepFile(const std::string& path) {
    const std::string text = readFile(path);
    if (!scene::tomlTextProblem(text, path).empty()) return false;  // the scene parser says what is wrong
    try {
        const toml::table doc = toml::parse(text, std::string_view(path));
        return doc.contains("axis") || doc.contains("scene");
    } catch (const std::exception&) {
        return false;
    }
}

/// Every point x seed, each scene parsed and validated: one bad point fails the whole sweep at
/// once, naming it, and nothing is written.
Plan makePlan(SweepOptions o) {
    Plan plan;
    plan.scenePath = o.target;
    if (isSweepFile(o.target)) readSweepFile(o.target, o, plan.scenePath);
    // No axis is one point: the scene over the seeds alone (scripts/reproduce.sh).
    if (o.axes.empty() && o.zip)
        throw std::invalid_argument(
            "grainreel sweep: --zip needs an axis (--grid KEY=V1,V2,... or [[axis]] in a sweep file)");
    plan.axes = o.axes;
    plan.zip = o.zip;
    plan.seeds = parseSeeds(o.seeds.empty() ? "1" : o.seeds);
    plan.sets = o.sets;
    plan.pictures = o.pictures.empty() ? "none" : o.pictures;
    if (plan.pictures != "none" && plan.pictures != "first-seed" && plan.pictures != "all")
        throw std::invalid_argument("--pictures " + plan.pictures + ": allowed none, first-seed, all");
    std::set<std::string> keys;
    for (const SweepAxis& a : plan.axes)
        if (!keys.insert(a.key).second) throw std::invalid_argument("--grid " + a.key + ": the key is given twice");
    if (plan.zip)
        for (const SweepAxis& a : plan.axes)
            if (a.values.size() != plan.axes.front().values.size())
                throw std::invalid_argument("--zip: " + a.key + " has " + std::to_string(a.values.size()) +
                                            " values, " + plan.axes.front().key + " " +
                                            std::to_string(plan.axes.front().values.size()) +
                                            " (allowed: the same number)");
    // Points: zipped, or the product with the last axis fastest.
    if (plan.zip) {
        for (std::size_t k = 0; k < plan.axes.front().values.size(); ++k) {
            std::vector<std::string> point;
            for (const SweepAxis& a : plan.axes) point.push_back(a.values[k]);
            plan.points.push_back(point);
        }
    } else {
        plan.points.push_back({});
        for (const SweepAxis& a : plan.axes) {
            std::vector<std::vector<std::string>> next;
            for (const auto& prefix : plan.points)
                for (const std::string& v : a.values) {
                    next.push_back(prefix);
                    next.back().push_back(v);
                }
            plan.points = std::move(next);
        }
    }
    std::vector<std::string> problems;
    for (std::size_t p = 0; p < plan.points.size(); ++p) {
        std::vector<std::string> described;
        for (std::size_t a = 0; a < plan.axes.size(); ++a)
            described.push_back(plan.axes[a].key + "=" + plan.points[p][a]);
        for (std::size_t s = 0; s < plan.seeds.size(); ++s) {
            Run run;
            run.point = static_cast<int>(p);
            run.seed = plan.seeds[s];
            run.name = plan.pointName(p) + "-s" + std::to_string(run.seed);
            run.sets = plan.sets;
            run.sets.push_back("seed=" + std::to_string(run.seed));
            run.sets.insert(run.sets.end(), described.begin(), described.end());
            run.pictures = plan.pictures == "all" || (plan.pictures == "first-seed" && s == 0);
            try {
                scene::SceneSpec spec = scene::parseSceneFile(plan.scenePath, scene::parseOverrides(run.sets));
                if (!run.pictures) {
                    spec.movies.clear();
                    spec.snapshots.clear();
                }
                run.resolved = scene::resolvedSceneToml(spec);
                run.preparation = preparationHash(spec);
                if (p == 0 && s == 0)
                    plan.sceneHash = sceneHash(readFile(plan.scenePath), spec.start ? spec.start->file : "");
            } catch (const scene::SceneError& e) {
                // The seed changes no allowed range: one seed's problems are every seed's.
                if (s == 0)
                    for (const std::string& problem : e.problems())
                        problems.push_back("point " + plan.pointName(p) + " (" + joined(described, ", ") +
                                           "): " + problem);
            }
            plan.runs.push_back(std::move(run));
        }
    }
    if (!problems.empty()) throw scene::SceneError(problems);
    return plan;
}

/// The plan of the sweep in dir, from its manifest, validated again.
Plan planOf(const fs::path& dir, const SweepOptions& given) {
    const fs::path manifestPath = dir / "sweep.json";
    if (!fs::exists(manifestPath)) throw std::runtime_error(dir.string() + ": no sweep here (no sweep.json)");
    Json m;
    try {
        m = Json::parse(readFile(manifestPath));
    } catch (const std::exception& e) {
        throw std::runtime_error(manifestPath.string() + ": not a sweep manifest (" + e.what() + ")");
    }
    SweepOptions o = given;
    o.target = m.at("scene").get<std::string>();
    o.axes.clear();
    for (const auto& a : m.at("axes"))
        o.axes.push_back({a.at("key").get<std::string>(), a.at("values").get<std::vector<std::string>>()});
    o.zip = m.at("zip").get<bool>();
    std::string seeds;
    for (int s : m.at("seeds")) seeds += (seeds.empty() ? "" : ",") + std::to_string(s);
    o.seeds = seeds;
    o.sets = m.at("sets").get<std::vector<std::string>>();
    o.pictures = m.at("pictures").get<std::string>();
    Plan plan = makePlan(o);
    if (plan.manifest()["scene_hash"] != m.at("scene_hash"))
        throw std::runtime_error(dir.string() + ": the scene " + o.target +
                                 " (or its start file) changed since this sweep "
                                 "began; results of two scenes are never mixed: choose another -o");
    return plan;
}

/// NoRoom: failed because the disk was full (or a quota reached); the run is not to blame, so a
/// resumed sweep runs it again once there is room, without --retry-failed.
enum class RunState { Pending, Complete, Stalled, Interrupted, Failed, NoRoom };

const char* stateName(RunState s) {
    switch (s) {
    case RunState::Pending: return "pending";
    case RunState::Complete: return "completed";
    case RunState::Stalled: return "stalled";
    case RunState::Interrupted: return "interrupted";
    case RunState::Failed: return "failed";
    case RunState::NoRoom: return "no_room";
    }
    return "?";
}

fs::path runDir(const fs::path& dir, const Run& run) { return dir / "runs" / run.name; }
fs::path logOf(const fs::path& dir, const Run& run) { return dir / "logs" / (run.name + ".log"); }

/// What is on disk of a run: its summary, its resolved scene, its checkpoints, its log.
RunState stateOf(const fs::path& dir, const Run& run) {
    const fs::path out = runDir(dir, run);
    if (fs::exists(out / "summary.json")) {
        std::string status;
        try {
            status = Json::parse(readFile(out / "summary.json")).value("status", "");
        } catch (const std::exception&) {}
        const bool sameScene = readFile(out / "scene.resolved.toml") == run.resolved;
        if (status == "completed" && sameScene) return RunState::Complete;
        if (status == "stalled" && sameScene) return RunState::Stalled;
        if (status == "interrupted" && sameScene)  // in its relaxation, it has no checkpoint: it starts again
            return checkpointFiles(out).empty() ? RunState::Pending : RunState::Interrupted;
    }
    const bool logged = fs::exists(logOf(dir, run));
    const std::string reason = logged ? lastLine(logOf(dir, run)) : std::string();
    const bool noRoom = reason.find(std::strerror(ENOSPC)) != std::string::npos ||
                        reason.find(std::strerror(EDQUOT)) != std::string::npos;
    // A run that wrote checkpoints and then failed says so last; one killed (SIGKILL, a node lost)
    // says nothing more.
    if (!checkpointFiles(out).empty()) {
        const bool error = reason.starts_with("grainreel: ") && !reason.starts_with("grainreel: warning: ");
        return !error ? RunState::Interrupted : noRoom ? RunState::NoRoom : RunState::Failed;
    }
    if (logged) return noRoom ? RunState::NoRoom : RunState::Failed;
    return RunState::Pending;
}

/// Whether a run that is to start again goes on from its last checkpoint: nothing computed is
/// thrown away, whether it was interrupted, killed or stopped by a full disk.
bool resumesFromCheckpoint(const fs::path& dir, const Run& run) {
    const RunState s = stateOf(dir, run);
    return (s == RunState::Interrupted || s == RunState::NoRoom) && !checkpointFiles(runDir(dir, run)).empty();
}

/// Whether a sweep (run again, resumed or submitted) starts this run.
bool toRun(RunState s, bool retryFailed) {
    return s == RunState::Pending || s == RunState::Interrupted || s == RunState::NoRoom ||
           (s == RunState::Failed && retryFailed);
}

fs::path relaxedFile(const fs::path& dir, const Run& run) {
    return dir / "relaxed" / (hashText(run.preparation) + ".csv");
}

/// The `grainreel relax` that writes a run's shared relaxed state (its log beside it).
std::vector<std::string> relaxArguments(const std::string& self, const Plan& plan, const Run& run,
                                        const fs::path& dir) {
    std::vector<std::string> args{self, "relax", plan.scenePath, "-o", relaxedFile(dir, run).string(), "--quiet"};
    for (const std::string& set : run.sets) {
        args.push_back("--set");
        args.push_back(set);
    }
    return args;
}
fs::path relaxLogOf(const fs::path& dir, const Run& run) {
    return dir / "relaxed" / (hashText(run.preparation) + ".log");
}

/// The plan's distinct preparations in the order of their first runs: `--relax-task K` relaxes
/// the K-th.
std::vector<std::uint64_t> preparationsOf(const Plan& plan) {
    std::vector<std::uint64_t> all;
    for (const Run& run : plan.runs)
        if (std::find(all.begin(), all.end(), run.preparation) == all.end()) all.push_back(run.preparation);
    return all;
}

/// The preparations worth relaxing once for `todo` (runs about to start fresh): those shared by
/// two runs or more and not relaxed yet, each by its first run, in plan order.
std::vector<const Run*> preparationsToRelax(const fs::path& dir, const Plan& plan,
                                            const std::vector<std::size_t>& todo) {
    std::map<std::uint64_t, int> uses;
    std::vector<const Run*> first;
    for (std::size_t i : todo) {
        const Run& run = plan.runs[i];
        if (resumesFromCheckpoint(dir, run)) continue;
        if (uses[run.preparation]++ == 0) first.push_back(&run);
    }
    std::vector<const Run*> chosen;
    for (const Run* run : first)
        if (uses[run->preparation] >= 2 && !fs::exists(fs::path(relaxedFile(dir, *run).string() + ".json")))
            chosen.push_back(run);
    return chosen;
}

std::vector<std::string> runArguments(const std::string& self, const Plan& plan, const Run& run, const fs::path& dir,
                                      bool resume) {
    std::vector<std::string> args{self, "run", plan.scenePath, "-o", runDir(dir, run).string(), "--quiet"};
    if (!resume && fs::exists(fs::path(relaxedFile(dir, run).string() + ".json"))) {
        args.push_back("--relaxed");
        args.push_back(relaxedFile(dir, run).string());
    }
    for (const std::string& s : run.sets) {
        args.push_back("--set");
        args.push_back(s);
    }
    if (!run.pictures) args.push_back("--no-movies");
    if (resume) args.push_back("--resume");
    return args;
}

/// The sweep's figures, DIR/figures/<observable>_vs_<axis>.{png,svg,csv}: for each numeric axis,
/// the seed mean of an observable at each of its values (the error bar: the seeds' standard
/// deviation, as min and max lines in the CSV), one curve for each setting of the other axes.
void writeFigures(const fs::path& dir, const Plan& plan, const std::vector<std::map<std::string, std::string>>& rows) {
    static const std::vector<std::pair<std::string, std::string>> observables{
        {"momentum_over_free_fall", "momentum over free fall's at the end"}, {"collisions", "collisions after t = 0"}};
    const auto number = [](const std::string& text, double& value) {
        const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
        return ec == std::errc() && end == text.data() + text.size() && std::isfinite(value);
    };
    std::vector<std::pair<std::string, std::string>> files;  // name, bytes
    std::vector<render::PlotSpec> plots;
    for (std::size_t a = 0; a < plan.axes.size(); ++a) {
        double probe;
        if (!std::all_of(plan.axes[a].values.begin(), plan.axes[a].values.end(),
                         [&](const std::string& v) { return number(v, probe); }))
            continue;  // a figure needs numbers along x
        for (const auto& [observable, meaning] : observables) {
            // curve (the other axes' values) -> x -> the seeds' values
            std::map<std::string, std::map<double, std::vector<double>>> curves;
            for (std::size_t r = 0; r < rows.size(); ++r) {
                const Run& run = plan.runs[r];
                const auto it = rows[r].find(observable);
                double x, y;
                if (it == rows[r].end() || !number(it->second, y) || !number(plan.points[run.point][a], x)) continue;
                std::string others;
                for (std::size_t b = 0; b < plan.axes.size(); ++b)
                    if (b != a)
                        others += (others.empty() ? "" : ", ") + plan.axes[b].key + " = " + plan.points[run.point][b];
                curves[others][x].push_back(y);
            }
            if (curves.empty()) continue;
            render::PlotSpec plot;
            plot.title = meaning;
            plot.xLabel = plan.axes[a].key;
            plot.yLabel = observable + " (mean over the seeds)";
            plot.width = 800;
            plot.height = 560;
            std::ostringstream csv;
            csv << "curve," << plan.axes[a].key << ",mean,std,seeds\n";
            for (const auto& [label, points] : curves) {
                render::PlotSeries series;
                series.label = label;
                series.markers = true;
                for (const auto& [x, ys] : points) {
                    double mean = 0.0, var = 0.0;
                    for (double y : ys) mean += y / ys.size();
                    for (double y : ys) var += (y - mean) * (y - mean);
                    const double sd = ys.size() > 1 ? std::sqrt(var / (ys.size() - 1)) : 0.0;
                    series.x.push_back(x);
                    series.y.push_back(mean);
                    csv << '"' << label << "\",";
                    observe::writeNumber(csv, x);
                    csv << ',';
                    observe::writeNumber(csv, mean);
                    csv << ',';
                    observe::writeNumber(csv, sd);
                    csv << ',' << ys.size() << '\n';
                }
                plot.series.push_back(std::move(series));
            }
            const std::string name = observable + "_vs_" + plan.axes[a].key;
            files.emplace_back(name + ".csv", csv.str());
            files.emplace_back(name + ".svg", render::plotSvg(plot));
            plots.push_back(plot);
            files.emplace_back(name + ".pdf", "");  // drawn below, from the same plot
            files.emplace_back(name + ".png", "");  // rendered below
        }
    }
    if (files.empty()) return;
    fs::create_directories(dir / "figures");
    std::optional<render::Renderer> renderer;
    std::size_t p = 0;
    for (const auto& [name, bytes] : files) {
        if (name.ends_with(".pdf")) {
            render::writePlotPdf((dir / "figures" / name).string(), plots[p]);  // the PNG after it takes the same
        } else if (name.ends_with(".png")) {
            if (!renderer) renderer.emplace(render::RendererOptions{});
            render::writePng((dir / "figures" / name).string(), renderer->render(render::plotFrame(plots[p++])));
        } else {
            writeFileAtomically(dir / "figures" / name, bytes);
        }
    }
}

/// A crack diagram's timeline (Figures::sampleBands) reduced to one run's crack columns:
/// whether an open / a diffuse band was ever seen (1 or 0), the largest bottleneck opening (d),
/// the lowest phi between dense parts and the first time a band of either class was seen
/// (empty: never).
template <class AddColumn>
void crackColumns(const fs::path& timeline, const std::string& figure, std::map<std::string, std::string>& row,
                  AddColumn& addColumn) {
    std::istringstream in(readFile(timeline));
    std::string line;
    std::getline(in, line);
    std::vector<std::string> names;
    std::string cell;
    for (std::istringstream h(line); std::getline(h, cell, ',');) names.push_back(cell);
    const auto index = [&](const char* n) {
        return std::size_t(std::find(names.begin(), names.end(), n) - names.begin());
    };
    const std::size_t t = index("t"), gap = index("bottleneck_d"), phi = index("lowest_phi"), kind = index("class");
    bool open = false, diffuse = false;
    double maxGap = 0.0, minPhi = INFINITY, first = NAN;
    while (std::getline(in, line)) {
        if (line.empty()) continue;
        std::vector<std::string> v;
        for (std::istringstream r(line); std::getline(r, cell, ',');) v.push_back(cell);
        v.resize(names.size());
        const auto num = [&](std::size_t k) { return k < v.size() && !v[k].empty() ? std::stod(v[k]) : NAN; };
        open = open || v[kind] == "open";
        diffuse = diffuse || v[index("diffuse_bands")] != "0";
        if (std::isfinite(num(gap))) maxGap = std::max(maxGap, num(gap));
        if (std::isfinite(num(phi))) minPhi = std::min(minPhi, num(phi));
        if (std::isnan(first) && v[kind] != "none") first = num(t);
    }
    const auto put = [&](const std::string& column, double x) {
        addColumn(figure + column);
        if (!std::isfinite(x)) return;
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.6g", x);
        row[figure + column] = buf;
    };
    put("_open", open ? 1.0 : 0.0);
    put("_diffuse", diffuse ? 1.0 : 0.0);
    put("_max_bottleneck_d", maxGap);
    put("_min_phi", minPhi);
    put("_first_crack_t", first);
}

/// The crack phase diagram: for each two numeric axes with at least two values each, a heat map
/// DIR/figures/map_<observable>_<axis>_<axis>.{png,svg,csv} of P(open crack), P(diffuse crack),
/// the median largest bottleneck, the median first crack time (over the runs that cracked) and
/// the mean momentum over free fall; a cell pools every run at its two values (all seeds, all
/// values of the other axes).
void writeHeatMaps(const fs::path& dir, const Plan& plan, const std::vector<std::map<std::string, std::string>>& rows,
                   std::optional<render::Renderer>& renderer) {
    std::string crack;  // the first crack diagram's name
    for (const auto& row : rows)
        for (const auto& [key, value] : row)
            if (key.ends_with("_max_bottleneck_d") && (crack.empty() || key < crack + "_max_bottleneck_d"))
                crack = key.substr(0, key.size() - 17);
    enum class Pool { Mean, Median };
    struct Observable {
        std::string column, name, meaning;
        Pool pool;
        bool probability;
    };
    std::vector<Observable> observables{
        {"momentum_over_free_fall", "momentum", "momentum over free fall's at the end (mean)", Pool::Mean, false}};
    if (!crack.empty()) {
        observables.push_back(
            {crack + "_open", "p_open", "P(open crack): runs with a gap ≥ open_gap", Pool::Mean, true});
        observables.push_back(
            {crack + "_diffuse", "p_diffuse", "P(diffuse crack): runs with a bridged dilute band", Pool::Mean, true});
        observables.push_back(
            {crack + "_max_bottleneck_d", "bottleneck", "median largest bottleneck opening (d)", Pool::Median, false});
        observables.push_back({crack + "_first_crack_t", "first_crack_t",
                               "median first crack time (s), runs that cracked", Pool::Median, false});
    }
    const auto number = [](const std::string& text, double& value) {
        const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
        return ec == std::errc() && end == text.data() + text.size() && std::isfinite(value);
    };
    const auto numeric = [&](const SweepAxis& axis) {
        double v;
        return axis.values.size() >= 2 &&
               std::all_of(axis.values.begin(), axis.values.end(), [&](const std::string& x) { return number(x, v); });
    };
    for (std::size_t a = 0; a < plan.axes.size(); ++a) {
        for (std::size_t b = a + 1; b < plan.axes.size(); ++b) {
            if (!numeric(plan.axes[a]) || !numeric(plan.axes[b])) continue;
            const std::vector<std::string>& xs = plan.axes[a].values;
            const std::vector<std::string>& ys = plan.axes[b].values;
            for (const Observable& o : observables) {
                std::vector<std::vector<double>> pooled(xs.size() * ys.size());
                for (std::size_t r = 0; r < rows.size(); ++r) {
                    const auto it = rows[r].find(o.column);
                    double v;
                    if (it == rows[r].end() || !number(it->second, v)) continue;
                    const std::vector<std::string>& point = plan.points[plan.runs[r].point];
                    const std::size_t i = std::find(xs.begin(), xs.end(), point[a]) - xs.begin();
                    const std::size_t j = std::find(ys.begin(), ys.end(), point[b]) - ys.begin();
                    pooled[j * xs.size() + i].push_back(v);
                }
                render::HeatMapSpec map;
                map.title = o.meaning;
                map.xLabel = plan.axes[a].key;
                map.yLabel = plan.axes[b].key;
                map.valueLabel = o.name;
                map.columns = xs;
                map.rows = ys;
                if (o.probability) map.min = 0.0, map.max = 1.0;
                std::ostringstream csv;
                csv << plan.axes[a].key << ',' << plan.axes[b].key << ',' << o.name << ",runs\n";
                for (std::size_t j = 0; j < ys.size(); ++j) {
                    for (std::size_t i = 0; i < xs.size(); ++i) {
                        std::vector<double>& v = pooled[j * xs.size() + i];
                        double value = NAN;
                        if (!v.empty() && o.pool == Pool::Mean) {
                            value = 0.0;
                            for (double x : v) value += x / v.size();
                        } else if (!v.empty()) {
                            std::sort(v.begin(), v.end());
                            value = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
                        }
                        map.values.push_back(value);
                        csv << xs[i] << ',' << ys[j] << ',';
                        if (std::isfinite(value)) observe::writeNumber(csv, value);
                        csv << ',' << v.size() << '\n';
                    }
                }
                const std::string name = "map_" + o.name + "_" + plan.axes[a].key + "_" + plan.axes[b].key;
                fs::create_directories(dir / "figures");
                writeFileAtomically(dir / "figures" / (name + ".csv"), csv.str());
                writeFileAtomically(dir / "figures" / (name + ".svg"), render::heatMapSvg(map));
                if (!renderer) renderer.emplace(render::RendererOptions{});
                render::writePng((dir / "figures" / (name + ".png")).string(),
                                 renderer->render(render::heatMapFrame(map)));
            }
        }
    }
}

/// One row a run of sweep.csv: the axis values, the seed, the status, every scalar of its
/// summary.json, and the observables its figures define.
void writeTable(const fs::path& dir, const Plan& plan) {
    std::vector<std::map<std::string, std::string>> rows;
    std::vector<std::string> columns{"run", "point", "seed"};
    for (const SweepAxis& a : plan.axes) columns.push_back(a.key);
    columns.push_back("status");
    columns.push_back("reason");
    const auto addColumn = [&columns](const std::string& c) {
        if (std::find(columns.begin(), columns.end(), c) == columns.end()) columns.push_back(c);
    };
    for (const Run& run : plan.runs) {
        std::map<std::string, std::string> row{
            {"run", run.name}, {"point", plan.pointName(run.point)}, {"seed", std::to_string(run.seed)}};
        for (std::size_t a = 0; a < plan.axes.size(); ++a) row[plan.axes[a].key] = plan.points[run.point][a];
        const RunState state = stateOf(dir, run);
        row["status"] = stateName(state);
        if (state == RunState::Failed || state == RunState::NoRoom) row["reason"] = lastLine(logOf(dir, run));
        const fs::path out = runDir(dir, run);
        if (fs::exists(out / "summary.json")) {
            Json s;
            try {
                s = Json::parse(readFile(out / "summary.json"));
            } catch (const std::exception&) {}
            for (auto it = s.begin(); it != s.end(); ++it) {
                if (it.key() == "status" || it.key() == "scene" || it.value().is_structured()) continue;
                addColumn(it.key());
                row[it.key()] = it.value().is_string() ? it.value().get<std::string>() : it.value().dump();
            }
            // The pile's momentum against free fall's at the end: 1 falls freely, 0 is held.
            std::istringstream series(readFile(out / "timeseries.csv"));
            std::string header, line, last;
            std::getline(series, header);
            while (std::getline(series, line))
                if (!line.empty()) last = line;
            if (!last.empty() && s.contains("total_mass") && s.contains("gravity_z")) {
                std::vector<std::string> names, values;
                std::string cell;
                for (std::istringstream h(header); std::getline(h, cell, ',');) names.push_back(cell);
                for (std::istringstream v(last); std::getline(v, cell, ',');) values.push_back(cell);
                const auto column = [&](const std::string& n) {
                    const auto at = std::find(names.begin(), names.end(), n);
                    return at == names.end() || std::size_t(at - names.begin()) >= values.size()
                               ? std::nan("")
                               : std::stod(values[at - names.begin()]);
                };
                const double t = column("t"), pz = column("momentum_z");
                const double freeFall = s["total_mass"].get<double>() * s["gravity_z"].get<double>() * t;
                addColumn("momentum_over_free_fall");
                std::ostringstream ratio;
                observe::writeNumber(ratio, freeFall != 0.0 ? pz / freeFall : std::nan(""));
                row["momentum_over_free_fall"] = ratio.str();
            }
            // Crack diagrams: how many cracks, when the first dynamic arch.
            for (const auto& entry : fs::directory_iterator(out)) {
                const std::string file = entry.path().filename().string();
                if (file.size() > 12 && file.ends_with("_summary.csv")) {
                    const std::string figure = file.substr(0, file.size() - 12);
                    std::istringstream in(readFile(entry.path()));
                    std::string first;
                    std::getline(in, first);
                    long count = 0;
                    for (std::string l; std::getline(in, l);) count += !l.empty();
                    addColumn(figure + "_cracks");
                    row[figure + "_cracks"] = std::to_string(count);
                    std::istringstream arches(readFile(out / (figure + "_arches.csv")));
                    std::string archLine;
                    std::getline(arches, archLine);
                    addColumn(figure + "_first_arch_t");
                    if (std::getline(arches, archLine) && !archLine.empty())
                        row[figure + "_first_arch_t"] = archLine.substr(0, archLine.find(','));
                    if (fs::exists(out / (figure + "_timeline.csv")))
                        crackColumns(out / (figure + "_timeline.csv"), figure, row, addColumn);
                }
            }
        }
        rows.push_back(std::move(row));
    }
    std::ostringstream csv;
    const auto quoted = [](const std::string& v) {
        if (v.find_first_of(",\"\n") == std::string::npos) return v;
        std::string q = "\"";
        for (char c : v) q += c == '"' ? std::string("\"\"") : std::string(1, c);
        return q + "\"";
    };
    csv << joined(columns, ",") << '\n';
    for (const auto& row : rows) {
        for (std::size_t c = 0; c < columns.size(); ++c) {
            if (c) csv << ',';
            const auto it = row.find(columns[c]);
            if (it != row.end()) csv << quoted(it->second);
        }
        csv << '\n';
    }
    writeFileAtomically(dir / "sweep.csv", csv.str());
    writeFigures(dir, plan, rows);
    std::optional<render::Renderer> renderer;
    writeHeatMaps(dir, plan, rows, renderer);
}

struct Counts {
    int complete = 0, stalled = 0, interrupted = 0, failed = 0, noRoom = 0, pending = 0;
};

Counts countStates(const fs::path& dir, const Plan& plan) {
    Counts c;
    for (const Run& run : plan.runs) {
        switch (stateOf(dir, run)) {
        case RunState::Complete: ++c.complete; break;
        case RunState::Stalled: ++c.stalled; break;
        case RunState::Interrupted: ++c.interrupted; break;
        case RunState::Failed: ++c.failed; break;
        case RunState::NoRoom: ++c.noRoom; break;
        case RunState::Pending: ++c.pending; break;
        }
    }
    return c;
}

int printStatus(const fs::path& dir, const Plan& plan) {
    const Counts c = countStates(dir, plan);
    std::printf(
        "%s: %zu runs (%zu points x %zu seeds): %d completed, %d stalled, %d interrupted, %d failed, %d not run\n",
        dir.string().c_str(), plan.runs.size(), plan.points.size(), plan.seeds.size(), c.complete, c.stalled,
        c.interrupted, c.failed + c.noRoom, c.pending);
    if (c.noRoom > 0)
        std::printf(
            "  %d of the failures for lack of room: `grainreel sweep --resume %s` runs them again once there is room\n",
            c.noRoom, dir.string().c_str());
    for (const Run& run : plan.runs) {
        const RunState state = stateOf(dir, run);
        if (state == RunState::Failed || state == RunState::NoRoom)
            std::printf("  %s failed: %s\n", run.name.c_str(), lastLine(logOf(dir, run)).c_str());
    }
    return c.failed + c.noRoom > 0 ? 1 : 0;
}

/// Becomes `args` (exec), its output in `log`: Slurm's SIGTERM at the time limit reaches the
/// run alone. Returns only by throwing.
[[noreturn]] void execInto(const fs::path& log, std::vector<std::string> args) {
    const int fd = openChildLog(log);
    if (fd >= 0) {
        ::dup2(fd, 1);
        ::dup2(fd, 2);
    }
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    sigset_t none;
    sigemptyset(&none);
    pthread_sigmask(SIG_SETMASK, &none, nullptr);
    ::execv(argv[0], argv.data());
    throw std::runtime_error("cannot start " + args[0] + ": " + std::strerror(errno));
}

/// --task I[,J,...]: the runs of one Slurm array task. One run: the task becomes it (exec), so
/// Slurm's SIGTERM reaches the run alone. Several: one after another, each a child that a SIGTERM
/// is passed on to; the runs not begun stay pending for a resumed sweep.
int runTasks(const fs::path& dir, const Plan& plan, const SweepOptions& o, const std::string& self,
             Interrupts* interrupts) {
    std::vector<std::size_t> runs;
    std::istringstream items(o.task);
    for (std::string item; std::getline(items, item, ',');) {
        std::size_t used = 0;
        long k = -1;
        try {
            k = std::stol(item, &used);
        } catch (const std::exception&) {}
        if (used != item.size() || k < 0 || k >= static_cast<long>(plan.runs.size()))
            throw std::invalid_argument("--task " + o.task + ": '" + item + "' is not a run (allowed: 0.." +
                                        std::to_string(plan.runs.size() - 1) + ", as I or I,J,...)");
        runs.push_back(static_cast<std::size_t>(k));
    }
    fs::create_directories(dir / "logs");
    const auto arguments = [&](const Run& run) {
        fs::create_directories(runDir(dir, run).parent_path());
        return runArguments(self, plan, run, dir, resumesFromCheckpoint(dir, run));
    };
    const auto done = [&](const Run& run) {
        const RunState state = stateOf(dir, run);
        return state == RunState::Complete || state == RunState::Stalled;
    };
    if (runs.size() == 1) {
        const Run& run = plan.runs[runs.front()];
        if (done(run)) return 0;
        execInto(logOf(dir, run), arguments(run));
    }
    ProcessPool pool(1);
    if (interrupts) interrupts->setStopAction([&pool] { pool.signalAll(SIGTERM); });
    int failed = 0;
    for (std::size_t k : runs) {
        if (interrupts && interrupts->signal()) break;
        const Run& run = plan.runs[k];
        if (done(run)) continue;
        pool.start(arguments(run), logOf(dir, run),
                   [&failed](const ChildResult& r) { failed += r.exitStatus != 0 && r.exitStatus != 3; });
        pool.wait();
    }
    if (interrupts) interrupts->setStopAction({});
    if (interrupts && interrupts->signal()) return Interrupts::exitStatus(interrupts->signal());
    return failed > 0 ? 1 : 0;
}

int submitToSlurm(const fs::path& dir, const Plan& plan, const SweepOptions& o, const std::string& self) {
    std::vector<std::size_t> tasks;
    for (std::size_t i = 0; i < plan.runs.size(); ++i)
        if (toRun(stateOf(dir, plan.runs[i]), o.retryFailed)) tasks.push_back(i);
    if (tasks.empty() && !o.slurm.dryRun) {
        std::printf("%s: every run is complete; nothing to submit\n", dir.string().c_str());
        writeTable(dir, plan);
        return 0;
    }
    const fs::path absolute = fs::absolute(dir);
    SlurmSubmitter slurm(absolute / "slurm", o.slurm);
    const std::string sweep = shellQuoted(self) + " sweep ";
    const std::string folder = " " + shellQuoted(absolute.string());
    // The preparations shared by several runs are relaxed first, one array task each; the runs
    // wait for them (afterany: a failed relaxation only means its runs relax on their own).
    std::string relaxArray;
    const std::vector<std::uint64_t> preparations = preparationsOf(plan);
    const std::vector<const Run*> relaxations =
        o.sharedRelaxation ? preparationsToRelax(dir, plan, tasks) : std::vector<const Run*>{};
    for (const Run* run : relaxations) {
        const auto k = std::find(preparations.begin(), preparations.end(), run->preparation) - preparations.begin();
        relaxArray += (relaxArray.empty() ? "" : ",") + std::to_string(k);
    }
    if (!o.slurm.dryRun) fs::create_directories(absolute / "relaxed");
    std::vector<std::string> after;
    if (!relaxArray.empty())
        after.push_back(slurm.submit("relaxation array", "relax", "relax-%a.out",
                                     "One shared relaxation a task, before the runs that start from it.",
                                     sweep + "--relax-task \"$SLURM_ARRAY_TASK_ID\"" + folder, relaxArray));
    // One run a task (the array's ids are the runs'), or --runs-per-task K of them, listed in the
    // script: Slurm's start of a job costs about as much as a short run.
    std::string array, command, comment, setup;
    const std::size_t perTask = static_cast<std::size_t>(std::max(1, o.runsPerTask));
    if (perTask == 1) {
        for (std::size_t t : tasks) array += (array.empty() ? "" : ",") + std::to_string(t);
        command = sweep + "--task \"$SLURM_ARRAY_TASK_ID\"" + folder;
        comment = "One run of the sweep a task";
    } else {
        std::string bundles;
        for (std::size_t b = 0; b * perTask < tasks.size(); ++b) {
            std::string runs;
            for (std::size_t k = b * perTask; k < std::min(tasks.size(), (b + 1) * perTask); ++k)
                runs += (runs.empty() ? "" : ",") + std::to_string(tasks[k]);
            bundles += (bundles.empty() ? "" : " ") + runs;
            array = "0-" + std::to_string(b);
        }
        setup = "runs=(" + bundles + ")\n";
        command = sweep + "--task \"${runs[$SLURM_ARRAY_TASK_ID]}\"" + folder;
        comment = "Up to " + std::to_string(perTask) + " runs of the sweep a task, one after another";
    }
    const std::string arrayJob =
        slurm.submit("job array", "sweep", "task-%a.out",
                     comment + "; at the time limit Slurm sends SIGTERM: the run writes its outputs\n"
                               "# and a checkpoint, and `grainreel sweep --resume` goes on from it.",
                     command, array, after, setup);
    const std::string gatherJob = slurm.submit("gather job", "gather", "gather.out",
                                               "sweep.csv and the sweep's figures, once every run has ended.",
                                               sweep + "--gather" + folder, "", {arrayJob});
    if (o.slurm.dryRun) return 0;
    std::printf(
        "%s: submitted %sjob array %s (%zu runs) and gather job %s; `grainreel sweep --status %s` counts them\n",
        dir.string().c_str(),
        after.empty()
            ? ""
            : ("relaxation array " + after.front() + " (" + std::to_string(relaxations.size()) + " preparations), ")
                  .c_str(),
        arrayJob.c_str(), tasks.size(), gatherJob.c_str(), dir.string().c_str());
    return 0;
}

/// Runs the runs that are not complete on `jobs` processes at once.
int runLocally(const fs::path& dir, const Plan& plan, const SweepOptions& o, const std::string& self,
               Interrupts* interrupts) {
    std::vector<std::size_t> todo;
    for (std::size_t i = 0; i < plan.runs.size(); ++i) {
        if (toRun(stateOf(dir, plan.runs[i]), o.retryFailed)) todo.push_back(i);
    }
    const int jobs = o.jobs > 0 ? o.jobs : std::max(1u, std::thread::hardware_concurrency());
    ProcessPool pool(jobs);
    if (interrupts) interrupts->setStopAction([&pool] { pool.signalAll(SIGTERM); });
    struct Reset {
        Interrupts* interrupts;
        ~Reset() {
            if (interrupts) interrupts->setStopAction({});
        }
    } reset{interrupts};
    fs::create_directories(dir / "logs");
    // Each preparation shared by several runs is relaxed once, all of them in parallel first; its
    // runs start from the state (bit-identical to relaxing on their own, app/run/RelaxedState.hpp).
    fs::create_directories(dir / "relaxed");
    if (o.sharedRelaxation)
        for (const Run* run : preparationsToRelax(dir, plan, todo)) {
            if (interrupts && interrupts->signal()) break;
            // A failed relaxation: its runs relax on their own, and fail there with the reason.
            pool.start(relaxArguments(self, plan, *run, dir), relaxLogOf(dir, *run), [](const ChildResult&) {});
        }
    pool.wait();
    const auto began = Clock::now();
    int done = 0, failed = 0;
    const bool terminal = ::isatty(2);
    const auto report = [&] {
        if (o.quiet) return;
        const double wall = std::chrono::duration<double>(Clock::now() - began).count();
        const double eta = done > 0 ? wall / done * double(todo.size() - done) : 0.0;
        std::fprintf(stderr, "%ssweep: %d of %zu runs done, %d running, %d failed, ETA %.0f s%s", terminal ? "\r" : "",
                     done, todo.size(), pool.running(), failed, eta, terminal ? "   " : "\n");
        std::fflush(stderr);
    };
    for (std::size_t i : todo) {
        if (interrupts && interrupts->signal()) break;
        const Run& run = plan.runs[i];
        const bool resume = resumesFromCheckpoint(dir, run);
        fs::create_directories(runDir(dir, run).parent_path());
        pool.start(runArguments(self, plan, run, dir, resume), logOf(dir, run), [&](const ChildResult& r) {
            ++done;
            // 0 complete, 3 stalled (a result), 130/143 interrupted (resumable): not failures.
            if (r.exitStatus != 0 && r.exitStatus != 3 && r.exitStatus != 130 && r.exitStatus != 143) ++failed;
            report();
        });
        if (terminal) report();  // a terminal's line shows the runs starting too; a log gets one line a run
    }
    pool.wait();
    if (!o.quiet && terminal) std::fprintf(stderr, "\n");
    writeTable(dir, plan);
    if (interrupts && interrupts->signal()) {
        std::fprintf(stderr, "grainreel: sweep %s interrupted; `grainreel sweep --resume %s` goes on\n",
                     dir.string().c_str(), dir.string().c_str());
        return Interrupts::exitStatus(interrupts->signal());
    }
    const Counts c = countStates(dir, plan);
    if (!o.quiet)
        std::printf("%s: %d completed, %d stalled, %d failed of %zu runs; sweep.csv written\n", dir.string().c_str(),
                    c.complete, c.stalled, c.failed + c.noRoom, plan.runs.size());
    return c.failed + c.noRoom > 0 || c.pending > 0 || c.interrupted > 0 ? 1 : 0;
}

}  // namespace

std::vector<int> parseSeeds(const std::string& text) {
    std::vector<int> seeds;
    std::istringstream items(text);
    const auto number = [&text](const std::string& s) {
        std::size_t used = 0;
        long v = -1;
        try {
            v = std::stol(s, &used);
        } catch (const std::exception&) {}
        if (used != s.size() || v < 0 || v > 2147483647)
            throw std::invalid_argument("--seeds " + text + ": '" + s +
                                        "' is not a seed (allowed: 0..2147483647, as 1-8 or 1,3,5)");
        return static_cast<int>(v);
    };
    for (std::string item; std::getline(items, item, ',');) {
        const auto dash = item.find('-', 1);
        if (dash == std::string::npos) {
            seeds.push_back(number(item));
            continue;
        }
        const int from = number(item.substr(0, dash)), to = number(item.substr(dash + 1));
        if (to < from || to - from > 100000)
            throw std::invalid_argument("--seeds " + text + ": '" + item +
                                        "' is not a range (allowed: FROM-TO, FROM <= TO)");
        for (int s = from; s <= to; ++s) seeds.push_back(s);
    }
    if (seeds.empty()) throw std::invalid_argument("--seeds " + text + ": no seed");
    std::vector<int> unique;
    for (int s : seeds)
        if (std::find(unique.begin(), unique.end(), s) == unique.end()) unique.push_back(s);
    return unique;
}

int runSweep(const SweepOptions& o, const std::string& self, Interrupts* interrupts) {
    const bool existing = o.resume || o.status || !o.task.empty() || o.relaxTask >= 0 || o.gather;
    const fs::path dir = existing ? fs::path(o.outputDir.empty() ? o.target : o.outputDir)
                                  : fs::path(o.outputDir.empty() ? "out/sweep" : o.outputDir);
    Plan plan;
    if (existing) {
        plan = planOf(dir, o);
    } else {
        plan = makePlan(o);
        // The same sweep again resumes it; another one in the same folder is refused.
        if (fs::exists(dir / "sweep.json")) {
            const Plan earlier = planOf(dir, o);
            if (earlier.manifest() != plan.manifest())
                throw std::runtime_error(dir.string() +
                                         " holds another sweep (its sweep.json differs: scene, axes, seeds, "
                                         "--set or --pictures); `grainreel sweep --resume " +
                                         dir.string() + "` goes on with it, or choose another -o");
        } else if (!o.slurm.dryRun) {  // a dry run writes nothing
            fs::create_directories(dir);
            writeFileAtomically(dir / "sweep.json", plan.manifest().dump(2) + "\n");
        }
    }
    if (o.status) return printStatus(dir, plan);
    if (o.gather) {
        writeTable(dir, plan);
        return 0;
    }
    if (!o.task.empty()) return runTasks(dir, plan, o, self, interrupts);
    if (o.relaxTask >= 0) {
        const std::vector<std::uint64_t> preparations = preparationsOf(plan);
        if (o.relaxTask >= static_cast<int>(preparations.size()))
            throw std::invalid_argument("--relax-task " + std::to_string(o.relaxTask) +
                                        ": the sweep has preparations 0.." + std::to_string(preparations.size() - 1));
        const Run& run = *std::find_if(plan.runs.begin(), plan.runs.end(),
                                       [&](const Run& r) { return r.preparation == preparations[o.relaxTask]; });
        if (fs::exists(fs::path(relaxedFile(dir, run).string() + ".json"))) return 0;
        fs::create_directories(dir / "relaxed");
        execInto(relaxLogOf(dir, run), relaxArguments(self, plan, run, dir));
    }
    if (o.slurm.enabled) return submitToSlurm(dir, plan, o, self);
    return runLocally(dir, plan, o, self, interrupts);
}

}  // namespace grainreel::app
