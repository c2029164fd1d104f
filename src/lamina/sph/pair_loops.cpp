#include "lamina/sph/pair_loops.hpp"

#include <cmath>

#include "lamina/sph/kernel.hpp"

namespace lamina {
namespace {

/// The pair's kernel constants: h_ij = (h_i + h_j) / 2 and what derives from
/// it. With Uniform, built once for the loop; otherwise once per pair.
struct PairKernel {
  double h = 0.0, inv_h = 0.0, cut2 = 0.0;
  double slope_factor = 0.0;  ///< norm / h^4: dW/dr = slope_factor shape_slope(q)

  template <class Kernel>
  static PairKernel of(double h) {
    PairKernel k;
    k.h = h;
    k.inv_h = 1.0 / h;
    const double cut = Kernel::support * h;
    k.cut2 = cut * cut;
    const double ih2 = k.inv_h * k.inv_h;
    k.slope_factor = Kernel::norm * ih2 * ih2;
    return k;
  }
};

template <class Kernel, bool Uniform>
std::size_t gradient_impl(ParticleStore& s, const NeighbourList& body, const SphSettings& settings,
                          PairScratch& scratch) {
  const std::size_t n = s.owned(), total = s.size();
  if (n == 0) return 0;
  auto& volume = scratch.volume;
  volume.resize(total);
#pragma omp parallel for schedule(static)
  for (std::size_t j = 0; j < total; ++j) volume[j] = s.mass[j] / s.density[j];

  const bool correct = settings.gradient_correction;
  const bool continuity = settings.density == DensityForm::continuity;
  const double min_det = settings.correction_min_determinant;
  const PairKernel uniform_kernel = PairKernel::of<Kernel>(s.smoothing[0]);
  const Vec3* pos = s.position.data();
  const Vec3* vel = s.velocity.data();
  const double* hs = s.smoothing.data();
  const double* mass = s.mass.data();
  const double* vol = volume.data();
  const std::uint32_t* index = body.index.data();
  std::size_t fallbacks = 0;
#pragma omp parallel for schedule(static) reduction(+ : fallbacks)
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 xi = pos[i], vi = vel[i];
    const double hi = hs[i];
    // G_i (nine sums), the symmetric M_i (six) and the continuity sum.
    double g00 = 0, g01 = 0, g02 = 0, g10 = 0, g11 = 0, g12 = 0, g20 = 0, g21 = 0, g22 = 0;
    double m00 = 0, m01 = 0, m02 = 0, m11 = 0, m12 = 0, m22 = 0, div = 0;
    for (std::uint32_t p = body.offset[i]; p < body.offset[i + 1]; ++p) {
      const std::uint32_t j = index[p];
      const double dx = xi.x - pos[j].x, dy = xi.y - pos[j].y, dz = xi.z - pos[j].z;
      const double r2 = dx * dx + dy * dy + dz * dz;
      const PairKernel k = Uniform ? uniform_kernel : PairKernel::of<Kernel>(0.5 * (hi + hs[j]));
      if (!(r2 < k.cut2) || r2 == 0.0) continue;
      const double r = std::sqrt(r2);
      // grad_i W_ij = f (x_i - x_j)
      const double f = k.slope_factor * Kernel::shape_slope(r * k.inv_h) / r;
      const double w = vol[j] * f;
      const double ux = vel[j].x - vi.x, uy = vel[j].y - vi.y, uz = vel[j].z - vi.z;
      const double wx = w * dx, wy = w * dy, wz = w * dz;
      g00 += ux * wx; g01 += ux * wy; g02 += ux * wz;
      g10 += uy * wx; g11 += uy * wy; g12 += uy * wz;
      g20 += uz * wx; g21 += uz * wy; g22 += uz * wz;
      // M_i = sum V_j (x_j - x_i) (x) grad_i W_ij = -sum w dx (x) dx
      m00 -= wx * dx; m01 -= wx * dy; m02 -= wx * dz;
      m11 -= wy * dy; m12 -= wy * dz; m22 -= wz * dz;
      if (continuity) div -= mass[j] * f * (ux * dx + uy * dy + uz * dz);
    }
    Mat3 g;
    g.m = {{{g00, g01, g02}, {g10, g11, g12}, {g20, g21, g22}}};
    Mat3 l = g;
    if (correct) {
      Mat3 m;
      m.m = {{{m00, m01, m02}, {m01, m11, m12}, {m02, m12, m22}}};
      const double det = determinant(m);
      if (std::abs(det) >= min_det) {
        l = g * inverse(m, det);
      } else {
        ++fallbacks;  // physics.md 3: ill-conditioned M_i, fall back to M = I
      }
    }
    s.velocity_gradient[i] = l;
    s.density_rate[i] = continuity ? div : -s.density[i] * trace(l);
  }
  return fallbacks;
}

template <class Kernel, bool Uniform>
void force_impl(ParticleStore& s, const NeighbourList& body, const SphSettings& settings,
                PairScratch& scratch) {
  const std::size_t n = s.owned(), total = s.size();
  if (n == 0) return;
  auto& a = scratch.stress_over_rho2;
  auto& tensile = scratch.tensile;
  a.resize(total);
  tensile.resize(total);
#pragma omp parallel for schedule(static)
  for (std::size_t j = 0; j < total; ++j) {
    const double inv_rho = 1.0 / s.density[j];
    a[j] = (inv_rho * inv_rho) * s.stress[j];
    const Sym3& r = s.artificial_stress[j];
    tensile[j] = r.xx != 0.0 || r.yy != 0.0 || r.zz != 0.0 || r.yz != 0.0 || r.xz != 0.0 || r.xy != 0.0;
  }

  const double alpha = settings.viscosity_alpha, beta = settings.viscosity_beta;
  const bool use_r = settings.artificial_stress && settings.artificial_stress_epsilon != 0.0;
  const double exponent = settings.artificial_stress_exponent;
  const bool fourth_power = exponent == 4.0;  // the default n = 4: no pow() per pair
  const bool pair_energy = settings.energy == EnergyForm::pair;
  const PairKernel uniform_kernel = PairKernel::of<Kernel>(s.smoothing[0]);
  // f_ij = W(r) / W(dp) (Gray, Monaghan & Swift 2001, Eq. 23): the norm / h^3
  // of both cancel, leaving shape(r / h) / shape(dp / h).
  const double uniform_inv_wdp = 1.0 / Kernel::shape(s.spacing[0] * uniform_kernel.inv_h);
  const Vec3* pos = s.position.data();
  const Vec3* vel = s.velocity.data();
  const double* hs = s.smoothing.data();
  const double* dps = s.spacing.data();
  const double* mass = s.mass.data();
  const double* rho = s.density.data();
  const double* cs = s.sound_speed.data();
  const Sym3* as = a.data();
  const Sym3* rs = s.artificial_stress.data();
  const std::uint8_t* ts = tensile.data();
  const std::uint32_t* index = body.index.data();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 xi = pos[i], vi = vel[i];
    const double rhoi = rho[i], hi = hs[i], ci = cs[i], dpi = dps[i];
    const Sym3 ai = as[i], ri = rs[i];
    const bool ti = ts[i];
    double ax = 0, ay = 0, az = 0, de = 0;
    for (std::uint32_t p = body.offset[i]; p < body.offset[i + 1]; ++p) {
      const std::uint32_t j = index[p];
      const double dx = xi.x - pos[j].x, dy = xi.y - pos[j].y, dz = xi.z - pos[j].z;
      const double r2 = dx * dx + dy * dy + dz * dz;
      const PairKernel k = Uniform ? uniform_kernel : PairKernel::of<Kernel>(0.5 * (hi + hs[j]));
      if (!(r2 < k.cut2) || r2 == 0.0) continue;
      const double r = std::sqrt(r2);
      const double q = r * k.inv_h;
      const double f = k.slope_factor * Kernel::shape_slope(q) / r;  // grad_i W = f dx
      const Sym3& aj = as[j];
      double sxx = ai.xx + aj.xx, syy = ai.yy + aj.yy, szz = ai.zz + aj.zz;
      double syz = ai.yz + aj.yz, sxz = ai.xz + aj.xz, sxy = ai.xy + aj.xy;
      // R_i + R_j is zero for most pairs (both in compression): skip f_ij^n.
      if (use_r && (ti || ts[j])) {
        const double inv_wdp =
            Uniform ? uniform_inv_wdp : 1.0 / Kernel::shape(0.5 * (dpi + dps[j]) * k.inv_h);
        const double w = Kernel::shape(q) * inv_wdp;
        const double fr = fourth_power ? (w * w) * (w * w) : std::pow(w, exponent);
        const Sym3& rj = rs[j];
        sxx += fr * (ri.xx + rj.xx);
        syy += fr * (ri.yy + rj.yy);
        szz += fr * (ri.zz + rj.zz);
        syz += fr * (ri.yz + rj.yz);
        sxz += fr * (ri.xz + rj.xz);
        sxy += fr * (ri.xy + rj.xy);
      }
      const double ux = vi.x - vel[j].x, uy = vi.y - vel[j].y, uz = vi.z - vel[j].z;
      const double vx = ux * dx + uy * dy + uz * dz;
      double visc = 0.0;
      if (vx < 0.0) {
        // Monaghan & Gingold 1983 artificial viscosity (physics.md 3).
        const double mu = k.h * vx / (r2 + 0.01 * k.h * k.h);
        visc = (-alpha * 0.5 * (ci + cs[j]) * mu + beta * mu * mu) / (0.5 * (rhoi + rho[j]));
        sxx -= visc;
        syy -= visc;
        szz -= visc;
      }
      const double mj = mass[j];
      const double gx = f * dx, gy = f * dy, gz = f * dz;
      const double tx = sxx * gx + sxy * gy + sxz * gz;
      const double ty = sxy * gx + syy * gy + syz * gz;
      const double tz = sxz * gx + syz * gy + szz * gz;
      ax += mj * tx;
      ay += mj * ty;
      az += mj * tz;
      if (pair_energy) {
        de -= 0.5 * mj * (ux * tx + uy * ty + uz * tz);
      } else {
        de += 0.5 * mj * visc * (ux * gx + uy * gy + uz * gz);
      }
    }
    s.acceleration[i] = {ax, ay, az};
    s.energy_rate[i] = de;
  }
}

}  // namespace

