#pragma once
// Health check of the contact model (STYLE.md §10, SPEC.md §2 "the stiffness is chosen so that the
// largest overlap stays below 1 % of d_p; report it"). Every step it folds the largest overlap
// ratio delta/d_p of both contact families into the run record (reported by a probe) and stops the
// run past the limit (5 % by default): beyond that the linear spring is no longer a model of the
// contact and the step is too large or the stiffness too small.
#include "components/dem_fields.hpp"
#include "engine/access.hpp"
#include "engine/errors.hpp"
#include "engine/step_context.hpp"

#include <algorithm>
#include <string>

namespace fb::dem {

class OverlapGuard {
public:
    static constexpr std::string_view name = "dem_overlap_guard";
    using reads = Reads<ParticleContactStats, WallContactStats>;
    using writes = Writes<OverlapRecord>;

    template <class V>
    void run(const StepContext& ctx, V& v) {
        const auto& pp = v.template get<ParticleContactStats>();
        const auto& pw = v.template get<WallContactStats>();
        auto& rec = v.template get<OverlapRecord>();
        const double m = std::max(pp.max_overlap_ratio, pw.max_overlap_ratio);
        rec.max_overlap_ratio = std::max(rec.max_overlap_ratio, m);
        if (m > rec.limit)
            throw PhysicsError(ctx.step, std::string(name), "overlap",
                               "largest overlap / d_p = " + std::to_string(m) +
                                   " exceeds the limit " + std::to_string(rec.limit) +
                                   " (particle-particle " + std::to_string(pp.max_overlap_ratio) +
                                   ", wall " + std::to_string(pw.max_overlap_ratio) +
                                   "): reduce the particle step or raise k_n");
    }
};

} // namespace fb::dem
