#include "app/run/Figures.hpp"

#include "observe/Csv.hpp"
#include "render/Png.hpp"
#include "render/Renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <tuple>

namespace grainreel::app {

using scene::FigureKind;
using scene::ParticleQuantity;
using scene::ProfileQuantity;

namespace {

const char* quantityName(ParticleQuantity q) {
    switch (q) {
    case ParticleQuantity::X: return "x";
    case ParticleQuantity::Z: return "z";
    case ParticleQuantity::Vx: return "V_{x}";
    case ParticleQuantity::Vz: return "V_{z}";
    case ParticleQuantity::Omega: return "ω";
    case ParticleQuantity::OmegaR: return "ω r";
    case ParticleQuantity::Collisions: return "N_{c}";
    }
    return "?";
}

/// The axis a quantity belongs on.
std::string quantityAxis(ParticleQuantity q) {
    switch (q) {
    case ParticleQuantity::X:
    case ParticleQuantity::Z: return "position (m)";
    case ParticleQuantity::Vx:
    case ParticleQuantity::Vz:
    case ParticleQuantity::OmegaR: return "velocity (m/s)";
    case ParticleQuantity::Omega: return "ω (rad/s)";
    case ParticleQuantity::Collisions: return "N_{c} (collisions per ms)";
    }
    return "";
}

using observe::writeNumber;

/// The settings every figure kind shares.
render::PlotSpec basePlot(const scene::FigureSpec& fig) {
    render::PlotSpec plot;
    plot.title = fig.title;
    plot.width = fig.width;
    plot.height = fig.height;
    plot.logY = fig.logY;
    plot.dpi = fig.dpi;  // the PNG's pHYs, the SVG's and PDF's size in inches
    if (!fig.sizeIn.empty()) {
        // Print: 8 pt text, and lines as wide as on a 96 dpi screen.
        plot.fontSize = 8.0 * fig.dpi / 72.0;
        plot.strokeScale = fig.dpi / 96.0;
    }
    return plot;
}

std::string timeLabel(double t) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "t = %.3g s", t);
    return buf;
}

}  // namespace

