// Crack and dynamic-arch detection against constructed configurations whose answers follow from
// the lattice geometry (Luding et al., section "Results": triangular lattice, Delta = 0.01).
#include "observe/Cracks.hpp"
#include "sim/BinaryState.hpp"
#include "sim/Preparation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

using namespace grainreel;
using observe::Disc;

namespace {

constexpr double kGap = 0.01;  // Delta

/// Triangular lattice of constant a = d (1 + Delta), rows a sqrt(3)/2 apart, box width
/// L = perRow a (20.2 d for 20 per row, as in the paper). Alternating (the paper's layout,
/// Preparation.hpp): odd rows hold perRow - 1 discs and sit half a constant in. Full rows: odd
/// rows also hold perRow, the last centred on the right wall, the picture of an infinite
/// lattice, so the box-averaged phi is the lattice's own.
struct Lattice {
    double d = 1.0;
    double a = 0.0;
    double spacing = 0.0;
    double width = 0.0;
    bool fullRows = false;
    std::vector<Disc> discs;
    std::vector<int> row;  ///< row of each disc

    double rowZ(int r) const { return 0.5 * d * (1.0 + kGap) + r * spacing; }
    int countBelowRow(int r) const {
        int n = 0;
        for (int k : row) n += (k < r);
        return n;
    }
    /// Moves every disc for which pick(row, x) holds up by dz.
    template <class Pick>
    void shift(Pick pick, double dz) {
        for (std::size_t i = 0; i < discs.size(); ++i)
            if (pick(row[i], discs[i].x)) discs[i].z += dz;
    }
};

Lattice lattice(int rows, int perRow, double d = 1.0, bool fullRows = false) {
    Lattice l;
    l.d = d;
    l.a = d * (1.0 + kGap);
    l.spacing = l.a * std::sqrt(3.0) / 2.0;
    l.width = perRow * l.a;
    l.fullRows = fullRows;
    for (int r = 0; r < rows; ++r) {
        const bool odd = (r % 2 == 1);
        const int inRow = (odd && !fullRows) ? perRow - 1 : perRow;
        const double x0 = odd ? l.a : 0.5 * l.a;
        for (int k = 0; k < inRow; ++k) {
            l.discs.push_back(Disc{x0 + k * l.a, l.rowZ(r), d});
            l.row.push_back(r);
        }
    }
    return l;
}

double latticeFraction() { return std::numbers::pi / (2.0 * std::sqrt(3.0) * (1.0 + kGap) * (1.0 + kGap)); }

std::vector<std::string> lines(const std::string& text) {
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) out.push_back(line);
    return out;
}

