#include "app/run/SceneBuilder.hpp"

#include "app/run/InitialStateCheck.hpp"
#include "observe/Csv.hpp"
#include "scene/SceneParser.hpp"
#include "sim/Preparation.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string_view>

namespace grainreel::app {

using scene::SceneSpec;
using scene::WallSide;

namespace {

sim::Material material(const scene::MaterialSpec& m) {
    return sim::Material{m.restitution, m.friction, m.tangentialRestitution};
}

double sphereMass(double density, double diameter) {
    return density * std::numbers::pi * diameter * diameter * diameter / 6.0;
}

/// A cell or column name as a message shows it: printable ASCII as it is, any other byte as \xHH
/// (a binary file's NULs and escape codes would garble a terminal), and at most 40 bytes of it
/// (a megabyte-long cell would fill the screen).
std::string quotedText(std::string_view text) {
    constexpr std::size_t kShown = 40;
    std::string out = "'";
    for (std::size_t i = 0; i < std::min(text.size(), kShown); ++i) {
        const auto byte = static_cast<unsigned char>(text[i]);
        if (byte >= 0x20 && byte < 0x7F) {
            out += static_cast<char>(byte);
        } else {
            char hex[8];
            std::snprintf(hex, sizeof hex, "\\x%02X", byte);
            out += hex;
        }
    }
    out += "'";
    if (text.size() > kShown)
        out += " (" + std::to_string(text.size()) + " bytes, the first " + std::to_string(kShown) + " shown)";
    return out;
}

std::string number(double x) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.9g", x);
    return buffer;
}

/// Reads a start file: a header naming x,z and optionally id,vx,vz,omega,d,m (a state dump reads
/// back as it is written). With id, row "id" becomes particle id (input index id - 1), so the
/// paper's numbering carries over whatever the order of the rows. Every bad row is reported.
/// A start file (docs/scene.md, "[start]") read line by line: its header, then one particle a row.
class StartFileReader {
public:
    explicit StartFileReader(const SceneSpec& spec) : m_spec(spec), m_path(spec.start->file), m_in(m_path) {
        if (!m_in) throw std::runtime_error(m_path + ": cannot open start file");
    }

    InitialState read() {
        readHeader();
        InitialState state;
        state.velocitiesGiven = m_column.count("vx") > 0;
        state.massesGiven = m_column.count("m") > 0;
        readRows(state);
        if (m_hasId) orderById(state);
        return state;
    }

private:
    std::string at(int line) const { return m_path + ":" + std::to_string(line) + ": "; }
    [[noreturn]] void fail(int line, const std::string& what) const { throw scene::SceneError({at(line) + what}); }
    /// Each column's cell, -1 when absent: found once, not once a row.
    int cellOf(const char* name) const {
        const auto it = m_column.find(name);
        return it == m_column.end() ? -1 : it->second;
    }

    /// The first line that is neither blank nor a comment names the columns.
    void readHeader() {
        std::string line;
        bool headerFound = false;
        while (std::getline(m_in, line)) {
            if (m_lineNumber == std::numeric_limits<int>::max())
                fail(m_lineNumber, "no header in the first " + std::to_string(m_lineNumber) + " lines");
            ++m_lineNumber;
            // A byte-order mark, as spreadsheets write before a CSV file's first line.
            if (m_lineNumber == 1 && line.starts_with("\xEF\xBB\xBF")) line.erase(0, 3);
            if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
            headerFound = true;
            const auto names = observe::splitCsvRow(line);
            for (int c = 0; c < static_cast<int>(names.size()); ++c) {
                static const char* known[] = {"id", "x", "z", "vx", "vz", "omega", "d", "m"};
                if (std::find_if(std::begin(known), std::end(known), [&](const char* k) { return names[c] == k; }) ==
                    std::end(known))
                    fail(m_lineNumber,
                         "unknown column " + quotedText(names[c]) + " (allowed: id, x, z, vx, vz, omega, d, m)");
                if (!m_column.emplace(names[c], c).second)
                    fail(m_lineNumber, "column " + quotedText(names[c]) + " given twice");
            }
            break;
        }
        if (!headerFound)
            throw scene::SceneError({m_path + ": " + (m_lineNumber == 0 ? "empty" : "only blank and comment lines") +
                                     ": no header (allowed: a first line naming columns x and z, and any of id, vx, "
                                     "vz, omega, d, m, then one row per particle)"});
        if (!m_column.count("x") || !m_column.count("z")) fail(m_lineNumber, "the header must name columns x and z");
        if (m_column.count("vx") != m_column.count("vz")) fail(m_lineNumber, "give both vx and vz, or neither");
        m_hasId = m_column.count("id") > 0;
    }

