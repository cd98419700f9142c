/// Start files never crash, hang or throw anything unexpected: hundreds of generated bad start
/// files (wrong, missing, duplicated and unknown columns, NaN, infinities, huge and denormal
/// numbers, non-numbers, truncated rows and files, binary garbage, NUL bytes, long lines, CRLF,
/// overlapping particles, particles outside every wall and outside periodic boxes, bad ids,
/// diameters and masses), each beside a small valid scene, go through scene::parseSceneFile and
/// app::initialState, the path of `grainreel check` and `run`. Each must end in an error that
/// names the start file and line (or the scene file and key), or in a valid initial state. The
/// inputs come from a fixed random stream, so every run tries the same ones;
/// GRAINREEL_FUZZ_TRACE=1 prints each case's name before it runs, to find the one that crashed.

#include "app/run/SceneBuilder.hpp"
#include "common/TempDir.hpp"
#include "scene/SceneParser.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <typeinfo>
#include <vector>

namespace grainreel::app {
namespace {

namespace fs = std::filesystem;
using namespace std::string_literals;

/// splitmix64 (Steele, Lea & Flood 2014): a small, portable stream, the same on every platform.
class Random {
public:
    explicit Random(std::uint64_t seed) : m_state(seed) {}
    std::uint64_t next() {
        std::uint64_t z = (m_state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    /// Uniform in [0, n), n > 0 (the modulo bias is irrelevant here).
    std::size_t below(std::size_t n) { return static_cast<std::size_t>(next() % n); }

private:
    std::uint64_t m_state;
};

/// Aborts the process, naming the case, when one case runs past its deadline: a hang would
/// otherwise only end at ctest's timeout, without saying which input caused it.
class Watchdog {
public:
    explicit Watchdog(std::chrono::seconds limit) : m_limit(limit), m_thread([this] { watch(); }) {}
    ~Watchdog() {
        {
            std::lock_guard lock(m_mutex);
            m_stop = true;
        }
        m_changed.notify_all();
        m_thread.join();
    }
    void begin(const std::string& name) {
        std::lock_guard lock(m_mutex);
        m_name = name;
        m_deadline = std::chrono::steady_clock::now() + m_limit;
        m_running = true;
        m_changed.notify_all();
    }
    void end() {
        std::lock_guard lock(m_mutex);
        m_running = false;
        m_changed.notify_all();
    }

private:
    void watch() {
        std::unique_lock lock(m_mutex);
        while (!m_stop) {
            if (!m_running) {
                m_changed.wait(lock);
            } else if (m_changed.wait_until(lock, m_deadline) == std::cv_status::timeout && m_running &&
                       std::chrono::steady_clock::now() >= m_deadline) {
                std::fprintf(stderr, "start-file fuzz case %s still runs after %lld s: a hang\n", m_name.c_str(),
                             static_cast<long long>(m_limit.count()));
                std::abort();
            }
        }
    }

    std::chrono::seconds m_limit;
    std::mutex m_mutex;
    std::condition_variable m_changed;
    std::string m_name;
    std::chrono::steady_clock::time_point m_deadline;
    bool m_running = false;
    bool m_stop = false;
    std::thread m_thread;
};

/// Open box: side walls and a bottom, gravity, no relaxation.
constexpr const char* kOpenBox = R"(version = 1
name = "fuzz"
[particles]
diameter = 1.0e-3
[start]
file = "start.csv"
[container]
width = 10.0e-3
walls = ["left", "right", "bottom"]
[relax]
duration = 0.0
[run]
duration = 0.001
sample_interval = 0
)";

/// Closed box: all four walls.
constexpr const char* kClosedBox = R"(version = 1
name = "fuzz"
[particles]
diameter = 1.0e-3
[start]
file = "start.csv"
[container]
width = 10.0e-3
height = 8.0e-3
walls = ["left", "right", "bottom", "top"]
[relax]
duration = 0.0
[run]
duration = 0.001
sample_interval = 0
)";

/// Periodic along both axes, no gravity.
constexpr const char* kPeriodicBox = R"(version = 1
name = "fuzz"
[particles]
diameter = 1.0e-3
[start]
file = "start.csv"
[container]
width = 9.0e-3
height = 6.0e-3
periodic_x = true
periodic_z = true
walls = []
[gravity]
g = [0.0, 0.0]
[relax]
duration = 0.0
[run]
duration = 0.001
sample_interval = 0
)";

constexpr int kColumns = 6, kRows = 4;  // 24 particles, 1.5 d apart, in every box above
constexpr const char* kHeader = "id,x,z,vx,vz,omega,d,m";

/// One particle row's cells, in kHeader's order.
struct Row {
    std::vector<std::string> cells;
    std::string text() const {
        std::string line;
        for (std::size_t c = 0; c < cells.size(); ++c) line += (c ? "," : "") + cells[c];
        return line;
    }
};

/// A valid start file: a 6 x 4 grid of d = 1 mm at 1.5 mm from x = z = 1 mm, ids shuffled.
std::vector<Row> validRows() {
    Random random(11);
    std::vector<int> ids(kColumns * kRows);
    for (std::size_t k = 0; k < ids.size(); ++k) ids[k] = static_cast<int>(k + 1);
    for (std::size_t k = ids.size() - 1; k > 0; --k) std::swap(ids[k], ids[random.below(k + 1)]);
    std::vector<Row> rows;
    for (int j = 0; j < kRows; ++j)
        for (int i = 0; i < kColumns; ++i) {
            char x[32], z[32];
            std::snprintf(x, sizeof x, "%.4g", 1.0e-3 + 1.5e-3 * i);
            std::snprintf(z, sizeof z, "%.4g", 1.0e-3 + 1.5e-3 * j);
            rows.push_back(Row{{std::to_string(ids[rows.size()]), x, z, "0.01", "-0.02", "3.5", "1e-3", "2.04e-6"}});
        }
    return rows;
}

std::string fileOf(const std::vector<Row>& rows, const std::string& header = kHeader, const std::string& eol = "\n") {
    std::string text = header + eol;
    for (const Row& row : rows) text += row.text() + eol;
    return text;
}

std::string repeated(const std::string& part, std::size_t count, const std::string& separator = "") {
    std::string text;
    for (std::size_t i = 0; i < count; ++i) text += (i ? separator : "") + part;
    return text;
}

enum class Expect { Either, Refused, Valid };

/// Runs the cases and counts them; each failure names its case.
class StartFileFuzz : public ::testing::Test {
protected:
    /// One case: writes the scene and the start file, prepares the initial state, and checks the
    /// outcome: a valid state, or an error whose every problem is located, within a second.
    /// Returns the state when valid.
    std::vector<sim::ParticleState> expectHandled(const std::string& name, const std::string& start,
                                                  Expect expect = Expect::Refused, const char* scene = kOpenBox,
                                                  const std::vector<scene::Override>& overrides = {}) {
        static const bool trace = std::getenv("GRAINREEL_FUZZ_TRACE") != nullptr;
        if (trace) std::fprintf(stderr, "start-file fuzz case %s (%zu bytes)\n", name.c_str(), start.size());
        ++m_cases;
        if (scene != m_sceneWritten) {
            std::ofstream(m_scenePath, std::ios::binary) << scene;
            m_sceneWritten = scene;
        }
        std::ofstream(m_startPath, std::ios::binary | std::ios::trunc) << start;
        std::vector<sim::ParticleState> particles;
        bool valid = false;
        const auto begin = std::chrono::steady_clock::now();
        m_watchdog.begin(name);
        try {
            const scene::SceneSpec spec = scene::parseSceneFile(m_scenePath, overrides);
            particles = initialState(spec).particles;
            valid = true;
        } catch (const scene::SceneError& error) {
            EXPECT_FALSE(error.problems().empty()) << name << ": SceneError without problems";
            for (const std::string& problem : error.problems()) expectLocated(name, problem);
        } catch (const std::invalid_argument& error) {
            expectLocated(name, error.what());
        } catch (const std::runtime_error& error) {
            expectLocated(name, error.what());
        } catch (const std::exception& error) {
            ADD_FAILURE() << name << ": " << typeid(error).name() << ": " << error.what();
        } catch (...) {
            ADD_FAILURE() << name << ": an exception of unknown type";
        }
        m_watchdog.end();
        // A second is a hundred times the largest case here: anything near it is a hang in a loop.
        const auto elapsed = std::chrono::steady_clock::now() - begin;
        EXPECT_LT(elapsed, std::chrono::seconds(1)) << name << " took too long";
        if (elapsed > m_slowest) m_slowest = elapsed, m_slowestName = name;
        if (valid) ++m_valid;
        if (expect == Expect::Refused) {
            EXPECT_FALSE(valid) << name << ": accepted";
        } else if (expect == Expect::Valid) {
            EXPECT_TRUE(valid) << name << ": refused";
        }
        return particles;
    }

