#pragma once
// Velocity Verlet for translation and rotation of spheres, split in two systems around the force
// producers of a step:
//
//   VerletKickDrift:  v^{n+1/2} = v^n + (dt/2) a^n,   x^{n+1} = x^n + dt v^{n+1/2},
//                     w^{n+1/2} = w^n + (dt/2) T^n / I
//   ... force producers evaluate F^{n+1}, T^{n+1} at x^{n+1} ...
//   VerletKick:       v^{n+1} = v^{n+1/2} + (dt/2) a^{n+1},  w^{n+1} = w^{n+1/2} + (dt/2) T^{n+1}/I
//
// with a = (sum of the force accumulators)/m + g. Second order in dt and symplectic for
// conservative forces (energy error bounded, O(dt^2)); exact for constant acceleration, which the
// free-fall test uses. Velocity-dependent forces (dashpots, drag) see v^{n+1/2} — the standard
// choice of LAMMPS and LIGGGHTS, first-order in the damping term only.
//
// The force and torque producers are template arguments: a scene sums exactly the producers it
// composes (ForceSum<particle::ContactLoad, particle::DragForce>, ...; a load, force and torque in
// one field, gives its force to ForceSum and its torque to TorqueSum). Spheres need no
// orientation, so only angular velocity is integrated.
//
// Inside a sub-cycle (the particle steps of a gas step) the closing half kick of sub-step k and
// the opening half kick of sub-step k+1 use the same accelerations a^{n+1} (nothing changes the
// accumulators between them), so VerletKick leaves its half to the next VerletKickDrift, which
// applies both halves and the drift in one pass over the particles: v += (dt/2) a; v += (dt/2) a;
// x += dt v, the two additions in the order they had as two systems, so every bit is the same.
// Only the last sub-step's VerletKick kicks, so the velocities are v^{n+1} wherever the
// sub-cycle ends (outputs, checkpoints, sync hooks). Between the sub-steps the particle
// velocities are v^{n+1/2}: a system placed after VerletKick inside the sub-cycle sees those (the
// guards do: they check finiteness and the box, which a deferred kick moves by one sub-step).
// This saves one pass over the force accumulators and the velocities per sub-step (two of the
// ~20 % the two kicks took of a coupled step). The pair must sit in the same schedule.
//
// Between outer steps the same holds when nothing looks at the state in between
// (StepContext::defer_kick, set by Simulation::step when no output, checkpoint or sync hook is
// due): VerletKick then records its half as pending (PendingKick) and the next step's
// VerletKickDrift applies it with its own, as inside a sub-cycle. A caller that must see v^{n+1}
// before that step calls Simulation::synchronize(), which applies the pending half on its own
// (the same two additions, in the same order: the same bits). The DEM-only scenes get the saving
// this way; the coupled scenes' outer steps have a sync hook due every step, so they do not.
#include "components/particle_fields.hpp"
#include "components/world_params.hpp"
#include "engine/access.hpp"
#include "engine/parallel.hpp"
#include "engine/step_context.hpp"
#include "engine/view.hpp"
#include "engine/world.hpp"

#include <tbb/enumerable_thread_specific.h>

#include <array>
#include <cmath>
#include <limits>
#include <tuple>
#include <utility>

namespace fb {

// The resources the integrator needs beside the particle fields: gravity [m/s^2] and the record of
// its last drift.
inline void install_integrator(World& w, const std::array<double, 3>& g) {
    w.emplace<Gravity>().g = g;
    w.emplace<LastDrift>();
    w.emplace<PendingKick>();
}

template <FieldTag... Fs>
struct ForceSum {};

template <FieldTag... Ts>
struct TorqueSum {};

// The force (or, Torque, the torque) one producer field gives the kicks: a rank-3 field is the
// vector itself; a load (rank 6: force, then torque; components/particle_fields.hpp) gives its
// first or its last three components. The field's layout (stride) is part of the type, so the
// kick's loop is compiled for it.
template <FieldTag F, bool Torque>
struct Part {
    static_assert(F::rank == 3 || F::rank == 6, "a force producer is a 3-vector or a load");
    static constexpr std::size_t first = F::rank == 6 && Torque ? 3 : 0;
    static constexpr std::size_t stride = static_cast<std::size_t>(field_stride_v<F>);

    template <class Span>
    explicit Part(const Span& s)
        : c0(s.comp(int{first})), c1(s.comp(int{first} + 1)), c2(s.comp(int{first} + 2)) {}

    // Interleaved: every component from the one base pointer, so the compiler sees one group of
    // loads per particle and vectorizes the kick (from three pointers it did not).
    [[nodiscard]] double operator()(std::size_t i, int k) const noexcept {
        if constexpr (stride == 1)
            return (k == 0 ? c0 : k == 1 ? c1 : c2)[i];
        else
            return c0[stride * i + static_cast<std::size_t>(k)];
    }

