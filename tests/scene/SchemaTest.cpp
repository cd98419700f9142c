/// The schema table (scene/Schema.hpp): one row per key, which the parser's simple keys, the
/// resolved scene and docs/scene.md's key tables all come from.

#include "scene/SceneParser.hpp"
#include "scene/Schema.hpp"

#include <gtest/gtest.h>

#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace grainreel::scene {
namespace {

TEST(Schema, EveryKeyHasOneRowFoundByItsPath) {
    std::set<std::string> paths;
    for (const SchemaKey& row : schemaKeys()) {
        if (row.isNote()) continue;
        EXPECT_TRUE(paths.insert(row.path()).second) << row.path() << " has two rows";
        EXPECT_EQ(&schemaKey(row.path()), &row);
        EXPECT_FALSE(row.meaning.empty()) << row.path();
        EXPECT_FALSE(row.defaultText.empty()) << row.path();
        EXPECT_FALSE(row.allowed.empty()) << row.path();
    }
    EXPECT_EQ(schemaKey("relax.duration").unit, "s");
    EXPECT_EQ(schemaKey("movie.fps").intHi, 240);
    EXPECT_THROW(schemaKey("relax.no_such_key"), std::logic_error);
}

TEST(Schema, DefaultsAreTheInitializersOfTheSpecs) {
    EXPECT_EQ(schemaKey("relax.duration").realDefault, RelaxSpec{}.duration);
    EXPECT_EQ(schemaKey("relax.duration").defaultText, "`0.05`");
    EXPECT_EQ(schemaKey("particles.diameter").defaultText, "`1.0e-3`");
    EXPECT_EQ(schemaKey("run.stall_rate").defaultText, "`1.0e6`");
    EXPECT_EQ(schemaKey("movie.preset").stringDefault, MovieSpec{}.preset);
    EXPECT_EQ(schemaKey("snapshots.key").boolDefault, SnapshotsSpec{}.key);
    EXPECT_EQ(schemaKey("picture.colour").stringDefault, "collisions");

    // A scene of defaults parses to the default-constructed tables.
    const SceneSpec spec = parseSceneText("version = 1\n[particles]\ncount = 10\n[lattice]\n[[movie]]\n"
                                          "[[snapshots]]\ntimes = [0.0]\n[[trajectory]]\n",
                                          "defaults.toml");
    EXPECT_EQ(spec.relax, RelaxSpec{});
    EXPECT_EQ(spec.run, RunSpec{});
    EXPECT_EQ(spec.engine, EngineSpec{});
    EXPECT_EQ(spec.particleMaterial, MaterialSpec{});
    EXPECT_EQ(spec.lattice, LatticeSpec{});
    EXPECT_EQ(spec.movies.at(0), MovieSpec{});
    EXPECT_EQ(spec.snapshots.at(0).style, PictureStyle{});
    EXPECT_EQ(spec.trajectories.at(0), TrajectorySpec{});
}

TEST(Schema, RangesAndUnitsAreThoseTheMessagesName) {
    try {
        parseSceneText("version = 1\n[particles]\ncount = 10\n[lattice]\n[relax]\nduration = -1.0\n"
                       "[[movie]]\nfps = 0\n",
                       "ranges.toml");
        FAIL() << "expected a SceneError";
    } catch (const SceneError& error) {
        ASSERT_EQ(error.problems().size(), 2u);
        EXPECT_EQ(error.problems()[0],
                  "ranges.toml:6: relax.duration: value -1 is out of range (allowed: float in [0, inf), unit s)");
        EXPECT_EQ(error.problems()[1],
                  "ranges.toml:8: movie[0].fps: value 0 is out of range (allowed: integer in [1, 240])");
    }
}

/// The keys of each table header ([relax], [[movie]]) of a resolved scene, in order.
std::vector<std::pair<std::string, std::vector<std::string>>> keysByTable(const std::string& toml) {
    std::vector<std::pair<std::string, std::vector<std::string>>> tables{{"", {}}};
    std::istringstream lines(toml);
    for (std::string line; std::getline(lines, line);) {
        if (line.starts_with("[")) {
            tables.push_back({line, {}});
        } else if (const auto equals = line.find(" = "); equals != std::string::npos && !line.starts_with("#")) {
            tables.back().second.push_back(line.substr(0, equals));
        }
    }
    return tables;
}

std::vector<std::string> schemaKeysOf(const std::string& table) {
    std::vector<std::string> keys;
    for (const SchemaKey* row : schemaTable(table)) {
        if (!row->isNote()) {
            keys.push_back(row->key);
            continue;
        }
        for (const SchemaKey* style : schemaTable("picture")) keys.push_back(style->key);
    }
    return keys;
}

TEST(Schema, ResolvedSceneWritesTheKeysOfEachTableInSchemaOrder) {
    const SceneSpec spec =
        parseSceneText("version = 1\n[particles]\ncount = 2\ndiameters = [1e-3, 1e-3]\n[lattice]\n"
                       "[run]\ndump_interval = 0.05\ncheckpoint_interval = 0.05\n"
                       "[[movie]]\nend = 0.1\n[[snapshots]]\ntimes = [0.0]\n"
                       "[[figure]]\nname = \"a\"\nkind = \"particle_series\"\nparticles = [1]\nquantities = [\"vz\"]\n"
                       "[[figure]]\nname = \"b\"\nkind = \"profile\"\ntimes = [0.0]\n"
                       "[[figure]]\nname = \"c\"\nkind = \"crack_diagram\"\n"
                       "[[trajectory]]\ntimes = [0.0]\n",
                       "order.toml");
    const auto tables = keysByTable(resolvedSceneToml(spec));
    std::vector<std::string> figureKinds{"particle_series", "profile", "crack_diagram"};
    std::size_t figure = 0;
    for (const auto& [header, keys] : tables) {
        std::string table = header.empty() ? "" : header.substr(header.find_first_not_of('['));
        table = table.substr(0, table.find(']'));
        if (table.starts_with("material.")) table = "material";
        std::vector<std::string> expected = schemaKeysOf(table);
        if (table == "figure") {
            const auto own = schemaKeysOf("figure." + figureKinds.at(figure++));
            expected.insert(expected.end(), own.begin(), own.end());
        }
        if (table == "trajectory") std::erase(expected, "interval");  // one of interval and times
        EXPECT_EQ(keys, expected) << header;
    }
    EXPECT_EQ(figure, 3u);
}

/// A page with every table's markers around stale text, and prose between them.
std::string pageWithMarkers() {
    std::string page = "# Scene files\n\nProse stays.\n";
    for (const std::string& name : schemaTableNames())
        page +=
            "\n### " + name + "\n\n<!-- schema:begin " + name + " -->\n| stale |\n<!-- schema:end -->\n\nMore prose.\n";
    return page;
}

TEST(Schema, DocTablesAreRewrittenBetweenTheirMarkersOnly) {
    const std::string page = withSchemaTables(pageWithMarkers());
    EXPECT_EQ(page.find("| stale |"), std::string::npos);
    EXPECT_TRUE(page.starts_with("# Scene files\n\nProse stays.\n"));
    EXPECT_NE(page.find("<!-- schema:begin relax -->\n" + schemaMarkdownTable("relax") + "<!-- schema:end -->\n\nMore"),
              std::string::npos);
    EXPECT_EQ(withSchemaTables(page), page);  // a second pass changes nothing
    EXPECT_NE(schemaMarkdown().find("| `duration` | float | s | `0.05` | [0, inf) |"), std::string::npos);
}

TEST(Schema, DocWithAnUnknownTableOrAnUnclosedOrMissingMarkerIsRefused) {
    const std::string page = pageWithMarkers();
    auto problemOf = [](const std::string& text) {
        try {
            withSchemaTables(text);
        } catch (const std::runtime_error& error) {
            return std::string(error.what());
        }
        return std::string("no error");
    };
    EXPECT_NE(
        problemOf(page + "<!-- schema:begin nowhere -->\n<!-- schema:end -->\n").find("no schema table \"nowhere\""),
        std::string::npos);
    EXPECT_NE(problemOf(page + "<!-- schema:begin relax -->\n").find("has no <!-- schema:end -->"), std::string::npos);
    std::string withoutRun = page;
    withoutRun.erase(withoutRun.find("<!-- schema:begin run -->"), std::string("<!-- schema:begin run -->\n").size());
    EXPECT_NE(problemOf(withoutRun).find("no schema markers for the tables run"), std::string::npos);
}

}  // namespace
}  // namespace grainreel::scene
