#include "app/run/InitialStateCheck.hpp"

#include "scene/Limits.hpp"
#include "scene/SceneParser.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

namespace grainreel::app {

using scene::WallSide;

namespace {

// A start file with every row wrong would otherwise print a million lines.
constexpr std::size_t kMaxListed = 20;

std::string number(double x) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.9g", x);
    return buffer;
}

bool hasWall(const scene::SceneSpec& spec, WallSide side) {
    return std::find(spec.container.walls.begin(), spec.container.walls.end(), side) != spec.container.walls.end();
}

/// Collects the problems, each named by where the particle came from.
class Problems {
public:
    Problems(const scene::SceneSpec& spec, const InitialState& state) : m_spec(spec), m_state(state) {}

    /// "FILE:LINE: particle #k" for a start-file row, "SCENE: particle #k" for a lattice one.
    std::string where(int k) const {
        if (!m_state.lines.empty()) return m_spec.start->file + ":" + std::to_string(m_state.lines[k]);
        return m_spec.sourcePath;
    }
    void add(int k, const std::string& text) { add(where(k) + ": particle #" + std::to_string(k + 1) + " " + text); }
    void add(std::string line) {
        if (m_lines.size() < kMaxListed)
            m_lines.push_back(std::move(line));
        else
            ++m_unlisted;
    }
    bool full() const { return m_lines.size() >= kMaxListed; }
    void throwIfAny() {
        if (m_lines.empty()) return;
        if (m_unlisted > 0) m_lines.push_back("... and " + std::to_string(m_unlisted) + " more problems");
        throw scene::SceneError(m_lines);
    }

private:
    const scene::SceneSpec& m_spec;
    const InitialState& m_state;
    std::vector<std::string> m_lines;
    std::size_t m_unlisted = 0;
};

/// One axis of a level's overlap grid: cells of at least `cell`, wrapped when periodic.
struct GridAxis {
    bool periodic = false;
    double period = 0.0;
    double cell = 1.0;
    std::int64_t count = 0;  ///< cells along a periodic axis

    /// Cells of at least `side` (m) along this axis; a periodic axis gets a whole number of them.
    GridAxis(bool isPeriodic, double axisPeriod, double side) : periodic(isPeriodic), period(axisPeriod), cell(side) {
        if (periodic) {
            count = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor(period / side)));
            cell = period / static_cast<double>(count);
        }
    }
    std::int64_t coordinate(double x) const { return wrap(static_cast<std::int64_t>(std::floor(x / cell))); }
    std::int64_t wrap(std::int64_t c) const { return periodic ? ((c % count) + count) % count : c; }
    double separation(double dx) const { return periodic ? dx - period * std::round(dx / period) : dx; }
    /// The cells within `reach` of x, each once (a periodic axis shorter than the range: all).
    template <class Visit>
    bool forEachNear(double x, double reach, Visit&& visit) const {
        const auto lo = static_cast<std::int64_t>(std::floor((x - reach) / cell));
        const auto hi = static_cast<std::int64_t>(std::floor((x + reach) / cell));
        if (periodic && hi - lo + 1 >= count) {
            for (std::int64_t c = 0; c < count; ++c)
                if (!visit(c)) return false;
            return true;
        }
        for (std::int64_t c = lo; c <= hi; ++c)
            if (!visit(wrap(c))) return false;
        return true;
    }
};

/// Levels of sizes: level l holds diameters in [2^-(l+1), 2^-l) d_max, the last one every
/// smaller diameter. 2^-20 keeps cell coordinates below 1e9 * 2^21 (~2e15, exact in a double
/// and an int64) for positions within the 1e9 largest diameters of scene/Limits.hpp.
constexpr int kLevels = 21;

