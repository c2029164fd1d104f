#pragma once
/// The optimised pair loops the solver runs: the same sums as the reference
/// operators of sph/operators.hpp (physics.md 3), arranged for speed
/// (docs/performance.md):
///   - per-particle factors (V_j = m_j / rho_j, sigma_j / rho_j^2) computed once
///     per step for owned particles and ghosts, not once per pair;
///   - listed pairs beyond the support rejected on r^2, before the square root;
///   - the kernel written in q = r / h with the powers of h hoisted, and, when
///     every particle has the same h and dp (one lattice spacing, the usual
///     case), h, 1 / h and W(dp) constant for the whole loop;
///   - the symmetric M_i accumulated as six sums, not nine.
/// The reference operators stay as the readable statement of the equations;
/// tests/unit/test_pair_loops.cpp checks both agree to round-off.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "lamina/core/case.hpp"
#include "lamina/core/tensor.hpp"
#include "lamina/neighbours/neighbour_list.hpp"
#include "lamina/particles/store.hpp"

namespace lamina {

/// Per-particle factors of the pair loops, owned particles and ghosts. Kept
/// by the caller between steps so that a step allocates nothing.
struct PairScratch {
  std::vector<double> volume;         ///< m_j / rho_j
  std::vector<Sym3> stress_over_rho2; ///< sigma_j / rho_j^2
  std::vector<std::uint8_t> tensile;  ///< 1 where R_j != 0 (some principal stress > 0)
  std::size_t bytes() const {
    return volume.capacity() * sizeof(double) + stress_over_rho2.capacity() * sizeof(Sym3) +
           tensile.capacity();
  }
};

/// True when every particle (owned and ghost) has the same smoothing length
/// and the same spacing, so that the loops may treat them as constants.
bool uniform_resolution(const ParticleStore& s);

/// As compute_velocity_gradient (sph/operators.hpp). `uniform` must be
/// uniform_resolution(s).
template <class Kernel>
std::size_t velocity_gradient_loop(ParticleStore& s, const NeighbourList& body,
                                   const SphSettings& settings, bool uniform, PairScratch& scratch);

/// As compute_forces (sph/operators.hpp). `uniform` must be uniform_resolution(s).
template <class Kernel>
void force_loop(ParticleStore& s, const NeighbourList& body, const SphSettings& settings,
                bool uniform, PairScratch& scratch);

}  // namespace lamina
