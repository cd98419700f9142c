#include "observe/Cracks.hpp"

#include "observe/Csv.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <numeric>
#include <stdexcept>

namespace grainreel::observe {

using sim::kInfinity;

namespace {

/// Area of a disc of radius r below the height (centre + t r), t clamped to [-1, 1].
double areaBelow(double r, double t) {
    t = std::clamp(t, -1.0, 1.0);
    return r * r * (std::asin(t) + t * std::sqrt(1.0 - t * t) + 0.5 * std::numbers::pi);
}

double meanDiameter(std::span<const Disc> discs) {
    double sum = 0.0;
    for (const Disc& d : discs) sum += d.diameter;
    return sum / static_cast<double>(discs.size());
}

/// floor(width / (columnWidth d)) columns, at least one. The small tolerance keeps e.g.
/// 20.2 / 2.02 = 10 from rounding down to 9.
int columnCount(double width, double columnWidth, double diameter) {
    const double n = std::floor(width / (columnWidth * diameter) + 1e-9);
    return std::max(1, static_cast<int>(n));
}

/// Ties between windows: equal up to round-off in sums of slice areas or counts.
bool tied(double value, double best) { return std::abs(value - best) <= 1e-12 * std::max(1.0, std::abs(best)); }

}  // namespace

std::vector<Disc> discsOf(const sim::Engine& engine) {
    std::vector<Disc> discs(static_cast<std::size_t>(engine.size()));
    for (int k = 0; k < engine.size(); ++k) {
        const sim::Vec2 r = engine.position(k);
        discs[k] = Disc{r.x(), r.y(), engine.diameter(k)};
    }
    return discs;
}

// ---------------------------------------------------------------------------------------------
// Area fraction
// ---------------------------------------------------------------------------------------------

double sliceArea(const Disc& disc, double zLow, double zHigh) {
    const double r = 0.5 * disc.diameter;
    if (!(zHigh > zLow) || !(r > 0.0)) return 0.0;
    return areaBelow(r, (zHigh - disc.z) / r) - areaBelow(r, (zLow - disc.z) / r);
}

AreaFractionProfile areaFractionProfile(std::span<const Disc> discs, double width, double bandHeight, double zOrigin) {
    if (!(width > 0.0)) throw std::invalid_argument("areaFractionProfile: width must be > 0");
    if (!(bandHeight > 0.0)) throw std::invalid_argument("areaFractionProfile: band height must be > 0");
    AreaFractionProfile profile;
    profile.zOrigin = zOrigin;
    profile.bandHeight = bandHeight;
    if (discs.empty()) return profile;
    double top = -kInfinity;
    for (const Disc& d : discs) top = std::max(top, d.z + 0.5 * d.diameter);
    const double bands = std::ceil((top - zOrigin) / bandHeight);
    if (!(bands > 0.0)) return profile;
    const long count = static_cast<long>(bands);
    profile.phi.assign(static_cast<std::size_t>(count), 0.0);
    for (const Disc& d : discs) {
        const double r = 0.5 * d.diameter;
        const long first = std::max(0L, static_cast<long>(std::floor((d.z - r - zOrigin) / bandHeight)));
        const long last = std::min(count - 1, static_cast<long>(std::floor((d.z + r - zOrigin) / bandHeight)));
        for (long k = first; k <= last; ++k) {
            const double low = profile.bandLow(static_cast<std::size_t>(k));
            profile.phi[k] += sliceArea(d, low, low + bandHeight);
        }
    }
    for (double& phi : profile.phi) phi /= width * bandHeight;
    return profile;
}

AreaFractionProfile areaFractionProfile(std::span<const Disc> discs, double width, double bandHeight) {
    double bottom = 0.0;
    if (!discs.empty()) {
        bottom = kInfinity;
        for (const Disc& d : discs) bottom = std::min(bottom, d.z - 0.5 * d.diameter);
    }
    return areaFractionProfile(discs, width, bandHeight, bottom);
}

// ---------------------------------------------------------------------------------------------
// Cracks
// ---------------------------------------------------------------------------------------------

double ColumnGaps::minOpening() const {
    double opening = kInfinity;
    for (std::size_t c = 0; c < low.size(); ++c)
        if (std::isfinite(low[c]) && std::isfinite(high[c])) opening = std::min(opening, high[c] - low[c]);
    return opening;
}

bool ColumnGaps::spansWidth() const {
    for (std::size_t c = 0; c < low.size(); ++c)
        if (!(high[c] > low[c])) return false;
    return !low.empty();
}

ColumnGaps columnGaps(std::span<const Disc> discs, double width, double split, int columns) {
    if (!(width > 0.0)) throw std::invalid_argument("columnGaps: width must be > 0");
    if (columns < 1) throw std::invalid_argument("columnGaps: need at least one column");
    ColumnGaps gaps;
    gaps.columnWidth = width / columns;
    gaps.low.assign(columns, -kInfinity);
    gaps.high.assign(columns, kInfinity);
    const double w = gaps.columnWidth;
    for (const Disc& d : discs) {
        const double r = 0.5 * d.diameter;
        const int first = std::clamp(static_cast<int>(std::floor((d.x - r) / w)), 0, columns - 1);
        const int last = std::clamp(static_cast<int>(std::floor((d.x + r) / w)), 0, columns - 1);
        for (int c = first; c <= last; ++c) {
            // The disc's shadow on the column: its full height if the centre is over the column,
            // else the chord at the column edge nearest the centre.
            const double xa = c * w, xb = xa + w;
            const double dx = d.x < xa ? xa - d.x : (d.x > xb ? d.x - xb : 0.0);
            if (dx >= r) continue;
            const double half = std::sqrt(r * r - dx * dx);
            if (d.z < split)
                gaps.low[c] = std::max(gaps.low[c], d.z + half);
            else
                gaps.high[c] = std::min(gaps.high[c], d.z - half);
        }
    }
    return gaps;
}

std::vector<Crack> detectCracks(std::span<const Disc> discs, double width, const CrackCriteria& criteria) {
    if (!(width > 0.0)) throw std::invalid_argument("detectCracks: width must be > 0");
    if (!(criteria.bandHeight > 0.0) || criteria.subdivisions < 1 || !(criteria.columnWidth > 0.0) ||
        !(criteria.crackFraction > 0.0) || !(criteria.denseFraction > criteria.crackFraction))
        throw std::invalid_argument("detectCracks: need bandHeight, columnWidth > 0, subdivisions >= 1 and "
                                    "0 < crackFraction < denseFraction");
    std::vector<Crack> cracks;
    if (discs.empty()) return cracks;

    const double diameter = meanDiameter(discs);
    const double h = criteria.bandHeight * diameter;
    const int m = criteria.subdivisions;
    const double step = h / m;
    // Fine bands of h / m; a window of height h is the mean of m consecutive ones (slice areas
    // add up), so every alignment of the window costs one subtraction.
    const AreaFractionProfile fine = areaFractionProfile(discs, width, step);
    const int bands = static_cast<int>(fine.phi.size());
    if (bands < m) return cracks;
    const int windows = bands - m + 1;
    std::vector<double> prefix(bands + 1, 0.0);
    for (int k = 0; k < bands; ++k) prefix[k + 1] = prefix[k] + fine.phi[k];
    std::vector<double> phi(windows);
    for (int k = 0; k < windows; ++k) phi[k] = (prefix[k + m] - prefix[k]) / m;
    auto centre = [&](double k) { return fine.zOrigin + k * step + 0.5 * h; };

    const auto isDense = [&](double p) { return p >= criteria.denseFraction; };
    const auto firstDense = std::find_if(phi.begin(), phi.end(), isDense);
    if (firstDense == phi.end()) return cracks;
    const int kd0 = static_cast<int>(firstDense - phi.begin());
    const int kd1 = static_cast<int>(std::find_if(phi.rbegin(), phi.rend(), isDense).base() - phi.begin()) - 1;
    const int columns = columnCount(width, criteria.columnWidth, diameter);

    for (int a = kd0 + 1; a < kd1; ++a) {
        if (isDense(phi[a])) continue;
        int b = a;
        while (!isDense(phi[b + 1])) ++b;  // stops at kd1 at the latest
        const int argmin = static_cast<int>(std::min_element(phi.begin() + a, phi.begin() + b + 1) - phi.begin());
        const double lowest = phi[argmin];
        if (lowest < criteria.crackFraction) {
            // Split at the middle of the emptiest stretch: for an empty gap wider than h, the
            // middle of the gap, so loose particles are assigned to the nearer side.
            int ka = argmin, kb = argmin;
            while (ka > a && tied(phi[ka - 1], lowest)) --ka;
            while (kb < b && tied(phi[kb + 1], lowest)) ++kb;
            Crack crack;
            crack.split = centre(0.5 * (ka + kb));
            crack.columns = columnGaps(discs, width, crack.split, columns);
            if (crack.columns.spansWidth()) {
                double lowSum = 0.0, highSum = 0.0;
                int lows = 0, highs = 0;
                for (int c = 0; c < columns; ++c) {
                    if (std::isfinite(crack.columns.low[c])) lowSum += crack.columns.low[c], ++lows;
                    if (std::isfinite(crack.columns.high[c])) highSum += crack.columns.high[c], ++highs;
                }
                crack.zLow = lows > 0 ? lowSum / lows : crack.split;
                crack.zHigh = highs > 0 ? highSum / highs : crack.split;
                crack.opening = crack.columns.minOpening();
                crack.height = 0.5 * (crack.zLow + crack.zHigh);
                crack.minFraction = lowest;
                crack.particlesBelow = static_cast<int>(
                    std::count_if(discs.begin(), discs.end(), [&](const Disc& d) { return d.z < crack.split; }));
                cracks.push_back(std::move(crack));
            }
        }
        a = b;
    }
    return cracks;
}

// ---------------------------------------------------------------------------------------------
// Continuous crack measures
// ---------------------------------------------------------------------------------------------

const char* crackClassName(CrackClass kind) {
    switch (kind) {
    case CrackClass::None: return "none";
    case CrackClass::Diffuse: return "diffuse";
    case CrackClass::Open: return "open";
    }
    return "?";
}

namespace {

/// phi in windows of height h starting every h / m from the lowest disc bottom (the windows of
/// detectCracks).
struct Windows {
    std::vector<double> phi;
    double zOrigin = 0.0, step = 0.0, height = 0.0;
    double centre(double k) const { return zOrigin + k * step + 0.5 * height; }
};

Windows windowedFraction(std::span<const Disc> discs, double width, double h, int m) {
    Windows w;
    w.height = h;
    w.step = h / m;
    const AreaFractionProfile fine = areaFractionProfile(discs, width, w.step);
    w.zOrigin = fine.zOrigin;
    const int bands = static_cast<int>(fine.phi.size());
    if (bands < m) return w;
    std::vector<double> prefix(bands + 1, 0.0);
    for (int k = 0; k < bands; ++k) prefix[k + 1] = prefix[k] + fine.phi[k];
    w.phi.resize(bands - m + 1);
    for (int k = 0; k + m <= bands; ++k) w.phi[k] = (prefix[k + m] - prefix[k]) / m;
    return w;
}

struct Link {
    double gap;  ///< surface gap, m (>= 0)
    int i, j;
};

/// The discs sorted by square cells of side `cell`: pairs closer than `cell` (centre to centre)
/// lie in neighbouring cells, found by a binary search per row, so sparse piles cost no more
/// than dense ones.
class CellIndex {
public:
    CellIndex(std::span<const Disc> discs, double cell) : m_cell(cell), m_keyOf(discs.size()) {
        double xmin = kInfinity, xmax = -kInfinity, zmin = kInfinity;
        for (const Disc& d : discs) xmin = std::min(xmin, d.x), xmax = std::max(xmax, d.x), zmin = std::min(zmin, d.z);
        m_xmin = xmin;
        m_zmin = zmin;
        // Columns 1 .. nx, so that the neighbours' columns (cx - 1, cx + 1) never wrap a row.
        m_stride = static_cast<std::int64_t>(std::floor((xmax - xmin) / cell)) + 3;
        std::vector<std::pair<std::int64_t, int>> sorted(discs.size());
        for (std::size_t k = 0; k < discs.size(); ++k) {
            m_keyOf[k] = key(column(discs[k].x), row(discs[k].z));
            sorted[k] = {m_keyOf[k], static_cast<int>(k)};
        }
        std::sort(sorted.begin(), sorted.end());
        m_keys.reserve(sorted.size());
        m_order.reserve(sorted.size());
        for (const auto& [key, k] : sorted) m_keys.push_back(key), m_order.push_back(k);
    }

