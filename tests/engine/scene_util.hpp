#pragma once
// Helpers for tests that build registered scenarios and compare whole worlds bit for bit.
#include "scenarios/scenario.hpp"

#include <cstring>
#include <string>
#include <vector>

namespace fb::test {

inline std::unique_ptr<Simulation> build(const std::string& scenario, const std::string& preset,
                                         std::vector<std::string> sets = {}) {
    const Scenario& s = find_scenario(scenario);
    ParamSources src;
    src.preset = preset;
    src.sets = std::move(sets);
    return s.build(resolve_params(s, src));
}

// Every column of every set equal to the bit; returns the name of the first that differs.
inline std::string first_difference(World& a, World& b) {
    for (int k = 0; k < entity_kind_count; ++k) {
        EntitySet& sa = a.set(static_cast<EntityKind>(k));
        EntitySet& sb = b.set(static_cast<EntityKind>(k));
        if (sa.size() != sb.size())
            return std::string(entity_kind_name(sa.kind())) + " size";
        std::vector<ColumnBase*> ca, cb;
        sa.for_each_column([&](ColumnBase& c) { ca.push_back(&c); });
        sb.for_each_column([&](ColumnBase& c) { cb.push_back(&c); });
        if (ca.size() != cb.size())
            return "column count";
        for (std::size_t i = 0; i < ca.size(); ++i) {
            std::vector<char> va(sa.size() * ca[i]->value_bytes()), vb(va.size());
            for (int r = 0; r < ca[i]->rank(); ++r) {
                ca[i]->copy_out(r, va.data());
                cb[i]->copy_out(r, vb.data());
                if (va != vb)
                    return std::string(ca[i]->name());
            }
        }
    }
    return "";
}

} // namespace fb::test