std::vector<std::string> fields(const std::string& line) {
    std::vector<std::string> out;
    std::string field;
    std::istringstream in(line);
    while (std::getline(in, field, ',')) out.push_back(field);
    if (!line.empty() && line.back() == ',') out.push_back("");
    return out;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Area fraction
// ---------------------------------------------------------------------------------------------

TEST(AreaFraction, SlicesAreExactCircleSegments) {
    const Disc unit{0.0, 0.0, 2.0};  // r = 1
    EXPECT_NEAR(observe::sliceArea(unit, -1.0, 1.0), std::numbers::pi, 1e-14);
    EXPECT_NEAR(observe::sliceArea(unit, -5.0, 5.0), std::numbers::pi, 1e-14);
    // Between the centre and half a radius: r^2 (asin(1/2) + (1/2) sqrt(3/4)).
    EXPECT_NEAR(observe::sliceArea(unit, 0.0, 0.5), std::numbers::pi / 6.0 + std::sqrt(3.0) / 4.0, 1e-14);
    // A disc cut by a band edge contributes its two slices, which add up to the disc.
    EXPECT_NEAR(observe::sliceArea(unit, -3.0, 0.3) + observe::sliceArea(unit, 0.3, 3.0), std::numbers::pi, 1e-14);
    EXPECT_EQ(observe::sliceArea(unit, 1.0, 2.0), 0.0);
}

TEST(AreaFraction, LatticeBulkIsTheAnalyticValue) {
    const Lattice l = lattice(40, 20, 1.0, true);
    const double analytic = latticeFraction();  // 0.889
    // Bands one row spacing high hold one period of the profile: exact, whatever their origin.
    const auto exact = observe::areaFractionProfile(l.discs, l.width, l.spacing, 0.3);
    ASSERT_GT(exact.phi.size(), 30u);
    for (std::size_t k = 3; k + 3 < exact.phi.size(); ++k) EXPECT_NEAR(exact.phi[k], analytic, 1e-9) << k;
    // Bands one diameter high (the default) are 1.14 row spacings, so each band ripples by
    // up to 2 % about the lattice value (0.873 to 0.901); their bulk mean is within 1 %.
    const auto profile = observe::areaFractionProfile(l.discs, l.width, l.d);
    ASSERT_EQ(profile.zOrigin, l.rowZ(0) - 0.5 * l.d);
    double sum = 0.0;
    int bands = 0;
    for (std::size_t k = 3; k + 3 < profile.phi.size(); ++k, ++bands) {
        EXPECT_NEAR(profile.phi[k], analytic, 0.02 * analytic) << "band " << k;
        sum += profile.phi[k];
    }
    EXPECT_NEAR(sum / bands, analytic, 0.01 * analytic);
}

TEST(AreaFraction, PaperInitialLatticeHas39DiscsPerTwoRows) {
    // The paper's N = 1562 in L = 20.2 d, through the preparation code (SI units).
    sim::LatticeLayout layout;
    layout.count = 1562;
    const std::vector<sim::Vec2> centres = sim::triangularLattice(layout);
    std::vector<Disc> discs;
    for (const sim::Vec2& c : centres) discs.push_back(Disc{c.x(), c.y(), layout.diameter});
    const double a = layout.diameter * (1.0 + layout.gap);
    // Two rows (20 + 19 discs) per band: 39/40 of the infinite lattice's phi.
    const auto profile = observe::areaFractionProfile(discs, layout.width, a * std::sqrt(3.0), 0.0);
    for (std::size_t k = 2; k + 2 < profile.phi.size(); ++k)
        EXPECT_NEAR(profile.phi[k], latticeFraction() * 39.0 / 40.0, 1e-9) << k;
    EXPECT_TRUE(observe::detectCracks(discs, layout.width).empty());
}

// ---------------------------------------------------------------------------------------------
// Cracks at one instant
// ---------------------------------------------------------------------------------------------

TEST(Cracks, PerfectLatticeHasNone) {
    const Lattice l = lattice(40, 20);
    EXPECT_TRUE(observe::detectCracks(l.discs, l.width).empty());
    EXPECT_TRUE(observe::detectCracks(lattice(40, 20, 1.0, true).discs, l.width).empty());
}

TEST(Cracks, UpperRowsLiftedByThreeDiametersMakeOneCrack) {
    for (const double d : {1.0, 1e-3}) {  // units of d and SI: the criteria scale with d
        Lattice l = lattice(40, 20, d);
        l.shift([](int r, double) { return r >= 20; }, 3.0 * d);
        const auto cracks = observe::detectCracks(l.discs, l.width);
        ASSERT_EQ(cracks.size(), 1u);
        const observe::Crack& c = cracks[0];
        // Between the tops of row 19 and the bottoms of the lifted row 20, in every column.
        const double low = l.rowZ(19) + 0.5 * d, high = l.rowZ(20) + 3.0 * d - 0.5 * d;
        const double tol = 1e-9 * d;
        EXPECT_NEAR(c.zLow, low, tol);
        EXPECT_NEAR(c.zHigh, high, tol);
        EXPECT_NEAR(c.opening, high - low, tol);
        EXPECT_NEAR(c.opening, l.spacing + 2.0 * d, tol);  // 3 d lift less the rows' interlock d - spacing
        EXPECT_NEAR(c.height, 0.5 * (low + high), tol);
        EXPECT_EQ(c.particlesBelow, l.countBelowRow(20));
        EXPECT_EQ(c.particlesBelow, 390);  // 10 rows of 20 and 10 of 19
        EXPECT_EQ(c.minFraction, 0.0);
        ASSERT_EQ(c.columns.low.size(), 10u);  // 20.2 d in columns of 2.02 d
        EXPECT_TRUE(c.columns.spansWidth());
    }
}

TEST(Cracks, GapOpenOnOneSideOrInTheMiddleIsNone) {
    Lattice leftHalf = lattice(40, 20);
    const double half = 0.5 * leftHalf.width;
    leftHalf.shift([&](int r, double x) { return r >= 20 && x < half; }, 3.0);
    Lattice middle = lattice(40, 20);
    middle.shift([&](int r, double x) { return r >= 20 && std::abs(x - half) < 5.0; }, 3.0);
    for (const Lattice* l : {&leftHalf, &middle}) {
        EXPECT_TRUE(observe::detectCracks(l->discs, l->width).empty());
        // Half the width still dense: phi ~ 0.45 passes a looser fraction, but the columns
        // where the lattice is intact are bridged.
        observe::CrackCriteria loose;
        loose.crackFraction = 0.5;
        EXPECT_TRUE(observe::detectCracks(l->discs, l->width, loose).empty());
    }
    const double split = 0.5 * (leftHalf.rowZ(19) + leftHalf.rowZ(20) + 3.0);
    const observe::ColumnGaps gaps = observe::columnGaps(leftHalf.discs, leftHalf.width, split, 10);
    EXPECT_FALSE(gaps.spansWidth());
    EXPECT_GT(gaps.high[0] - gaps.low[0], 2.0);  // open on the left
    EXPECT_LT(gaps.high[9] - gaps.low[9], 0.0);  // interlocked rows on the right
}

TEST(Cracks, PillarAcrossTheGapBridgesIt) {
    Lattice l = lattice(40, 20);
    l.shift([](int r, double) { return r >= 20; }, 3.0);
    // A stack on the middle disc of row 19 (x = 10 a), in contact up to the lifted row 20.
    const double x = 10.0 * l.a, z19 = l.rowZ(19);
    std::vector<Disc> bridged = l.discs;
    for (int k = 1; k <= 3; ++k) bridged.push_back(Disc{x, z19 + 0.99 * k, 1.0});
    EXPECT_TRUE(observe::detectCracks(bridged, l.width).empty());
    // Without the middle disc of the stack the gap is open everywhere again, narrowest over the
    // stack: from the top of the lower disc to the bottom of the upper one.
    std::vector<Disc> broken = l.discs;
    broken.push_back(Disc{x, z19 + 0.99, 1.0});
    broken.push_back(Disc{x, z19 + 2.97, 1.0});
    const auto cracks = observe::detectCracks(broken, l.width);
    ASSERT_EQ(cracks.size(), 1u);
    EXPECT_NEAR(cracks[0].opening, (2.97 - 0.5) - (0.99 + 0.5), 1e-9);
    EXPECT_EQ(cracks[0].particlesBelow, 391);
}

TEST(Cracks, TwoGapsMakeTwoCracks) {
    Lattice l = lattice(40, 20);
    l.shift([](int r, double) { return r >= 10; }, 2.0);
    l.shift([](int r, double) { return r >= 30; }, 3.0);
    const auto cracks = observe::detectCracks(l.discs, l.width);
    ASSERT_EQ(cracks.size(), 2u);
    EXPECT_EQ(cracks[0].particlesBelow, 195);
    EXPECT_EQ(cracks[1].particlesBelow, 585);
    EXPECT_NEAR(cracks[0].opening, l.spacing + 1.0, 1e-9);
    EXPECT_NEAR(cracks[1].opening, l.spacing + 2.0, 1e-9);
    EXPECT_NEAR(cracks[0].zLow, l.rowZ(9) + 0.5, 1e-9);
    EXPECT_NEAR(cracks[1].zHigh, l.rowZ(30) + 5.0 - 0.5, 1e-9);
}

TEST(Cracks, DisorderedPackingHasNoneUntilLifted) {
    // Every centre moved by up to 0.3 d in x and z (a deterministic scramble, not a packing the
    // engine would accept: only the geometry matters here).
    for (unsigned seed = 1; seed <= 20; ++seed) {
        Lattice l = lattice(40, 20);
        unsigned state = seed;
        auto jitter = [&state] {
            state = state * 1664525u + 1013904223u;  // Numerical Recipes' LCG
            return 0.3 * (2.0 * (state >> 8) / 16777216.0 - 1.0);
        };
        for (Disc& disc : l.discs) disc.x += jitter(), disc.z += jitter();
        EXPECT_TRUE(observe::detectCracks(l.discs, l.width).empty()) << seed;
        l.shift([](int r, double) { return r >= 20; }, 2.0);
        const auto cracks = observe::detectCracks(l.discs, l.width);
        ASSERT_EQ(cracks.size(), 1u) << seed;
        EXPECT_EQ(cracks[0].particlesBelow, 390) << seed;
    }
}

TEST(Cracks, NarrowGapIsSeenFromAboutHalfADiameter) {
    // The lattice's rows interlock by d - spacing = 0.125 d: a lift of delta leaves a free path
    // of delta - 0.125 d. With h = d the emptiest window drops below 0.3 between 0.475 and 0.575 d.
    for (const double lift : {0.6, 0.7}) {
        Lattice l = lattice(40, 20);
        l.shift([](int r, double) { return r >= 20; }, lift);
        EXPECT_EQ(observe::detectCracks(l.discs, l.width).size(), lift > 0.65 ? 1u : 0u) << lift;
    }
}

TEST(Cracks, NoCrackWithoutDenseMaterialAbove) {
    // Two loose rows far above the pile (the fluidised top): a gap, but nothing dense above it.
    Lattice l = lattice(20, 20);
    for (int k = 0; k < 5; ++k) l.discs.push_back(Disc{2.0 + 4.0 * k, l.rowZ(19) + 5.0, 1.0});
    EXPECT_TRUE(observe::detectCracks(l.discs, l.width).empty());
}

// ---------------------------------------------------------------------------------------------
// Tracking
// ---------------------------------------------------------------------------------------------

namespace {

/// The 20 x 40 lattice in SI units falling freely, everything by g t^2 / 2, with a crack A above
/// row 19 opening from 1.5 d at t = 10 ms to 4.5 d at 60 ms, where it closes; a crack B above
/// row 29 (2 d) from 30 ms on; and A opening again (2 d) from 70 ms on.
struct FallingPile {
    static constexpr double d = 1e-3, g = 9.81;
    Lattice base = lattice(40, 20, d);
    static double liftA(int ms) {
        if (ms >= 10 && ms < 60) return 1.5 * d + (ms - 10) * 0.06 * d;
        if (ms >= 70) return 2.0 * d;
        return 0.0;
    }
    static double liftB(int ms) { return ms >= 30 ? 2.0 * d : 0.0; }
    static double fall(int ms) {
        const double t = ms * 1e-3;
        return 0.5 * g * t * t;
    }
    std::vector<Disc> at(int ms) const {
        Lattice l = base;
        l.shift([](int r, double) { return r >= 20; }, liftA(ms));
        l.shift([](int r, double) { return r >= 30; }, liftB(ms));
        l.shift([](int, double) { return true; }, -fall(ms));
        return l.discs;
    }
};

}  // namespace

TEST(CrackTracker, FollowsACrackThatFallsAndOpensUntilItCloses) {
    const FallingPile pile;
    const double d = FallingPile::d;
    observe::CrackTracker tracker;
    for (int ms = 0; ms <= 80; ++ms) {
        const std::vector<Disc> discs = pile.at(ms);
        const auto cracks = observe::detectCracks(discs, pile.base.width);
        const std::vector<int> ids = tracker.update(ms * 1e-3, cracks);
        ASSERT_EQ(ids.size(), cracks.size());
        for (std::size_t i = 0; i < cracks.size(); ++i) {
            // Identity by the particles below, whatever the height.
            if (cracks[i].particlesBelow == 390)
                EXPECT_EQ(ids[i], ms < 60 ? 0 : 2) << ms;
            else if (cracks[i].particlesBelow == 585)
                EXPECT_EQ(ids[i], 1) << ms;
            else
                ADD_FAILURE() << "unexpected crack at " << ms << " ms";
        }
    }
    const auto& tracked = tracker.cracks();
    ASSERT_EQ(tracked.size(), 3u);

    const observe::TrackedCrack& a = tracked[0];
    EXPECT_DOUBLE_EQ(a.birth, 10e-3);
    ASSERT_TRUE(a.death.has_value());
    EXPECT_DOUBLE_EQ(*a.death, 60e-3);  // the first frame it was closed in
    EXPECT_DOUBLE_EQ(a.lastSeen, 59e-3);
    EXPECT_NEAR(a.lifetime(), 50e-3, 1e-15);
    EXPECT_EQ(a.particlesBelow, 390);
    ASSERT_EQ(a.history.size(), 50u);
    // The crack falls with the pile and opens: height and opening from the geometry.
    const Lattice& l = pile.base;
    for (const observe::CrackSample& s : a.history) {
        const int ms = static_cast<int>(std::lround(s.time * 1e3));
        const double low = l.rowZ(19) + 0.5 * d - FallingPile::fall(ms);
        const double high = l.rowZ(20) + FallingPile::liftA(ms) - 0.5 * d - FallingPile::fall(ms);
        EXPECT_NEAR(s.crack.height, 0.5 * (low + high), 1e-12) << ms;
        EXPECT_NEAR(s.crack.opening, high - low, 1e-12) << ms;
    }
    EXPECT_LT(a.history.back().crack.height, a.history.front().crack.height - 10.0 * d);
    EXPECT_NEAR(a.maxOpening, l.spacing - d + FallingPile::liftA(59), 1e-12);

    const observe::TrackedCrack& b = tracked[1];
    EXPECT_DOUBLE_EQ(b.birth, 30e-3);
    EXPECT_TRUE(b.open());
    EXPECT_EQ(b.history.size(), 51u);
    EXPECT_NEAR(b.lifetime(), 50e-3, 1e-15);

    // A crack where A was, after A closed, is a new one.
    EXPECT_DOUBLE_EQ(tracked[2].birth, 70e-3);
    EXPECT_EQ(tracked[2].particlesBelow, 390);

    std::ostringstream csv, summary;
    tracker.writeCsv(csv);
    tracker.writeSummary(summary);
    const auto rows = lines(csv.str());
    ASSERT_EQ(rows.size(), 1u + 50u + 51u + 11u);
    EXPECT_EQ(rows[0], "time,id,z_low,z_high,opening,particles_below");
    const auto first = fields(rows[1]);
    ASSERT_EQ(first.size(), 6u);
    EXPECT_DOUBLE_EQ(std::stod(first[0]), 10e-3);
    EXPECT_EQ(first[1], "0");
    EXPECT_NEAR(std::stod(first[4]), a.history.front().crack.opening, 1e-15);
    EXPECT_EQ(first[5], "390");
    const auto table = lines(summary.str());
    ASSERT_EQ(table.size(), 4u);
    EXPECT_EQ(table[0], "id,birth,death,lifetime,max_opening,particles_below");
    const auto rowA = fields(table[1]), rowB = fields(table[2]);
    ASSERT_EQ(rowA.size(), 6u);
    ASSERT_EQ(rowB.size(), 6u);
    EXPECT_DOUBLE_EQ(std::stod(rowA[2]), 60e-3);
    EXPECT_NEAR(std::stod(rowA[3]), 50e-3, 1e-15);
    EXPECT_EQ(rowA[5], "390");
    EXPECT_EQ(rowB[2], "");  // still open
    EXPECT_EQ(rowB[5], "585");
}

TEST(CrackTracker, RowsWrittenAsTheyComeEqualTheCsvOfTheWholeHistory) {
    // Without the history each frame's rows are written after its update and only the last
    // frame of a crack is kept; the file and the summary are the same.
    const FallingPile pile;
    observe::CrackTracker whole;
    observe::CrackTrackerConfig config;
    config.keepHistory = false;
    observe::CrackTracker streamed(config);
    std::ostringstream rows;
    observe::CrackTracker::writeCsvHeader(rows);
    for (int ms = 0; ms <= 80; ++ms) {
        const auto cracks = observe::detectCracks(pile.at(ms), pile.base.width);
        EXPECT_EQ(whole.update(ms * 1e-3, cracks), streamed.update(ms * 1e-3, cracks)) << ms;
        streamed.writeLastFrame(rows);
    }
    std::ostringstream csv, wholeSummary, streamedSummary;
    whole.writeCsv(csv);
    EXPECT_EQ(rows.str(), csv.str());
    whole.writeSummary(wholeSummary);
    streamed.writeSummary(streamedSummary);
    EXPECT_EQ(wholeSummary.str(), streamedSummary.str());
    ASSERT_EQ(streamed.cracks().size(), 3u);
    for (const observe::TrackedCrack& c : streamed.cracks()) {
        ASSERT_EQ(c.history.size(), 1u);
        EXPECT_EQ(c.history.back().time, c.lastSeen);
    }
    std::ostringstream refused;
    EXPECT_THROW(streamed.writeCsv(refused), std::logic_error);
}

TEST(CrackTracker, MissedFramesToleratesAFlicker) {
    observe::Crack c;
    c.particlesBelow = 100;
    const std::vector<observe::Crack> one{c};
    observe::CrackTrackerConfig config;
    config.maxMissedFrames = 1;
    observe::CrackTracker tracker(config);
    tracker.update(0.0, one);
    tracker.update(1.0, {});
    c.particlesBelow = 103;  // a few particles fell across it meanwhile
    EXPECT_EQ(tracker.update(2.0, std::vector<observe::Crack>{c}), std::vector<int>{0});
    tracker.update(3.0, {});
    tracker.update(4.0, {});
    ASSERT_EQ(tracker.cracks().size(), 1u);
    EXPECT_EQ(tracker.cracks()[0].death, 3.0);
    EXPECT_THROW(tracker.update(2.0, {}), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Dynamic arches
// ---------------------------------------------------------------------------------------------

TEST(DynamicArch, BandOfManyCollisionsAcrossTheWidthIsFound) {
    const Lattice l = lattice(40, 20);
    std::vector<double> nc(l.discs.size(), 2.0);
    for (std::size_t i = 0; i < nc.size(); ++i)
        if (l.row[i] == 25 || l.row[i] == 26) nc[i] = 40.0;
    const auto arches = observe::detectDynamicArches(l.discs, nc, l.width);
    ASSERT_EQ(arches.size(), 1u);
    const observe::DynamicArch& arch = arches[0];
    EXPECT_DOUBLE_EQ(arch.meanCollisions, 40.0);
    EXPECT_NEAR(arch.pileMean, (2.0 * (780 - 39) + 40.0 * 39) / 780.0, 1e-12);
    EXPECT_EQ(arch.members.size(), 39u);  // exactly rows 25 and 26
    for (int p : arch.members) EXPECT_TRUE(l.row[p] == 25 || l.row[p] == 26) << p;
    EXPECT_NEAR(arch.height, 0.5 * (l.rowZ(25) + l.rowZ(26)), 0.25);
    EXPECT_EQ(arch.particlesBelow, l.countBelowRow(25));
    EXPECT_LT(arch.regionLow, arch.zLow);
    EXPECT_GT(arch.regionHigh, arch.zHigh);
    // The same with integer counts, as CollisionWindow gives them.
    std::vector<int> counts(nc.begin(), nc.end());
    EXPECT_EQ(observe::detectDynamicArches(l.discs, counts, l.width).size(), 1u);
}

TEST(DynamicArch, BlobAtOneWallIsNone) {
    const Lattice l = lattice(40, 20);
    std::vector<double> nc(l.discs.size(), 2.0);
    std::vector<int> blob;
    for (std::size_t i = 0; i < nc.size(); ++i)
        if ((l.row[i] == 25 || l.row[i] == 26) && l.discs[i].x > l.width - 5.0) {
            nc[i] = 200.0;
            blob.push_back(static_cast<int>(i));
        }
    EXPECT_TRUE(observe::detectDynamicArches(l.discs, nc, l.width).empty());
    // The band's mean alone would pass: it is the width criterion that rejects the blob.
    double pile = 0.0, band = 0.0;
    int inBand = 0;
    for (std::size_t i = 0; i < nc.size(); ++i) {
        pile += nc[i];
        if (l.row[i] == 25 || l.row[i] == 26) band += nc[i], ++inBand;
    }
    EXPECT_GT(band / inBand, 3.0 * pile / nc.size());
    observe::ArchCriteria anyWidth;
    anyWidth.columnWidth = l.width;  // one column: no width requirement
    EXPECT_EQ(observe::detectDynamicArches(l.discs, nc, l.width, anyWidth).size(), 1u);
}

TEST(DynamicArch, HydrostaticGradientIsNone) {
    // N_c growing linearly with depth: the deepest band is at most twice the pile mean.
    const Lattice l = lattice(40, 20);
    std::vector<double> nc(l.discs.size());
    for (std::size_t i = 0; i < nc.size(); ++i) nc[i] = 40.0 * (40 - l.row[i]) / 40.0;
    EXPECT_TRUE(observe::detectDynamicArches(l.discs, nc, l.width).empty());
    observe::ArchCriteria below2;
    below2.factor = 1.8;  // the bottom band, 1.9x the mean, would pass a factor under 2
    const auto bottom = observe::detectDynamicArches(l.discs, nc, l.width, below2);
    ASSERT_EQ(bottom.size(), 1u);
    EXPECT_EQ(bottom[0].particlesBelow, 0);
}

TEST(DynamicArch, QuietPileIsNone) {
    // A pile colliding little: a band of 2 collisions per ms in a pile of 0.3 is 6x the mean,
    // but far below the level of Fig. 1b's white arch.
    const Lattice l = lattice(40, 20);
    std::vector<double> nc(l.discs.size(), 0.0);
    for (std::size_t i = 0; i < nc.size(); ++i) {
        if (l.row[i] == 25 || l.row[i] == 26)
            nc[i] = 2.0;
        else if (i % 5 == 0)
            nc[i] = 1.0;
    }
    EXPECT_TRUE(observe::detectDynamicArches(l.discs, nc, l.width).empty());
    observe::ArchCriteria noFloor;
    noFloor.minCollisions = 0.0;
    EXPECT_EQ(observe::detectDynamicArches(l.discs, nc, l.width, noFloor).size(), 1u);
}

TEST(BurstTracker, OriginIsTheMemberWhoseCollisionsRoseFirst) {
    Lattice l = lattice(40, 20);
    const int n = static_cast<int>(l.discs.size());
    // In row 25: the rightmost disc (at the right wall, like the paper's #371), its neighbour
    // to the left, and a decoy that had an unrelated spike at t = 0.
    std::vector<int> row25;  // left to right, as the lattice is built
    for (int i = 0; i < n; ++i)
        if (l.row[i] == 25) row25.push_back(i);
    ASSERT_EQ(row25.size(), 19u);
    const int origin = row25.back(), neighbour = row25[row25.size() - 2], decoy = row25.front();
    auto field = [&](int step) {
        std::vector<double> nc(n, 2.0);
        if (step == 0) nc[decoy] = 30.0;
        if (step >= 1) nc[origin] = 30.0;
        if (step >= 2) nc[neighbour] = 30.0;
        if (step >= 3 && step <= 4)
            for (int i = 0; i < n; ++i)
                if (l.row[i] == 25 || l.row[i] == 26) nc[i] = 40.0;
        return nc;
    };
    observe::BurstTracker bursts(n);
    observe::CrackTracker cracks;
    for (int step = 0; step <= 6; ++step) {
        const double t = step;
        const auto arches = bursts.sample(t, l.discs, field(step), l.width);
        EXPECT_EQ(arches.size(), (step == 3 || step == 4) ? 1u : 0u) << step;
        // The crack opens below the arch once the burst has passed.
        std::vector<Disc> discs = l.discs;
        if (step >= 5)
            for (int i = 0; i < n; ++i)
                if (l.row[i] >= 25) discs[i].z += 2.0;
        cracks.update(t, observe::detectCracks(discs, l.width));
    }
    EXPECT_EQ(bursts.firstExceeded(decoy), 0.0);  // first ever, but not in this burst
    EXPECT_EQ(bursts.onsetAt(decoy, 3.0), 3.0);
    EXPECT_EQ(bursts.onsetAt(origin, 3.0), 1.0);
    EXPECT_EQ(bursts.onsetAt(neighbour, 4.0), 2.0);
    EXPECT_FALSE(bursts.onsetAt(decoy, 1.5).has_value());
    EXPECT_EQ(bursts.arches().size(), 2u);

    ASSERT_EQ(cracks.cracks().size(), 1u);
    const observe::TrackedCrack& crack = cracks.cracks()[0];
    EXPECT_EQ(crack.birth, 5.0);
    EXPECT_EQ(crack.particlesBelow, l.countBelowRow(25));
    const std::optional<observe::CrackOrigin> found = bursts.originOf(crack);
    ASSERT_TRUE(found.has_value());
    EXPECT_EQ(found->crack, 0);
    EXPECT_EQ(found->archTime, 3.0);  // followed back to where the arch was first seen
    EXPECT_EQ(found->particle, origin);
    EXPECT_EQ(found->onset, 1.0);
    // Without the arch's history there is nothing to name.
    observe::BurstTracker empty(n);
    EXPECT_FALSE(empty.originOf(crack).has_value());
}

TEST(BurstTracker, KeepsOnlyTheEpisodesAnArchCanAskFor) {
    // A particle that flickers above the threshold at every other sample, far from any arch,
    // leaves nothing behind: the tracker's state is as large after 2000 flickers as after 2,
    // while the episode in progress, the first onset and an arch's members stay answered.
    Lattice l = lattice(40, 20);
    const int n = static_cast<int>(l.discs.size());
    const int flicker = 5;
    const auto run = [&](int flickers) {
        observe::BurstTracker bursts(n);
        std::vector<double> nc(n, 2.0);
        int step = 0;
        for (; step < 2 * flickers; ++step) {
            nc[flicker] = step % 2 == 0 ? 30.0 : 2.0;
            bursts.sample(step, l.discs, nc, l.width);
        }
        // Then an arch in rows 25 and 26, and the flickering particle above once more.
        for (int i = 0; i < n; ++i)
            if (l.row[i] == 25 || l.row[i] == 26) nc[i] = 40.0;
        nc[flicker] = 30.0;
        EXPECT_EQ(bursts.sample(step, l.discs, nc, l.width).size(), 1u);
        std::fill(nc.begin(), nc.end(), 2.0);
        bursts.sample(step + 1, l.discs, nc, l.width);
        nc[flicker] = 30.0;
        bursts.sample(step + 2, l.discs, nc, l.width);
        return bursts;
    };
    const observe::BurstTracker few = run(1), many = run(1000);
    const auto bytes = [](const observe::BurstTracker& bursts) {
        std::ostringstream out;
        sim::StateWriter w(out);
        bursts.writeState(w);
        return out.str().size();
    };
    EXPECT_EQ(bytes(few), bytes(many));
    EXPECT_EQ(many.firstExceeded(flicker), 0.0);
    EXPECT_EQ(many.onsetAt(flicker, 2002.0), 2002.0);         // in progress
    EXPECT_FALSE(many.onsetAt(flicker, 1000.0).has_value());  // dropped: no arch asked for it
    ASSERT_EQ(many.arches().size(), 1u);
    const observe::ArchRecord& arch = many.arches()[0];
    for (int p : arch.arch.members) EXPECT_EQ(many.onsetAt(p, arch.time), 2000.0) << p;
    EXPECT_FALSE(many.onsetAt(arch.arch.members[0], 2001.0).has_value());
}

// ---------------------------------------------------------------------------------------------
// Continuous crack measures
// ---------------------------------------------------------------------------------------------

namespace {

/// Surface gap between a disc of row r and its diagonal neighbour of row r + 1 once everything
/// from row r + 1 up is lifted by dz: the narrowest link across the cut.
double liftedGap(const Lattice& l, double dz) { return std::hypot(0.5 * l.a, l.spacing + dz) - l.d; }

}  // namespace

TEST(CrackMeasures, DenseLatticeHasBottleneckDeltaAndNoClass) {
    const Lattice l = lattice(30, 20);
    const observe::CrackMeasures m = observe::measureCracks(l.discs, l.width);
    // Every neighbour link is the lattice's gap Delta d.
    EXPECT_NEAR(m.bottleneck, kGap, 1e-9);
    EXPECT_EQ(m.kind, observe::CrackClass::None);
    EXPECT_TRUE(m.bands.empty());
    // The lowest window between dense ones is dense itself: 39/40 of the lattice's phi (odd rows
    // hold 19), less the few per cent by which 1 d windows ripple.
    EXPECT_GT(m.lowestFraction, 0.8);
    EXPECT_LT(m.lowestFraction, latticeFraction() * 39.0 / 40.0);
}

TEST(CrackMeasures, LiftedUpperPartIsOpenWithTheGapOfItsNarrowestLink) {
    Lattice l = lattice(30, 20);
    const int cut = 15;
    const double dz = 0.6;
    l.shift([&](int r, double) { return r >= cut; }, dz);
    const observe::CrackMeasures m = observe::measureCracks(l.discs, l.width);
    EXPECT_NEAR(m.bottleneck, liftedGap(l, dz), 1e-9);
    EXPECT_GT(m.bottleneckHeight, l.rowZ(cut - 1));
    EXPECT_LT(m.bottleneckHeight, l.rowZ(cut) + dz);
    EXPECT_EQ(m.bottleneckBelow, l.countBelowRow(cut));
    EXPECT_EQ(m.kind, observe::CrackClass::Open);
    ASSERT_EQ(m.bands.size(), 1u);
    EXPECT_EQ(m.bands[0].kind, observe::CrackClass::Open);
    EXPECT_EQ(m.bands[0].particlesBelow, l.countBelowRow(cut));
    EXPECT_NEAR(m.bands[0].opening, m.bottleneck, 1e-12);
    // The gap's windows are below the dense threshold, and their minimum is the band's.
    EXPECT_LT(m.bands[0].minFraction, 0.7);
    EXPECT_NEAR(m.lowestFraction, m.bands[0].minFraction, 1e-12);
}

TEST(CrackMeasures, OpenGapIsTheThresholdOfTheOpenClass) {
    Lattice l = lattice(30, 20);
    l.shift([](int r, double) { return r >= 15; }, 0.4);
    const double gap = liftedGap(l, 0.4);  // 0.37 d
    observe::CrackMeasureCriteria c;
    c.openGap = gap + 1e-6;
    EXPECT_NE(observe::measureCracks(l.discs, l.width, c).kind, observe::CrackClass::Open);
    c.openGap = gap - 1e-6;
    EXPECT_EQ(observe::measureCracks(l.discs, l.width, c).kind, observe::CrackClass::Open);
}

TEST(CrackMeasures, UpperPartSmallerThanMinPartIsNoBottleneck) {
    Lattice l = lattice(30, 20);
    l.shift([](int r, double) { return r >= 28; }, 1.0);  // two rows: 39 discs
    observe::CrackMeasureCriteria c;
    c.minPart = 40;
    const observe::CrackMeasures small = observe::measureCracks(l.discs, l.width, c);
    EXPECT_NEAR(small.bottleneck, kGap, 1e-9);
    EXPECT_NE(small.kind, observe::CrackClass::Open);
    c.minPart = 39;
    const observe::CrackMeasures counted = observe::measureCracks(l.discs, l.width, c);
    EXPECT_NEAR(counted.bottleneck, liftedGap(l, 1.0), 1e-9);
    // Two rows fill 1 d windows densely, so there is dense material above the gap.
    EXPECT_EQ(counted.kind, observe::CrackClass::Open);
}

TEST(CrackMeasures, PartsBeyondTheLinkRangeReadAsTheRange) {
    Lattice l = lattice(30, 20);
    l.shift([](int r, double) { return r >= 15; }, 5.0);
    const observe::CrackMeasures m = observe::measureCracks(l.discs, l.width);
    EXPECT_EQ(m.bottleneck, observe::CrackMeasureCriteria{}.linkRange);
    EXPECT_EQ(m.bottleneckBelow, l.countBelowRow(15));
    EXPECT_EQ(m.kind, observe::CrackClass::Open);
}

namespace {

/// A 20-per-row lattice with rows [from, to) thinned to `kept` discs (every (20 / kept)-th).
/// The first disc of every row is kept, and the first discs of neighbouring rows touch, so a
/// chain at the left wall bridges the thinned band.
Lattice thinned(int rows, int from, int to, int kept) {
    const Lattice full = lattice(rows, 20);
    Lattice l = full;
    l.discs.clear();
    l.row.clear();
    std::vector<int> seen(rows, 0);
    for (std::size_t i = 0; i < full.discs.size(); ++i) {
        const int r = full.row[i];
        const int k = seen[r]++;
        const bool band = r >= from && r < to;
        if (band && !(k % (20 / kept) == 0 && k / (20 / kept) < kept)) continue;
        l.discs.push_back(full.discs[i]);
        l.row.push_back(r);
    }
    return l;
}

}  // namespace

TEST(CrackMeasures, DiluteBridgedBandIsDiffuse) {
    // Rows 10-12 keep 4 discs each: phi about 0.889 x 4 / 20 = 0.18 there; the first disc of
    // each row touches the first of the next (a chain at the left wall), so the band is bridged.
    const Lattice l = thinned(30, 10, 13, 4);
    const observe::CrackMeasures m = observe::measureCracks(l.discs, l.width);
    EXPECT_EQ(m.kind, observe::CrackClass::Diffuse);
    ASSERT_EQ(m.bands.size(), 1u);
    const observe::CrackBand& band = m.bands[0];
    EXPECT_EQ(band.kind, observe::CrackClass::Diffuse);
    EXPECT_LT(band.minFraction, 0.4);
    EXPECT_GT(band.height, l.rowZ(9));
    EXPECT_LT(band.height, l.rowZ(13));
    EXPECT_LT(m.bottleneck, 0.5);
    EXPECT_NEAR(m.lowestFraction, band.minFraction, 1e-12);
    EXPECT_NEAR(m.lowestFractionHeight, band.height, 1e-12);
}

TEST(CrackMeasures, DiffusePhiIsTheThresholdOfTheDiffuseClass) {
    const Lattice l = thinned(30, 10, 13, 10);  // phi about 0.44 in the band
    const observe::CrackMeasures m = observe::measureCracks(l.discs, l.width);
    EXPECT_EQ(m.kind, observe::CrackClass::None);
    EXPECT_GT(m.lowestFraction, 0.4);
    observe::CrackMeasureCriteria c;
    c.diffuseFraction = m.lowestFraction + 1e-6;
    EXPECT_EQ(observe::measureCracks(l.discs, l.width, c).kind, observe::CrackClass::Diffuse);
    c.diffuseFraction = m.lowestFraction - 1e-6;
    EXPECT_EQ(observe::measureCracks(l.discs, l.width, c).kind, observe::CrackClass::None);
}

TEST(CrackMeasures, DenseFractionIsRequiredOnBothSides) {
    const Lattice l = thinned(30, 10, 13, 4);
    observe::CrackMeasureCriteria c;
    c.denseFraction = 0.95;  // above the lattice's 0.889: nothing is dense
    const observe::CrackMeasures m = observe::measureCracks(l.discs, l.width, c);
    EXPECT_EQ(m.kind, observe::CrackClass::None);
    EXPECT_TRUE(std::isnan(m.lowestFraction));
    // A dilute band at the top, with no dense material above it, is none either.
    const Lattice top = thinned(30, 26, 30, 4);
    EXPECT_EQ(observe::measureCracks(top.discs, top.width).kind, observe::CrackClass::None);
}

TEST(CrackMeasures, OpenAndDiffuseBandsAreListedBottomToTop) {
    Lattice l = thinned(40, 8, 11, 4);
    l.shift([](int r, double) { return r >= 25; }, 1.0);
    const observe::CrackMeasures m = observe::measureCracks(l.discs, l.width);
    ASSERT_EQ(m.bands.size(), 2u);
    EXPECT_EQ(m.bands[0].kind, observe::CrackClass::Diffuse);
    EXPECT_EQ(m.bands[1].kind, observe::CrackClass::Open);
    EXPECT_EQ(m.kind, observe::CrackClass::Open);
    EXPECT_NEAR(m.bottleneck, liftedGap(l, 1.0), 1e-9);
}

TEST(CrackMeasures, BandsAreTrackedFromBirthToDeath) {
    observe::CrackTrackerConfig config;
    observe::CrackTracker tracker(config);
    for (int frame = 0; frame < 6; ++frame) {
        Lattice l = lattice(30, 20);
        const double dz = frame < 4 ? 0.3 * frame : 0.0;  // opens, then closes at frame 4
        l.shift([](int r, double) { return r >= 15; }, dz);
        std::vector<observe::Crack> open;
        for (const observe::CrackBand& b : observe::measureCracks(l.discs, l.width).bands)
            if (b.kind == observe::CrackClass::Open) open.push_back(observe::crackOfBand(b, l.d));
        tracker.update(0.001 * frame, open);
    }
    ASSERT_EQ(tracker.cracks().size(), 1u);
    const observe::TrackedCrack& crack = tracker.cracks()[0];
    EXPECT_DOUBLE_EQ(crack.birth, 0.002);  // 0.6 d lift: gap 0.54 d
    ASSERT_TRUE(crack.death.has_value());
    EXPECT_DOUBLE_EQ(*crack.death, 0.004);
    EXPECT_NEAR(crack.maxOpening, liftedGap(lattice(30, 20), 0.9), 1e-9);
}

TEST(CrackMeasures, BadCriteriaAreRefused) {
    const Lattice l = lattice(4, 20);
    observe::CrackMeasureCriteria c;
    c.openGap = 0.0;
    EXPECT_THROW(observe::measureCracks(l.discs, l.width, c), std::invalid_argument);
    c = {};
    c.diffuseFraction = 0.8;  // above denseFraction
    EXPECT_THROW(observe::measureCracks(l.discs, l.width, c), std::invalid_argument);
    EXPECT_THROW(observe::measureCracks(l.discs, 0.0), std::invalid_argument);
    EXPECT_STREQ(observe::crackClassName(observe::CrackClass::Diffuse), "diffuse");
}
