#pragma once
// Gas boundary conditions: a list of patches on the six faces of the box (SI units).
//
// A patch covers a rectangle of boundary cell faces on one domain face. Its type fixes what the
// gas solver imposes there:
//   velocity_inlet  : normal velocity u_n (into the domain, m/s, superficial = eps u) and the inlet
//                     gas composition (mass fractions y_i, same order as the species list), both
//                     switchable in time by a schedule of (t_start, velocity, composition) entries;
//   pressure_outlet : P = pressure [Pa] (101 325 Pa at the top in the study), zero normal gradient of
//                     velocity and composition; backflow takes the cell's own composition;
//   no_slip_wall    : u = 0 (normal and tangential);
//   free_slip_wall  : u_n = 0, zero tangential shear.
// Faces of the box not covered by any patch are no-slip walls.
//
// The rectangle is given in the two cell indices tangential to the face, in increasing axis order
// (x-/x+: (j, k); y-/y+: (i, k); z-/z+: (i, j)), half-open: a0 <= a < a1, b0 <= b < b1.
//
// The schedule is state that changes during a run (the nozzle turns to CO2 at t0 and back to N2 at
// t0 + dt), so the resource is checkpointable: save/load write the whole patch list.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace fb::gas {

enum class BoundaryFace : std::uint8_t { x_lo = 0, x_hi = 1, y_lo = 2, y_hi = 3, z_lo = 4, z_hi = 5 };

enum class BoundaryType : std::uint8_t {
    velocity_inlet = 0,
    pressure_outlet = 1,
    no_slip_wall = 2,
    free_slip_wall = 3
};

[[nodiscard]] constexpr std::string_view boundary_face_name(BoundaryFace f) noexcept {
    constexpr std::array<std::string_view, 6> n{"x-", "x+", "y-", "y+", "z-", "z+"};
    return n[static_cast<int>(f)];
}

[[nodiscard]] constexpr std::string_view boundary_type_name(BoundaryType t) noexcept {
    constexpr std::array<std::string_view, 4> n{"velocity_inlet", "pressure_outlet",
                                                "no_slip_wall", "free_slip_wall"};
    return n[static_cast<int>(t)];
}

// Axis normal to a face (0 = x, 1 = y, 2 = z) and whether it is the high side.
[[nodiscard]] constexpr int boundary_axis(BoundaryFace f) noexcept {
    return static_cast<int>(f) / 2;
}

[[nodiscard]] constexpr bool boundary_is_high(BoundaryFace f) noexcept {
    return (static_cast<int>(f) % 2) == 1;
}

// One entry of an inlet schedule: from t_start on (until the next entry) the inlet blows `velocity`
// [m/s, superficial, into the domain] of gas with mass fractions `composition`.
struct InletState {
    double t_start = 0.0;
    double velocity = 0.0;
    std::vector<double> composition;
};

struct BoundaryPatch {
    std::string name;
    BoundaryFace face = BoundaryFace::z_lo;
    std::array<int, 2> a{0, 0};           // [a0, a1) first tangential cell index
    std::array<int, 2> b{0, 0};           // [b0, b1) second tangential cell index
    BoundaryType type = BoundaryType::no_slip_wall;
    double pressure = 101325.0;           // pressure_outlet only [Pa]
    std::vector<InletState> schedule;     // velocity_inlet only, sorted by t_start

    [[nodiscard]] bool covers(int ia, int ib) const noexcept {
        return ia >= a[0] && ia < a[1] && ib >= b[0] && ib < b[1];
    }

    // The schedule entry in force at time t (the first one before its start).
    [[nodiscard]] const InletState& inlet_at(double t) const {
        if (schedule.empty())
            throw std::logic_error("boundary patch '" + name + "' has no inlet schedule");
        std::size_t s = 0;
        for (std::size_t e = 1; e < schedule.size(); ++e)
            if (schedule[e].t_start <= t)
                s = e;
        return schedule[s];
    }

    [[nodiscard]] double inlet_velocity(double t) const { return inlet_at(t).velocity; }

    [[nodiscard]] const std::vector<double>& inlet_composition(double t) const {
        return inlet_at(t).composition;
    }
};

struct GasBoundary {
    static constexpr std::string_view name = "gas_boundary";
    std::vector<BoundaryPatch> patches;   // later patches override earlier ones where they overlap
    // M_s of each species [kg/mol], in the order of an inlet composition; empty for a one-gas
    // scene. Set by the species setup (species::describe_inlet_gas). Configuration, rebuilt with
    // the scene: not in the checkpoint (load() replaces the patches only).
    std::vector<double> species_molar_mass;

