#include "lamina/solver/solver.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>

#include "lamina/core/error.hpp"
#include "lamina/materials/orthotropic_update.hpp"
#include "lamina/sph/pair_loops.hpp"

namespace lamina {
namespace {

// The particle's wave_axis (particles/store.hpp): the material's fastest axis
// in laminate coordinates (a column of Q), scaled to its excess speed.
Vec3 wave_axis(const Material& mat, const Mat3& q) {
  const int k = mat.fastest_axis;
  const double e = mat.axis_excess_speed;
  return {e * q.m[0][k], e * q.m[1][k], e * q.m[2][k]};
}

}  // namespace

Solver::Solver(SolverSetup setup, ParticleStore store)
    : setup_(std::move(setup)), store_(std::move(store)) {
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
  // The materials whose criteria are judged on the kernel average
  // (FailureStress::kernel_average): those that judge criteria at all.
  averaged_material_.assign(setup_.materials.size(), 0);
  if (setup_.damage.enabled && setup_.damage.failure_stress == FailureStress::kernel_average) {
    for (std::size_t m = 0; m < setup_.materials.size(); ++m) {
      const auto* solid = std::get_if<OrthotropicSolid>(&setup_.materials[m].model);
      if (solid && solid->role != DamageRole::none) averaged_material_[m] = 1;
    }
  }
  average_failure_stress_ = std::find(averaged_material_.begin(), averaged_material_.end(), 1) !=
                            averaged_material_.end();
  if (average_failure_stress_) trial_old_density_.resize(n);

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
  half_velocity_.resize(n);
  if (setup_.sph.energy == EnergyForm::strain_rate) strain_power_.assign(n, 0.0);
  if (setup_.damage.delamination_opens) build_opening_columns();
  contact_dt_ = contact_time_step();
  update_openings();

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

void Solver::update_openings() {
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
  total += b(reference_position_) + b(half_velocity_) + b(strain_power_);
  total += b(trial_stress_) + b(trial_volume_) + b(trial_old_density_) + b(judged_stress_) +
           b(judged_weight_);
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
  if (bodies.size() < 2 && opening_interlayer_.empty()) return std::numeric_limits<double>::max();
  for (double m : plane_wave_modulus_) mod = std::max(mod, m);
  const double k = setup_.contact.stiffness * mod * setup_.contact.distance_ratio * dpmax;
  return 0.5 * 2.0 / std::sqrt(2.0 * k / mmin);
}

void Solver::rebuild_neighbours() {
  backend_->build_neighbours(store_, setup_.planes, ghost_range_, criteria_, lists_);
  reference_position_.assign(store_.position.begin(),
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
      const Vec3 d = store_.position[i] - reference_position_[i];
      max2 = std::max(max2, dot(d, d));
    }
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
      const Vec3 d = store_.position[i] - reference_position_[i];
      const int b = 3 * store_.body[i];
      for (int a = 0; a < 3; ++a) {
        lo[b + a] = std::min(lo[b + a], d[a]);
        hi[b + a] = std::max(hi[b + a], d[a]);
      }
    }
    Vec3 u[max_bodies];
    for (int b = 0; b < nb; ++b) {
      if (lo[3 * b] > hi[3 * b]) continue;  // no particles in this body
      for (int a = 0; a < 3; ++a)
        u[b][a] = mirrored_axis_[a] ? 0.0 : 0.5 * (lo[3 * b + a] + hi[3 * b + a]);
    }
#pragma omp parallel for schedule(static) reduction(max : r2[:max_bodies])
    for (std::size_t i = 0; i < n; ++i) {
      const int b = store_.body[i];
      const Vec3 d = store_.position[i] - reference_position_[i] - u[b];
      r2[b] = std::max(r2[b], dot(d, d));
    }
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
    backend_->refresh_ghosts(store_, setup_.planes);
  }
}

void Solver::refresh_state() {
  update_sound_speed_and_stress();
  evaluate_forces();
}

