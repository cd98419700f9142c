#pragma once
/// The instantaneous collision rule of Luding et al., Eq. (1)-(3), generalised to any inertia
/// factor q (I = q m (d/2)^2): the paper's 2/7 is q/(1+q) for solid spheres (q = 2/5).
/// Knows nothing of motion: it maps velocities just before contact to velocities just after.

#include <algorithm>

#include "sim/Material.hpp"
#include "sim/Vec.hpp"

namespace grainreel::sim {

/// The dynamic state of one contact partner at the instant of contact.
struct ContactBody {
    double mass;     ///< m_i; kInfinity for a wall
    double inertia;  ///< I_i; kInfinity for a wall
    double radius;   ///< d_i / 2 (0 for a wall)
    Vec2 velocity;   ///< v_i
    double omega;    ///< angular velocity (counter-clockwise positive)
};

/// The result for body 1; body 2 receives -impulse.
struct ContactResult {
    Vec2 impulse;              ///< Delta P on body 1, Eq. (1)
    double normalImpulse;      ///< n . Delta P >= 0
    double tangentialImpulse;  ///< t . Delta P (t = n rotated by +90 degrees), signed
    double beta;               ///< the tangential restitution used, Eq. (3)
    double deltaOmega1;        ///< change of omega_1
    double deltaOmega2;        ///< change of omega_2 (0 for a wall)
    bool coulomb;              ///< true when beta_1 < beta_0 (sliding)
};

/// Applies Eq. (1)-(3). n = (r_1 - r_2)/|r_1 - r_2| (for a wall: the wall normal pointing into
/// the particle). Precondition: the contact points approach (n . v_c < 0); otherwise the result
/// is a zero impulse. If `rough` is false only the normal part is computed (beta = -1).
ContactResult resolveContact(const ContactBody& b1, const ContactBody& b2, const Vec2& n, const Material& material,
                             bool rough);

/// Friction with the front and back plates of a quasi-2D cell, which the paper names as lacking
/// in its simulation. A pair collision's impulse has an out-of-plane part, about a fraction xi
/// of its normal impulse, that presses each bead on a plate; Coulomb friction mu_p there gives at
/// most kappa |Delta P_n| (kappa = mu_p xi) against the bead's in-plane velocity, which is its plate
/// contact point's (that point lies on the spin axis, so omega does not enter). It stops the
/// bead at most (sticking on the plate):
///   v -> v - min(|v|, kappa |Delta P_n| / m) v / |v|.
/// Instantaneous, so flights stay exact parabolas; always dissipative.
inline Vec2 afterPlateFriction(const Vec2& velocity, double mass, double normalImpulse, double kappa) {
    const double speed = velocity.norm();
    if (speed == 0.0) return velocity;
    const double loss = std::min(speed, kappa * normalImpulse / mass);
    return velocity * (1.0 - loss / speed);
}

/// Relative velocity of the contact points, Eq. (2).
inline Vec2 contactVelocity(const ContactBody& b1, const ContactBody& b2, const Vec2& n) {
    return b1.velocity - b2.velocity - (b1.radius * b1.omega + b2.radius * b2.omega) * perpendicular(n);
}

}  // namespace grainreel::sim
