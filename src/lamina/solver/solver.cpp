#include "lamina/solver/solver.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <stdexcept>
#include <tuple>
#include <type_traits>

#include "lamina/core/error.hpp"
#include "lamina/geometry/builders.hpp"
#include "lamina/sph/kernel.hpp"
#include "lamina/sph/pair_loops.hpp"

namespace lamina {

Solver::Solver(SolverSetup setup, ParticleStore store, Communicator comm)
    : setup_(std::move(setup)), store_(std::move(store)), comm_(comm) {
  if (comm_.distributed()) {
    // What the halo does not carry yet (docs/parallel.md).
    if (backend_kind(setup_) != BackendKind::cpu)
      throw InputError(
          "a distributed run needs the cpu backend (the reference path is one process)");
    if (setup_.damage.matrix_cracks_open)
      throw InputError(
          "laminate.matrix_cracks_open: not yet in a distributed run (its crack lines are not "
          "exchanged between ranks); run the case on one rank, or set it to false");
  }
  store_.clear_ghosts();
  store_.shrink_to_fit();
  // The backend, once: its neighbour lists, loops and scratch serve every
  // step (no ghosts yet: they copy their sources' h and dp).
  backend_ = make_backend(backend_kind(setup_), setup_.model.kernel, uniform_resolution(store_));
  const std::size_t n = store_.owned();
  groups_.assign(setup_.materials.size(), {});
  for (std::size_t i = 0; i < n; ++i) {
    const auto m = static_cast<std::size_t>(store_.material[i]);
    if (m >= setup_.materials.size())
      throw InputError(
          fmt::format("particle {} refers to material {} of {}", i, m, setup_.materials.size()));
    groups_[m].push_back(static_cast<std::uint32_t>(i));
  }
  for (const auto& mat : setup_.materials) {
    plane_wave_modulus_.push_back(mat.plane_wave_modulus);
    through_thickness_modulus_.push_back(mat.through_thickness_modulus);
  }
  // The models each group runs (GroupModels).
  for (const auto& mat : setup_.materials) {
    GroupModels& g = models_.emplace_back(GroupModels{
        mat.strength, mat.eos, setup_.damage.enabled ? mat.failure : FailureModel{NoFailure{}}});
    // Yashiro et al., Appendix (Eq. 7), for the plies (those with the ply criteria).
    const auto* linear = std::get_if<OrthotropicStrength>(&mat.strength);
    if (setup_.damage.nonlinear_shear && linear && std::holds_alternative<PlyFailure>(mat.failure))
      g.strength = NonlinearShearStrength{.linear = *linear, .g12 = mat.degradation.intact.g12};
  }
  // The materials whose criteria are judged on the kernel average
  // (FailureStress::kernel_average): those that judge criteria at all (not a
  // ductile one, which sums plastic strain instead).
  averaged_material_.assign(setup_.materials.size(), 0);
  if (setup_.damage.enabled && setup_.damage.failure_stress == FailureStress::kernel_average) {
    for (std::size_t m = 0; m < setup_.materials.size(); ++m)
      if (std::visit([](const auto& f) { return std::decay_t<decltype(f)>::judges; },
                     setup_.materials[m].failure))
        averaged_material_[m] = 1;
  }
  average_failure_stress_ = std::find(averaged_material_.begin(), averaged_material_.end(), 1) !=
                            averaged_material_.end();
  if (average_failure_stress_) store_.trial_old_density.resize(n);

  double hmax = 0.0;
  for (std::size_t i = 0; i < n; ++i) hmax = std::max(hmax, store_.smoothing[i]);
  const double support = 2.0;  // both kernels have support 2h
  double dpmax = 0.0;
  for (std::size_t i = 0; i < n; ++i) dpmax = std::max(dpmax, store_.spacing[i]);
  const double skin = setup_.model.skin_ratio * support * hmax;
  // Contact pairs close at the impact speed: give them a skin of half a
  // spacing (or the body skin if that is wider), so that the approach of the
  // bodies does not force a rebuild every few steps (maybe_rebuild).
  criteria_ = {.support = support,
               .contact_ratio = setup_.contact.distance_ratio,
               .skin = skin,
               .contact_skin = std::max(skin, 0.5 * dpmax),
               // the optimised loops are symmetric; the reference operators read full lists
               .half_body = backend_->half_body_list()};
  ghost_range_ = std::max(support * hmax + criteria_.skin,
                          setup_.contact.distance_ratio * dpmax + criteria_.contact_skin);
  for (std::size_t i = 0; i < n; ++i) body_count_ = std::max(body_count_, store_.body[i] + 1);
  for (const auto& plane : setup_.planes)
    mirrored_axis_[static_cast<std::size_t>(plane.axis)] = true;
  store_.half_velocity.resize(n);
  // The plastic state, where a material is plastic (empty otherwise).
  prepare_plastic_fields(store_, setup_.materials);
  if (setup_.sph.energy == EnergyForm::strain_rate) store_.strain_power.assign(n, 0.0);
  if (setup_.damage.delamination_opens) build_opening_columns();
  if (setup_.damage.matrix_cracks_open) build_crack_lines();
  contact_dt_ = contact_time_step();
  update_openings();
  update_cracks();

  if (comm_.distributed()) {
    // Everything above was found on the whole model, the same on every
    // rank; from here each rank holds its box's particles.
    const std::vector<Vec3> where(store_.position.begin(),
                                  store_.position.begin() + static_cast<long>(n));
    domain_ =
        std::make_unique<Domain>(comm_, Decomposition::recursive_bisection(where, comm_.size()));
    domain_->keep_own(store_, where);
    // The loops' sums that need their remote neighbours' midway (the
    // mean-free artificial stress's means), from their owners. (The domain,
    // not this solver: it keeps its address when a solver is moved.)
    backend_->set_remote_values(
        [domain = domain_.get()](std::vector<double>& values) { domain->refresh_values(values); });
    opening_of_id_.assign(n, -1);
    for (std::size_t k = 0; k < opening_interlayer_.size(); ++k)
      opening_of_id_[opening_interlayer_[k]] = static_cast<std::int32_t>(k);
    regroup();
  }
  rebuild_neighbours();
  refresh_state();
  first_dt_ = stable_time_step();
}

void Solver::build_opening_columns() {
  // Lattice columns by the initial x, y (to a quarter spacing), and each
  // interlayer particle by its column and interface.
  const std::size_t n = store_.owned();
  auto column = [&](std::size_t i) {
    const double dp = store_.spacing[i];
    const Vec3& x = store_.initial_position[i];
    const auto cx = static_cast<std::int64_t>(std::llround(4.0 * x.x / dp));
    const auto cy = static_cast<std::int64_t>(std::llround(4.0 * x.y / dp));
    return std::pair{cx, cy};
  };
  std::map<std::tuple<std::int64_t, std::int64_t, std::uint32_t>, std::uint32_t> interlayer_at;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t level = store_.laminate_tag[i] & laminate_level_mask;
    if (level % 2 == 1) {
      const auto [cx, cy] = column(i);
      interlayer_at[{cx, cy, level}] = static_cast<std::uint32_t>(i);
      opening_interlayer_.push_back(static_cast<std::uint32_t>(i));
    }
  }
  if (opening_interlayer_.empty()) return;
  // A ply particle of level 2b has interface b - 1 (level 2b - 1) above it
  // and interface b (level 2b + 1) below; it joins a column where it lies
  // within the kernel's support of that column's interlayer particle.
  std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> members(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t level = store_.laminate_tag[i] & laminate_level_mask;
    if (level % 2 == 1 || store_.body[i] != store_.body[opening_interlayer_[0]]) continue;
    const auto [cx, cy] = column(i);
    for (const auto& [neighbour, bit] :
         {std::pair{level + 1, laminate_open_below}, std::pair{level - 1, laminate_open_above}}) {
      if (level == 0 && bit == laminate_open_above) continue;
      const auto it = interlayer_at.find({cx, cy, neighbour});
      if (it == interlayer_at.end()) continue;
      const std::uint32_t p = it->second;
      const double reach = 2.0 * std::max(store_.smoothing[i], store_.smoothing[p]);  // support 2h
      if (std::abs(store_.initial_position[i].z - store_.initial_position[p].z) < reach)
        members[p].push_back({static_cast<std::uint32_t>(i), bit});
    }
  }
  opening_offset_.assign(1, 0);
  for (const std::uint32_t p : opening_interlayer_) {
    for (const auto& [i, bit] : members[p]) {
      opening_member_.push_back(i);
      opening_bit_.push_back(bit);
    }
    opening_offset_.push_back(static_cast<std::uint32_t>(opening_member_.size()));
  }
}

