#pragma once
/// The scene format's keys, one row each: path, type, unit, default, allowed values and meaning
/// (HOOMD's ParameterDict: one spec drives validation, defaults and docs). The parser reads its
/// simple keys (scalars with a range or a list of choices) through these rows, resolvedSceneToml
/// writes every key in their order, and `grainreel schema --markdown` writes the key tables of
/// docs/scene.md from them, between its `<!-- schema:begin TABLE -->` and `<!-- schema:end -->`
/// markers. Defaults come from the initializers of a default-constructed spec (SceneSpec.hpp);
/// rules across keys stay code in SceneParser.cpp.

#include "scene/SceneSpec.hpp"

#include <array>
#include <cassert>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <typeindex>
#include <vector>

namespace grainreel::scene {

/// The scene file's names of the enums' values, in the order of the values (see SceneSpec.hpp
/// for the particle quantities, walls and trajectory formats and fields).
inline constexpr std::array<std::string_view, 2> kRelaxModeNames{"fixed", "steady"};
inline constexpr std::array<std::string_view, 6> kColourNames{"collisions", "spin", "dv", "speed", "omega", "plain"};
inline constexpr std::array<std::string_view, 3> kFigureKindNames{"particle_series", "profile", "crack_diagram"};
inline constexpr std::array<std::string_view, 3> kProfileQuantityNames{"kinetic_energy", "pressure", "wall_pressure"};
/// x264's presets, fastest first; [render] backends.
inline constexpr std::array<std::string_view, 9> kPresetNames{"ultrafast", "superfast", "veryfast", "faster",  "fast",
                                                              "medium",    "slow",      "slower",   "veryslow"};
inline constexpr std::array<std::string_view, 3> kBackendNames{"auto", "osmesa", "egl"};

/// What the parser reads a row as. Other: arrays, mixed types and keys whose range depends on
/// other keys; the parser reads those with code of their own.
enum class KeyType { Integer, Float, Boolean, String, Other };

/// One key of the scene format (one row of docs/scene.md's tables).
struct SchemaKey {
    /// The table: "" for the top level, "relax", "material" (every [material.*]), "movie",
    /// "picture" (the picture-style keys of [[movie]] and [[snapshots]]), "figure",
    /// "figure.profile" (the keys of one kind), ...
    std::string table;
    std::string key;  ///< the key in its table; a name in *stars* is a note row of the docs, no key
    KeyType type = KeyType::Other;
    std::string typeText;  ///< the docs' type of an Other row ("array of floats")
    std::string unit;      ///< SI unit in ASCII ("kg/m^3"), as messages give it; "" for none
    /// Float rows: the allowed interval; Integer rows: [intLo, intHi].
    std::int64_t intLo = std::numeric_limits<std::int64_t>::min();
    std::int64_t intHi = std::numeric_limits<std::int64_t>::max();
    double lo = -std::numeric_limits<double>::infinity();
    double hi = std::numeric_limits<double>::infinity();
    bool loOpen = true;
    bool hiOpen = true;
    std::span<const std::string_view> choices;  ///< String rows: the allowed values, or none (any string)
    /// The default as the parser takes it (the member's initializer of a default-constructed spec).
    double realDefault = 0.0;
    std::int64_t intDefault = 0;
    bool boolDefault = false;
    std::string stringDefault;
    std::string defaultText;  ///< the docs' default: `TOML value` or a phrase (*required*)
    std::string allowed;      ///< the docs' allowed values
    std::string meaning;      ///< the docs' meaning
    /// The value in a spec of type `owner` as TOML text, nothing where it is not written (an
    /// absent optional); empty for rows whose value resolvedSceneToml writes with code of its own.
    std::function<std::optional<std::string>(const void*)> valueOf;
    std::type_index owner = typeid(void);

    /// "relax.duration", "picture.colour", "seed".
    std::string path() const { return table.empty() ? key : table + "." + key; }
    bool isNote() const { return !key.empty() && key.front() == '*'; }
    /// The docs' type: "float", "integer", "boolean", "string" or typeText.
    std::string typeName() const;

    /// The row's value in `spec` as TOML text (see valueOf); the row must be bound to Spec.
    template <class Spec>
    std::optional<std::string> valueIn(const Spec& spec) const {
        assert(valueOf && owner == std::type_index(typeid(Spec)) && "SchemaKey::valueIn: row bound to another spec");
        return valueOf(&spec);
    }
};

/// Every row, table by table in the order of docs/scene.md, keys in the order of the resolved scene.
const std::vector<SchemaKey>& schemaKeys();
/// The row of `path` ("relax.duration"); throws std::logic_error for a path with no row.
const SchemaKey& schemaKey(std::string_view path);
/// The rows of one table, in order (empty for an unknown table).
std::vector<const SchemaKey*> schemaTable(std::string_view table);
/// The tables, in order; the top level is named "top" in the docs' markers.
std::vector<std::string> schemaTableNames();

/// Every row, one line each: "path<TAB>type<TAB>unit<TAB>default<TAB>allowed<TAB>meaning".
std::string schemaText();
/// One table as docs/scene.md shows it (Markdown, with its header row).
std::string schemaMarkdownTable(std::string_view table);
/// Every table, each between its markers, separated by blank lines.
std::string schemaMarkdown();
/// `doc` with the text between each `<!-- schema:begin TABLE -->` and the next
/// `<!-- schema:end -->` replaced by schemaMarkdownTable(TABLE). Throws std::runtime_error naming
/// the line of an unknown table or an unclosed marker, or the tables the doc lacks.
std::string withSchemaTables(std::string_view doc);

}  // namespace grainreel::scene