    /// A problem is located when it starts with the start file and a line ("FILE:LINE: "), the
    /// start file alone for the whole file ("FILE: no particles"), the scene file and a key
    /// ("SCENE:LINE:COL: key" or "SCENE: key = "), or a --set key. It stays short and printable
    /// ASCII, whatever bytes the file held.
    void expectLocated(const std::string& name, const std::string& problem) {
        const auto startsWithPlace = [&](const std::string& path) {
            return problem.size() > path.size() + 1 && problem.starts_with(path + ":");
        };
        bool located = false;
        if (startsWithPlace(m_startPath)) {
            const char next = problem[m_startPath.size() + 1];
            located = std::isdigit(static_cast<unsigned char>(next)) || next == ' ';
        } else if (startsWithPlace(m_scenePath)) {
            // The key: a dotted name of the schema after the place.
            const std::string rest = problem.substr(m_scenePath.size());
            located = rest.find("container.") != std::string::npos || rest.find("engine.") != std::string::npos ||
                      rest.find("relax.") != std::string::npos || rest.find("run.") != std::string::npos ||
                      rest.find("particles.") != std::string::npos || rest.find("gravity.") != std::string::npos ||
                      rest.find("start.") != std::string::npos ||
                      std::isdigit(static_cast<unsigned char>(rest.size() > 1 ? rest[1] : ' '));
        } else {
            located = problem.starts_with("--set ");
        }
        EXPECT_TRUE(located) << name << ": a problem without its place: " << problem.substr(0, 300);
        // Long enough for a full path and the allowed range; a row's cells are shortened.
        EXPECT_LE(problem.size(), 1000u) << name << ": a problem of " << problem.size() << " bytes";
        const bool printable = std::all_of(problem.begin(), problem.end(), [](char c) {
            const auto u = static_cast<unsigned char>(c);
            return u >= 0x20 && u < 0x7F;
        });
        EXPECT_TRUE(printable) << name
                               << ": a problem with bytes other than printable ASCII: " << problem.substr(0, 300);
    }