    /// Calls f(j) for every disc j in disc k's cell and the eight around it.
    template <class F>
    void forNeighbours(int k, F&& f) const {
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
            const std::int64_t first = m_keyOf[k] + dz * m_stride - 1, last = first + 2;
            for (auto p = std::lower_bound(m_keys.begin(), m_keys.end(), first); p != m_keys.end() && *p <= last; ++p)
                f(m_order[p - m_keys.begin()]);
        }
    }

private:
    std::int64_t column(double x) const { return static_cast<std::int64_t>(std::floor((x - m_xmin) / m_cell)) + 1; }
    std::int64_t row(double z) const { return static_cast<std::int64_t>(std::floor((z - m_zmin) / m_cell)); }
    std::int64_t key(std::int64_t cx, std::int64_t cz) const { return cz * m_stride + cx; }

    double m_cell, m_xmin = 0.0, m_zmin = 0.0;
    std::int64_t m_stride = 1;
    std::vector<std::int64_t> m_keyOf;  ///< per disc
    std::vector<std::int64_t> m_keys;   ///< sorted
    std::vector<int> m_order;           ///< the disc of each sorted key
};

/// The cell index for pairs closer than `range` surface to surface.
CellIndex cellsWithin(std::span<const Disc> discs, double range) {
    double dmax = 0.0;
    for (const Disc& d : discs) dmax = std::max(dmax, d.diameter);
    return CellIndex(discs, dmax + range);
}

/// Adds the link of discs lo < hi when they are closer than `range` surface to surface.
void addLinkWithin(std::vector<Link>& links, std::span<const Disc> discs, int lo, int hi, double range) {
    const Disc& a = discs[lo];
    const Disc& b = discs[hi];
    const double reach = range + 0.5 * (a.diameter + b.diameter);
    const double dx = a.x - b.x, dz = a.z - b.z;
    if (dx * dx + dz * dz > reach * reach * (1.0 + 1e-9)) return;  // clearly out: no hypot
    const double gap = std::hypot(dx, dz) - 0.5 * (a.diameter + b.diameter);
    if (gap < range) links.push_back({std::max(0.0, gap), lo, hi});
}

/// By gap, then by i, j, so that ties keep one order whichever way the links were found.
void sortByGap(std::vector<Link>& links) {
    std::sort(links.begin(), links.end(), [](const Link& p, const Link& q) {
        return p.gap != q.gap ? p.gap < q.gap : (p.i != q.i ? p.i < q.i : p.j < q.j);
    });
}

/// Every pair of discs closer than `range` surface to surface, sorted by gap.
std::vector<Link> linksWithin(std::span<const Disc> discs, double range) {
    const CellIndex cells = cellsWithin(discs, range);
    std::vector<Link> links;
    for (int k = 0; k < static_cast<int>(discs.size()); ++k)
        cells.forNeighbours(k, [&](int j) {
            if (j > k) addLinkWithin(links, discs, k, j, range);
        });
    sortByGap(links);
    return links;
}

/// The links of at most `range` between discs of different parts (part: each disc's), sorted by
/// gap. Every such link has an end outside the largest part, so only the discs outside it are
/// searched from: in a compact pile, few.
std::vector<Link> linksBetweenParts(std::span<const Disc> discs, double range, const std::vector<int>& part) {
    std::vector<int> sizes(discs.size(), 0);
    for (int p : part) ++sizes[p];
    const int largest = static_cast<int>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
    const CellIndex cells = cellsWithin(discs, range);
    std::vector<Link> links;
    for (int k = 0; k < static_cast<int>(discs.size()); ++k) {
        if (part[k] == largest) continue;
        cells.forNeighbours(k, [&](int j) {
            // A pair of two searched discs is taken once, from its lower index.
            if (part[j] == part[k] || (part[j] != largest && j <= k)) return;
            addLinkWithin(links, discs, std::min(k, j), std::max(k, j), range);
        });
    }
    sortByGap(links);
    return links;
}

/// Union-find over the discs with each part's size and centre heights.
struct Parts {
    std::vector<int> parent, size;
    std::vector<double> zMin, zMax, zSum;
    explicit Parts(std::span<const Disc> discs)
        : parent(discs.size()), size(discs.size(), 1), zMin(discs.size()), zMax(discs.size()), zSum(discs.size()) {
        std::iota(parent.begin(), parent.end(), 0);
        for (std::size_t k = 0; k < discs.size(); ++k) zMin[k] = zMax[k] = zSum[k] = discs[k].z;
    }
    int find(int k) {
        while (parent[k] != k) k = parent[k] = parent[parent[k]];
        return k;
    }
    void join(int a, int b) {
        if (size[a] < size[b]) std::swap(a, b);
        parent[b] = a;
        size[a] += size[b];
        zMin[a] = std::min(zMin[a], zMin[b]);
        zMax[a] = std::max(zMax[a], zMax[b]);
        zSum[a] += zSum[b];
    }
};

/// Two parts of at least minPart joined by a link: a bottleneck of that link's gap.
struct Junction {
    double gap;     ///< m
    double height;  ///< m
};

}  // namespace

