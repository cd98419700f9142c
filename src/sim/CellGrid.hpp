#pragma once
/// The engine's neighbour grid: cells of side >= the largest diameter, so that a particle's
/// possible partners lie in the 3x3 cells around its own (ARCHITECTURE.md, "Cell grid").
///
/// Along a periodic axis the grid tiles the period. Along an open axis cell coordinates are
/// unbounded and wrap into the grid like a hash. Each cell is a fixed-size block of ints
/// `[member 1, ..., member C, count]`, so that a neighbourhood is gathered without branching on
/// the occupancy; when a cell overflows, the blocks of all cells double. This class is the one
/// owner of that layout. The members are the engine's internal particle indices; what a
/// particle's cell is, the engine keeps in the particle's record.

#include "sim/HugePages.hpp"
#include "sim/Vec.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <span>

namespace grainreel::sim {

struct Boundaries;  // sim/Engine.hpp
class StateWriter;  // sim/BinaryState.hpp
class StateReader;

class CellGrid {
public:
    struct Axis {
        double origin = 0.0;
        double cell = 1.0;  ///< the cell side along this axis
        int count = 1;      ///< cells along this axis (>= 3)
        bool periodic = false;
        double period = 0.0;
        int coordinate(double x) const;
        int wrap(int c) const {
            int w = c % count;
            return w < 0 ? w + count : w;
        }
        /// The wrapped cell lines around wrapped line w, without a division.
        std::array<int, 3> around(int w) const { return {w == 0 ? count - 1 : w - 1, w, w == count - 1 ? 0 : w + 1}; }
    };
    /// Where a particle with cell coordinates (cellX, cellZ) is filed.
    struct Place {
        std::int32_t wrappedX, wrappedZ;  ///< the coordinates wrapped into the grid
        std::int32_t cell;                ///< the index of its block
    };
    /// 3 members: at most 3 centres of equal discs fit in a half-open cell of side d (4 only at
    /// its corners, which belong to other cells).
    static constexpr int kInitialBlock = 4;

    /// The cell side for particles of largest diameter maxDiameter spread over lo..hi (their
    /// centres' extent) when none is configured: the diameter, or, from a dilute start, about
    /// one particle per cell.
    static double automaticSide(const Boundaries& box, int count, double maxDiameter, const double lo[2],
                                const double hi[2]);
    /// Empty cells of the given side over the box; an open axis covers lo..hi (centres) with
    /// room to spare. Throws std::invalid_argument for a periodic axis of fewer than 3 cells.
    void build(const Boundaries& box, double side, bool empty, const double lo[2], const double hi[2]);

    const Axis& x() const { return m_x; }
    const Axis& z() const { return m_z; }
    int blockSize() const { return m_block; }
    std::size_t cellCount() const { return m_cells.size() / m_block; }
    /// Room a gather of 9 blocks needs: 9 (block - 1) members, plus the last block's spare slots.
    int gatherCapacity() const { return 10 * m_block; }

    /// The cell coordinates of a position, clamped into the grid along a periodic axis.
    std::array<int, 2> coordinatesOf(Vec2 r) const {
        int cx = m_x.coordinate(r.x()), cz = m_z.coordinate(r.y());
        if (m_x.periodic) cx = std::clamp(cx, 0, m_x.count - 1);
        if (m_z.periodic) cz = std::clamp(cz, 0, m_z.count - 1);
        return {cx, cz};
    }
    Place placeOf(int cx, int cz) const {
        const std::int32_t wx = m_x.wrap(cx), wz = m_z.wrap(cz);
        return {wx, wz, wx + m_x.count * wz};
    }
    /// Files particle i in a cell; returns whether the blocks grew (gatherCapacity changed).
    bool insert(int cell, std::int32_t i) {
        bool grew = false;
        std::int32_t* b = block(cell);
        if (b[m_block - 1] == m_block - 1) {
            grow();
            b = block(cell);
            grew = true;
        }
        std::int32_t& members = b[m_block - 1];
        b[members++] = i;
        return grew;
    }
    /// Takes particle i out of its cell: the cell's last member takes its place.
    void remove(int cell, std::int32_t i) {
        // The place is found by a search of the block, whose line the crossing's look-ahead
        // fetched, rather than kept in an array of its own (one more line per crossing).
        std::int32_t* b = block(cell);
        std::int32_t& members = b[m_block - 1];
        // Over the whole block, selecting: a loop over the 1-3 members mispredicts its exit.
        int place = 0;
        for (int k = 1; k < m_block - 1; ++k) place = (k < members) & (b[k] == i) ? k : place;
        b[place] = b[--members];
    }
    /// Empties every cell, keeping the block size (for filing all particles anew).
    void clear() {
        for (std::size_t c = m_block - 1; c < m_cells.size(); c += m_block) m_cells[c] = 0;
    }