    /// One particle a row; the problems of up to 21 rows are reported together.
    void readRows(InitialState& state) {
        const int idCell = cellOf("id"), xCell = cellOf("x"), zCell = cellOf("z"), vxCell = cellOf("vx"),
                  vzCell = cellOf("vz"), omegaCell = cellOf("omega"), dCell = cellOf("d"), mCell = cellOf("m");
        std::string line;
        while (std::getline(m_in, line)) {
            // Line numbers and particle indices are ints (2^31 - 1 lines is a file of over 2 GB).
            if (m_lineNumber == std::numeric_limits<int>::max())
                fail(m_lineNumber, "more than " + std::to_string(m_lineNumber) + " lines (allowed: at most " +
                                       std::to_string(m_lineNumber) + ")");
            ++m_lineNumber;
            if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
            if (const std::size_t found = observe::countCsvCells(line); found != m_column.size()) {
                m_problems.push_back(at(m_lineNumber) + "expected " + std::to_string(m_column.size()) +
                                     " values, found " + std::to_string(found));
                continue;
            }
            const auto cells = observe::splitCsvRow(line);
            bool rowOk = true;
            const auto value = [&](const char* name, int cell, double fallback) {
                if (cell < 0) return fallback;
                const std::string& text = cells[cell];
                double v = 0.0;
                const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
                if (ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(v)) {
                    if (rowOk)
                        m_problems.push_back(at(m_lineNumber) + "column " + name + ": " + quotedText(text) +
                                             " is not a finite number");
                    rowOk = false;
                }
                return v;
            };
            std::size_t index = state.particles.size();
            if (m_hasId) {
                const std::string& text = cells[idCell];
                long long id = 0;
                const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), id);
                if (ec != std::errc() || ptr != text.data() + text.size()) {
                    m_problems.push_back(at(m_lineNumber) + "column id: " + quotedText(text) + " is not an integer");
                    continue;
                }
                m_ids.push_back(id);
                if (id >= 1) index = static_cast<std::size_t>(id - 1);
            }
            sim::ParticleState p;
            const double listed = index < m_spec.particles.diameters.size() ? m_spec.particles.diameters[index]
                                                                            : m_spec.particles.diameter;
            p.diameter = value("d", dCell, listed);
            p.position = sim::Vec2(value("x", xCell, 0.0), value("z", zCell, 0.0));
            p.velocity = sim::Vec2(value("vx", vxCell, 0.0), value("vz", vzCell, 0.0));
            p.omega = value("omega", omegaCell, 0.0);
            p.mass = value("m", mCell, sphereMass(m_spec.particles.density, p.diameter));
            if (!rowOk) continue;
            if (!(p.diameter > 0.0))
                m_problems.push_back(at(m_lineNumber) + "column d: diameter must be > 0");
            else if (!(p.mass > 0.0) || !std::isfinite(p.mass))
                m_problems.push_back(at(m_lineNumber) + "mass " + number(p.mass) + " kg " +
                                     (m_column.count("m")
                                          ? std::string("in column m")
                                          : "from particles.density = " + number(m_spec.particles.density) +
                                                " kg/m^3 and d = " + number(p.diameter) + " m") +
                                     " (allowed: finite and > 0)");
            state.particles.push_back(p);
            state.lines.push_back(m_lineNumber);
            if (m_problems.size() > 20) break;  // a file of nothing but bad rows: the first ones tell
        }
        if (!m_problems.empty()) throw scene::SceneError(m_problems);
        if (state.particles.empty()) throw scene::SceneError({m_path + ": no particles in the start file"});
        const std::size_t n = state.particles.size();
        if (m_spec.particles.count > 0 && static_cast<std::size_t>(m_spec.particles.count) != n)
            throw scene::SceneError({m_path + ": has " + std::to_string(n) +
                                     " particles but particles.count = " + std::to_string(m_spec.particles.count)});
    }

    /// ids: a permutation of 1..N; row id goes to input index id - 1.
    void orderById(InitialState& state) {
        const std::size_t n = state.particles.size();
        std::vector<int> lineOf(n, 0);
        for (std::size_t row = 0; row < n; ++row) {
            const long long id = m_ids[row];
            const int here = state.lines[row];
            if (id < 1 || id > static_cast<long long>(n)) {
                m_problems.push_back(at(here) + "column id: " + std::to_string(id) + " is out of range (allowed: 1.." +
                                     std::to_string(n) + ", one per row of the " + std::to_string(n) + " rows)");
            } else if (lineOf[id - 1] != 0) {
                m_problems.push_back(at(here) + "column id: " + std::to_string(id) + " is given twice (also at line " +
                                     std::to_string(lineOf[id - 1]) + ")");
            } else {
                lineOf[id - 1] = here;
            }
            if (m_problems.size() > 20) break;
        }
        if (!m_problems.empty()) throw scene::SceneError(m_problems);
        std::vector<sim::ParticleState> ordered(n);
        for (std::size_t row = 0; row < n; ++row) ordered[m_ids[row] - 1] = state.particles[row];
        state.particles = std::move(ordered);
        state.lines = std::move(lineOf);
    }

    const SceneSpec& m_spec;
    const std::string& m_path;
    std::ifstream m_in;
    int m_lineNumber = 0;
    std::map<std::string, int> m_column;
    bool m_hasId = false;
    std::vector<long long> m_ids;
    std::vector<std::string> m_problems;
};

