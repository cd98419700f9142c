#include "observe/TimeSeries.hpp"

#include "observe/Csv.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>

namespace grainreel::observe {

using sim::Side;
using sim::Vec2;

TimeSeriesRecorder::TimeSeriesRecorder(const sim::Engine& engine, std::ostream& out, double area, bool writeHeader)
    : m_engine(engine), m_out(out), m_area(area), m_baseCollisions(engine.counters().collisions),
      m_baseWallCollisions(engine.counters().wallCollisions) {
    for (Side side : sim::kAllSides)
        m_walls[static_cast<int>(side)] = engine.config().boundaries.walls[static_cast<int>(side)].present;
    if (writeHeader) {
        m_out << "t,e_trans,e_rot,e_pot,collisions,wall_collisions,momentum_x,momentum_z,pressure,z_bottom";
        for (Side side : sim::kAllSides)
            if (m_walls[static_cast<int>(side)])
                m_out << ",wall_" << sim::sideName(side) << "_normal,wall_" << sim::sideName(side) << "_tangential";
        m_out << '\n';
    }
    restartInterval();
}

void TimeSeriesRecorder::writeState(sim::StateWriter& out) const {
    out.putTag("TSER");
    for (bool wall : m_walls) out.put(wall);
    out.put(m_baseCollisions);
    out.put(m_baseWallCollisions);
    for (double x : {m_intervalStart, m_virial, m_kineticIntegral, m_kineticNow, m_lastChange}) out.put(x);
    out.put(m_momentum);
    out.put(m_momentumTime);
    for (int s = 0; s < 4; ++s) {
        out.put(m_wallNormal[s]);
        out.put(m_wallTangential[s]);
    }
}

void TimeSeriesRecorder::readState(sim::StateReader& in) {
    in.expectTag("TSER");
    // The columns are those of the walls present when the recording began, whatever the
    // engine's walls now (the bottom may be gone).
    for (bool& wall : m_walls) wall = in.get<bool>("time series walls");
    m_baseCollisions = in.get<std::uint64_t>("time series bases");
    m_baseWallCollisions = in.get<std::uint64_t>("time series bases");
    for (double* x : {&m_intervalStart, &m_virial, &m_kineticIntegral, &m_kineticNow, &m_lastChange})
        *x = in.get<double>("time series interval");
    m_momentum = in.get<Vec2>("time series interval");
    m_momentumTime = in.get<double>("time series interval");
    for (int s = 0; s < 4; ++s) {
        m_wallNormal[s] = in.get<double>("time series wall impulses");
        m_wallTangential[s] = in.get<double>("time series wall impulses");
    }
}

double TimeSeriesRecorder::peculiarKineticTwice() const {
    double sum = 0.0;
    for (int k = 0; k < m_engine.size(); ++k) sum += m_engine.mass(k) * m_engine.velocity(k).squaredNorm();
    const Vec2 p = m_engine.momentum();
    return m_engine.totalMass() > 0.0 ? sum - p.squaredNorm() / m_engine.totalMass() : 0.0;
}

void TimeSeriesRecorder::restartInterval() {
    m_intervalStart = m_lastChange = m_momentumTime = m_engine.now();
    m_virial = m_kineticIntegral = 0.0;
    m_kineticNow = peculiarKineticTwice();
    m_momentum = m_engine.momentum();
    m_wallNormal.fill(0.0);
    m_wallTangential.fill(0.0);
}

void TimeSeriesRecorder::onCollision(const sim::CollisionEvent& e) {
    // Peculiar kinetic energy is constant in flight (uniform gravity accelerates all alike), so its
    // time integral is a sum of rectangles.
    m_kineticIntegral += m_kineticNow * (e.time - m_lastChange);
    m_lastChange = e.time;
    if (e.partner >= 0) {
        m_kineticNow += 2.0 * e.translationalEnergyChange;
        m_virial += e.contactDistance * e.normalImpulse;  // r_12 . Delta P_1 = |r_12| n . Delta P_1
        return;
    }
    // A wall changes the total momentum P too, hence the centre-of-mass part |P|^2/M.
    const Vec2 before = m_momentum + m_engine.totalMass() * (e.time - m_momentumTime) * m_engine.config().gravity;
    const Vec2 after = before + e.impulse;
    m_momentum = after;
    m_momentumTime = e.time;
    m_kineticNow +=
        2.0 * e.translationalEnergyChange - (after.squaredNorm() - before.squaredNorm()) / m_engine.totalMass();

    const int s = static_cast<int>(e.wall);
    m_wallNormal[s] += e.normalImpulse;
    // The wall takes -Delta P; its tangential component along +z (side walls) or +x.
    m_wallTangential[s] -= (e.wall == Side::Left || e.wall == Side::Right) ? e.impulse.y() : e.impulse.x();
}

void TimeSeriesRecorder::sample() {
    const double now = m_engine.now();
    const double dt = now - m_intervalStart;
    m_kineticIntegral += m_kineticNow * (now - m_lastChange);

    // One pass over the positions: the pile's bottom (the lowest particle surface, as the
    // profile figures mark it) and, for an open top, the extent of the centres in z.
    double lo = std::numeric_limits<double>::infinity(), hi = -lo, dmax = 0.0, bottom = lo;
    for (int k = 0; k < m_engine.size(); ++k) {
        const double z = m_engine.position(k).y();
        lo = std::min(lo, z);
        hi = std::max(hi, z);
        dmax = std::max(dmax, m_engine.diameter(k));
        bottom = std::min(bottom, z - 0.5 * m_engine.diameter(k));
    }
    double area = m_area;
    if (area <= 0.0 && m_engine.size() > 0) area = m_engine.config().boundaries.width * (hi - lo + dmax);
    // 2D virial: P A = <sum m v'^2>/2 + (1/(2 dt)) sum r_12 . Delta P_1.
    double pressure = 0.0;
    if (dt > 0.0 && area > 0.0) pressure = (m_kineticIntegral / dt + m_virial / dt) / (2.0 * area);

    const sim::Energies e = m_engine.energies();
    const Vec2 p = m_engine.momentum();
    const sim::Counters& c = m_engine.counters();
    writeNumber(m_out, now);
    for (double x : {e.translational, e.rotational, e.potential}) {
        m_out << ',';
        writeNumber(m_out, x);
    }
    m_out << ',' << (c.collisions - m_baseCollisions) << ',' << (c.wallCollisions - m_baseWallCollisions);
    for (double x : {p.x(), p.y(), pressure, m_engine.size() > 0 ? bottom : 0.0}) {
        m_out << ',';
        writeNumber(m_out, x);
    }
    for (int s = 0; s < 4; ++s)
        if (m_walls[s]) {
            m_out << ',';
            writeNumber(m_out, m_wallNormal[s]);
            m_out << ',';
            writeNumber(m_out, m_wallTangential[s]);
        }
    m_out << '\n';
    restartInterval();
}

void writeStateCsv(const sim::Engine& engine, std::ostream& out) {
    // Masses that differ between particles cannot come back from d and one density: write them.
    bool equalMasses = true;
    for (int k = 1; k < engine.size() && equalMasses; ++k) equalMasses = engine.mass(k) == engine.mass(0);
    out << (equalMasses ? "id,x,z,vx,vz,omega,d\n" : "id,x,z,vx,vz,omega,d,m\n");
    for (int k = 0; k < engine.size(); ++k) {
        const sim::ParticleState s = engine.state(k);
        out << (k + 1);
        for (double x : {s.position.x(), s.position.y(), s.velocity.x(), s.velocity.y(), s.omega, s.diameter}) {
            out << ',';
            writeNumber(out, x);
        }
        if (!equalMasses) {
            out << ',';
            writeNumber(out, s.mass);
        }
        out << '\n';
    }
}

}  // namespace grainreel::observe
