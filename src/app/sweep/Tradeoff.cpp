#include "app/sweep/Tradeoff.hpp"

#include "app/OutputFiles.hpp"
#include "app/sweep/Processes.hpp"
#include "app/sweep/Slurm.hpp"
#include "observe/Csv.hpp"

#include "render/ImageCompare.hpp"
#include "render/Plot.hpp"
#include "render/Png.hpp"
#include "render/Renderer.hpp"
#include "render/VideoDecoder.hpp"
#include "scene/OverrideValue.hpp"
#include "scene/SceneParser.hpp"

#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <thread>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>

namespace grainreel::app {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ------------------------------------------------------------------------- the settings

enum class PictureKind { Movie, Snapshots };

/// movie.KEY, movie[i].KEY, snapshots.KEY, snapshots[i].KEY.
struct PictureKey {
    PictureKind kind;
    std::optional<std::size_t> index;
    std::string leaf;
};

std::optional<PictureKey> pictureKey(const std::string& key) {
    static const std::regex pattern(R"(^(movie|snapshots)(?:\[([0-9]+)\])?\.([A-Za-z0-9_-]+)$)");
    std::smatch m;
    if (!std::regex_match(key, m, pattern)) return std::nullopt;
    PictureKey k{m[1] == "movie" ? PictureKind::Movie : PictureKind::Snapshots, std::nullopt, m[3]};
    if (m[2].matched) k.index = std::stoul(m[2]);
    return k;
}

const char* tableName(PictureKind kind) { return kind == PictureKind::Movie ? "movie" : "snapshots"; }

/// What one setting runs.
struct Setting {
    std::string label;                     ///< its values, joined by spaces
    std::vector<std::string> overrides;    ///< physics knobs: key=value, given to the child as --set
    std::optional<scene::SceneSpec> spec;  ///< picture knobs: the scene as run (written to a file)
};

/// A --vary value as a TOML node, read as --set reads values: TOML, or else a bare word as a
/// string (docs/scene.md, "Overrides").
toml::table valueTable(const std::string& key, const std::string& value) {
    std::string problem;
    std::optional<toml::table> parsed = scene::parseOverrideValue(value, problem, "--vary " + key);
    if (!parsed) throw std::invalid_argument("--vary " + key + ": value '" + value + "' is not a TOML value");
    return std::move(*parsed);
}

/// The scene with every movie frame also written as PNG (fast compression): a lossless twin.
scene::SceneSpec withPngFrames(scene::SceneSpec spec) {
    for (scene::MovieSpec& m : spec.movies) {
        m.pngFrames = true;
        m.pngCompression = 1;
    }
    return spec;
}

/// The scene of setting i of a picture knob: the base scene (every default filled in) with the
/// varied keys set in the picture tables they name. Only the kind of picture varied is kept,
/// and no figures, so that the cost is the pictures' and the physics'.
scene::SceneSpec pictureScene(const scene::SceneSpec& base, const std::vector<VariedKey>& vary, std::size_t i,
                              const std::string& label) {
    toml::table scene = toml::parse(scene::resolvedSceneToml(base));
    for (const VariedKey& v : vary) {
        const PictureKey k = *pictureKey(v.key);
        const char* name = tableName(k.kind);
        toml::array* tables = scene[name].as_array();
        const std::size_t n = tables ? tables->size() : 0;
        if (n == 0)
            throw std::invalid_argument("--vary " + v.key + ": the scene has no [[" + name +
                                        "]] table (allowed: " + name + ".* keys need a [[" + name + "]] in the scene)");
        if (k.index && *k.index >= n)
            throw std::invalid_argument("--vary " + v.key + ": the scene has " + std::to_string(n) + " [[" + name +
                                        "]] table" + (n == 1 ? "" : "s") + " (allowed: " + name + "[0] to " + name +
                                        "[" + std::to_string(n - 1) + "])");
        const toml::table value = valueTable(v.key, v.values[i]);
        for (std::size_t t = 0; t < n; ++t)
            if (!k.index || *k.index == t) tables->at(t).as_table()->insert_or_assign(k.leaf, *value.get("v"));
    }
    std::ostringstream text;
    text << scene;
    scene::SceneSpec spec = scene::parseSceneText(text.str(), "--vary " + label);
    // Pictures only: everything else must read back exactly as the base scene.
    scene::SceneSpec rest = spec;
    rest.movies = base.movies;
    rest.snapshots = base.snapshots;
    if (scene::resolvedSceneToml(rest) != scene::resolvedSceneToml(base))
        throw std::logic_error("tradeoff: setting " + label + " changed more than the pictures");
    const PictureKind kind = pictureKey(vary.front().key)->kind;
    if (kind == PictureKind::Movie)
        spec.snapshots.clear();
    else
        spec.movies.clear();
    spec.figures.clear();
    return spec;
}

// ----------------------------------------------------------------------- one run's outputs

/// A profile figure's curves: (time, side, z_low) -> value, as in its CSV.
using ProfileValues = std::map<std::string, double>;

/// What one run cost and what it produced.
struct RunResult {
    bool ok = false;
    double wallSeconds = 0.0;     ///< the run's own clock (summary.json): relaxation and run
    double processSeconds = 0.0;  ///< the child process from start to exit (pictures finished)
    double cpuSeconds = 0.0;      ///< user + system time of the child process
    double events = 0.0, collisions = 0.0, peakMiB = 0.0, outputMiB = 0.0;
    std::vector<double> t, zCentre, vCentre, zBottom;  ///< centre of mass height and velocity, pile bottom
    double dissipated = 0.0;                           ///< E(0) - E(end), J
    double cracks = 0.0;                               ///< cracks found (when the scene has a crack diagram)
    double crackHeight = kNaN;                         ///< mean height of the cracks at their birth, m
    std::vector<ProfileValues> profiles;               ///< per profile figure of the scene
};

std::uintmax_t bytesOf(const fs::path& path) {
    if (fs::is_regular_file(path)) return fs::file_size(path);
    std::uintmax_t bytes = 0;
    if (fs::is_directory(path))
        for (const auto& e : fs::recursive_directory_iterator(path))
            if (e.is_regular_file()) bytes += e.file_size();
    return bytes;
}

/// Reads a finished run's folder: summary, time series, profile figures, crack diagram.
void readOutputs(const scene::SceneSpec& spec, const fs::path& dir, RunResult& r) {
    std::ifstream summaryFile(dir / "summary.json");
    const nlohmann::json summary = nlohmann::json::parse(summaryFile);
    r.wallSeconds = summary["wall_seconds"].get<double>();
    r.events = summary["events"].get<double>();
    r.collisions = summary["collisions"].get<double>() + summary["wall_collisions"].get<double>();
    const double mass = summary["total_mass"].get<double>();
    const double g = summary["gravity_z"].get<double>();
    r.outputMiB = bytesOf(dir) / 1048576.0;

    // timeseries.csv: centre of mass from e_pot = -M g z_cm (g along z) and p_z = M v_cm.
    double first = 0.0, last = 0.0;
    bool haveFirst = false;
    for (const auto& row : observe::readCsvRows(dir / "timeseries.csv")) {
        const auto num = [&row](const char* name) { return std::stod(row.at(name)); };
        const double energy = num("e_trans") + num("e_rot") + num("e_pot");
        if (!haveFirst) first = energy, haveFirst = true;
        last = energy;
        r.t.push_back(num("t"));
        r.zCentre.push_back(g != 0.0 ? num("e_pot") / (-mass * g) : 0.0);
        r.vCentre.push_back(num("momentum_z") / mass);
        r.zBottom.push_back(num("z_bottom"));
    }
    r.dissipated = first - last;

    for (const scene::FigureSpec& fig : spec.figures) {
        if (fig.kind == scene::FigureKind::Profile) {
            ProfileValues& values = r.profiles.emplace_back();
            for (const auto& row : observe::readCsvRows(dir / (fig.name + ".csv")))
                values[row.at("t") + "," + row.at("side") + "," + row.at("z_low")] = std::stod(row.at("value"));
        } else if (fig.kind == scene::FigureKind::CrackDiagram) {
            // A crack's height: the middle of its gap when it is first seen.
            std::map<std::string, double> birthHeight;
            for (const auto& row : observe::readCsvRows(dir / (fig.name + ".csv")))
                birthHeight.try_emplace(row.at("id"), 0.5 * (std::stod(row.at("z_low")) + std::stod(row.at("z_high"))));
            r.cracks = static_cast<double>(observe::readCsvRows(dir / (fig.name + "_summary.csv")).size());
            double sum = 0.0;
            for (const auto& [id, z] : birthHeight) sum += z;
            r.crackHeight = birthHeight.empty() ? kNaN : sum / birthHeight.size();
        }
    }
}

/// `self run SCENE ...` for one run of the study.
std::vector<std::string> runArguments(const std::string& self, const std::string& scenePath,
                                      const std::vector<std::string>& sets, bool keepPictures, int seed,
                                      const fs::path& dir) {
    std::vector<std::string> args{self,         "run",     scenePath, "-o",
                                  dir.string(), "--quiet", "--set",   "seed=" + std::to_string(seed)};
    for (const std::string& s : sets) {
        args.push_back("--set");
        args.push_back(s);
    }
    if (!keepPictures) args.push_back("--no-movies");
    return args;
}

/// Beside a run's folder: what its process cost (wait4's rusage), for whichever process gathers.
fs::path costFile(const fs::path& dir) { return dir.parent_path() / (dir.filename().string() + ".cost.json"); }

void writeCost(const fs::path& dir, const ChildResult& child) {
    const nlohmann::json cost{{"exit_status", child.exitStatus},
                              {"process_seconds", child.seconds},
                              {"cpu_seconds", child.cpuSeconds},
                              {"peak_mib", child.peakMiB}};
    writeFileAtomically(costFile(dir), cost.dump() + "\n");
}

/// A run as its folder and its cost file tell it; not ok when it failed or never ran.
RunResult readRun(const fs::path& dir, const scene::SceneSpec& spec) {
    RunResult r;
    if (!fs::exists(costFile(dir))) return r;
    const nlohmann::json cost = nlohmann::json::parse(readFile(costFile(dir)));
    if (cost.at("exit_status").get<int>() != 0) return r;
    r.processSeconds = cost.at("process_seconds").get<double>();
    r.cpuSeconds = cost.at("cpu_seconds").get<double>();
    r.peakMiB = cost.at("peak_mib").get<double>();
    readOutputs(spec, dir, r);
    r.ok = true;
    return r;
}

/// One run of the study: what it is, where, and whether it is one of the compared settings (not
/// a lossless twin or the truth).
struct PlannedRun {
    std::string what;
    fs::path dir;
    std::size_t setting = 0;
    int seed = 0;
    std::optional<scene::SceneSpec> spec;  ///< picture knobs: the scene as run
    bool compared = true;
};

/// The study's own command line (absolute paths), for its Slurm tasks and gather job.
std::string studyCommand(const std::string& self, const TradeoffOptions& o, const fs::path& out) {
    std::string command = shellQuoted(self) + " tradeoff " + shellQuoted(fs::absolute(o.scenePath).string());
    for (const VariedKey& v : o.vary) {
        std::string values;
        for (const std::string& value : v.values) values += (values.empty() ? "" : ",") + value;
        command += " --vary " + shellQuoted(v.key + "=" + values);
    }
    std::string seeds;
    for (int seed : o.seeds) seeds += (seeds.empty() ? "" : ",") + std::to_string(seed);
    command += " --seeds " + seeds + " --reference " + std::to_string(o.reference);
    for (const std::string& set : o.sets) command += " --set " + shellQuoted(set);
    if (o.keepPictures) command += " --keep-movies";
    return command + " -o " + shellQuoted(out.string());
}

// ------------------------------------------------------------------------------ statistics

double mean(const std::vector<double>& v) {
    double s = 0.0;
    for (double x : v) s += x;
    return v.empty() ? kNaN : s / v.size();
}
double spread(const std::vector<double>& v) {
    if (v.size() < 2) return 0.0;
    const double m = mean(v);
    double s = 0.0;
    for (double x : v) s += (x - m) * (x - m);
    return std::sqrt(s / (v.size() - 1));
}
std::vector<double> finite(std::vector<double> v) {
    std::erase_if(v, [](double x) { return !std::isfinite(x); });
    return v;
}

/// An error and the reference's spread it is set against.
struct Error {
    double error = 0.0, spread = 0.0;
};

/// Linear interpolation of a run's series at time t (clamped at the ends).
double at(const RunResult& r, const std::vector<double>& y, double t) {
    if (r.t.empty()) return 0.0;
    const auto it = std::lower_bound(r.t.begin(), r.t.end(), t);
    if (it == r.t.begin()) return y.front();
    if (it == r.t.end()) return y.back();
    const std::size_t k = static_cast<std::size_t>(it - r.t.begin());
    const double w = (t - r.t[k - 1]) / (r.t[k] - r.t[k - 1]);
    return (1.0 - w) * y[k - 1] + w * y[k];
}

/// RMS over time of the difference of the seed means, and RMS over time of the reference's
/// seed-to-seed standard deviation, on the reference's sample times (other settings are
/// interpolated, so settings with other sampling intervals compare fairly).
Error seriesError(const std::vector<RunResult>& runs, const std::vector<RunResult>& ref,
                  std::vector<double> RunResult::*member) {
    if (runs.empty() || ref.empty() || ref.front().t.empty()) return {};
    double end = 1e300;
    for (const auto* set : {&runs, &ref})
        for (const RunResult& r : *set) end = std::min(end, r.t.empty() ? 0.0 : r.t.back());
    double err = 0.0, spr = 0.0;
    std::size_t n = 0;
    for (double t : ref.front().t) {
        if (t > end) break;
        std::vector<double> a, b;
        for (const RunResult& r : runs) a.push_back(at(r, r.*member, t));
        for (const RunResult& r : ref) b.push_back(at(r, r.*member, t));
        err += std::pow(mean(a) - mean(b), 2);
        spr += std::pow(spread(b), 2);
        ++n;
    }
    return n ? Error{std::sqrt(err / n), std::sqrt(spr / n)} : Error{};
}

/// Profile f: over the bins (time, side, layer) that every run of both settings has, of the
/// value, or of log10 of it when the figure is drawn log-lin (pp spans decades), the RMS
/// difference of the seed means and the RMS seed spread of the reference. `bins` gets how many
/// were compared.
Error profileError(const std::vector<RunResult>& runs, const std::vector<RunResult>& ref, std::size_t f, bool logScale,
                   std::size_t& bins) {
    bins = 0;
    if (runs.empty() || ref.empty()) return {kNaN, kNaN};
    const auto valueIn = [&](const RunResult& r, const std::string& key) -> std::optional<double> {
        const auto it = r.profiles[f].find(key);
        if (it == r.profiles[f].end()) return std::nullopt;
        if (logScale) return it->second > 0.0 ? std::optional(std::log10(it->second)) : std::nullopt;
        return it->second;
    };
    double err = 0.0, spr = 0.0;
    for (const auto& [key, unused] : ref.front().profiles[f]) {
        std::vector<double> a, b;
        for (const RunResult& r : runs)
            if (const auto v = valueIn(r, key)) a.push_back(*v);
        for (const RunResult& r : ref)
            if (const auto v = valueIn(r, key)) b.push_back(*v);
        if (a.size() != runs.size() || b.size() != ref.size()) continue;
        err += std::pow(mean(a) - mean(b), 2);
        spr += std::pow(spread(b), 2);
        ++bins;
    }
    return bins ? Error{std::sqrt(err / bins), std::sqrt(spr / bins)} : Error{kNaN, kNaN};
}

/// A scalar per run: |difference of the seed means| and the reference's spread (runs without
/// the value, NaN, are left out).
Error scalarError(const std::vector<RunResult>& runs, const std::vector<RunResult>& ref, double RunResult::*member) {
    std::vector<double> a, b;
    for (const RunResult& r : runs) a.push_back(r.*member);
    for (const RunResult& r : ref) b.push_back(r.*member);
    a = finite(a);
    b = finite(b);
    if (a.empty() || b.empty()) return {kNaN, kNaN};
    return {std::abs(mean(a) - mean(b)), spread(b)};
}

/// The series with its points (and their labels) in the order of x, so that its line joins
/// neighbouring costs.
render::PlotSeries sortedByX(const render::PlotSeries& s) {
    std::vector<std::size_t> order(s.x.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(), [&s](std::size_t a, std::size_t b) { return s.x[a] < s.x[b]; });
    render::PlotSeries sorted = s;
    for (std::size_t k = 0; k < order.size(); ++k) {
        sorted.x[k] = s.x[order[k]];
        sorted.y[k] = s.y[order[k]];
        if (order[k] < s.pointLabels.size() && k < sorted.pointLabels.size())
            sorted.pointLabels[k] = s.pointLabels[order[k]];
    }
    return sorted;
}

std::string format(double x) {
    if (std::isnan(x)) return "nan";
    if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", x);
    return buf;
}
/// For the Markdown tables: "–" where there is no number.
std::string cell(double x) { return std::isnan(x) ? "–" : std::isinf(x) ? "∞" : format(x); }

double meanOf(const std::vector<RunResult>& runs, double RunResult::*member) {
    std::vector<double> v;
    for (const RunResult& r : runs) v.push_back(r.*member);
    return mean(v);
}

/// Log y when the positive values span more than a decade.
bool wantsLogY(const std::vector<render::PlotSeries>& series) {
    double lo = 1e300, hi = 0.0;
    for (const auto& s : series)
        for (double y : s.y)
            if (y > 0.0 && std::isfinite(y)) lo = std::min(lo, y), hi = std::max(hi, y);
    return hi > 10.0 * lo;
}

void writePlot(const fs::path& out, render::PlotSpec& plot) {
    plot.width = 800;
    plot.height = 560;
    render::writePlotSvg((out / "pareto.svg").string(), plot);
    render::writePlotPdf((out / "pareto.pdf").string(), plot);
    render::Renderer renderer;
    render::writePng((out / "pareto.png").string(), renderer.render(render::plotFrame(plot)));
}

// --------------------------------------------------------------------------- picture errors

/// The error of a picture over frames.
struct FrameErrors {
    render::PixelError error;  ///< over all frames
    double worstFramePsnr = std::numeric_limits<double>::infinity();
    void add(const render::PixelError& e) {
        error += e;
        worstFramePsnr = std::min(worstFramePsnr, render::psnr(e.meanSquared()));
    }
    /// Another set of frames (another seed's run).
    void merge(const FrameErrors& other) {
        error += other.error;
        worstFramePsnr = std::min(worstFramePsnr, other.worstFramePsnr);
    }
};

/// One picture output of one run, against the lossless reference of the same seed.
struct PictureResult {
    double mib = 0.0;
    FrameErrors whole;  ///< the whole pictures
    long frames = 0;
    /// Movies: the same over the view alone (below the time stamp, left of the key), without the
    /// text, whose hinted glyphs on whole pixels cannot be one picture at every size
    /// (docs/tradeoffs.md).
    FrameErrors view;
    /// Movies across resolutions: the setting's own PNG frames (lossless) against the
    /// reference's, over the view: the resolution's loss without the encoder's.
    FrameErrors lossless;
    long losslessFrames = 0;
    std::string problem;  ///< why it could not be compared (empty: it was)
};

/// A movie's frames in a run (summary.json "movies"): their size, and where the view lies in them
/// (the time stamp above it, the key right of it).
struct MovieLayout {
    int width = 0, height = 0;
    double viewTop = -1.0;    ///< pixel row of the view's top; -1: the run does not say
    double viewRight = -1.0;  ///< pixel column of the view's right edge; -1: the frame's
};

std::map<std::string, MovieLayout> movieLayouts(const fs::path& dir) {
    std::map<std::string, MovieLayout> layouts;
    std::ifstream file(dir / "summary.json");
    if (!file) return layouts;
    const nlohmann::json summary = nlohmann::json::parse(file);
    if (summary.contains("movies"))
        for (const auto& [name, m] : summary["movies"].items())
            layouts[name] = {m.value("width", 0), m.value("height", 0), m.value("view_top_px", -1.0),
                             m.value("view_right_px", -1.0)};
    return layouts;
}

/// movieLayouts of each run folder, read once: every movie of every setting looks its folders up.
class MovieLayouts {
public:
    /// `movie`'s layout in the run in dir; a default one where the run does not list the movie.
    MovieLayout of(const fs::path& dir, const std::string& movie) {
        auto [it, fresh] = m_byDir.try_emplace(dir);
        if (fresh) it->second = movieLayouts(dir);
        const auto layout = it->second.find(movie);
        return layout == it->second.end() ? MovieLayout{} : layout->second;
    }

private:
    std::map<fs::path, std::map<std::string, MovieLayout>> m_byDir;
};

/// Compares one picture with its reference, on the smaller of the two grids: the larger is
/// resampled to it by area averaging (render::resampleArea). Where both layouts say where the
/// view lies, also over the view alone: both cut left of the key at widths in the proportion of
/// their heights (the key's width is rounded to whole pixels at each size, so whole frames are
/// not quite in proportion, and a 0.2 % stretch costs several dB at the discs' edges), and every
/// row that overlaps the time stamp's rows of either image (and the pixel below, for the
/// baseline's rounding) left out.
void compareFrame(const render::Image& image, const render::Image& reference, const MovieLayout& layout,
                  const MovieLayout& referenceLayout, FrameErrors* all, FrameErrors* view) {
    const auto sameGrid = [](const render::Image& x, const render::Image& y) {
        const int w = std::min(x.width, y.width), h = std::min(x.height, y.height);
        return std::pair{render::resampleArea(x, w, h), render::resampleArea(y, w, h)};
    };
    if (all) {
        const auto [a, b] = sameGrid(image, reference);
        all->add(render::pixelError(a, b));
    }
    if (!view || layout.viewTop < 0.0 || referenceLayout.viewTop < 0.0) return;
    const auto viewRight = [](const render::Image& i, const MovieLayout& l) {
        return l.viewRight >= 0.0 ? std::min(l.viewRight, double(i.width)) : double(i.width);
    };
    // The width on the lower picture, then the higher one's in proportion.
    const bool imageIsLower = image.height <= reference.height;
    const render::Image& lower = imageIsLower ? image : reference;
    const render::Image& higher = imageIsLower ? reference : image;
    const int lowerWidth =
        std::max(1, int(std::floor(viewRight(lower, imageIsLower ? layout : referenceLayout) + 1e-9)));
    const int higherWidth =
        std::clamp(int(std::lround(double(lowerWidth) * higher.height / lower.height)), 1, higher.width);
    const render::Image lowerView = render::cropImage(lower, 0, 0, lowerWidth, lower.height);
    const render::Image higherView = render::cropImage(higher, 0, 0, higherWidth, higher.height);
    const auto [a, b] = imageIsLower ? sameGrid(lowerView, higherView) : sameGrid(higherView, lowerView);
    const double rows = std::max((layout.viewTop + 1.0) * a.height / image.height,
                                 (referenceLayout.viewTop + 1.0) * a.height / reference.height);
    const int skip = std::clamp(int(std::ceil(rows - 1e-9)), 0, a.height);
    view->add(render::pixelError(render::cropImage(a, 0, skip, a.width, a.height - skip),
                                 render::cropImage(b, 0, skip, b.width, b.height - skip)));
}

std::vector<fs::path> framesIn(const fs::path& dir) {
    std::vector<fs::path> files;
    if (fs::is_directory(dir))
        for (const auto& e : fs::directory_iterator(dir))
            if (e.path().extension() == ".png") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    return files;
}

/// Movie m of a run: its MP4, decoded frame by frame, against the PNG frames of the reference;
/// with losslessDir (a run of the same setting with PNG frames) also those frames.
PictureResult compareMovie(const scene::MovieSpec& movie, const fs::path& dir, const fs::path& truthDir,
                           const std::optional<fs::path>& losslessDir, MovieLayouts& layouts) {
    PictureResult r;
    r.mib = (bytesOf(dir / (movie.name + ".mp4")) + bytesOf(dir / (movie.name + "_frames"))) / 1048576.0;
    const std::vector<fs::path> truth = framesIn(truthDir / (movie.name + "_frames"));
    const MovieLayout layout = layouts.of(dir, movie.name), truthLayout = layouts.of(truthDir, movie.name);
    // The encoder pads odd sizes; the frame is what the run drew (wider than movie.width with a key).
    const int frameWidth = layout.width > 0 ? layout.width : movie.width;
    const int frameHeight = layout.height > 0 ? layout.height : movie.height;
    std::vector<fs::path> own;
    MovieLayout ownLayout;
    if (losslessDir) {
        own = framesIn(*losslessDir / (movie.name + "_frames"));
        ownLayout = layouts.of(*losslessDir, movie.name);
    }
    // One pass: each reference frame is read once, for the MP4's frame and the lossless one.
    render::VideoDecoder decoder((dir / (movie.name + ".mp4")).string());
    render::Image frame;
    std::size_t k = 0;
    while (decoder.next(frame)) {
        if (k < truth.size()) {
            const render::Image reference = render::readPng(truth[k].string());
            compareFrame(render::cropImage(frame, frameWidth, frameHeight), reference, layout, truthLayout, &r.whole,
                         &r.view);
            ++r.frames;
            if (k < own.size()) {
                compareFrame(render::readPng(own[k].string()), reference, ownLayout, truthLayout, nullptr, &r.lossless);
                ++r.losslessFrames;
            }
        }
        ++k;
    }
    if (k != truth.size())
        r.problem =
            movie.name + ".mp4 has " + std::to_string(k) + " frames, the reference " + std::to_string(truth.size());
    if (losslessDir && own.size() != truth.size() && r.problem.empty())
        r.problem = movie.name + "_frames (lossless) has " + std::to_string(own.size()) + " frames, the reference " +
                    std::to_string(truth.size());
    return r;
}

PictureResult compareStrip(const scene::SnapshotsSpec& strip, const fs::path& dir, const fs::path& truthDir) {
    PictureResult r;
    const fs::path file = dir / (strip.name + ".png");
    r.mib = bytesOf(file) / 1048576.0;
    compareFrame(render::readPng(file.string()), render::readPng((truthDir / (strip.name + ".png")).string()), {}, {},
                 &r.whole, nullptr);
    r.frames = 1;
    return r;
}

/// Aspect ratios must agree for a frame-by-frame comparison across sizes (1 % allows the
/// rounding of pixel sizes, e.g. 360 x 1080 against 239 x 720).
void checkAspect(const std::string& label, const std::string& name, int w, int h, int refW, int refH) {
    const double a = double(w) / h, b = double(refW) / refH;
    if (std::abs(a / b - 1.0) > 0.01)
        throw std::invalid_argument("--vary " + label + ": picture '" + name + "' is " + std::to_string(w) + "x" +
                                    std::to_string(h) + ", the reference " + std::to_string(refW) + "x" +
                                    std::to_string(refH) +
                                    " (allowed: the reference's aspect ratio within 1 %, so that frames can be "
                                    "compared; vary width and height together)");
}

}  // namespace