void Solver::build_crack_lines() {
  // The ply particles by their lattice cell (initial position to a quarter
  // spacing), as build_opening_columns finds its columns.
  const std::size_t n = store_.owned();
  using Cell = std::tuple<std::int64_t, std::int64_t, std::int64_t>;
  auto cell = [&](std::size_t i) {
    const double dp = store_.spacing[i];
    const Vec3& x = store_.initial_position[i];
    return Cell{std::llround(4.0 * x.x / dp), std::llround(4.0 * x.y / dp),
                std::llround(4.0 * x.z / dp)};
  };
  auto is_ply = [&](std::size_t i) { return store_.ply[i] >= 0 && store_.interface[i] < 0; };
  std::map<Cell, std::uint32_t> at;
  for (std::size_t i = 0; i < n; ++i)
    if (is_ply(i)) at[cell(i)] = static_cast<std::uint32_t>(i);
  crack_offset_.assign(1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!is_ply(i)) continue;
    // The crack normal is material axis 2, in the plane across the fibre:
    // y in a 0-degree ply, x in a 90-degree one. Another angle has no
    // lattice line along it.
    const double angle = store_.ply_angle[i];
    const double folded = std::fmod(std::fmod(angle, 180.0) + 180.0, 180.0);
    const bool zero = std::abs(folded) < 1e-6 || std::abs(folded - 180.0) < 1e-6;
    const bool ninety = std::abs(folded - 90.0) < 1e-6;
    if (!zero && !ninety)
      throw InputError(fmt::format(
          "laminate.matrix_cracks_open: ply {} lies at {} degrees; matrix cracks open only in "
          "0 and 90 degree plies (their crack normals lie along the lattice)",
          store_.ply[i], angle));
    const std::size_t a = zero ? 1 : 0;
    crack_particle_.push_back(static_cast<std::uint32_t>(i));
    // The crack is the plane between the particle (row 0) and row -1 of its
    // line along a (CrackSides). The rows that record it (crack_cut: every
    // pair across it within the support has an end among them), and what: the
    // particle itself and row +1 on their - side (0 and 1 rows between them
    // and the plane), rows -1 and -2 on their + side (0 and 1). The
    // particle's own entry first: its mark (the only 0 on a - side).
    const Cell c = cell(i);
    auto enter = [&](std::uint32_t j, std::size_t side, std::uint8_t rows) {
      crack_member_.push_back(j);
      crack_slot_.push_back(static_cast<std::uint8_t>(2 * a + side));
      crack_rows_.push_back(rows);
    };
    enter(static_cast<std::uint32_t>(i), 1, 0);
    for (const std::int64_t k : {1, -1, -2}) {
      Cell m = c;
      (a == 0 ? std::get<0>(m) : std::get<1>(m)) += 4 * k;
      const auto it = at.find(m);
      if (it == at.end()) continue;
      const std::uint32_t j = it->second;
      // (Another material beyond the ply's edge is not its line.)
      if (store_.material[j] != store_.material[i]) continue;
      enter(j, k > 0 ? 1 : 0, static_cast<std::uint8_t>(k > 0 ? 1 : -k - 1));
    }
    crack_offset_.push_back(static_cast<std::uint32_t>(crack_member_.size()));
  }
  store_.crack_sides.assign(n, CrackSides{});
}

