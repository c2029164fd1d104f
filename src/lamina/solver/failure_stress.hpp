#pragma once
/// The stress the failure criteria are judged on with
/// laminate.failure_stress = "kernel_average" (docs/numerics.md, "The
/// stress failure is judged on"): a Shepard average of the trial stress over
/// each particle's neighbours of its own material,
///
///   sbar_i = sum_j V_j W_ij sigma_j / sum_j V_j W_ij,
///
/// j over i itself (W(0)) and the listed neighbours within the support that
/// have i's material index (a 0-degree ply does not average with a 90-degree
/// ply, nor a ply with the interlayer), V_j = m_j / rho_j. Dividing by the
/// kernel sum makes the average exact for a uniform field wherever the
/// neighbourhood is cut short (free surfaces, material boundaries): Shepard
/// (1968), as used for SPH field smoothing by Randles & Libersky (1996).
#include <cstdint>
#include <vector>

#include "lamina/core/tensor.hpp"
#include "lamina/neighbours/neighbour_list.hpp"
#include "lamina/particles/store.hpp"
#include "lamina/sph/pair_loops.hpp"

namespace lamina {

/// The Shepard average above, for every owned particle whose material index
/// m has averaged[m] != 0, of the global-frame `stress` with the volumes
/// `volume` (both s.size() entries: owned particles and ghosts, the
/// ghosts' given by ParticleStore::copy_to_ghosts). Writes average[i] and weight[i] = sum_j V_j
/// W_ij for those particles (owned entries; the others are left as they are). With
/// `cut_open_pairs`, the pairs laminate_pair_cut() cuts are left out, as in
/// every other pair loop. `body` may be a half list (the symmetric schedule
/// `schedule` shares its rows among the threads, each pair evaluated once and
/// added to both particles, as in sph/pair_loops) or a full list (rows on
/// their own). The sums run in an order fixed by the list and the thread
/// count, so the result is deterministic for a fixed thread count.
template <class Kernel>
void kernel_average_stress(const ParticleStore& s, const NeighbourList& body,
                           const std::vector<Sym3>& stress, const std::vector<double>& volume,
                           const std::vector<std::uint8_t>& averaged, bool cut_open_pairs,
                           SymmetricSchedule& schedule, std::vector<Sym3>& average,
                           std::vector<double>& weight);

}  // namespace lamina