/// Pairs overlapping by more than sim::kStartTolerance of the smaller diameter. Each level of
/// sizes has a hashed cell grid of its largest diameter (at least its lower bound), and a particle
/// is compared with those of its own and the larger levels in the few cells around it: a cell
/// holds O(1) particles that do not overlap, so the check is O(N * levels) whatever the spread of
/// sizes; one grid of the largest diameter would compare all the small grains in a cell with
/// each other. Below 2^-20 d_max the cells hold up to (2^-20 d_max / d)^2 particles. Coincident
/// particles are found at once; each pair is listed once, the later particle first.
void checkOverlaps(const std::vector<sim::ParticleState>& particles, const scene::ContainerSpec& box, double dmax,
                   Problems& problems) {
    const std::size_t n = particles.size();
    const int top = std::ilogb(dmax);
    std::vector<std::uint8_t> levelOf(n);
    std::vector<double> largestIn(kLevels, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
        const int level = std::clamp(top - std::ilogb(particles[i].diameter), 0, kLevels - 1);
        levelOf[i] = static_cast<std::uint8_t>(level);
        largestIn[level] = std::max(largestIn[level], particles[i].diameter);
    }
    std::vector<GridAxis> axisX, axisZ;
    for (int level = 0; level < kLevels; ++level) {
        // An empty level's grid is never looked at; d_max keeps its cells finite (2^(top - level)
        // is 0 below the smallest double).
        const double side = largestIn[level] > 0.0 ? std::max(largestIn[level], std::ldexp(1.0, top - level)) : dmax;
        axisX.emplace_back(box.periodicX, box.width, side);
        axisZ.emplace_back(box.periodicZ, box.height, side);
    }

    // One open-addressed table for all levels: (level, cell) -> the particles in it, by index.
    struct Key {
        std::int64_t cx = 0, cz = 0;
        int level = -1;  ///< -1: an empty slot
        bool operator==(const Key&) const = default;
    };
    const std::size_t capacity = std::bit_ceil(std::max<std::size_t>(2 * n, 16));
    std::vector<Key> keys(capacity);
    std::vector<std::int32_t> heads(capacity, -1), next(n, -1);
    const auto slotOf = [&](const Key& key) {
        std::uint64_t h = static_cast<std::uint64_t>(key.cx) * 0x9E3779B97F4A7C15ull;
        h ^= (static_cast<std::uint64_t>(key.cz) + 0x632BE59BD9B4E019ull + (h << 6) + (h >> 2)) * 0xBF58476D1CE4E5B9ull;
        h ^= static_cast<std::uint64_t>(key.level) * 0x94D049BB133111EBull;
        std::size_t slot = (h ^ (h >> 31)) & (capacity - 1);
        while (keys[slot].level >= 0 && !(keys[slot] == key)) slot = (slot + 1) & (capacity - 1);
        return slot;
    };
    const auto cellOf = [&](std::size_t i, int level) {
        return Key{axisX[level].coordinate(particles[i].position.x()),
                   axisZ[level].coordinate(particles[i].position.y()), level};
    };
    // Inserted last to first, so each cell lists its particles in index order.
    for (std::size_t i = n; i-- > 0;) {
        const Key key = cellOf(i, levelOf[i]);
        const std::size_t slot = slotOf(key);
        keys[slot] = key;
        next[i] = heads[slot];
        heads[slot] = static_cast<std::int32_t>(i);
    }

    const auto compare = [&](std::size_t i, std::size_t j) {
        const sim::ParticleState& p = particles[i];
        const sim::ParticleState& q = particles[j];
        const double sigma = 0.5 * (p.diameter + q.diameter);
        const double distance = std::hypot(axisX[0].separation(p.position.x() - q.position.x()),
                                           axisZ[0].separation(p.position.y() - q.position.y()));
        const double smaller = std::min(p.diameter, q.diameter);
        if (!(sigma - distance > sim::kStartTolerance * smaller)) return;
        const std::size_t later = std::max(i, j), earlier = std::min(i, j);
        problems.add(static_cast<int>(later),
                     "overlaps particle #" + std::to_string(earlier + 1) + " (" +
                         problems.where(static_cast<int>(earlier)) + ") by " + number((sigma - distance) / smaller) +
                         " of the smaller diameter: centres " + number(distance) + " m apart, contact at " +
                         number(sigma) + " m (allowed: overlaps up to " + number(sim::kStartTolerance) + ")");
    };
    for (std::size_t i = 0; i < n && !problems.full(); ++i) {
        const double x = particles[i].position.x(), z = particles[i].position.y();
        for (int level = 0; level <= levelOf[i] && !problems.full(); ++level) {
            if (largestIn[level] == 0.0) continue;
            // Centres closer than the contact distance, at most half of both diameters.
            const double reach = 0.5 * (particles[i].diameter + largestIn[level]);
            const bool own = level == levelOf[i];
            axisZ[level].forEachNear(z, reach, [&](std::int64_t cz) {
                return axisX[level].forEachNear(x, reach, [&](std::int64_t cx) {
                    const std::size_t slot = slotOf(Key{cx, cz, level});
                    for (std::int32_t j = heads[slot]; j >= 0 && !problems.full(); j = next[j]) {
                        // Pairs within a level once, from the later particle.
                        if (own && static_cast<std::size_t>(j) >= i) break;
                        compare(i, static_cast<std::size_t>(j));
                    }
                    return !problems.full();
                });
            });
        }
    }
}