void Solver::update_cracks() {
  if (!setup_.damage.matrix_cracks_open) return;
  std::vector<CrackSides>& sides = store_.crack_sides;
  const std::size_t n = store_.owned();
  for (std::size_t i = 0; i < n; ++i) sides[i].was = sides[i].now;
  for (std::size_t k = 0; k < crack_particle_.size(); ++k) {
    const std::uint32_t p = crack_particle_[k];
    const std::uint32_t first = crack_offset_[k];
    // Entered once: the particle's own - side at 0 rows is its crack's mark.
    // Matrix cracking is permanent (docs/physics.md 5).
    if (sides[p].now[crack_slot_[first]] == 0) continue;
    if (!(store_.damage[p] & DamageMode::matrix_cracking)) continue;
    for (std::uint32_t q = first; q < crack_offset_[k + 1]; ++q) {
      std::uint8_t& rows = sides[crack_member_[q]].now[crack_slot_[q]];
      rows = std::min(rows, crack_rows_[q]);
    }
    cracks_open_ = true;
  }
  if (cracks_open_) cut_open_pairs_ = true;
  store_.copy_to_ghosts(sides, setup_.planes);
}

void Solver::regroup() {
  const std::size_t n = store_.owned();
  for (auto& g : groups_) g.clear();
  for (std::size_t i = 0; i < n; ++i)
    groups_[static_cast<std::size_t>(store_.material[i])].push_back(static_cast<std::uint32_t>(i));
  // (The local index of each id serves the openings only.)
  if (!domain_ || opening_interlayer_.empty()) return;
  local_of_id_.assign(opening_of_id_.size(), std::numeric_limits<std::uint32_t>::max());
  for (std::size_t i = 0; i < n; ++i) local_of_id_[store_.id[i]] = static_cast<std::uint32_t>(i);
}

