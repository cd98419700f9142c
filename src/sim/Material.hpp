#pragma once
/// Contact parameters of Luding et al., Eq. (1)-(3).

namespace grainreel::sim {

struct Material {
    double normalRestitution = 1.0;          ///< epsilon, in [0, 1]
    double friction = 0.0;                   ///< mu, Coulomb coefficient, in [0, inf]
    double maxTangentialRestitution = -1.0;  ///< beta_0, in [-1, 1]; -1 = smooth

    /// True when a contact of this material can exchange spin: beta = min(beta_0, beta_1) > -1
    /// needs both mu > 0 (else beta_1 = -1) and beta_0 > -1.
    bool isRough() const { return friction > 0.0 && maxTangentialRestitution > -1.0; }

    /// The elastic, smooth contact used for relaxation and by the TC model.
    static Material elasticSmooth() { return {1.0, 0.0, -1.0}; }
};

}  // namespace grainreel::sim
