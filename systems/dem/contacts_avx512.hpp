#pragma once
// The particle-particle loop of ParticleContacts for the linear spring-dashpot law, eight
// contacts at a time with AVX-512, for one contact block (and the particle-wall loop of
// WallLoop the same way, below). Why: the scalar loop waits on one
// contact's chain of roots and divisions (normal -> spring projection -> Coulomb -> force) and
// on a mispredicted "touching?" branch for every other list entry; here the touching entries of
// a chunk of rows are first compacted (no branch), then evaluated in 8-wide vectors, then their
// forces are summed in list order by one pass that adds each contact's six values as one vector
// (BlockArrays::acc).
//
// The arithmetic is the scalar loop's, operation for operation, in the same order, with IEEE
// roots and divisions and no fused multiply-add (-ffp-contract=off), and the sums are taken in
// the same order: forces, torques, springs and contact statistics are bit-identical to the
// scalar loop's (tests/dem/determinism_test.cpp checks this on a settling bed). So the choice
// of kernel never changes a result; it is made once per process (engine/simd_kernel.hpp):
//   FLUIDBED_CONTACT_KERNEL = auto (default: avx512 where the CPU and OS have AVX-512 F, VL, BW
//                             and DQ) | scalar | avx512
// The binary is built for baseline x86-64; only this file's functions use AVX-512, and only
// after the CPU check. Scenes with more than one material take the scalar loop.
#include "components/dem_fields.hpp"
#include "engine/simd_kernel.hpp"
#include "systems/dem/wall_geometry.hpp"

#include <cstddef>
#include <cstdint>

namespace fb::dem::simd {

using fb::simd::avx512_supported;
using fb::simd::Kernel;
using fb::simd::kernel_name;

// The kernel of this process's contact loops (particle-particle and particle-wall).
[[nodiscard]] Kernel contact_kernel();
void set_contact_kernel(Kernel k); // tests and the bench; ConfigError for avx512 without it

// The law's constants, as LinearSpringDashpot holds them.
struct LsdConstants {
    double k_n, k_t, mu_f;
    double c_n, c_t; // 2 zeta_n sqrt(k_n), 2 zeta_t sqrt((2/7) k_t)
};

// What one block reads and writes (ParticleContacts' locals).
struct BlockArrays {
    const double *x0, *x1, *x2, *u0, *u1, *u2, *w0, *w1, *w2;
    const double *dia, *inv_mass;
    const std::uint32_t *offset, *neighbor, *slot;
    const std::uint32_t* row_of; // the owner row of each list entry, for the lanes of a group
    float* spring;               // 3 per list entry
    std::uint8_t* touching;      // 1 per list entry
    double* crossing;            // 6 per crossing slot
    // The lines of particle::ContactLoad, one 64-byte line per particle: F x y z, T x y z (the
    // radius times the sum of n x F_t), then two of padding. One vector read-modify-write per
    // reaction instead of six scalar ones: the scalar summing pass held a quarter of the B bed's
    // profile (session 26).
    double* acc;
    // Every particle has dia[0] and inv_mass[0] (a monodisperse bed of one material, as the
    // Geldart-A class is): the loop skips their gathers and the m_ab division (same bits).
    bool uniform;
};

// Doubles per particle in BlockArrays::acc: the stride of particle::ContactLoad.
inline constexpr std::size_t acc_stride = 8;

// Rows [begin, end): a partner below direct_end takes its reaction straight into its accumulator,
// one at or past it into its crossing slot (ParticleContacts orders the blocks). Returns acc
// updated with this block's contacts.
//
// The block clears the lines it uses just before it first adds to them, never past zero_end:
// lines [zeroed, zero_end) hold stale values on entry, and on return [zeroed, max(end, zeroed))
// are cleared or summed into (zeroed is updated). Why not clear them all up front: the study's
// A bed has 17 438 rows per block, and the two blocks' lines (2.2 MB) overflow the L2 cache, so
// every partner's first add read its cleared line back from L3; cleared a chunk ahead, it is
// still in L2.
[[nodiscard]] ContactStats lsd_block_avx512(const BlockArrays& a,
                                            const LsdConstants& law,
                                            double dt,
                                            std::size_t begin,
                                            std::size_t end,
                                            std::size_t direct_end,
                                            std::size_t zero_end,
                                            std::size_t& zeroed,
                                            ContactStats acc);

// The particle-wall loop of WallLoop (wall_contacts.hpp) for the same law, over near-wall particles
// near[begin, end), each against the walls of its near_walls bits: the scalar loop's arithmetic
// and sums in its order, bit-identical.
struct WallArrays {
    const double *x0, *x1, *x2, *u0, *u1, *u2, *w0, *w1, *w2;
    const double *dia, *mass;
    double* spring[18]; // WallSpring: x y z of wall w in columns 3 w .. 3 w + 2
    std::uint8_t* mask; // WallContactMask
    double* ft; // per near-wall entry q: the wall force (ft[6q..6q+2]) and torque (6q+3..6q+5)
    double lo[3], hi[3]; // the domain's walls
    bool present[6], frictionless[6];
};

// The per-wall bookkeeping both wall loops share (wall_contacts.hpp and its vector form): whether
// particle i (radius r) touches wall w, with its overlap delta [m] and its bit set; a contact
// that has just ended gets a zero spring and its bit cleared. An absent wall is never touched.
[[nodiscard]] inline bool touches_wall(const WallArrays& a,
                                       int wall,
                                       std::size_t i,
                                       double r,
                                       std::uint8_t& bits,
                                       double& delta) noexcept {
    if (!a.present[wall])
        return false;
    const int ax = wall / 2;
    const double* const xa = ax == 0 ? a.x0 : ax == 1 ? a.x1 : a.x2;
    delta = wall_overlap(wall, xa[i], a.lo[ax], a.hi[ax], r);
    const auto bit = static_cast<std::uint8_t>(1u << wall);
    if (delta <= 0) {
        if (bits & bit) { // contact ended: the spring resets
            a.spring[3 * wall][i] = a.spring[3 * wall + 1][i] = a.spring[3 * wall + 2][i] = 0.0;
            bits = static_cast<std::uint8_t>(bits & ~bit);
        }
        return false; // the common case: away from this wall, spring already zero
    }
    bits = static_cast<std::uint8_t>(bits | bit);
    return true;
}

[[nodiscard]] ContactStats lsd_walls_avx512(const WallArrays& a,
                                            const LsdConstants& law,
                                            double dt,
                                            const std::uint32_t* near,
                                            const std::uint8_t* near_walls,
                                            std::size_t begin,
                                            std::size_t end,
                                            ContactStats acc);

} // namespace fb::dem::simd
