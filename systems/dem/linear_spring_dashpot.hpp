#pragma once
// Linear spring-dashpot contact with a tangential spring and Coulomb friction
// (Cundall & Strack, Geotechnique 29 (1979) 47-65; SPEC.md §2):
//   F_n = -(k_n delta + eta_n v_n) n,          eta_n = 2 zeta_n sqrt(m_ab k_n)
//   F_t = -k_t delta_t - eta_t v_t,            eta_t = 2 zeta_t sqrt((2/7) m_ab k_t)
//   zeta = -ln e / sqrt(pi^2 + ln^2 e)
//   |F_t| > mu_f |F_n|  ->  F_t = mu_f |F_n| F_t/|F_t|,  delta_t = -(F_t + eta_t v_t)/k_t
// with v_n = n . v_rel, v_t = v_rel - v_n n, and delta_t advanced by v_t dt after being rotated
// into the current tangent plane (its magnitude kept: a rigid rotation of the pair stores no
// energy). On sliding the spring is reset so that spring plus dashpot give exactly the Coulomb
// force, so the force is continuous when the contact sticks again.
//
// Units: k [N/m], delta [m], v [m/s], eta [kg/s], F [N].
// The normal force is not clamped at zero: the closed-form restitution
//   e_n = exp(-pi zeta_n / sqrt(1 - zeta_n^2))  and duration  t_c = pi / sqrt(k_n/m_ab - (eta_n/2m_ab)^2)
// hold for the contact that ends when the overlap returns to zero, which is what this law does.
// The 2/7 is the tangential effective mass of two solid spheres (I = m d^2/10) in a sticking
// contact, so e_t is the tangential restitution of the contact point.
#include "engine/errors.hpp"
#include "systems/dem/contact_law.hpp"

#include <cmath>
#include <string>

namespace fb::contact {

class LinearSpringDashpot {
public:
    static constexpr std::string_view name = "cundall-strack-1979";

    explicit LinearSpringDashpot(const dem::ContactMaterial& m)
        : k_n_(m.k_n), k_t_(m.k_t), mu_f_(m.mu_f),
          c_n_(2 * m.zeta_n() * std::sqrt(m.k_n)),
          c_t_(2 * m.zeta_t() * std::sqrt(2.0 / 7.0 * m.k_t)) {
        auto bad = [](const char* key, double v, const char* allowed) {
            throw ConfigError(key, std::to_string(v), allowed);
        };
        if (!(m.k_n > 0))
            bad("k_n", m.k_n, "> 0 N/m");
        if (!(m.k_t > 0))
            bad("k_t", m.k_t, "> 0 N/m");
        if (!(m.e_n > 0 && m.e_n <= 1))
            bad("e_n", m.e_n, "(0, 1]");
        if (!(m.e_t > 0 && m.e_t <= 1))
            bad("e_t", m.e_t, "(0, 1]");
        if (!(m.mu_f >= 0))
            bad("mu_f", m.mu_f, ">= 0");
    }

    // contacts_avx512.cpp repeats this arithmetic eight lanes at a time, operation for operation:
    // change both (tests/dem/determinism_test.cpp fails on a single bit of difference).
    [[nodiscard]] Result evaluate(const Pair& p, Vec3& spring, double dt) const noexcept {
        const Vec3& n = p.n;
        const double v_n = dot(n, p.v_rel);
        const Vec3 v_t = p.v_rel - v_n * n;
        // Rotate the stored spring into the current tangent plane, keeping its length:
        //   s' = s - (n.s) n,   s <- |s| / |s'| s' = (1 - x)^(-1/2) s',   x = (n.s)^2 / |s|^2
        // (|s'|^2 = |s|^2 - (n.s)^2 for |n| = 1). Over one step the tangent plane turns by
        // ~|v_t| dt / (r_a + r_b), so x is ~1e-6 even at 1 m/s; below 1e-4 the series to x^3 is
        // exact in double (the next term, 35/128 x^4, is < 3e-17). 1/|s|^2 depends on the stored
        // spring alone, so its division overlaps the normal's instead of following it: the root
        // and division after the projection were the longest wait of the particle loop.
        const double s2_old = dot(spring, spring);
        if (s2_old > 0) {
            const double inv_s2 = 1.0 / s2_old;
            const double s_n = dot(n, spring);
            spring -= s_n * n;
            const double x = s_n * s_n * inv_s2;
            if (x < 1e-4) {
                spring = (1.0 + x * (0.5 + x * (0.375 + x * 0.3125))) * spring;
            } else {
                const double s2_new = dot(spring, spring);
                if (s2_new > 0)
                    spring = std::sqrt(s2_old / s2_new) * spring;
            }
        }
        spring += dt * v_t;
        // eta = 2 zeta sqrt(m_ab k) = (2 zeta sqrt(k)) sqrt(m_ab): one square root per contact.
        const double sqrt_m = std::sqrt(p.m_ab);
        const double eta_n = c_n_ * sqrt_m;
        const double eta_t = c_t_ * sqrt_m;
        const double f_n = k_n_ * p.delta + eta_n * v_n; // force on a is -f_n n
        Vec3 f_t = -k_t_ * spring - eta_t * v_t;
        const double limit = mu_f_ * std::abs(f_n);
        const double ft2 = dot(f_t, f_t);
        bool sliding = false;
        if (ft2 > limit * limit) {
            f_t = (limit / std::sqrt(ft2)) * f_t;
            spring = (-1.0 / k_t_) * (f_t + eta_t * v_t);
            sliding = true;
        }
        return {f_t - f_n * n, f_t, sliding};
    }

    [[nodiscard]] double k_n() const noexcept { return k_n_; }
    [[nodiscard]] double k_t() const noexcept { return k_t_; }
    [[nodiscard]] double mu_f() const noexcept { return mu_f_; }
    [[nodiscard]] double c_n() const noexcept { return c_n_; }
    [[nodiscard]] double c_t() const noexcept { return c_t_; }

private:
    double k_n_, k_t_, mu_f_;
    double c_n_, c_t_; // 2 zeta_n sqrt(k_n), 2 zeta_t sqrt((2/7) k_t) [sqrt(N/m)]
};

static_assert(ContactLaw<LinearSpringDashpot>);

} // namespace fb::contact
