#pragma once
/// Limits on what a scene may ask for, shared by the parser (lattice starts, whose particles it
/// knows) and the app's start-file check (docs/scene.md, "Limits"). Each says where it comes from.

#include <cmath>
#include <cstdint>

namespace grainreel::scene {

/// Frames of one [[movie]]: 10^7 frames take hours to draw and encode at 1080p and are a movie of
/// days at 25 fps; more is a mistake in frame_interval, not a movie.
inline constexpr double kMaxFramesPerMovie = 1.0e7;
/// Samples of the time series or of one particle_series figure: ~200 bytes of CSV each, so 10^7
/// samples are 2 GB of CSV.
inline constexpr double kMaxSamples = 1.0e7;
/// Frames of one [[trajectory]]: a frame of the paper's 1562 particles is ~150 kB of extxyz, so
/// 10^6 frames are ~150 GB; more is a mistake in its interval.
inline constexpr double kMaxTrajectoryFrames = 1.0e6;
/// State dumps (run.dump_times with run.dump_interval): one file each, written when taken, so 10^4
/// dumps of the paper's 2000 particles are ~3 GB of files.
inline constexpr double kMaxDumps = 1.0e4;
/// Smallest [[figure]] height, pixels: render/PlotLayout.cpp refuses an axes box under two tick-label
/// heights, and with a title and both axis labels at the largest automatic font (20 px, widths
/// >= 920) that takes 191 px (tests/app/run/ValidationTest.cpp checks every width).
inline constexpr int kMinFigureHeight = 200;
/// Smallest [[figure]] width, pixels: render/PlotLayout.cpp refuses an axes box under two tick-label
/// heights wide, and the y tick labels' width depends on the data (80 px suffice for
/// "-1200"-like labels); 160 px leave room for labels twice that long.
inline constexpr int kMinFigureWidth = 160;
/// Cells of the engine's neighbour grid (16 bytes each at the start: 1 GB) and bins of the
/// steady relaxation's profiles.
inline constexpr double kMaxGridCells = 67108864.0;    // 2^26
inline constexpr double kMaxProfileBins = 67108864.0;  // 2^26
/// Positions, box sizes and the fall over the run, in largest diameters: the engine's cell
/// coordinates are ints (2^31 = 2.1e9), with room for the spare cells around the box.
inline constexpr double kMaxExtentInDiameters = 1.0e9;
/// Largest energy of one particle, J: m v^2, q m (d/2)^2 omega^2 and m |g| h with h the box's or
/// the pile's height and the fall over the run. Above the Earth's rotational energy (2e29 J), so
/// no granular scene comes near, and far below overflow: sums over 2^31 particles and their
/// squares stay finite, and a gravity of 1e300 m/s^2 (an event storm) is refused.
inline constexpr double kMaxParticleEnergy = 1.0e30;

/// Cells the engine's grid needs for extents ex, ez (m) with cells of side `cell` (m): each
/// axis at least three cells, plus the spare cells the engine adds around a box.
inline double gridCellsFor(double ex, double ez, double cell) {
    const auto along = [cell](double extent) { return std::fmax(3.0, std::ceil(extent / cell) + 4.0); };
    return along(ex) * along(ez);
}

/// The distance a pile falls over `duration` from speed `speed` under |g|: |g| T^2 / 2 + v T.
inline double fallDistance(double gravity, double speed, double duration) {
    return 0.5 * gravity * duration * duration + speed * duration;
}

}  // namespace grainreel::scene