bool uniform_resolution(const ParticleStore& s) {
  for (std::size_t i = 1; i < s.size(); ++i)
    if (s.smoothing[i] != s.smoothing[0] || s.spacing[i] != s.spacing[0]) return false;
  return true;
}

template <class Kernel>
std::size_t velocity_gradient_loop(ParticleStore& s, const NeighbourList& body,
                                   const SphSettings& settings, bool uniform, PairScratch& scratch) {
  return uniform ? gradient_impl<Kernel, true>(s, body, settings, scratch)
                 : gradient_impl<Kernel, false>(s, body, settings, scratch);
}

template <class Kernel>
void force_loop(ParticleStore& s, const NeighbourList& body, const SphSettings& settings,
                bool uniform, PairScratch& scratch) {
  if (uniform) force_impl<Kernel, true>(s, body, settings, scratch);
  else force_impl<Kernel, false>(s, body, settings, scratch);
}

template std::size_t velocity_gradient_loop<CubicSplineKernel>(ParticleStore&, const NeighbourList&,
                                                               const SphSettings&, bool, PairScratch&);
template std::size_t velocity_gradient_loop<WendlandC2Kernel>(ParticleStore&, const NeighbourList&,
                                                              const SphSettings&, bool, PairScratch&);
template void force_loop<CubicSplineKernel>(ParticleStore&, const NeighbourList&, const SphSettings&,
                                            bool, PairScratch&);
template void force_loop<WendlandC2Kernel>(ParticleStore&, const NeighbourList&, const SphSettings&,
                                           bool, PairScratch&);

}  // namespace lamina
