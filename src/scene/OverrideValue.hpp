#pragma once
/// The value half of an override (--set, --vary): TOML, or else a bare word standing for a string
/// (docs/scene.md, "Overrides"). Apart from SceneParser.hpp so that only its users pay for toml++.

#include <toml++/toml.h>

#include <optional>
#include <string>
#include <string_view>

namespace grainreel::scene {

/// The value as the one key "v" of a table, or std::nullopt with the reason in `problem`.
/// source names the value in toml++'s own messages.
std::optional<toml::table> parseOverrideValue(std::string_view text, std::string& problem,
                                              std::string_view source = "--set");

}  // namespace grainreel::scene
