#pragma once
/// What Body::event holds when it is not a pair partner (an internal index >= 0): the engine's
/// own codes, shared by its source files (Engine.cpp, EngineState.cpp).

#include "sim/Engine.hpp"

#include <cstdint>

namespace grainreel::sim {

inline constexpr std::int32_t kNoEvent = -1;
inline constexpr std::int32_t kWallEvent = -2;    // -2 - side
inline constexpr std::int32_t kCrossEvent = -10;  // -10 - direction: 0 x-, 1 x+, 2 z-, 3 z+

constexpr std::int32_t wallCode(Side side) { return kWallEvent - static_cast<int>(side); }
constexpr bool isWallCode(std::int32_t e) { return e <= kWallEvent && e > kWallEvent - 4; }
constexpr bool isCrossCode(std::int32_t e) { return e <= kCrossEvent && e > kCrossEvent - 4; }

} // namespace grainreel::sim