    /// Prints how many cases ran; each test must run at least `minimum`.
    void expectAtLeast(std::size_t minimum) {
        EXPECT_GE(m_cases, minimum);
        std::printf("%zu cases, %zu valid initial states, slowest %.1f ms (%s)\n", m_cases, m_valid,
                    std::chrono::duration<double, std::milli>(m_slowest).count(), m_slowestName.c_str());
    }

    test::TempDir m_dir{"grainreel-start-fuzz"};
    // Absolute and normal, as the parser resolves [start] file.
    std::string m_scenePath = fs::absolute(m_dir / "scene.toml").lexically_normal().string();
    std::string m_startPath = fs::absolute(m_dir / "start.csv").lexically_normal().string();
    const char* m_sceneWritten = nullptr;
    std::size_t m_cases = 0, m_valid = 0;
    std::chrono::steady_clock::duration m_slowest{};
    std::string m_slowestName;
    Watchdog m_watchdog{std::chrono::seconds(20)};
};

TEST_F(StartFileFuzz, TheValidFileAndItsValidMutationsGiveTheSameParticles) {
    const std::vector<Row> rows = validRows();
    const std::vector<sim::ParticleState> reference = expectHandled("valid", fileOf(rows), Expect::Valid);
    ASSERT_EQ(reference.size(), rows.size());
    const auto same = [&](const std::string& name, const std::string& text, const char* scene = kOpenBox) {
        const std::vector<sim::ParticleState> particles = expectHandled(name, text, Expect::Valid, scene);
        ASSERT_EQ(particles.size(), reference.size()) << name;
        for (std::size_t k = 0; k < particles.size(); ++k) {
            EXPECT_EQ(particles[k].position, reference[k].position) << name << ": particle #" << k + 1;
            EXPECT_EQ(particles[k].velocity, reference[k].velocity) << name << ": particle #" << k + 1;
            EXPECT_EQ(particles[k].omega, reference[k].omega) << name << ": particle #" << k + 1;
            EXPECT_EQ(particles[k].diameter, reference[k].diameter) << name << ": particle #" << k + 1;
            EXPECT_EQ(particles[k].mass, reference[k].mass) << name << ": particle #" << k + 1;
        }
    };
    // The ids put any order of the rows back.
    Random random(12);
    for (int i = 0; i < 20; ++i) {
        std::vector<Row> shuffled = rows;
        for (std::size_t k = shuffled.size() - 1; k > 0; --k) std::swap(shuffled[k], shuffled[random.below(k + 1)]);
        same("shuffled-" + std::to_string(i), fileOf(shuffled));
    }
    std::vector<Row> reversed(rows.rbegin(), rows.rend());
    same("reversed", fileOf(reversed));
    // Any order of the columns, header and cells alike.
    const std::vector<std::string> names = {"id", "x", "z", "vx", "vz", "omega", "d", "m"};
    for (int i = 0; i < 20; ++i) {
        std::vector<std::size_t> order = {0, 1, 2, 3, 4, 5, 6, 7};
        for (std::size_t k = order.size() - 1; k > 0; --k) std::swap(order[k], order[random.below(k + 1)]);
        std::string header;
        for (std::size_t c = 0; c < order.size(); ++c) header += (c ? "," : "") + names[order[c]];
        std::vector<Row> permuted = rows;
        for (std::size_t r = 0; r < rows.size(); ++r)
            for (std::size_t c = 0; c < order.size(); ++c) permuted[r].cells[c] = rows[r].cells[order[c]];
        same("columns-" + std::to_string(i), fileOf(permuted, header));
    }
    // Line ends, blanks, comments and spaces around cells.
    same("crlf", fileOf(rows, kHeader, "\r\n"));
    same("no-final-newline", fileOf(rows).substr(0, fileOf(rows).size() - 1));
    same("blank-lines", "\n\n" + fileOf(rows, kHeader, "\n\n  \n\t\n"));
    same("comments", "# a start file\n" + fileOf(rows, kHeader, "\n# between rows\n"));
    std::vector<Row> spaced = rows;
    for (Row& row : spaced)
        for (std::string& cell : row.cells) cell = " \t" + cell + "  ";
    same("spaces", fileOf(spaced, " id , x ,z,vx , vz,omega ,d\t,m"));
    same("byte-order-mark", "\xEF\xBB\xBF" + fileOf(rows));
    // The same particles in every box that holds them.
    same("closed-box", fileOf(rows), kClosedBox);
    same("periodic-box", fileOf(rows), kPeriodicBox);
    // Fewer columns: defaults fill in.
    expectHandled("only-x-z", "x,z\n0.002,0.001\n0.005,0.001\n", Expect::Valid);
    expectHandled("without-ids", "x,z,d\n0.002,0.001,1e-3\n0.005,0.001,2e-3\n", Expect::Valid);
    expectHandled("z-before-x", "z,x\n0.001,0.002\n0.001,0.005\n", Expect::Valid);
    expectHandled("one-particle", "x,z\n0.002,0.001\n", Expect::Valid);
    // Values at the edges of what is allowed.
    expectHandled("touching", "x,z\n0.002,0.001\n0.003,0.001\n", Expect::Valid);
    expectHandled("on-the-walls", "x,z\n0.0005,0.0005\n0.0095,0.0005\n", Expect::Valid);
    expectHandled("denormal-velocity", "x,z,vx,vz\n0.002,0.001,1e-310,-4.9e-324\n", Expect::Valid);
    expectHandled("negative-zero", "x,z,vx,vz,omega\n0.002,0.001,-0.0,-0,-0.0\n", Expect::Valid);
    expectHandled("periodic-wrap-touching", "x,z\n0.0004,0.003\n0.0084,0.003\n", Expect::Valid, kPeriodicBox);
    expectHandled("periodic-at-zero", "x,z\n0,0\n0.004,0.003\n", Expect::Valid, kPeriodicBox);
    expectAtLeast(60);
}

TEST_F(StartFileFuzz, BadColumns) {
    const std::vector<Row> rows = validRows();
    const std::string body = fileOf(rows).substr(std::string(kHeader).size() + 1);
    for (const char* header :
         {"x",       "z",         "id,x",    "id,z,vx,vz",     "x,z,vx",      "x,z,vz",        "x,x,z",
          "x,z,z",   "id,id,x,z", "x,z,m,m", "x,z,y",          "X,Z",         "x,z,vy",        "x,z,,",
          ",x,z",    "x;z",       "x z",     "x,z,omega,spin", "\"x\",\"z\"", "x,z,d,m,extra", "x,z\xFF",
          "x,z,\x01"}) {
        expectHandled(std::string("header-") + header, std::string(header) + "\n" + body);
    }
    expectHandled("header-with-nul", "x,z\0,d\n0.002,0.001,0.001\n"s);
    expectHandled("header-long-name", "x,z," + std::string(100000, 'q') + "\n" + body);
    expectHandled("header-many-columns", "x,z," + repeated("c", 100000, ",") + "\n" + body);
    expectHandled("header-only", std::string(kHeader) + "\n");
    expectHandled("header-only-no-newline", kHeader);
    expectHandled("header-and-blank-lines", std::string(kHeader) + "\n\n \n\r\n");
    expectHandled("empty", "");
    expectHandled("only-newlines", std::string(1000, '\n'));
    expectHandled("only-comments", "# x,z\n# 0.002,0.001\n");
    expectHandled("only-spaces", "   \t  \r\n");
    // Every row one cell short or long, and one row short or long.
    for (std::size_t c = 0; c < 8; ++c) {
        std::vector<Row> fewer = rows, more = rows;
        fewer[c].cells.pop_back();
        more[c].cells.push_back("1");
        expectHandled("row-short-" + std::to_string(c), fileOf(fewer));
        expectHandled("row-long-" + std::to_string(c), fileOf(more));
    }
    expectHandled("row-empty-cells", std::string(kHeader) + "\n,,,,,,,\n");
    expectHandled("row-one-cell", std::string(kHeader) + "\n1\n");
    expectHandled("particles-count-differs", "x,z\n0.002,0.001\n", Expect::Refused, kOpenBox,
                  {scene::Override{"particles.count", "2"}});
    expectAtLeast(50);
}

TEST_F(StartFileFuzz, BadNumbersInEveryColumn) {
    const std::vector<Row> rows = validRows();
    const std::vector<std::string> bad = {"nan",
                                          "NaN",
                                          "-nan",
                                          "inf",
                                          "-inf",
                                          "infinity",
                                          "1e999",
                                          "-1e999",
                                          "1e308",
                                          "-1e308",
                                          "1.7976931348623157e308",
                                          "1e-320",
                                          "4.9e-324",
                                          "-4.9e-324",
                                          "1e-400",
                                          "0",
                                          "-0.0",
                                          "-1",
                                          "",
                                          " ",
                                          "abc",
                                          "1.0.0",
                                          "1e",
                                          "e5",
                                          "0x10",
                                          "+1",
                                          "--1",
                                          "1 2",
                                          "1e-5x",
                                          "\xFF\xFE",
                                          std::string("1\0", 2),
                                          "\xD9\xA1",
                                          "0." + std::string(10000, '1'),
                                          std::string(10000, '9'),
                                          "9223372036854775808",
                                          "-9223372036854775809",
                                          "1/2",
                                          "\"1\"",
                                          "true",
                                          "\x1B[31m1"};
    for (std::size_t column = 0; column < 8; ++column)
        for (std::size_t v = 0; v < bad.size(); ++v) {
            std::vector<Row> changed = rows;
            changed[(column * 7 + v) % rows.size()].cells[column] = bad[v];
            // Some are fine where they land (a velocity of -0 or 1e-320, a denormal number of digits).
            expectHandled("number-" + std::to_string(column) + "-" + std::to_string(v), fileOf(changed),
                          Expect::Either);
        }
    // Known to be wrong wherever they are.
    for (std::size_t column = 1; column < 8; ++column)
        for (const char* value : {"nan", "inf", "-inf", "1e999", "abc", ""}) {
            std::vector<Row> changed = rows;
            changed[column].cells[column] = value;
            expectHandled(std::string("non-finite-") + std::to_string(column) + "-" + value, fileOf(changed));
        }
    // Energies past 1e30 J: speeds, spins and masses near the end of double.
    for (const auto& [column, value] : std::vector<std::pair<std::size_t, const char*>>{
             {3, "1e200"}, {4, "-1e200"}, {5, "1e300"}, {7, "1e300"}, {3, "1e154"}, {5, "1.7e308"}}) {
        std::vector<Row> changed = rows;
        changed[5].cells[column] = value;
        expectHandled(std::string("energy-") + std::to_string(column) + "-" + value, fileOf(changed));
    }
    expectAtLeast(8 * bad.size());
}

TEST_F(StartFileFuzz, BadIdsDiametersAndMasses) {
    const std::vector<Row> rows = validRows();
    const auto with = [&](std::size_t column, std::size_t row, const std::string& value) {
        std::vector<Row> changed = rows;
        changed[row].cells[column] = value;
        return fileOf(changed);
    };
    const std::string n = std::to_string(rows.size());
    for (const std::string& id :
         {std::string("0"), std::string("-1"), std::string("-9223372036854775808"), n + "1", std::string("25"),
          std::string("1000000000000000000"), std::string("9223372036854775807"), std::string("9223372036854775808"),
          std::string("1.5"), std::string("1e0"), std::string("2.0"), std::string("abc"), std::string(""),
          std::string("+1"), std::string("0x1"), std::string("１")})
        for (std::size_t row : {0u, 13u, 23u})
            expectHandled("id-" + id + "-row-" + std::to_string(row), with(0, row, id));
    // Duplicated ids: twice, every row the same id, and the duplicate of each row's neighbour.
    for (std::size_t row = 0; row + 1 < rows.size(); row += 3)
        expectHandled("id-duplicate-" + std::to_string(row), with(0, row, rows[row + 1].cells[0]));
    {
        std::vector<Row> same = rows;
        for (Row& row : same) row.cells[0] = "7";
        expectHandled("id-all-the-same", fileOf(same));
    }
    // The ids of a file with a row missing or one extra row.
    {
        // Without the row of id 1, the 23 rows' id 24 is out of range.
        std::vector<Row> missing, extra = rows;
        std::copy_if(rows.begin(), rows.end(), std::back_inserter(missing),
                     [](const Row& r) { return r.cells[0] != "1"; });
        expectHandled("id-row-missing", fileOf(missing));
        extra.push_back(Row{{"26", "0.0085", "0.007", "0", "0", "0", "1e-3", "2e-6"}});
        expectHandled("id-row-extra-out-of-range", fileOf(extra));
    }
    for (const char* d : {"0", "-0", "-1e-3", "1e300", "1e10", "1", "1.7976931348623157e308"})
        for (std::size_t row : {0u, 11u})
            expectHandled(std::string("d-") + d + "-row-" + std::to_string(row), with(6, row, d));
    // A denormal diameter with its mass given fits anywhere: nothing bounds the ratio of sizes.
    for (const char* d : {"1e-320", "4.9e-324"}) expectHandled(std::string("d-") + d, with(6, 3, d), Expect::Either);
    for (const char* m : {"0", "-0", "-2e-6", "-1e300"})
        for (std::size_t row : {0u, 11u})
            expectHandled(std::string("m-") + m + "-row-" + std::to_string(row), with(7, row, m));
    // Tiny masses and diameters pass the numbers but not the box or the masses they imply.
    expectHandled("d-denormal-without-m", "x,z,d\n0.002,0.001,1e-320\n");
    expectHandled("d-zero-without-m", "x,z,d\n0.002,0.001,0\n");
    expectHandled("d-huge-without-m", "x,z,d\n0.002,0.001,1e200\n");
    expectHandled("m-denormal", "x,z,m\n0.002,0.001,1e-320\n", Expect::Either);
    expectHandled("m-huge-at-rest", "x,z,m\n0.002,0.001,1e300\n");
    // A periodic box of four cells and diameters at the bottom of double: the overlap check's
    // smaller size levels would have cells of 2^-1077 m, which is 0.
    for (const char* d : {"1e-318", "4.9e-324", "1e-323"})
        expectHandled(std::string("denormal-periodic-box-") + d,
                      std::string("x,z,d,m\n0,0,1e-318,1\n2e-318,2e-318,") + d + ",1\n", Expect::Valid, kPeriodicBox,
                      {scene::Override{"container.width", "4e-318"}, scene::Override{"container.height", "4e-318"}});
    expectAtLeast(85);
}

TEST_F(StartFileFuzz, OverlapsAndParticlesOutsideTheBox) {
    const std::vector<Row> rows = validRows();
    const auto moved = [&](std::size_t row, const std::string& x, const std::string& z) {
        std::vector<Row> changed = rows;
        changed[row].cells[1] = x;
        changed[row].cells[2] = z;
        return fileOf(changed);
    };
    // Exact coincidence with every other row; then a slight overlap, past the 1e-9 tolerance.
    for (std::size_t row = 1; row < rows.size(); ++row)
        expectHandled("coincident-" + std::to_string(row), moved(row, rows[0].cells[1], rows[0].cells[2]));
    for (const char* x : {"0.0019", "0.00199", "0.0019999", "0.001999999"})
        expectHandled(std::string("overlap-") + x, moved(1, x, rows[0].cells[2]));
    expectHandled("overlap-within-tolerance", moved(1, "0.0019999999999", rows[0].cells[2]), Expect::Valid);
    expectHandled("many-coincident", "x,z\n" + repeated("0.005,0.003", 1000, "\n") + "\n");
    expectHandled("many-coincident-periodic", "x,z\n" + repeated("0.005,0.003", 1000, "\n") + "\n", Expect::Refused,
                  kPeriodicBox);
    expectHandled("big-covers-small", "x,z,d\n0.005,0.003,0.004\n0.006,0.003,0.001\n");
    expectHandled("periodic-overlap-across-x", "x,z\n0.0002,0.003\n0.0088,0.003\n", Expect::Refused, kPeriodicBox);
    expectHandled("periodic-overlap-across-z", "x,z\n0.004,0.0001\n0.004,0.0059\n", Expect::Refused, kPeriodicBox);
    // Beyond each wall, by a little and by a lot.
    for (const char* scene : {kOpenBox, kClosedBox}) {
        const std::string box = scene == kOpenBox ? "open-" : "closed-";
        for (const auto& [x, z] : std::vector<std::pair<const char*, const char*>>{{"0.0004", "0.003"},
                                                                                   {"-0.01", "0.003"},
                                                                                   {"0.0096", "0.003"},
                                                                                   {"0.02", "0.003"},
                                                                                   {"0.005", "0.0004"},
                                                                                   {"0.005", "-1"},
                                                                                   {"-1e12", "0.003"},
                                                                                   {"0.005", "1e12"},
                                                                                   {"1e300", "1e300"},
                                                                                   {"-1e300", "-1e300"}})
            expectHandled(box + "outside-" + x + "-" + z, moved(23, x, z));
    }
    for (const char* z : {"0.0076", "0.01", "1"})
        expectHandled(std::string("closed-above-") + z, moved(23, "0.005", z), Expect::Refused, kClosedBox);
    // A periodic box takes [0, L) along each axis.
    for (const auto& [x, z] : std::vector<std::pair<const char*, const char*>>{{"0.009", "0.003"},
                                                                               {"-1e-12", "0.003"},
                                                                               {"0.018", "0.003"},
                                                                               {"0.004", "0.006"},
                                                                               {"0.004", "-0.0001"},
                                                                               {"0.004", "1e20"},
                                                                               {"-1e20", "0.003"}})
        expectHandled(std::string("periodic-outside-") + x + "-" + z, moved(23, x, z), Expect::Refused, kPeriodicBox);
    // Far from the origin where nothing holds the particle (open top): 10^9 diameters at most.
    expectHandled("open-top-far-above", moved(23, "0.005", "1e7"));
    expectAtLeast(60);
}

// Diameters spread over 2^25 (past the 2^20 of the check's size levels), in the open and in the
// periodic box, spread out or crowded together: refused exactly when a pair, found by comparing
// every pair, overlaps by more than 1e-9 of the smaller diameter (Engine.hpp, kStartTolerance).
TEST_F(StartFileFuzz, MixedSizesAreRefusedExactlyWhenTwoOverlap) {
    Random random(14);
    const auto uniform = [&] { return static_cast<double>(random.next() >> 11) * 0x1.0p-53; };
    std::size_t overlapping = 0;
    for (int i = 0; i < 300; ++i) {
        const bool periodic = i % 3 == 2;
        const double width = periodic ? 9.0e-3 : 10.0e-3, height = 6.0e-3;
        const bool crowded = random.below(2) == 0;
        const std::size_t n = 2 + random.below(crowded ? 6 : 30);
        std::vector<sim::ParticleState> particles(n);
        for (std::size_t k = 0; k < n; ++k) {
            sim::ParticleState& p = particles[k];
            p.diameter =
                k == 0 ? 1.9e-3 : 1.0e-3 * std::ldexp(1.0 + 0.9 * uniform(), -static_cast<int>(random.below(26)));
            const double r = periodic ? 0.0 : 0.5 * p.diameter;
            const double x0 = crowded ? 3.0e-3 : r, x1 = crowded ? 6.0e-3 : width - r;
            const double z0 = crowded ? 1.5e-3 : r, z1 = crowded ? 4.5e-3 : height - r;
            p.position = sim::Vec2(x0 + (x1 - x0) * uniform(), z0 + (z1 - z0) * uniform());
            // Beside an earlier one, 2e-9 of the contact distance closer or farther: at the tolerance.
            if (k > 1 && random.below(4) == 0) {
                const sim::ParticleState& q = particles[random.below(k)];
                const double angle = 6.283185307179586 * uniform();
                const double gap = 0.5 * (p.diameter + q.diameter) * (1.0 + (uniform() - 0.5) * 4e-9);
                p.position = q.position + gap * sim::Vec2(std::cos(angle), std::sin(angle));
                if (periodic)
                    p.position =
                        sim::Vec2(std::fmod(p.position.x() + width, width), std::fmod(p.position.y() + height, height));
                else if (p.position.x() < r || p.position.x() > width - r || p.position.y() < r)
                    p.position = q.position + sim::Vec2(0.0, 0.5 * (p.diameter + q.diameter) * 1.01);
            }
        }
        bool overlap = false;
        for (std::size_t a = 0; a < n; ++a)
            for (std::size_t b = 0; b < a; ++b) {
                sim::Vec2 d = particles[a].position - particles[b].position;
                if (periodic)
                    d = sim::Vec2(d.x() - width * std::round(d.x() / width),
                                  d.y() - height * std::round(d.y() / height));
                const double sigma = 0.5 * (particles[a].diameter + particles[b].diameter);
                const double smaller = std::min(particles[a].diameter, particles[b].diameter);
                overlap = overlap || sigma - std::hypot(d.x(), d.y()) > 1e-9 * smaller;
            }
        overlapping += overlap;
        std::string text = "x,z,d\n";
        for (const sim::ParticleState& p : particles) {
            char row[96];
            std::snprintf(row, sizeof row, "%.17g,%.17g,%.17g\n", p.position.x(), p.position.y(), p.diameter);
            text += row;
        }
        const std::vector<sim::ParticleState> read =
            expectHandled("mixed-" + std::to_string(i), text, overlap ? Expect::Refused : Expect::Valid,
                          periodic ? kPeriodicBox : kOpenBox);
        if (!read.empty()) EXPECT_EQ(read[0].position, particles[0].position) << "mixed-" << i << " reads back";
    }
    std::printf("%zu of them with an overlap\n", overlapping);
    EXPECT_GT(overlapping, 50u);
    EXPECT_LT(overlapping, 250u);
    expectAtLeast(300);
}

TEST_F(StartFileFuzz, TruncatedGarbledAndBinaryFiles) {
    Random random(13);
    const std::string valid = fileOf(validRows());
    for (int i = 0; i < 200; ++i) {
        const std::size_t length = random.below(valid.size());
        expectHandled("truncated-at-" + std::to_string(length), valid.substr(0, length), Expect::Either);
    }
    // Byte flips, among them the bytes a CSV reader gives meaning.
    const std::string special = std::string(",\n\r\t #-+.e0") + '\0' + "\xFF\xC3\x80";
    for (int i = 0; i < 150; ++i) {
        std::string text = valid;
        const std::size_t flips = 1 + random.below(6);
        for (std::size_t f = 0; f < flips; ++f) {
            const std::size_t at = random.below(text.size());
            text[at] = random.below(2) ? special[random.below(special.size())] : static_cast<char>(random.below(256));
        }
        expectHandled("flipped-" + std::to_string(i), text, Expect::Either);
    }
    for (int i = 0; i < 60; ++i) {
        std::string bytes(1 + random.below(8192), '\0');
        for (char& c : bytes) c = static_cast<char>(random.below(256));
        expectHandled("binary-" + std::to_string(i), bytes);
        std::string csv(1 + random.below(4096), ' ');
        const std::string alphabet = "0123456789.,-e\n";
        for (char& c : csv) c = alphabet[random.below(alphabet.size())];
        expectHandled("csv-like-" + std::to_string(i), "x,z\n" + csv, Expect::Either);
    }
    expectHandled("nul-bytes", std::string(4096, '\0'));
    expectHandled("nul-in-a-row", std::string(kHeader) + "\n1,0.002,0.001,0,0,0,1e-3\0,2e-6\n\0"s);
    expectHandled("nul-after-header", "x,z\n\0\n0.002,0.001\n"s);
    expectHandled("cr-only-line-ends", fileOf(validRows(), kHeader, "\r"));
    expectHandled("long-line-of-digits", "x,z\n0.002," + std::string(1 << 20, '1') + "\n");
    expectHandled("long-line-of-commas", "x,z\n" + std::string(1 << 20, ',') + "\n");
    expectHandled("long-line-of-spaces", "x,z\n0.002," + std::string(1 << 20, ' ') + "0.001\n", Expect::Valid);
    expectHandled("long-comment", "#" + std::string(1 << 20, 'c') + "\nx,z\n0.002,0.001\n", Expect::Valid);
    expectAtLeast(470);
}

}  // namespace
}  // namespace grainreel::app
