// Bubble labelling in 3-D and on the depth-averaged field (SPEC.md §4: "for the pseudo-2D beds on
// the centre slice (B) or the depth-averaged field (A), and in 3D on request"), on synthetic voids
// of known volume, gathered from a Grid as the system does.
#include "synthetic.hpp"
#include "engine/errors.hpp"
#include "systems/bubbles/labelling.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

using namespace fb::bubbles;
using fb::bubbles::test::Ellipsoid;
using fb::bubbles::test::Void;

namespace {
constexpr double pi = std::numbers::pi;
constexpr double h = 1e-3; // cell size [m]
// Half the cell diagonal: every point of a cell is within delta of its centre.
const double delta = h * std::sqrt(3.0) / 2;

// The union U of the cells whose centre lies in a convex body K satisfies
// K (-) delta B  subset  U  subset  K (+) delta B  (a cell with its centre in K lies within delta
// of K; a point whose delta-ball is in K lies in a cell whose centre is in K). By Steiner's
// formula V(K (+) dB) = V + S d + M d^2 + 4/3 pi d^3 (S surface, M integral of mean curvature)
// and V - V(K (-) dB) <= S d, so |V(U) - V| <= S d + M d^2 + 4/3 pi d^3.
double volume_tol(double surface, double mean_curvature_integral) {
    return surface * delta + mean_curvature_integral * delta * delta + 4 * pi / 3 * delta * delta * delta;
}

// D = (6 V / pi)^(1/3) over [V - dV, V + dV]: the larger of the two deviations.
double diameter_tol(double v, double dv) {
    const double d = std::cbrt(6 * v / pi);
    return std::max(std::cbrt(6 * (v + dv) / pi) - d, d - std::cbrt(6 * std::max(v - dv, 0.0) / pi));
}

fb::Grid grid_of(int nx, int ny, int nz) {
    fb::Grid g;
    g.n = {nx, ny, nz};
    g.h = {h, h, h};
    return g;
}

// A 3-D block's arrays laid out as the grid's cells (the same index i + nx (j + ny k)).
CellBlock gather(const fb::Grid& g, const CellBlock& b, SliceMode m) {
    return gather_block(g, b.eps.data(), b.conc.data(), m);
}
} // namespace

TEST_CASE("3-D sphere: volume-equivalent D_b and centroid to the grid's resolution") {
    // Why: the 3-D mode reports D_b = (6 V_b / pi)^(1/3); a planar formula (area 0) or a wrong
    // cell volume would be far outside the bound. For a sphere the containment above gives
    // (R - delta)^3 <= 3 V_b / (4 pi) <= (R + delta)^3, i.e. |D_b - 2R| <= 2 delta = sqrt(3) h.
    const double R = 6.2e-3;
    for (auto c : {std::array<double, 3>{12e-3, 12e-3, 14e-3}, std::array<double, 3>{12.5e-3, 12e-3, 14.5e-3},
                   std::array<double, 3>{12.31e-3, 11.77e-3, 14.13e-3}}) {
        CAPTURE(c[0]);
        auto b = test::dense_box(24, 24, 30, h);
        const int n = test::paint(b, Ellipsoid{c[0], c[1], c[2], R, R, R});
        const auto L = label_bubbles(gather(grid_of(24, 24, 30), b, SliceMode::full_3d), LabelOptions{});
        REQUIRE(L.bubbles.size() == 1);
        const auto& bb = L.bubbles[0];
        // Exact bookkeeping: the painted cells, their volume, and the 3-D diameter formula.
        CHECK(bb.cells == n);
        CHECK(bb.volume == doctest::Approx(n * h * h * h).scale(0).epsilon(1e-12));
        CHECK(bb.area == 0.0);
        CHECK(bb.d_b == doctest::Approx(std::cbrt(6 * bb.volume / pi)).scale(0).epsilon(1e-12));
        CHECK(std::abs(bb.d_b - 2 * R) <= 2 * delta);
        // Centroid: on a cell corner or a cell centre in each axis the digitised set is mirror
        // symmetric about the sphere's centre, so the centroid is exact to round-off. At a general
        // offset: within half a cell in each axis (the resolution of the cell centres).
        const bool symmetric = c[0] != 12.31e-3;
        const double tol = symmetric ? 1e-12 : h / 2;
        CHECK(std::abs(bb.x - c[0]) <= tol);
        CHECK(std::abs(bb.y - c[1]) <= tol);
        CHECK(std::abs(bb.z - c[2]) <= tol);
        MESSAGE("3-D sphere: D_b = " << bb.d_b << " vs " << 2 * R << " (tol " << 2 * delta
                                     << "), centroid err " << bb.x - c[0] << ", " << bb.y - c[1]
                                     << ", " << bb.z - c[2]);
    }
}