Figures::Figures(const scene::SceneSpec& spec, sim::Engine& engine, Timetable& timetable, OutputFiles& out)
    : m_spec(spec), m_engine(engine), m_out(out) {
    for (int k = 0; k < engine.size(); ++k) m_diameter = std::max(m_diameter, engine.diameter(k));
    for (std::size_t f = 0; f < spec.figures.size(); ++f) {
        const scene::FigureSpec& fig = spec.figures[f];
        for (const char* ext : {".csv", ".svg", ".pdf", ".png"}) m_outputs.push_back(fig.name + ext);
        if (fig.kind == FigureKind::CrackDiagram) {
            m_outputs.push_back(fig.name + "_summary.csv");
            m_outputs.push_back(fig.name + "_arches.csv");
        }
        if (fig.kind == FigureKind::CrackDiagram && !m_timeline)
            for (const char* file :
                 {"_timeline.csv", "_bands.csv", "_band_tracks.csv", "_bottleneck.svg", "_bottleneck.png"})
                m_outputs.push_back(fig.name + file);
        switch (fig.kind) {
        case FigureKind::ParticleSeries: {
            SeriesData& data = m_series[f];
            for (std::size_t s = 0; s < fig.particles.size() * fig.quantities.size(); ++s)
                data.curves.push_back(newCurve(f));
            m_csv[f].out = &out.open(fig.name + ".csv");
            if (std::find(fig.quantities.begin(), fig.quantities.end(), ParticleQuantity::Collisions) !=
                fig.quantities.end())
                collisionWindow(fig.collisionWindow);
            timetable.add("figure:" + fig.name, {0, 0.0},
                          Timetable::everyInterval(fig.sampleInterval, spec.run.duration),
                          [this, f](const Timetable::Occurrence& at) { sampleSeries(f, at.time); });
            break;
        }
        case FigureKind::Profile: {
            ProfileData& data = m_profiles[f];
            const double dz = fig.binHeight > 0.0 ? fig.binHeight
                              : fig.profile == ProfileQuantity::KineticEnergy
                                  ? 2.0e-3                        // the paper's dz for K(z)
                                  : std::sqrt(3.0) * m_diameter;  // two layers (Fig. 6)
            data.binHeight = dz;
            data.curves.resize(fig.times.size());
            data.right.resize(fig.times.size());
            data.bottoms.resize(fig.times.size());
            if (fig.profile != ProfileQuantity::KineticEnergy) {
                data.impulses =
                    std::make_unique<observe::NormalImpulseProfiles>(engine, fig.times, fig.integrationTime, dz);
                engine.addObserver(data.impulses.get());
            }
            // Curve k belongs to fig.times[k], whatever their order.
            std::vector<std::size_t> order(fig.times.size());
            for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
            std::stable_sort(order.begin(), order.end(),
                             [&fig](std::size_t a, std::size_t b) { return fig.times[a] < fig.times[b]; });
            if (!order.empty())
                timetable.add("figure:" + fig.name, {0, fig.times[order[0]]}, Timetable::listed(fig.times),
                              [this, f, order](const Timetable::Occurrence& at) { sampleProfile(f, order[at.index]); });
            break;
        }
        case FigureKind::CrackDiagram:
            m_csv[f].out = &out.open(fig.name + ".csv");
            if (!m_cracks) {
                m_crackFigure = f;
                observe::CrackTrackerConfig config;
                config.keepHistory = false;  // the rows go to the CSVs, the heights to m_crackCurves
                m_cracks = std::make_unique<observe::CrackTracker>(config);
                m_bursts = std::make_unique<observe::BurstTracker>(engine.size());
                collisionWindow(kArchWindow);
                timetable.add("cracks", {0, 0.0}, Timetable::everyInterval(kCrackInterval, spec.run.duration),
                              [this](const Timetable::Occurrence& at) { sampleCracks(at.time); });
                // The continuous measures, with this diagram's thresholds; M in rows of the box.
                double meanDiameter = 0.0;
                for (int k = 0; k < engine.size(); ++k) meanDiameter += engine.diameter(k) / engine.size();
                m_measureCriteria.openGap = fig.openGap;
                m_measureCriteria.diffuseFraction = fig.diffusePhi;
                const double perRow = engine.config().boundaries.width / meanDiameter;
                m_measureCriteria.minPart = std::max(1, static_cast<int>(std::lround(fig.minPartRows * perRow)));
                for (BandClass* c : {&m_openBands, &m_diffuseBands})
                    c->tracker = std::make_unique<observe::CrackTracker>(config);
                m_bottleneck = {newCurve(f), newCurve(f)};
                m_timeline = &out.open(fig.name + "_timeline.csv");
                m_bandRows = &out.open(fig.name + "_bands.csv");
            }
            break;
        }
    }
}

CurveDecimator Figures::newCurve(std::size_t f) const {
    // Two bins per pixel of the figure's width over the run: the axis spans at least the run,
    // so a bin is at most half a pixel column. The crack curves share the widest diagram's bins.
    int width = m_spec.figures[f].width;
    if (m_spec.figures[f].kind == FigureKind::CrackDiagram)
        for (const scene::FigureSpec& fig : m_spec.figures)
            if (fig.kind == FigureKind::CrackDiagram) width = std::max(width, fig.width);
    const double duration = m_spec.run.duration > 0.0 ? m_spec.run.duration : 1.0;
    return CurveDecimator(0.0, duration, 2 * width);
}

void Figures::startCsv(std::size_t f) {
    StreamedCsv& csv = m_csv.at(f);
    if (csv.started) return;
    csv.started = true;
    const scene::FigureSpec& fig = m_spec.figures[f];
    std::ostream& out = *csv.out;
    if (fig.kind == FigureKind::CrackDiagram) {
        observe::CrackTracker::writeCsvHeader(out);
        return;
    }
    out << "t";
    for (int number : fig.particles)
        for (ParticleQuantity q : fig.quantities) out << ",p" << number << "_" << scene::particleQuantityName(q);
    out << '\n';
}

observe::CollisionWindow& Figures::collisionWindow(double window) {
    auto& w = m_windows[window];
    if (!w) {
        w = std::make_unique<observe::CollisionWindow>(m_engine.size(), window);
        m_engine.addObserver(w.get());
    }
    return *w;
}

