#pragma once
/// What a particle's predicted event is. Body::event holds the pair partner (an internal index
/// >= 0) or a negative code for the other kinds; the codes are the engine's own, shared by its
/// source files (Engine.cpp, EngineState.cpp, EngineInvariants.cpp) and written to checkpoints.

#include <cstdint>

namespace grainreel::sim {

/// Defined in sim/Engine.hpp; declared here so that the look-ahead (sim/LookAhead.hpp), which
/// Engine.hpp includes, can read the codes.
enum class Side : int;

enum class EventKind { Pair, Wall, Crossing, None };

inline constexpr std::int32_t kNoEvent = -1;
inline constexpr std::int32_t kWallEvent = -2;    // -2 - side
inline constexpr std::int32_t kCrossEvent = -10;  // -10 - direction: 0 x-, 1 x+, 2 z-, 3 z+

constexpr std::int32_t wallCode(Side side) { return kWallEvent - static_cast<int>(side); }
constexpr std::int32_t crossingCode(int direction) { return kCrossEvent - direction; }
constexpr bool isWallCode(std::int32_t e) { return e <= kWallEvent && e > kWallEvent - 4; }
constexpr bool isCrossingCode(std::int32_t e) { return e <= kCrossEvent && e > kCrossEvent - 4; }

constexpr EventKind eventKind(std::int32_t e) {
    return e >= 0              ? EventKind::Pair
           : isCrossingCode(e) ? EventKind::Crossing
           : isWallCode(e)     ? EventKind::Wall
                               : EventKind::None;
}
/// Whether e is an event the engine makes, a partner aside (checkpoints are checked with it).
constexpr bool isEventCode(std::int32_t e) { return e == kNoEvent || isWallCode(e) || isCrossingCode(e); }
/// The wall of a wall event, the direction of a cell crossing (0 x-, 1 x+, 2 z-, 3 z+).
constexpr Side wallOf(std::int32_t e) { return static_cast<Side>(kWallEvent - e); }
constexpr int crossingDirection(std::int32_t e) { return kCrossEvent - e; }

}  // namespace grainreel::sim
