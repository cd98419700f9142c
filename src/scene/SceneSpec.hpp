#pragma once
/// Plain, validated description of a scene file (schema: docs/scene.md).
/// Produced by scene::parseSceneFile / parseSceneText; consumed by the app layer, which builds the engine from it.
/// Every length is in m, time in s, speed in m/s, density in kg/m^3. No behaviour lives here
/// (memberwise == only, so that tests can compare a scene with its resolved round trip).

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace grainreel::scene {

/// Contact parameters of Luding et al., Eq. (1)-(3).
struct MaterialSpec {
    double restitution = 0.9;            ///< epsilon, normal restitution, [0, 1]
    double friction = 0.5;               ///< mu, Coulomb friction, [0, inf]
    double tangentialRestitution = 0.2;  ///< beta_0, maximum tangential restitution, [-1, 1]

    friend bool operator==(const MaterialSpec&, const MaterialSpec&) = default;
};

struct ParticlesSpec {
    int count = 0;                  ///< N (with a lattice start); with a start file: taken from the file
    double diameter = 1.0e-3;       ///< d, used when no per-particle diameter is given
    std::vector<double> diameters;  ///< optional per-particle diameters (polydisperse), length = count
    /// s: with a lattice start and no `diameters`, particle k's diameter is d (1 - s u_k), u_k
    /// uniform in [0, 1) from the seed, so d stays the largest and the lattice is unchanged; 0 = all d
    double diameterSpread = 0.0;
    double density = 3900.0;     ///< mass = density * pi d^3 / 6 unless a start file gives "m"
    double inertiaFactor = 0.4;  ///< q in I = q m (d/2)^2; 0.4 solid spheres, 0.5 disks

    friend bool operator==(const ParticlesSpec&, const ParticlesSpec&) = default;
};

/// Triangular lattice start (Luding et al., section "Results").
struct LatticeSpec {
    int row = 20;       ///< particles in the bottom row; rows alternate row, row-1 (unless periodic_x)
    double gap = 0.01;  ///< Delta: lattice constant d (1 + Delta)

    friend bool operator==(const LatticeSpec&, const LatticeSpec&) = default;
};

/// Start from a CSV file instead: header row, columns x,z and optionally id,vx,vz,omega,d,m
/// (a state dump reads back as it is written).
struct StartFileSpec {
    std::string file;  ///< absolute path (resolved against the scene file's folder)

    friend bool operator==(const StartFileSpec&, const StartFileSpec&) = default;
};

enum class WallSide { Left, Right, Bottom, Top };

struct ContainerSpec {
    double width = 20.2e-3;  ///< L, box width (the period when periodicX)
    double height = 0.0;     ///< 0 = no top wall (the period when periodicZ)
    bool periodicX = false;
    bool periodicZ = false;
    /// Walls present. Default: left and right unless periodicX; bottom unless periodicZ;
    /// top when height > 0 and not periodicZ.
    std::vector<WallSide> walls;
    /// kappa: friction impulse with the front/back plates per unit normal impulse of a pair
    /// collision (sim/CollisionRule.hpp, afterPlateFriction); 0 = no plates, [0, inf)
    double plateFriction = 0.0;

    friend bool operator==(const ContainerSpec&, const ContainerSpec&) = default;
};

struct GravitySpec {
    double gx = 0.0;
    double gz = -9.81;

    friend bool operator==(const GravitySpec&, const GravitySpec&) = default;
};

enum class RelaxMode { Fixed, Steady };

/// Elastic, smooth relaxation with the container's walls in place, before t = 0.
struct RelaxSpec {
    RelaxMode mode = RelaxMode::Fixed;
    double duration = 0.05;  ///< t_r for mode Fixed; [0, inf)
    double meanSpeed =
        0.05;  ///< sqrt(<v^2>) after relaxation (velocities rescaled); (0, inf); also the initial amplitude
    // mode Steady: stop when the density and energy profiles change by less than `tolerance`
    double checkInterval = 0.01;  ///< time between profile comparisons
    double tolerance = 0.05;      ///< relative L1 change of the profiles between checks
    int stableChecks = 3;         ///< consecutive checks below tolerance
    double maxDuration = 1.0;     ///< give up (error) after this long
    double binHeight = 0.0;       ///< profile bin height, 0 = 5 d

    friend bool operator==(const RelaxSpec&, const RelaxSpec&) = default;
};

/// run.tc = "auto": t_c = this times d_max / max(v_mean, sqrt(|g| d_max)). Measured
/// (docs/tradeoffs.md, "TC cut-off"): in the paper's scenes, where d / v = 0.010 s, t_c = 1e-9 s
/// leaves every observable within the seed-to-seed spread for the cost of t_c = 0, while
/// 1e-8 s is already 1.5-1.9 spreads off in scene (a) and 1e-5 s removes the dynamic arch.
inline constexpr double kAutoTcPerCharacteristicTime = 1.0e-7;

struct RunSpec {
    double duration = 0.1;                       ///< simulated time after t = 0
    std::optional<double> removeBottomAt = 0.0;  ///< s; empty = the bottom stays
    /// TC-model cut-off (Luding & McNamara 1998), s; 0 disables; empty = "auto", which is
    /// kAutoTcPerCharacteristicTime times the characteristic time d / v (docs/tradeoffs.md).
    std::optional<double> tc;
    double sampleInterval = 1.0e-4;  ///< timeseries.csv spacing; 0 = no timeseries
    std::vector<double> dumpTimes;   ///< per-particle state dumps (sorted, within [0, duration])
    /// s; also dump at k * dumpInterval for k = 1, 2, ... up to duration; empty = none
    std::optional<double> dumpInterval;
    /// s of simulated time between checkpoints (docs/checkpoints.md); empty = none
    std::optional<double> checkpointInterval;
    double stallRate = 1.0e6;  ///< stall when events per particle per characteristic time exceed this

    friend bool operator==(const RunSpec&, const RunSpec&) = default;
};

struct EngineSpec {
    double cellSize = 0.0;         ///< grid cell side, 0 = largest diameter; >= largest diameter
    double resortInterval = 20.0;  ///< collisions per particle between renumberings, 0 = never

    friend bool operator==(const EngineSpec&, const EngineSpec&) = default;
};

/// What colours the particles of a picture (Luding et al., Figs. 1 and 7).
enum class ColourMode {
    Collisions,  ///< collisions per particle in the last window, greyscale: black 0, white >= max (Fig. 1)
    Spin,        ///< sign of omega: black clockwise, grey counter-clockwise (Fig. 7a)
    Dv,          ///< white discs with the segment of the velocity change over dv_interval, gravity removed (Fig. 7b)
    Speed,       ///< |v|, viridis
    Omega,       ///< signed omega, diverging map
    Plain,       ///< one grey
};

/// How particles are drawn; shared by movies and snapshot strips.
struct PictureStyle {
    ColourMode colour = ColourMode::Collisions;
    double collisionWindow = 1.0e-3;  ///< s; the window of the collision count (paper: 1 ms)
    double maxCollisions = 10.0;      ///< collisions in the window shown white (paper: 10 or 20)
    double dvInterval = 1.0e-3;       ///< s; delta t of colour "dv" (paper: 1 ms)
    double dvScale = 0.0;             ///< m of drawn segment per m/s of Delta v; 0 = automatic
    double maxSpeed = 0.0;            ///< m/s at the top of the "speed" map; 0 = automatic (see scale)
    double maxOmega = 0.0;            ///< rad/s at the ends of the "omega" map; 0 = automatic (see scale)
    /// The colour scale of a whole picture, [min, max] in the mode's unit; empty = automatic
    /// (max_collisions, max_speed, max_omega where set, else as scaleOverRun); never per frame.
    std::vector<double> scale;
    /// scale = "run": the extremes over every panel of a strip, taken when it is complete; over
    /// every frame of a movie, measured by a first pass of the physics (app/run/MovieScales.hpp).
    bool scaleOverRun = false;
    std::vector<int> markParticles;  ///< particle numbers (1-based) whose height a bar beside the panel marks (Fig. 1b)
    bool shadeCracks = false;        ///< shade the bands the crack detector finds (observe/Cracks.hpp)
    std::vector<int> particles;      ///< draw only these particle numbers (1-based) and their trajectories; empty = all
    bool walls = true;               ///< draw the container's walls
    bool timeLabel = true;           ///< print "t = ... s"
    std::vector<double>
        view;      ///< [xmin, zmin, xmax, zmax] in m; empty = automatic (box width, the fall to run.duration)
    int msaa = 0;  ///< 0 (analytic anti-aliasing only) or 4

    friend bool operator==(const PictureStyle&, const PictureStyle&) = default;
};

struct MovieSpec {
    std::string name = "movie";  ///< <name>.mp4 in the output folder
    PictureStyle style;
    double frameInterval = 1.0e-3;  ///< s of simulated time between frames
    double start = 0.0;             ///< s, time of the first frame
    std::optional<double> end;      ///< s, time of the last frame; empty = run.duration
    int fps = 25;
    int width = 360;  ///< pixels
    int height = 1080;
    int crf = 20;                     ///< x264 constant rate factor, 0-51
    std::string preset = "veryfast";  ///< x264 preset (ultrafast ... veryslow)
    bool pngFrames = false;           ///< also <name>_frames/NNNNNN.png
    int pngCompression = 2;           ///< zlib level of the PNG frames, 0-9
    bool key = false;  ///< a key (colour bar, swatches or scale arrow) right of the frame, which widens it

    friend bool operator==(const MovieSpec&, const MovieSpec&) = default;
};

struct SnapshotsSpec {
    std::string name = "snapshots";  ///< <name>.png in the output folder
    PictureStyle style;
    std::vector<double> times;  ///< s, one panel each, in [0, run.duration]; required
    int panelWidth = 200;       ///< pixels per panel
    int height = 900;           ///< pixels
    int pngCompression = 6;     ///< zlib level, 0-9
    bool key = true;            ///< a key (colour bar, swatches or scale arrow) right of the last panel

    friend bool operator==(const SnapshotsSpec&, const SnapshotsSpec&) = default;
};

/// A line plot of the paper's kinds ([[figure]]), written as PNG, SVG and the plotted numbers as CSV.
enum class FigureKind {
    ParticleSeries,  ///< quantities of chosen particles against time (Figs. 2, 3, 4)
    Profile,         ///< a quantity against height z at several times (Figs. 5, 6)
    CrackDiagram,    ///< crack heights against time, with their openings
};

/// Quantities of FigureKind::ParticleSeries.
enum class ParticleQuantity { X, Z, Vx, Vz, Omega, OmegaR, Collisions };
/// Quantities of FigureKind::Profile.
enum class ProfileQuantity {
    KineticEnergy,  ///< K(z) = (1/N) sum v_i^2 over particles in [z, z + dz] (Fig. 5; mass disregarded)
    Pressure,       ///< pp(z, t) = sum |Delta P^(n)| per layer over [t - dt, t] (Fig. 6)
    WallPressure,   ///< normal impulse per height on the side walls over [t - dt, t], per unit time
};

struct FigureSpec {
    std::string name = "figure";  ///< <name>.png, <name>.svg, <name>.csv
    FigureKind kind = FigureKind::ParticleSeries;
    std::string title;  ///< printed above the plot; empty = none
    int width = 1020;   ///< pixels of the PNG: size_in x dpi, or as given when sized in pixels
    int height = 780;
    bool logY = false;  ///< log-lin plot (Figs. 4, 6)
    /// [width, height] in inches (default: one column, 3.4 x 2.6 in); the PNG is size_in x dpi
    /// pixels, text 8 pt and lines as at 96 dpi. Empty = sized in pixels, width x height, with
    /// text and lines in pixels as on a screen.
    std::vector<double> sizeIn{3.4, 2.6};
    /// Pixels per inch, in every output: the PNG's pHYs, the SVG's and PDF's physical size
    /// (default 300 with size_in, 96, CSS's pixel, when sized in pixels).
    int dpi = 300;
    // ParticleSeries
    std::vector<int> particles;                ///< particle numbers (1-based)
    std::vector<ParticleQuantity> quantities;  ///< one series per particle and quantity
    double sampleInterval = 1.0e-4;            ///< s between points
    double collisionWindow = 1.0e-3;           ///< s, window of the "collisions" quantity, reported per ms (N_c)
    bool freeFallLine = false;                 ///< draw -g t (Fig. 2)
    // Profile
    ProfileQuantity profile = ProfileQuantity::KineticEnergy;
    std::vector<double> times;        ///< s, one curve each
    double binHeight = 0.0;           ///< dz in m; 0 = 2 mm for K(z), sqrt(3) d for the pressures (the paper's)
    double integrationTime = 5.0e-3;  ///< dt of pp(z, t) and wall pressure, s (paper: 5 ms)
    bool bottomMarker = true;         ///< vertical line at the pile's bottom at each time (Fig. 5)
    // CrackDiagram (observe::CrackMeasureCriteria)
    double openGap = 0.5;     ///< d: a bottleneck at least this is an open crack
    double diffusePhi = 0.4;  ///< a band with phi below this between dense parts is a diffuse crack
    double minPartRows =
        3.0;  ///< M in rows of the box (L / d particles each): the smallest part a bottleneck separates

    friend bool operator==(const FigureSpec&, const FigureSpec&) = default;
};

/// File format of a [[trajectory]] (docs/scene.md, "Trajectories").
enum class TrajectoryFormat {
    Extxyz,  ///< extended XYZ text, one file, frames appended (OVITO, ASE)
    Gsd,     ///< HOOMD-blue's GSD, one file, HOOMD schema (OVITO, HOOMD, freud)
    Vtp,     ///< VTK XML PolyData, one .vtp per frame and a .pvd collection (ParaView)
};
/// Per-particle columns of a trajectory frame.
enum class TrajectoryField { Position, Velocity, Omega, Diameter, Id, Collisions };

/// A trajectory ([[trajectory]]): frames of chosen particles at an interval or at listed times.
struct TrajectorySpec {
    std::string name = "trajectory";  ///< the file stem in the output folder
    TrajectoryFormat format = TrajectoryFormat::Extxyz;
    double interval = 1.0e-3;   ///< s between frames from t = 0; unused when `times` is given
    std::vector<double> times;  ///< s, sorted, in [0, run.duration]; empty = every `interval`
    /// Written columns, in schema order; "collisions" needs a picture coloured by collisions.
    std::vector<TrajectoryField> fields{TrajectoryField::Position, TrajectoryField::Velocity, TrajectoryField::Omega,
                                        TrajectoryField::Diameter, TrajectoryField::Id};
    std::vector<int> particles;  ///< particle numbers (1-based), ascending; empty = all

    friend bool operator==(const TrajectorySpec&, const TrajectorySpec&) = default;
};

struct SceneSpec {
    int version = 1;
    std::string name;  ///< default: the scene file's stem
    std::uint64_t seed = 1;
    std::string sourcePath;  ///< the file it came from (for messages)

    ParticlesSpec particles;
    std::optional<LatticeSpec> lattice;  ///< exactly one of lattice / start
    std::optional<StartFileSpec> start;
    ContainerSpec container;
    GravitySpec gravity;
    MaterialSpec particleMaterial;  ///< [material.particle]
    MaterialSpec wallMaterial;      ///< [material.wall]: default for every wall
    /// Per-wall materials, [material.wall_left] etc.; unset keys fall back to [material.wall].
    MaterialSpec wallLeftMaterial, wallRightMaterial, wallBottomMaterial, wallTopMaterial;
    RelaxSpec relax;
    RunSpec run;
    EngineSpec engine;
    std::vector<MovieSpec> movies;             ///< [[movie]]
    std::vector<SnapshotsSpec> snapshots;      ///< [[snapshots]]
    std::vector<FigureSpec> figures;           ///< [[figure]]
    std::vector<TrajectorySpec> trajectories;  ///< [[trajectory]]
    std::string glBackend = "auto";            ///< [render] backend: "auto", "osmesa" or "egl"
    /// What the parser changed and the user should hear of, one line each without a prefix (e.g.
    /// the times a shortened run dropped, docs/scene.md). Not scene data: resolvedSceneToml leaves
    /// them out, so the resolved scene of a shortened run reads back without them.
    std::vector<std::string> warnings;

    friend bool operator==(const SceneSpec&, const SceneSpec&) = default;
};

/// The scene file's names of the particle quantities (also the CSV column suffixes) and of the
/// walls, in the order of the enums' values; the parser reads them from these lists too.
inline constexpr std::array<std::string_view, 7> kParticleQuantityNames{"x",     "z",       "vx",        "vz",
                                                                        "omega", "omega_r", "collisions"};
inline constexpr std::array<std::string_view, 4> kWallSideNames{"left", "right", "bottom", "top"};

inline constexpr std::array<std::string_view, 3> kTrajectoryFormatNames{"extxyz", "gsd", "vtp"};
inline constexpr std::array<std::string_view, 6> kTrajectoryFieldNames{"position", "velocity", "omega",
                                                                       "diameter", "id",       "collisions"};

inline const char* particleQuantityName(ParticleQuantity quantity) {
    return kParticleQuantityNames[static_cast<std::size_t>(quantity)].data();  // literals: terminated
}
inline const char* trajectoryFormatName(TrajectoryFormat format) {
    return kTrajectoryFormatNames[static_cast<std::size_t>(format)].data();
}
inline const char* trajectoryFieldName(TrajectoryField field) {
    return kTrajectoryFieldNames[static_cast<std::size_t>(field)].data();
}
inline const char* wallSideName(WallSide side) { return kWallSideNames[static_cast<std::size_t>(side)].data(); }

}  // namespace grainreel::scene