CrackMeasures measureCracks(std::span<const Disc> discs, double width, const CrackMeasureCriteria& c) {
    if (!(width > 0.0)) throw std::invalid_argument("measureCracks: width must be > 0");
    if (!(c.openGap > 0.0) || !(c.linkRange > c.openGap) || !(c.diffuseFraction > 0.0) ||
        !(c.denseFraction > c.diffuseFraction) || c.minPart < 1 || !(c.bandHeight > 0.0) || c.subdivisions < 1)
        throw std::invalid_argument("measureCracks: need 0 < openGap < linkRange, 0 < diffuseFraction < denseFraction, "
                                    "minPart >= 1, bandHeight > 0 and subdivisions >= 1");
    CrackMeasures out;
    const double nan = std::nan("");
    out.bottleneckHeight = out.lowestFraction = out.lowestFractionHeight = nan;
    if (discs.empty()) return out;
    const double d = meanDiameter(discs);
    const auto countBelow = [&](double z) {
        return static_cast<int>(std::count_if(discs.begin(), discs.end(), [z](const Disc& q) { return q.z < z; }));
    };

    // Bottlenecks: join the discs along links in order of increasing gap (Kruskal); a link that
    // joins two parts of at least M each is the narrowest way between them, so below its gap
    // they are apart. The largest such gap is the bottleneck opening.
    // In two passes, the same joins in the same order: the contacts (gaps below openGap) first;
    // then, of the longer links, only those between parts the contacts left apart, which in a
    // compact pile are few.
    Parts parts(discs);
    std::vector<Junction> junctions;
    const auto joinAlong = [&](const std::vector<Link>& links) {
        for (const Link& l : links) {
            const int a = parts.find(l.i), b = parts.find(l.j);
            if (a == b) continue;
            if (parts.size[a] >= c.minPart && parts.size[b] >= c.minPart)
                junctions.push_back({l.gap, 0.5 * (discs[l.i].z + discs[l.j].z)});
            parts.join(a, b);
        }
    };
    const double contactRange = c.openGap * d;
    joinAlong(linksWithin(discs, contactRange));
    std::vector<int> part(discs.size());
    for (int k = 0; k < static_cast<int>(discs.size()); ++k) part[k] = parts.find(k);
    joinAlong(linksBetweenParts(discs, c.linkRange * d, part));
    // Large parts no link joins are further apart than linkRange: one bottleneck of linkRange
    // between each two that are neighbours in height.
    std::vector<int> apart;
    for (int k = 0; k < static_cast<int>(discs.size()); ++k)
        if (parts.find(k) == k && parts.size[k] >= c.minPart) apart.push_back(k);
    std::sort(apart.begin(), apart.end(),
              [&](int p, int q) { return parts.zSum[p] / parts.size[p] < parts.zSum[q] / parts.size[q]; });
    for (std::size_t k = 1; k < apart.size(); ++k)
        junctions.push_back({c.linkRange * d, 0.5 * (parts.zMax[apart[k - 1]] + parts.zMin[apart[k]])});
    for (const Junction& j : junctions) {
        if (j.gap / d > out.bottleneck || std::isnan(out.bottleneckHeight)) {
            out.bottleneck = j.gap / d;
            out.bottleneckHeight = j.height;
        }
    }
    if (!std::isnan(out.bottleneckHeight)) out.bottleneckBelow = countBelow(out.bottleneckHeight);

    // Open bands: every junction of at least openGap.
    std::vector<CrackBand> open;
    for (const Junction& j : junctions) {
        if (j.gap < c.openGap * d) continue;
        CrackBand band;
        band.kind = CrackClass::Open;
        band.height = j.height;
        band.zLow = j.height - 0.5 * j.gap;
        band.zHigh = j.height + 0.5 * j.gap;
        band.opening = j.gap / d;
        band.minFraction = nan;
        band.particlesBelow = countBelow(j.height);
        open.push_back(band);
    }

    // Area fraction between dense material: the lowest window, and the stretches of non-dense
    // windows that dip below diffuseFraction. A stretch around an open band belongs to it.
    const Windows w = windowedFraction(discs, width, c.bandHeight * d, c.subdivisions);
    const auto isDense = [&](double p) { return p >= c.denseFraction; };
    const auto firstDense = std::find_if(w.phi.begin(), w.phi.end(), isDense);
    std::vector<CrackBand> bands;
    if (firstDense != w.phi.end()) {
        const int kd0 = static_cast<int>(firstDense - w.phi.begin());
        const int kd1 =
            static_cast<int>(std::find_if(w.phi.rbegin(), w.phi.rend(), isDense).base() - w.phi.begin()) - 1;
        const auto emptiest = [&](int a, int b) {  // centre index of the emptiest windows in [a, b]
            const int k = static_cast<int>(std::min_element(w.phi.begin() + a, w.phi.begin() + b + 1) - w.phi.begin());
            int ka = k, kb = k;
            while (ka > a && tied(w.phi[ka - 1], w.phi[k])) --ka;
            while (kb < b && tied(w.phi[kb + 1], w.phi[k])) ++kb;
            return std::pair{w.phi[k], 0.5 * (ka + kb)};
        };
        if (kd1 > kd0 + 1) {
            const auto [lowest, at] = emptiest(kd0 + 1, kd1 - 1);
            out.lowestFraction = lowest;
            out.lowestFractionHeight = w.centre(at);
        }
        for (int a = kd0 + 1; a < kd1; ++a) {
            if (isDense(w.phi[a])) continue;
            int b = a;
            while (!isDense(w.phi[b + 1])) ++b;
            const auto [lowest, at] = emptiest(a, b);
            // Window centres a .. b are not dense: the band reaches half a window beyond them.
            const double zLow = w.centre(a) - 0.5 * w.height, zHigh = w.centre(b) + 0.5 * w.height;
            bool inOpen = false;
            for (CrackBand& o : open)
                if (o.height >= zLow && o.height <= zHigh) {
                    inOpen = true;
                    o.minFraction = std::isnan(o.minFraction) ? lowest : std::min(o.minFraction, lowest);
                }
            if (!inOpen && lowest < c.diffuseFraction) {
                CrackBand band;
                band.kind = CrackClass::Diffuse;
                band.zLow = zLow;
                band.zHigh = zHigh;
                band.height = w.centre(at);
                band.minFraction = lowest;
                for (const Junction& j : junctions)
                    if (j.height >= zLow && j.height <= zHigh) band.opening = std::max(band.opening, j.gap / d);
                band.particlesBelow = countBelow(band.height);
                bands.push_back(band);
            }
            a = b;
        }
    }
    bands.insert(bands.end(), open.begin(), open.end());
    std::sort(bands.begin(), bands.end(), [](const CrackBand& p, const CrackBand& q) { return p.height < q.height; });
    for (const CrackBand& b : bands) out.kind = std::max(out.kind, b.kind);
    out.bands = std::move(bands);
    return out;
}