double Figures::lowestSurface() const {
    double lo = 1e300;
    for (int k = 0; k < m_engine.size(); ++k) lo = std::min(lo, m_engine.position(k).y() - 0.5 * m_engine.diameter(k));
    return lo;
}

void Figures::sampleProfile(std::size_t f, std::size_t k) {
    const scene::FigureSpec& fig = m_spec.figures[f];
    ProfileData& d = m_profiles[f];
    d.bottoms[k] = lowestSurface();
    if (fig.profile == ProfileQuantity::KineticEnergy)
        d.curves[k] = observe::kineticEnergyProfile(m_engine, d.binHeight);
    else if (fig.profile == ProfileQuantity::Pressure)
        d.curves[k] = d.impulses->particlePressure(k);
    else {
        d.curves[k] = d.impulses->wallPressure(k, sim::Side::Left);
        d.right[k] = d.impulses->wallPressure(k, sim::Side::Right);
    }
}

void Figures::sampleSeries(std::size_t f, double t) {
    {
        const scene::FigureSpec& fig = m_spec.figures[f];
        SeriesData& data = m_series[f];
        startCsv(f);
        std::ostream& csv = *m_csv[f].out;
        writeNumber(csv, t);
        ++data.samples;
        data.lastTime = t;
        const std::vector<int>* counts = nullptr;
        if (std::find(fig.quantities.begin(), fig.quantities.end(), ParticleQuantity::Collisions) !=
            fig.quantities.end())
            counts = &collisionWindow(fig.collisionWindow).countsAt(t);
        std::size_t s = 0;
        for (int number : fig.particles) {
            const int k = number - 1;
            for (ParticleQuantity q : fig.quantities) {
                double v = 0.0;
                switch (q) {
                case ParticleQuantity::X: v = m_engine.position(k).x(); break;
                case ParticleQuantity::Z: v = m_engine.position(k).y(); break;
                case ParticleQuantity::Vx: v = m_engine.velocity(k).x(); break;
                case ParticleQuantity::Vz: v = m_engine.velocity(k).y(); break;
                case ParticleQuantity::Omega: v = m_engine.omega(k); break;
                // The paper's sign: omega r = V_z when a particle rolls down the right wall, i.e.
                // -omega d/2 with omega counter-clockwise positive (Luding et al., Fig. 2).
                case ParticleQuantity::OmegaR: v = -0.5 * m_engine.diameter(k) * m_engine.omega(k); break;
                case ParticleQuantity::Collisions: v = (*counts)[k] / (fig.collisionWindow / 1.0e-3); break;
                }
                csv << ',';
                writeNumber(csv, v);
                data.curves[s++].add(t, v);
            }
        }
        csv << '\n';
    }
}

render::PlotSpec Figures::seriesPlot(std::size_t f) const {
    const scene::FigureSpec& fig = m_spec.figures[f];
    const SeriesData& data = m_series.at(f);
    render::PlotSpec plot = basePlot(fig);
    plot.xLabel = "t (s)";
    std::vector<std::string> axes;
    for (ParticleQuantity q : fig.quantities)
        if (std::find(axes.begin(), axes.end(), quantityAxis(q)) == axes.end()) axes.push_back(quantityAxis(q));
    for (const std::string& a : axes) plot.yLabel += (plot.yLabel.empty() ? "" : ", ") + a;

    std::size_t s = 0;
    for (int number : fig.particles)
        for (ParticleQuantity q : fig.quantities) {
            render::PlotSeries series;
            series.label = std::string("#").append(std::to_string(number)).append(" ").append(quantityName(q));
            series.x = data.curves[s].x();
            series.y = data.curves[s].y();
            plot.series.push_back(std::move(series));
            ++s;
        }
    if (!fig.logY) plot.lines.push_back(render::PlotLine{0.0, false, "", render::Dash::Dotted});
    if (fig.freeFallLine && data.samples > 0) {
        // Luding et al., Fig. 2: the velocity of a freely falling particle, -g t.
        const double g = -m_engine.config().gravity.y();
        const double t1 = data.lastTime;
        plot.segments.push_back(render::PlotSegmentLine{0.0, 0.0, t1, -g * t1, "−g t", render::Dash::Dashed});
    }
    return plot;
}

