#pragma once
/// Free flight between events: parabolas under uniform gravity, and the times at which a gap
/// closes (wall contact, cell-boundary crossing) or two discs touch. Knows nothing of collisions.

#include "sim/Vec.hpp"

#include <cmath>
#include <limits>

namespace grainreel::sim {

/// Position after flying for dt from (r, v) under gravity g: r + v dt + g dt^2 / 2.
inline Vec2 flightPosition(const Vec2& r, const Vec2& v, const Vec2& g, double dt) {
    return r + dt * (v + (0.5 * dt) * g);
}

/// Velocity after flying for dt: v + g dt.
inline Vec2 flightVelocity(const Vec2& v, const Vec2& g, double dt) { return v + dt * g; }

/// Earliest dt >= 0 at which the gap f(dt) = c + b dt + a dt^2 reaches zero while closing.
/// c <= 0 means touching or overlapping (after round-off): then the contact is due at once if
/// the gap is closing (b < 0), never if it opens for good, and otherwise when it turns back.
/// Returns kInfinity when the gap never closes.
inline double gapClosingTime(double c, double b, double a) {
    if (c <= 0.0) {
        if (b < 0.0) return 0.0;
        if (a >= 0.0) return kInfinity;
        // Opening now (b >= 0) but accelerated back (a < 0): either it never reopens past zero
        // (contact at the turning point) or it closes again at the larger root.
        const double turn = -b / (2.0 * a);
        if (c + turn * (b + a * turn) <= 0.0) return turn;
    } else if (a == 0.0) {
        return b < 0.0 ? c / -b : kInfinity;
    }
    const double disc = b * b - 4.0 * a * c;
    if (disc < 0.0) return kInfinity;
    // Numerically stable roots q/a and c/q (Numerical Recipes, section 5.6).
    const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
    const double r1 = q / a;
    const double r2 = (q != 0.0) ? c / q : r1;
    const double lo = std::min(r1, r2), hi = std::max(r1, r2);
    if (c > 0.0 && a > 0.0) return (b < 0.0) ? lo : kInfinity;  // convex: first root closes
    return std::max(hi, 0.0);                                   // concave: the later root closes
}

/// Time until two discs with relative position dr, relative velocity dv (gravity cancels in
/// relative motion) and contact distance sigma touch; kInfinity if they do not approach.
/// Discs already touching or overlapping by round-off collide at once if approaching and never
/// otherwise, so they can neither pass through each other nor collide endlessly. For touching
/// discs, an approach rate b = dr . dv no faster than -roundOff (see pairApproachRoundOff) is
/// round-off, not approach: such discs are at rest relative to each other.
inline double pairContactTime(const Vec2& dr, const Vec2& dv, double sigma, double roundOff = 0.0) {
    const double b = dr.dot(dv);
    if (b >= 0.0) return kInfinity;
    const double c = dr.squaredNorm() - sigma * sigma;
    if (c <= 0.0) return b < -roundOff ? 0.0 : kInfinity;
    const double disc = b * b - dv.squaredNorm() * c;
    if (disc < 0.0) return kInfinity;
    return c / (-b + std::sqrt(disc));
}

/// Bound on the rounding error of the approach rate b = dr . dv of two touching discs (|dr| ~
/// sigma) with velocities v1, v2 and spin speeds spin = r_1 |omega_1| + r_2 |omega_2|.
///
/// Why it is needed: a collision with epsilon = 0 leaves the normal relative velocity zero only
/// up to rounding (the velocities are rounded to ~u |v| when the impulse is added), and the
/// collision rule decides "approaching" from the contact-point velocity, whose normal part
/// differs from dr . dv / |dr| by the rounding of the spin term (analytically perpendicular to
/// n). Without a tolerance, a pair left with b = -1e-16 is predicted to collide again at once,
/// the rule finds nothing to resolve (or an impulse smaller than an ulp of the velocities), and
/// the engine repeats the same zero-impulse collision at the same instant until stall detection
/// reports an inelastic collapse that is not there. Both discrepancies are a few u sigma (|v_1|
/// + |v_2| + spin), u = 1.1e-16; the factor 8 epsilon = 16 u leaves a margin. A pair drifting
/// into overlap that slowly gains an overlap of ~16 u per diameter travelled.
inline double pairApproachRoundOff(const Vec2& v1, const Vec2& v2, double spin, double sigma) {
    return 8.0 * std::numeric_limits<double>::epsilon() * sigma *
           (std::abs(v1.x()) + std::abs(v1.y()) + std::abs(v2.x()) + std::abs(v2.y()) + spin);
}

}  // namespace grainreel::sim
