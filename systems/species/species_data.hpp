#pragma once
// Species data table: molar mass, viscosity at 293.15 K (dilute gas, i.e. 1 atm), Sutherland
// constant (for runs at another temperature), and binary diffusivities at 293.15 K and 1 atm (SI).
//
// The built-in rows are below; a user adds or overrides species and pairs with a TOML file
// (load_species_table), e.g.
//   [species.H2]
//   molar_mass = 2.01588e-3      # kg/mol
//   viscosity  = 8.8e-6          # Pa s at 293.15 K
//   sutherland = 72              # K
//   source     = "..."
//   [[pair]]
//   a = "H2"
//   b = "N2"
//   diffusivity = 7.8e-5         # m^2/s at 293.15 K, 1 atm
//
// Sources of the built-in rows (checked for issue #5; every value restated at 293.15 K):
//  - molar masses: IUPAC standard atomic weights, N 14.0067, C 12.0107, O 15.9994, Ar 39.948,
//    He 4.002602 g/mol (the values before the 2009-2013 interval notation; every one lies inside
//    the current IUPAC interval, and the conventional values 28.014 / 44.009 g/mol differ by
//    < 1e-5 relative): N2 28.0134, CO2 44.0095, O2 31.9988 g/mol.
//  - viscosities at 293.15 K: the reference correlations' dilute-gas term evaluated at 293.15 K
//    (the density term at 1 atm adds 0.05 % for CO2, less for the others), rounded to 4 digits:
//      N2 17.56 uPa s, O2 20.25, Ar 22.29: Lemmon & Jacobsen, Int. J. Thermophys. 25 (2004) 21,
//        dilute-gas term with their sigma, eps/k and collision-integral b_i; stated
//        uncertainty 0.5 % (N2, Ar) and 1 % (O2) in the dilute gas;
//      CO2 14.68 uPa s: Fenghour, Wakeham & Vesovic, J. Phys. Chem. Ref. Data 27 (1998) 31,
//        zero-density term, stated uncertainty 0.3 % near room temperature;
//      He 19.62 uPa s: Arp, McCarty & Friend, NIST TN 1334 (1998), not re-evaluated here.
//    (Before the check the table had N2 17.58, O2 20.30, Ar 22.27: all within the sources'
//    uncertainty, but not the correlations' values as the comment claimed; CO2 was right.)
//  - Sutherland constants: F. M. White, Viscous Fluid Flow, 3rd ed., Table 1-2.
//  - diffusivities at 1 atm: CO2-N2 1.65e-5 m^2/s is the study's value (SPEC.md §3, Tan et al.
//    2017; the paper's D, kept as the study's input). The Fuller, Schettler & Giddings estimate
//    (Ind. Eng. Chem. 58 (1966) 18, with the 1969 diffusion volumes CO2 26.7, N2 18.5 of Poling,
//    Prausnitz & O'Connell, The Properties of Gases and Liquids, 5th ed., section 11-4, Table
//    11-1) gives 1.58e-5 m^2/s at 293.15 K (1.63e-5 at 298.15 K), 4 % below it, within the
//    method's ~5 % error. O2-N2, Ar-N2, He-N2 from Marrero & Mason, J. Phys. Chem. Ref. Data 1
//    (1972) 3, to about 3 % (not re-evaluated here). The dependence of D on T and P is not
//    modelled (isothermal bed, P within 2 % of the outlet pressure).
#include <string>
#include <string_view>
#include <vector>

namespace fb::species {

struct SpeciesData {
    std::string name;
    double molar_mass = 0;   // [kg/mol]
    double viscosity = 0;    // mu at 293.15 K, 1 atm [Pa s]
    double sutherland = 0;   // Sutherland constant S [K]
    std::string source;
};

struct DiffusivityData {
    std::string a, b;
    double diffusivity = 0;  // D_ab at 293.15 K, 1 atm [m^2/s]
    std::string source;
};

struct SpeciesTable {
    std::vector<SpeciesData> species;
    std::vector<DiffusivityData> pairs;

    // nullptr when absent.
    [[nodiscard]] const SpeciesData* find(std::string_view name) const noexcept;
    [[nodiscard]] const DiffusivityData* find_pair(std::string_view a,
                                                   std::string_view b) const noexcept;
    // Comma-separated names, for error messages.
    [[nodiscard]] std::string names() const;
};

inline constexpr double reference_temperature = 293.15; // [K]

// The built-in table (the one registration list of this family's data).
[[nodiscard]] SpeciesTable builtin_species_table();

// Adds the rows of a TOML file to `table` (same name: replaced). Throws ConfigError naming the
// file and the key on a missing file, a missing or non-positive value.
void load_species_table(SpeciesTable& table, const std::string& path);

// Sutherland's law, scaled from the 293.15 K value:
//   mu(T) = mu_ref (T / T_ref)^(3/2) (T_ref + S) / (T + S).
[[nodiscard]] double viscosity_at(const SpeciesData& s, double temperature) noexcept;

} // namespace fb::species