render::PlotSpec Figures::profilePlot(std::size_t f, std::ostream& csv) const {
    const scene::FigureSpec& fig = m_spec.figures[f];
    const ProfileData& data = m_profiles.at(f);
    render::PlotSpec plot = basePlot(fig);
    plot.xLabel = "z (m)";
    const bool wall = fig.profile == ProfileQuantity::WallPressure;
    plot.yLabel = fig.profile == ProfileQuantity::KineticEnergy ? "K (m²/s²)"
                  : fig.profile == ProfileQuantity::Pressure    ? "pp (N s per layer)"
                                                                : "wall pressure (N/m)";
    csv << "t,side,z_low,z_high,value,count\n";
    std::size_t s = 0;
    for (std::size_t k = 0; k < fig.times.size(); ++k) {
        const auto addCurve = [&](const std::vector<observe::ProfileBin>& bins, const char* side) {
            render::PlotSeries series;
            series.label = timeLabel(fig.times[k]) + (wall ? std::string(" ") + side : "");
            ++s;
            series.markers = true;
            for (const observe::ProfileBin& bin : bins) {
                // Plotted at the bin's centre; the CSV gives the edges and the same value.
                series.x.push_back(bin.zLow + 0.5 * data.binHeight);
                series.y.push_back(bin.value);
                writeNumber(csv, fig.times[k]);
                csv << ',' << side << ',';
                writeNumber(csv, bin.zLow);
                csv << ',';
                writeNumber(csv, bin.zLow + data.binHeight);
                csv << ',';
                writeNumber(csv, bin.value);
                csv << ',' << bin.particles << '\n';
            }
            plot.series.push_back(std::move(series));
        };
        addCurve(data.curves[k], wall ? "left" : "all");
        if (wall) addCurve(data.right[k], "right");
        // The pile's bottom at each time (Fig. 5), in its curve's colour; one label says what
        // the lines are.
        if (fig.bottomMarker)
            plot.lines.push_back(render::PlotLine{data.bottoms[k], true, k == 0 ? "bottom" : "", render::Dash::Dotted,
                                                  render::defaultSeriesColour(plot.series.size() - (wall ? 2 : 1))});
    }
    return plot;
}

void Figures::sampleCracks(double t) {
    const std::vector<observe::Disc> discs = observe::discsOf(m_engine);
    const double width = m_engine.config().boundaries.width;
    const std::vector<observe::Crack> cracks = observe::detectCracks(discs, width);
    const std::vector<int> ids = m_cracks->update(t, cracks);
    for (std::size_t i = 0; i < cracks.size(); ++i) {
        while (m_crackCurves.size() <= static_cast<std::size_t>(ids[i]))
            m_crackCurves.push_back(newCurve(m_crackFigure));
        m_crackCurves[ids[i]].add(t, cracks[i].height);
    }
    for (auto& [f, csv] : m_csv) {
        if (m_spec.figures[f].kind != FigureKind::CrackDiagram) continue;
        startCsv(f);
        m_cracks->writeLastFrame(*csv.out);
    }
    // Dynamic arches: bands across the width with N_c far above the pile's mean.
    const std::vector<int>& counts = collisionWindow(kArchWindow).countsAt(t);
    m_bursts->sample(t, discs, std::span<const int>(counts), width);
    sampleBands(t, discs, width);
}

