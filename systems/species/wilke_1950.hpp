#pragma once
// Mixture molar mass and Wilke's mixture viscosity (SPEC.md §2, "state" and "mixture viscosity").
//
//   M   = (sum_i y_i / M_i)^-1                      [kg/mol]
//   x_i = (y_i / M_i) M                             mole fractions [-]
//   mu  = sum_i x_i mu_i / (sum_j x_j Phi_ij)       [Pa s]
//   Phi_ij = [1 + (mu_i/mu_j)^(1/2) (M_j/M_i)^(1/4)]^2 / [8 (1 + M_i/M_j)]^(1/2)
//
// Reference: C. R. Wilke, "A viscosity equation for gas mixtures", J. Chem. Phys. 18 (1950) 517.
// Phi_ii = 1, so a pure gas returns its own viscosity exactly (up to round-off).
// A law value: the Phi matrix is computed once from the species data; evaluation is allocation-free.
#include "components/species_fields.hpp"

#include <array>
#include <cmath>

namespace fb::species {

class Wilke1950 {
public:
    static constexpr int n_max = max_species;

    Wilke1950() = default;

    // n species with molar masses M [kg/mol] and viscosities mu [Pa s].
    Wilke1950(int n, const double* molar_mass, const double* mu) noexcept : n_(n) {
        for (int i = 0; i < n; ++i) {
            inv_m_[i] = 1.0 / molar_mass[i];
            mu_[i] = mu[i];
            for (int j = 0; j < n; ++j) {
                const double a = 1.0 + std::sqrt(mu[i] / mu[j]) *
                                           std::sqrt(std::sqrt(molar_mass[j] / molar_mass[i]));
                phi_[i][j] = a * a / std::sqrt(8.0 * (1.0 + molar_mass[i] / molar_mass[j]));
            }
        }
    }

    [[nodiscard]] int size() const noexcept { return n_; }

    [[nodiscard]] double phi(int i, int j) const noexcept { return phi_[i][j]; }

    // Mixture molar mass from mass fractions y[0..n) [kg/mol]. N > 0: the caller's compile-time
    // n (== size()), so that the loops unroll; the same operations in the same order.
    template <int N = 0>
    [[nodiscard]] double molar_mass(const double* y) const noexcept {
        const int n = N > 0 ? N : n_;
        double s = 0;
        for (int i = 0; i < n; ++i)
            s += y[i] * inv_m_[i];
        return 1.0 / s;
    }

    // Mixture viscosity from mass fractions y[0..n) [Pa s].
    [[nodiscard]] double viscosity(const double* y) const noexcept {
        return viscosity(y, molar_mass(y));
    }

    // The same with the mixture molar mass m = molar_mass(y) already known [Pa s].
    template <int N = 0>
    [[nodiscard]] double viscosity(const double* y, double m) const noexcept {
        const int n = N > 0 ? N : n_;
        std::array<double, n_max> x{};
        for (int i = 0; i < n; ++i)
            x[i] = y[i] * inv_m_[i] * m;
        return viscosity_from_mole_fractions<N>(x.data());
    }

    template <int N = 0>
    [[nodiscard]] double viscosity_from_mole_fractions(const double* x) const noexcept {
        const int n = N > 0 ? N : n_;
        double mu = 0;
        for (int i = 0; i < n; ++i) {
            if (x[i] == 0.0)
                continue; // an absent species contributes nothing (and 0/0 is avoided)
            double den = 0;
            for (int j = 0; j < n; ++j)
                den += x[j] * phi_[i][j];
            mu += x[i] * mu_[i] / den;
        }
        return mu;
    }

private:
    int n_ = 0;
    std::array<double, n_max> inv_m_{};
    std::array<double, n_max> mu_{};
    std::array<std::array<double, n_max>, n_max> phi_{};
};

} // namespace fb::species
