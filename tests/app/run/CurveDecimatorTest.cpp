// The plot-resolution reduction of a long curve: bounded, faithful to every bin's extremes, and
// continued exactly from a checkpoint.
#include "app/run/CurveDecimator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>

using namespace grainreel;

namespace {

double wave(int i) { return std::sin(0.37 * i) + 1e-3 * (i % 7); }

}  // namespace

TEST(CurveDecimator, KeepsEveryPointWhileThereAreFewerThanItWouldKeep) {
    app::CurveDecimator curve(0.0, 1.0, 10);
    for (int i = 0; i < 40; ++i) curve.add(i / 40.0, wave(i));
    EXPECT_FALSE(curve.reduced());
    ASSERT_EQ(curve.x().size(), 40u);
    for (int i = 0; i < 40; ++i) {
        EXPECT_EQ(curve.x()[i], i / 40.0);
        EXPECT_EQ(curve.y()[i], wave(i));
    }
}

TEST(CurveDecimator, AManyTimesLongerCurveKeepsEachBinsFirstLowestHighestAndLast) {
    const int bins = 50, count = 100000;
    app::CurveDecimator curve(0.0, 1.0, bins);
    for (int i = 0; i < count; ++i) curve.add(static_cast<double>(i) / count, wave(i));
    ASSERT_TRUE(curve.reduced());
    const std::vector<double> x = curve.x(), y = curve.y();
    ASSERT_EQ(x.size(), y.size());
    EXPECT_LE(x.size(), 4u * bins);
    EXPECT_TRUE(std::is_sorted(x.begin(), x.end()));
    // Per bin (x / bin width, as the decimator divides): the same first and last x and the same
    // y range as all the points in it.
    const double binWidth = 1.0 / bins;
    const auto binOf = [&](double xi) { return static_cast<int>(std::floor(xi / binWidth)); };
    for (int b = 0; b < bins; ++b) {
        double low = INFINITY, high = -INFINITY, first = INFINITY, last = -INFINITY;
        for (int i = 0; i < count; ++i) {
            const double xi = static_cast<double>(i) / count;
            if (binOf(xi) != b) continue;
            low = std::min(low, wave(i));
            high = std::max(high, wave(i));
            first = std::min(first, xi);
            last = std::max(last, xi);
        }
        double keptLow = INFINITY, keptHigh = -INFINITY, keptFirst = INFINITY, keptLast = -INFINITY;
        for (std::size_t k = 0; k < x.size(); ++k)
            if (binOf(x[k]) == b) {
                keptLow = std::min(keptLow, y[k]);
                keptHigh = std::max(keptHigh, y[k]);
                keptFirst = std::min(keptFirst, x[k]);
                keptLast = std::max(keptLast, x[k]);
            }
        EXPECT_EQ(keptFirst, first) << b;
        EXPECT_EQ(keptLast, last) << b;
        EXPECT_EQ(keptLow, low) << b;
        EXPECT_EQ(keptHigh, high) << b;
    }
}

TEST(CurveDecimator, ABreakInTheLineIsKept) {
    app::CurveDecimator curve(0.0, 1.0, 2);
    for (int i = 0; i < 100; ++i) curve.add(i / 100.0, i == 30 ? std::nan("") : wave(i));
    const std::vector<double> y = curve.y();
    EXPECT_EQ(std::count_if(y.begin(), y.end(), [](double v) { return std::isnan(v); }), 1);
}

TEST(CurveDecimator, ContinuesExactlyFromACheckpoint) {
    for (int cut : {10, 300, 2500}) {
        app::CurveDecimator whole(0.0, 1.0, 64), first(0.0, 1.0, 64), second(0.0, 1.0, 64);
        for (int i = 0; i < 5000; ++i) {
            if (i == cut) {
                std::stringstream bytes;
                sim::StateWriter out(bytes);
                first.writeState(out);
                sim::StateReader in(bytes);
                second.readState(in);
            }
            whole.add(i / 5000.0, wave(i));
            (i < cut ? first : second).add(i / 5000.0, wave(i));
        }
        EXPECT_EQ(whole.x(), second.x()) << cut;
        EXPECT_EQ(whole.y(), second.y()) << cut;
    }
    app::CurveDecimator other(0.0, 1.0, 4);
    std::stringstream bytes;
    sim::StateWriter out(bytes);
    out.putTag("XXXX");
    sim::StateReader in(bytes);
    EXPECT_THROW(other.readState(in), std::runtime_error);
}

TEST(CurveDecimator, RefusesAnEmptyRange) {
    EXPECT_THROW(app::CurveDecimator(1.0, 1.0, 4), std::invalid_argument);
    EXPECT_THROW(app::CurveDecimator(0.0, 1.0, 0), std::invalid_argument);
}