void Figures::sampleBands(double t, std::span<const observe::Disc> discs, double width) {
    const observe::CrackMeasures m = observe::measureCracks(discs, width, m_measureCriteria);
    if (m_timeline->tellp() == 0) {
        *m_timeline
            << "t,bottleneck_d,bottleneck_z,bottleneck_below,lowest_phi,lowest_phi_z,class,open_bands,diffuse_bands\n";
        *m_bandRows << "t,class,id,z_low,z_high,height,opening_d,min_phi,particles_below\n";
    }
    const auto number = [](std::ostream& out, double x) {
        out << ',';
        if (std::isfinite(x)) writeNumber(out, x);  // NaN: empty, "not measured"
    };
    int open = 0, diffuse = 0;
    for (const observe::CrackBand& b : m.bands) (b.kind == observe::CrackClass::Open ? open : diffuse) += 1;
    writeNumber(*m_timeline, t);
    number(*m_timeline, m.bottleneck);
    number(*m_timeline, m.bottleneckHeight);
    *m_timeline << ',' << m.bottleneckBelow;
    number(*m_timeline, m.lowestFraction);
    number(*m_timeline, m.lowestFractionHeight);
    *m_timeline << ',' << observe::crackClassName(m.kind) << ',' << open << ',' << diffuse << '\n';
    m_bottleneck[0].add(t, m.bottleneck);
    m_bottleneck[1].add(t, std::isfinite(m.lowestFraction) ? m.lowestFraction : std::nan(""));

    for (auto [kind, data] : {std::pair{observe::CrackClass::Open, &m_openBands},
                              std::pair{observe::CrackClass::Diffuse, &m_diffuseBands}}) {
        std::vector<observe::CrackBand> bands;
        std::vector<observe::Crack> cracks;
        for (const observe::CrackBand& b : m.bands)
            if (b.kind == kind) bands.push_back(b), cracks.push_back(observe::crackOfBand(b, m_diameter));
        const std::vector<int> ids = data->tracker->update(t, cracks);
        for (std::size_t i = 0; i < bands.size(); ++i) {
            while (data->curves.size() <= static_cast<std::size_t>(ids[i]))
                data->curves.push_back(newCurve(m_crackFigure));
            data->curves[ids[i]].add(t, bands[i].height);
            writeNumber(*m_bandRows, t);
            *m_bandRows << ',' << observe::crackClassName(kind) << ',' << ids[i];
            for (double x : {bands[i].zLow, bands[i].zHigh, bands[i].height, bands[i].opening, bands[i].minFraction})
                number(*m_bandRows, x);
            *m_bandRows << ',' << bands[i].particlesBelow << '\n';
        }
    }
    m_lastBands = m.bands;
}

render::PlotSpec Figures::bottleneckPlot(std::size_t f) const {
    // How close the pile comes to cracking: the bottleneck against open_gap, the lowest phi
    // between dense parts against diffuse_phi.
    const scene::FigureSpec& fig = m_spec.figures[f];
    render::PlotSpec plot = basePlot(fig);
    plot.logY = false;
    // The diagram's title up to its first colon ("Cracks (b)"), then what this plot shows.
    const std::string what = "bottleneck opening and lowest φ";
    plot.title = fig.title.empty() ? what : fig.title.substr(0, fig.title.find(':')) + ": " + what;
    plot.xLabel = "t (s)";
    plot.yLabel = "bottleneck opening (d), lowest φ";
    plot.xMin = 0.0;
    plot.xMax = m_spec.run.duration;
    plot.yMin = 0.0;
    const char* labels[] = {"bottleneck opening g (d)", "lowest φ between dense parts"};
    for (std::size_t k = 0; k < m_bottleneck.size(); ++k) {
        render::PlotSeries series;
        series.label = labels[k];
        series.x = m_bottleneck[k].x();
        series.y = m_bottleneck[k].y();
        plot.series.push_back(std::move(series));
    }
    // The classes' thresholds (open_gap, diffuse_phi), said as what they mean.
    const auto text = [](double x) {
        char buffer[32];
        std::snprintf(buffer, sizeof buffer, "%.3g", x);
        return std::string(buffer);
    };
    plot.lines.push_back(
        render::PlotLine{fig.openGap, false, "open crack: g ≥ " + text(fig.openGap) + " d", render::Dash::Dashed});
    plot.lines.push_back(
        render::PlotLine{fig.diffusePhi, false, "diffuse band: φ < " + text(fig.diffusePhi), render::Dash::Dotted});
    return plot;
}

