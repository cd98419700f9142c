#pragma once
/// 2D vector maths in the x-z plane (z up). Angular velocities are scalars about the axis normal
/// to the plane, positive = counter-clockwise as seen with x to the right and z up.

#include <Eigen/Core>

#include <limits>

namespace grainreel::sim {

using Vec2 = Eigen::Vector2d;

inline constexpr double kInfinity = std::numeric_limits<double>::infinity();

/// Scalar 2D cross product a x b (the out-of-plane component).
inline double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

/// omega x n for an out-of-plane omega: n rotated by +90 degrees, scaled by omega.
inline Vec2 perpendicular(const Vec2& n) { return Vec2(-n.y(), n.x()); }

}  // namespace grainreel::sim
