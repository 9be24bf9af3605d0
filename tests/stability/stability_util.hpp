#pragma once
// Shared checks of the stability tests (issue #8 item 5): a world is "bounded" when every gas and
// particle field is finite, 0 < eps <= 1, 0 <= y <= 1 (within the diffusion solver's tolerance)
// and the pressure and cell masses are positive. The summary names what went wrong, so a failing
// CHECK prints the field rather than just "false".
#include "components/gas_fields.hpp"
#include "components/particle_fields.hpp"
#include "components/species_fields.hpp"
#include "engine/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

namespace fb::stability {

struct Bounds {
    std::size_t non_finite = 0;      // NaN/Inf values in any checked field
    std::string first_bad;           // the first field with one
    double eps_min = std::numeric_limits<double>::infinity(), eps_max = 0;
    double y_min = std::numeric_limits<double>::infinity(), y_max = -1;
    double p_min = std::numeric_limits<double>::infinity(), mass_min = p_min;
    double u_max = 0;                // largest |u| on any face [m/s]

    [[nodiscard]] std::string str() const {
        std::ostringstream os;
        os << "non-finite " << non_finite << " (first in '" << first_bad << "'), eps [" << eps_min
           << ", " << eps_max << "], y [" << y_min << ", " << y_max << "], P_min " << p_min
           << " Pa, eps*rho_min " << mass_min << ", |u|_max " << u_max << " m/s";
        return os.str();
    }
};

template <class Tag>
void scan(World& w, Bounds& b, double* lo = nullptr, double* hi = nullptr, bool abs = false) {
    if (!w.set(Tag::entity).template has<Tag>())
        return;
    auto s = w.span<Tag>();
    for (std::size_t i = 0; i < s.size(); ++i)
        for (int k = 0; k < Tag::rank; ++k) {
            const double v = s.comp(k)[i];
            if (!std::isfinite(v)) {
                if (b.non_finite++ == 0)
                    b.first_bad = std::string(Tag::name);
                continue;
            }
            const double a = abs ? std::abs(v) : v;
            if (lo)
                *lo = std::min(*lo, a);
            if (hi)
                *hi = std::max(*hi, a);
        }
}

inline Bounds bounds(World& w) {
    Bounds b;
    scan<gas::VolumeFraction>(w, b, &b.eps_min, &b.eps_max);
    scan<gas::Pressure>(w, b, &b.p_min);
    scan<gas::Density>(w, b);
    scan<gas::CellMass>(w, b, &b.mass_min);
    scan<gas::VelocityX>(w, b, nullptr, &b.u_max, true);
    scan<gas::VelocityY>(w, b, nullptr, &b.u_max, true);
    scan<gas::VelocityZ>(w, b, nullptr, &b.u_max, true);
    scan<gas::MassFluxX>(w, b);
    scan<gas::MassFluxY>(w, b);
    scan<gas::MassFluxZ>(w, b);
    scan<species::MassFraction<1>>(w, b, &b.y_min, &b.y_max);
    scan<particle::Position>(w, b);
    scan<particle::Velocity>(w, b);
    scan<particle::AngularVelocity>(w, b);
    return b;
}

// The bounds every stable state must satisfy. The species transport keeps y in [0, 1] exactly in
// its convection; the implicit diffusion solve stops at |residual / diagonal| <= 1e-13, so a
// fraction may leave [0, 1] by that much and no more.
inline bool is_bounded(const Bounds& b, bool gas = true) {
    const double y_tol = 1e-13;
    bool ok = b.non_finite == 0;
    if (gas)
        ok = ok && b.eps_min > 0 && b.eps_max <= 1.0 && b.p_min > 0 && b.mass_min > 0;
    if (b.y_max >= 0)
        ok = ok && b.y_min >= -y_tol && b.y_max <= 1 + y_tol;
    return ok;
}

} // namespace fb::stability