std::string Figures::bandTracks() const {
    // One row a tracked band, with the particle where the burst before it began (BurstTracker).
    std::ostringstream out;
    out << "class,id,birth,death,lifetime,max_opening_d,particles_below,origin_particle,origin_onset,arch_time\n";
    for (auto [kind, data] : {std::pair{observe::CrackClass::Open, &m_openBands},
                              std::pair{observe::CrackClass::Diffuse, &m_diffuseBands}}) {
        for (const observe::TrackedCrack& band : data->tracker->cracks()) {
            out << observe::crackClassName(kind) << ',' << band.id << ',';
            writeNumber(out, band.birth);
            out << ',';
            if (band.death) writeNumber(out, *band.death);
            out << ',';
            writeNumber(out, band.lifetime());
            out << ',';
            writeNumber(out, band.maxOpening / m_diameter);
            out << ',' << band.particlesBelow;
            if (const auto origin = m_bursts->originOf(band)) {
                out << ',' << (origin->particle + 1) << ',';
                writeNumber(out, origin->onset);
                out << ',';
                writeNumber(out, origin->archTime);
            } else {
                out << ",,,";
            }
            out << '\n';
        }
    }
    return out.str();
}

render::PlotSpec Figures::crackPlot(std::size_t f) const {
    // Each crack as a line of its height against time, from birth to death (Luding et al. name
    // cracks but never measure them: docs/reproduction.md).
    const scene::FigureSpec& fig = m_spec.figures[f];
    render::PlotSpec plot = basePlot(fig);
    plot.xLabel = "t (s)";
    plot.yLabel = "crack height z (m)";
    plot.legend = false;
    for (const CurveDecimator& curve : m_crackCurves) {
        render::PlotSeries series;
        series.dash = render::Dash::Solid;
        series.markers = true;
        series.x = curve.x();
        series.y = curve.y();
        plot.series.push_back(std::move(series));
    }
    // The bands of the continuous measures: open red, diffuse blue dashed; the first of each
    // class carries the legend label.
    if (f == m_crackFigure && m_openBands.tracker) {
        for (auto [data, label, colour, dash] :
             {std::tuple{&m_openBands, "open band", render::Rgba{200, 30, 30, 255}, render::Dash::Solid},
              std::tuple{&m_diffuseBands, "diffuse band", render::Rgba{30, 80, 200, 255}, render::Dash::Dashed}}) {
            for (std::size_t k = 0; k < data->curves.size(); ++k) {
                render::PlotSeries series;
                series.label = k == 0 ? label : "";
                series.colour = colour;
                series.dash = dash;
                series.markers = true;
                series.x = data->curves[k].x();
                series.y = data->curves[k].y();
                plot.series.push_back(std::move(series));
                plot.legend = true;
            }
        }
    }
    if (m_bursts && !m_bursts->arches().empty()) {
        // Dynamic arches as dots at their band's height: where cracks come from.
        render::PlotSeries arches;
        arches.label = "dynamic arch";
        arches.markers = true;
        arches.width = 1.0;  // NaN points between the dots: no line is drawn
        for (const observe::ArchRecord& r : m_bursts->arches()) {
            arches.x.push_back(r.time);
            arches.y.push_back(r.arch.height);
            arches.x.push_back(std::nan(""));  // dots, not a line
            arches.y.push_back(std::nan(""));
        }
        plot.series.push_back(std::move(arches));
        plot.legend = true;
    }
    const bool noBands =
        !m_openBands.tracker || (m_openBands.tracker->cracks().empty() && m_diffuseBands.tracker->cracks().empty());
    if (m_cracks->cracks().empty() && noBands) {
        // No crack: the diagram says so.
        plot.xMin = 0.0;
        plot.xMax = m_spec.run.duration;
        plot.title += plot.title.empty() ? "no crack detected" : " (no crack detected)";
    } else if (m_cracks->cracks().empty()) {
        plot.xMin = 0.0;
        plot.xMax = m_spec.run.duration;
    }
    return plot;
}

std::string Figures::crackSummary() const {
    if (!m_cracks) return "";
    // The tracker's table, with the particle where the collision burst before each crack began
    // (the paper's #371 in its run) and the time of that arch.
    std::ostringstream table;
    m_cracks->writeSummary(table);
    std::istringstream rows(table.str());
    std::ostringstream out;
    std::string line;
    std::getline(rows, line);
    out << line << ",origin_particle,origin_onset,arch_time,arch_height\n";
    for (const observe::TrackedCrack& crack : m_cracks->cracks()) {
        if (!std::getline(rows, line)) break;
        out << line;
        if (const auto origin = m_bursts->originOf(crack)) {
            out << ',' << (origin->particle + 1) << ',';
            writeNumber(out, origin->onset);
            out << ',';
            writeNumber(out, origin->archTime);
            out << ',';
            writeNumber(out, origin->arch.height);
        } else {
            out << ",,,,";
        }
        out << '\n';
    }
    return out.str();
}

