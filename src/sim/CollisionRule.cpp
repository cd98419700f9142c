#include "sim/CollisionRule.hpp"

#include <algorithm>
#include <cmath>

namespace grainreel::sim {

ContactResult resolveContact(const ContactBody& b1, const ContactBody& b2, const Vec2& n, const Material& material,
                             bool rough) {
    ContactResult result{Vec2::Zero(), 0.0, 0.0, -1.0, 0.0, 0.0, false};
    const Vec2 vc = contactVelocity(b1, b2, n);
    const double vn = vc.dot(n);
    if (!(vn < 0.0)) return result;  // separating or grazing: nothing to resolve

    // Reduced mass m_12 (m_2 = inf for a wall gives m_12 = m_1), Eq. (1).
    const double invMass = 1.0 / b1.mass + (std::isinf(b2.mass) ? 0.0 : 1.0 / b2.mass);
    const double m12 = 1.0 / invMass;
    const double normalImpulse = -m12 * (1.0 + material.normalRestitution) * vn;
    result.normalImpulse = normalImpulse;
    result.impulse = normalImpulse * n;
    if (!rough) return result;

    // Tangential part: effective mass 1/m_t = 1/m_1 + 1/m_2 + r_1^2/I_1 + r_2^2/I_2, which is
    // m_12 q/(1+q) for equal q -- the paper's (2/7) m_12 for solid spheres.
    const Vec2 t = perpendicular(n);
    const double vt = vc.dot(t);
    if (vt == 0.0) return result;
    double invTangentialMass = invMass + b1.radius * b1.radius / b1.inertia;
    if (!std::isinf(b2.inertia)) invTangentialMass += b2.radius * b2.radius / b2.inertia;
    const double mt = 1.0 / invTangentialMass;

    // beta = min(beta_0, beta_1), Eq. (3); beta_1 caps |Delta P_t| at mu |Delta P_n| (Coulomb):
    // mt (1 + beta_1) |v_t| = mu |Delta P_n|.
    const double beta1 = -1.0 + material.friction * normalImpulse / (mt * std::abs(vt));
    const double beta = std::min(material.maxTangentialRestitution, beta1);
    result.beta = beta;
    result.coulomb = beta1 < material.maxTangentialRestitution;
    const double tangentialImpulse = -mt * (1.0 + beta) * vt;
    result.tangentialImpulse = tangentialImpulse;
    result.impulse += tangentialImpulse * t;

    // Torque about each centre: the contact point is at -r_1 n from body 1 and +r_2 n from
    // body 2, which receives -Delta P; both give Delta omega_i = -r_i (t . Delta P) / I_i.
    result.deltaOmega1 = -b1.radius * tangentialImpulse / b1.inertia;
    if (!std::isinf(b2.inertia)) result.deltaOmega2 = -b2.radius * tangentialImpulse / b2.inertia;
    return result;
}

}  // namespace grainreel::sim
