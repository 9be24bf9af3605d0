// Bubble labelling on synthetic voids of known geometry.
#include "synthetic.hpp"
#include "engine/errors.hpp"
#include "systems/bubbles/labelling.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

using namespace fb::bubbles;
using fb::bubbles::test::Void;

namespace {
constexpr double pi = std::numbers::pi;
constexpr double h = 1e-3; // cell size [m]

// Area bound for a digitised convex region (cells whose centre is inside). Every cell of the
// digitisation lies within delta = h/sqrt(2) (half the cell diagonal) of the region's boundary
// or inside it, and every point at depth > delta is covered, so (Steiner's formula for convex
// bodies) |A_cells - A| <= P delta + pi delta^2, with P the perimeter.
double area_tol(double perimeter) {
    const double delta = h / std::sqrt(2.0);
    return perimeter * delta + pi * delta * delta;
}

// |D_b - D| from the area bound: D = sqrt(4A/pi), dD = 2 dA / (pi D).
double diameter_tol(double d, double perimeter) { return 2 * area_tol(perimeter) / (pi * d); }
} // namespace

TEST_CASE("circular void: D_b and centroid to the grid's resolution") {
    // Why: D_b = sqrt(4 A_b / pi) and the centroid are the basis of every later number.
    const double R = 8.3e-3;
    for (auto [xc, zc] : {std::pair{20e-3, 30e-3}, std::pair{20.37e-3, 29.81e-3}}) {
        auto b = test::dense_bed(40, 60, h);
        test::paint(b, Void{xc, zc, R, R});
        const auto L = label_bubbles(b, LabelOptions{});
        REQUIRE(L.bubbles.size() == 1);
        const auto& bb = L.bubbles[0];
        CHECK(std::abs(bb.d_b - 2 * R) <= diameter_tol(2 * R, 2 * pi * R));
        CHECK(std::abs(bb.area - pi * R * R) <= area_tol(2 * pi * R));
        // Centroid: exact (to round-off) when the centre is on a cell corner, since the digitised
        // set is then mirror-symmetric about it; otherwise within half a cell, the resolution of
        // the cell centres it is built from.
        const double tol = (xc == 20e-3) ? 1e-12 : h / 2;
        CHECK(std::abs(bb.x - xc) <= tol);
        CHECK(std::abs(bb.z - zc) <= tol);
        MESSAGE("D_b = " << bb.d_b << " (exact " << 2 * R << ", tol "
                         << diameter_tol(2 * R, 2 * pi * R) << "), x err " << bb.x - xc
                         << ", z err " << bb.z - zc);
    }
}

TEST_CASE("elliptic void: area, D_b and aspect ratio") {
    // Why: Geldart B bubbles are flattened/elongated; the aspect ratio from second moments must
    // give b/a for an ellipse.
    const double a = 6e-3, bz = 10e-3;
    auto b = test::dense_bed(40, 60, h);
    test::paint(b, Void{20.2e-3, 30.1e-3, a, bz});
    const auto L = label_bubbles(b, LabelOptions{});
    REQUIRE(L.bubbles.size() == 1);
    const auto& bb = L.bubbles[0];
    // Ramanujan's perimeter of the ellipse (error < 1e-5 relative here, negligible).
    const double P = pi * (3 * (a + bz) - std::sqrt((3 * a + bz) * (a + 3 * bz)));
    CHECK(std::abs(bb.area - pi * a * bz) <= area_tol(P));
    CHECK(std::abs(bb.d_b - 2 * std::sqrt(a * bz)) <= diameter_tol(2 * std::sqrt(a * bz), P));
    // Each variance is a second moment over the region: the boundary band of width delta changes
    // it by at most ~ (P delta / A) relative at lever arm <= the semi-axis, i.e. a relative error
    // of 2 P delta / A in var (var ~ axis^2 / 4 vs. max lever axis^2): the ratio of square roots
    // then errs by at most 2 P delta / A relative.
    const double rel = 2 * P * (h / std::sqrt(2.0)) / (pi * a * bz);
    CHECK(std::abs(bb.aspect_moments / (bz / a) - 1) <= rel);
    MESSAGE("aspect " << bb.aspect_moments << " vs " << bz / a << " (tol rel " << rel
                      << "), extent aspect " << bb.aspect_extent);
}