Crack crackOfBand(const CrackBand& band, double diameter) {
    Crack crack;
    crack.zLow = band.zLow;
    crack.zHigh = band.zHigh;
    crack.opening = band.opening * diameter;
    crack.height = band.height;
    crack.split = band.height;
    crack.particlesBelow = band.particlesBelow;
    crack.minFraction = band.minFraction;
    return crack;
}

// ---------------------------------------------------------------------------------------------
// Tracking cracks over time
// ---------------------------------------------------------------------------------------------

CrackTracker::CrackTracker(CrackTrackerConfig config) : m_config(config) {
    if (config.maxCountChange < 0 || config.maxMissedFrames < 0)
        throw std::invalid_argument("CrackTracker: maxCountChange and maxMissedFrames must be >= 0");
}

std::vector<int> CrackTracker::update(double time, std::span<const Crack> cracks) {
    if (time < m_lastTime) throw std::invalid_argument("CrackTracker: frame times must not decrease");
    m_lastTime = time;

    struct Pair {
        int countChange;
        double heightChange;
        int id;
        int detection;
    };
    std::vector<Pair> pairs;
    for (int id : m_live) {
        const Crack& last = m_cracks[id].history.back().crack;
        for (int i = 0; i < static_cast<int>(cracks.size()); ++i) {
            const int change = std::abs(cracks[i].particlesBelow - last.particlesBelow);
            if (change <= m_config.maxCountChange)
                pairs.push_back({change, std::abs(cracks[i].height - last.height), id, i});
        }
    }
    std::sort(pairs.begin(), pairs.end(), [](const Pair& p, const Pair& q) {
        if (p.countChange != q.countChange) return p.countChange < q.countChange;
        if (p.heightChange != q.heightChange) return p.heightChange < q.heightChange;
        return p.id < q.id;
    });

    std::vector<int> ids(cracks.size(), -1);
    std::vector<bool> matched(m_cracks.size(), false);
    for (const Pair& p : pairs) {
        if (matched[p.id] || ids[p.detection] >= 0) continue;
        matched[p.id] = true;
        ids[p.detection] = p.id;
    }

    // Live cracks not seen now: missed, dead once they have missed too many frames in a row.
    std::vector<int> stillLive;
    for (int id : m_live) {
        TrackedCrack& tracked = m_cracks[id];
        if (matched[id]) {
            m_missed[id] = 0;
            stillLive.push_back(id);
            continue;
        }
        if (m_missed[id] == 0) m_firstMiss[id] = time;
        if (++m_missed[id] > m_config.maxMissedFrames)
            tracked.death = m_firstMiss[id];
        else
            stillLive.push_back(id);
    }
    m_live = std::move(stillLive);

    for (std::size_t i = 0; i < cracks.size(); ++i) {
        if (ids[i] >= 0) continue;
        const int id = static_cast<int>(m_cracks.size());
        TrackedCrack tracked;
        tracked.id = id;
        tracked.birth = time;
        tracked.particlesBelow = cracks[i].particlesBelow;
        m_cracks.push_back(std::move(tracked));
        m_missed.push_back(0);
        m_firstMiss.push_back(time);
        m_live.push_back(id);
        ids[i] = id;
    }

    std::vector<std::size_t> order(cracks.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [&](std::size_t p, std::size_t q) { return ids[p] < ids[q]; });
    m_lastFrame.clear();
    for (std::size_t i : order) {
        TrackedCrack& tracked = m_cracks[ids[i]];
        // Without the history only the last frame stays: the next update matches against it.
        if (!m_config.keepHistory) tracked.history.clear();
        tracked.history.push_back({time, cracks[i]});
        tracked.lastSeen = time;
        tracked.maxOpening = std::max(tracked.maxOpening, cracks[i].opening);
        if (m_config.keepHistory) m_rows.push_back({ids[i], static_cast<int>(tracked.history.size()) - 1});
        m_lastFrame.push_back(ids[i]);
    }
    return ids;
}

