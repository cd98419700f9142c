#include "app/Tradeoff.hpp"

#include "render/Plot.hpp"
#include "render/Png.hpp"
#include "render/Renderer.hpp"
#include "scene/SceneParser.hpp"

#include <nlohmann/json.hpp>

#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

extern char** environ;

namespace grainreel::app {

namespace fs = std::filesystem;

namespace {

/// What one run cost and what it produced.
struct RunResult {
    bool ok = false;
    double wallSeconds = 0.0, events = 0.0, collisions = 0.0, peakMiB = 0.0, outputMiB = 0.0;
    std::vector<double> t, zCentre, vCentre;  ///< centre of mass height and vertical velocity
    double dissipated = 0.0;                  ///< E(0) - E(end), J
    double cracks = 0.0;                      ///< cracks found (when the scene has a crack diagram)
};

/// Runs `self run ...` as a child process; its peak memory comes from wait4's rusage.
RunResult runOnce(const std::string& self, const TradeoffOptions& o, const std::string& value, int seed,
                  const fs::path& dir) {
    std::vector<std::string> args{self, "run", o.scenePath, "-o", dir.string(), "--quiet", "--set",
                                  o.key + "=" + value, "--set", "seed=" + std::to_string(seed)};
    for (const std::string& s : o.sets) {
        args.push_back("--set");
        args.push_back(s);
    }
    if (!o.keepPictures) args.push_back("--no-movies");
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    RunResult r;
    pid_t pid = 0;
    if (posix_spawn(&pid, self.c_str(), nullptr, nullptr, argv.data(), environ) != 0) return r;
    int status = 0;
    rusage usage{};
    if (wait4(pid, &status, 0, &usage) < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) return r;
    r.peakMiB = usage.ru_maxrss / 1024.0;

    std::ifstream summaryFile(dir / "summary.json");
    const nlohmann::json summary = nlohmann::json::parse(summaryFile);
    r.wallSeconds = summary["wall_seconds"].get<double>();
    r.events = summary["events"].get<double>();
    r.collisions = summary["collisions"].get<double>() + summary["wall_collisions"].get<double>();
    const double mass = summary["total_mass"].get<double>();
    const double g = summary["gravity_z"].get<double>();
    std::uintmax_t bytes = 0;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.is_regular_file()) bytes += e.file_size();
    r.outputMiB = bytes / 1048576.0;

    // timeseries.csv: centre of mass from e_pot = -M g z_cm (g along z) and p_z = M v_cm.
    std::ifstream series(dir / "timeseries.csv");
    std::string line;
    std::getline(series, line);
    std::map<std::string, int> col;
    {
        std::istringstream header(line);
        std::string name;
        for (int k = 0; std::getline(header, name, ','); ++k) col[name] = k;
    }
    double first = 0.0, last = 0.0;
    bool haveFirst = false;
    while (std::getline(series, line)) {
        std::vector<double> v;
        std::istringstream cells(line);
        std::string cell;
        while (std::getline(cells, cell, ',')) v.push_back(std::stod(cell));
        const double energy = v[col["e_trans"]] + v[col["e_rot"]] + v[col["e_pot"]];
        if (!haveFirst) first = energy, haveFirst = true;
        last = energy;
        r.t.push_back(v[col["t"]]);
        r.zCentre.push_back(g != 0.0 ? v[col["e_pot"]] / (-mass * g) : 0.0);
        r.vCentre.push_back(v[col["momentum_z"]] / mass);
    }
    r.dissipated = first - last;
    for (const auto& e : fs::directory_iterator(dir)) {
        const std::string name = e.path().filename().string();
        if (name.size() > 17 && name.ends_with("_cracks_summary.csv")) {
            std::ifstream cracks(e.path());
            long lines = 0;
            while (std::getline(cracks, line)) ++lines;
            r.cracks = std::max(0L, lines - 1);
        }
    }
    r.ok = true;
    return r;
}

double mean(const std::vector<double>& v) {
    double s = 0.0;
    for (double x : v) s += x;
    return v.empty() ? 0.0 : s / v.size();
}
double spread(const std::vector<double>& v) {
    if (v.size() < 2) return 0.0;
    const double m = mean(v);
    double s = 0.0;
    for (double x : v) s += (x - m) * (x - m);
    return std::sqrt(s / (v.size() - 1));
}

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
std::pair<double, double> seriesError(const std::vector<RunResult>& runs, const std::vector<RunResult>& ref,
                                      std::vector<double> RunResult::*member) {
    if (runs.empty() || ref.empty() || ref.front().t.empty()) return {0.0, 0.0};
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
    return n ? std::pair{std::sqrt(err / n), std::sqrt(spr / n)} : std::pair{0.0, 0.0};
}

std::string format(double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", x);
    return buf;
}

} // namespace

