#include "lamina/sph/operators.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "lamina/sph/kernel.hpp"

namespace lamina {
namespace {

void require_full(const NeighbourList& body, const char* op) {
  if (body.half)
    throw std::logic_error(std::string(op) + ": the reference operators need a full list");
}

// The pairs of row i that a reference operator sums over: each listed j
// within the support of h = (h_i + h_j) / 2 and not at i's position, less
// the pairs an opened interface cuts (laminate_pair_cut) when
// cut_open_pairs; fn(j, dx, r, h) with dx = x_i - x_j and r = |dx|.
template <class Kernel, class Fn>
void for_each_pair_in_support(const ParticleStore& s, const NeighbourList& body, std::size_t i,
                              bool cut_open_pairs, Fn&& fn) {
  const Vec3 xi = s.position[i];
  const double hi = s.smoothing[i];
  for (std::uint32_t p = body.offset[i]; p < body.offset[i + 1]; ++p) {
    const std::uint32_t j = body.index[p];
    const Vec3 dx = xi - s.position[j];
    const double r = norm(dx);
    const double h = pair_terms::mean(hi, s.smoothing[j]);
    if (r >= Kernel::support * h || r == 0.0) continue;
    if (cut_open_pairs && pair_cut(s, i, j)) continue;
    fn(j, dx, r, h);
  }
}

}  // namespace

template <class Kernel>
std::size_t compute_velocity_gradient(ParticleStore& s, const NeighbourList& body,
                                      const SphSettings& settings, bool cut_open_pairs) {
  require_full(body, "compute_velocity_gradient");
  const std::size_t n = s.owned();
  std::size_t fallbacks = 0;
#pragma omp parallel for schedule(static) reduction(+ : fallbacks)
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 vi = s.velocity[i];
    Mat3 g, m;
    double div_sum = 0.0;
    for_each_pair_in_support<Kernel>(s, body, i, cut_open_pairs,
                                     [&](std::uint32_t j, const Vec3& dx, double r, double h) {
                                       const double dw = Kernel::derivative(r, h);
                                       const Vec3 grad = (dw / r) * dx;  // grad_i W_ij
                                       const double vj = s.mass[j] / s.density[j];
                                       const Vec3 dv = s.velocity[j] - vi;
                                       g += outer(vj * dv, grad);
                                       m += outer(-vj * dx, grad);
                                       div_sum += s.mass[j] * dot(-1.0 * dv, grad);
                                     });
    fallbacks += finish_velocity_gradient(s, i, g, m, div_sum, settings);
  }
  return fallbacks;
}

void compute_artificial_stress(ParticleStore& s, const SphSettings& settings) {
  const std::size_t n = s.owned();
  if (!settings.artificial_stress || settings.artificial_stress_epsilon == 0.0) {
    std::fill(s.artificial_stress.begin(), s.artificial_stress.begin() + static_cast<long>(n),
              Sym3{});
    return;
  }
  const double eps = settings.artificial_stress_epsilon;
  // R = -eps sigma+ / rho^2 (Monaghan 2000; Gray, Monaghan & Swift 2001;
  // docs/physics.md 3), as SIMD lanes over chunks of particles, then again by
  // positive_part for the rare particle whose positive part the branch-free
  // form could not determine.
  constexpr std::size_t chunk = 64;
  const Sym3* sig = s.stress.data();
  const double* rho = s.density.data();
  Sym3* r = s.artificial_stress.data();
  // Chunks taken as threads come free, eight at a time (as in the
  // orthotropic material update: solver.cpp).
#pragma omp parallel for schedule(dynamic, 8)
  for (std::size_t c0 = 0; c0 < n; c0 += chunk) {
    const std::size_t m = std::min(n - c0, chunk);
    // The chunk's tensors as six arrays (a Sym3 is six doubles, a stride the
    // vectoriser cannot load as lanes), the answers likewise.
    double in[6][chunk], out[6][chunk];
    bool determined[chunk];
    for (std::size_t k = 0; k < m; ++k) {
      const Sym3& t = sig[c0 + k];
      in[0][k] = t.xx, in[1][k] = t.yy, in[2][k] = t.zz, in[3][k] = t.yz, in[4][k] = t.xz,
      in[5][k] = t.xy;
    }
    for (std::size_t k = 0; k < m; ++k) {
      const Sym3 p = positive_part_lanes(
          {in[0][k], in[1][k], in[2][k], in[3][k], in[4][k], in[5][k]}, determined[k]);
      out[0][k] = p.xx, out[1][k] = p.yy, out[2][k] = p.zz, out[3][k] = p.yz, out[4][k] = p.xz,
      out[5][k] = p.xy;
    }
    for (std::size_t k = 0; k < m; ++k) {
      const std::size_t i = c0 + k;
      const Sym3 p = determined[k]
                         ? Sym3{out[0][k], out[1][k], out[2][k], out[3][k], out[4][k], out[5][k]}
                         : positive_part(sig[i]);
      r[i] = (-eps / (rho[i] * rho[i])) * p;
    }
  }
}

