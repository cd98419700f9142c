#pragma once
/// Height profiles of Luding et al., Figs. 5 and 6, and the side walls' pressure.

#include "sim/BinaryState.hpp"
#include "sim/Engine.hpp"

#include <map>
#include <vector>

namespace grainreel::observe {

/// One bin of a height profile: [zLow, zLow + dz).
struct ProfileBin {
    double zLow;
    double value;
    int particles;  ///< particles (or contacts) that contributed
};

/// K(z) = (1/N) sum v_i^2 over the N particles with centres in [z, z + dz), mass disregarded and
/// velocities relative to the walls (Luding et al., Fig. 5). Bins start at the grid z0 + k dz;
/// empty bins are left out.
std::vector<ProfileBin> kineticEnergyProfile(const sim::Engine& engine, double dz, double z0 = 0.0);

/// Accumulates pp(z, t) = sum |Delta P^(n)| over the particles of each layer [z, z + dz) and the
/// collisions in [t - dt, t] (Luding et al., Eq. 4 and Fig. 6; particle-particle contacts, both
/// partners counted, each at its own height), and the side walls' normal impulse per height,
/// for a fixed set of times t. Only collisions inside one of the windows cost anything.
class NormalImpulseProfiles : public sim::CollisionObserver {
public:
    NormalImpulseProfiles(const sim::Engine& engine, std::vector<double> times, double dt, double dz, double z0 = 0.0);
    void onCollision(const sim::CollisionEvent& event) override;

    /// pp(z, times[k]) in N s per layer.
    std::vector<ProfileBin> particlePressure(std::size_t k) const { return bins(m_particle[k]); }
    /// Normal force per unit height on the left and right walls over the window, N/m:
    /// sum J_n / (dt dz).
    std::vector<ProfileBin> wallPressure(std::size_t k, sim::Side side) const;
    const std::vector<double>& times() const { return m_times; }
    /// Checkpoints (sim/BinaryState.hpp): everything but the constructor's arguments.
    void writeState(sim::StateWriter& out) const;
    /// Into an object built with the same constructor arguments. Throws std::runtime_error
    /// ("checkpoint: ...") for a stream that is not this observer's or is of another size.
    void readState(sim::StateReader& in);

private:
    using Histogram = std::map<long, std::pair<double, int>>;
    std::vector<ProfileBin> bins(const Histogram& h, double scale = 1.0) const;
    long binOf(double z) const;

    const sim::Engine& m_engine;
    std::vector<double> m_times;
    double m_dt, m_dz, m_z0;
    std::vector<Histogram> m_particle, m_left, m_right;
};

}  // namespace grainreel::observe
