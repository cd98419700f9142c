#pragma once
/// One plotted curve's points, (x, y) with x never decreasing, in memory bounded by the plot's
/// resolution instead of the run's length.
///
/// Every point is kept while there are at most four per bin on average (bins: equal parts of
/// [xMin, xMax], chosen narrower than a pixel column). Past that the curve keeps, per bin, its
/// first, lowest, highest and last point, in x order: the M4 reduction (Jugel et al., VLDB 2014),
/// which keeps the curve's extent in every bin and where it enters and leaves it, so that with
/// bins narrower than a pixel the line drawn through the kept points covers the pixels of the
/// line through all of them, and the data's limits (hence the plot's axes) stay the same. A
/// non-finite y, a break in the line, is kept as a point of its own.

#include "sim/BinaryState.hpp"

#include <cstdint>
#include <vector>

namespace grainreel::app {

class CurveDecimator {
public:
    /// Throws std::invalid_argument unless bins >= 1 and xMax > xMin (both finite).
    CurveDecimator(double xMin, double xMax, int bins);

    /// The next point; x must not be below the last one (a point outside [xMin, xMax] counts in
    /// the bin at that end).
    void add(double x, double y);

    /// The points to draw, in x order: all of them until the curve is reduced.
    std::vector<double> x() const;
    std::vector<double> y() const;
    /// Whether the reduction has begun (more than four points per bin were added).
    bool reduced() const { return m_reduced; }

    /// Checkpoints (sim/BinaryState.hpp): the points, into a decimator built with the same
    /// arguments. Throws std::runtime_error ("checkpoint: ...") for a stream that is not one.
    void writeState(sim::StateWriter& out) const;
    void readState(sim::StateReader& in);

private:
    struct Point {
        double x = 0.0;
        double y = 0.0;
        std::int64_t order = 0;  ///< position among the bin's points
    };
    /// The bin being filled once reduced: its M4 points so far.
    struct OpenBin {
        std::int64_t index = -1;  ///< -1: none
        std::int64_t count = 0;
        Point first, low, high, last;
    };

    std::int64_t binOf(double x) const;
    void addReduced(double x, double y);
    void close(std::vector<double>& xs, std::vector<double>& ys) const;

    double m_xMin;
    double m_binWidth;
    std::int64_t m_bins;
    bool m_reduced = false;
    std::vector<double> m_x, m_y;  ///< every point, or once reduced those of the closed bins
    OpenBin m_open;
};

}  // namespace grainreel::app