std::string Figures::archTable() const {
    if (!m_bursts) return "";
    std::ostringstream out;
    out << "t,z_low,z_high,height,mean_collisions_per_ms,pile_mean,particles_below\n";
    for (const observe::ArchRecord& r : m_bursts->arches()) {
        writeNumber(out, r.time);
        for (double x : {r.arch.zLow, r.arch.zHigh, r.arch.height, r.arch.meanCollisions, r.arch.pileMean}) {
            out << ',';
            writeNumber(out, x);
        }
        out << ',' << r.arch.particlesBelow << '\n';
    }
    return out.str();
}

namespace {

void putBins(sim::StateWriter& out, const std::vector<std::vector<observe::ProfileBin>>& curves) {
    out.put<std::uint64_t>(curves.size());
    for (const auto& bins : curves) out.putVector(bins);
}

std::vector<std::vector<observe::ProfileBin>> getBins(sim::StateReader& in, std::size_t count) {
    in.getLength("profile curves", 8, count);
    std::vector<std::vector<observe::ProfileBin>> curves(count);
    for (auto& bins : curves) bins = in.getVector<observe::ProfileBin>("profile bins");
    return curves;
}

}  // namespace

void Figures::writeState(sim::StateWriter& out) const {
    out.putTag("FIGS");
    out.put<std::uint64_t>(m_series.size());
    for (const auto& [f, data] : m_series) {
        out.put<std::uint64_t>(f);
        out.put<std::uint64_t>(data.samples);
        out.put(data.lastTime);
        out.put<std::uint64_t>(data.curves.size());
        for (const CurveDecimator& curve : data.curves) curve.writeState(out);
    }
    // The CSVs written during the run: their text so far, as the time series' (SceneRunner).
    out.put<std::uint64_t>(m_csv.size());
    for (const auto& [f, csv] : m_csv) {
        out.put<std::uint64_t>(f);
        out.put(csv.started);
        out.putString(m_out.writtenSoFar(m_spec.figures[f].name + ".csv"));
    }

    out.put<std::uint64_t>(m_profiles.size());
    for (const auto& [f, data] : m_profiles) {
        out.put<std::uint64_t>(f);
        putBins(out, data.curves);
        putBins(out, data.right);
        out.putVector(data.bottoms);
        out.put(data.impulses != nullptr);
        if (data.impulses) data.impulses->writeState(out);
    }
    out.put<std::uint64_t>(m_windows.size());
    for (const auto& [window, w] : m_windows) {
        out.put(window);
        w->writeState(out);
    }
    out.put(m_cracks != nullptr);
    if (m_cracks) {
        m_cracks->writeState(out);
        m_bursts->writeState(out);
        out.put<std::uint64_t>(m_crackCurves.size());
        for (const CurveDecimator& curve : m_crackCurves) curve.writeState(out);
        for (const BandClass* c : {&m_openBands, &m_diffuseBands}) {
            c->tracker->writeState(out);
            for (const CurveDecimator& curve : c->curves) curve.writeState(out);
        }
        for (const CurveDecimator& curve : m_bottleneck) curve.writeState(out);
        const std::string& name = m_spec.figures[m_crackFigure].name;
        out.putString(m_out.writtenSoFar(name + "_timeline.csv"));
        out.putString(m_out.writtenSoFar(name + "_bands.csv"));
        out.putVector(m_lastBands);
    }
}