    // Molar mass of the gas patch p blows in at time t [kg/mol], 1/M_in = sum_s y_in,s / M_s;
    // 0 for a one-gas scene (the inlet gas is then the cell's gas). The gas step gives an inlet
    // face the density of that gas, rho_in = p M_in / (R T), so the mass (and tracer) an inlet
    // injects is rho_in U A per second whatever the cell next to it holds.
    [[nodiscard]] double inlet_molar_mass(const BoundaryPatch& p, double t) const {
        if (species_molar_mass.empty())
            return 0.0;
        const auto& y = p.inlet_composition(t);
        double inv = 0;
        for (std::size_t k = 0; k < y.size() && k < species_molar_mass.size(); ++k)
            inv += y[k] / species_molar_mass[k];
        return inv > 0 ? 1.0 / inv : 0.0;
    }

    // The patch that owns boundary face (ia, ib) of domain face f, or nullptr (a no-slip wall).
    [[nodiscard]] const BoundaryPatch* find(BoundaryFace f, int ia, int ib) const noexcept {
        const BoundaryPatch* p = nullptr;
        for (const auto& q : patches)
            if (q.face == f && q.covers(ia, ib))
                p = &q;
        return p;
    }

    // find() for every boundary face of domain face f at once, over its na x nb tangential cell
    // indices (entry ia + na ib): the patches painted in their order, so a later one overrides an
    // earlier one where they overlap; nullptr is a no-slip wall. O(faces + patch areas), where
    // calling find per face tests every patch at every face (0.8 ms per gas step on the 6 cm B grid).
    void owners(BoundaryFace f, int na, int nb, std::vector<const BoundaryPatch*>& out) const {
        out.assign(std::size_t(na) * std::size_t(nb), nullptr);
        for (const auto& q : patches) {
            if (q.face != f)
                continue;
            const int a0 = std::clamp(q.a[0], 0, na), a1 = std::clamp(q.a[1], 0, na);
            const int b0 = std::clamp(q.b[0], 0, nb), b1 = std::clamp(q.b[1], 0, nb);
            for (int ib = b0; ib < b1; ++ib)
                for (int ia = a0; ia < a1; ++ia)
                    out[std::size_t(ia) + std::size_t(na) * std::size_t(ib)] = &q;
        }
    }

    void save(std::ostream& os) const {
        auto w = [&](const auto& v) { os.write(reinterpret_cast<const char*>(&v), sizeof v); };
        w(static_cast<std::uint64_t>(patches.size()));
        for (const auto& p : patches) {
            w(static_cast<std::uint64_t>(p.name.size()));
            os.write(p.name.data(), static_cast<std::streamsize>(p.name.size()));
            w(p.face);
            w(p.a);
            w(p.b);
            w(p.type);
            w(p.pressure);
            w(static_cast<std::uint64_t>(p.schedule.size()));
            for (const auto& s : p.schedule) {
                w(s.t_start);
                w(s.velocity);
                w(static_cast<std::uint64_t>(s.composition.size()));
                for (double y : s.composition)
                    w(y);
            }
        }
    }

    void load(std::istream& is) {
        auto r = [&](auto& v) {
            is.read(reinterpret_cast<char*>(&v), sizeof v);
            if (!is)
                throw std::runtime_error("gas_boundary: truncated checkpoint");
        };
        std::uint64_t np = 0;
        r(np);
        patches.assign(np, {});
        for (auto& p : patches) {
            std::uint64_t len = 0;
            r(len);
            p.name.resize(len);
            is.read(p.name.data(), static_cast<std::streamsize>(len));
            r(p.face);
            r(p.a);
            r(p.b);
            r(p.type);
            r(p.pressure);
            std::uint64_t ns = 0;
            r(ns);
            p.schedule.assign(ns, {});
            for (auto& s : p.schedule) {
                r(s.t_start);
                r(s.velocity);
                std::uint64_t nc = 0;
                r(nc);
                s.composition.resize(nc);
                for (double& y : s.composition)
                    r(y);
            }
        }
    }
};

// A patch covering the whole face f of a grid with cells n (x, y, z), named after the face.
[[nodiscard]] inline BoundaryPatch whole_face_patch(const std::array<int, 3>& n, BoundaryFace f,
                                                    BoundaryType t) {
    BoundaryPatch q;
    q.name = std::string(boundary_face_name(f));
    q.face = f;
    q.type = t;
    const int d = boundary_axis(f), e0 = d == 0 ? 1 : 0, e1 = d == 2 ? 1 : 2;
    q.a = {0, n[e0]};
    q.b = {0, n[e1]};
    return q;
}

} // namespace fb::gas