TEST_CASE("3-D ellipsoid: D_b = 2 (abc)^(1/3) to the Steiner bound; translation by a cell") {
    // Why: bubbles are not spheres. The bound uses S from Thomsen's formula (p = 1.6075, error
    // below 1.061 %, taken as +1.1 %) and M = 2 pi (mean width) <= 4 pi a_max.
    const double a = 5e-3, bb_ = 4e-3, c = 7e-3;
    const double p = 1.6075;
    const double S = 1.011 * 4 * pi *
                     std::pow((std::pow(a * bb_, p) + std::pow(a * c, p) + std::pow(bb_ * c, p)) / 3, 1 / p);
    const double V = 4 * pi / 3 * a * bb_ * c;
    const double tol = diameter_tol(V, volume_tol(S, 4 * pi * c));
    auto b = test::dense_box(24, 20, 30, h);
    test::paint(b, Ellipsoid{12e-3, 10e-3, 15e-3, a, bb_, c});
    const auto L = label_bubbles(gather(grid_of(24, 20, 30), b, SliceMode::full_3d), LabelOptions{});
    REQUIRE(L.bubbles.size() == 1);
    const auto& e = L.bubbles[0];
    CHECK(std::abs(e.d_b - 2 * std::cbrt(a * bb_ * c)) <= tol);
    // Centre on a cell corner in every axis: mirror symmetric, centroid exact.
    CHECK(std::abs(e.x - 12e-3) <= 1e-12);
    CHECK(std::abs(e.y - 10e-3) <= 1e-12);
    CHECK(std::abs(e.z - 15e-3) <= 1e-12);
    // Elongated in z: the aspect ratio from the moments is above 1 (c/a = 1.4).
    CHECK(e.aspect_moments > 1.2);
    // The same body one cell up: the same cells shifted, so the same D_b and z + h exactly.
    auto b2 = test::dense_box(24, 20, 30, h);
    test::paint(b2, Ellipsoid{12e-3, 10e-3, 16e-3, a, bb_, c});
    const auto L2 = label_bubbles(gather(grid_of(24, 20, 30), b2, SliceMode::full_3d), LabelOptions{});
    REQUIRE(L2.bubbles.size() == 1);
    CHECK(L2.bubbles[0].cells == e.cells);
    CHECK(L2.bubbles[0].z == doctest::Approx(e.z + h).scale(0).epsilon(1e-12));
    MESSAGE("3-D ellipsoid: D_b = " << e.d_b << " vs " << 2 * std::cbrt(a * bb_ * c) << " (tol " << tol
                                    << "), aspect " << e.aspect_moments);
}