int runTradeoff(const TradeoffOptions& o, const std::string& self) {
    const fs::path out = o.outputDir.empty() ? fs::path("out") / ("tradeoff-" + o.key) : fs::path(o.outputDir);
    fs::create_directories(out);
    std::vector<std::vector<RunResult>> results(o.values.size());
    int failures = 0;
    for (std::size_t v = 0; v < o.values.size(); ++v)
        for (int seed : o.seeds) {
            const fs::path dir = out / "runs" / ("setting" + std::to_string(v)) / ("seed" + std::to_string(seed));
            fs::create_directories(dir);
            std::fprintf(stderr, "tradeoff: %s = %s, seed %d\n", o.key.c_str(), o.values[v].c_str(), seed);
            RunResult r = runOnce(self, o, o.values[v], seed, dir);
            if (!r.ok) {
                std::fprintf(stderr, "tradeoff: the run with %s = %s, seed %d failed (see %s)\n", o.key.c_str(),
                             o.values[v].c_str(), seed, dir.string().c_str());
                ++failures;
                continue;
            }
            results[v].push_back(std::move(r));
        }

    const std::vector<RunResult>& ref = results.at(o.reference);
    std::ofstream csv(out / "tradeoff.csv");
    std::ofstream md(out / "tradeoff.md");
    csv << "value,runs,wall_seconds,events,collisions,peak_mib,output_mib,"
           "err_z_cm,spread_z_cm,err_v_cm,spread_v_cm,dissipated,err_dissipated,spread_dissipated,cracks,err_cracks,spread_cracks\n";
    md << "Varying `" << o.key << "` over seeds";
    for (int s : o.seeds) md << ' ' << s;
    md << "; reference `" << o.key << " = " << o.values[o.reference] << "`. Errors are against the reference's seed means; "
       << "\"spread\" is the reference's seed-to-seed standard deviation (RMS over time for the series).\n\n"
       << "| " << o.key << " | wall s | events | collisions | peak MiB | z_cm err (spread) m | v_cm err (spread) m/s | "
          "energy dissipated J | cracks |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";

    render::PlotSpec pareto;
    pareto.title = "cost against error: " + o.key;
    pareto.xLabel = "wall time per run (s)";
    pareto.yLabel = "error / seed spread";
    render::PlotSeries zSeries, vSeries;
    zSeries.label = "centre-of-mass height";
    vSeries.label = "centre-of-mass velocity";
    zSeries.markers = vSeries.markers = true;

    std::vector<double> refDiss, refCracks;
    for (const RunResult& r : ref) {
        refDiss.push_back(r.dissipated);
        refCracks.push_back(r.cracks);
    }
    for (std::size_t v = 0; v < o.values.size(); ++v) {
        const std::vector<RunResult>& runs = results[v];
        if (runs.empty()) continue;
        std::vector<double> wall, events, colls, peak, bytes, diss, cracks;
        for (const RunResult& r : runs) {
            wall.push_back(r.wallSeconds);
            events.push_back(r.events);
            colls.push_back(r.collisions);
            peak.push_back(r.peakMiB);
            bytes.push_back(r.outputMiB);
            diss.push_back(r.dissipated);
            cracks.push_back(r.cracks);
        }
        const auto [ez, sz] = seriesError(runs, ref, &RunResult::zCentre);
        const auto [ev, sv] = seriesError(runs, ref, &RunResult::vCentre);
        const double ed = std::abs(mean(diss) - mean(refDiss)), sd = spread(refDiss);
        const double ec = std::abs(mean(cracks) - mean(refCracks)), sc = spread(refCracks);
        csv << o.values[v] << ',' << runs.size();
        for (double x : {mean(wall), mean(events), mean(colls), mean(peak), mean(bytes), ez, sz, ev, sv, mean(diss), ed, sd,
                         mean(cracks), ec, sc})
            csv << ',' << format(x);
        csv << '\n';
        md << "| " << o.values[v] << (v == static_cast<std::size_t>(o.reference) ? " (ref.)" : "") << " | "
           << format(mean(wall)) << " | " << format(mean(events)) << " | " << format(mean(colls)) << " | "
           << format(mean(peak)) << " | " << format(ez) << " (" << format(sz) << ") | " << format(ev) << " ("
           << format(sv) << ") | " << format(mean(diss)) << " ± " << format(spread(diss)) << " | " << format(mean(cracks))
           << " |\n";
        if (sz > 0.0) {
            zSeries.x.push_back(mean(wall));
            zSeries.y.push_back(ez / sz);
        }
        if (sv > 0.0) {
            vSeries.x.push_back(mean(wall));
            vSeries.y.push_back(ev / sv);
        }
    }
    pareto.series = {zSeries, vSeries};
    pareto.lines.push_back(render::PlotLine{1.0, false, "seed spread", render::Dash::Dashed});
    render::writePlotSvg((out / "pareto.svg").string(), pareto);
    render::Renderer renderer;
    render::writePng((out / "pareto.png").string(), renderer.render(render::plotFrame(pareto)));
    std::printf("tradeoff: %s/tradeoff.md, tradeoff.csv, pareto.png, pareto.svg\n", out.string().c_str());
    return failures ? 1 : 0;
}

} // namespace grainreel::app