    const double *c0, *c1, *c2;
};

template <class F, class T = TorqueSum<>>
class VerletKickDrift;

template <FieldTag... Fs, FieldTag... Ts>
class VerletKickDrift<ForceSum<Fs...>, TorqueSum<Ts...>> {
public:
    static constexpr std::string_view name = "verlet_kick_drift";
    using reads = Reads<particle::InvMass, particle::InvInertia, Gravity, Fs..., Ts...>;
    using writes = Writes<particle::Position, particle::Velocity, particle::AngularVelocity, LastDrift,
                          PendingKick>;

    template <class V>
    void run(const StepContext& ctx, V& v) {
        const double dt = ctx.dt;
        // Sub-step k > 0 of a sub-cycle, or a deferred outer step before: the previous step's
        // closing half kick is still due. Applied here with this step's opening half when the
        // step is the same (always, unless a scene changed its step in between).
        auto& pending = v.template get<PendingKick>();
        bool owed = ctx.substep > 0;
        if (pending.apply) {
            if (pending.dt == dt) {
                owed = true;
            } else {
                pending.apply();
            }
            pending.apply = nullptr;
        }
        const int halves = owed ? 2 : 1;
        auto x = v.template get<particle::Position>();
        Kick<V, Fs...> kk(v, dt);
        // The largest |v|^2 of the drift, per thread (max_keeping_nan: any order gives the same).
        // One piece per thread (parallel_for_stream), each pass over the whole piece: in pieces of
        // 1 024 particles per pass, so the drift and the maximum would find the kick's velocities
        // in L1, the kick-drift took 1.4x as long (the prefetchers restart; session 32).
        tbb::enumerable_thread_specific<double> vmax2(0.0);
        parallel_for_stream(x.size(), [&](std::size_t b, std::size_t e) {
            kk(b, e, halves);
            for (int k = 0; k < 3; ++k) {
                double* xk = x.comp(k);
                const double* uk = kk.u.comp(k);
                for (std::size_t i = b; i < e; ++i)
                    xk[i] += dt * uk[i];
            }
            // Four independent maxima (q > m ? q : m is one MAXPD, and four chains do not wait
            // on each other); a NaN is kept aside, since MAXPD drops it.
            const double *u0 = kk.u.comp(0), *u1 = kk.u.comp(1), *u2 = kk.u.comp(2);
            double m4[4] = {0, 0, 0, 0};
            bool nan = false;
            std::size_t i = b;
            for (; i + 4 <= e; i += 4)
                for (std::size_t l = 0; l < 4; ++l) {
                    const double q = u0[i + l] * u0[i + l] + u1[i + l] * u1[i + l] +
                                     u2[i + l] * u2[i + l];
                    m4[l] = q > m4[l] ? q : m4[l];
                    nan = nan || q != q;
                }
            for (; i < e; ++i) {
                const double q = u0[i] * u0[i] + u1[i] * u1[i] + u2[i] * u2[i];
                m4[0] = q > m4[0] ? q : m4[0];
                nan = nan || q != q;
            }
            double& m = vmax2.local();
            for (const double q : m4)
                m = q > m ? q : m;
            if (nan)
                m = std::numeric_limits<double>::quiet_NaN();
        });
        double m = 0.0;
        for (const double q : vmax2)
            m = max_keeping_nan(m, q);
        auto& last = v.template get<LastDrift>();
        last.step = ctx.step;
        last.distance = dt * std::sqrt(m);
    }

    // The half kick v += (dt/2) a, w += (dt/2) T / I over [b, e), applied `halves` times.
    template <class V, class... Gs>
    struct Kick {
        Kick(V& v, double dt)
            : u(v.template get<particle::Velocity>()),
              w(v.template get<particle::AngularVelocity>()),
              inv_m(v.template get<particle::InvMass>()),
              inv_i(v.template get<particle::InvInertia>()), g(v.template get<Gravity>().g),
              h(0.5 * dt),
              // The accumulator pointers are fetched once, not per element (a lookup per element
              // made the kick cost as much as a contact loop); the sum keeps the order
              // 0 + F_1 + F_2 + ...
              fs{Part<Gs, false>(v.template get<Gs>())...},
              ts{Part<Ts, true>(v.template get<Ts>())...} {}

        void operator()(std::size_t b, std::size_t e, int halves) const {
            if (halves == 2)
                run<2>(b, e);
            else
                run<1>(b, e);
        }

        // Particle by particle, its three components together: a load is one line per particle
        // (components/particle_fields.hpp), read once for its force and torque.
        template <int Halves>
        void run(std::size_t b, std::size_t e) const {
            rows<Halves>(u.comp(0),
                         u.comp(1),
                         u.comp(2),
                         w.comp(0),
                         w.comp(1),
                         w.comp(2),
                         inv_m.comp(0),
                         inv_i.comp(0),
                         fs,
                         ts,
                         h,
                         g,
                         b,
                         e);
        }

