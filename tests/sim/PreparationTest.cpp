// Initial conditions (Luding et al., section "Results").
#include "sim/Preparation.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace grainreel::sim;

namespace {

LatticeLayout paperLayout() {
    LatticeLayout l;
    l.count = 1562;
    l.row = 20;
    l.gap = 0.01;
    l.diameter = 1e-3;
    l.width = 20.2e-3;
    return l;
}

}  // namespace

TEST(Lattice, PaperNumberingPutsParticle371AtTheRightOfRow19) {
    const auto r = triangularLattice(paperLayout());
    ASSERT_EQ(r.size(), 1562u);
    const double a = 1.01e-3, rowHeight = a * std::sqrt(3.0) / 2.0;
    const auto at = [&](int number) { return r[number - 1]; };  // the paper numbers from 1
    // Rows alternate 20 and 19: #352..#371 is the 19th row (20 particles), #371 its rightmost.
    EXPECT_NEAR(at(352).y(), at(371).y(), 1e-15);
    EXPECT_NEAR(at(371).y() - at(1).y(), 18 * rowHeight, 1e-12);
    EXPECT_NEAR(at(372).y() - at(371).y(), rowHeight, 1e-12);      // #372 starts row 20
    EXPECT_NEAR(20.2e-3 - at(371).x(), 0.5e-3 + 0.005e-3, 1e-12);  // next to the right wall
    // #390, #409, #428 follow up and to the left, on a line tilted 60 degrees (Fig. 1(c)).
    const int chain[] = {371, 390, 409, 428};
    for (int k = 1; k < 4; ++k) {
        const Vec2 step = at(chain[k]) - at(chain[k - 1]);
        EXPECT_NEAR(step.x(), -0.5 * a, 1e-12);
        EXPECT_NEAR(step.y(), rowHeight, 1e-12);
    }
    EXPECT_NEAR(at(369).x(), at(371).x() - 2 * a, 1e-12);
}

TEST(Lattice, RowsAreCentredAndDoNotTouchTheWalls) {
    const auto r = triangularLattice(paperLayout());
    for (const Vec2& p : r) {
        EXPECT_GE(p.x() - 0.5e-3, 0.0);
        EXPECT_LE(p.x() + 0.5e-3, 20.2e-3);
        EXPECT_GE(p.y() - 0.5e-3, 0.0);
    }
}

TEST(Lattice, PeriodicRowsHaveEqualLengthAndAlternateOffset) {
    LatticeLayout l = paperLayout();
    l.periodicX = true;
    l.count = 80;
    l.width = 20 * 1.01e-3;
    const auto r = triangularLattice(l);
    EXPECT_NEAR(r[20].x() - r[0].x(), 0.5 * 1.01e-3, 1e-12);
    EXPECT_NEAR(r[40].x(), r[0].x(), 1e-15);
    for (const Vec2& p : r) {
        EXPECT_GE(p.x(), 0.0);
        EXPECT_LT(p.x(), l.width);
    }
}

TEST(Velocities, SeededZeroMomentumAndRequestedMeanSpeed) {
    std::vector<ParticleState> a(500), b(500);
    for (auto* v : {&a, &b})
        for (auto& p : *v) p.mass = 2.0;
    assignRandomVelocities(a, 0.05, 42, true);
    assignRandomVelocities(b, 0.05, 42, true);
    Vec2 momentum = Vec2::Zero();
    double sum = 0.0;
    for (std::size_t k = 0; k < a.size(); ++k) {
        EXPECT_EQ(a[k].velocity, b[k].velocity);  // same seed, same numbers
        momentum += a[k].mass * a[k].velocity;
        sum += a[k].velocity.squaredNorm();
    }
    EXPECT_NEAR(momentum.norm(), 0.0, 1e-14);
    EXPECT_NEAR(std::sqrt(sum / a.size()), 0.05, 1e-15);
}
