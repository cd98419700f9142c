#pragma once
/// Cracks and dynamic arches of Luding, Duran, Clement & Rajchenbach, section "Results" (Fig. 1b):
/// the falling pile breaks into dense parts separated by cracks, horizontal gaps across the whole
/// width; a crack opens below a "dynamic arch", a band spanning the width in which the particles
/// perform far more collisions per millisecond (N_c) than average; the burst that builds the arch
/// starts at one particle (#371 in the paper's simulation b).
///
///  - detectCracks: pure function of one instant (centres, diameters, box width);
///  - CrackTracker: identity of cracks over successive instants, cracks.csv and a summary;
///  - detectDynamicArches: pure function of one instant plus N_c per particle;
///  - BurstTracker: when each particle's N_c rose above threshold, the arches seen, and from
///    those the particle where the burst behind a tracked crack began.
///
/// Lengths in the criteria are in units of the mean particle diameter d, so the same defaults
/// serve SI scenes (d = 1e-3 m) and tests in units of d. Particles are named by input index
/// (the paper's #371 is index 370).

#include "sim/BinaryState.hpp"
#include "sim/Engine.hpp"

#include <cstdint>
#include <optional>
#include <ostream>
#include <span>
#include <vector>

namespace grainreel::observe {

/// One particle at one instant: all the detectors need to know about it.
struct Disc {
    double x = 0.0;
    double z = 0.0;
    double diameter = 0.0;
};

/// The engine's particles at now(), by input index.
std::vector<Disc> discsOf(const sim::Engine& engine);

// ---------------------------------------------------------------------------------------------
// Area fraction
// ---------------------------------------------------------------------------------------------

/// Exact area of the disc between heights zLow and zHigh: a difference of two circle segments,
/// so a disc cut by a band edge contributes only its slice.
double sliceArea(const Disc& disc, double zLow, double zHigh);

/// phi(z) in horizontal bands: band k is [zOrigin + k h, zOrigin + (k + 1) h).
struct AreaFractionProfile {
    double zOrigin = 0.0;
    double bandHeight = 0.0;  ///< h
    std::vector<double> phi;  ///< summed slice area of every disc in the band / (width h)
    double bandLow(std::size_t k) const { return zOrigin + static_cast<double>(k) * bandHeight; }
    double bandCentre(std::size_t k) const { return bandLow(k) + 0.5 * bandHeight; }
};

/// Bands from zOrigin up to the highest disc top (every disc must lie above zOrigin). For a
/// triangular lattice of constant d (1 + Delta) with full rows, phi = pi / (2 sqrt 3 (1 + Delta)^2)
/// (0.889 for the paper's Delta = 0.01) averaged over any whole number of row spacings.
AreaFractionProfile areaFractionProfile(std::span<const Disc> discs, double width, double bandHeight, double zOrigin);
/// The same with zOrigin = the lowest disc bottom, so the grid moves with the falling pile.
AreaFractionProfile areaFractionProfile(std::span<const Disc> discs, double width, double bandHeight);

// ---------------------------------------------------------------------------------------------
// Cracks
// ---------------------------------------------------------------------------------------------

/// Thresholds of detectCracks; lengths in mean diameters d.
struct CrackCriteria {
    /// h: phi is measured in windows of this height. One diameter is the finest window that
    /// still averages over a row (rows are sqrt(3)/2 (1 + Delta) d = 0.87 d apart), so a dense
    /// part never reads as empty between its rows.
    double bandHeight = 1.0;
    /// Windows start every h / subdivisions, so a gap is seen whatever its alignment with a
    /// fixed band grid (a gap a little wider than h always contains a whole window).
    int subdivisions = 8;
    /// A crack needs a window with phi below this. 0.3 is far below the lattice's 0.889 and
    /// 2D random loose packing (~0.8), and below a single row of discs (pi/4 (20/20.2) = 0.78
    /// in a window holding it) or a loose falling layer at half a row's density (0.39): the
    /// window holds less than the area of ~8 discs where a row has 20, so it is essentially empty.
    /// With the defaults a gap between lattice rows is seen once its free path exceeds about
    /// 0.55 d (0.575 d: found, 0.475 d: not); a narrower one needs a smaller bandHeight.
    double crackFraction = 0.3;
    /// Dense material: phi at least this, required both somewhere below and somewhere above the
    /// gap, so the fluidised top layers (the paper: "except for a few layers at the top") or
    /// particles raining out of the bottom make no crack. 0.6 is about 2/3 of the lattice and
    /// 3/4 of a single row: any compact part counts, a loose layer does not.
    double denseFraction = 0.6;
    /// Width of the columns in which the gap must be open: floor(L / (columnWidth d)) equal
    /// columns (10 of 2.02 d for L = 20.2 d). Two diameters hold at least one centre of every
    /// lattice row (constant 1.01 d) even with a vacancy, and are narrow enough that a gap
    /// closed over a couple of particles anywhere along the width reads as bridged.
    double columnWidth = 2.0;
};

/// Per column of the width, the vertical free path between the material below a height `split`
/// (discs with centre z < split) and the material above it: low = the highest point of any
/// below-disc over the column, high = the lowest point of any above-disc over the column, each
/// taken over the disc's exact shadow on the column (a disc reaching in from a neighbouring
/// column counts with the height of its edge there).
struct ColumnGaps {
    double columnWidth = 0.0;
    std::vector<double> low;   ///< -infinity where no disc below reaches the column
    std::vector<double> high;  ///< +infinity where no disc above reaches the column
    /// min over columns of high - low (+infinity when no column has discs on both sides).
    double minOpening() const;
    /// Every column open (high > low): no particle bridges the gap anywhere along the width.
    bool spansWidth() const;
};

ColumnGaps columnGaps(std::span<const Disc> discs, double width, double split, int columns);

/// A horizontal gap across the whole width between dense material below and above.
struct Crack {
    double zLow = 0.0;         ///< lower edge: mean over columns of the top of the material below
    double zHigh = 0.0;        ///< upper edge: mean over columns of the bottom of the material above
    double opening = 0.0;      ///< min over columns of (upper - lower): the narrowest free path
    double height = 0.0;       ///< (zLow + zHigh) / 2
    double split = 0.0;        ///< the height dividing below from above (centre of the emptiest window)
    int particlesBelow = 0;    ///< discs with centre below split: the crack's identity over time
    double minFraction = 0.0;  ///< lowest windowed phi in the gap
    ColumnGaps columns;
};

/// Cracks at one instant, bottom to top. Each stretch of non-dense windows (phi < denseFraction)
/// that has dense windows below and above and dips below crackFraction is a candidate; it is
/// split at the centre of its emptiest window(s), and is a crack when its gap is open in every
/// column (ColumnGaps::spansWidth), so a hole in the middle or a gap open on one side is none.
/// Throws std::invalid_argument for width <= 0 or bad criteria.
std::vector<Crack> detectCracks(std::span<const Disc> discs, double width, const CrackCriteria& criteria = {});

// ---------------------------------------------------------------------------------------------
// Continuous crack measures
// ---------------------------------------------------------------------------------------------

/// How far a pile is from cracking, measured every sample, and the bands it cracks in.
///  - open: upper and lower parts that only links of at least openGap join: a gap across the
///    width (the paper's cracks, Fig. 1b at 0.068 s);
///  - diffuse: a band of low area fraction between dense parts that particles still bridge (the
///    dilute, bridged band the model shows instead: docs/reproduction.md).
enum class CrackClass { None, Diffuse, Open };
/// "none", "diffuse", "open": the timeline's and the band tables' class column.
const char* crackClassName(CrackClass kind);

/// Thresholds of measureCracks; lengths in mean diameters d.
struct CrackMeasureCriteria {
    /// An open band needs a bottleneck of at least this. Half a diameter is the width of a gap
    /// the eye sees as a crack in the paper's Fig. 1b, and the narrowest the window detector
    /// above sees (0.55 d).
    double openGap = 0.5;
    /// A diffuse band needs a window with phi below this: under half the lattice's 0.889 and
    /// about a loose layer at half a row's density (0.39).
    double diffuseFraction = 0.4;
    /// Dense material, required above and below a band: 0.7 is 4/5 of the lattice and below
    /// 2D random loose packing (~0.8), so a compact part counts and a dilating one does not.
    double denseFraction = 0.7;
    /// M: the upper and the lower part each hold at least this many particles, so the fluidised
    /// top layers or particles raining out of the bottom make no bottleneck. The figure key
    /// min_part_rows gives it in rows of the box (3 rows: 60 particles for L = 20.2 d).
    int minPart = 60;
    double bandHeight = 1.0;  ///< window height, as CrackCriteria::bandHeight
    int subdivisions = 8;     ///< windows start every bandHeight / subdivisions
    /// Links of the contact graph: pairs whose surface gap is below this. Three diameters is
    /// wider than any gap the paper shows; parts further apart than that read as a bottleneck
    /// of linkRange (a lower bound).
    double linkRange = 3.0;
};

/// One band of one class at one instant.
struct CrackBand {
    CrackClass kind = CrackClass::None;
    double zLow = 0.0;     ///< m: the band's lower edge
    double zHigh = 0.0;    ///< m: its upper edge
    double height = 0.0;   ///< m: open: the bottleneck link's midpoint; diffuse: the emptiest window's centre
    double opening = 0.0;  ///< d: the bottleneck across the band (0 when none is found in it)
    double minFraction =
        0.0;                 ///< the lowest windowed phi in the band (NaN for an open band outside any window stretch)
    int particlesBelow = 0;  ///< discs with centre below `height`: the band's identity over time
};

/// Every measure of one instant.
struct CrackMeasures {
    /// d: the largest surface gap g such that cutting every contact-graph link of at least g
    /// splits the pile into an upper and a lower part of at least minPart each; 0 when the pile
    /// has fewer than 2 minPart particles.
    double bottleneck = 0.0;
    double bottleneckHeight = 0.0;  ///< m: midpoint of that link (NaN when bottleneck is 0)
    int bottleneckBelow = 0;        ///< discs with centre below bottleneckHeight
    /// The lowest phi of the 1 d windows between the lowest and the highest dense window (NaN
    /// when there are not two dense windows with a window between), and the window's centre.
    double lowestFraction = 0.0;
    double lowestFractionHeight = 0.0;
    CrackClass kind = CrackClass::None;  ///< open if any band is, else diffuse if any, else none
    std::vector<CrackBand> bands;        ///< bottom to top
};

/// The measures at one instant (centres, diameters, box width). Links are built in a cell grid,
/// so the cost is O(N log N). The x direction is taken as walled (no links across a period).
/// Throws std::invalid_argument for width <= 0 or bad criteria.
CrackMeasures measureCracks(std::span<const Disc> discs, double width, const CrackMeasureCriteria& criteria = {});

/// A band as a Crack, for CrackTracker: edges, height, particlesBelow, opening in m
/// (band.opening d) and minFraction; split = height.
Crack crackOfBand(const CrackBand& band, double diameter);

// ---------------------------------------------------------------------------------------------
// Tracking cracks over time
// ---------------------------------------------------------------------------------------------

struct CrackTrackerConfig {
    /// A detection continues a crack seen in the previous frame when their particlesBelow differ
    /// by at most this. The count below a crack changes only by the few particles that fall
    /// across it between frames, while distinct cracks are separated by dense material, at least
    /// about one row (19-20 particles for L = 20.2 d) apart; 8 is under half a row. Scale with L.
    int maxCountChange = 8;
    /// Frames a crack may go undetected (flicker near the thresholds) before it is dead.
    int maxMissedFrames = 0;
    /// Keep every frame of every crack (TrackedCrack::history, and the rows writeCsv writes).
    /// Off, a crack's history holds only the last frame it was seen in, so memory grows with
    /// the number of cracks and not with the run's length; the caller then writes cracks.csv as
    /// it goes, with writeCsvHeader and writeLastFrame after each update.
    bool keepHistory = true;
};

struct CrackSample {
    double time = 0.0;
    Crack crack;
};

struct TrackedCrack {
    int id = 0;                   ///< index in CrackTracker::cracks()
    double birth = 0.0;           ///< first frame it was detected in
    std::optional<double> death;  ///< first frame it was missing from for good (closed or lost)
    double lastSeen = 0.0;
    int particlesBelow = 0;  ///< at birth
    double maxOpening = 0.0;
    std::vector<CrackSample> history;  ///< every frame it was detected in (keepHistory), else the last
    bool open() const { return !death.has_value(); }
    /// death - birth, or lastSeen - birth while open.
    double lifetime() const { return (death ? *death : lastSeen) - birth; }
};

/// Gives each crack an identity across frames by the number of particles below it, which stays
/// nearly constant while the crack exists even as the pile falls and the crack opens (its
/// height does not: the whole pile moves by g t^2 / 2). Matching is one-to-one, closest count
/// first (ties: closest height).
class CrackTracker {
public:
    explicit CrackTracker(CrackTrackerConfig config = {});
    /// One frame; times must not decrease. Returns the id given to each detection, in order.
    std::vector<int> update(double time, std::span<const Crack> cracks);
    const std::vector<TrackedCrack>& cracks() const { return m_cracks; }
    /// cracks.csv: time,id,z_low,z_high,opening,particles_below; one row per crack per frame,
    /// by frame, then id. Needs keepHistory (else throws std::logic_error).
    void writeCsv(std::ostream& out) const;
    /// cracks.csv's header line.
    static void writeCsvHeader(std::ostream& out);
    /// The cracks.csv rows of the last update's frame: writeCsvHeader and then this after every
    /// update write what writeCsv writes at the end.
    void writeLastFrame(std::ostream& out) const;
    /// id,birth,death,lifetime,max_opening,particles_below (death empty while open).
    void writeSummary(std::ostream& out) const;
    /// Checkpoints (sim/BinaryState.hpp): everything but the constructor's arguments.
    void writeState(sim::StateWriter& out) const;
    /// Into an object built with the same constructor arguments. Throws std::runtime_error
    /// ("checkpoint: ...") for a stream that is not this observer's or is of another size.
    void readState(sim::StateReader& in);

private:
    struct Row {
        int id;
        int sample;  ///< index in that crack's history
    };
    CrackTrackerConfig m_config;
    std::vector<TrackedCrack> m_cracks;
    std::vector<int> m_live;          ///< ids still open
    std::vector<int> m_missed;        ///< per id: frames missed in a row
    std::vector<double> m_firstMiss;  ///< per id: the first frame of the current miss
    std::vector<Row> m_rows;          ///< cracks.csv rows in output order (keepHistory only)
    std::vector<int> m_lastFrame;     ///< ids detected in the last frame, ascending
    double m_lastTime = -sim::kInfinity;
};

// ---------------------------------------------------------------------------------------------
// Dynamic arches
// ---------------------------------------------------------------------------------------------

/// Thresholds of detectDynamicArches; lengths in mean diameters d.
struct ArchCriteria {
    /// Band height: two diameters hold two to three rows, the scale of the paper's pressure
    /// profile (Fig. 6: dz = sqrt 3 d, "two particle layers").
    double bandHeight = 2.0;
    int subdivisions = 8;  ///< windows start every bandHeight / subdivisions
    /// A band is an arch candidate when its mean N_c exceeds factor x the mean N_c of the pile.
    /// A pile whose collision rate grows linearly with depth (hydrostatic pressure) has no band
    /// above 2x its mean, and the Janssen saturation makes the profile flatter still, so 3 is
    /// only passed by a localised burst, as in Fig. 1b where the arch is white (> 20 per ms)
    /// against a dark pile.
    double factor = 3.0;
    /// ... and is at least this, in the units of the counts given (collisions per particle in a
    /// 1 ms window for the defaults). The paper draws more than 20 per ms white and the arch is
    /// white (Fig. 1b); 10 is half of that. Without a floor, a quiet pile (a mean of 0.5 per ms,
    /// so that 2 collisions are already 4x the mean) would show arches wherever a few particles
    /// collided at once.
    double minCollisions = 10.0;
    /// The band spans the width when each column holds one of its particles with
    /// N_c > spanFactor x the pile mean ("a region in which the particles perform a large number
    /// of collisions spans the whole width of the container").
    double spanFactor = 1.0;
    double columnWidth = 2.0;  ///< as CrackCriteria::columnWidth
};

struct DynamicArch {
    /// The band: the window of highest mean N_c (the union of windows tied at it).
    double zLow = 0.0;
    double zHigh = 0.0;
    double height = 0.0;          ///< centre of the band
    double meanCollisions = 0.0;  ///< mean N_c of the band's particles
    double pileMean = 0.0;        ///< mean N_c of all particles
    /// Extent of the consecutive windows that pass both criteria around the band.
    double regionLow = 0.0;
    double regionHigh = 0.0;
    int particlesBelow = 0;    ///< discs with centre below zLow (same identity as a crack's)
    std::vector<int> members;  ///< input indices with centres in [zLow, zHigh), ascending
};

/// Arches at one instant, bottom to top: maximal runs of windows (centres in [z, z + H)) whose
/// mean N_c exceeds factor x the pile mean and minCollisions, and whose particles above
/// spanFactor x the pile mean reach every column.
/// collisions: N_c by input index, e.g. CollisionWindow::countsAt with a 1 ms window.
std::vector<DynamicArch> detectDynamicArches(std::span<const Disc> discs, std::span<const double> collisions,
                                             double width, const ArchCriteria& criteria = {});
std::vector<DynamicArch> detectDynamicArches(std::span<const Disc> discs, std::span<const int> collisions, double width,
                                             const ArchCriteria& criteria = {});

// ---------------------------------------------------------------------------------------------
// Origin of a burst
// ---------------------------------------------------------------------------------------------

struct ArchRecord {
    double time = 0.0;
    int sample = 0;  ///< index of the sample it was found in
    DynamicArch arch;
};

/// Where the burst behind a crack began.
struct CrackOrigin {
    int crack = 0;          ///< TrackedCrack::id
    double archTime = 0.0;  ///< first sample of the arch that preceded the crack
    DynamicArch arch;       ///< that arch, as first seen
    int particle = 0;       ///< input index of the member whose N_c rose first (paper's # = + 1)
    double onset = 0.0;     ///< when its N_c rose above the threshold
};

/// Fed N_c snapshots in time order: follows each particle's episodes above factor x the
/// snapshot's mean N_c (onset and end, at sample times) and, when given positions, records the
/// dynamic arches.
///
/// Memory stays bounded by the arches, whatever the run's length. Naming an origin (origin,
/// originOf) asks for a member's episode only at the time of an arch recorded with it, so the
/// tracker keeps per particle its first onset, the episode in progress and each ended episode
/// that was in progress at a recorded arch the particle belonged to; any other episode is
/// dropped when it ends. That is at most one episode per particle plus one per (arch, member)
/// pair recorded, and the arches are what the crack diagram writes out.
class BurstTracker {
public:
    explicit BurstTracker(int particleCount, ArchCriteria criteria = {});