void Figures::readState(sim::StateReader& in) {
    in.expectTag("FIGS");
    in.getLength("figure series", 8, m_series.size());
    for (auto& [f, data] : m_series) {
        if (in.get<std::uint64_t>("figure index") != f) throw sim::corruptCheckpoint("figure index");
        data.samples = in.get<std::uint64_t>("series samples");
        data.lastTime = in.get<double>("series samples");
        in.getLength("series columns", 8, data.curves.size());
        for (CurveDecimator& curve : data.curves) curve.readState(in);
    }
    in.getLength("figure CSVs", 8, m_csv.size());
    for (auto& [f, csv] : m_csv) {
        if (in.get<std::uint64_t>("figure index") != f) throw sim::corruptCheckpoint("figure index");
        csv.started = in.get<bool>("figure CSV");
        *csv.out << in.getString("figure CSV rows");
    }

    in.getLength("figure profiles", 8, m_profiles.size());
    for (auto& [f, data] : m_profiles) {
        if (in.get<std::uint64_t>("figure index") != f) throw sim::corruptCheckpoint("figure index");
        data.curves = getBins(in, data.curves.size());
        data.right = getBins(in, data.right.size());
        data.bottoms = in.getVector<double>("profile bottoms", data.bottoms.size());
        if (in.get<bool>("profile impulses") != (data.impulses != nullptr))
            throw sim::corruptCheckpoint("profile impulses");
        if (data.impulses) data.impulses->readState(in);
    }
    in.getLength("figure windows", 8, m_windows.size());
    for (auto& [window, w] : m_windows) {
        if (in.get<double>("window") != window) throw sim::corruptCheckpoint("figure window");
        w->readState(in);
    }
    if (in.get<bool>("crack diagram") != (m_cracks != nullptr)) throw sim::corruptCheckpoint("crack diagram");
    if (m_cracks) {
        m_cracks->readState(in);
        m_bursts->readState(in);
        std::vector<CurveDecimator> curves;
        in.getLength("crack curves", 8, m_cracks->cracks().size());
        for (std::size_t k = 0; k < m_cracks->cracks().size(); ++k) {
            curves.push_back(newCurve(m_crackFigure));
            curves.back().readState(in);
        }
        m_crackCurves = std::move(curves);
        for (BandClass* c : {&m_openBands, &m_diffuseBands}) {
            c->tracker->readState(in);
            c->curves.clear();
            for (std::size_t k = 0; k < c->tracker->cracks().size(); ++k) {
                c->curves.push_back(newCurve(m_crackFigure));
                c->curves.back().readState(in);
            }
        }
        for (CurveDecimator& curve : m_bottleneck) curve.readState(in);
        *m_timeline << in.getString("crack timeline rows");
        *m_bandRows << in.getString("crack band rows");
        m_lastBands = in.getVector<observe::CrackBand>("crack bands");
    }
}

void Figures::finish(const std::string& glBackend) {
    if (m_spec.figures.empty()) return;
    render::RendererOptions options;
    options.backend = render::parseGlBackend(glBackend.empty() ? m_spec.glBackend : glBackend);
    render::Renderer renderer(options);
    for (std::size_t f = 0; f < m_spec.figures.size(); ++f) {
        const scene::FigureSpec& fig = m_spec.figures[f];
        render::PlotSpec plot;
        switch (fig.kind) {
        case FigureKind::ParticleSeries:
            startCsv(f);  // written during the run
            plot = seriesPlot(f);
            break;
        case FigureKind::Profile: plot = profilePlot(f, m_out.open(fig.name + ".csv")); break;
        case FigureKind::CrackDiagram:
            startCsv(f);
            plot = crackPlot(f);
            break;
        }
        const render::PlotLayout layout = render::layoutPlot(plot);  // one layout for the SVG, PDF and PNG
        m_out.open(fig.name + ".svg") << render::plotSvg(layout);
        if (fig.kind == FigureKind::CrackDiagram) {
            m_out.open(fig.name + "_summary.csv") << crackSummary();
            m_out.open(fig.name + "_arches.csv") << archTable();
            if (f == m_crackFigure) {
                m_out.open(fig.name + "_band_tracks.csv") << bandTracks();
                const render::PlotSpec measures = bottleneckPlot(f);
                m_out.open(fig.name + "_bottleneck.svg") << render::plotSvg(measures);
                render::PngOptions png;
                png.dpi = measures.dpi;
                render::writePng(m_out.reservePath(fig.name + "_bottleneck.png").string(),
                                 renderer.render(render::plotFrame(measures)), png);
            }
        }
        render::writePlotPdf(m_out.reservePath(fig.name + ".pdf").string(), layout);
        render::PngOptions png;
        png.dpi = plot.dpi;
        render::writePng(m_out.reservePath(fig.name + ".png").string(), renderer.render(render::plotFrame(layout)),
                         png);
    }
}

}  // namespace grainreel::app