void Solver::update_openings_distributed() {
  // No interlayer, nothing to open (the same on every rank: the columns are
  // the whole model's), and no collective.
  if (opening_interlayer_.empty()) return;
  const std::uint32_t both = laminate_open_below | laminate_open_above;
  const std::size_t n = store_.owned();
  // Last step's new bits become "was open": for every owned particle, which
  // is what the one-process list of last step's particles does (the others'
  // bits did not change), and survives a migration.
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t& t = store_.laminate_tag[i];
    t = (t & ~(both << 2)) | ((t & both) << 2);
  }
  // The interlayer particles of this rank that delaminated since, then those
  // of every rank, in rank order.
  std::vector<std::uint32_t> fresh;
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t k = opening_of_id_[store_.id[i]];
    if (k < 0 || (store_.laminate_tag[i] & both) || !(store_.damage[i] & DamageMode::delamination))
      continue;
    fresh.push_back(store_.id[i]);
  }
  const std::vector<std::byte> all = comm_.all_gather(std::as_bytes(std::span(fresh)));
  const std::size_t count = all.size() / sizeof(std::uint32_t);
  constexpr std::uint32_t elsewhere = std::numeric_limits<std::uint32_t>::max();
  for (std::size_t q = 0; q < count; ++q) {
    std::uint32_t p = 0;
    std::memcpy(&p, all.data() + q * sizeof p, sizeof p);
    const auto k = static_cast<std::size_t>(opening_of_id_[p]);
    // Delamination is permanent (docs/physics.md 5): the bits are set once.
    if (local_of_id_[p] != elsewhere) store_.laminate_tag[local_of_id_[p]] |= both;
    for (std::uint32_t m = opening_offset_[k]; m < opening_offset_[k + 1]; ++m)
      if (const std::uint32_t i = local_of_id_[opening_member_[m]]; i != elsewhere)
        store_.laminate_tag[i] |= opening_bit_[m];
  }
  open_interlayers_ += count;
  cut_open_pairs_ = open_interlayers_ > 0;
}

void Solver::update_openings() {
  if (domain_) {
    update_openings_distributed();
    return;
  }
  const std::uint32_t both = laminate_open_below | laminate_open_above;
  // Last step's new bits become "was open" (laminate_pair_was_cut).
  for (const std::uint32_t i : fresh_) {
    std::uint32_t& t = store_.laminate_tag[i];
    t = (t & ~(both << 2)) | ((t & both) << 2);
  }
  fresh_.clear();
  std::size_t open = 0;
  for (std::size_t k = 0; k < opening_interlayer_.size(); ++k) {
    const std::uint32_t p = opening_interlayer_[k];
    std::uint32_t& tag = store_.laminate_tag[p];
    if (!(tag & both)) {
      if (!(store_.damage[p] & DamageMode::delamination)) continue;
      // Delamination is permanent (docs/physics.md 5): the bits are set once.
      tag |= both;
      for (std::uint32_t q = opening_offset_[k]; q < opening_offset_[k + 1]; ++q) {
        store_.laminate_tag[opening_member_[q]] |= opening_bit_[q];
        fresh_.push_back(opening_member_[q]);
      }
      fresh_.push_back(p);
    }
    ++open;
  }
  open_interlayers_ = open;
  cut_open_pairs_ = open > 0;
}

std::size_t Solver::bytes() const {
  auto b = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  std::size_t total = store_.bytes() + backend_->bytes();
  for (const NeighbourList* l : {&lists_.body, &lists_.contact})
    total += b(l->offset) + b(l->index);
  for (const auto& g : groups_) total += b(g);
  return total;
}

double Solver::contact_time_step() const {
  // A contact spring k = stiffness M d0 between the lightest particles has
  // omega = sqrt(2 k / m); keep dt at half the explicit limit 2 / omega.
  double mmin = std::numeric_limits<double>::max(), dpmax = 0.0, mod = 0.0;
  std::vector<int> bodies;
  for (std::size_t i = 0; i < store_.owned(); ++i) {
    mmin = std::min(mmin, store_.mass[i]);
    dpmax = std::max(dpmax, store_.spacing[i]);
    if (std::find(bodies.begin(), bodies.end(), store_.body[i]) == bodies.end())
      bodies.push_back(store_.body[i]);
  }
  // (Springs act between bodies, and across opened interfaces within one.)
  // (A rigid wall's spring on a particle has the pair spring's omega: RigidWall.)
  if (bodies.size() < 2 && opening_interlayer_.empty() && !setup_.damage.matrix_cracks_open &&
      !setup_.wall.present)
    return std::numeric_limits<double>::max();
  for (double m : plane_wave_modulus_) mod = std::max(mod, m);
  const double k = setup_.contact.stiffness * mod * setup_.contact.distance_ratio * dpmax;
  return 0.5 * 2.0 / std::sqrt(2.0 * k / mmin);
}