        // The velocities and spins as restrict parameters: they alias nothing else the loop
        // reads, and without saying so the compiler did not vectorize a load's line (an
        // interleaved group of loads with a gap) behind a run-time alias check; and not inlined,
        // since inlined into the caller the promise was lost (the coupled scenes' kick, summing
        // the load, the drag and the pressure force, went unvectorized). (Compiled for
        // AVX-512 as well, the kick-drift ran no faster on the B bed: 206 against 203 µs per
        // step, session 35; it waits on memory, as in session 26.)
        template <int Halves, class FT, class TT>
        [[gnu::noinline]] static void rows(double* __restrict u0,
                                           double* __restrict u1,
                                           double* __restrict u2,
                                           double* __restrict w0,
                                           double* __restrict w1,
                                           double* __restrict w2,
                                           const double* __restrict im,
                                           const double* __restrict ii,
                                           const FT fl,
                                           const TT tl,
                                           const double hh,
                                           const std::array<double, 3> g,
                                           std::size_t b,
                                           std::size_t e) {
            const double g0 = g[0], g1 = g[1], g2 = g[2];
            for (std::size_t i = b; i < e; ++i) {
                const double a0 = hh * (sum(fl, i, 0) * im[i] + g0);
                const double a1 = hh * (sum(fl, i, 1) * im[i] + g1);
                const double a2 = hh * (sum(fl, i, 2) * im[i] + g2);
                u0[i] += a0;
                u1[i] += a1;
                u2[i] += a2;
                if constexpr (Halves == 2) {
                    u0[i] += a0;
                    u1[i] += a1;
                    u2[i] += a2;
                }
                if constexpr (sizeof...(Ts) > 0) {
                    const double b0 = hh * sum(tl, i, 0) * ii[i];
                    const double b1 = hh * sum(tl, i, 1) * ii[i];
                    const double b2 = hh * sum(tl, i, 2) * ii[i];
                    w0[i] += b0;
                    w1[i] += b1;
                    w2[i] += b2;
                    if constexpr (Halves == 2) {
                        w0[i] += b0;
                        w1[i] += b1;
                        w2[i] += b2;
                    }
                }
            }
        }

        // 0 + P_1 + P_2 + ..., component k of particle i.
        template <class Tuple>
        static double sum(const Tuple& ps, std::size_t i, int k) {
            return std::apply([&](const auto&... p) { return (0.0 + ... + p(i, k)); }, ps);
        }

        decltype(std::declval<V&>().template get<particle::Velocity>()) u;
        decltype(std::declval<V&>().template get<particle::AngularVelocity>()) w;
        decltype(std::declval<V&>().template get<particle::InvMass>()) inv_m;
        decltype(std::declval<V&>().template get<particle::InvInertia>()) inv_i;
        std::array<double, 3> g;
        double h;
        std::tuple<Part<Gs, false>...> fs;
        std::tuple<Part<Ts, true>...> ts;
    };

    template <class V, class... Gs>
    static void kick(V& v, double dt) {
        Kick<V, Gs...> kk(v, dt);
        parallel_for_stream(kk.u.size(), [&](std::size_t b, std::size_t e) { kk(b, e, 1); });
    }
};

template <class F, class T = TorqueSum<>>
class VerletKick;

template <FieldTag... Fs, FieldTag... Ts>
class VerletKick<ForceSum<Fs...>, TorqueSum<Ts...>> {
public:
    static constexpr std::string_view name = "verlet_kick";
    using reads = Reads<particle::InvMass, particle::InvInertia, Gravity, Fs..., Ts...>;
    using writes = Writes<particle::Velocity, particle::AngularVelocity, PendingKick>;

    template <class V>
    void run(const StepContext& ctx, V& v) {
        using Pair = VerletKickDrift<ForceSum<Fs...>, TorqueSum<Ts...>>;
        // Not the last sub-step of a sub-cycle: the next VerletKickDrift applies this half.
        if (ctx.substep + 1 < ctx.substeps)
            return;
        if (ctx.defer_kick && ctx.substeps == 1) {
            // Left to the next step, or to Simulation::synchronize. The spans stay valid until
            // then: particles move between arrays only at a sync point, which comes after one.
            auto& pending = v.template get<PendingKick>();
            pending.dt = ctx.dt;
            pending.apply = [kk = typename Pair::template Kick<V, Fs...>(v, ctx.dt)] {
                parallel_for_stream(kk.u.size(),
                                                      [&](std::size_t b, std::size_t e) { kk(b, e, 1); });
            };
            return;
        }
        Pair::template kick<V, Fs...>(v, ctx.dt);
    }
};

} // namespace fb
