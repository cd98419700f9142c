#pragma once
/// Scene files (TOML, schema in docs/scene.md) -> validated SceneSpec.

#include "scene/SceneSpec.hpp"

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace grainreel::scene {

/// One `--set key.path=value` from the command line; value is TOML (0.9, [0, -9.81], "text").
struct Override {
    std::string keyPath;
    std::string value;
};

/// Parses "key.path=value" as given to --set. Throws SceneError when there is no '='.
Override parseOverride(std::string_view text);
/// parseOverride of each.
std::vector<Override> parseOverrides(const std::vector<std::string>& texts);

/// Every problem of one file, reported at once: each line "FILE:LINE: key: problem (allowed: ...)".
class SceneError : public std::runtime_error {
public:
    explicit SceneError(std::vector<std::string> problems);
    const std::vector<std::string>& problems() const { return m_problems; }

private:
    std::vector<std::string> m_problems;
};

/// Reads, overrides, validates. Throws SceneError listing all problems.
SceneSpec parseSceneFile(const std::string& path, const std::vector<Override>& overrides = {});
/// Same, for text held in memory; sourceName appears in messages and resolves relative paths.
SceneSpec parseSceneText(std::string_view text, const std::string& sourceName,
                         const std::vector<Override>& overrides = {});

/// What would make the TOML library crash or hang on a text (too large, not UTF-8, keys or
/// nesting too deep: docs/scene.md, "Limits"), as "SOURCE:LINE:COLUMN: problem"; empty if none.
/// For other TOML files of the project (sweep files) read before toml++ sees them.
std::string tomlTextProblem(std::string_view text, const std::string& sourceName);

/// The scene with every default filled in, as TOML that parseSceneText accepts unchanged.
std::string resolvedSceneToml(const SceneSpec& spec);

}  // namespace grainreel::scene