void Solver::rebuild_neighbours() {
  if (domain_) {
    // (The ranks' particles drift apart as the bodies move: cut again.)
    if (domain_->imbalance(store_) > rebalance_threshold) domain_->rebalance(store_);
    domain_->migrate(store_);
    regroup();
  }
  backend_->build_neighbours(store_, setup_.planes, ghost_range_, criteria_, lists_, domain_.get());
  // The new ghosts' crack sides and origins, from their sources.
  if (setup_.damage.matrix_cracks_open) {
    store_.crack_origin.assign(store_.initial_position.begin(), store_.initial_position.end());
    store_.copy_points_to_ghosts(store_.crack_origin, setup_.planes);
    store_.copy_to_ghosts(store_.crack_sides, setup_.planes);
  }
  store_.reference_position.assign(store_.position.begin(),
                                   store_.position.begin() + static_cast<long>(store_.owned()));
  ++rebuilds_;
}

void Solver::maybe_rebuild() {
  // The lists stay valid while no pair left out at the last rebuild can have
  // come within its cutoff. For i, j of one body with displacements d_i, d_j
  // since then, |d_i - d_j| <= |d_i - u| + |d_j - u| for any vector u. Taking
  // u_b at the centre of body b's displacements (with its components normal
  // to the mirror planes zeroed, so that a ghost's mirrored displacement obeys
  // the same bound), the body list holds while 2 max_b r_b < skin, with
  // r_b = max_{i in b} |d_i - u_b|, and the contact list while
  // r_a + r_b + |u_a - u_b| < contact skin for every pair of bodies. A ball
  // flying at 600 m/s then no longer forces a rebuild every few steps: only
  // its deformation and its approach to the plate use up the skins.
  const std::size_t n = store_.owned();
  constexpr int max_bodies = 8;
  const int nb = body_count_;
  bool rebuild = false;
  if (nb > max_bodies) {
    double max2 = 0.0;
#pragma omp parallel for schedule(static) reduction(max : max2)
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 d = store_.position[i] - store_.reference_position[i];
      max2 = std::max(max2, dot(d, d));
    }
    max2 = comm_.max(max2);
    const double limit = 0.5 * std::min(criteria_.skin, criteria_.contact_skin);
    rebuild = max2 >= limit * limit;
  } else {
    double lo[3 * max_bodies], hi[3 * max_bodies], r2[max_bodies];
    std::fill(lo, lo + 3 * max_bodies, std::numeric_limits<double>::max());
    std::fill(hi, hi + 3 * max_bodies, std::numeric_limits<double>::lowest());
    std::fill(r2, r2 + max_bodies, 0.0);
#pragma omp parallel for schedule(static) reduction(min                    \
                                                    : lo[:3 * max_bodies]) \
    reduction(max                                                          \
              : hi[:3 * max_bodies])
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 d = store_.position[i] - store_.reference_position[i];
      const int b = 3 * store_.body[i];
      for (int a = 0; a < 3; ++a) {
        lo[b + a] = std::min(lo[b + a], d[a]);
        hi[b + a] = std::max(hi[b + a], d[a]);
      }
    }
    comm_.min(std::span<double>(lo, 3 * max_bodies));
    comm_.max(std::span<double>(hi, 3 * max_bodies));
    Vec3 u[max_bodies];
    for (int b = 0; b < nb; ++b) {
      if (lo[3 * b] > hi[3 * b]) continue;  // no particles in this body
      for (int a = 0; a < 3; ++a)
        u[b][a] = mirrored_axis_[a] ? 0.0 : 0.5 * (lo[3 * b + a] + hi[3 * b + a]);
    }
#pragma omp parallel for schedule(static) reduction(max : r2[:max_bodies])
    for (std::size_t i = 0; i < n; ++i) {
      const int b = store_.body[i];
      const Vec3 d = store_.position[i] - store_.reference_position[i] - u[b];
      r2[b] = std::max(r2[b], dot(d, d));
    }
    comm_.max(std::span<double>(r2, max_bodies));
    double spread = 0.0;
    for (int b = 0; b < nb; ++b) spread = std::max(spread, std::sqrt(r2[b]));
    rebuild = 2.0 * spread >= criteria_.skin;
    for (int a = 0; a < nb && !rebuild; ++a)
      for (int b = a + 1; b < nb && !rebuild; ++b)
        rebuild = std::sqrt(r2[a]) + std::sqrt(r2[b]) + norm(u[a] - u[b]) >= criteria_.contact_skin;
  }
  if (rebuild) {
    rebuild_neighbours();
  } else {
    // (The velocity-gradient loop, next, waits for the remote ghosts.)
    backend_->start_ghost_refresh(store_, setup_.planes, domain_.get());
  }
}

void Solver::refresh_state() {
  update_sound_speed_and_stress();
  if (setup_.sph.momentum == MomentumForm::corrected) {
    // The corrected momentum equation needs each particle's M_i^-1 of the
    // current positions, which the velocity-gradient loop finds: run it for
    // them, and put back the gradient and density rate it overwrote (the
    // state's, which a caller may have set by hand).
    const std::vector<Mat3> gradient = store_.velocity_gradient;
    const std::vector<double> density_rate = store_.density_rate;
    store_.gradient_correction.resize(store_.size());
    backend_->start_ghost_refresh(store_, setup_.planes, domain_.get());
    backend_->velocity_gradient(store_, lists_.body, setup_.sph, cut_open_pairs_);
    store_.velocity_gradient = gradient;
    store_.density_rate = density_rate;
  }
  evaluate_forces(PairSource::list);
}