template <class Kernel>
void compute_artificial_stress_mean(const ParticleStore& s, const NeighbourList& body,
                                    const SphSettings& settings, bool cut_open_pairs,
                                    std::vector<double>& mean) {
  require_full(body, "compute_artificial_stress_mean");
  const std::size_t n = s.owned(), total = s.size();
  mean.assign(total, 0.0);
  const double exponent = settings.artificial_stress_exponent;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const double dpi = s.spacing[i];
    double weighted = 0.0, plain = 0.0;
    for_each_pair_in_support<Kernel>(
        s, body, i, cut_open_pairs, [&](std::uint32_t j, const Vec3&, double r, double h) {
          const double dp = pair_terms::mean(dpi, s.spacing[j]);
          const double w = Kernel::value(r, h) / Kernel::value(dp, h);
          const double f = pair_terms::artificial_stress_power(w, exponent, exponent == 4.0);
          // V_j (x_j - x_i) . (-grad_i W_ij) = -V_j r W'(r) >= 0
          const double term = -(s.mass[j] / s.density[j]) * r * Kernel::derivative(r, h);
          weighted += f * term;
          plain += term;
        });
    mean[i] = plain > 0.0 ? weighted / plain : 0.0;
  }
#pragma omp parallel for schedule(static)
  for (std::size_t g = n; g < total; ++g) mean[g] = mean[s.ghost_link[g - n].source];
}

void compute_viscosity_switch(ParticleStore& s) {
  const std::size_t n = s.owned();
  s.viscosity_switch.resize(s.size());
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i)
    s.viscosity_switch[i] =
        balsara_factor(s.velocity_gradient[i], s.sound_speed[i], s.smoothing[i]);
}