namespace {

void writeCrackRow(std::ostream& out, int id, const CrackSample& s) {
    writeNumber(out, s.time);
    out << ',' << id << ',';
    writeNumber(out, s.crack.zLow);
    out << ',';
    writeNumber(out, s.crack.zHigh);
    out << ',';
    writeNumber(out, s.crack.opening);
    out << ',' << s.crack.particlesBelow << '\n';
}

}  // namespace

void CrackTracker::writeCsvHeader(std::ostream& out) { out << "time,id,z_low,z_high,opening,particles_below\n"; }

void CrackTracker::writeCsv(std::ostream& out) const {
    if (!m_config.keepHistory) throw std::logic_error("CrackTracker::writeCsv: needs keepHistory");
    writeCsvHeader(out);
    for (const Row& row : m_rows) writeCrackRow(out, row.id, m_cracks[row.id].history[row.sample]);
}

void CrackTracker::writeLastFrame(std::ostream& out) const {
    for (int id : m_lastFrame) writeCrackRow(out, id, m_cracks[id].history.back());
}

void CrackTracker::writeSummary(std::ostream& out) const {
    out << "id,birth,death,lifetime,max_opening,particles_below\n";
    for (const TrackedCrack& c : m_cracks) {
        out << c.id << ',';
        writeNumber(out, c.birth);
        out << ',';
        if (c.death) writeNumber(out, *c.death);
        out << ',';
        writeNumber(out, c.lifetime());
        out << ',';
        writeNumber(out, c.maxOpening);
        out << ',' << c.particlesBelow << '\n';
    }
}

// ---------------------------------------------------------------------------------------------
// Dynamic arches
// ---------------------------------------------------------------------------------------------