TEST_CASE("3-D ellipsoid: the volume averaged over sub-cell shifts converges to 4/3 pi abc") {
    // Why: a sharper check of the volume bookkeeping than one digitisation allows. Shifting the
    // body by (p + 1/2) h/m - h/2, p = 0..m-1, in each axis and averaging V_b over the m^3
    // labellings counts the points of the m-times finer lattice inside it, times (h/m)^3: the
    // digitisation of the grid h/m, so the bound above holds with delta / m.
    const double a = 5e-3, bz = 4e-3, c = 7e-3, p = 1.6075;
    const double S = 1.011 * 4 * pi *
                     std::pow((std::pow(a * bz, p) + std::pow(a * c, p) + std::pow(bz * c, p)) / 3, 1 / p);
    const double V = 4 * pi / 3 * a * bz * c;
    const int m = 6;
    const double d = delta / m;
    const double tol = S * d + 4 * pi * c * d * d + 4 * pi / 3 * d * d * d;
    double sum = 0;
    for (int px = 0; px < m; ++px)
        for (int py = 0; py < m; ++py)
            for (int pz = 0; pz < m; ++pz) {
                auto shift = [&](int q) { return ((q + 0.5) / m - 0.5) * h; };
                auto b = test::dense_box(24, 20, 30, h);
                test::paint(b, Ellipsoid{12e-3 + shift(px), 10e-3 + shift(py), 15e-3 + shift(pz), a, bz, c});
                const auto L = label_bubbles(b, LabelOptions{});
                REQUIRE(L.bubbles.size() == 1);
                sum += L.bubbles[0].volume;
            }
    const double mean = sum / (m * m * m);
    CHECK(std::abs(mean - V) <= tol);
    MESSAGE("mean V_b over " << m * m * m << " shifts: " << mean << " vs " << V << " (tol " << tol
                             << ", " << tol / V * 100 << " %)");
}

TEST_CASE("3-D: face connectivity, touching spheres merge or separate with the threshold") {
    // Why: 6-connectivity is the 3-D default; edge-only contact must not join two voids, and a
    // neck of eps 0.82 must split them at 0.85 and join them at 0.80, as in the planar case.
    auto b = test::dense_box(10, 10, 10, h);
    b.eps[b.index(3, 3, 3)] = 1;
    b.eps[b.index(4, 4, 3)] = 1; // shares an edge only
    b.eps[b.index(7, 7, 7)] = 1;
    b.eps[b.index(7, 7, 8)] = 1; // shares a face
    LabelOptions o;
    CHECK(label_bubbles(b, o).bubbles.size() == 3);
    o.connectivity = 8;
    CHECK_THROWS_AS((void)label_bubbles(b, o), fb::ConfigError);

    auto t = test::dense_box(30, 12, 20, h);
    const int n1 = test::paint(t, Ellipsoid{9e-3, 6e-3, 10e-3, 4e-3, 4e-3, 4e-3});
    const int n2 = test::paint(t, Ellipsoid{21e-3, 6e-3, 10e-3, 4e-3, 4e-3, 4e-3});
    int neck = 0; // cells x in [12, 18) mm, y in [5, 7), z in [9, 11) mm that are not void
    for (int i = 12; i < 18; ++i)
        for (int j = 5; j < 7; ++j)
            for (int k = 9; k < 11; ++k)
                if (t.eps[t.index(i, j, k)] < 0.82) {
                    t.eps[t.index(i, j, k)] = 0.82;
                    ++neck;
                }
    o = LabelOptions{};
    auto L = label_bubbles(t, o);
    REQUIRE(L.bubbles.size() == 2);
    CHECK(L.bubbles[0].cells + L.bubbles[1].cells == n1 + n2);
    o.threshold = 0.80;
    L = label_bubbles(t, o);
    REQUIRE(L.bubbles.size() == 1);
    CHECK(L.bubbles[0].cells == n1 + n2 + neck);
}