template <class Kernel>
void compute_forces(ParticleStore& s, const NeighbourList& body, const SphSettings& settings,
                    bool cut_open_pairs, const std::vector<double>* means) {
  require_full(body, "compute_forces");
  const std::size_t n = s.owned();
  const double alpha = settings.viscosity_alpha, beta = settings.viscosity_beta;
  const bool use_r = settings.artificial_stress && settings.artificial_stress_epsilon != 0.0;
  const double exponent = settings.artificial_stress_exponent;
  const bool fourth_power = exponent == 4.0;  // the default n = 4: no pow() per pair
  const EnergyForm energy = settings.energy;
  const double* viscosity_switch =
      settings.viscosity_switch == ViscositySwitch::balsara ? s.viscosity_switch.data() : nullptr;
  if (viscosity_switch && s.viscosity_switch.size() < s.size())
    throw std::logic_error("compute_forces: the Balsara switch is not computed for every particle");
  // The mean-free pair term (R_i + R_j)(f^n - <f^n>) as Monaghan's plus
  // -(<f^n>_i R_i + <f^n>_j R_j): a shift of each particle's sigma / rho^2.
  std::vector<double> summed;
  const bool mean_free = artificial_stress_mean_free(settings);
  if (mean_free && !means)
    compute_artificial_stress_mean<Kernel>(s, body, settings, cut_open_pairs, summed);
  const std::vector<double>& mean = means ? *means : summed;
  // The corrected momentum equation (sph.momentum = corrected): each
  // particle's stress as P = sigma M^-T / rho (pair_terms::corrected_stress),
  // out of the symmetric bracket, which keeps the artificial terms.
  const bool corrected = settings.momentum == MomentumForm::corrected;
  if (corrected && s.gradient_correction.size() < s.size())
    throw std::logic_error(
        "compute_forces: the gradient correction is not there for every particle");
  auto stress_over_rho2 = [&](std::size_t k) {
    const double rho = s.density[k];
    Sym3 a = corrected ? Sym3{} : (1.0 / (rho * rho)) * s.stress[k];
    if (mean_free) a += (-mean[k]) * s.artificial_stress[k];
    return a;
  };
  auto corrected_stress = [&](std::size_t k) {
    return corrected ? pair_terms::corrected_stress(s.stress[k], s.gradient_correction[k],
                                                    1.0 / s.density[k])
                     : Mat3{};
  };
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 vi = s.velocity[i];
    const double rhoi = s.density[i], ci = s.sound_speed[i];
    const double dpi = s.spacing[i];
    const Sym3 ai = stress_over_rho2(i);
    const Mat3 pi = corrected_stress(i);
    const Sym3 ri = s.artificial_stress[i];
    Vec3 acc;
    double de = 0.0;
    for_each_pair_in_support<Kernel>(
        s, body, i, cut_open_pairs, [&](std::uint32_t j, const Vec3& dx, double r, double h) {
          const double r2 = dot(dx, dx);
          const Vec3 grad = (Kernel::derivative(r, h) / r) * dx;
          const double rhoj = s.density[j];
          // The pair terms of sph/pair_terms.hpp (docs/physics.md 3), in the
          // order the optimised force loop takes them, less its mass weights.
          Sym3 a = pair_terms::stress_bracket(ai, stress_over_rho2(j));
          // i's own part of the bracket (the own_stress energy form).
          Sym3 own = ai;
          if (use_r) {
            // f_ij = W(r)/W(dp), to the power n (Monaghan 2000; Gray, Monaghan &
            // Swift 2001; docs/physics.md 3).
            const double dp = pair_terms::mean(dpi, s.spacing[j]);
            const double w = Kernel::value(r, h) / Kernel::value(dp, h);
            const double f = pair_terms::artificial_stress_power(w, exponent, fourth_power);
            pair_terms::add_artificial_stress(a, f, ri, s.artificial_stress[j]);
            pair_terms::add_own_artificial_stress(own, f, ri);
          }
          const Vec3 dv = vi - s.velocity[j];
          const double vx = pair_terms::dot(dv, dx);
          double visc = 0.0;
          if (vx < 0.0) {
            // Monaghan & Gingold 1983 artificial viscosity (docs/physics.md 3),
            // mu_ij in the reference's own form (pair_terms.hpp).
            const double mu = h * vx / pair_terms::viscosity_softened_r2(r2, h);
            // c_ij: each particle's longitudinal speed along the pair (docs/numerics.md).
            const double inv_r2 = 1.0 / r2;
            const double cij = pair_terms::mean(
                directional_wave_speed(ci, s.wave_axis[i], dx, inv_r2),
                directional_wave_speed(s.sound_speed[j], s.wave_axis[j], dx, inv_r2));
            visc =
                pair_terms::monaghan_viscosity(mu, cij, alpha, beta, pair_terms::mean(rhoi, rhoj));
            if (viscosity_switch)
              visc *= pair_terms::mean(viscosity_switch[i], viscosity_switch[j]);
            pair_terms::subtract_viscosity(a, visc);
          }
          const double mj = s.mass[j];
          Vec3 t = pair_terms::bracket_times_gradient(a, grad);
          if (corrected) {
            // The artificial terms' work shared as the pair form shares it;
            // the stresses' is each particle's own sigma : D / rho (the
            // strain_rate form, added by the solver).
            de -= 0.5 * mj * pair_terms::pair_power(dv, t);
            t += pair_terms::corrected_stress_times_gradient(pi, corrected_stress(j), grad,
                                                             1.0 / rhoi, 1.0 / rhoj);
            acc += mj * t;
            return;
          }
          acc += mj * t;
          if (energy == EnergyForm::pair) {
            de -= 0.5 * mj * pair_terms::pair_power(dv, t);
          } else if (energy == EnergyForm::own_stress) {
            de += mj * pair_terms::own_stress_power(dv, own, grad, visc);
          } else {
            de += 0.5 * mj * visc * pair_terms::pair_power(dv, grad);
          }
        });
    s.acceleration[i] = acc;
    s.energy_rate[i] = de;
  }
}

