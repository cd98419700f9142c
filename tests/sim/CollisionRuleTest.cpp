// Invariants of the collision rule, Luding et al. Eq. (1)-(3).
#include "sim/CollisionRule.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace grainreel::sim;

namespace {

constexpr double kQ = 0.4;  // solid spheres

ContactBody sphere(double mass, double radius, Vec2 v, double omega) {
    return ContactBody{mass, kQ * mass * radius * radius, radius, v, omega};
}

double kinetic(const ContactBody& b) {
    return 0.5 * b.mass * b.velocity.squaredNorm() + 0.5 * b.inertia * b.omega * b.omega;
}

struct Outcome {
    ContactBody a, b;  ///< after
    ContactResult r;
    ContactBody a0, b0;  ///< before
};

Outcome collide(ContactBody a, ContactBody b, const Vec2& n, const Material& m) {
    const ContactBody a0 = a, b0 = b;
    const ContactResult r = resolveContact(a, b, n, m, m.isRough());
    a.velocity += r.impulse / a.mass;
    a.omega += r.deltaOmega1;
    if (!std::isinf(b.mass)) {
        b.velocity -= r.impulse / b.mass;
        b.omega += r.deltaOmega2;
    }
    return {a, b, r, a0, b0};
}

/// Random approaching contacts with random materials.
struct RandomContacts {
    std::mt19937_64 rng{12345};
    std::uniform_real_distribution<double> u{-1.0, 1.0};
    Material material() { return Material{0.5 * (u(rng) + 1.0), 2.0 * (u(rng) + 1.0), u(rng)}; }
    Outcome next(Material m) {
        const double angle = 3.14159 * u(rng);
        const Vec2 n(std::cos(angle), std::sin(angle));
        ContactBody a = sphere(1.0 + 0.5 * (u(rng) + 1.0), 0.5 + 0.2 * u(rng), Vec2(u(rng), u(rng)), 5.0 * u(rng));
        ContactBody b = sphere(1.0 + 0.5 * (u(rng) + 1.0), 0.5 + 0.2 * u(rng), Vec2(u(rng), u(rng)), 5.0 * u(rng));
        if (contactVelocity(a, b, n).dot(n) >= 0.0) std::swap(a.velocity, b.velocity);
        return collide(a, b, n, m);
    }
};

}  // namespace

TEST(CollisionRule, ConservesLinearMomentum) {
    RandomContacts gen;
    for (int k = 0; k < 1000; ++k) {
        const Material m = gen.material();
        const double angle = k * 0.01;
        const Vec2 n(std::cos(angle), std::sin(angle));
        const ContactBody a = sphere(1.3, 0.5, Vec2(1.0, 0.2), 3.0), b = sphere(0.7, 0.4, Vec2(-0.5, 0.1), -2.0);
        if (contactVelocity(a, b, n).dot(n) >= 0.0) continue;
        const Outcome o = collide(a, b, n, m);
        const Vec2 before = a.mass * a.velocity + b.mass * b.velocity;
        const Vec2 after = o.a.mass * o.a.velocity + o.b.mass * o.b.velocity;
        EXPECT_NEAR((after - before).norm(), 0.0, 1e-14);
    }
}

TEST(CollisionRule, ConservesAngularMomentumAboutTheContactPoint) {
    RandomContacts gen;
    for (int k = 0; k < 1000; ++k) {
        const Material m = gen.material();
        const double angle = 0.3 + k * 0.005;
        const Vec2 n(std::cos(angle), std::sin(angle));
        const ContactBody a = sphere(1.3, 0.5, Vec2(0.2, -1.0), 3.0), b = sphere(0.7, 0.4, Vec2(-0.5, 0.8), -2.0);
        if (contactVelocity(a, b, n).dot(n) >= 0.0) continue;
        const Outcome o = collide(a, b, n, m);
        // Body 1's centre is at +r_1 n from the contact point, body 2's at -r_2 n.
        const auto about = [&](const ContactBody& x, const ContactBody& y) {
            return cross(a.radius * n, x.mass * x.velocity) + x.inertia * x.omega +
                   cross(-b.radius * n, y.mass * y.velocity) + y.inertia * y.omega;
        };
        EXPECT_NEAR(about(o.a, o.b), about(a, b), 1e-13);
    }
}

