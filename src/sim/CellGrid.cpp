#include "sim/CellGrid.hpp"

#include "sim/BinaryState.hpp"
#include "sim/Engine.hpp"

#include <stdexcept>
#include <string>

namespace grainreel::sim {

double CellGrid::automaticSide(const Boundaries& box, int count, double maxDiameter, const double lo[2],
                               const double hi[2]) {
    // Cells of the largest diameter where the particles are dense. In a dilute system nearly
    // every event would be a cell crossing (70 per collision at area fraction 0.01), so the
    // cells grow to hold about one particle each, once that is twice the diameter or more.
    // Denser than about 0.2, larger cells hold more than a block's 3 members and cost
    // (docs/performance.md).
    const auto extent = [&](int a, bool periodic, double period, bool bounded) {
        return periodic || bounded ? period : hi[a] - lo[a] + maxDiameter;
    };
    const double area =
        extent(0, box.periodicX, box.width, box.walledX()) * extent(1, box.periodicZ, box.height, box.walledZ());
    const double spacing = std::sqrt(area / count);  // of one particle per cell
    if (!(spacing >= 2.0 * maxDiameter)) return maxDiameter;
    double side = spacing;
    // A periodic axis needs three cells or more.
    if (box.periodicX) side = std::min(side, box.width / 3.0);
    if (box.periodicZ) side = std::min(side, box.height / 3.0);
    return std::max(side, maxDiameter);
}

void CellGrid::build(const Boundaries& box, double side, bool empty, const double lo[2], const double hi[2]) {
    const auto setUp = [&](Axis& axis, int a, bool periodic, double period, bool bounded, double extent) {
        axis.periodic = periodic;
        axis.period = period;
        if (periodic) {
            axis.origin = 0.0;
            axis.count = static_cast<int>(std::floor(period / side));
            if (axis.count < 3)
                throw std::invalid_argument("periodic box must be at least three largest diameters wide along " +
                                            std::string(a == 0 ? "x" : "z"));
            axis.cell = period / axis.count;
            return;
        }
        // Open axis: the grid wraps like a hash, so any extent works; make it large enough that
        // distant particles rarely share a cell list. Two spare cells keep walls from aliasing.
        axis.cell = side;
        if (bounded) {
            axis.origin = 0.0;
            axis.count = static_cast<int>(std::ceil(extent / side)) + 2;
        } else {
            axis.origin = !empty ? lo[a] - 0.5 * side : 0.0;
            const double span = !empty ? hi[a] - lo[a] : 0.0;
            axis.count = static_cast<int>(std::ceil(2.0 * span / side)) + 4;
        }
        axis.count = std::max(axis.count, 3);
    };
    setUp(m_x, 0, box.periodicX, box.width, box.walledX(), box.width);
    setUp(m_z, 1, box.periodicZ, box.height, box.walledZ(), box.height);
    const std::size_t cells = static_cast<std::size_t>(m_x.count) * m_z.count;
    m_block = kInitialBlock;
    m_cells.assign(cells * m_block, 0);
}

void CellGrid::grow() {
    // Doubling keeps the members in their order.
    const int oldBlock = m_block;
    m_block *= 2;
    const std::size_t cells = m_cells.size() / oldBlock;
    LargeVector<std::int32_t> grown(cells * m_block, 0);
    for (std::size_t c = 0; c < cells; ++c) {
        std::copy_n(&m_cells[c * oldBlock], oldBlock - 1, &grown[c * m_block]);
        grown[c * m_block + m_block - 1] = m_cells[c * oldBlock + oldBlock - 1];
    }
    m_cells.swap(grown);
}

void CellGrid::write(StateWriter& out) const {
    for (const Axis* axis : {&m_x, &m_z}) {
        out.put(axis->origin);
        out.put(axis->cell);
        out.put(static_cast<std::int32_t>(axis->count));
        out.put(axis->periodic);
        out.put(axis->period);
    }
    out.put(static_cast<std::int32_t>(m_block));
    out.putVector(m_cells);
}

void CellGrid::read(StateReader& in) {
    const auto require = [](bool ok, std::string_view what) {
        if (!ok) throw corruptCheckpoint(what);
    };
    for (Axis* axis : {&m_x, &m_z}) {
        axis->origin = in.get<double>("engine grid axes");
        axis->cell = in.get<double>("engine grid axes");
        axis->count = in.get<std::int32_t>("engine grid axes");
        axis->periodic = in.get<bool>("engine grid axes");
        axis->period = in.get<double>("engine grid axes");
        require(axis->count >= 1 && axis->cell > 0.0 && std::isfinite(axis->cell), "engine grid axes");
    }
    m_block = in.get<std::int32_t>("engine cell block size");
    require(m_block >= kInitialBlock && m_block <= (1 << 24), "engine cell block size");
    const std::uint64_t cellCount = static_cast<std::uint64_t>(m_x.count) * m_z.count;
    require(cellCount <= StateReader::kMaxBytes, "engine grid size");
    m_cells = in.getVector<std::int32_t, HugePageAllocator<std::int32_t>>("engine cells", cellCount * m_block);
}

}  // namespace grainreel::sim
