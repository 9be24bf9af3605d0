// Boundary patches: the inlet schedule switches in time and survives a checkpoint round trip.
#include "components/gas_boundary.hpp"

#include <doctest/doctest.h>

#include <array>
#include <sstream>
#include <vector>

using namespace fb::gas;

// Why: the species transport and the gas read the nozzle state from this resource; the switch
// times (N2 -> CO2 at t0, back at t0 + dt) must be exact and restart-safe.
TEST_CASE("inlet schedule switches at its start times and round-trips through save/load") {
    GasBoundary bc;
    BoundaryPatch p;
    p.name = "nozzle";
    p.face = BoundaryFace::z_lo;
    p.a = {18, 22};
    p.b = {0, 5};
    p.type = BoundaryType::velocity_inlet;
    p.schedule = {{0.0, 0.22, {0.0}}, {1.0, 5.0, {1.0}}, {1.07, 0.22, {0.0}}};
    bc.patches.push_back(p);
    CHECK(bc.patches[0].inlet_velocity(0.5) == 0.22);
    CHECK(bc.patches[0].inlet_velocity(1.0) == 5.0);
    CHECK(bc.patches[0].inlet_composition(1.03)[0] == 1.0);
    CHECK(bc.patches[0].inlet_velocity(1.2) == 0.22);
    CHECK(bc.find(BoundaryFace::z_lo, 18, 4) != nullptr);
    CHECK(bc.find(BoundaryFace::z_lo, 22, 4) == nullptr); // half-open rectangle
    std::stringstream ss;
    bc.save(ss);
    GasBoundary r;
    r.load(ss);
    REQUIRE(r.patches.size() == 1);
    CHECK(r.patches[0].name == "nozzle");
    CHECK(r.patches[0].a == p.a);
    CHECK(r.patches[0].schedule.size() == 3);
    CHECK(r.patches[0].schedule[2].t_start == 1.07);
    CHECK(r.patches[0].inlet_composition(1.05) == std::vector<double>{1.0});
}

// Why: the gas step, gas_to_cells and the species transport take every boundary face's patch
// from owners() (the patches painted in order), no longer from find() per face; the two must
// agree face for face, where patches overlap (the later one wins), where a patch reaches past
// the face (clipped) and where no patch is (a wall, nullptr).
TEST_CASE("owners() gives find() for every boundary face") {
    GasBoundary bc;
    auto patch = [](BoundaryFace f, std::array<int, 2> a, std::array<int, 2> b, BoundaryType t) {
        BoundaryPatch p;
        p.face = f;
        p.a = a;
        p.b = b;
        p.type = t;
        return p;
    };
    bc.patches = {patch(BoundaryFace::z_lo, {0, 9}, {0, 4}, BoundaryType::velocity_inlet),
                  patch(BoundaryFace::z_lo, {3, 6}, {1, 3}, BoundaryType::velocity_inlet),
                  patch(BoundaryFace::z_lo, {7, 30}, {-2, 2}, BoundaryType::free_slip_wall),
                  patch(BoundaryFace::y_hi, {2, 5}, {0, 7}, BoundaryType::pressure_outlet)};
    const int na = 9, nb = 4;
    for (int f = 0; f < 6; ++f) {
        std::vector<const BoundaryPatch*> own;
        bc.owners(static_cast<BoundaryFace>(f), na, nb, own);
        REQUIRE(own.size() == std::size_t(na * nb));
        int mismatches = 0;
        for (int ib = 0; ib < nb; ++ib)
            for (int ia = 0; ia < na; ++ia)
                mismatches += own[std::size_t(ia + na * ib)] != bc.find(static_cast<BoundaryFace>(f), ia, ib);
        CAPTURE(f);
        CHECK(mismatches == 0);
    }
    // The overlap's later patch owns it.
    std::vector<const BoundaryPatch*> own;
    bc.owners(BoundaryFace::z_lo, na, nb, own);
    CHECK(own[std::size_t(4 + na * 2)] == &bc.patches[1]);
}