/// The start's particles as a whole: the largest diameter (and whose), the span of the centres,
/// and which sides hold the pile.
struct StartShape {
    double dmax = 0.0;
    int largest = 0;
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    bool left = false, right = false, bottom = false, top = false;  ///< walls
    bool boundedX = false, boundedZ = false;                        ///< by walls or periodicity
};

/// Each particle alone: numbers and energies finite and positive where they must be.
StartShape checkNumbers(const scene::SceneSpec& spec, const InitialState& state, Problems& problems) {
    StartShape shape;
    const auto& particles = state.particles;
    for (int k = 0; k < static_cast<int>(particles.size()); ++k) {
        const sim::ParticleState& p = particles[k];
        if (!(p.diameter > 0.0) || !std::isfinite(p.diameter) || !(p.mass > 0.0) || !std::isfinite(p.mass))
            problems.add(k, "has diameter " + number(p.diameter) + " m and mass " + number(p.mass) +
                                " kg (allowed: both finite and > 0)");
        // Velocities the file does not give come from relax.mean_speed, checked below.
        if (!p.position.allFinite() || (state.velocitiesGiven && !p.velocity.allFinite()) || !std::isfinite(p.omega))
            problems.add(k, "has a number that is not finite (allowed: finite x, z, vx, vz, omega)");
        if (p.diameter > shape.dmax) shape.dmax = p.diameter, shape.largest = k;
        for (int a = 0; a < 2; ++a)
            shape.lo[a] = std::min(shape.lo[a], p.position[a]), shape.hi[a] = std::max(shape.hi[a], p.position[a]);
    }
    const auto& box = spec.container;
    shape.left = hasWall(spec, WallSide::Left), shape.right = hasWall(spec, WallSide::Right);
    shape.bottom = hasWall(spec, WallSide::Bottom), shape.top = hasWall(spec, WallSide::Top);
    shape.boundedX = box.periodicX || (shape.left && shape.right);
    shape.boundedZ = box.periodicZ || (shape.bottom && shape.top);
    return shape;
}

/// Random velocities of rms relax.mean_speed: the key is to blame for their energies, as the
/// parser blames it for a lattice start's, when the velocities overflow or even a particle of
/// the largest diameter and the default density would get m v^2 above the limit; otherwise the
/// rows' energies (checkFallAndEnergies) name the heavy rows.
void checkRandomVelocities(const scene::SceneSpec& spec, const InitialState& state, const StartShape& shape,
                           Problems& problems) {
    if (state.velocitiesGiven) return;
    const double v = spec.relax.meanSpeed, density = scene::ParticlesSpec{}.density, dmax = shape.dmax;
    const double defaultMass = density * std::numbers::pi * dmax * dmax * dmax / 6.0;
    bool finite = true;
    for (const auto& p : state.particles) finite = finite && p.velocity.allFinite();
    if (!finite || !(defaultMass * v * v <= scene::kMaxParticleEnergy))
        problems.add(spec.sourcePath + ": relax.mean_speed = " + number(v) + " m/s gives m v^2 = " +
                     number(defaultMass * v * v) + " J for a particle of the largest diameter, " + number(dmax) +
                     " m (" + problems.where(shape.largest) + ", particle #" + std::to_string(shape.largest + 1) +
                     "), and the default density " + number(density) + " kg/m^3" +
                     (spec.start ? " (the start file gives no vx, vz)" : "") + " (allowed: at most " +
                     number(scene::kMaxParticleEnergy) + " J)");
}

