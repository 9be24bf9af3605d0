#pragma once
// MixtureProperties: the gas mixture's molar mass and viscosity from the mass fractions,
//   M = (sum_i y_i / M_i)^-1  -> gas::MolarMass (read by the equation of state rho = P M / (R T)),
//   mu = Wilke (1950)         -> gas::Viscosity,
// with y_0 = 1 - sum_{i>=1} y_i (the carrier closes). Runs after SpeciesTransport, so the next gas
// step sees the new composition. Cost: O(N^2) per cell, N <= 8.
#include "components/gas_fields.hpp"
#include "components/species_fields.hpp"
#include "engine/access.hpp"
#include "engine/parallel.hpp"
#include "engine/step_context.hpp"
#include "systems/species/species_fractions.hpp"
#include "systems/species/wilke_1950.hpp"

namespace fb::species {

class MixtureProperties {
public:
    static constexpr std::string_view name = "mixture_properties";
    using reads = Reads<SpeciesSet, MassFraction<1>, MassFraction<2>, MassFraction<3>,
                        MassFraction<4>, MassFraction<5>, MassFraction<6>, MassFraction<7>>;
    using writes = Writes<>;
    using overwrites = Overwrites<gas::MolarMass, gas::Viscosity>;

    template <class V>
    void run(const StepContext&, V& v) {
        const auto& set = v.template get<SpeciesSet>();
        const int n = set.count();
        const auto y = fraction_pointers<const double>(v, set.transported());
        auto mm = v.template get<gas::MolarMass>();
        auto mu = v.template get<gas::Viscosity>();
        const Wilke1950 law(n, set.molar_mass.data(), set.viscosity.data());
        // The species count as a compile-time constant for the common mixtures (N2 + CO2 is 2),
        // so the per-cell loops unroll; the operations and their order are the generic ones.
        switch (n) {
        case 1: cells<1>(law, y, mm, mu); break;
        case 2: cells<2>(law, y, mm, mu); break;
        case 3: cells<3>(law, y, mm, mu); break;
        default: cells<0>(law, y, mm, mu); break;
        }
    }

private:
    // N > 0: the count at compile time (n == N); N = 0: the law's run-time count.
    template <int N, class Y, class M, class U>
    static void cells(const Wilke1950& law, const Y& y, M& mm, U& mu) {
        const int n = N > 0 ? N : law.size();
        parallel_for_blocks(mm.size(), [&](std::size_t b, std::size_t e) {
            std::array<double, max_species> yc{};
            for (std::size_t c = b; c < e; ++c) {
                double closing = 1.0;
                for (int s = 1; s < n; ++s) {
                    yc[s] = y[s - 1][c];
                    closing -= yc[s];
                }
                yc[0] = closing;
                const double m = law.molar_mass<N>(yc.data());
                mm[c] = m;
                mu[c] = law.viscosity<N>(yc.data(), m);
            }
        });
    }
};

} // namespace fb::species
