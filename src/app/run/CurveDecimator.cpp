#include "app/run/CurveDecimator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace grainreel::app {

CurveDecimator::CurveDecimator(double xMin, double xMax, int bins)
    : m_xMin(xMin), m_binWidth((xMax - xMin) / bins), m_bins(bins) {
    if (bins < 1 || !std::isfinite(xMin) || !std::isfinite(xMax) || !(xMax > xMin))
        throw std::invalid_argument("CurveDecimator: needs bins >= 1 and finite xMax > xMin");
}

std::int64_t CurveDecimator::binOf(double x) const {
    const double k = std::floor((x - m_xMin) / m_binWidth);
    return static_cast<std::int64_t>(std::clamp(k, 0.0, static_cast<double>(m_bins - 1)));
}

void CurveDecimator::add(double x, double y) {
    if (m_reduced) {
        addReduced(x, y);
        return;
    }
    m_x.push_back(x);
    m_y.push_back(y);
    // Four points per bin is what the reduction keeps at most: past that it saves memory.
    if (static_cast<std::int64_t>(m_x.size()) <= 4 * m_bins) return;
    std::vector<double> xs, ys;
    xs.swap(m_x);
    ys.swap(m_y);
    m_reduced = true;
    for (std::size_t i = 0; i < xs.size(); ++i) addReduced(xs[i], ys[i]);
}

void CurveDecimator::addReduced(double x, double y) {
    const std::int64_t bin = binOf(x);
    if (m_open.index >= 0 && (bin != m_open.index || !std::isfinite(y))) {
        close(m_x, m_y);
        m_open = OpenBin{};
    }
    if (!std::isfinite(y)) {
        // A break in the line stays where it is.
        m_x.push_back(x);
        m_y.push_back(y);
        return;
    }
    const Point p{x, y, m_open.count};
    if (m_open.index < 0) {
        m_open.index = bin;
        m_open.first = m_open.low = m_open.high = p;
    } else {
        if (y < m_open.low.y) m_open.low = p;
        if (y > m_open.high.y) m_open.high = p;
    }
    m_open.last = p;
    ++m_open.count;
}

void CurveDecimator::close(std::vector<double>& xs, std::vector<double>& ys) const {
    if (m_open.index < 0) return;
    Point points[4] = {m_open.first, m_open.low, m_open.high, m_open.last};
    std::sort(std::begin(points), std::end(points), [](const Point& a, const Point& b) { return a.order < b.order; });
    for (int k = 0; k < 4; ++k) {
        if (k > 0 && points[k].order == points[k - 1].order) continue;
        xs.push_back(points[k].x);
        ys.push_back(points[k].y);
    }
}

std::vector<double> CurveDecimator::x() const {
    std::vector<double> xs = m_x, ys;
    if (m_reduced) close(xs, ys);
    return xs;
}

std::vector<double> CurveDecimator::y() const {
    std::vector<double> xs, ys = m_y;
    if (m_reduced) close(xs, ys);
    return ys;
}

void CurveDecimator::writeState(sim::StateWriter& out) const {
    out.putTag("CURV");
    out.put(m_reduced);
    out.putVector(m_x);
    out.putVector(m_y);
    out.put(m_open.index);
    out.put(m_open.count);
    for (const Point& p : {m_open.first, m_open.low, m_open.high, m_open.last}) {
        out.put(p.x);
        out.put(p.y);
        out.put(p.order);
    }
}

void CurveDecimator::readState(sim::StateReader& in) {
    in.expectTag("CURV");
    const bool reduced = in.get<bool>("curve");
    std::vector<double> xs = in.getVector<double>("curve points");
    std::vector<double> ys = in.getVector<double>("curve points", xs.size());
    OpenBin open;
    open.index = in.get<std::int64_t>("curve bin");
    open.count = in.get<std::int64_t>("curve bin");
    for (Point* p : {&open.first, &open.low, &open.high, &open.last}) {
        p->x = in.get<double>("curve bin");
        p->y = in.get<double>("curve bin");
        p->order = in.get<std::int64_t>("curve bin");
    }
    if (open.index < -1 || open.index >= m_bins || (!reduced && open.index >= 0) ||
        (!reduced && static_cast<std::int64_t>(xs.size()) > 4 * m_bins))
        throw sim::corruptCheckpoint("curve");
    m_reduced = reduced;
    m_x = std::move(xs);
    m_y = std::move(ys);
    m_open = open;
}

}  // namespace grainreel::app
