#include "lamina/solver/failure_stress.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "lamina/solver/solver.hpp"
#include "lamina/sph/kernel.hpp"

namespace lamina {
namespace {

// The reflection R = I - 2 n n across a plane normal to `axis` gives R s R:
// the shear components with one index on the axis change sign (as
// ParticleStore::refresh_ghost mirrors the stress, particles/store.cpp).
Sym3 reflect(Sym3 s, int axis) {
  if (axis == 0) {
    s.xy = -s.xy;
    s.xz = -s.xz;
  } else if (axis == 1) {
    s.xy = -s.xy;
    s.yz = -s.yz;
  } else {
    s.xz = -s.xz;
    s.yz = -s.yz;
  }
  return s;
}

/// W_ij for a listed pair: the kernel at h_ij = (h_i + h_j) / 2 (as every
/// pair loop takes it) where j has i's material, lies within the support and
/// is not i's position, and no opened interface cuts the pair; else 0.
template <class Kernel>
inline double pair_weight(const Vec3* pos, const double* hs, const std::int32_t* mat, const std::uint32_t* tags,
                          std::size_t i, std::uint32_t j) {
  if (mat[j] != mat[i]) return 0.0;
  const Vec3 d = pos[i] - pos[j];
  const double r2 = dot(d, d);
  const double h = 0.5 * (hs[i] + hs[j]);
  const double cut = Kernel::support * h;
  if (r2 >= cut * cut || r2 == 0.0) return 0.0;
  if (tags && laminate_pair_cut(tags[i], tags[j])) return 0.0;
  return Kernel::value(std::sqrt(r2), h);
}

}  // namespace

void mirror_to_ghosts(const ParticleStore& s, const std::vector<MirrorPlane>& planes,
                      std::vector<Sym3>& stress, std::vector<double>& volume) {
  const std::size_t n = s.owned(), total = s.size();
  stress.resize(total);
  volume.resize(total);
#pragma omp parallel for schedule(static)
  for (std::size_t g = n; g < total; ++g) {
    const GhostLink link = s.ghost_link[g - n];
    Sym3 sig = stress[link.source];
    for (std::size_t p = 0; p < planes.size(); ++p)
      if (link.planes & (1u << p)) sig = reflect(sig, planes[p].axis);
    stress[g] = sig;
    volume[g] = volume[link.source];
  }
}

template <class Kernel>
void kernel_average_stress(const ParticleStore& s, const NeighbourList& body, const std::vector<Sym3>& stress,
                           const std::vector<double>& volume, const std::vector<std::uint8_t>& averaged,
                           bool cut_open_pairs, SymmetricSchedule& schedule, std::vector<Sym3>& average,
                           std::vector<double>& weight) {
  const std::size_t n = s.owned();
  if (average.size() < n) average.resize(n);
  if (weight.size() < n) weight.resize(n);
  if (n == 0) return;
  const Vec3* pos = s.position.data();
  const double* hs = s.smoothing.data();
  const std::int32_t* mat = s.material.data();
  const std::uint32_t* tags = cut_open_pairs ? s.laminate_tag.data() : nullptr;
  const std::uint32_t* index = body.index.data();
  const std::uint32_t* offset = body.offset.data();
  const Sym3* sig = stress.data();
  const double* vol = volume.data();
  const std::uint8_t* wanted = averaged.data();
  Sym3* sum = average.data();
  double* wsum = weight.data();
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
          const double vi = vol[i];
          const Sym3 si = sig[i];
          const double w0 = vi * Kernel::value(0.0, hs[i]);  // i itself
          Sym3 acc = w0 * si;
          double wacc = w0;
          for (std::uint32_t p = offset[i]; p < offset[i + 1]; ++p) {
            const std::uint32_t j = index[p];
            const double w = pair_weight<Kernel>(pos, hs, mat, tags, i, j);
            if (w == 0.0) continue;
            acc += (vol[j] * w) * sig[j];
            wacc += vol[j] * w;
            if (j >= n) continue;  // a ghost carries no sums
            sum[j] += (vi * w) * si;
            wsum[j] += vi * w;
          }
          sum[i] += acc;
          wsum[i] += wacc;
        }
        schedule.finish(t);
      }
    }
  } else {
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      if (!wanted[mat[i]]) {
        sum[i] = Sym3{};
        wsum[i] = 0.0;
        continue;
      }
      const double w0 = vol[i] * Kernel::value(0.0, hs[i]);
      Sym3 acc = w0 * sig[i];
      double wacc = w0;
      for (std::uint32_t p = offset[i]; p < offset[i + 1]; ++p) {
        const std::uint32_t j = index[p];
        const double w = pair_weight<Kernel>(pos, hs, mat, tags, i, j);
        if (w == 0.0) continue;
        acc += (vol[j] * w) * sig[j];
        wacc += vol[j] * w;
      }
      sum[i] = acc;
      wsum[i] = wacc;
    }
  }
  // The sum always holds i's own term, so the weight is positive.
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i)
    if (wanted[mat[i]]) sum[i] = (1.0 / wsum[i]) * sum[i];
}

template void kernel_average_stress<CubicSplineKernel>(const ParticleStore&, const NeighbourList&,
                                                       const std::vector<Sym3>&, const std::vector<double>&,
                                                       const std::vector<std::uint8_t>&, bool,
                                                       SymmetricSchedule&, std::vector<Sym3>&,
                                                       std::vector<double>&);
template void kernel_average_stress<WendlandC2Kernel>(const ParticleStore&, const NeighbourList&,
                                                      const std::vector<Sym3>&, const std::vector<double>&,
                                                      const std::vector<std::uint8_t>&, bool,
                                                      SymmetricSchedule&, std::vector<Sym3>&,
                                                      std::vector<double>&);

void Solver::average_trial_stress() {
  // Ghosts mirror their sources' trial stress (the store's ghosts still hold
  // step n's, refreshed before the force loop).
  mirror_to_ghosts(store_, setup_.planes, trial_stress_, trial_volume_);
  const bool cut = scratch_.cut_open_pairs;
  switch (setup_.model.kernel) {
    case KernelKind::cubic_spline:
      kernel_average_stress<CubicSplineKernel>(store_, lists_.body, trial_stress_, trial_volume_,
                                               averaged_material_, cut, scratch_.schedule, judged_stress_,
                                               judged_weight_);
      break;
    case KernelKind::wendland_c2:
      kernel_average_stress<WendlandC2Kernel>(store_, lists_.body, trial_stress_, trial_volume_,
                                              averaged_material_, cut, scratch_.schedule, judged_stress_,
                                              judged_weight_);
      break;
  }
}

}  // namespace lamina