bool isPictureKey(const std::string& key) { return pictureKey(key).has_value(); }

namespace {

/// A study, planned: every process of a Slurm study (each task, the gather job) makes the same
/// plan from the same options.
struct Study {
    std::size_t count = 0;  ///< settings
    std::string keys;       ///< the varied keys, "a, b"
    bool pictures = false;  ///< a picture knob
    PictureKind kind = PictureKind::Movie;
    scene::SceneSpec base;
    std::vector<Setting> settings;
    fs::path out;
    bool sizesVary = false;  ///< a movie knob across resolutions: each setting also has lossless frames
    std::vector<PlannedRun> runs;

    // Each run's folder: runs/setting<v>/seed<s> (with PNG frames: lossless-seed<s>); the
    // lossless reference's: runs/truth/seed<s>.
    fs::path settingDir(std::size_t v) const { return out / "runs" / ("setting" + std::to_string(v)); }
    fs::path runDir(std::size_t v, int seed) const { return settingDir(v) / ("seed" + std::to_string(seed)); }
    fs::path truthDir(int seed) const { return out / "runs" / "truth" / ("seed" + std::to_string(seed)); }
    fs::path losslessDir(std::size_t v, int seed) const {
        return settingDir(v) / ("lossless-seed" + std::to_string(seed));
    }
};

/// The varied keys: the same number of values each, all of one kind (throws naming the key).
void checkVariedKeys(const TradeoffOptions& o, Study& study) {
    study.count = o.settings();
    for (const VariedKey& v : o.vary) {
        if (v.values.size() != study.count)
            throw std::invalid_argument("--vary " + v.key + ": " + std::to_string(v.values.size()) +
                                        " values, but --vary " + o.vary.front().key + " has " +
                                        std::to_string(study.count) +
                                        " (allowed: the same number for every --vary, zipped)");
        study.keys += (study.keys.empty() ? "" : ", ") + v.key;
    }
    if (study.count == 0) throw std::invalid_argument("--vary: no settings");
    if (o.reference < 0 || o.reference >= static_cast<int>(study.count))
        throw std::invalid_argument("--reference must index one of the --vary values (allowed: 0 to " +
                                    std::to_string(study.count - 1) + ")");
    study.pictures = isPictureKey(o.vary.front().key);
    for (const VariedKey& v : o.vary) {
        if (isPictureKey(v.key) != study.pictures)
            throw std::invalid_argument("--vary " + v.key +
                                        ": picture keys (movie.*, snapshots.*) and other keys "
                                        "cannot be varied together (allowed: all of one kind)");
        if (study.pictures && pictureKey(v.key)->kind != pictureKey(o.vary.front().key)->kind)
            throw std::invalid_argument("--vary " + v.key +
                                        ": vary the keys of one kind of picture at a time "
                                        "(allowed: all movie.* or all snapshots.*)");
    }
    study.kind = study.pictures ? pictureKey(o.vary.front().key)->kind : PictureKind::Movie;
}

/// Every setting, each a valid scene before anything runs; picture knobs at the reference's
/// aspect ratio.
void checkSettings(const TradeoffOptions& o, Study& study) {
    study.base = scene::parseSceneFile(o.scenePath, scene::parseOverrides(o.sets));
    study.settings.assign(study.count, Setting{});
    for (std::size_t i = 0; i < study.count; ++i) {
        Setting& s = study.settings[i];
        for (const VariedKey& v : o.vary) {
            s.label += (s.label.empty() ? "" : " ") + v.values[i];
            s.overrides.push_back(v.key + "=" + v.values[i]);
        }
        if (study.pictures) {
            std::string label;
            for (const std::string& x : s.overrides) label += (label.empty() ? "" : " ") + x;
            s.spec = pictureScene(study.base, o.vary, i, label);
        } else {
            std::vector<std::string> all = o.sets;
            all.insert(all.end(), s.overrides.begin(), s.overrides.end());
            scene::parseSceneFile(o.scenePath, scene::parseOverrides(all));
        }
    }
    if (!study.pictures) return;
    const scene::SceneSpec& ref = *study.settings[o.reference].spec;
    for (std::size_t i = 0; i < study.count; ++i) {
        const scene::SceneSpec& s = *study.settings[i].spec;
        for (std::size_t m = 0; m < s.movies.size(); ++m)
            checkAspect(study.settings[i].overrides.front(), s.movies[m].name, s.movies[m].width, s.movies[m].height,
                        ref.movies[m].width, ref.movies[m].height);
        for (std::size_t m = 0; m < s.snapshots.size(); ++m)
            checkAspect(study.settings[i].overrides.front(), s.snapshots[m].name,
                        s.snapshots[m].panelWidth * int(s.snapshots[m].times.size()), s.snapshots[m].height,
                        ref.snapshots[m].panelWidth * int(ref.snapshots[m].times.size()), ref.snapshots[m].height);
    }
}

/// The runs: each setting over the seeds; for a movie knob also the lossless truth and, across
/// resolutions, each setting's own lossless frames.
void planRuns(const TradeoffOptions& o, Study& study) {
    for (std::size_t v = 0; v < study.count; ++v)
        for (int seed : o.seeds)
            study.runs.push_back({study.keys + " = " + study.settings[v].label, study.runDir(v, seed), v, seed,
                                  study.settings[v].spec, true});
    if (!study.pictures || study.kind != PictureKind::Movie) return;
    // The lossless truth of a movie knob: the reference setting with every frame also as PNG.
    const scene::SceneSpec truth = withPngFrames(*study.settings[o.reference].spec);
    for (int seed : o.seeds)
        study.runs.push_back(
            {"lossless reference (PNG frames)", study.truthDir(seed), std::size_t(o.reference), seed, truth, false});
    // Across resolutions, each other setting once more with PNG frames: its lossless pictures,
    // so that the resolution's loss is told apart from the encoder's.
    const scene::SceneSpec& r = *study.settings[o.reference].spec;
    for (std::size_t v = 0; v < study.count; ++v)
        for (std::size_t m = 0; m < study.settings[v].spec->movies.size(); ++m)
            study.sizesVary = study.sizesVary || study.settings[v].spec->movies[m].width != r.movies[m].width ||
                              study.settings[v].spec->movies[m].height != r.movies[m].height;
    if (!study.sizesVary) return;
    for (std::size_t v = 0; v < study.count; ++v) {
        if (v == static_cast<std::size_t>(o.reference)) continue;
        for (int seed : o.seeds)
            study.runs.push_back({study.keys + " = " + study.settings[v].label + " with PNG frames (lossless)",
                                  study.losslessDir(v, seed), v, seed, withPngFrames(*study.settings[v].spec), false});
    }
}

Study planStudy(const TradeoffOptions& o) {
    Study study;
    checkVariedKeys(o, study);
    checkSettings(o, study);
    study.out = o.outputDir.empty() ? fs::path("out") / ("tradeoff-" + o.vary.front().key) : fs::path(o.outputDir);
    planRuns(o, study);
    return study;
}

/// A run's command; a picture knob's child runs the setting's own scene file (--set cannot
/// reach into [[movie]] tables), kept beside the run: seed3.scene.toml for seed3/.
std::vector<std::string> argumentsOf(const Study& study, const TradeoffOptions& o, const std::string& self,
                                     const PlannedRun& r) {
    fs::create_directories(r.dir);
    if (r.spec) {
        const fs::path file = r.dir.parent_path() / (r.dir.filename().string() + ".scene.toml");
        writeFileAtomically(file, scene::resolvedSceneToml(*r.spec));
        return runArguments(self, file.string(), {}, true, r.seed, r.dir);
    }
    std::vector<std::string> all = o.sets;
    all.insert(all.end(), study.settings[r.setting].overrides.begin(), study.settings[r.setting].overrides.end());
    return runArguments(self, o.scenePath, all, o.keepPictures, r.seed, r.dir);
}

/// `--task I`: one run (a Slurm array task), its cost measured here.
int runTask(const Study& study, const TradeoffOptions& o, const std::string& self) {
    if (o.task >= static_cast<int>(study.runs.size()))
        throw std::invalid_argument("--task " + std::to_string(o.task) + ": the study has runs 0.." +
                                    std::to_string(study.runs.size() - 1));
    const PlannedRun& r = study.runs[o.task];
    std::fprintf(stderr, "tradeoff: %s, seed %d\n", r.what.c_str(), r.seed);
    const ChildResult child = runChild(argumentsOf(study, o, self, r));
    writeCost(r.dir, child);
    return child.exitStatus == 0 ? 0 : 1;
}

/// `--slurm`: the runs as a job array, the comparison as a job after it.
int submitToSlurm(const Study& study, const TradeoffOptions& o, const std::string& self) {
    const fs::path absolute = fs::absolute(study.out);
    SlurmSubmitter slurm(absolute / "slurm", o.slurm);
    const std::string command = studyCommand(self, o, absolute);
    const std::string array = "0-" + std::to_string(study.runs.size() - 1);
    const std::string runs = slurm.submit("job array", "tradeoff", "task-%a.out",
                                          "One run of the study a task, its cost measured by the task.",
                                          command + " --task \"$SLURM_ARRAY_TASK_ID\"", array);
    const std::string gather =
        slurm.submit("gather job", "tradeoff-gather", "gather.out", "The comparison, once every run has ended.",
                     command + " --gather", "", {runs});
    if (!o.slurm.dryRun)
        std::printf("%s: submitted job array %s (%zu runs) and gather job %s, which writes tradeoff.md\n",
                    study.out.string().c_str(), runs.c_str(), study.runs.size(), gather.c_str());
    return 0;
}

/// Every run here, --jobs at once, each a process of its own.
void runLocally(const Study& study, const TradeoffOptions& o, const std::string& self) {
    ProcessPool pool(std::max(1, o.jobs));
    for (const PlannedRun& r : study.runs) {
        std::fprintf(stderr, "tradeoff: %s, seed %d\n", r.what.c_str(), r.seed);
        pool.start(argumentsOf(study, o, self, r), {}, [&r](const ChildResult& child) { writeCost(r.dir, child); });
    }
    pool.wait();
}

/// What the compared runs wrote, by setting in the order of the seeds.
struct Gathered {
    std::vector<std::vector<RunResult>> results;
    std::vector<std::vector<int>> seeds;
    int failures = 0;
};

Gathered gatherRuns(const Study& study) {
    Gathered g;
    g.results.resize(study.count);
    g.seeds.resize(study.count);
    for (const PlannedRun& r : study.runs) {
        RunResult result = readRun(r.dir, r.spec ? *r.spec : study.base);
        if (!result.ok) {
            std::fprintf(stderr, "tradeoff: the run %s, seed %d failed (see %s)\n", r.what.c_str(), r.seed,
                         r.dir.string().c_str());
            ++g.failures;
        } else if (r.compared) {
            g.results[r.setting].push_back(std::move(result));
            g.seeds[r.setting].push_back(r.seed);
        }
    }
    return g;
}

/// The tables' output: tradeoff.csv, tradeoff.md and the Pareto plot.
struct Report {
    std::ofstream csv, md;
    render::PlotSpec pareto;
};

/// Picture knobs: every frame against the lossless reference of the same seed.
void comparePictures(const Study& study, const TradeoffOptions& o, const Gathered& g, Report& report) {
    const std::vector<RunResult>& reference = g.results.at(o.reference);
    report.md << "Pictures do not perturb the physics, so each picture is compared exactly with the reference's of the "
                 "same seed: PSNR over R, G, B of all frames (and of the worst frame), on the smaller of the two grids "
                 "(the larger resampled by area averaging); "
              << (study.kind == PictureKind::Movie
                      ? "the reference is the reference setting's frames as PNG (lossless). "
                      : "the reference is the reference setting's PNG. ")
              << "Wall and CPU seconds are of the whole run process (physics included, the same for every setting). "
                 "Movies also over the view alone (below the time stamp, left of the key: hinted text cannot be the "
                 "same picture at every size)"
              << (study.sizesVary
                      ? ", and, there, each setting's own PNG frames (lossless: the resolution's loss without the "
                        "encoder's; the reference's own frames are the reference)"
                      : "")
              << ".\n\n"
              << "| " << study.keys << " | picture | wall s | CPU s | MiB | PSNR dB (worst frame) | max diff | "
              << "view: PSNR dB (worst) | max diff |"
              << (study.sizesVary ? " lossless view: PSNR dB (worst) | max diff |" : "")
              << "\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |" << (study.sizesVary ? " --- | --- |" : "")
              << "\n";
    report.csv
        << "value,picture,runs,process_seconds,cpu_seconds,picture_mib,psnr_db,worst_frame_psnr_db,max_diff,frames,"
           "err_z_cm,view_psnr_db,view_worst_frame_psnr_db,view_max_diff,"
           "lossless_view_psnr_db,lossless_view_worst_frame_psnr_db,lossless_view_max_diff\n";
    std::map<std::string, render::PlotSeries> series;
    bool anyFinite = false;
    std::vector<std::tuple<std::size_t, std::string, double, double, double, double>> points;
    MovieLayouts layouts;
    for (std::size_t v = 0; v < study.count; ++v) {
        if (g.results[v].empty()) continue;
        const scene::SceneSpec& spec = *study.settings[v].spec;
        std::vector<std::string> names;
        for (const auto& m : spec.movies) names.push_back(m.name);
        for (const auto& s : spec.snapshots) names.push_back(s.name);
        const Error physics = seriesError(g.results[v], reference, &RunResult::zCentre);
        for (std::size_t p = 0; p < names.size(); ++p) {
            PictureResult all;
            std::vector<double> mib;
            for (std::size_t k = 0; k < g.results[v].size(); ++k) {
                const int seed = g.seeds[v][k];
                const fs::path dir = study.runDir(v, seed);
                const fs::path truthDir =
                    study.kind == PictureKind::Movie ? study.truthDir(seed) : study.runDir(o.reference, seed);
                PictureResult r;
                try {
                    const bool twin = study.sizesVary && v != static_cast<std::size_t>(o.reference);
                    r = p < spec.movies.size()
                            ? compareMovie(spec.movies[p], dir, truthDir,
                                           twin ? std::optional(study.losslessDir(v, seed)) : std::nullopt, layouts)
                            : compareStrip(spec.snapshots[p - spec.movies.size()], dir, truthDir);
                } catch (const std::exception& e) {
                    r.problem = e.what();
                }
                if (!r.problem.empty()) {
                    std::fprintf(stderr, "tradeoff: %s = %s, seed %d: %s not compared: %s\n", study.keys.c_str(),
                                 study.settings[v].label.c_str(), seed, names[p].c_str(), r.problem.c_str());
                    all.problem = r.problem;
                }
                mib.push_back(r.mib);
                all.whole.merge(r.whole);
                all.frames += r.frames;
                all.view.merge(r.view);
                all.lossless.merge(r.lossless);
                all.losslessFrames += r.losslessFrames;
            }
            const bool compared = all.problem.empty() && all.frames > 0;
            const double psnr = compared ? render::psnr(all.whole.error.meanSquared()) : kNaN;
            const double worst = compared ? all.whole.worstFramePsnr : kNaN;
            const double maxDiff = compared ? all.whole.error.maxDiff : kNaN;
            const bool haveView = compared && all.view.error.samples > 0;
            const double viewPsnr = haveView ? render::psnr(all.view.error.meanSquared()) : kNaN;
            const double viewWorst = haveView ? all.view.worstFramePsnr : kNaN;
            const double viewMax = haveView ? all.view.error.maxDiff : kNaN;
            // The reference's own frames are the reference: lossless, exact.
            const bool isRef = v == static_cast<std::size_t>(o.reference);
            const bool haveLossless = compared && (isRef || all.lossless.error.samples > 0);
            const double inf = std::numeric_limits<double>::infinity();
            const double losslessPsnr = !haveLossless ? kNaN
                                        : isRef       ? inf
                                                      : render::psnr(all.lossless.error.meanSquared());
            const double losslessWorst = !haveLossless ? kNaN : isRef ? inf : all.lossless.worstFramePsnr;
            const double losslessMax = !haveLossless ? kNaN : isRef ? 0.0 : all.lossless.error.maxDiff;
            const double wall = meanOf(g.results[v], &RunResult::processSeconds);
            const double cpu = meanOf(g.results[v], &RunResult::cpuSeconds);
            report.csv << study.settings[v].label << ',' << names[p] << ',' << g.results[v].size();
            for (double x : {wall, cpu, mean(mib), psnr, worst, maxDiff, double(all.frames) / g.results[v].size(),
                             physics.error, viewPsnr, viewWorst, viewMax, losslessPsnr, losslessWorst, losslessMax})
                report.csv << ',' << format(x);
            report.csv << '\n';
            report.md << "| " << study.settings[v].label
                      << (v == static_cast<std::size_t>(o.reference) ? " (ref.)" : "") << " | " << names[p] << " | "
                      << cell(wall) << " | " << cell(cpu) << " | " << cell(mean(mib)) << " | " << cell(psnr) << " ("
                      << cell(worst) << ") | " << cell(maxDiff) << " | " << cell(viewPsnr) << " (" << cell(viewWorst)
                      << ") | " << cell(viewMax) << " |";
            if (study.sizesVary)
                report.md << ' ' << cell(losslessPsnr) << " (" << cell(losslessWorst) << ") | " << cell(losslessMax)
                          << " |";
            report.md << '\n';
            anyFinite = anyFinite || std::isfinite(psnr);
            points.emplace_back(v, names[p], mean(mib), psnr, cpu, wall);
        }
    }
    // Size against PSNR; when every setting is exact (PNG levels), size against CPU time.
    for (const auto& [v, name, mib, psnr, cpu, wall] : points) {
        render::PlotSeries& s = series[name];
        s.label = name;
        s.markers = true;
        if (anyFinite && !std::isfinite(psnr)) continue;
        s.x.push_back(mib);
        s.y.push_back(anyFinite ? psnr : cpu);
        s.pointLabels.push_back(study.settings[v].label);
    }
    for (auto& [name, s] : series) report.pareto.series.push_back(sortedByX(s));
    report.pareto.xLabel = "output size (MiB)";
    report.pareto.yLabel =
        anyFinite ? "PSNR against the lossless reference (dB)" : "CPU time per run (s); every setting exact";
    const bool anyExact =
        std::any_of(points.begin(), points.end(), [](const auto& p) { return std::isinf(std::get<3>(p)); });
    if (anyFinite && anyExact) report.pareto.title += " (exact settings, ∞ dB, not drawn)";
}

/// Physics knobs: coarse observables against the reference's seed-to-seed spread.
void comparePhysics(const Study& study, const TradeoffOptions& o, const Gathered& g, Report& report) {
    const std::vector<RunResult>& reference = g.results.at(o.reference);
    std::vector<const scene::FigureSpec*> profiles;
    bool crackDiagram = false;
    for (const scene::FigureSpec& fig : study.base.figures) {
        if (fig.kind == scene::FigureKind::Profile) profiles.push_back(&fig);
        crackDiagram = crackDiagram || fig.kind == scene::FigureKind::CrackDiagram;
    }
    report.md << "Errors are against the reference's seed means; \"spread\" is the reference's seed-to-seed standard "
                 "deviation (RMS over time for the series, over the compared bins for the profiles).";
    if (!profiles.empty())
        report.md << " Profiles: RMS over the layers and times every run has, of the value, or of log10 of it (in "
                     "decades) for a figure drawn log-lin.";
    report.md << "\n\n| " << study.keys
              << " | wall s | events | collisions | peak MiB | z_cm err (spread) m | v_cm err (spread) m/s | "
                 "z_bottom err (spread) m |";
    for (const auto* fig : profiles)
        report.md << ' ' << fig->name << " err (spread)" << (fig->logY ? " dex" : "") << " |";
    report.md << " energy dissipated J | cracks |" << (crackDiagram ? " crack height err (spread) m |" : "") << "\n|";
    for (std::size_t c = 0; c < 10 + profiles.size() + (crackDiagram ? 1 : 0); ++c) report.md << " --- |";
    report.md << '\n';
    report.csv << "value,runs,wall_seconds,process_seconds,cpu_seconds,events,collisions,peak_mib,output_mib,"
                  "err_z_cm,spread_z_cm,err_v_cm,spread_v_cm,err_z_bottom,spread_z_bottom";
    for (const auto* fig : profiles)
        report.csv << ",err_" << fig->name << ",spread_" << fig->name << ",bins_" << fig->name;
    report.csv << ",dissipated,err_dissipated,spread_dissipated,cracks,err_cracks,spread_cracks,crack_height,err_crack_"
                  "height,"
                  "spread_crack_height\n";

    // Cost as events, not seconds: events are exact and repeatable, while wall times on a
    // shared machine vary by more than the study.settings differ (the table has both).
    report.pareto.xLabel = "events per run after t = 0";
    report.pareto.yLabel = "error / seed spread";
    // Dear and inaccurate is the corner a trade rarely reaches.
    report.pareto.legendPosition = render::LegendPosition::TopRight;
    std::vector<render::PlotSeries> series(3 + profiles.size() + (crackDiagram ? 1 : 0));
    series[0].label = "centre-of-mass height";
    series[1].label = "centre-of-mass velocity";
    series[2].label = "pile bottom";
    for (std::size_t f = 0; f < profiles.size(); ++f)
        series[3 + f].label = profiles[f]->name + (profiles[f]->logY ? " (log)" : "");
    if (crackDiagram) series.back().label = "crack height";
    for (auto& s : series) s.markers = true;

    for (std::size_t v = 0; v < study.count; ++v) {
        const std::vector<RunResult>& runs = g.results[v];
        if (runs.empty()) continue;
        std::vector<Error> errors{seriesError(runs, reference, &RunResult::zCentre),
                                  seriesError(runs, reference, &RunResult::vCentre),
                                  seriesError(runs, reference, &RunResult::zBottom)};
        std::vector<std::size_t> bins(profiles.size());
        for (std::size_t f = 0; f < profiles.size(); ++f)
            errors.push_back(profileError(runs, reference, f, profiles[f]->logY, bins[f]));
        const Error dissipated = scalarError(runs, reference, &RunResult::dissipated);
        const Error cracks = scalarError(runs, reference, &RunResult::cracks);
        const Error height = scalarError(runs, reference, &RunResult::crackHeight);
        if (crackDiagram) errors.push_back(height);
        std::vector<double> diss, heights;
        for (const RunResult& r : runs) diss.push_back(r.dissipated), heights.push_back(r.crackHeight);

        report.csv << study.settings[v].label << ',' << runs.size();
        for (double x : {meanOf(runs, &RunResult::wallSeconds), meanOf(runs, &RunResult::processSeconds),
                         meanOf(runs, &RunResult::cpuSeconds), meanOf(runs, &RunResult::events),
                         meanOf(runs, &RunResult::collisions), meanOf(runs, &RunResult::peakMiB),
                         meanOf(runs, &RunResult::outputMiB)})
            report.csv << ',' << format(x);
        for (std::size_t e = 0; e < 3; ++e)
            report.csv << ',' << format(errors[e].error) << ',' << format(errors[e].spread);
        for (std::size_t f = 0; f < profiles.size(); ++f)
            report.csv << ',' << format(errors[3 + f].error) << ',' << format(errors[3 + f].spread) << ',' << bins[f];
        for (double x : {mean(diss), dissipated.error, dissipated.spread, meanOf(runs, &RunResult::cracks),
                         cracks.error, cracks.spread, mean(finite(heights)), height.error, height.spread})
            report.csv << ',' << format(x);
        report.csv << '\n';

        report.md << "| " << study.settings[v].label << (v == static_cast<std::size_t>(o.reference) ? " (ref.)" : "")
                  << " | " << cell(meanOf(runs, &RunResult::wallSeconds)) << " | "
                  << cell(meanOf(runs, &RunResult::events)) << " | " << cell(meanOf(runs, &RunResult::collisions))
                  << " | " << cell(meanOf(runs, &RunResult::peakMiB)) << " |";
        for (std::size_t e = 0; e < 3 + profiles.size(); ++e)
            report.md << ' ' << cell(errors[e].error) << " (" << cell(errors[e].spread) << ") |";
        report.md << ' ' << cell(mean(diss)) << " ± " << cell(spread(diss)) << " | "
                  << cell(meanOf(runs, &RunResult::cracks)) << " |";
        if (crackDiagram) report.md << ' ' << cell(height.error) << " (" << cell(height.spread) << ") |";
        report.md << '\n';
        for (std::size_t e = 0; e < series.size(); ++e)
            if (errors[e].spread > 0.0 && std::isfinite(errors[e].error)) {
                series[e].x.push_back(meanOf(runs, &RunResult::events));
                series[e].y.push_back(errors[e].error / errors[e].spread);
                series[e].pointLabels.push_back(e == 0 ? study.settings[v].label : std::string());
            }
    }
    std::erase_if(series, [](const render::PlotSeries& s) { return s.x.empty(); });
    // Each curve runs from the cheapest setting to the dearest; the first names them.
    for (render::PlotSeries& s : series) s = sortedByX(s);
    report.pareto.logY = wantsLogY(series);
    if (report.pareto.logY) report.pareto.title += " (reference, error 0, not drawn)";
    report.pareto.series = std::move(series);
    report.pareto.lines.push_back(render::PlotLine{1.0, false, "seed spread", render::Dash::Dashed});
}

}  // namespace

int runTradeoff(const TradeoffOptions& o, const std::string& self) {
    const Study study = planStudy(o);
    if (o.task >= 0) return runTask(study, o, self);
    if (o.slurm.enabled) return submitToSlurm(study, o, self);
    fs::create_directories(study.out);
    if (!o.gather) runLocally(study, o, self);
    const Gathered g = gatherRuns(study);

    Report report{std::ofstream(study.out / "tradeoff.csv"), std::ofstream(study.out / "tradeoff.md"), {}};
    report.md << "Varying `" << study.keys << "` over seeds";
    for (int s : o.seeds) report.md << ' ' << s;
    report.md << "; reference `" << study.keys << " = " << study.settings[o.reference].label << "`. ";
    report.pareto.title = "cost against error: " + study.keys;
    if (study.pictures)
        comparePictures(study, o, g, report);
    else
        comparePhysics(study, o, g, report);
    writePlot(study.out, report.pareto);
    std::printf("tradeoff: %s/tradeoff.md, tradeoff.csv, pareto.png, pareto.svg\n", study.out.string().c_str());
    return g.failures ? 1 : 0;
}

}  // namespace grainreel::app
