#include "lamina/solver/failure_stress.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "lamina/solver/solver.hpp"
#include "lamina/sph/kernel.hpp"

namespace lamina {
namespace {

/// Row i's kernel values w[k] for its list entries j = index[p0 + k]: the
/// kernel shape at r / h_ij, h_ij = (h_i + h_j) / 2 as every pair loop takes
/// it, where j has i's material and lies within the support (and not at i's
/// position); else 0. Branch-free, so that the square roots run as SIMD
/// lanes. With Uniform (one h for all), the kernel's norm / h^3 is left out:
/// it cancels in the Shepard ratio.
template <class Kernel, bool Uniform>
inline void row_weights(const Vec3* pos, const double* hs, const std::int32_t* mat,
                        const std::uint32_t* index, std::uint32_t p0, std::uint32_t p1,
                        std::size_t i, double inv_h_uniform, double* w) {
  const Vec3 xi = pos[i];
  const double hi = hs[i];
  const std::int32_t mi = mat[i];
  const std::uint32_t m = p1 - p0;
#pragma omp simd
  for (std::uint32_t k = 0; k < m; ++k) {
    const std::uint32_t j = index[p0 + k];
    const double dx = xi.x - pos[j].x, dy = xi.y - pos[j].y, dz = xi.z - pos[j].z;
    const double r2 = dx * dx + dy * dy + dz * dz;
    const double h = Uniform ? 0.0 : 0.5 * (hi + hs[j]);
    const double inv_h = Uniform ? inv_h_uniform : 1.0 / h;
    const double q = std::sqrt(r2) * inv_h;
    const double shape = Kernel::shape(q);  // 0 beyond the support
    const double scale = Uniform ? 1.0 : Kernel::norm * (inv_h * inv_h * inv_h);
    w[k] = ((mat[j] == mi) & (r2 != 0.0) & (q < Kernel::support)) ? scale * shape : 0.0;
  }
}

template <class Kernel, bool Uniform>
void average_impl(const ParticleStore& s, const NeighbourList& body,
                  const std::vector<Sym3>& stress, const std::vector<double>& volume,
                  const std::vector<std::uint8_t>& averaged, bool cut_open_pairs,
                  SymmetricSchedule& schedule, std::vector<Sym3>& average,
                  std::vector<double>& weight) {
  const std::size_t n = s.owned();
  const Vec3* pos = s.position.data();
  const double* hs = s.smoothing.data();
  const std::int32_t* mat = s.material.data();
  const std::uint32_t* index = body.index.data();
  const std::uint32_t* offset = body.offset.data();
  const Sym3* sig = stress.data();
  const double* vol = volume.data();
  const std::uint8_t* wanted = averaged.data();
  Sym3* sum = average.data();
  double* wsum = weight.data();
  const double inv_h_uniform = 1.0 / hs[0];
  std::size_t longest = 0;
  for (std::size_t i = 0; i < n; ++i)
    longest = std::max(longest, std::size_t{offset[i + 1] - offset[i]});
  // Row i's sums: its own term (W(0)) and its pairs', in list order; with a
  // half list each pair's share also goes to j (an owned j only: a ghost
  // carries no sums).
  auto row = [&](std::size_t i, double* w, Sym3& acc, double& wacc, bool scatter) {
    const double vi = vol[i];
    const Sym3 si = sig[i];
    const double w0 = vi * (Uniform ? Kernel::shape(0.0) : Kernel::value(0.0, hs[i]));
    acc = w0 * si;
    wacc = w0;
    const std::uint32_t p0 = offset[i], p1 = offset[i + 1];
    row_weights<Kernel, Uniform>(pos, hs, mat, index, p0, p1, i, inv_h_uniform, w);
    for (std::uint32_t k = 0; k < p1 - p0; ++k) {
      if (w[k] == 0.0) continue;
      const std::uint32_t j = index[p0 + k];
      if (cut_open_pairs && pair_cut(s, i, j)) continue;
      acc += (vol[j] * w[k]) * sig[j];
      wacc += vol[j] * w[k];
      if (!scatter || j >= n) continue;
      sum[j] += (vi * w[k]) * si;
      wsum[j] += vi * w[k];
    }
  };
  if (body.half) {
    // The symmetric schedule of sph/pair_loops: even ranges first, each
    // adding its pairs to its own particles and the next range's, then the
    // odd ones; no two threads write one sum, and every sum is taken in one
    // order (SymmetricSchedule).
    schedule.prepare(body, n, omp_get_max_threads());
    const std::size_t ranges = schedule.ranges();
    schedule.start();
#pragma omp parallel
    {
      std::vector<double> w(longest);
      for (std::size_t t; (t = schedule.take()) != SymmetricSchedule::none;) {
        const std::size_t b = schedule.begin[t], e = schedule.begin[t + 1];
        const std::size_t next_end = schedule.begin[std::min(t + 2, ranges)];
        if (t % 2 == 0) {
          for (std::size_t i = b; i < next_end; ++i) {
            sum[i] = Sym3{};
            wsum[i] = 0.0;
          }
        }
        for (std::size_t i = b; i < e; ++i) {
          if (!wanted[mat[i]]) continue;
          Sym3 acc;
          double wacc;
          row(i, w.data(), acc, wacc, true);
          sum[i] += acc;
          wsum[i] += wacc;
        }
        schedule.finish(t);
      }
    }
  } else {
#pragma omp parallel
    {
      std::vector<double> w(longest);
#pragma omp for schedule(static)
      for (std::size_t i = 0; i < n; ++i) {
        sum[i] = Sym3{};
        wsum[i] = 0.0;
        if (wanted[mat[i]]) row(i, w.data(), sum[i], wsum[i], false);
      }
    }
  }
  // The sum always holds i's own term, so the weight is positive. (With
  // Uniform the weight gets the norm / h^3 left out of the sums.)
  const double scale =
      Uniform ? Kernel::norm * (inv_h_uniform * inv_h_uniform * inv_h_uniform) : 1.0;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    if (!wanted[mat[i]]) continue;
    sum[i] = (1.0 / wsum[i]) * sum[i];
    wsum[i] *= scale;
  }
}

}  // namespace