/// Each particle inside the box, its walls and periodic ranges, and near enough the origin for
/// the engine's int cell coordinates.
void checkPlaces(const scene::SceneSpec& spec, const InitialState& state, const StartShape& shape, Problems& problems) {
    const auto& box = spec.container;
    const double reach = scene::kMaxExtentInDiameters * shape.dmax;
    const auto& particles = state.particles;
    for (int k = 0; k < static_cast<int>(particles.size()); ++k) {
        const sim::ParticleState& p = particles[k];
        const double x = p.position.x(), z = p.position.y(), r = 0.5 * p.diameter;
        const double tol = sim::kStartTolerance * p.diameter;
        if (std::fabs(x) > reach || std::fabs(z) > reach)
            problems.add(k, "at x = " + number(x) + " m, z = " + number(z) + " m lies more than " +
                                number(scene::kMaxExtentInDiameters) + " largest diameters (" + number(reach) +
                                " m) from the origin (allowed: |x|, |z| <= " + number(reach) +
                                " m: the engine's cell coordinates are ints)");
        // The ranges are formatted only for a particle outside: 10^5 rows would spend most of the
        // check in snprintf.
        const auto xRange = [&] {
            return "[" + number(shape.left ? r : -INFINITY) + ", " + number(shape.right ? box.width - r : INFINITY) +
                   "]";
        };
        const auto zRange = [&] {
            return "[" + number(shape.bottom ? r : -INFINITY) + ", " + number(shape.top ? box.height - r : INFINITY) +
                   "]";
        };
        const auto outside = [&](const std::string& what, double centre, const std::string& range, const char* axis) {
            problems.add(k, "at " + std::string(axis) + " = " + number(centre) + " m (d = " + number(p.diameter) +
                                " m) lies " + what + " (allowed: " + axis + " in " + range + " m)");
        };
        if (shape.left && x - r < -tol) outside("beyond the left wall at x = 0", x, xRange(), "x");
        if (shape.right && x + r > box.width + tol)
            outside("beyond the right wall at container.width = " + number(box.width) + " m", x, xRange(), "x");
        if (shape.bottom && z - r < -tol) outside("below the bottom wall at z = 0", z, zRange(), "z");
        if (shape.top && z + r > box.height + tol)
            outside("above the top wall at container.height = " + number(box.height) + " m", z, zRange(), "z");
        if (box.periodicX && !(x >= 0.0 && x < box.width))
            outside("outside the periodic range", x, "[0, " + number(box.width) + ")", "x");
        if (box.periodicZ && !(z >= 0.0 && z < box.height))
            outside("outside the periodic range", z, "[0, " + number(box.height) + ")", "z");
    }
}

/// The neighbour grid (sim/CellGrid): cells of the largest diameter or engine.cell_size, over the
/// box or over twice the particles' span along an open axis.
void checkGrid(const scene::SceneSpec& spec, const StartShape& shape, Problems& problems) {
    const auto& box = spec.container;
    const double dmax = shape.dmax;
    const std::string largestAt =
        problems.where(shape.largest) + " (particle #" + std::to_string(shape.largest + 1) + ")";
    if (spec.engine.cellSize > 0.0 && spec.engine.cellSize < dmax)
        problems.add(spec.sourcePath + ": engine.cell_size = " + number(spec.engine.cellSize) +
                     " m is smaller than the largest diameter " + number(dmax) + " m at " + largestAt +
                     " (allowed: 0 or >= the largest diameter)");
    const double side = std::max(spec.engine.cellSize, dmax);
    const double ex = shape.boundedX ? box.width : 2.0 * (shape.hi[0] - shape.lo[0]);
    const double ez = shape.boundedZ ? box.height : 2.0 * (shape.hi[1] - shape.lo[1]);
    if (const double cells = scene::gridCellsFor(ex, ez, side); cells > scene::kMaxGridCells)
        problems.add(spec.sourcePath + ": the neighbour grid needs " + number(cells) + " cells of " + number(side) +
                     " m (the largest diameter, " + largestAt + ", or engine.cell_size) for " + number(ex) + " m x " +
                     number(ez) + " m (" + (shape.boundedX ? "container.width" : "twice the particles' span") + " x " +
                     (shape.boundedZ ? "container.height" : "twice the particles' span") + ") (allowed: at most " +
                     number(scene::kMaxGridCells) + " (2^26) cells)");
    const auto periodicCells = [&](bool periodic, double period, const char* key) {
        if (periodic && std::floor(period / side) < 3.0)
            problems.add(spec.sourcePath + ": " + key + " = " + number(period) + " m: the periodic axis is " +
                         number(period / side) + " cells of " + number(side) + " m (the largest diameter, " +
                         largestAt + ", or engine.cell_size) long (allowed: >= 3 cells)");
    };
    periodicCells(box.periodicX, box.width, "container.width");
    periodicCells(box.periodicZ, box.height, "container.height");
}

