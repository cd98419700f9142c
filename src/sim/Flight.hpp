#pragma once
/// Free flight between events: parabolas under uniform gravity, and the times at which a gap
/// closes (wall contact, cell-boundary crossing) or two discs touch. Knows nothing of collisions.

#include "sim/Vec.hpp"

#include <cmath>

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
/// Discs already overlapping by round-off collide at once if approaching and never otherwise,
/// so they can neither pass through each other nor collide endlessly.
inline double pairContactTime(const Vec2& dr, const Vec2& dv, double sigma) {
    const double b = dr.dot(dv);
    if (b >= 0.0) return kInfinity;
    const double c = dr.squaredNorm() - sigma * sigma;
    if (c <= 0.0) return 0.0;
    const double disc = b * b - dv.squaredNorm() * c;
    if (disc < 0.0) return kInfinity;
    return c / (-b + std::sqrt(disc));
}

} // namespace grainreel::sim