std::vector<DynamicArch> detectDynamicArches(std::span<const Disc> discs, std::span<const double> collisions,
                                             double width, const ArchCriteria& criteria) {
    if (!(width > 0.0)) throw std::invalid_argument("detectDynamicArches: width must be > 0");
    if (discs.size() != collisions.size())
        throw std::invalid_argument("detectDynamicArches: one collision count per disc");
    if (!(criteria.bandHeight > 0.0) || criteria.subdivisions < 1 || !(criteria.factor > 0.0) ||
        !(criteria.spanFactor >= 0.0) || !(criteria.minCollisions >= 0.0) || !(criteria.columnWidth > 0.0))
        throw std::invalid_argument("detectDynamicArches: need bandHeight, factor, columnWidth > 0, "
                                    "spanFactor, minCollisions >= 0 and subdivisions >= 1");
    std::vector<DynamicArch> arches;
    if (discs.empty()) return arches;
    const double pileMean =
        std::accumulate(collisions.begin(), collisions.end(), 0.0) / static_cast<double>(collisions.size());
    if (!(pileMean > 0.0)) return arches;

    const double diameter = meanDiameter(discs);
    const double h = criteria.bandHeight * diameter;
    const double step = h / criteria.subdivisions;
    const int columns = columnCount(width, criteria.columnWidth, diameter);
    const double columnWidth = width / columns;

    std::vector<int> order(discs.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int p, int q) { return discs[p].z < discs[q].z; });
    const double zMin = discs[order.front()].z, zMax = discs[order.back()].z;
    const int windows = static_cast<int>(std::floor((zMax - zMin) / step)) + 1;
    auto windowLow = [&](int k) { return zMin + k * step; };

    // Window k holds the centres in [windowLow(k), windowLow(k) + h).
    std::vector<double> mean(windows, 0.0);
    std::vector<bool> passes(windows, false);
    std::vector<bool> reached(columns);
    std::size_t begin = 0, end = 0;
    for (int k = 0; k < windows; ++k) {
        const double low = windowLow(k), high = low + h;
        while (begin < order.size() && discs[order[begin]].z < low) ++begin;
        end = std::max(end, begin);
        while (end < order.size() && discs[order[end]].z < high) ++end;
        if (end == begin) continue;
        double sum = 0.0;
        std::fill(reached.begin(), reached.end(), false);
        int reachedCount = 0;
        for (std::size_t j = begin; j < end; ++j) {
            const int p = order[j];
            sum += collisions[p];
            if (collisions[p] > criteria.spanFactor * pileMean) {
                const int c = std::clamp(static_cast<int>(std::floor(discs[p].x / columnWidth)), 0, columns - 1);
                if (!reached[c]) reached[c] = true, ++reachedCount;
            }
        }
        mean[k] = sum / static_cast<double>(end - begin);
        passes[k] =
            mean[k] > criteria.factor * pileMean && mean[k] >= criteria.minCollisions && reachedCount == columns;
    }

    for (int a = 0; a < windows; ++a) {
        if (!passes[a]) continue;
        int b = a;
        while (b + 1 < windows && passes[b + 1]) ++b;
        const int argmax = static_cast<int>(std::max_element(mean.begin() + a, mean.begin() + b + 1) - mean.begin());
        int ka = argmax, kb = argmax;
        while (ka > a && tied(mean[ka - 1], mean[argmax])) --ka;
        while (kb < b && tied(mean[kb + 1], mean[argmax])) ++kb;

        DynamicArch arch;
        arch.zLow = windowLow(ka);
        arch.zHigh = windowLow(kb) + h;
        arch.height = 0.5 * (arch.zLow + arch.zHigh);
        arch.pileMean = pileMean;
        arch.regionLow = windowLow(a);
        arch.regionHigh = windowLow(b) + h;
        double sum = 0.0;
        for (int p = 0; p < static_cast<int>(discs.size()); ++p) {
            if (discs[p].z < arch.zLow)
                ++arch.particlesBelow;
            else if (discs[p].z < arch.zHigh)
                arch.members.push_back(p), sum += collisions[p];
        }
        arch.meanCollisions = sum / static_cast<double>(arch.members.size());
        arches.push_back(std::move(arch));
        a = b;
    }
    return arches;
}

std::vector<DynamicArch> detectDynamicArches(std::span<const Disc> discs, std::span<const int> collisions, double width,
                                             const ArchCriteria& criteria) {
    const std::vector<double> counts(collisions.begin(), collisions.end());
    return detectDynamicArches(discs, counts, width, criteria);
}

// ---------------------------------------------------------------------------------------------
// Origin of a burst
// ---------------------------------------------------------------------------------------------

BurstTracker::BurstTracker(int particleCount, ArchCriteria criteria)
    : m_criteria(criteria), m_episodes(static_cast<std::size_t>(std::max(0, particleCount))),
      m_firstOnset(m_episodes.size(), kInfinity), m_pinned(m_episodes.size(), 0) {
    if (particleCount < 0) throw std::invalid_argument("BurstTracker: particle count must be >= 0");
    if (!(criteria.factor > 0.0)) throw std::invalid_argument("BurstTracker: factor must be > 0");
}

void BurstTracker::record(double time, std::span<const double> collisions) {
    if (time < m_lastTime) throw std::invalid_argument("BurstTracker: sample times must not decrease");
    if (collisions.size() != m_episodes.size())
        throw std::invalid_argument("BurstTracker: one collision count per particle");
    m_lastTime = time;
    const double mean = collisions.empty() ? 0.0
                                           : std::accumulate(collisions.begin(), collisions.end(), 0.0) /
                                                 static_cast<double>(collisions.size());
    const double threshold = m_criteria.factor * mean;
    for (std::size_t i = 0; i < collisions.size(); ++i) {
        std::vector<Episode>& episodes = m_episodes[i];
        const bool inProgress = !episodes.empty() && episodes.back().end == kInfinity;
        const bool above = mean > 0.0 && collisions[i] > threshold;
        if (above && !inProgress) {
            episodes.push_back({time, kInfinity});
            m_pinned[i] = 0;
            m_firstOnset[i] = std::min(m_firstOnset[i], time);
        } else if (!above && inProgress) {
            // Only an episode that some recorded arch was seen in can be asked for again.
            if (m_pinned[i])
                episodes.back().end = time;
            else
                episodes.pop_back();
        }
    }
    ++m_samples;
}