void Solver::update_sound_speed_and_stress() {
  // (With viscosity_speed = largest, wave_axis stays zero: c(n) = c_max.)
  for (std::size_t m = 0; m < groups_.size(); ++m) {
    const GroupUpdate g = group_update(m, 0.0);
    std::visit([&](const auto& strength, const auto& eos) { refresh_group(strength, eos, g); },
               models_[m].strength, models_[m].eos);
  }
}

void Solver::evaluate_forces(PairSource pairs) {
  compute_artificial_stress(store_, setup_.sph);
  if (setup_.sph.viscosity_switch == ViscositySwitch::balsara) {
    // From each particle's velocity gradient of the step (the one a
    // checkpoint keeps), owned and then the ghosts' from their sources.
    compute_viscosity_switch(store_);
    store_.copy_to_ghosts(store_.viscosity_switch, setup_.planes);
    if (domain_) domain_->refresh_values(store_.viscosity_switch);
  }
  if (setup_.sph.momentum == MomentumForm::corrected) {
    // Each particle's M_i^-1 (the gradient loop's), ghosts' from their sources.
    store_.copy_to_ghosts(store_.gradient_correction, setup_.planes);
    if (domain_) domain_->refresh_values(store_.gradient_correction);
  }
  // (The force loop waits for the remote ghosts: nothing reads them before.)
  backend_->start_ghost_refresh(store_, setup_.planes, domain_.get());
  const bool cut = cut_open_pairs_;
  // The SPH pair forces, and the pairs an opened interface cuts (row order).
  backend_->forces(store_, lists_.body, setup_.sph, cut, cut_pairs_, pairs);
  contact_ = compute_contact_forces(store_, lists_.contact, setup_.contact, plane_wave_modulus_);
  if (cut) {
    // Compression across the opened interfaces (docs/laminate.md). A remote
    // ghost's rest share is its owner's, which the owner's side of the pair
    // shrank alike: the tags are exchanged before the forces.
    const bool shrunk = shrink_interface_rest_shares(store_, cut_pairs_, setup_.contact);
    if (domain_ && comm_.any(shrunk)) domain_->refresh_tags(store_);
    const ContactResult across =
        interface_contact_forces(store_, cut_pairs_, setup_.contact, through_thickness_modulus_);
    contact_.energy += across.energy;
    contact_.active_pairs += across.active_pairs;
  }
  if (setup_.wall.present) add_wall_forces();
  const std::size_t n = store_.owned();
  const bool strain_rate = setup_.sph.energy == EnergyForm::strain_rate;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    if (strain_rate) store_.energy_rate[i] += store_.strain_power[i];
    if (store_.held[i]) store_.acceleration[i] = Vec3{};
  }
}

void Solver::add_wall_forces() {
  // Serial, in index order: the sums are the same whatever the thread count,
  // and only the particles within d0/2 of the plane do any work.
  ParticleStore& s = store_;
  const double ratio = setup_.contact.distance_ratio;
  const double zw = setup_.wall.z;
  for (std::size_t i = 0; i < s.owned(); ++i) {
    const double d0 = ratio * s.spacing[i];
    const double overlap = 0.5 * d0 - (s.position[i].z - zw);
    if (!(overlap > 0.0)) continue;
    const double modulus = plane_wave_modulus_[static_cast<std::size_t>(s.material[i])];
    const double k = 2.0 * setup_.contact.stiffness * modulus * d0;
    const double f = k * overlap;
    s.acceleration[i].z += f / s.mass[i];
    contact_.energy += 0.5 * k * overlap * overlap;
    if (s.body[i] == 0) contact_.force_on_projectile.z += f;
    ++contact_.active_pairs;
  }
}

GroupUpdate Solver::group_update(std::size_t m, double dt) {
  return {.store = store_,
          .members = groups_[m],
          .material = setup_.materials[m],
          .dt = dt,
          .onset = static_cast<float>(time_ + dt),
          .continuity = setup_.sph.density == DensityForm::continuity,
          .strain_rate = setup_.sph.energy == EnergyForm::strain_rate,
          .directional = setup_.sph.viscosity_speed == ViscositySpeed::directional,
          .chunk_released = &chunk_released_,
          .released = &damage_released_};
}

