#include "systems/species/species_data.hpp"

#include "engine/errors.hpp"

#include <cmath>
#include <filesystem>
#include <toml++/toml.h>

namespace fb::species {

namespace {
const std::string iupac = "IUPAC standard atomic weights";
const std::string nist = "dilute-gas correlation at 293.15 K";
} // namespace

SpeciesTable builtin_species_table() {
    SpeciesTable t;
    // clang-format off
    t.species = {
        {"N2",  28.0134e-3,  17.56e-6, 107, iupac + "; " + nist + " (Lemmon & Jacobsen 2004); White Table 1-2"},
        {"CO2", 44.0095e-3,  14.68e-6, 222, iupac + "; " + nist + " (Fenghour et al. 1998); White Table 1-2"},
        {"O2",  31.9988e-3,  20.25e-6, 139, iupac + "; " + nist + " (Lemmon & Jacobsen 2004); White Table 1-2"},
        {"Ar",  39.948e-3,   22.29e-6, 144, iupac + "; " + nist + " (Lemmon & Jacobsen 2004); White Table 1-2"},
        {"He",  4.002602e-3, 19.62e-6,  79, iupac + "; " + nist + " (Arp et al. 1998); Sutherland fit"},
    };
    t.pairs = {
        {"CO2", "N2", 1.65e-5, "SPEC.md §3 (Tan, Roghair & van Sint Annaland 2017); Fuller et al. "
                               "1969 estimate at 293.15 K, 1 atm: 1.58e-5 (+-5 %)"},
        {"O2",  "N2", 2.02e-5, "Marrero & Mason 1972"},
        {"Ar",  "N2", 1.94e-5, "Marrero & Mason 1972"},
        {"He",  "N2", 6.87e-5, "Marrero & Mason 1972"},
    };
    // clang-format on
    return t;
}

const SpeciesData* SpeciesTable::find(std::string_view name) const noexcept {
    for (const auto& s : species)
        if (s.name == name)
            return &s;
    return nullptr;
}

const DiffusivityData* SpeciesTable::find_pair(std::string_view a,
                                               std::string_view b) const noexcept {
    for (const auto& p : pairs)
        if ((p.a == a && p.b == b) || (p.a == b && p.b == a))
            return &p;
    return nullptr;
}

std::string SpeciesTable::names() const {
    std::string out;
    for (const auto& s : species)
        out += (out.empty() ? "" : ", ") + s.name;
    return out;
}

double viscosity_at(const SpeciesData& s, double temperature) noexcept {
    const double tr = reference_temperature;
    return s.viscosity * std::pow(temperature / tr, 1.5) * (tr + s.sutherland) /
           (temperature + s.sutherland);
}

void load_species_table(SpeciesTable& table, const std::string& path) {
    if (!std::filesystem::exists(path))
        throw ConfigError("species.table", path, "an existing TOML file");
    toml::table doc;
    try {
        doc = toml::parse_file(path);
    } catch (const toml::parse_error& e) {
        throw ConfigError("species.table", path,
                          "valid TOML (" + std::string(e.description()) + ")");
    }
    auto positive = [&](const toml::node_view<toml::node>& n, const std::string& key) {
        const auto v = n.value<double>();
        if (!v || !(*v > 0))
            throw ConfigError(path + ": " + key, v ? std::to_string(*v) : "missing",
                              "a positive number");
        return *v;
    };
    if (auto* sp = doc["species"].as_table()) {
        for (auto&& [k, node] : *sp) {
            const std::string name(k.str());
            toml::node_view<toml::node> row(node);
            SpeciesData s{name, positive(row["molar_mass"], "species." + name + ".molar_mass"),
                          positive(row["viscosity"], "species." + name + ".viscosity"),
                          row["sutherland"].value_or(0.0),
                          row["source"].value_or(std::string("user table ") + path)};
            bool replaced = false;
            for (auto& old : table.species)
                if (old.name == name) {
                    old = s;
                    replaced = true;
                }
            if (!replaced)
                table.species.push_back(std::move(s));
        }
    }
    if (auto* pairs = doc["pair"].as_array()) {
        for (auto&& node : *pairs) {
            toml::node_view<toml::node> row(node);
            const auto a = row["a"].value<std::string>();
            const auto b = row["b"].value<std::string>();
            if (!a || !b)
                throw ConfigError(path + ": pair", "missing a/b", "two species names");
            DiffusivityData d{*a, *b, positive(row["diffusivity"], "pair." + *a + "-" + *b),
                              row["source"].value_or(std::string("user table ") + path)};
            bool replaced = false;
            for (auto& old : table.pairs)
                if ((old.a == d.a && old.b == d.b) || (old.a == d.b && old.b == d.a)) {
                    old = d;
                    replaced = true;
                }
            if (!replaced)
                table.pairs.push_back(std::move(d));
        }
    }
}

} // namespace fb::species