InitialState readStartFile(const SceneSpec& spec) { return StartFileReader(spec).read(); }

}  // namespace

double largestDiameter(const std::vector<sim::ParticleState>& particles) {
    double d = 0.0;
    for (const auto& p : particles) d = std::max(d, p.diameter);
    return d;
}

sim::EngineConfig engineConfig(const SceneSpec& spec, double dmax) {
    sim::EngineConfig c;
    c.boundaries.width = spec.container.width;
    c.boundaries.height = spec.container.height;
    c.boundaries.periodicX = spec.container.periodicX;
    c.boundaries.periodicZ = spec.container.periodicZ;
    const scene::MaterialSpec* perWall[4] = {&spec.wallLeftMaterial, &spec.wallRightMaterial, &spec.wallBottomMaterial,
                                             &spec.wallTopMaterial};
    for (WallSide side : spec.container.walls) {
        const int s = static_cast<int>(side);  // WallSide and sim::Side share their order
        c.boundaries.walls[s].present = true;
        c.boundaries.walls[s].material = material(*perWall[s]);
    }
    c.gravity = sim::Vec2(spec.gravity.gx, spec.gravity.gz);
    c.particleMaterial = material(spec.particleMaterial);
    c.inertiaFactor = spec.particles.inertiaFactor;
    c.plateFriction = spec.container.plateFriction;
    c.cellSize = spec.engine.cellSize;
    c.resortInterval = spec.engine.resortInterval;
    c.stallRate = spec.run.stallRate;
    // The stall rate is counted per characteristic time d / v, with v the larger of the
    // thermal speed and the speed sqrt(g d) gained falling one diameter.
    const double speed = std::max(spec.relax.meanSpeed, std::sqrt(c.gravity.norm() * dmax));
    c.characteristicTime = speed > 0.0 ? dmax / speed : 0.0;
    c.tc = spec.run.tc ? *spec.run.tc : scene::kAutoTcPerCharacteristicTime * c.characteristicTime;
    return c;
}

InitialState initialState(const SceneSpec& spec) {
    InitialState state;
    if (spec.start) {
        state = readStartFile(spec);
    } else {
        const int n = spec.particles.count;
        std::vector<double> diameters(n, spec.particles.diameter);
        if (!spec.particles.diameters.empty()) diameters = spec.particles.diameters;
        if (spec.particles.diameterSpread > 0.0) {
            // d (1 - s u), u uniform in [0, 1): d stays the largest, so the lattice constant d (1 + Delta)
            // and its fit in the box are those of the monodisperse scene. A stream of its own (the
            // seed's velocities are drawn as without a spread); 53 bits make u the same on every
            // platform, unlike std::uniform_real_distribution.
            std::mt19937_64 draw(spec.seed ^ 0x9e3779b97f4a7c15ULL);
            for (double& d : diameters)
                d = spec.particles.diameter *
                    (1.0 - spec.particles.diameterSpread * static_cast<double>(draw() >> 11) * 0x1.0p-53);
        }
        sim::LatticeLayout layout;
        layout.count = n;
        layout.row = spec.lattice->row;
        layout.gap = spec.lattice->gap;
        layout.diameter = *std::max_element(diameters.begin(), diameters.end());
        layout.width = spec.container.width;
        layout.periodicX = spec.container.periodicX;
        const std::vector<sim::Vec2> centres = sim::triangularLattice(layout);
        state.particles.resize(n);
        for (int k = 0; k < n; ++k) {
            sim::ParticleState& p = state.particles[k];
            p.position = centres[k];
            p.diameter = diameters[k];
            p.mass = sphereMass(spec.particles.density, p.diameter);
        }
    }
    if (!state.velocitiesGiven) {
        const bool periodic = spec.container.periodicX || spec.container.periodicZ;
        sim::assignRandomVelocities(state.particles, spec.relax.meanSpeed, spec.seed, periodic);
    }
    checkInitialState(spec, state);
    return state;
}

}  // namespace grainreel::app
