#pragma once
/// timeseries.csv: energies, momentum, cumulative collisions, the 2D virial pressure, the pile's
/// bottom (z_bottom, the lowest particle surface) and the impulse each wall took, sampled at
/// fixed intervals. Built only when a scene asks for it.

#include "sim/BinaryState.hpp"
#include "sim/Engine.hpp"

#include <array>
#include <ostream>

namespace grainreel::observe {

class TimeSeriesRecorder : public sim::CollisionObserver {
public:
    /// Writes the header at once, unless writeHeader is false (a recorder to be restored with
    /// readState, whose stream already holds the text written so far); collision counts in the
    /// rows are since construction (of the recorder restored, after readState). area: the box area A for the pressure, m^2; 0 = use
    /// width x (extent of the particle centres in z + the largest diameter) at each sample.
    TimeSeriesRecorder(const sim::Engine& engine, std::ostream& out, double area, bool writeHeader = true);

    void onCollision(const sim::CollisionEvent& event) override;

    /// Writes one row for the interval since the previous sample (engine.now() is its end).
    void sample();

    /// Checkpoints (sim/BinaryState.hpp): the interval's sums, the counts' bases and the walls
    /// with columns; not the text written, which the caller keeps.
    void writeState(sim::StateWriter& out) const;
    /// Into a recorder built with the same engine and area (and writeHeader = false). Throws
    /// std::runtime_error ("checkpoint: ...") for a stream that is not a recorder's.
    void readState(sim::StateReader& in);

private:
    double peculiarKineticTwice() const;  ///< sum m v^2 - |P|^2 / M, exactly, at now()
    void restartInterval();

    const sim::Engine& m_engine;
    std::ostream& m_out;
    double m_area;
    std::array<bool, 4> m_walls{};                                 ///< walls with columns (present at the start)
    std::uint64_t m_baseCollisions = 0, m_baseWallCollisions = 0;  ///< counts are since construction

    // The interval being accumulated.
    double m_intervalStart = 0.0;
    double m_virial = 0.0;           ///< sum over pair collisions of r_12 . Delta P_1
    double m_kineticIntegral = 0.0;  ///< integral of (sum m v'^2) dt, v' = v - V (constant in flight)
    double m_kineticNow = 0.0;       ///< sum m v'^2 since the last collision
    double m_lastChange = 0.0;       ///< time of the last change of m_kineticNow
    sim::Vec2 m_momentum{0.0, 0.0};  ///< total momentum at m_momentumTime (changes at walls only)
    double m_momentumTime = 0.0;
    std::array<double, 4> m_wallNormal{}, m_wallTangential{};
};

/// Per-particle state at engine.now(): id,x,z,vx,vz,omega,d, and m when the masses differ
/// between particles (id = the paper's number). Reads back as a [start] file as it is.
void writeStateCsv(const sim::Engine& engine, std::ostream& out);

}  // namespace grainreel::observe