ContactResult compute_contact_forces(ParticleStore& s, const NeighbourList& contact,
                                     const ContactSettings& settings,
                                     const std::vector<double>& plane_wave_modulus) {
  const std::size_t n = s.owned();
  double energy = 0.0, fx = 0.0, fy = 0.0, fz = 0.0;
  std::size_t active = 0;
  const double ratio = settings.distance_ratio, stiffness = settings.stiffness;
  const double damping = settings.damping;
#pragma omp parallel for schedule(static) reduction(+ : energy, fx, fy, fz, active)
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t begin = contact.offset[i], end = contact.offset[i + 1];
    if (begin == end) continue;
    const Vec3 xi = s.position[i], vi = s.velocity[i];
    const double mi = s.mass[i];
    const double modulus_i = plane_wave_modulus[static_cast<std::size_t>(s.material[i])];
    Vec3 force;
    double heat = 0.0;
    for (std::uint32_t p = begin; p < end; ++p) {
      const std::uint32_t j = contact.index[p];
      const Vec3 dx = xi - s.position[j];
      const double r = norm(dx);
      const double d0 = ratio * 0.5 * (s.spacing[i] + s.spacing[j]);
      if (r >= d0 || r == 0.0) continue;
      const double modulus =
          std::max(modulus_i, plane_wave_modulus[static_cast<std::size_t>(s.material[j])]);
      const double k = stiffness * modulus * d0;
      const double overlap = d0 - r;
      const Vec3 normal = (1.0 / r) * dx;                 // from j towards i
      const double vn = dot(vi - s.velocity[j], normal);  // < 0: approaching
      const double mj = s.mass[j];
      const double c = damping * 2.0 * std::sqrt(k * mi * mj / (mi + mj));
      // Spring plus dashpot, clipped so that the pair never pulls.
      const double f = std::max(k * overlap - c * vn, 0.0);
      force += f * normal;
      // The dashpot's power -(f - k overlap) vn >= 0 is heat; half to each particle.
      heat += -0.5 * (f - k * overlap) * vn;
      // Each pair appears in both rows: count half its spring energy per row.
      energy += 0.25 * k * overlap * overlap;
      ++active;
    }
    s.acceleration[i] += (1.0 / mi) * force;
    s.energy_rate[i] += heat / mi;
    if (s.body[i] == 0) {
      fx += force.x;
      fy += force.y;
      fz += force.z;
    }
  }
  return {energy, {fx, fy, fz}, active / 2};
}

template <class Kernel>
void collect_cut_pairs(const ParticleStore& s, const NeighbourList& body,
                       std::vector<std::uint32_t>& out) {
  out.clear();
  const std::size_t n = s.owned();
  for (std::size_t i = 0; i < n; ++i) {
    // Each pair once (a half list has only these), and only the cut ones.
    auto keep_cut = [&](std::uint32_t j, const Vec3&, double, double) {
      if (j <= i || !pair_cut(s, i, j)) return;
      out.push_back(static_cast<std::uint32_t>(i));
      out.push_back(j);
    };
    for_each_pair_in_support<Kernel>(s, body, i, false, keep_cut);
  }
}

bool shrink_interface_rest_shares(ParticleStore& s, const std::vector<std::uint32_t>& pairs,
                                  const ContactSettings& settings) {
  const std::size_t n = s.owned();
  const double ratio = settings.distance_ratio;
  // A ghost's rest share is its source's: a pair (i, ghost of k) and its
  // mirror image (k, ghost of i) must see the same d0, or the two push i and
  // k differently and the momentum normal to the interface drifts.
  // (A remote ghost is its own owner here: its rank shrinks the original.)
  auto owner = [&](std::size_t p) -> std::size_t {
    if (p < n) return p;
    const std::uint32_t source = s.ghost_link[p - n].source;
    return source == remote_source ? p : source;
  };
  // First the pairs' first step as cut pairs, closer than d0: both
  // particles' rest share shrinks to r / d0 (it never grows), so that the
  // spring starts unloaded and takes over only the compression that follows,
  // instead of adding 1/2 k (d0 - r)^2 of energy that the stresses on both
  // sides already hold. All shrinking is done, on the owned particles and
  // then copied to the ghosts, before any force, so that no pair sees a
  // share another pair is about to change.
  bool shrunk = false;
  for (std::size_t q = 0; q + 1 < pairs.size(); q += 2) {
    const std::size_t i = pairs[q], j = pairs[q + 1];
    if (pair_was_cut(s, i, j)) continue;
    const double r = norm(s.position[i] - s.position[j]);
    const double full = ratio * 0.5 * (s.spacing[i] + s.spacing[j]);
    if (r >= full) continue;
    const auto share =
        static_cast<std::uint32_t>(std::max(1.0, std::floor(r / full * laminate_rest_unit)));
    for (const std::size_t p : {owner(i), owner(j)}) {
      std::uint32_t& t = s.laminate_tag[p];
      const std::uint32_t held = t >> laminate_rest_shift;
      if (held == 0 || share < held) t = (t & ~laminate_rest_mask) | (share << laminate_rest_shift);
    }
    shrunk = true;
  }
  if (shrunk)
    for (std::size_t q = 1; q < pairs.size(); q += 2) {
      const std::size_t j = pairs[q];
      if (j >= n)
        s.laminate_tag[j] = (s.laminate_tag[j] & ~laminate_rest_mask) |
                            (s.laminate_tag[owner(j)] & laminate_rest_mask);
    }
  return shrunk;
}