TEST_CASE("two touching voids: separate or merged as the threshold says") {
    // Why: a neck of intermediate porosity between two voids must split them at a threshold
    // above the neck porosity and join them below it.
    auto b = test::dense_bed(40, 40, h);
    const int n1 = test::paint(b, Void{12.5e-3, 20e-3, 5e-3, 5e-3});
    const int n2 = test::paint(b, Void{27.5e-3, 20e-3, 5e-3, 5e-3});
    // The voids span x in (7.5, 17.5) and (22.5, 32.5) mm; a neck of eps = 0.82 joins them
    // along the rows z = 19..21 mm.
    int neck = 0;
    for (int i = 17; i < 23; ++i)
        for (int k = 19; k < 21; ++k)
            if (b.eps[b.index(i, 0, k)] < 0.82) {
                b.eps[b.index(i, 0, k)] = 0.82;
                ++neck;
            }
    LabelOptions o;
    o.threshold = 0.85;
    auto L = label_bubbles(b, o);
    REQUIRE(L.bubbles.size() == 2);
    CHECK(L.bubbles[0].cells == n1);
    CHECK(L.bubbles[1].cells == n2);
    o.threshold = 0.80;
    L = label_bubbles(b, o);
    REQUIRE(L.bubbles.size() == 1);
    CHECK(L.bubbles[0].cells == n1 + n2 + neck);
}

TEST_CASE("connectivity: diagonal contact joins only with 8-connectivity") {
    // Why: the default (4) must not merge cells that share only a corner.
    auto b = test::dense_bed(10, 10, h);
    b.eps[b.index(3, 0, 3)] = 1;
    b.eps[b.index(4, 0, 4)] = 1;
    LabelOptions o;
    CHECK(label_bubbles(b, o).bubbles.size() == 2);
    o.connectivity = 8;
    CHECK(label_bubbles(b, o).bubbles.size() == 1);
    o.connectivity = 6;
    CHECK_THROWS_AS((void)label_bubbles(b, o), fb::ConfigError);
}

TEST_CASE("freeboard excluded; C_b, C_e and clouds are gas-volume weighted") {
    // Why: the freeboard (eps = 1) would otherwise be one giant bubble, and C_e / cloud means
    // enter K_be directly.
    auto b = test::dense_bed(20, 40, h, 0.0);
    for (int k = 30; k < 40; ++k) // freeboard rows
        for (int i = 0; i < 20; ++i)
            b.eps[b.index(i, 0, k)] = 1.0;
    const int n = test::paint(b, Void{10e-3, 12e-3, 3.2e-3, 3.2e-3, 1.0, 0.04});
    // Cloud ring: the emulsion cells right of the bubble at C = 0.03 (75 % of C_b) -> in the
    // 62.5 % and 73 % clouds; cells at 0.026 (65 %) only in the 62.5 % cloud.
    const auto& L0 = label_bubbles(b, LabelOptions{});
    REQUIRE(L0.bubbles.size() == 1);
    int ring = 0;
    for (int k = 0; k < 30; ++k)
        for (int i = 0; i + 1 < 20; ++i)
            if (L0.label[b.index(i, 0, k)] == 1 && L0.label[b.index(i + 1, 0, k)] == 0) {
                b.conc[b.index(i + 1, 0, k)] = 0.03;
                if (i + 2 < 20 && L0.label[b.index(i + 2, 0, k)] == 0)
                    b.conc[b.index(i + 2, 0, k)] = 0.026;
                ++ring;
            }
    const auto L = label_bubbles(b, LabelOptions{});
    CHECK(L.summary.bed_height == doctest::Approx(30e-3).scale(0).epsilon(1e-12));
    REQUIRE(L.bubbles.size() == 1);
    const auto& bb = L.bubbles[0];
    CHECK(bb.cells == n);
    CHECK(bb.c_b == doctest::Approx(0.04).scale(0).epsilon(1e-12));
    CHECK(bb.c_b_std == doctest::Approx(0.0).epsilon(1e-12));
    CHECK(bb.content == doctest::Approx(1000 * 0.04 * n * h * h * h).scale(0).epsilon(1e-12));
    CHECK(bb.cloud_cells[1] == ring);
    CHECK(bb.c_cloud[1] == doctest::Approx(0.03).scale(0).epsilon(1e-12));
    CHECK(bb.cloud_cells[0] == 2 * ring);
    CHECK(bb.c_cloud[0] == doctest::Approx(0.028).scale(0).epsilon(1e-12)); // equal eps: plain mean
    // Bulk emulsion: all non-bubble bed cells (eps 0.4 each), mean of C.
    const int emulsion = 20 * 30 - n;
    CHECK(L.summary.c_e == doctest::Approx((ring * 0.03 + ring * 0.026) / emulsion).scale(0).epsilon(1e-12));
}