void Solver::update_sound_speed_and_stress() {
  // (With viscosity_speed = largest, wave_axis stays zero: c(n) = c_max.)
  const bool directional = setup_.sph.viscosity_speed == ViscositySpeed::directional;
  for (std::size_t m = 0; m < groups_.size(); ++m) {
    const Material& mat = setup_.materials[m];
    const auto& members = groups_[m];
    if (const auto* iso = std::get_if<IsotropicSolid>(&mat.model)) {
      std::visit(
          [&](const auto& eos) {
            const double shear_term = 4.0 / 3.0 * iso->strength.shear_modulus;
#pragma omp parallel for schedule(static)
            for (std::size_t k = 0; k < members.size(); ++k) {
              const std::size_t i = members[k];
              const double rho = store_.density[i], e = store_.internal_energy[i];
              const double p = eos.pressure(rho, e);
              store_.pressure[i] = p;
              Sym3 sig = store_.material_stress[i];
              sig.xx -= p;
              sig.yy -= p;
              sig.zz -= p;
              store_.stress[i] = sig;
              store_.sound_speed[i] = std::sqrt(eos.sound_speed_squared(rho, e) + shear_term / rho);
            }
          },
          iso->eos);
    } else {
#pragma omp parallel for schedule(static)
      for (std::size_t k = 0; k < members.size(); ++k) {
        const std::size_t i = members[k];
        const Sym3 sig = rotate(store_.material_axes[i], store_.material_stress[i]);
        store_.stress[i] = sig;
        store_.pressure[i] = -trace(sig) / 3.0;
        store_.sound_speed[i] = mat.wave_speed;
        if (directional) store_.wave_axis[i] = wave_axis(mat, store_.material_axes[i]);
      }
    }
  }
}

void Solver::evaluate_forces() {
  compute_artificial_stress(store_, setup_.sph);
  backend_->refresh_ghosts(store_, setup_.planes);
  const bool cut = cut_open_pairs_;
  // The SPH pair forces, and the pairs an opened interface cuts (row order).
  backend_->forces(store_, lists_.body, setup_.sph, cut, cut_pairs_);
  contact_ = compute_contact_forces(store_, lists_.contact, setup_.contact, plane_wave_modulus_);
  if (cut) {
    // Compression across the opened interfaces (docs/laminate.md).
    const ContactResult across =
        compute_interface_contact(store_, cut_pairs_, setup_.contact, through_thickness_modulus_);
    contact_.energy += across.energy;
    contact_.active_pairs += across.active_pairs;
  }
  const std::size_t n = store_.owned();
  const bool strain_rate = setup_.sph.energy == EnergyForm::strain_rate;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    if (strain_rate) store_.energy_rate[i] += strain_power_[i];
    if (store_.held[i]) store_.acceleration[i] = Vec3{};
  }
}

namespace {

// drho/dt = -rho tr(L), integrated with the trapezoidal rule, or the continuity sum.
double next_density(const ParticleStore& s, std::size_t i, double dt, bool continuity) {
  if (continuity) return s.density[i] + dt * s.density_rate[i];
  const double half = 0.5 * dt * trace(s.velocity_gradient[i]);
  return s.density[i] * (1.0 - half) / (1.0 + half);
}

}  // namespace

void Solver::update_materials(double dt) {
  if (!average_failure_stress_) {
    for (std::size_t m = 0; m < groups_.size(); ++m) {
      const Material& mat = setup_.materials[m];
      if (const auto* iso = std::get_if<IsotropicSolid>(&mat.model))
        update_isotropic(*iso, groups_[m], dt);
      else
        update_orthotropic<MaterialPass::whole>(std::get<OrthotropicSolid>(mat.model), mat,
                                                groups_[m], dt);
    }
    return;
  }
  // FailureStress::kernel_average: a particle's average reads its
  // neighbours' trial stress, so every averaged group takes its trial step
  // first, then the average is summed in one pass over the pairs, then each
  // group is judged and degraded.
  trial_stress_.resize(store_.size());
  trial_volume_.resize(store_.size());
  for (std::size_t m = 0; m < groups_.size(); ++m) {
    const Material& mat = setup_.materials[m];
    if (const auto* iso = std::get_if<IsotropicSolid>(&mat.model))
      update_isotropic(*iso, groups_[m], dt);
    else if (averaged_material_[m])
      update_orthotropic<MaterialPass::trial>(std::get<OrthotropicSolid>(mat.model), mat,
                                              groups_[m], dt);
    else
      update_orthotropic<MaterialPass::whole>(std::get<OrthotropicSolid>(mat.model), mat,
                                              groups_[m], dt);
  }
  average_trial_stress();
  for (std::size_t m = 0; m < groups_.size(); ++m)
    if (averaged_material_[m])
      update_orthotropic<MaterialPass::judge>(std::get<OrthotropicSolid>(setup_.materials[m].model),
                                              setup_.materials[m], groups_[m], dt);
}

