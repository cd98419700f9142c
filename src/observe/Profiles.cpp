#include "observe/Profiles.hpp"

#include <cmath>

namespace grainreel::observe {

std::vector<ProfileBin> kineticEnergyProfile(const sim::Engine& engine, double dz, double z0) {
    std::map<long, std::pair<double, int>> sums;
    for (int k = 0; k < engine.size(); ++k) {
        const long bin = static_cast<long>(std::floor((engine.position(k).y() - z0) / dz));
        auto& [sum, count] = sums[bin];
        sum += engine.velocity(k).squaredNorm();
        ++count;
    }
    std::vector<ProfileBin> out;
    for (const auto& [bin, entry] : sums) out.push_back({z0 + bin * dz, entry.first / entry.second, entry.second});
    return out;
}

NormalImpulseProfiles::NormalImpulseProfiles(const sim::Engine& engine, std::vector<double> times, double dt, double dz,
                                             double z0)
    : m_engine(engine), m_times(std::move(times)), m_dt(dt), m_dz(dz), m_z0(z0), m_particle(m_times.size()),
      m_left(m_times.size()), m_right(m_times.size()) {}

long NormalImpulseProfiles::binOf(double z) const { return static_cast<long>(std::floor((z - m_z0) / m_dz)); }

void NormalImpulseProfiles::onCollision(const sim::CollisionEvent& e) {
    for (std::size_t k = 0; k < m_times.size(); ++k) {
        if (e.time <= m_times[k] - m_dt || e.time > m_times[k]) continue;  // the window (t - dt, t]
        // The engine is at the collision's instant: positions are those at contact.
        if (e.partner >= 0) {
            for (int p : {e.particle, e.partner}) {
                auto& [sum, count] = m_particle[k][binOf(m_engine.position(p).y())];
                sum += e.normalImpulse;
                ++count;
            }
        } else if (e.wall == sim::Side::Left || e.wall == sim::Side::Right) {
            Histogram& h = (e.wall == sim::Side::Left) ? m_left[k] : m_right[k];
            auto& [sum, count] = h[binOf(m_engine.position(e.particle).y())];
            sum += e.normalImpulse;
            ++count;
        }
    }
}

std::vector<ProfileBin> NormalImpulseProfiles::bins(const Histogram& h, double scale) const {
    std::vector<ProfileBin> out;
    for (const auto& [bin, entry] : h) out.push_back({m_z0 + bin * m_dz, scale * entry.first, entry.second});
    return out;
}

std::vector<ProfileBin> NormalImpulseProfiles::wallPressure(std::size_t k, sim::Side side) const {
    return bins(side == sim::Side::Left ? m_left[k] : m_right[k], 1.0 / (m_dt * m_dz));
}

void NormalImpulseProfiles::writeState(sim::StateWriter& out) const {
    out.putTag("NIPR");
    out.put(static_cast<std::uint64_t>(m_times.size()));
    for (const std::vector<Histogram>* family : {&m_particle, &m_left, &m_right})
        for (const Histogram& h : *family) {
            out.put(static_cast<std::uint64_t>(h.size()));
            for (const auto& [bin, entry] : h) {
                out.put(static_cast<std::int64_t>(bin));
                out.put(entry.first);
                out.put(entry.second);
            }
        }
}

void NormalImpulseProfiles::readState(sim::StateReader& in) {
    in.expectTag("NIPR");
    const std::size_t windows = m_times.size();
    in.getLength("normal impulse profiles: windows", 1, windows);
    std::vector<Histogram> particle(windows), left(windows), right(windows);
    for (std::vector<Histogram>* family : {&particle, &left, &right})
        for (Histogram& h : *family) {
            const std::uint64_t bins = in.getLength("normal impulse profiles", 2 * sizeof(double) + sizeof(int));
            for (std::uint64_t k = 0; k < bins; ++k) {
                const auto bin = in.get<std::int64_t>("normal impulse profiles");
                const auto sum = in.get<double>("normal impulse profiles");
                const auto count = in.get<int>("normal impulse profiles");
                h.emplace_hint(h.end(), static_cast<long>(bin), std::pair<double, int>(sum, count));
            }
        }
    m_particle = std::move(particle);
    m_left = std::move(left);
    m_right = std::move(right);
}

}  // namespace grainreel::observe