TEST(CollisionRule, NeverGainsEnergy) {
    RandomContacts gen;
    for (int k = 0; k < 10000; ++k) {
        const Material m = gen.material();
        const Outcome o = gen.next(m);
        EXPECT_LE(kinetic(o.a) + kinetic(o.b), (kinetic(o.a0) + kinetic(o.b0)) * (1.0 + 1e-14));
    }
}

TEST(CollisionRule, EnergyLossMatchesClosedForm) {
    // Delta E = -(1 - eps^2)/2 m12 vn^2 - (1 - beta^2)/2 mt vt^2, mt = q/(1+q) m12 (equal q).
    RandomContacts gen;
    for (int k = 0; k < 2000; ++k) {
        const Material m = gen.material();
        const double angle = 0.1 * k;
        const Vec2 n(std::cos(angle), std::sin(angle));
        const ContactBody a = sphere(1.3, 0.5, Vec2(0.9, -0.3), 4.0), b = sphere(0.7, 0.4, Vec2(-0.5, 0.6), -1.0);
        const Vec2 vc = contactVelocity(a, b, n);
        if (vc.dot(n) >= 0.0) continue;
        const Outcome o = collide(a, b, n, m);
        const double m12 = a.mass * b.mass / (a.mass + b.mass);
        const double mt = kQ / (1.0 + kQ) * m12;
        const double vn = vc.dot(n), vt = vc.dot(perpendicular(n));
        const double expected = -0.5 * (1.0 - m.normalRestitution * m.normalRestitution) * m12 * vn * vn -
                                0.5 * (1.0 - o.r.beta * o.r.beta) * mt * vt * vt;
        EXPECT_NEAR(kinetic(o.a) + kinetic(o.b) - kinetic(a) - kinetic(b), expected, 1e-13);
        // And the contact velocity comes out as -eps vn, -beta vt.
        const Vec2 vcAfter = contactVelocity(o.a, o.b, n);
        EXPECT_NEAR(vcAfter.dot(n), -m.normalRestitution * vn, 1e-13);
        EXPECT_NEAR(vcAfter.dot(perpendicular(n)), -o.r.beta * vt, 1e-13);
    }
}

TEST(CollisionRule, CoulombBranchCapsTangentialImpulse) {
    RandomContacts gen;
    int coulomb = 0, sticking = 0;
    for (int k = 0; k < 5000; ++k) {
        const Material m = gen.material();
        const Outcome o = gen.next(m);
        EXPECT_LE(std::abs(o.r.tangentialImpulse), m.friction * o.r.normalImpulse * (1.0 + 1e-12) + 1e-15);
        EXPECT_LE(o.r.beta, m.maxTangentialRestitution + 1e-15);
        EXPECT_GE(o.r.beta, -1.0);
        if (o.r.coulomb) {
            ++coulomb;
            EXPECT_NEAR(std::abs(o.r.tangentialImpulse), m.friction * o.r.normalImpulse, 1e-12);
        } else {
            ++sticking;
        }
    }
    EXPECT_GT(coulomb, 100);  // both branches were exercised
    EXPECT_GT(sticking, 100);
}

TEST(CollisionRule, PaperBeta1ForSolidSpheres) {
    // beta_1 = -1 - (7/2) mu (1 + eps) cot(gamma) for solid spheres (Luding et al., after Eq. 3).
    const Material m{0.9, 0.1, 1.0};
    const Vec2 n(1.0, 0.0);
    const ContactBody a = sphere(1.0, 0.5, Vec2(-1.0, 2.0), 0.0), b = sphere(1.0, 0.5, Vec2::Zero(), 0.0);
    const ContactResult r = resolveContact(a, b, n, m, true);
    const double cotGamma = -1.0 / 2.0;  // vn / |vt|, gamma in (pi/2, pi]
    EXPECT_NEAR(r.beta, -1.0 - 3.5 * m.friction * (1.0 + m.normalRestitution) * cotGamma, 1e-13);
    EXPECT_TRUE(r.coulomb);
}

TEST(CollisionRule, SwappingTheParticlesMirrorsTheResult) {
    RandomContacts gen;
    for (int k = 0; k < 1000; ++k) {
        const Material m = gen.material();
        const double angle = 0.37 * k;
        const Vec2 n(std::cos(angle), std::sin(angle));
        const ContactBody a = sphere(1.3, 0.5, Vec2(0.9, -0.3), 4.0), b = sphere(0.7, 0.4, Vec2(-0.5, 0.6), -1.0);
        if (contactVelocity(a, b, n).dot(n) >= 0.0) continue;
        const ContactResult ab = resolveContact(a, b, n, m, true);
        const ContactResult ba = resolveContact(b, a, -n, m, true);
        EXPECT_NEAR((ab.impulse + ba.impulse).norm(), 0.0, 1e-14);
        EXPECT_NEAR(ab.deltaOmega1, ba.deltaOmega2, 1e-12);
        EXPECT_NEAR(ab.deltaOmega2, ba.deltaOmega1, 1e-12);
    }
}