/// The fall over the run where nothing holds the pile, and the energies each particle reaches.
void checkFallAndEnergies(const scene::SceneSpec& spec, const InitialState& state, const StartShape& shape,
                          Problems& problems) {
    const auto& box = spec.container;
    const auto& particles = state.particles;
    const double reach = scene::kMaxExtentInDiameters * shape.dmax;
    double vmax = 0.0;
    for (const auto& p : particles) vmax = std::max(vmax, p.velocity.norm());
    const double g = std::hypot(spec.gravity.gx, spec.gravity.gz);
    const bool falls =
        (!box.periodicZ && (!shape.bottom || spec.run.removeBottomAt)) || (spec.gravity.gx != 0.0 && !shape.boundedX);
    const double fall = falls ? scene::fallDistance(g, std::max(vmax, spec.relax.meanSpeed), spec.run.duration) : 0.0;
    if (fall > reach)
        problems.add(spec.sourcePath + ": run.duration = " + number(spec.run.duration) +
                     " s: the pile falls |g| T^2 / 2 + v T = " + number(fall) + " m (|g| = " + number(g) +
                     " m/s^2 from gravity.g, v = " + number(std::max(vmax, spec.relax.meanSpeed)) +
                     " m/s, the fastest particle's or relax.mean_speed), " + number(fall / shape.dmax) +
                     " largest diameters (allowed: at most " + number(scene::kMaxExtentInDiameters) +
                     " diameters: the engine's cell coordinates are ints)");
    const double pileHeight = shape.hi[1] - shape.lo[1] + shape.dmax;
    const double heightReached = (shape.boundedZ ? std::max(box.height, pileHeight) : pileHeight) + fall;
    for (int k = 0; k < static_cast<int>(particles.size()) && !problems.full(); ++k) {
        const sim::ParticleState& p = particles[k];
        const double r = 0.5 * p.diameter;
        const double kinetic = p.mass * p.velocity.squaredNorm();
        const double rotational = spec.particles.inertiaFactor * p.mass * r * r * p.omega * p.omega;
        const double potential = p.mass * g * heightReached;
        const double largestEnergy = std::max({kinetic, rotational, potential});
        if (!(largestEnergy <= scene::kMaxParticleEnergy))
            problems.add(
                k, "(m = " + number(p.mass) + " kg" +
                       (state.massesGiven ? std::string()
                                          : " from particles.density = " + number(spec.particles.density) + " kg/m^3") +
                       ", |v| = " + number(p.velocity.norm()) + " m/s, omega = " + number(p.omega) +
                       " rad/s) has energies m v^2 = " + number(kinetic) +
                       " J, q m (d/2)^2 omega^2 = " + number(rotational) + " J, m |g| h = " + number(potential) +
                       " J (|g| = " + number(g) + " m/s^2, h = " + number(heightReached) +
                       " m: the box or pile height and the fall) (allowed: at most " +
                       number(scene::kMaxParticleEnergy) + " J each)");
    }
}

/// Steady relaxation's profile bins over the box or the pile (sim/Preparation.cpp).
void checkRelaxationBins(const scene::SceneSpec& spec, const StartShape& shape, Problems& problems) {
    if (spec.relax.mode != scene::RelaxMode::Steady || !(spec.relax.binHeight > 0.0)) return;
    const double pileHeight = shape.hi[1] - shape.lo[1] + shape.dmax;
    const double extent = shape.boundedZ ? spec.container.height : pileHeight;
    if (const double bins = std::ceil(extent / spec.relax.binHeight); bins > scene::kMaxProfileBins)
        problems.add(spec.sourcePath + ": relax.bin_height = " + number(spec.relax.binHeight) + " m gives " +
                     number(bins) + " profile bins over " + number(extent) + " m (allowed: at most " +
                     number(scene::kMaxProfileBins) +
                     " bins: 0 (5 d) or >= " + number(extent / scene::kMaxProfileBins) + " m)");
}

}  // namespace

void checkInitialState(const scene::SceneSpec& spec, const InitialState& state) {
    Problems problems(spec, state);
    const StartShape shape = checkNumbers(spec, state, problems);
    problems.throwIfAny();  // the rest needs sound numbers
    checkRandomVelocities(spec, state, shape, problems);
    problems.throwIfAny();
    checkPlaces(spec, state, shape, problems);
    checkGrid(spec, shape, problems);
    checkFallAndEnergies(spec, state, shape, problems);
    checkRelaxationBins(spec, shape, problems);
    problems.throwIfAny();  // the grid below needs the extents within bounds
    checkOverlaps(state.particles, spec.container, shape.dmax, problems);
    problems.throwIfAny();
}

}  // namespace grainreel::app