void Solver::update_isotropic(const IsotropicSolid& solid,
                              const std::vector<std::uint32_t>& members, double dt) {
  const bool continuity = setup_.sph.density == DensityForm::continuity;
  const bool strain_rate = setup_.sph.energy == EnergyForm::strain_rate;
  std::visit(
      [&](const auto& eos) {
        const double shear_term = 4.0 / 3.0 * solid.strength.shear_modulus;
    // (A static share: with dynamic chunks this light update and the
    // loops after it took longer on iso-plate; docs/performance.md.)
#pragma omp parallel for schedule(static)
        for (std::size_t k = 0; k < members.size(); ++k) {
          const std::size_t i = members[k];
          const Mat3& l = store_.velocity_gradient[i];
          const double rho_old = store_.density[i];
          const double rho = next_density(store_, i, dt, continuity);
          const Sym3 s_old = store_.material_stress[i];
          const Sym3 s_new = solid.strength.update(s_old, l, dt);
          // Pressure at n+1 with the internal energy predicted from de_n.
          const double e_pred = store_.internal_energy[i] + dt * store_.energy_rate[i];
          const double p_old = store_.pressure[i];
          const double p = eos.pressure(rho, e_pred);
          Sym3 sig = s_new;
          sig.xx -= p;
          sig.yy -= p;
          sig.zz -= p;
          if (strain_rate) {
            // sigma : D / rho at mid-step (docs/physics.md 3, strain_rate form).
            Sym3 mid = 0.5 * (s_old + s_new);
            const double pm = 0.5 * (p_old + p);
            mid.xx -= pm;
            mid.yy -= pm;
            mid.zz -= pm;
            strain_power_[i] = contract(mid, symmetric_part(l)) / (0.5 * (rho_old + rho));
          }
          store_.density[i] = rho;
          store_.material_stress[i] = s_new;
          store_.pressure[i] = p;
          store_.stress[i] = sig;
          store_.sound_speed[i] =
              std::sqrt(eos.sound_speed_squared(rho, e_pred) + shear_term / rho);
        }
      },
      solid.eos);
}