TEST(CollisionRule, ElasticSmoothIsReversible) {
    const Material m = Material::elasticSmooth();
    const Vec2 n(0.6, 0.8);
    const ContactBody a = sphere(1.0, 0.5, Vec2(-1.0, -0.5), 2.0), b = sphere(2.0, 0.5, Vec2(0.3, 0.4), 1.0);
    Outcome o = collide(a, b, n, m);
    EXPECT_EQ(o.a.omega, a.omega);  // smooth: no torque
    // Reverse the velocities and collide again: the original state comes back, reversed.
    o.a.velocity = -o.a.velocity;
    o.b.velocity = -o.b.velocity;
    const Outcome back = collide(o.a, o.b, n, m);
    EXPECT_NEAR((back.a.velocity + a.velocity).norm(), 0.0, 1e-14);
    EXPECT_NEAR((back.b.velocity + b.velocity).norm(), 0.0, 1e-14);
}

TEST(CollisionRule, WallActsAsInfiniteMass) {
    // A sphere hitting the floor head-on: v_z -> -eps v_z; m_12 = m_1.
    const Material m{0.8, 0.5, 0.2};
    const ContactBody ball = sphere(2.0, 0.5, Vec2(0.0, -3.0), 0.0);
    const ContactBody wall{kInfinity, kInfinity, 0.0, Vec2::Zero(), 0.0};
    const Outcome o = collide(ball, wall, Vec2(0.0, 1.0), m);
    EXPECT_NEAR(o.a.velocity.y(), 2.4, 1e-14);
    EXPECT_NEAR(o.r.normalImpulse, 2.0 * 1.8 * 3.0, 1e-13);
}

TEST(CollisionRule, WallFrictionSpinsASlidingSphereTowardsRolling) {
    // Sliding right on the floor without spin: friction slows it and spins it clockwise
    // (omega < 0 rolls to the right, z up). With beta_0 = 0 and ample friction the contact point
    // (velocity v_x + omega r on the floor) comes to rest, at the rolling speed v_x / (1 + q).
    const Material m{1.0, 100.0, 0.0};
    const ContactBody ball = sphere(1.0, 0.5, Vec2(1.0, -1.0), 0.0);
    const ContactBody wall{kInfinity, kInfinity, 0.0, Vec2::Zero(), 0.0};
    const Outcome o = collide(ball, wall, Vec2(0.0, 1.0), m);
    EXPECT_LT(o.a.velocity.x(), 1.0);
    EXPECT_LT(o.a.omega, 0.0);
    EXPECT_NEAR(o.a.velocity.x() + o.a.omega * ball.radius, 0.0, 1e-14);  // beta = 0: contact point at rest
    EXPECT_NEAR(o.a.velocity.x(), 1.0 / (1.0 + kQ), 1e-14);
}

TEST(PlateFriction, TakesKappaTimesTheNormalImpulseAgainstTheVelocity) {
    const Vec2 v(3.0, -4.0);                                  // |v| = 5
    const Vec2 after = afterPlateFriction(v, 2.0, 4.0, 0.5);  // loss 0.5 * 4 / 2 = 1
    EXPECT_NEAR(after.norm(), 4.0, 1e-15);
    EXPECT_NEAR(after.normalized().dot(v.normalized()), 1.0, 1e-15);  // the direction stays
}

TEST(PlateFriction, StopsTheBeadAtMostAndLeavesARestingOneAtRest) {
    EXPECT_EQ(afterPlateFriction(Vec2(0.1, 0.0), 1.0, 10.0, 1.0), Vec2(0.0, 0.0));  // sticks on the plate
    EXPECT_EQ(afterPlateFriction(Vec2(0.0, 0.0), 1.0, 10.0, 1.0), Vec2(0.0, 0.0));
    EXPECT_EQ(afterPlateFriction(Vec2(0.3, 0.4), 1.0, 0.0, 1.0), Vec2(0.3, 0.4));  // no impulse, no friction
}