TEST_CASE("3-D: C_b, its spatial standard deviation, C_e and the bed surface") {
    // Why: the 3-D means must be gas-volume weighted like the planar ones, and the freeboard
    // (rows whose mean eps over x and y is above 0.95) excluded.
    auto b = test::dense_box(8, 6, 12, h, 0.002);
    for (int k = 10; k < 12; ++k)
        for (int j = 0; j < 6; ++j)
            for (int i = 0; i < 8; ++i)
                b.eps[b.index(i, j, k)] = 1.0;
    // Four face-connected bubble cells, (eps, C): (1, 0.01), (1, 0.03), (0.9, 0.02), (0.9, 0.04).
    // By hand: sum w = 3.8 V, sum w C = 0.094 V -> C_b = 0.0247368; sum w C^2 = 28e-4 V ->
    // var = 28e-4 / 3.8 - C_b^2 = 1.24931e-4 -> std = 0.0111772 mol/L.
    const int cells[4][3] = {{3, 2, 4}, {4, 2, 4}, {3, 3, 4}, {4, 3, 4}};
    const double eps[4] = {1, 1, 0.9, 0.9}, conc[4] = {0.01, 0.03, 0.02, 0.04};
    for (int q = 0; q < 4; ++q) {
        b.eps[b.index(cells[q][0], cells[q][1], cells[q][2])] = eps[q];
        b.conc[b.index(cells[q][0], cells[q][1], cells[q][2])] = conc[q];
    }
    const auto L = label_bubbles(b, LabelOptions{});
    CHECK(L.summary.bed_height == doctest::Approx(10e-3).scale(0).epsilon(1e-12));
    REQUIRE(L.bubbles.size() == 1);
    const auto& bb = L.bubbles[0];
    CHECK(bb.cells == 4);
    CHECK(bb.gas_volume == doctest::Approx(3.8 * h * h * h).scale(0).epsilon(1e-12));
    CHECK(bb.c_b == doctest::Approx(0.0247368).scale(0).epsilon(1e-5));
    CHECK(bb.c_b_std == doctest::Approx(0.0111772).scale(0).epsilon(1e-5));
    CHECK(bb.content == doctest::Approx(1000 * 0.094 * h * h * h).scale(0).epsilon(1e-12));
    // Emulsion: every other bed cell, all at eps 0.4 and C = 0.002.
    CHECK(L.summary.c_e == doctest::Approx(0.002).scale(0).epsilon(1e-12));
    // Cloud: the emulsion face-neighbours of the bubble are at 0.002 < 62.5 % of C_b: empty.
    CHECK(bb.cloud_cells[0] == 0);
    CHECK(std::isnan(bb.c_cloud[0]));
}

TEST_CASE("depth average: a cylinder through the whole depth is the planar disc") {
    // Why: Geldart A runs are analysed on the depth average. A void that fills the depth has
    // eps_avg = 1 in its columns, so the planar labelling must find the digitised disc: D_b, the
    // centroid and the cell count exactly as for the disc itself; C is averaged with weight eps,
    // so the tracer content is the 3-D content to round-off.
    const int nx = 30, ny = 4, nz = 40;
    const double R = 6e-3, xc = 15e-3, zc = 20e-3; // centre on a cell corner
    auto b3 = test::dense_box(nx, ny, nz, h, 0.0);
    double content3 = 0; // 1000 C eps V over the 3-D void cells [mol]
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const double x = (i + 0.5) * h, z = (k + 0.5) * h;
                if ((x - xc) * (x - xc) + (z - zc) * (z - zc) < R * R) {
                    const std::size_t c = b3.index(i, j, k);
                    b3.eps[c] = 1.0;
                    b3.conc[c] = 0.02 * (1 + j); // 0.02 .. 0.08, mean 0.05
                    content3 += 1000 * b3.conc[c] * h * h * h;
                }
            }
    auto disc = test::dense_bed(nx, nz, h);
    const int n = test::paint(disc, Void{xc, zc, R, R});
    const fb::Grid g = grid_of(nx, ny, nz);
    const CellBlock avg = gather(g, b3, SliceMode::depth_average);
    REQUIRE(avg.planar());
    CHECK(avg.h[1] == doctest::Approx(ny * h).scale(0).epsilon(1e-12));
    const auto L = label_bubbles(avg, LabelOptions{});
    const auto D = label_bubbles(disc, LabelOptions{});
    REQUIRE(L.bubbles.size() == 1);
    REQUIRE(D.bubbles.size() == 1);
    const auto& bb = L.bubbles[0];
    CHECK(bb.cells == n);
    CHECK(bb.area == doctest::Approx(n * h * h).scale(0).epsilon(1e-12));
    CHECK(bb.d_b == doctest::Approx(D.bubbles[0].d_b).scale(0).epsilon(1e-12));
    CHECK(bb.volume == doctest::Approx(n * h * h * ny * h).scale(0).epsilon(1e-12));
    CHECK(std::abs(bb.x - xc) <= 1e-12);
    CHECK(std::abs(bb.z - zc) <= 1e-12);
    CHECK(bb.y == doctest::Approx(ny * h / 2).scale(0).epsilon(1e-12)); // the middle of the depth
    CHECK(bb.c_b == doctest::Approx(0.05).scale(0).epsilon(1e-12));
    CHECK(bb.content == doctest::Approx(content3).scale(0).epsilon(1e-12));
    // The 3-D analysis of the same field sees a cylinder of n ny cells.
    const auto L3 = label_bubbles(gather(g, b3, SliceMode::full_3d), LabelOptions{});
    REQUIRE(L3.bubbles.size() == 1);
    CHECK(L3.bubbles[0].cells == n * ny);
    CHECK(L3.bubbles[0].content == doctest::Approx(content3).scale(0).epsilon(1e-12));
}

