// Mass-transfer correlations against values worked by hand (SPEC.md §6).
#include "systems/bubbles/correlations.hpp"

#include <doctest/doctest.h>

using namespace fb::bubbles::correlation;

TEST_CASE("Davidson-Harrison 2-D: the SPEC check value") {
    // Why: SPEC §6 gives it. By hand: 4/D_b = 1250 1/m; 2 U_mf/pi = 3.756e-3 m/s;
    // 0.6 sqrt(1.65e-5) (9.81/3.2e-3)^(1/4) = 0.6 * 4.062e-3 * 7.441 = 1.8135e-2 m/s;
    // K = 1250 (3.756e-3 + 1.8135e-2) = 27.36 1/s (SPEC rounds to 27.4).
    MassTransferInputs in{3.2e-3, 1.65e-5, 5.9e-3};
    const auto k = davidson_harrison_1963_2d(in);
    CHECK(k.total == doctest::Approx(27.36).scale(0).epsilon(5e-4)); // 4 hand digits
    CHECK(k.total == doctest::Approx(27.4).scale(0).epsilon(2e-3));  // SPEC's 3 digits
    CHECK(k.convective == doctest::Approx(4.695).epsilon(5e-4));
    CHECK(k.diffusive == doctest::Approx(22.67).scale(0).epsilon(5e-4));
}

TEST_CASE("Davidson-Harrison 3-D, Kunii-Levenspiel and Chiba-Kobayashi") {
    // Why: each formula's constants and exponents. Inputs: D_b = 1 cm, U_mf = 0.22 m/s,
    // D = 1.65e-5 m^2/s, U_b = 0.3 m/s, eps_mf = 0.4, f_w = 0.2. By hand:
    //   4.5 U_mf/D_b = 99.0; 5.85 * 4.062e-3 * 9.81^(1/4) (=1.770) / 0.01^(5/4) (=3.162e-3) = 13.30
    //   K_bc = 112.3; sqrt(D eps U_b / D_b^3) = sqrt(1.98) = 1.4071; K_ce = 6.77 * 1.4071 = 9.526
    //   K_be(K-L) = 1/(1/112.3 + 1/9.526) = 8.781
    //   C-K 2-D = 4.52/0.8 * 1.4071 = 7.950; 3-D = 6.78/0.8 * 1.4071 = 11.93
    MassTransferInputs in{1e-2, 1.65e-5, 0.22, 0.3, 0.4, 0.2};
    const auto dh = davidson_harrison_1963_3d(in);
    CHECK(dh.convective == doctest::Approx(99.0).scale(0).epsilon(1e-12));
    CHECK(dh.diffusive == doctest::Approx(13.30).scale(0).epsilon(5e-4));
    const auto kl = kunii_levenspiel_1991(in);
    CHECK(kl.k_bc == doctest::Approx(112.3).scale(0).epsilon(5e-4));
    CHECK(kl.k_ce == doctest::Approx(9.526).epsilon(5e-4));
    CHECK(kl.k_be == doctest::Approx(8.781).epsilon(5e-4));
    CHECK(chiba_kobayashi_1970(in, chiba_kobayashi_c_2d) == doctest::Approx(7.950).epsilon(5e-4));
    CHECK(chiba_kobayashi_1970(in, chiba_kobayashi_c_3d) == doctest::Approx(11.93).scale(0).epsilon(5e-4));
}