ContactResult compute_interface_contact(ParticleStore& s, const std::vector<std::uint32_t>& pairs,
                                        const ContactSettings& settings,
                                        const std::vector<double>& through_thickness_modulus) {
  shrink_interface_rest_shares(s, pairs, settings);
  return interface_contact_forces(s, pairs, settings, through_thickness_modulus);
}

ContactResult interface_contact_forces(ParticleStore& s, const std::vector<std::uint32_t>& pairs,
                                       const ContactSettings& settings,
                                       const std::vector<double>& through_thickness_modulus) {
  const std::size_t n = s.owned();
  double energy = 0.0;
  std::size_t active = 0;
  const double ratio = settings.distance_ratio, stiffness = settings.stiffness;
  // Serial, in the pairs' order: the sums do not depend on the thread count,
  // and the cut pairs are a small share of all pairs.
  for (std::size_t q = 0; q + 1 < pairs.size(); q += 2) {
    const std::size_t i = pairs[q], j = pairs[q + 1];
    const Vec3 dx = s.position[i] - s.position[j];
    const double r = norm(dx);
    const double full = ratio * 0.5 * (s.spacing[i] + s.spacing[j]);
    const std::uint32_t ti = s.laminate_tag[i], tj = s.laminate_tag[j];
    // d0 shortened by the larger of the two rest shares.
    const double d0 = std::max(laminate_rest_share(ti), laminate_rest_share(tj)) * full;
    if (r >= d0 || r == 0.0) continue;
    // A stiffness constant in time (not one that turns with the pair: then
    // the force would not be the gradient of the spring energy, and the
    // books would drift while the spring is loaded).
    const double k = stiffness *
                     std::max(through_thickness_modulus[static_cast<std::size_t>(s.material[i])],
                              through_thickness_modulus[static_cast<std::size_t>(s.material[j])]) *
                     d0;
    const double overlap = d0 - r;
    const Vec3 normal = (1.0 / r) * dx;  // from j towards i
    const double vn = dot(s.velocity[i] - s.velocity[j], normal);
    const double mi = s.mass[i], mj = s.mass[j];
    const double c = settings.damping * 2.0 * std::sqrt(k * mi * mj / (mi + mj));
    const double f = std::max(k * overlap - c * vn, 0.0);  // pushes, never pulls
    const double heat = -0.5 * (f - k * overlap) * vn;     // the dashpot's, half each
    const bool ghost = j >= n;
    s.acceleration[i] += (f / mi) * normal;
    s.energy_rate[i] += heat / mi;
    if (!ghost) {
      s.acceleration[j] -= (f / mj) * normal;
      s.energy_rate[j] += heat / mj;
    }
    energy += (ghost ? 0.25 : 0.5) * k * overlap * overlap;
    ++active;
  }
  return {energy, {}, active};
}

template std::size_t compute_velocity_gradient<CubicSplineKernel>(ParticleStore&,
                                                                  const NeighbourList&,
                                                                  const SphSettings&, bool);
template std::size_t compute_velocity_gradient<WendlandC2Kernel>(ParticleStore&,
                                                                 const NeighbourList&,
                                                                 const SphSettings&, bool);
template void compute_artificial_stress_mean<CubicSplineKernel>(const ParticleStore&,
                                                                const NeighbourList&,
                                                                const SphSettings&, bool,
                                                                std::vector<double>&);
template void compute_artificial_stress_mean<WendlandC2Kernel>(const ParticleStore&,
                                                               const NeighbourList&,
                                                               const SphSettings&, bool,
                                                               std::vector<double>&);
template void compute_forces<CubicSplineKernel>(ParticleStore&, const NeighbourList&,
                                                const SphSettings&, bool,
                                                const std::vector<double>*);
template void compute_forces<WendlandC2Kernel>(ParticleStore&, const NeighbourList&,
                                               const SphSettings&, bool,
                                               const std::vector<double>*);
template void collect_cut_pairs<CubicSplineKernel>(const ParticleStore&, const NeighbourList&,
                                                   std::vector<std::uint32_t>&);
template void collect_cut_pairs<WendlandC2Kernel>(const ParticleStore&, const NeighbourList&,
                                                  std::vector<std::uint32_t>&);

}  // namespace lamina
