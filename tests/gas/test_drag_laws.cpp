// Drag laws against their limits.
#include "systems/coupling/drag_laws.hpp"

#include <doctest/doctest.h>

using namespace fb::drag;

// Why: every law must reduce to Stokes drag, beta/(1-eps) = 18 mu / d^2, for a lone sphere at
// Re -> 0 (Wen-Yu and Beetstra both do, exactly); the combination must switch at eps = 0.8.
TEST_CASE("dilute Stokes limit and the Ergun / Wen-Yu switch") {
    const double mu = 1.8e-5, d = 5e-4, rho = 1.2;
    const double stokes = 18 * mu / (d * d);
    CHECK(WenYu1966{}.coefficient(1.0, rho, mu, d, 0.0) == doctest::Approx(stokes).scale(0).epsilon(1e-14));
    CHECK(Beetstra2007{}.coefficient(1.0, rho, mu, d, 0.0) == doctest::Approx(stokes).scale(0).epsilon(1e-14));
    const GidaspowCombined g;
    CHECK(g.coefficient(0.79, rho, mu, d, 0.1) == Ergun1952{}.coefficient(0.79, rho, mu, d, 0.1));
    CHECK(g.coefficient(0.80, rho, mu, d, 0.1) == WenYu1966{}.coefficient(0.80, rho, mu, d, 0.1));
    // Wen-Yu, Re = 1: C_d Re = 24 (1 + 0.15).
    const double slip = mu / (rho * d);
    CHECK(WenYu1966{}.coefficient(1.0, rho, mu, d, slip) == doctest::Approx(stokes * 1.15).scale(0).epsilon(1e-14));
}

// Why: Beetstra's low-Re dense limit is Carman-Kozeny-like: at eps = 0.4, Re -> 0,
// F = 10*0.6/0.16 + 0.16*(1 + 1.5 sqrt(0.6)) = 37.84 (their eq. for the Stokes part).
TEST_CASE("Beetstra 2007 dense Stokes part") {
    const double mu = 1.8e-5, d = 5e-4;
    const double F = 10 * 0.6 / 0.16 + 0.16 * (1 + 1.5 * std::sqrt(0.6));
    CHECK(Beetstra2007{}.coefficient(0.4, 1.2, mu, d, 0.0) == doctest::Approx(18 * mu * 0.4 * F / (d * d)).scale(0).epsilon(1e-14));
}

TEST_CASE("unknown law names list the valid ones") {
    CHECK(std::holds_alternative<Beetstra2007>(make_drag_model("beetstra-2007")));
    CHECK_THROWS_WITH_AS((void)make_drag_model("stokes"), doctest::Contains("gidaspow"), std::invalid_argument);
}
