#include "systems/species/species_setup.hpp"

#include "components/gas_fields.hpp"
#include "components/grid.hpp"
#include "engine/parallel.hpp"

#include <cmath>
#include <sstream>
#include <utility>

namespace fb::species {

namespace {

template <int... I>
void add_fraction_fields(World& w, int nt, std::span<const double> y0,
                         std::integer_sequence<int, I...>) {
    auto one = [&]<int J>(std::integral_constant<int, J>) {
        if (J <= nt) {
            w.add_field<MassFraction<J>>();
            auto y = w.span<MassFraction<J>>();
            for (std::size_t c = 0; c < y.size(); ++c)
                y[c] = y0[J];
        }
    };
    (one(std::integral_constant<int, I + 1>{}), ...);
}

template <int... I>
double fraction_sum(World& w, int s, std::integer_sequence<int, I...>) {
    double out = 0;
    auto one = [&]<int J>(std::integral_constant<int, J>) {
        if (J == s) {
            auto y = w.cells().cspan<MassFraction<J>>();
            auto m = w.cells().cspan<gas::CellMass>();
            out = deterministic_sum<double>(y.size(), [&](std::size_t c) { return m[c] * y[c]; });
        }
    };
    (one(std::integral_constant<int, I + 1>{}), ...);
    return out;
}

void check_composition(std::span<const double> y, int n, const std::string& key) {
    std::ostringstream os;
    double sum = 0;
    bool ok = static_cast<int>(y.size()) == n;
    for (double v : y) {
        os << (os.tellp() > 0 ? "," : "") << v;
        ok = ok && v >= 0.0 && v <= 1.0;
        sum += v;
    }
    if (!ok || std::abs(sum - 1.0) > 1e-12)
        throw ConfigError(key, os.str(),
                          std::to_string(n) + " mass fractions in [0, 1] summing to 1");
}

std::vector<std::string> split_list(const std::string& s) {
    std::vector<std::string> out;
    std::string cur;
    for (char ch : s) {
        if (ch == ',') {
            out.push_back(cur);
            cur.clear();
        } else if (ch != ' ') {
            cur += ch;
        }
    }
    out.push_back(cur);
    return out;
}

} // namespace

std::vector<ParamSpec> species_params() {
    return {
        text_param("species.list", "N2,CO2",
                   "gas species, carrier first (it closes: y_0 = 1 - sum of the others), "
                   "comma-separated names of the species table"),
        text_param("species.table", "", "optional TOML file adding species and diffusivity pairs"),
        real_param("species.diffusivity_factor", 1.0, "-", 1e-6, 1e6,
                   "factor on every tabulated diffusivity (3 for the Geldart A '3D' cases)"),
    };
}

SpeciesConfig species_config(const ParamSet& p, double temperature) {
    SpeciesConfig c;
    c.names = split_list(p.text("species.list"));
    c.table_file = p.text("species.table");
    c.diffusivity_factor = p.real("species.diffusivity_factor");
    c.temperature = temperature;
    return c;
}

SpeciesSet make_species_set(const SpeciesConfig& cfg) {
    SpeciesTable table = builtin_species_table();
    if (!cfg.table_file.empty())
        load_species_table(table, cfg.table_file);
    std::string list;
    for (const auto& n : cfg.names)
        list += (list.empty() ? "" : ",") + n;
    if (cfg.names.size() < 2 || cfg.names.size() > static_cast<std::size_t>(max_species))
        throw ConfigError("species.list", list,
                          "2 to 8 species (a single-gas scene composes no species transport)");
    if (!(cfg.temperature > 0))
        throw ConfigError("gas.temperature", std::to_string(cfg.temperature), "> 0 K");
    SpeciesSet set;
    set.temperature = cfg.temperature;
    for (const auto& n : cfg.names) {
        const SpeciesData* d = table.find(n);
        if (!d)
            throw ConfigError("species.list", n, "one of " + table.names());
        for (const auto& prev : set.names)
            if (prev == n)
                throw ConfigError("species.list", list, "each species once");
        set.names.push_back(n);
        set.molar_mass.push_back(d->molar_mass);
        set.viscosity.push_back(viscosity_at(*d, cfg.temperature));
        if (set.names.size() == 1) {
            set.diffusivity.push_back(0.0);
            continue;
        }
        const DiffusivityData* pd = table.find_pair(n, cfg.names[0]);
        if (!pd) {
            std::string pairs;
            for (const auto& q : table.pairs)
                pairs += (pairs.empty() ? "" : ", ") + q.a + "-" + q.b;
            throw ConfigError("species.list", n + "-" + cfg.names[0],
                              "a species with a tabulated diffusivity in the carrier (" + pairs +
                                  "); add a [[pair]] to species.table");
        }
        set.diffusivity.push_back(pd->diffusivity * cfg.diffusivity_factor);
    }
    return set;
}

void install_species(World& w, const SpeciesSet& set, std::span<const double> composition) {
    const int n = set.count();
    std::vector<double> y0(n, 0.0);
    y0[0] = 1.0;
    if (!composition.empty()) {
        check_composition(composition, n, "species.initial_composition");
        y0.assign(composition.begin(), composition.end());
    }
    add_fraction_fields(w, set.transported(), y0,
                        std::make_integer_sequence<int, max_transported>{});
    w.add_fields<gas::MolarMass, gas::Viscosity>();
    const Wilke1950 law(n, set.molar_mass.data(), set.viscosity.data());
    auto mm = w.span<gas::MolarMass>();
    auto mu = w.span<gas::Viscosity>();
    for (std::size_t c = 0; c < mm.size(); ++c) {
        mm[c] = law.molar_mass(y0.data());
        mu[c] = law.viscosity(y0.data());
    }
    w.emplace<SpeciesSet>(set);
    w.emplace<TracerBudget>();
}

void validate_inlet_compositions(const gas::GasBoundary& b, const SpeciesSet& set) {
    for (const auto& p : b.patches) {
        if (p.type != gas::BoundaryType::velocity_inlet)
            continue;
        for (std::size_t e = 0; e < p.schedule.size(); ++e)
            check_composition(p.schedule[e].composition, set.count(),
                              "boundary." + p.name + ".schedule[" + std::to_string(e) +
                                  "].composition");
    }
}

void describe_inlet_gas(gas::GasBoundary& b, const SpeciesSet& set) {
    validate_inlet_compositions(b, set);
    b.species_molar_mass = set.molar_mass;
}

SpeciesTransport& add_species_systems(Schedule& s, TransportOptions opt) {
    auto& t = s.add<SpeciesTransport>(opt);
    s.add<MixtureProperties>();
    return t;
}

double tracer_inside(World& w, int s) {
    return w.get<Grid>().volume() *
           fraction_sum(w, s, std::make_integer_sequence<int, max_transported>{});
}

void add_tracer_probes(Simulation& sim) {
    const SpeciesSet& set = sim.world().get<SpeciesSet>();
    for (int s = 1; s < set.count(); ++s) {
        const std::string nm = set.names[s];
        // initial + injected = inside + out: the four columns let a reader check the balance.
        sim.add_probe(
            {nm + "_initial [kg]", [s](World& w) { return w.get<TracerBudget>().initial[s - 1]; }});
        sim.add_probe({nm + "_injected [kg]",
                       [s](World& w) { return w.get<TracerBudget>().injected[s - 1]; }});
        sim.add_probe({nm + "_inside [kg]", [s](World& w) { return tracer_inside(w, s); }});
        sim.add_probe(
            {nm + "_out [kg]", [s](World& w) { return w.get<TracerBudget>().out[s - 1]; }});
        sim.add_probe({nm + "_balance [-]", [s](World& w) {
                           const auto& b = w.get<TracerBudget>();
                           const double in = b.initial[s - 1] + b.injected[s - 1];
                           const double err = in - tracer_inside(w, s) - b.out[s - 1];
                           return err / std::max(std::abs(in), 1e-300);
                       }});
    }
}

} // namespace fb::species