template <Solver::MaterialPass Pass>
void Solver::update_orthotropic(const OrthotropicSolid& solid, const Material& mat,
                                const std::vector<std::uint32_t>& members, double dt) {
  constexpr bool trial = Pass == MaterialPass::trial, judge = Pass == MaterialPass::judge;
  const bool continuity = setup_.sph.density == DensityForm::continuity;
  const bool strain_rate = setup_.sph.energy == EnergyForm::strain_rate;
  const bool damage = setup_.damage.enabled && solid.role != DamageRole::none;
  const bool directional = setup_.sph.viscosity_speed == ViscositySpeed::directional;
  const bool nonlinear = setup_.damage.nonlinear_shear && solid.role == DamageRole::ply;
  const float onset = static_cast<float>(time_ + dt);
  const double g12 = solid.intact.g12;
  const double rho0 = mat.spec.density;
  const double initial_tangent = nonlinear_shear_tangent(0.0);
  // Chunks taken as threads come free: a vCPU the host holds back for a
  // while does not hold the other threads (docs/performance.md). The energy
  // the chunks release is summed in chunk order, so that it does not depend
  // on which thread took which.
  const std::size_t chunks = (members.size() + material_chunk - 1) / material_chunk;
  chunk_released_.assign(chunks, 0.0);
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t q = 0; q < chunks; ++q) {
    double released = 0.0;
    for (std::size_t k = q * material_chunk; k < std::min(members.size(), (q + 1) * material_chunk);
         ++k) {
      const std::size_t i = members[k];
      const Mat3& l = store_.velocity_gradient[i];
      std::uint8_t flags = store_.damage[i];
      double rho_old, rho;
      Mat3 q_new;
      Sym3 s_new;
      if constexpr (judge) {
        // The trial pass took density, axes and stress to n+1.
        rho_old = trial_old_density_[i];
        rho = store_.density[i];
        q_new = store_.material_axes[i];
        s_new = store_.material_stress[i];
      } else {
        rho_old = store_.density[i];
        // A particle with no stiffness left (a delaminated interlayer, Table 4:
        // E x 0) holds no stress and has no use for its density, while its
        // velocity gradient, from the few neighbours debris keeps, is no
        // measure of a volume change: its density stays (a floating interlayer
        // particle went to a negative density in the coarse 885 m/s case).
        rho = solid.stiffless[flags] ? rho_old : next_density(store_, i, dt, continuity);
        // A ply particle whose fibres have broken (and every fully failed
        // one) separates when its neighbourhood recedes: the crack between
        // the fragments is void and the material does not dilate. Its density
        // may rise (compression is carried) but falls no lower than rho0, or
        // than where it stood at failure: without this, top-ply debris at
        // 1200 m/s went to 27-160 kg/m3 and its sigma / rho^2 in the momentum
        // equation to 2,000 times the intact value (docs/numerics.md, "Debris").
        if (solid.density_floor[flags]) rho = std::max(rho, std::min(rho_old, rho0));
        const Stiffness& c = solid.stiffness[flags];
        const OrthotropicStep step =
            orthotropic_step(c, store_.material_axes[i], store_.material_stress[i], l, dt);
        q_new = step.axes;
        const Sym3& d = step.strain_rate;
        s_new = step.stress;
        if (nonlinear) {
          // Yashiro et al., Appendix (Eq. 7): the in-plane shears 12 and 31 follow
          // the tangent of Eq. 7 while |gamma| exceeds its largest value so far,
          // and its initial stiffness below that; the tangent replaces G12 in
          // proportion, so a matrix degradation still applies.
          auto& g = store_.shear_strain[i];
          const double ratio = c[5][5] / g12;
          for (int comp = 0; comp < 2; ++comp) {
            const double rate = 2.0 * (comp == 0 ? d.xy : d.xz);  // engineering shear rate
            g[comp] += dt * rate;
            const bool loading = std::abs(g[comp]) >= g[2 + comp];
            if (loading) g[2 + comp] = std::abs(g[comp]);
            const double tangent = loading ? nonlinear_shear_tangent(g[comp]) : initial_tangent;
            (comp == 0 ? s_new.xy : s_new.xz) +=
                dt * (ratio * tangent - c[comp == 0 ? 5 : 4][comp == 0 ? 5 : 4]) * rate;
          }
        }
        if constexpr (trial) {
          // The neighbours average what a fully failed particle carries.
          if (solid.compression_only[flags])
            released += keep_compression_only(s_new, solid.intact, flags, solid.degradation) *
                        store_.mass[i] / rho;
          // Kept for the average (global frame: the neighbours' axes differ);
          // the judging pass goes on from the stored state.
          trial_old_density_[i] = rho_old;
          store_.density[i] = rho;
          store_.material_axes[i] = q_new;
          store_.material_stress[i] = s_new;
          trial_stress_[i] = rotate(q_new, s_new);
          trial_volume_[i] = store_.mass[i] / rho;
          continue;
        }
      }
      if (damage) {
        float* share = store_.shear_share[i].data();
        DamageUpdate u;
        if constexpr (judge) {
          // The criteria on the average in i's material frame; Table 4 on i's own stress.
          const Sym3 judged = rotate_back(q_new, judged_stress_[i]);
          const std::uint8_t newly =
              solid.role == DamageRole::ply
                  ? judge_ply(judged, flags, solid.ply_strengths, share)
                  : judge_interlayer(judged, flags, solid.delamination, share);
          u = apply_damage(s_new, flags, newly, solid.intact, solid.degradation);
        } else {
          u = solid.role == DamageRole::ply
                  ? evaluate_ply(s_new, flags, solid.ply_strengths, solid.intact, solid.degradation,
                                 share)
                  : evaluate_interlayer(s_new, flags, solid.delamination, solid.intact,
                                        solid.degradation, share);
        }
        if (u.newly_reached) {
          for (int mode = 0; mode < damage_mode_count; ++mode)
            if (u.newly_reached & damage_mode_flag(mode)) store_.damage_time[i][mode] = onset;
          // A fully delaminated layer (factor 0) has no stiffness left and so
          // cannot hold the in-plane stresses Table 4 leaves either.
          if ((u.newly_reached & DamageMode::delamination) &&
              solid.degradation.delamination_e == 0.0)
            s_new = Sym3{};
          released += u.released_energy_density * store_.mass[i] / rho;
          store_.damage[i] = flags;
        }
      }
      // Fibre and matrix both broken: compression only, every step (the
      // residual moduli of Table 4 would otherwise pull debris apart at GPa).
      if (solid.compression_only[flags])
        released += keep_compression_only(s_new, solid.intact, flags, solid.degradation) *
                    store_.mass[i] / rho;
      const Sym3 sig = rotate(q_new, s_new);
      if (strain_rate) {
        const Sym3 mid = 0.5 * (store_.stress[i] + sig);
        strain_power_[i] = contract(mid, symmetric_part(l)) / (0.5 * (rho_old + rho));
      }
      store_.density[i] = rho;
      store_.material_axes[i] = q_new;
      store_.material_stress[i] = s_new;
      store_.stress[i] = sig;
      store_.pressure[i] = -trace(sig) / 3.0;
      store_.sound_speed[i] = mat.wave_speed;
      if (directional) store_.wave_axis[i] = wave_axis(mat, q_new);
    }
    chunk_released_[q] = released;
  }
  for (const double r : chunk_released_) damage_released_ += r;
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
  return std::min(setup_.run.cfl * dt, contact_dt_);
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
  const std::size_t n = s.owned();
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
    half_velocity_[i] = s.velocity[i];
    s.position[i] += dt * s.velocity[i];
  }
  lap(phases_.integration);
  maybe_rebuild();
  lap(phases_.neighbours);

  // Rates at mid-step velocity, state to n+1.
  fallbacks_ = backend_->velocity_gradient(s, lists_.body, setup_.sph, cut_open_pairs_);
  lap(phases_.gradient);
  update_materials(dt);
  update_openings();
  lap(phases_.material);

  // Forces at n+1, with the velocity predicted to n+1 for viscosity and
  // energy. The first half of the trapezoidal energy update goes in now,
  // while energy_rate still holds de_n (the material update has used e_n).
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    s.internal_energy[i] += half * s.energy_rate[i];
    if (!s.held[i]) s.velocity[i] = half_velocity_[i] + half * s.acceleration[i];
  }
  lap(phases_.integration);
  evaluate_forces();
  lap(phases_.forces);

  // Second kick and the second half of the energy update.
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    s.internal_energy[i] += half * s.energy_rate[i];
    s.velocity[i] = s.held[i] ? Vec3{} : half_velocity_[i] + half * s.acceleration[i];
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
  if (bad == n) return;
  const std::size_t i = bad;
  const char* what = !(s.density[i] > 0.0)                  ? "density"
                     : !std::isfinite(norm(s.position[i]))  ? "position"
                     : !std::isfinite(norm(s.velocity[i]))  ? "velocity"
                     : !std::isfinite(s.internal_energy[i]) ? "internal energy"
                                                            : "stress";
  const bool density = !(s.density[i] > 0.0);
  throw InstabilityError(fmt::format(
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
  Diagnostics d;
  d.kinetic = ke;
  d.internal = ie;
  d.contact = contact_.energy;
  d.momentum = {px, py, pz};
  d.projectile_mass = pm;
  if (pm > 0.0) {
    d.projectile_velocity = {ppx / pm, ppy / pm, ppz / pm};
    d.projectile_position = {cx / pm, cy / pm, cz / pm};
  }
  d.contact_force = contact_.force_on_projectile;
  d.damage_released = damage_released_;
  return d;
}

}  // namespace lamina
