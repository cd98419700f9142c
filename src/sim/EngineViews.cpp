// What the engine shows of its particles at now(), read-only: states, energies, overlaps. Off
// the event loop, so apart from it (Engine.cpp).
#include "sim/Engine.hpp"

#include "sim/Flight.hpp"

#include <algorithm>

namespace grainreel::sim {

template <class Queue>
Vec2 EngineT<Queue>::positionAt(int i, double time) const {
    const Body& b = m_bodies[i];
    return flightPosition(b.r, b.v, m_config.gravity, time - b.t);
}

template <class Queue>
Vec2 EngineT<Queue>::velocityAt(int i, double time) const {
    const Body& b = m_bodies[i];
    return flightVelocity(b.v, m_config.gravity, time - b.t);
}

template <class Queue>
ParticleState EngineT<Queue>::state(int k) const {
    const int i = m_slot[k];
    return ParticleState{positionAt(i, m_now), velocityAt(i, m_now), m_extra[i].omega, 2.0 * m_bodies[i].radius,
                         m_extra[i].mass};
}
template <class Queue>
Vec2 EngineT<Queue>::position(int k) const {
    return positionAt(m_slot[k], m_now);
}
template <class Queue>
Vec2 EngineT<Queue>::velocity(int k) const {
    return velocityAt(m_slot[k], m_now);
}
template <class Queue>
double EngineT<Queue>::omega(int k) const {
    return m_extra[m_slot[k]].omega;
}
template <class Queue>
double EngineT<Queue>::mass(int k) const {
    return m_extra[m_slot[k]].mass;
}
template <class Queue>
double EngineT<Queue>::diameter(int k) const {
    return 2.0 * m_bodies[m_slot[k]].radius;
}
template <class Queue>
double EngineT<Queue>::inertia(int k) const {
    return m_extra[m_slot[k]].inertia;
}
template <class Queue>
double EngineT<Queue>::lastCollisionTime(int k) const {
    return m_extra[m_slot[k]].lastCollision;
}

template <class Queue>
std::vector<ParticleState> EngineT<Queue>::states() const {
    std::vector<ParticleState> out(m_count);
    for (int k = 0; k < m_count; ++k) out[k] = state(k);
    return out;
}

template <class Queue>
Energies EngineT<Queue>::energies() const {
    Energies e;
    const Vec2& g = m_config.gravity;
    for (int i = 0; i < m_count; ++i) {
        const Extra& x = m_extra[i];
        e.translational += 0.5 * x.mass * velocityAt(i, m_now).squaredNorm();
        e.rotational += 0.5 * x.inertia * x.omega * x.omega;
        e.potential -= x.mass * g.dot(positionAt(i, m_now));
    }
    return e;
}

template <class Queue>
Vec2 EngineT<Queue>::momentum() const {
    Vec2 p = Vec2::Zero();
    for (int i = 0; i < m_count; ++i) p += m_extra[i].mass * velocityAt(i, m_now);
    return p;
}

template <class Queue>
double EngineT<Queue>::currentMaxOverlap() const {
    return std::max(0.0, worstOverlap().fraction);
}

template <class Queue>
typename EngineT<Queue>::Overlap EngineT<Queue>::worstOverlap() const {
    Overlap worst;
    const auto note = [&worst](double fraction, int first, int second, Side wall) {
        if (fraction > worst.fraction) worst = Overlap{fraction, first, second, wall};
    };
    const Boundaries& box = m_config.boundaries;
    for (int i = 0; i < m_count; ++i) {
        const Vec2 ri = positionAt(i, m_now);
        const double radius = m_bodies[i].radius;
        const double d = 2.0 * radius;
        if (box.walls[0].present) note((radius - ri.x()) / d, i, -1, Side::Left);
        if (box.walls[1].present) note((radius - (box.width - ri.x())) / d, i, -1, Side::Right);
        if (box.walls[2].present) note((radius - ri.y()) / d, i, -1, Side::Bottom);
        if (box.walls[3].present) note((radius - (box.height - ri.y())) / d, i, -1, Side::Top);
        const Extra& x = m_extra[i];
        for (const std::int32_t* block : m_grid.neighbourhood(x.wrappedX, x.wrappedZ))
            for (int member = 0; member < m_grid.occupancyOf(block); ++member) {
                const int j = block[member];
                if (j <= i) continue;
                const double sigma = radius + m_bodies[j].radius;
                const double dist = minimumImage(ri - positionAt(j, m_now)).norm();
                note((sigma - dist) / sigma, i, j, Side::Left);
            }
    }
    return worst;
}

#define GRAINREEL_ENGINE_VIEWS(Queue)                                                                                  \
    template Vec2 EngineT<Queue>::positionAt(int, double) const;                                                       \
    template Vec2 EngineT<Queue>::velocityAt(int, double) const;                                                       \
    template ParticleState EngineT<Queue>::state(int) const;                                                           \
    template Vec2 EngineT<Queue>::position(int) const;                                                                 \
    template Vec2 EngineT<Queue>::velocity(int) const;                                                                 \
    template double EngineT<Queue>::omega(int) const;                                                                  \
    template double EngineT<Queue>::mass(int) const;                                                                   \
    template double EngineT<Queue>::diameter(int) const;                                                               \
    template double EngineT<Queue>::inertia(int) const;                                                                \
    template double EngineT<Queue>::lastCollisionTime(int) const;                                                      \
    template std::vector<ParticleState> EngineT<Queue>::states() const;                                                \
    template Energies EngineT<Queue>::energies() const;                                                                \
    template Vec2 EngineT<Queue>::momentum() const;                                                                    \
    template double EngineT<Queue>::currentMaxOverlap() const;                                                         \
    template typename EngineT<Queue>::Overlap EngineT<Queue>::worstOverlap() const;
GRAINREEL_ENGINE_VIEWS(EventTree)
GRAINREEL_ENGINE_VIEWS(LadderQueue)
#undef GRAINREEL_ENGINE_VIEWS

}  // namespace grainreel::sim