template <MaterialPass Pass>
void Solver::update_group_at(std::size_t m, double dt) {
  const GroupUpdate g = group_update(m, dt);
  const DegradationModel& degradation = setup_.materials[m].degradation;
  // The one visit per group: the loop inside is compiled for these three types.
  std::visit(
      [&](const auto& strength, const auto& eos, const auto& failure) {
        using S = std::decay_t<decltype(strength)>;
        using E = std::decay_t<decltype(eos)>;
        using F = std::decay_t<decltype(failure)>;
        if constexpr (compatible_models<S, E, F> && (Pass == MaterialPass::whole || F::judges))
          update_group<Pass>(strength, eos, failure, degradation, g);
        else  // make_material and the constructor build none of these
          throw std::logic_error(
              fmt::format("material \"{}\": its strength model, EOS and "
                          "failure criterion cannot run together",
                          setup_.materials[m].spec.name));
      },
      models_[m].strength, models_[m].eos, models_[m].failure);
}

void Solver::update_materials(double dt) {
  if (!average_failure_stress_) {
    for (std::size_t m = 0; m < groups_.size(); ++m) update_group_at<MaterialPass::whole>(m, dt);
    return;
  }
  // FailureStress::kernel_average: a particle's average reads its
  // neighbours' trial stress, so every averaged group takes its trial step
  // first, then the average is summed in one pass over the pairs, then each
  // group is judged and degraded.
  store_.trial_stress.resize(store_.size());
  store_.trial_volume.resize(store_.size());
  for (std::size_t m = 0; m < groups_.size(); ++m) {
    if (averaged_material_[m])
      update_group_at<MaterialPass::trial>(m, dt);
    else
      update_group_at<MaterialPass::whole>(m, dt);
  }
  average_trial_stress();
  for (std::size_t m = 0; m < groups_.size(); ++m)
    if (averaged_material_[m]) update_group_at<MaterialPass::judge>(m, dt);
}

double Solver::stable_time_step() const {
  const std::size_t n = store_.owned();
  double dt = std::numeric_limits<double>::max();
  const double ca = setup_.run.acceleration_cfl;
#pragma omp parallel for schedule(static) reduction(min : dt)
  for (std::size_t i = 0; i < n; ++i) {
    const double h = store_.smoothing[i];
    dt = std::min(dt, h / (store_.sound_speed[i] + norm(store_.velocity[i])));
    if (ca > 0.0) {
      const double a = norm(store_.acceleration[i]);
      if (a > 0.0) dt = std::min(dt, ca / setup_.run.cfl * std::sqrt(h / a));
    }
  }
  return std::min(setup_.run.cfl * comm_.min(dt), contact_dt_);
}

double Solver::step(double max_dt) {
  const double t0 = omp_get_wtime();
  const double dt = std::min(stable_time_step(), max_dt);
  phases_.integration += omp_get_wtime() - t0;
  step_impl(dt);
  return dt;
}

void Solver::step_impl(double dt) {
  ParticleStore& s = store_;
  std::size_t n = s.owned();
  const double half = 0.5 * dt;
  double clock = omp_get_wtime();
  auto lap = [&clock](double& phase) {
    const double now = omp_get_wtime();
    phase += now - clock;
    clock = now;
  };
  // Kick and drift.
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    if (s.held[i])
      s.velocity[i] = Vec3{};
    else
      s.velocity[i] += half * s.acceleration[i];
    store_.half_velocity[i] = s.velocity[i];
    s.position[i] += dt * s.velocity[i];
  }
  lap(phases_.integration);
  maybe_rebuild();
  n = s.owned();  // a distributed rebuild migrates particles between ranks
  lap(phases_.neighbours);

  // Rates at mid-step velocity, state to n+1.
  if (setup_.sph.momentum == MomentumForm::corrected) s.gradient_correction.resize(s.size());
  fallbacks_ = backend_->velocity_gradient(s, lists_.body, setup_.sph, cut_open_pairs_);
  if (domain_) fallbacks_ = comm_.sum(static_cast<std::uint64_t>(fallbacks_));
  lap(phases_.gradient);
  update_materials(dt);
  update_openings();
  update_cracks();
  lap(phases_.material);

  // Forces at n+1, with the velocity predicted to n+1 for viscosity and
  // energy. The first half of the trapezoidal energy update goes in now,
  // while energy_rate still holds de_n (the material update has used e_n).
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    s.internal_energy[i] += half * s.energy_rate[i];
    if (!s.held[i]) s.velocity[i] = store_.half_velocity[i] + half * s.acceleration[i];
  }
  lap(phases_.integration);
  // No particle has moved since the gradient loop (the kick above changes
  // velocities only; the ghosts' refresh mirrors the same positions): the
  // force loop takes the pairs it found.
  evaluate_forces(PairSource::gradient);
  lap(phases_.forces);

  // Second kick and the second half of the energy update.
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    s.internal_energy[i] += half * s.energy_rate[i];
    s.velocity[i] = s.held[i] ? Vec3{} : store_.half_velocity[i] + half * s.acceleration[i];
  }
  time_ += dt;
  ++steps_;
  check_finite();
  lap(phases_.integration);
}