    /// A cell's block, its members first, then their count in the last place.
    const std::int32_t* block(std::size_t cell) const { return &m_cells[cell * m_block]; }
    int occupancy(std::size_t cell) const { return m_cells[cell * m_block + m_block - 1]; }
    int occupancyOf(const std::int32_t* block) const { return block[m_block - 1]; }
    std::span<const std::int32_t> members(std::size_t cell) const {
        return {block(cell), static_cast<std::size_t>(occupancy(cell))};
    }
    /// The blocks of the 3x3 cells around wrapped cell (wx, wz), row by row.
    [[gnu::always_inline]] std::array<const std::int32_t*, 9> neighbourhood(int wx, int wz) const {
        const std::size_t nx = m_x.count;
        const auto columns = m_x.around(wx), rows = m_z.around(wz);
        std::array<const std::int32_t*, 9> blocks;
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) blocks[3 * r + c] = block(nx * rows[r] + columns[c]);
        return blocks;
    }
    /// Copies the members of the 3x3 cells around wrapped cell (wx, wz) to out (room for
    /// gatherCapacity()), row by row, and returns how many there are.
    [[gnu::always_inline]] int gatherAround(int wx, int wz, std::int32_t* out) const {
        // Without a branch: every block is copied whole (its member count lands past its
        // members, where the next block overwrites it) and the count advances by the
        // occupancy. Loops over 0-3 members mispredict their exit in nearly every cell.
        const int nx = m_x.count;
        const auto columns = m_x.around(wx), rows = m_z.around(wz);
        const int size = m_block;
        int count = 0;
        const auto gather = [&]<int kBlock>(const std::int32_t* cell) {
            const int n = kBlock > 0 ? kBlock : size;
            std::memcpy(out + count, cell, sizeof(std::int32_t) * n);
            count += cell[n - 1];
        };
        for (int row : rows) {
            const std::int32_t* rowCells = &m_cells[static_cast<std::size_t>(nx) * row * size];
            for (int column : columns) {
                const std::int32_t* cell = rowCells + static_cast<std::size_t>(column) * size;
                // Fixed sizes copy in a few moves; blocks of 8 are common with the automatic
                // cells of dilute systems (docs/performance.md).
                if (size == kInitialBlock)
                    gather.template operator()<kInitialBlock>(cell);
                else if (size == 2 * kInitialBlock)
                    gather.template operator()<2 * kInitialBlock>(cell);
                else
                    gather.template operator()<0>(cell);
            }
        }
        return count;
    }
    /// The members of `count` blocks of the initial size, copied to out as gatherAround does.
    [[gnu::always_inline]] static int gatherInitialBlocks(const std::int32_t* const* blocks, int count,
                                                          std::int32_t* out) {
        int gathered = 0;
        for (int b = 0; b < count; ++b) {
            std::memcpy(out + gathered, blocks[b], sizeof(std::int32_t) * kInitialBlock);
            gathered += blocks[b][kInitialBlock - 1];
        }
        return gathered;
    }

    /// Whether the particles gathered: the occupancy a particle sees, sum n_c^2 / N, above 4
    /// (2 for one particle per cell at random; docs/performance.md).
    bool crowded(int particles) const {
        double sum = 0.0;
        for (std::size_t c = m_block - 1; c < m_cells.size(); c += m_block)
            sum += double(m_cells[c]) * double(m_cells[c]);
        return sum > 4.0 * particles;
    }

    // Checkpoints (sim/EngineState.cpp): the axes, then every block whole, since the order of
    // a cell's members decides which of two candidates at the same time a scan takes.
    void write(StateWriter& out) const;
    /// Throws std::runtime_error ("checkpoint: ...") for impossible axes or block sizes; the
    /// members are the engine's to check.
    void read(StateReader& in);

private:
    std::int32_t* block(std::size_t cell) { return &m_cells[cell * m_block]; }
    void grow();

    Axis m_x, m_z;
    int m_block = kInitialBlock;
    LargeVector<std::int32_t> m_cells;
};

inline int CellGrid::Axis::coordinate(double x) const { return static_cast<int>(std::floor((x - origin) / cell)); }

}  // namespace grainreel::sim