TEST_CASE("depth average of a void through part of the depth; the centre slice picks j = ny/2") {
    // Why: a void in 2 of 4 cells of depth averages to eps = (2 * 1 + 2 * 0.4) / 4 = 0.7: not a
    // bubble at 0.85, a bubble at 0.65 with gas volume 0.7 V_cell,avg per cell and
    // C = sum C eps / sum eps = 2 * 0.04 / 2.8 = 0.0285714 mol/L. The centre slice (j = 2) does
    // not see a void in j = 0, 1 at all, and sees one in j = 2 whole.
    const int nx = 20, ny = 4, nz = 20;
    auto b3 = test::dense_box(nx, ny, nz, h, 0.0);
    int n = 0;
    for (int k = 8; k < 12; ++k)
        for (int i = 8; i < 12; ++i) {
            for (int j = 0; j < 2; ++j) {
                b3.eps[b3.index(i, j, k)] = 1.0;
                b3.conc[b3.index(i, j, k)] = 0.04;
            }
            ++n;
        }
    const fb::Grid g = grid_of(nx, ny, nz);
    const CellBlock avg = gather(g, b3, SliceMode::depth_average);
    LabelOptions o;
    CHECK(label_bubbles(avg, o).bubbles.empty());
    o.threshold = 0.65;
    const auto L = label_bubbles(avg, o);
    REQUIRE(L.bubbles.size() == 1);
    CHECK(L.bubbles[0].cells == n);
    CHECK(L.bubbles[0].gas_volume == doctest::Approx(0.7 * n * h * h * ny * h).scale(0).epsilon(1e-12));
    CHECK(L.bubbles[0].c_b == doctest::Approx(0.08 / 2.8).scale(0).epsilon(1e-12));
    CHECK(L.bubbles[0].content == doctest::Approx(1000 * 0.04 * 2 * n * h * h * h).scale(0).epsilon(1e-12));

    CHECK(label_bubbles(gather(g, b3, SliceMode::centre_slice), LabelOptions{}).bubbles.empty());
    for (int k = 8; k < 12; ++k)
        for (int i = 8; i < 12; ++i)
            b3.eps[b3.index(i, ny / 2, k)] = 1.0;
    const CellBlock slice = gather(g, b3, SliceMode::centre_slice);
    CHECK(slice.lo[1] == doctest::Approx(ny / 2 * h).scale(0).epsilon(1e-12));
    const auto S = label_bubbles(slice, LabelOptions{});
    REQUIRE(S.bubbles.size() == 1);
    CHECK(S.bubbles[0].cells == n);
    CHECK(S.bubbles[0].d_b == doctest::Approx(std::sqrt(4 * n * h * h / pi)).scale(0).epsilon(1e-12));
}
