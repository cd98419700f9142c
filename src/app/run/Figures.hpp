#pragma once
/// [[figure]] requests: the paper's line plots (Figs. 2-6) and the crack diagram. Samples are
/// taken by scheduled actions and collision observers built only for the figures asked for; at
/// the end each figure is written as <name>.csv (every sample the plot is drawn from),
/// <name>.svg and <name>.png.
///
/// Memory does not grow with the run's length: a particle series' and the crack diagram's CSV
/// rows go to the file as they are taken, and their curves are kept for the plot at its
/// resolution (CurveDecimator), so a long run's plot is drawn from a bounded reduction of the
/// CSV's points. The profiles keep only the curves at their listed times.

#include "app/run/CurveDecimator.hpp"
#include "app/OutputFiles.hpp"
#include "app/run/Timetable.hpp"
#include "observe/CollisionWindow.hpp"
#include "observe/Cracks.hpp"
#include "observe/Profiles.hpp"
#include "render/Plot.hpp"
#include "scene/SceneSpec.hpp"
#include "sim/Engine.hpp"

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace grainreel::app {

class Figures {
public:
    /// Call at t = 0, after the scheduled changes of t = 0, before the run.
    Figures(const scene::SceneSpec& spec, sim::Engine& engine, Timetable& timetable, OutputFiles& out);
    /// Writes every figure (CSV, SVG, PNG with the given GL backend) for the time run so far.
    void finish(const std::string& glBackend);
    const std::vector<std::string>& outputs() const { return m_outputs; }
    /// For a checkpoint: the samples taken so far and the observers' state. readState restores
    /// them into Figures made for the same scene (at t = 0 or on resuming).
    void writeState(sim::StateWriter& out) const;
    void readState(sim::StateReader& in);
    /// The crack summary of the run with each crack's origin particle (empty unless a crack
    /// diagram was asked for).
    std::string crackSummary() const;
    /// Every dynamic arch seen: t, band, mean N_c per ms, the pile's mean.
    std::string archTable() const;
    /// The open and diffuse bands (heights, class) of the last crack sample, bottom to top; empty
    /// without a crack diagram. For pictures that mark them (a strip's bands).
    const std::vector<observe::CrackBand>& bands() const { return m_lastBands; }
    /// The thresholds the bands are classed by (the first crack diagram's keys), so a picture
    /// taken between crack samples can measure its own instant: observe::measureCracks(
    /// observe::discsOf(engine), width, crackCriteria()).
    const observe::CrackMeasureCriteria& crackCriteria() const { return m_measureCriteria; }

private:
    struct SeriesData {
        std::size_t samples = 0;
        double lastTime = 0.0;               ///< of the last sample: the free-fall line ends there
        std::vector<CurveDecimator> curves;  ///< per (particle, quantity) pair
    };
    /// A CSV written row by row during the run.
    struct StreamedCsv {
        std::ofstream* out = nullptr;
        bool started = false;  ///< the header is written
    };
    struct ProfileData {
        std::vector<std::vector<observe::ProfileBin>> curves;  ///< per time (K(z) or the pressures)
        std::vector<std::vector<observe::ProfileBin>> right;   ///< wall pressure: the right wall
        std::vector<double> bottoms;                           ///< the pile's bottom at each time
        double binHeight = 0.0;                                ///< dz
        std::unique_ptr<observe::NormalImpulseProfiles> impulses;
    };

    static constexpr double kCrackInterval = 5.0e-4;  // s between crack detections: a crack opening at
                                                      // ~0.1 m/s moves ~d/20 between frames
    void sampleSeries(std::size_t f, double t);
    void sampleProfile(std::size_t f, std::size_t k);
    void sampleCracks(double t);
    void startCsv(std::size_t f);
    CurveDecimator newCurve(std::size_t f) const;
    render::PlotSpec seriesPlot(std::size_t f) const;
    render::PlotSpec profilePlot(std::size_t f, std::ostream& csv) const;
    render::PlotSpec crackPlot(std::size_t f) const;
    observe::CollisionWindow& collisionWindow(double window);
    double lowestSurface() const;

    const scene::SceneSpec& m_spec;
    sim::Engine& m_engine;
    OutputFiles& m_out;
    double m_diameter = 0.0;
    std::vector<std::string> m_outputs;
    std::map<std::size_t, SeriesData> m_series;
    std::map<std::size_t, StreamedCsv> m_csv;   ///< per particle series and crack diagram
    std::vector<CurveDecimator> m_crackCurves;  ///< per crack id: its height against time
    std::size_t m_crackFigure = 0;              ///< the first crack diagram
    std::map<std::size_t, ProfileData> m_profiles;
    std::map<double, std::unique_ptr<observe::CollisionWindow>> m_windows;
    std::unique_ptr<observe::CrackTracker> m_cracks;
    std::unique_ptr<observe::BurstTracker> m_bursts;  ///< dynamic arches and the crack origins
    /// The continuous crack measures (observe::measureCracks) of the first crack diagram: its
    /// thresholds, the bands of each class tracked over time, their heights and the timeline.
    struct BandClass {
        std::unique_ptr<observe::CrackTracker> tracker;
        std::vector<CurveDecimator> curves;  ///< per band id: its height against time
    };
    observe::CrackMeasureCriteria m_measureCriteria;
    BandClass m_openBands, m_diffuseBands;
    std::vector<CurveDecimator> m_bottleneck;     ///< [0]: bottleneck opening (d), [1]: lowest phi
    std::ofstream* m_timeline = nullptr;          ///< <name>_timeline.csv, a row a sample
    std::ofstream* m_bandRows = nullptr;          ///< <name>_bands.csv, a row a band a sample
    std::vector<observe::CrackBand> m_lastBands;  ///< the bands of the last sample (bands())
    void sampleBands(double t, std::span<const observe::Disc> discs, double width);
    render::PlotSpec bottleneckPlot(std::size_t f) const;
    std::string bandTracks() const;
    static constexpr double kArchWindow = 1.0e-3;  // s: N_c per ms, as in the paper
};

}  // namespace grainreel::app