template <class Kernel>
void kernel_average_stress(const ParticleStore& s, const NeighbourList& body,
                           const std::vector<Sym3>& stress, const std::vector<double>& volume,
                           const std::vector<std::uint8_t>& averaged, bool cut_open_pairs,
                           SymmetricSchedule& schedule, std::vector<Sym3>& average,
                           std::vector<double>& weight) {
  const std::size_t n = s.owned();
  if (average.size() < n) average.resize(n);
  if (weight.size() < n) weight.resize(n);
  if (n == 0) return;
  if (uniform_resolution(s))
    average_impl<Kernel, true>(s, body, stress, volume, averaged, cut_open_pairs, schedule, average,
                               weight);
  else
    average_impl<Kernel, false>(s, body, stress, volume, averaged, cut_open_pairs, schedule,
                                average, weight);
}

template void kernel_average_stress<CubicSplineKernel>(const ParticleStore&, const NeighbourList&,
                                                       const std::vector<Sym3>&,
                                                       const std::vector<double>&,
                                                       const std::vector<std::uint8_t>&, bool,
                                                       SymmetricSchedule&, std::vector<Sym3>&,
                                                       std::vector<double>&);
template void kernel_average_stress<WendlandC2Kernel>(const ParticleStore&, const NeighbourList&,
                                                      const std::vector<Sym3>&,
                                                      const std::vector<double>&,
                                                      const std::vector<std::uint8_t>&, bool,
                                                      SymmetricSchedule&, std::vector<Sym3>&,
                                                      std::vector<double>&);

void Solver::average_trial_stress() {
  // Ghosts mirror their sources' trial stress (the store's ghosts still hold
  // step n's, refreshed before the force loop).
  store_.copy_to_ghosts(store_.trial_stress, setup_.planes);
  store_.copy_to_ghosts(store_.trial_volume, setup_.planes);
  // (A distributed run's remote ghosts: from their owners, mirrors included.)
  if (domain_) {
    domain_->refresh_values(store_.trial_stress);
    domain_->refresh_values(store_.trial_volume);
  }
  backend_->average_stress(store_, lists_.body, store_.trial_stress, store_.trial_volume,
                           averaged_material_, cut_open_pairs_, store_.judged_stress,
                           store_.judged_weight);
}

}  // namespace lamina