void Solver::check_finite() const {
  const ParticleStore& s = store_;
  const std::size_t n = s.owned();
  std::size_t bad = n;
#pragma omp parallel for schedule(static) reduction(min : bad)
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 &x = s.position[i], &v = s.velocity[i];
    const Sym3& sig = s.stress[i];
    const double sum = x.x + x.y + x.z + v.x + v.y + v.z + sig.xx + sig.yy + sig.zz + sig.yz +
                       sig.xz + sig.xy + s.internal_energy[i];
    if (!std::isfinite(sum) || !(s.density[i] > 0.0)) bad = std::min(bad, i);
  }
  if (domain_) {
    // The first rank with a bad particle tells every rank what it found.
    const auto message = comm_.first_message(
        bad == n ? std::nullopt : std::optional<std::string>(finiteness_message(bad)));
    if (message) throw InstabilityError(*message);
    return;
  }
  if (bad == n) return;
  throw InstabilityError(finiteness_message(bad));
}

std::string Solver::finiteness_message(std::size_t i) const {
  const ParticleStore& s = store_;
  const char* what = !(s.density[i] > 0.0)                  ? "density"
                     : !std::isfinite(norm(s.position[i]))  ? "position"
                     : !std::isfinite(norm(s.velocity[i]))  ? "velocity"
                     : !std::isfinite(s.internal_energy[i]) ? "internal energy"
                                                            : "stress";
  const bool density = !(s.density[i] > 0.0);
  return (fmt::format(
      "particle {} (body {}, material \"{}\") has a {} {} at t = {:.6g} s (step {}); density "
      "{:.6g} kg/m3, pressure {:.6g} Pa",
      s.id[i], s.body[i], setup_.materials[static_cast<std::size_t>(s.material[i])].spec.name,
      density ? "non-positive" : "non-finite", what, time_, steps_, s.density[i], s.pressure[i]));
}

Diagnostics Solver::diagnostics() const {
  const ParticleStore& s = store_;
  const std::size_t n = s.owned();
  double ke = 0.0, ie = 0.0, px = 0.0, py = 0.0, pz = 0.0;
  double pm = 0.0, ppx = 0.0, ppy = 0.0, ppz = 0.0, cx = 0.0, cy = 0.0, cz = 0.0;
#pragma omp parallel for schedule(static) reduction(+ : ke, ie, px, py, pz, pm, ppx, ppy, ppz, cx, cy, cz)
  for (std::size_t i = 0; i < n; ++i) {
    const double m = s.mass[i];
    const Vec3& v = s.velocity[i];
    ke += 0.5 * m * dot(v, v);
    ie += m * s.internal_energy[i];
    px += m * v.x;
    py += m * v.y;
    pz += m * v.z;
    if (s.body[i] == 0) {
      pm += m;
      ppx += m * v.x;
      ppy += m * v.y;
      ppz += m * v.z;
      cx += m * s.position[i].x;
      cy += m * s.position[i].y;
      cz += m * s.position[i].z;
    }
  }
  double contact_energy = contact_.energy, released = damage_released_;
  Vec3 contact_force = contact_.force_on_projectile;
  if (domain_) {
    double sums[] = {ke,
                     ie,
                     px,
                     py,
                     pz,
                     pm,
                     ppx,
                     ppy,
                     ppz,
                     cx,
                     cy,
                     cz,
                     contact_energy,
                     released,
                     contact_force.x,
                     contact_force.y,
                     contact_force.z};
    comm_.sum(sums);
    std::tie(ke, ie, px, py, pz, pm, ppx, ppy, ppz, cx, cy, cz) =
        std::tuple{sums[0], sums[1], sums[2], sums[3], sums[4],  sums[5],
                   sums[6], sums[7], sums[8], sums[9], sums[10], sums[11]};
    contact_energy = sums[12];
    released = sums[13];
    contact_force = {sums[14], sums[15], sums[16]};
  }
  Diagnostics d;
  d.kinetic = ke;
  d.internal = ie;
  d.contact = contact_energy;
  d.momentum = {px, py, pz};
  d.projectile_mass = pm;
  if (pm > 0.0) {
    d.projectile_velocity = {ppx / pm, ppy / pm, ppz / pm};
    d.projectile_position = {cx / pm, cy / pm, cz / pm};
  }
  d.contact_force = contact_force;
  d.damage_released = released;
  return d;
}

}  // namespace lamina

namespace lamina {

ParticleStore Solver::gathered_particles(bool to_root) const {
  if (domain_) return domain_->gather(store_, to_root);
  ParticleStore copy = store_;
  copy.clear_ghosts();
  return copy;
}

}  // namespace lamina