    /// Threshold crossings only.
    void sample(double time, std::span<const double> collisions);
    void sample(double time, std::span<const int> collisions);
    /// Crossings and arches; returns the arches found now.
    const std::vector<DynamicArch>& sample(double time, std::span<const Disc> discs, std::span<const double> collisions,
                                           double width);
    const std::vector<DynamicArch>& sample(double time, std::span<const Disc> discs, std::span<const int> collisions,
                                           double width);

    /// When the particle's N_c first exceeded the threshold, if ever.
    std::optional<double> firstExceeded(int particle) const;
    /// Onset of the particle's episode above threshold in progress at `time` (the last sample
    /// at or before it found the particle above), if any. Exact at or after the last sample and,
    /// for an arch's members, at the arch's time; at other past times a dropped episode (see the
    /// class) reads as none.
    std::optional<double> onsetAt(int particle, double time) const;
    /// Of the candidates above threshold at `time`, the one whose episode began first (ties: the
    /// lowest index). Episodes that ended before `time` are ignored, so an unrelated early
    /// fluctuation of a member is not named. Every arch found at a sample has a member above the
    /// threshold there (its mean exceeds it), so for an arch's members this is never empty.
    std::optional<int> origin(std::span<const int> candidates, double time) const;

    const std::vector<ArchRecord>& arches() const { return m_arches; }
    /// The arch that preceded the crack: the last one recorded at or before its birth whose lower
    /// edge is within one band's worth of particles (arch.members.size()) of the crack's
    /// particlesBelow, followed back through consecutive samples to where it was first seen;
    /// then the member of that first sighting whose N_c rose first.
    std::optional<CrackOrigin> originOf(const TrackedCrack& crack) const;

    /// Checkpoints (sim/BinaryState.hpp): everything but the constructor's arguments.
    void writeState(sim::StateWriter& out) const;
    /// Into an object built with the same constructor arguments. Throws std::runtime_error
    /// ("checkpoint: ...") for a stream that is not this observer's or is of another size.
    void readState(sim::StateReader& in);

private:
    struct Episode {
        double onset;
        double end;  ///< first sample found below again; +infinity while in progress
    };
    void record(double time, std::span<const double> collisions);

    ArchCriteria m_criteria;
    /// Per particle, in time order: the kept episodes (see the class), the one in progress last.
    std::vector<std::vector<Episode>> m_episodes;
    std::vector<double> m_firstOnset;    ///< per particle; +infinity while never above
    std::vector<std::uint8_t> m_pinned;  ///< per particle: the episode in progress is kept when it ends
    std::vector<ArchRecord> m_arches;
    std::vector<DynamicArch> m_now;
    int m_samples = 0;
    double m_lastTime = -sim::kInfinity;
};

}  // namespace grainreel::observe
