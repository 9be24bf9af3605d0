#include "systems/dem/setup.hpp"

#include "components/particle_fields.hpp"
#include "components/world_params.hpp"
#include "engine/errors.hpp"
#include "engine/parallel.hpp"
#include "systems/dem/neighbor_search.hpp"
#include "systems/dem/safety.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace fb::dem {

double collision_time(const ContactMaterial& m, double m_ab) {
    const double eta = 2 * m.zeta_n() * std::sqrt(m_ab * m.k_n);
    const double w2 = m.k_n / m_ab - (eta / (2 * m_ab)) * (eta / (2 * m_ab));
    return std::acos(-1.0) / std::sqrt(w2);
}

double check_particle_step(const MaterialTable& table, double m_min, double dt,
                           const std::string& key) {
    double t_c = 1e300;
    for (const auto& m : table.pair)
        t_c = std::min(t_c, collision_time(m, 0.5 * m_min));
    for (const auto& m : table.wall)
        t_c = std::min(t_c, collision_time(m, m_min));
    if (dt > t_c / 10) {
        std::ostringstream os;
        os.precision(4);
        os << "at most t_c/10 = " << t_c / 10 << " s (collision time t_c = " << t_c
           << " s for the lightest pair, m_ab = " << 0.5 * m_min << " kg)";
        std::ostringstream v;
        v.precision(6);
        v << dt;
        throw ConfigError(key, v.str(), os.str());
    }
    return t_c;
}

void install(World& w, const DemSetup& s) {
    using namespace particle;
    w.add_fields<ContactLoad, Material, ReferencePosition, WallSpring, WallContactMask>();
    w.emplace<MaterialTable>(s.materials);
    w.emplace<Walls>(s.walls);
    auto& nl = w.emplace<NeighborList>();
    nl.skin = s.skin;
    auto& hist = w.emplace<ContactHistory>();
    w.emplace<ParticleContactStats>();
    w.emplace<WallContactStats>();
    w.emplace<OverlapRecord>().limit = s.overlap_limit;
    // The resources live in the world for its whole life, so the pointers stay valid.
    ContactHistory* h = &hist;
    NeighborList* l = &nl;
    w.particles().on_permute([h, l](std::span<const std::uint32_t> new_to_old) {
        if (h->size() > 0)
            h->permute(new_to_old);
        l->valid = false;
    });
}

void sort_particles(World& w) {
    auto& set = w.particles();
    const std::size_t n = set.size();
    if (n == 0)
        return;
    auto x = set.cspan<particle::Position>();
    auto d = set.cspan<particle::Diameter>();
    const BinGrid g(w.get<Domain>(), max_diameter(d) + w.get<NeighborList>().skin, 4 * n + 64);
    // A stable sort by bin (x fastest, then y, z): the neighbour build's counting sort.
    const std::vector<std::uint32_t> order = bin_particles(g, x).sorted;
    if (std::is_sorted(order.begin(), order.end()))
        return; // already in order: no structural change, the list stays valid
    set.permute(order);
}

} // namespace fb::dem