void BurstTracker::sample(double time, std::span<const double> collisions) {
    record(time, collisions);
    m_now.clear();
}

void BurstTracker::sample(double time, std::span<const int> collisions) {
    const std::vector<double> counts(collisions.begin(), collisions.end());
    sample(time, counts);
}

const std::vector<DynamicArch>& BurstTracker::sample(double time, std::span<const Disc> discs,
                                                     std::span<const double> collisions, double width) {
    record(time, collisions);
    m_now = detectDynamicArches(discs, collisions, width, m_criteria);
    for (const DynamicArch& arch : m_now) {
        m_arches.push_back({time, m_samples - 1, arch});
        // origin() asks for these members' episodes at this time: keep those in progress.
        for (int p : arch.members)
            if (!m_episodes[p].empty() && m_episodes[p].back().end == kInfinity) m_pinned[p] = 1;
    }
    return m_now;
}

const std::vector<DynamicArch>& BurstTracker::sample(double time, std::span<const Disc> discs,
                                                     std::span<const int> collisions, double width) {
    const std::vector<double> counts(collisions.begin(), collisions.end());
    return sample(time, discs, counts, width);
}

std::optional<double> BurstTracker::firstExceeded(int particle) const {
    const double onset = m_firstOnset.at(particle);
    if (onset == kInfinity) return std::nullopt;
    return onset;
}

std::optional<double> BurstTracker::onsetAt(int particle, double time) const {
    const std::vector<Episode>& episodes = m_episodes.at(particle);
    // The last episode that began at or before `time`; in progress if it had not ended by then.
    const auto after = std::upper_bound(episodes.begin(), episodes.end(), time,
                                        [](double t, const Episode& e) { return t < e.onset; });
    if (after == episodes.begin()) return std::nullopt;
    const Episode& e = *(after - 1);
    if (time < e.end) return e.onset;
    return std::nullopt;
}

std::optional<int> BurstTracker::origin(std::span<const int> candidates, double time) const {
    std::optional<int> best;
    double bestOnset = kInfinity;
    for (int p : candidates) {
        const std::optional<double> onset = onsetAt(p, time);
        if (!onset) continue;
        if (*onset < bestOnset || (*onset == bestOnset && p < *best)) {
            best = p;
            bestOnset = *onset;
        }
    }
    return best;
}

std::optional<CrackOrigin> BurstTracker::originOf(const TrackedCrack& crack) const {
    const auto near = [](int countA, const DynamicArch& arch) {
        return std::abs(countA - arch.particlesBelow) <= static_cast<int>(arch.members.size());
    };
    int found = -1;
    for (int k = static_cast<int>(m_arches.size()) - 1; k >= 0; --k) {
        if (m_arches[k].time <= crack.birth && near(crack.particlesBelow, m_arches[k].arch)) {
            found = k;
            break;
        }
    }
    if (found < 0) return std::nullopt;
    // Back through consecutive samples while the same arch (by its count below) was there.
    for (;;) {
        const ArchRecord& current = m_arches[found];
        int previous = -1;
        int closest = 0;
        for (int k = found - 1; k >= 0 && m_arches[k].sample >= current.sample - 1; --k) {
            if (m_arches[k].sample != current.sample - 1) continue;
            const int change = std::abs(m_arches[k].arch.particlesBelow - current.arch.particlesBelow);
            if (near(m_arches[k].arch.particlesBelow, current.arch) && (previous < 0 || change < closest)) {
                previous = k;
                closest = change;
            }
        }
        if (previous < 0) break;
        found = previous;
    }
    const ArchRecord& first = m_arches[found];
    const std::optional<int> particle = origin(first.arch.members, first.time);
    if (!particle) return std::nullopt;
    return CrackOrigin{crack.id, first.time, first.arch, *particle, *onsetAt(*particle, first.time)};
}

// ---------------------------------------------------------------------------------------------
// Checkpoints
// ---------------------------------------------------------------------------------------------

namespace {

void putCrack(sim::StateWriter& out, const Crack& c) {
    for (double x : {c.zLow, c.zHigh, c.opening, c.height, c.split}) out.put(x);
    out.put(c.particlesBelow);
    out.put(c.minFraction);
    out.put(c.columns.columnWidth);
    out.putVector(c.columns.low);
    out.putVector(c.columns.high);
}

Crack getCrack(sim::StateReader& in) {
    Crack c;
    for (double* x : {&c.zLow, &c.zHigh, &c.opening, &c.height, &c.split}) *x = in.get<double>("crack");
    c.particlesBelow = in.get<int>("crack");
    c.minFraction = in.get<double>("crack");
    c.columns.columnWidth = in.get<double>("crack columns");
    c.columns.low = in.getVector<double>("crack columns");
    c.columns.high = in.getVector<double>("crack columns", c.columns.low.size());
    return c;
}

void putArch(sim::StateWriter& out, const DynamicArch& a) {
    for (double x : {a.zLow, a.zHigh, a.height, a.meanCollisions, a.pileMean, a.regionLow, a.regionHigh}) out.put(x);
    out.put(a.particlesBelow);
    out.putVector(a.members);
}

DynamicArch getArch(sim::StateReader& in) {
    DynamicArch a;
    for (double* x : {&a.zLow, &a.zHigh, &a.height, &a.meanCollisions, &a.pileMean, &a.regionLow, &a.regionHigh})
        *x = in.get<double>("arch");
    a.particlesBelow = in.get<int>("arch");
    a.members = in.getVector<int>("arch members");
    return a;
}

/// Bytes of the smallest crack and arch records: bounds on their counts.
constexpr std::size_t kCrackBytes = 8 * sizeof(double) + sizeof(int) + 2 * sizeof(std::uint64_t);
constexpr std::size_t kArchBytes = 7 * sizeof(double) + sizeof(int) + sizeof(std::uint64_t);

}  // namespace

void CrackTracker::writeState(sim::StateWriter& out) const {
    out.putTag("CRKT");
    out.put(static_cast<std::uint64_t>(m_cracks.size()));
    for (const TrackedCrack& c : m_cracks) {
        out.put(c.id);
        out.put(c.birth);
        out.put(c.death.has_value());
        out.put(c.death.value_or(0.0));
        out.put(c.lastSeen);
        out.put(c.particlesBelow);
        out.put(c.maxOpening);
        out.put(static_cast<std::uint64_t>(c.history.size()));
        for (const CrackSample& sample : c.history) {
            out.put(sample.time);
            putCrack(out, sample.crack);
        }
    }
    out.putVector(m_live);
    out.putVector(m_missed);
    out.putVector(m_firstMiss);
    out.put(static_cast<std::uint64_t>(m_rows.size()));
    for (const Row& row : m_rows) {
        out.put(row.id);
        out.put(row.sample);
    }
    out.putVector(m_lastFrame);
    out.put(m_lastTime);
}

void CrackTracker::readState(sim::StateReader& in) {
    in.expectTag("CRKT");
    const auto require = [](bool ok, const char* what) {
        if (!ok) throw sim::corruptCheckpoint(what);
    };
    std::vector<TrackedCrack> cracks;
    const std::uint64_t count = in.getLength("tracked cracks", 4 * sizeof(double) + 3 * sizeof(int));
    for (std::uint64_t k = 0; k < count; ++k) {
        TrackedCrack c;
        c.id = in.get<int>("tracked crack");
        require(c.id == static_cast<int>(k), "tracked crack ids");
        c.birth = in.get<double>("tracked crack");
        const bool dead = in.get<bool>("tracked crack");
        const auto death = in.get<double>("tracked crack");
        if (dead) c.death = death;
        c.lastSeen = in.get<double>("tracked crack");
        c.particlesBelow = in.get<int>("tracked crack");
        c.maxOpening = in.get<double>("tracked crack");
        const std::uint64_t samples = in.getLength("crack history", kCrackBytes);
        for (std::uint64_t j = 0; j < samples; ++j) {
            CrackSample sample;
            sample.time = in.get<double>("crack history");
            sample.crack = getCrack(in);
            c.history.push_back(std::move(sample));
        }
        cracks.push_back(std::move(c));
    }
    std::vector<int> live = in.getVector<int>("live cracks");
    for (int id : live) require(id >= 0 && static_cast<std::uint64_t>(id) < count, "live cracks");
    std::vector<int> missed = in.getVector<int>("missed frames", count);
    std::vector<double> firstMiss = in.getVector<double>("missed frames", count);
    std::vector<Row> rows;
    const std::uint64_t rowCount = in.getLength("crack rows", 2 * sizeof(int));
    for (std::uint64_t k = 0; k < rowCount; ++k) {
        Row row;
        row.id = in.get<int>("crack rows");
        row.sample = in.get<int>("crack rows");
        require(row.id >= 0 && static_cast<std::uint64_t>(row.id) < count && row.sample >= 0 &&
                    static_cast<std::size_t>(row.sample) < cracks[row.id].history.size(),
                "crack rows");
        rows.push_back(row);
    }
    std::vector<int> lastFrame = in.getVector<int>("last crack frame");
    for (int id : lastFrame)
        require(id >= 0 && static_cast<std::uint64_t>(id) < count && !cracks[id].history.empty(), "last crack frame");
    const auto lastTime = in.get<double>("crack tracker time");
    m_cracks = std::move(cracks);
    m_lastFrame = std::move(lastFrame);
    m_live = std::move(live);
    m_missed = std::move(missed);
    m_firstMiss = std::move(firstMiss);
    m_rows = std::move(rows);
    m_lastTime = lastTime;
}

void BurstTracker::writeState(sim::StateWriter& out) const {
    out.putTag("BRST");
    out.put(static_cast<std::uint64_t>(m_episodes.size()));
    for (const std::vector<Episode>& episodes : m_episodes) {
        out.put(static_cast<std::uint64_t>(episodes.size()));
        for (const Episode& e : episodes) {
            out.put(e.onset);
            out.put(e.end);
        }
    }
    out.putVector(m_firstOnset);
    out.putVector(m_pinned);
    out.put(static_cast<std::uint64_t>(m_arches.size()));
    for (const ArchRecord& record : m_arches) {
        out.put(record.time);
        out.put(record.sample);
        putArch(out, record.arch);
    }
    out.put(static_cast<std::uint64_t>(m_now.size()));
    for (const DynamicArch& arch : m_now) putArch(out, arch);
    out.put(m_samples);
    out.put(m_lastTime);
}

void BurstTracker::readState(sim::StateReader& in) {
    in.expectTag("BRST");
    std::vector<std::vector<Episode>> episodes(m_episodes.size());
    in.getLength("burst episodes: particles", 1, m_episodes.size());
    for (std::vector<Episode>& of : episodes) {
        const std::uint64_t count = in.getLength("burst episodes", 2 * sizeof(double));
        for (std::uint64_t k = 0; k < count; ++k) {
            const auto onset = in.get<double>("burst episodes");
            const auto end = in.get<double>("burst episodes");
            of.push_back({onset, end});
        }
    }
    std::vector<double> firstOnset = in.getVector<double>("burst first onsets", m_episodes.size());
    std::vector<std::uint8_t> pinned = in.getVector<std::uint8_t>("burst kept episodes", m_episodes.size());
    std::vector<ArchRecord> arches;
    const std::uint64_t recordCount = in.getLength("arch records", sizeof(double) + sizeof(int) + kArchBytes);
    for (std::uint64_t k = 0; k < recordCount; ++k) {
        ArchRecord record;
        record.time = in.get<double>("arch records");
        record.sample = in.get<int>("arch records");
        record.arch = getArch(in);
        arches.push_back(std::move(record));
    }
    std::vector<DynamicArch> now;
    const std::uint64_t nowCount = in.getLength("arches now", kArchBytes);
    for (std::uint64_t k = 0; k < nowCount; ++k) now.push_back(getArch(in));
    const auto samples = in.get<int>("burst samples");
    const auto lastTime = in.get<double>("burst samples");
    m_episodes = std::move(episodes);
    m_firstOnset = std::move(firstOnset);
    m_pinned = std::move(pinned);
    m_arches = std::move(arches);
    m_now = std::move(now);
    m_samples = samples;
    m_lastTime = lastTime;
}

}  // namespace grainreel::observe
