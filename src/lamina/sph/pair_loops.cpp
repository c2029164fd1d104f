#include "lamina/sph/pair_loops.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>

#include <omp.h>

#include "lamina/sph/kernel.hpp"
#include "lamina/sph/operators.hpp"
#include "lamina/sph/pair_terms.hpp"
#include "lamina/sph/simd.hpp"

// simd::Quad values returned by always-inlined helpers: on targets narrower
// than AVX GCC warns that such a return would change the ABI (-Wpsabi), but
// no call remains to pass one.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace lamina {
namespace {

/// How many tail rows ahead the tails' pass asks for a row's own values.
constexpr std::size_t tail_prefetch = 4;

static_assert(simd::width <= SymmetricSchedule::row_slack,
              "a row's packing writes a group past it");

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

/// What both loops need of their input: a half list, and few enough
/// particles for 32-bit indices.
void require_loop_input(const NeighbourList& body, const char* loop, std::size_t particles) {
  if (!body.half)
    throw std::logic_error(std::string(loop) +
                           ": the symmetric pair loop needs a half list "
                           "(NeighbourCriteria::half_body)");
  // The list's and the packed rows' indices are 32-bit; signed ones leave
  // room for a SIMD gather of signed 32-bit lanes.
  if (particles > std::size_t{INT32_MAX})
    throw std::length_error(std::string(loop) + ": " + std::to_string(particles) +
                            " particles; the pair loops take at most " + std::to_string(INT32_MAX));
}

/// True where some component of R is not zero: the particle is in tension.
inline bool nonzero(const Sym3& r) {
  return (r.xx != 0.0) | (r.yy != 0.0) | (r.zz != 0.0) | (r.yz != 0.0) | (r.xz != 0.0) |
         (r.xy != 0.0);
}

/// A piece of a row: its list entries [p0, p1), and where their SupportBits
/// begin (the bits of entry p are bit (p - p0) % 8 of byte (p - p0) / 8).
struct Entries {
  std::uint32_t p0 = 0, p1 = 0;
  std::uint8_t* bits = nullptr;
};

/// How RowPairs::compact finds a row's pairs among its listed entries.
enum class Packing {
  test,             ///< test each entry's r^2 against the support
  test_and_record,  ///< the same, and set the row's SupportBits (the gradient loop)
  recorded,         ///< take the entries whose bits are set (PairSource::gradient)
};

/// Row i's head, the entries before `stop[i]` (RemoteRows), with its
/// SupportBits where `packing` reads or writes them.
inline Entries row_head(Packing packing, std::size_t i, const std::uint32_t* offset,
                        const std::uint32_t* stop, std::uint8_t* bits) {
  return {offset[i], stop[i],
          packing == Packing::test ? nullptr : bits + SupportBits::row_byte(offset, i)};
}
/// Row i's tail, its entries of remote ghosts, likewise.
inline Entries row_tail(Packing packing, std::size_t i, const std::uint32_t* offset,
                        const std::uint32_t* stop, std::uint8_t* bits) {
  return {stop[i], offset[i + 1],
          packing == Packing::test ? nullptr : bits + SupportBits::tail_byte(offset, stop[i], i)};
}

/// Rows a thread of a symmetric loop sums next: in phase 0 (the rows'
/// heads) the schedule's next range t, [begin, end) of the rows; in phase 1
/// (their tails, RemoteRows) the thread's even share of the tail rows,
/// [begin, end) of RemoteRows::rows, once.
struct RowTask {
  std::size_t range = 0, begin = 0, end = 0;

  /// The thread's next task after `taken` ones in this phase; false when
  /// none is left.
  bool take(int phase, SymmetricSchedule& sched, std::size_t tails, std::size_t taken) {
    if (phase == 0) {
      range = sched.take();
      if (range == SymmetricSchedule::none) return false;
      begin = sched.begin[range];
      end = sched.begin[range + 1];
      return true;
    }
    if (taken > 0) return false;
    const auto thread = static_cast<std::size_t>(omp_get_thread_num());
    const auto threads = static_cast<std::size_t>(omp_get_num_threads());
    begin = tails * thread / threads;
    end = tails * (thread + 1) / threads;
    return true;
  }
};

/// Ask for particle f's entries of `arrays` (a tail row's own values, a few
/// rows ahead: the tail rows lie apart, and their values have gone cold since
/// their heads).
template <class... T>
inline void prefetch(std::size_t f, const T*... arrays) {
  (__builtin_prefetch(arrays + f), ...);
}

/// Between a symmetric loop's heads and tails, inside its parallel region:
/// every thread done with the heads, then (where `wait`) the halo's values
/// given to the remote ghosts on the main thread (HaloArrival::arrive,
/// which may call MPI), then all go on.
inline void await_halo(const HaloArrival& halo, bool wait) {
#pragma omp barrier
#pragma omp master
  if (wait && halo.arrive) halo.arrive();
#pragma omp barrier
}

/// The pairs left out where interfaces have opened or matrix cracks open
/// (pair_cut, particles/store.hpp): the arrays it reads, tags null where no
/// pair is cut, cracks null where no crack opens.
struct PairCuts {
  const std::uint32_t* tags = nullptr;
  const CrackSides* cracks = nullptr;
  const Vec3* origin = nullptr;
  const double* spacing = nullptr;
};

PairCuts pair_cuts(const ParticleStore& s, bool cut_open_pairs) {
  if (!cut_open_pairs) return {};
  if (s.crack_sides.empty()) return {.tags = s.laminate_tag.data()};
  return {s.laminate_tag.data(), s.crack_sides.data(), s.crack_origin.data(), s.spacing.data()};
}

/// The pairs of one row within the support, as arrays (structure of arrays
/// over the row's pairs). Gathering them first, branch-free, lets the square
/// root, the divisions and the kernel polynomial of every pair run as SIMD
/// lanes instead of one long-latency chain per pair.
struct RowPairs {
  static constexpr std::size_t fields = 15;
  std::uint32_t* j;
  double *dx, *dy, *dz, *r2;
  double* f;          ///< grad_i W_ij = f (x_i - x_j)
  double* w;          ///< shape(r / h_ij): the artificial stress's W(r) (force loop)
  double* h;          ///< h_ij
  double* mu_factor;  ///< h_ij / (r^2 + 0.01 h_ij^2): the viscosity's mu_ij = mu_factor v_ij . x_ij
  double* inv_rho;    ///< 1 / rho_ij, rho_ij = (rho_i + rho_j) / 2
  double* inv_r2;     ///< 1 / r^2: the viscosity's directional wave speeds
  /// The force loop's pair products: T = [..] . grad_i W_ij and the energy
  /// product c (i's; j's is cj in the own_stress form, and c in the others),
  /// computed as SIMD lanes and then summed in row order.
  double *tx, *ty, *tz, *c, *cj;
  std::size_t count = 0;

  RowPairs(SymmetricSchedule& sched, std::size_t t) {
    const std::size_t m = sched.row_stride();
    double* b = sched.row[t].data();
    j = sched.row_index[t].data();
    double** arrays[fields] = {&dx,      &dy,     &dz, &r2, &f,  &w, &h, &mu_factor,
                               &inv_rho, &inv_r2, &tx, &ty, &tz, &c, &cj};
    for (std::size_t a = 0; a < fields; ++a) *arrays[a] = b + a * m;
  }

  /// The list entries [p0, p1) of row i that are pairs (0 < r < 2 h_ij),
  /// packed into j, dx, dy, dz, r2 and h in list order after the `m` already
  /// there; returns the count then.
  /// With `cuts` (when some interface has opened or a matrix crack opens),
  /// pairs that pair_cut() cuts are left out, and appended to `cut` as (i, j)
  /// when it is given.
  /// The entries go simd::width at a time: their positions gathered, d, r^2
  /// and h_ij as SIMD lanes, and the pairs among them packed to the front
  /// (simd::compress), so every array may be written up to simd::width
  /// (SymmetricSchedule::row_slack) past the count. Every lane computes what
  /// one entry's scalar arithmetic would, in its order.
  ///
  /// Packing::test_and_record also sets row i's SupportBits (`row_bits`) to
  /// the entries within the support, before any interface cut; recorded
  /// takes the entries whose bits are set, untested, packs their indices
  /// first and then computes d, r^2 and h_ij of those alone: the entries of
  /// the skin are neither loaded nor tested, and no value is packed but the
  /// index. The kept pairs' values come from the same arithmetic either way,
  /// so they are the same.
  template <class Kernel, bool Uniform, Packing P>
  std::size_t compact(std::size_t i, std::uint32_t p0, std::uint32_t p1, const std::uint32_t* index,
                      const Vec3* pos, const double* hs, const PairKernel& uniform,
                      const PairCuts& cuts, std::vector<std::uint32_t>* cut, std::uint8_t* row_bits,
                      std::size_t m) {
    using simd::Doubles;
    constexpr std::uint32_t lanes = simd::width;
    const Vec3 xi = pos[i];
    const double hi = hs[i];
    const std::uint32_t ti = cuts.tags ? cuts.tags[i] : 0;
    const bool crack_i = cuts.cracks && cuts.cracks[i].any_now();
    alignas(sizeof(std::uint32_t) * lanes) std::uint32_t jv[lanes];
    // Lanes past the end take particle i itself: at r = 0, never a pair.
    auto load_indices = [&](const std::uint32_t* from, std::size_t k, std::size_t end) {
      for (std::uint32_t l = 0; l < lanes; ++l)
        jv[l] = k + l < end ? from[k + l] : static_cast<std::uint32_t>(i);
    };
    // d, r^2 and h_ij of the lanes jv, and the support's cut^2.
    Doubles ddx, ddy, ddz, rr, hij, cut2;
    auto measure = [&] {
      ddx = xi.x - Doubles([&](auto l) { return pos[jv[l]].x; });
      ddy = xi.y - Doubles([&](auto l) { return pos[jv[l]].y; });
      ddz = xi.z - Doubles([&](auto l) { return pos[jv[l]].z; });
      // dy^2, then dx^2 and dz^2 fused in: the form GCC contracted the
      // scalar sum to, written out so that every build keeps it.
      rr = simd::multiply_add(ddz, ddz, simd::multiply_add(ddx, ddx, ddy * ddy));
      if constexpr (Uniform) {
        hij = uniform.h;
        cut2 = uniform.cut2;
      } else {
        hij = 0.5 * (hi + Doubles([&](auto l) { return hs[jv[l]]; }));
        const Doubles reach = Kernel::support * hij;
        cut2 = reach * reach;
      }
    };
    // Leave out of `keep` the pairs an opened interface cuts, in lane order.
    auto drop_cut = [&](unsigned& keep) {
      for (unsigned rest = keep; rest; rest &= rest - 1) {
        const unsigned l = static_cast<unsigned>(__builtin_ctz(rest));
        const std::uint32_t jl = jv[l];
        // (The crack's test as pair_cut() takes it, skipped where neither
        // particle has a crack plane beside it: it would find none.)
        if (!laminate_pair_cut(ti, cuts.tags[jl]) &&
            !(cuts.cracks && (crack_i || cuts.cracks[jl].any_now()) &&
              crack_pair_cut(cuts.cracks, cuts.origin, cuts.spacing, i, jl, &CrackSides::now)))
          continue;
        if (cut) {
          cut->push_back(static_cast<std::uint32_t>(i));
          cut->push_back(jv[l]);
        }
        keep &= ~(1u << l);
      }
    };
    if constexpr (P == Packing::recorded) {
      // The kept indices first, then their geometry, lanes at a time.
      constexpr unsigned group = (1u << lanes) - 1u;
      const std::size_t m0 = m;
      for (std::uint32_t p = p0; p < p1; p += lanes) {
        const std::uint32_t q = p - p0;  // a group never spans two bytes (lanes divides 8)
        unsigned keep = (row_bits[q / 8] >> (q % 8)) & group;
        load_indices(index, p, p1);
        if (cuts.tags) drop_cut(keep);
        simd::compress(keep, jv, j + m);
        m += static_cast<std::size_t>(__builtin_popcount(keep));
      }
      for (std::size_t k = m0; k < m; k += lanes) {
        load_indices(j, k, m);
        measure();
        ddx.copy_to(dx + k, simd::stdx::element_aligned);
        ddy.copy_to(dy + k, simd::stdx::element_aligned);
        ddz.copy_to(dz + k, simd::stdx::element_aligned);
        rr.copy_to(r2 + k, simd::stdx::element_aligned);
        hij.copy_to(h + k, simd::stdx::element_aligned);
      }
      return m;
    }
    if constexpr (P == Packing::test_and_record) std::fill_n(row_bits, (p1 - p0 + 7) / 8, 0);
    for (std::uint32_t p = p0; p < p1; p += lanes) {
      load_indices(index, p, p1);
      measure();
      unsigned keep = simd::bits((rr < cut2) && (rr != 0.0));
      if constexpr (P == Packing::test_and_record) {
        const std::uint32_t q = p - p0;
        row_bits[q / 8] = static_cast<std::uint8_t>(row_bits[q / 8] | keep << (q % 8));
      }
      if (cuts.tags) drop_cut(keep);
      simd::compress(keep, jv, j + m);
      simd::compress(keep, ddx, dx + m);
      simd::compress(keep, ddy, dy + m);
      simd::compress(keep, ddz, dz + m);
      simd::compress(keep, rr, r2 + m);
      simd::compress(keep, hij, h + m);
      m += static_cast<std::size_t>(__builtin_popcount(keep));
    }
    return m;
  }

  /// Gather the pairs with 0 < r < 2 h_ij of row i's pieces `head` and then
  /// `tail` (RemoteRows; either may be empty) and compute their f (and, for
  /// the force loop, w, mu_factor and inv_rho, which reads rho). The pieces'
  /// bits are the SupportBits, for Packing::test_and_record and recorded.
  /// The packing is chosen per row at run time, not compiled into the loop:
  /// what follows it is then one piece of code for either source of pairs,
  /// whose bits cannot differ between them (compiled twice, GCC contracted
  /// the x86-64-v3 force loop's two copies differently).
  /// `Shape` (the gradient loop with the mean-free artificial stress) also
  /// computes w, as the force loop does.
  template <class Kernel, bool Uniform, bool ForForces, bool Shape = ForForces>
  void gather(Packing packing, std::size_t i, Entries head, Entries tail,
              const std::uint32_t* index, const Vec3* pos, const double* hs,
              const PairKernel& uniform, const PairCuts& cuts, std::vector<std::uint32_t>* cut,
              const double* rho) {
    std::size_t m = 0;
    for (const Entries& e : {head, tail}) {
      if (e.p0 == e.p1) continue;
      switch (packing) {
        case Packing::test:
          m = compact<Kernel, Uniform, Packing::test>(i, e.p0, e.p1, index, pos, hs, uniform, cuts,
                                                      cut, e.bits, m);
          break;
        case Packing::test_and_record:
          m = compact<Kernel, Uniform, Packing::test_and_record>(i, e.p0, e.p1, index, pos, hs,
                                                                 uniform, cuts, cut, e.bits, m);
          break;
        case Packing::recorded:
          m = compact<Kernel, Uniform, Packing::recorded>(i, e.p0, e.p1, index, pos, hs, uniform,
                                                          cuts, cut, e.bits, m);
          break;
      }
    }
    count = m;
#pragma omp simd
    for (std::size_t k = 0; k < m; ++k) {
      const double r = std::sqrt(r2[k]);
      const double inv_h = Uniform ? uniform.inv_h : 1.0 / h[k];
      const double slope_factor =
          Uniform ? uniform.slope_factor : Kernel::norm * (inv_h * inv_h) * (inv_h * inv_h);
      const double q = r * inv_h;
      if constexpr (ForForces) {
        // The force loop's three quotients (1 / r, the viscosity's
        // 1 / (r^2 + 0.01 h^2) and 1 / (rho_i + rho_j)) from one division,
        // 1 / (a b c), times the other two: a SIMD division costs several
        // multiplies' throughput. Each is within a few ulp of its own
        // quotient; the gradient loop keeps its single one exact.
        const double hk = Uniform ? uniform.h : h[k];
        const double a = r, b = pair_terms::viscosity_softened_r2(r2[k], hk),
                     c = rho[i] + rho[j[k]];
        const double inv_abc = 1.0 / (a * b * c);
        const double inv_r = inv_abc * (b * c);
        f[k] = slope_factor * Kernel::shape_slope(q) * inv_r;
        inv_r2[k] = inv_r * inv_r;
        w[k] = Kernel::shape(q);
        mu_factor[k] = hk * (inv_abc * (a * c));
        inv_rho[k] = 2.0 * (inv_abc * (a * b));
      } else {
        f[k] = slope_factor * Kernel::shape_slope(q) / r;
        if constexpr (Shape) w[k] = Kernel::shape(q);
      }
    }
  }
};

/// The means of the mean-free artificial stress, once the owned particles'
/// are summed (scratch.stress_mean): a ghost's is its source's (a scalar of
/// the neighbourhood, mirror-invariant), a remote ghost's its owner's, sent
/// by PairScratch::remote_values once this rank's halo has come (`arrived`;
/// the exchange may not start while a refresh is on its way).
void share_stress_means(const ParticleStore& s, PairScratch& scratch, bool arrived) {
  const std::size_t n = s.owned(), total = s.size();
  double* ws = scratch.stress_mean.data();
#pragma omp parallel for schedule(static)
  for (std::size_t g = n; g < total; ++g) {
    const std::uint32_t source = s.ghost_link[g - n].source;
    if (source != remote_source) ws[g] = ws[source];
  }
  if (!scratch.remote_values) return;
  if (!arrived && scratch.halo.arrive) scratch.halo.arrive();
  scratch.remote_values(scratch.stress_mean);
}

/// A rank of a distributed run that owns no particle still takes part in
/// the exchange of the means (collective), or the others would wait; its
/// halo refresh comes first, as on the others.
void share_no_stress_means(const ParticleStore& s, PairScratch& scratch) {
  scratch.stress_mean.assign(s.size(), 0.0);
  share_stress_means(s, scratch, false);
}

/// The gradient loop. With `Mean` (the mean-free artificial stress) it also
/// sums each particle's <f^n>_i (compute_artificial_stress_mean,
/// sph/operators.hpp) from the same pairs at the same positions, into
/// scratch.stress_mean, for the force loop of the same step: the mean's
/// denominator sum_j V_j (x_j - x_i) . (-grad_i W_ij) is the trace of M_i,
/// so only the numerator is added, one product a pair (docs/numerics.md).
template <class Kernel, bool Uniform, bool Mean>
std::size_t gradient_impl(ParticleStore& s, const NeighbourList& body, const SphSettings& settings,
                          PairScratch& scratch) {
  const std::size_t n = s.owned(), total = s.size();
  scratch.stress_mean_ready = Mean;
  if constexpr (Mean) scratch.stress_mean.resize(total);
  if (n == 0) {
    if constexpr (Mean) share_no_stress_means(s, scratch);
    return 0;
  }
  require_loop_input(body, "velocity_gradient_loop", total);
  auto& volume = scratch.volume;
  volume.resize(total);
  auto& moment = scratch.stress_over_rho2;  // M_i, until the force loop needs the array
  moment.resize(total);
  auto& sched = scratch.schedule;
  sched.prepare(body, n, omp_get_max_threads());
  RemoteRows& remote = scratch.remote_rows;
  remote.prepare(body, n, s.remote_ghosts_begin(), total);
  // (The remote ghosts' volumes once their values have come: RemoteRows.)
  const std::size_t local = remote.first_remote;
#pragma omp parallel for schedule(static)
  for (std::size_t j = 0; j < local; ++j) volume[j] = s.mass[j] / s.density[j];

  const bool continuity = settings.density == DensityForm::continuity;
  const PairKernel uniform_kernel = PairKernel::of<Kernel>(s.smoothing[0]);
  const Vec3* pos = s.position.data();
  const Vec3* vel = s.velocity.data();
  const double* hs = s.smoothing.data();
  const double* mass = s.mass.data();
  const double* vol = volume.data();
  const PairCuts cuts = pair_cuts(s, scratch.cut_open_pairs);
  const std::uint32_t* index = body.index.data();
  const std::uint32_t* offset = body.offset.data();
  // The sums, written in place: G_i into velocity_gradient, M_i into the
  // scratch, the continuity sum into density_rate; each particle finished
  // (L = G M^-1) in the range that completes its sums.
  Mat3* gs = s.velocity_gradient.data();
  Sym3* ms = moment.data();
  double* ds = s.density_rate.data();
  // The mean's numerator, then <f^n>_i itself once the row is finished.
  double* ws = Mean ? scratch.stress_mean.data() : nullptr;
  const bool fourth = settings.artificial_stress_exponent == 4.0;
  const double exponent = settings.artificial_stress_exponent;
  const double uniform_inv_wdp = 1.0 / Kernel::shape(s.spacing[0] * uniform_kernel.inv_h);
  const double* dps = s.spacing.data();
  // Which entries lie within the support, for the force loop that follows
  // at the same positions (PairSource::gradient); for no list until they
  // are all written.
  SupportBits& support = scratch.support;
  support.list = nullptr;
  support.bits.resize(SupportBits::bytes_for(offset, n));
  std::uint8_t* support_bits = support.bits.data();
  // Where each row's head ends (RemoteRows): the row's end alone.
  const std::uint32_t* stop = remote.split() ? remote.stop.data() : offset + 1;
  const std::uint32_t* tail_rows = remote.rows.data();
  const std::size_t tails = remote.rows.size();
  const int phases = remote.split() ? 2 : 1;
  const HaloArrival& halo = scratch.halo;
  const std::size_t ranges = sched.ranges();
  std::size_t fallbacks = 0;
  sched.start();
#pragma omp parallel reduction(+ : fallbacks)
  {
    const auto thread = static_cast<std::size_t>(omp_get_thread_num());
    RowPairs rp(sched, thread);
    // Phase 0, the rows' heads: the even ranges, then the odd ones
    // (SymmetricSchedule::take). Phase 1 (a distributed run), once the
    // remote ghosts have their values: the rows' tails, an even share of
    // them a thread; each adds to its own row only. (A range's work written
    // as a lambda was slower, 7.5 against 6.1 ms on one thread on
    // iso-plate: presumably its captured references make every pointer a
    // reload after each store to the sums.)
    for (int phase = 0; phase < phases; ++phase) {
      if (phase == 1) {
        await_halo(halo, true);
#pragma omp for schedule(static)
        for (std::size_t j = local; j < total; ++j) volume[j] = s.mass[j] / s.density[j];
      }
      RowTask task;
      for (std::size_t taken = 0; task.take(phase, sched, tails, taken); ++taken) {
        const std::size_t t = task.range, b = task.begin, e = task.end;
        if (phase == 0) {
          // Range t's pairs; then the particles whose sums are complete.
          const std::size_t next_end = sched.begin[std::min(t + 2, ranges)];
          if (t % 2 == 0) {
            // This range's particles and the next one's take sums from its
            // pairs first (the next range runs after it).
            for (std::size_t i = b; i < next_end; ++i) {
              gs[i] = Mat3{};
              ms[i] = Sym3{};
              ds[i] = 0.0;
              if constexpr (Mean) ws[i] = 0.0;
            }
          }
          if (thread == 0 && halo.progress) halo.progress();
        }
        for (std::size_t q = b; q < e; ++q) {
          const std::size_t i = phase == 0 ? q : tail_rows[q];
          if (phase == 1 && q + tail_prefetch < e) {
            const std::size_t f = tail_rows[q + tail_prefetch];
            prefetch(f, pos, vel, vol, mass, gs, ms, ds);
            __builtin_prefetch(reinterpret_cast<const char*>(gs + f) + 64);  // (72 bytes)
            __builtin_prefetch(index + stop[f]);
          }
          const Vec3 vi = vel[i];
          const double vol_i = vol[i], mass_i = mass[i];
          // G_i (nine sums), the symmetric M_i (six) and the continuity sum.
          double g00 = 0, g01 = 0, g02 = 0, g10 = 0, g11 = 0, g12 = 0, g20 = 0, g21 = 0, g22 = 0;
          double m00 = 0, m01 = 0, m02 = 0, m11 = 0, m12 = 0, m22 = 0, div = 0;
          constexpr Packing record = Packing::test_and_record;
          const Entries piece = phase == 0 ? row_head(record, i, offset, stop, support_bits)
                                           : row_tail(record, i, offset, stop, support_bits);
          rp.template gather<Kernel, Uniform, false, Mean>(
              record, i, piece, Entries{}, index, pos, hs, uniform_kernel, cuts, nullptr, nullptr);
          // The mean's pair products V-less: f_ij^n (x_j - x_i) . (-grad_i W_ij)
          // = f_ij^n (-f r^2), in w (f_ij = W(r) / W(dp), as in the force loop).
          double mw = 0.0;
          if constexpr (Mean) {
            const double dpi = dps[i];
            double* wk = rp.w;
            const double *fk = rp.f, *r2k = rp.r2, *hk = rp.h;
            const std::uint32_t* jk = rp.j;
            auto inv_wdp = [&](std::size_t k) {
              return Uniform ? uniform_inv_wdp
                             : 1.0 / Kernel::shape(pair_terms::mean(dpi, dps[jk[k]]) / hk[k]);
            };
            if (fourth) {
#pragma omp simd
              for (std::size_t k = 0; k < rp.count; ++k)
                wk[k] = pair_terms::artificial_stress_fourth_power(wk[k] * inv_wdp(k)) *
                        (-fk[k] * r2k[k]);
            } else {
              for (std::size_t k = 0; k < rp.count; ++k)
                wk[k] = pair_terms::artificial_stress_power(wk[k] * inv_wdp(k), exponent, false) *
                        (-fk[k] * r2k[k]);
            }
          }
          if (!continuity) {
            // One pair at a time, its sixteen products as four vectors of four
            // lanes: u (x) f d (G's first eight entries) in p0 and p1,
            // -f d (x) d in r (M's xx yy zz yz) and s (M's xz xy, then G's
            // last). The i-side sums are then four multiply-adds, the j-side
            // ones multiply-adds on G_j and M_j in their arrays. Each lane is
            // the scalar form's product and sum, in its order, so the values
            // are the same.
            using simd::Quad;
            const Quad xiv = simd::quad(pos[i]), viv = simd::quad(vel[i]);
            Quad acc0{}, acc1{}, accr{}, accs{};
            for (std::size_t k = 0; k < rp.count; ++k) {
              const std::uint32_t j = rp.j[k];
              // d = x_i - x_j again from the positions (one load; the packed
              // dx, dy, dz are three arrays): the packing's values.
              const Quad xj = simd::quad(pos[j]);
              const Quad d = xiv - xj, nd = xj - xiv;
              const Quad fd = rp.f[k] * d;
              const Quad u = simd::quad(vel[j]) - viv;
              // (Lane 3 of u, d and fd is zero: s's last lane is 0 * 0.)
              const Quad p0 = __builtin_shufflevector(u, u, 0, 0, 0, 1) *
                              __builtin_shufflevector(fd, fd, 0, 1, 2, 0);
              const Quad p1 = __builtin_shufflevector(u, u, 1, 1, 2, 2) *
                              __builtin_shufflevector(fd, fd, 1, 2, 0, 1);
              const Quad r = __builtin_shufflevector(fd, fd, 0, 1, 2, 1) *
                             __builtin_shufflevector(nd, nd, 0, 1, 2, 2);
              const Quad q = __builtin_shufflevector(fd, u, 0, 0, 6, 3) *
                             __builtin_shufflevector(nd, fd, 2, 1, 6, 3);
              const double wj = vol[j];
              acc0 += wj * p0;
              acc1 += wj * p1;
              accr += wj * r;
              accs += wj * q;
              if constexpr (Mean) mw += wj * rp.w[k];
              if (j >= n) continue;  // a ghost carries no sums
              if constexpr (Mean) ws[j] += vol_i * rp.w[k];
              // Four-lane accesses: an eight-lane one to a 72-byte Mat3 would
              // nearly always straddle two cache lines.
              double* gj = &gs[j].m[0][0];
              double* mj = &ms[j].xx;
              simd::store(gj, simd::load(gj) + vol_i * p0);
              simd::store(gj + 4, simd::load(gj + 4) + vol_i * p1);
              simd::store(mj, simd::load(mj) + vol_i * r);
              mj[4] += vol_i * q[0];
              mj[5] += vol_i * q[1];
              gj[8] += vol_i * q[2];
            }
            double* gi = &gs[i].m[0][0];
            double* mi = &ms[i].xx;
            simd::store(gi, simd::load(gi) + acc0);
            simd::store(gi + 4, simd::load(gi + 4) + acc1);
            simd::store(mi, simd::load(mi) + accr);
            mi[4] += accs[0];
            mi[5] += accs[1];
            gi[8] += accs[2];
            if constexpr (Mean) ws[i] += mw;
            continue;
          }
          for (std::size_t k = 0; k < rp.count; ++k) {
            const std::uint32_t j = rp.j[k];
            const double dx = rp.dx[k], dy = rp.dy[k], dz = rp.dz[k];
            // grad_i W_ij = f (x_i - x_j) = -grad_j W_ji
            const double f = rp.f[k];
            const double ux = vel[j].x - vi.x, uy = vel[j].y - vi.y, uz = vel[j].z - vi.z;
            // The pair's products, shared by both particles: with u = v_j - v_i
            // and d = x_i - x_j, G_i += V_j f u (x) d and G_j += V_i f u (x) d
            // (both u and d change sign for j); M_i -= V_j f d (x) d, M_j the
            // same with V_i; the continuity sums -m f u . d likewise.
            const double fx = f * dx, fy = f * dy, fz = f * dz;
            const double p00 = ux * fx, p01 = ux * fy, p02 = ux * fz;
            const double p10 = uy * fx, p11 = uy * fy, p12 = uy * fz;
            const double p20 = uz * fx, p21 = uz * fy, p22 = uz * fz;
            const double q00 = fx * dx, q01 = fx * dy, q02 = fx * dz;
            const double q11 = fy * dy, q12 = fy * dz, q22 = fz * dz;
            const double c = p00 + p11 + p22;  // f u . d
            const double wj = vol[j];
            g00 += wj * p00;
            g01 += wj * p01;
            g02 += wj * p02;
            g10 += wj * p10;
            g11 += wj * p11;
            g12 += wj * p12;
            g20 += wj * p20;
            g21 += wj * p21;
            g22 += wj * p22;
            m00 -= wj * q00;
            m01 -= wj * q01;
            m02 -= wj * q02;
            m11 -= wj * q11;
            m12 -= wj * q12;
            m22 -= wj * q22;
            if (continuity) div -= mass[j] * c;
            if constexpr (Mean) mw += wj * rp.w[k];
            if (j >= n) continue;  // a ghost carries no sums
            if constexpr (Mean) ws[j] += vol_i * rp.w[k];
            double* gj = &gs[j].m[0][0];
            double* mj = &ms[j].xx;
            gj[0] += vol_i * p00;
            gj[1] += vol_i * p01;
            gj[2] += vol_i * p02;
            gj[3] += vol_i * p10;
            gj[4] += vol_i * p11;
            gj[5] += vol_i * p12;
            gj[6] += vol_i * p20;
            gj[7] += vol_i * p21;
            gj[8] += vol_i * p22;
            // Sym3 order: xx, yy, zz, yz, xz, xy
            mj[0] -= vol_i * q00;
            mj[1] -= vol_i * q11;
            mj[2] -= vol_i * q22;
            mj[3] -= vol_i * q12;
            mj[4] -= vol_i * q02;
            mj[5] -= vol_i * q01;
            if (continuity) ds[j] -= mass_i * c;
          }
          double* gi = &gs[i].m[0][0];
          gi[0] += g00;
          gi[1] += g01;
          gi[2] += g02;
          gi[3] += g10;
          gi[4] += g11;
          gi[5] += g12;
          gi[6] += g20;
          gi[7] += g21;
          gi[8] += g22;
          Sym3& mi = ms[i];
          mi.xx += m00;
          mi.yy += m11;
          mi.zz += m22;
          mi.yz += m12;
          mi.xz += m02;
          mi.xy += m01;
          ds[i] += div;
          if constexpr (Mean) ws[i] += mw;
        }
        // L = G M^-1 of the particles whose sums are complete.
        auto finish = [&](std::size_t i) {
          const Sym3& m = ms[i];
          Mat3 mm;
          mm.m = {{{m.xx, m.xy, m.xz}, {m.xy, m.yy, m.yz}, {m.xz, m.yz, m.zz}}};
          fallbacks += finish_velocity_gradient(s, i, gs[i], mm, ds[i], settings);
          if constexpr (Mean) {
            const double norm = m.xx + m.yy + m.zz;  // sum_j V_j (x_j - x_i) . (-grad_i W_ij)
            ws[i] = norm > 0.0 ? ws[i] / norm : 0.0;
          }
        };
        if (phase == 1) {
          for (std::size_t q = b; q < e; ++q) finish(tail_rows[q]);
          continue;
        }
        // An odd range's particles, and the next range's, have all their sums
        // now (the next's own pairs are done: take waited for them); the first
        // range's take sums from no other range. A row with a tail waits for it.
        if (t % 2 == 1 || t == 0) {
          const std::size_t end = t % 2 == 1 ? sched.begin[std::min(t + 2, ranges)] : e;
          for (std::size_t i = b; i < end; ++i)
            if (stop[i] == offset[i + 1]) finish(i);
        }
        sched.finish(t);
      }
    }
  }
  // (A split list's halo came before the rows' tails.)
  if constexpr (Mean) share_stress_means(s, scratch, remote.split());
  support.made_for(body, n, total, Kernel::support, Uniform);
  return fallbacks;
}

/// <f^n>_i of the mean-free artificial stress (compute_artificial_stress_mean,
/// sph/operators.hpp) over the half list, into scratch.stress_mean (owned
/// particles and ghosts): each pair's two terms added to both particles, in
/// the force loop's schedule (so the sums do not depend on the threads'
/// timing). Only where R_i or R_j is not zero: the mean of a particle with
/// R = 0 is never read, and every pair of one with R != 0 is summed.
template <class Kernel, bool Uniform, bool FourthPower>
void artificial_stress_mean_impl(const ParticleStore& s, const NeighbourList& body,
                                 const SphSettings& settings, PairScratch& scratch,
                                 Packing packing) {
  const std::size_t n = s.owned(), total = s.size();
  auto& sched = scratch.schedule;
  auto& volume = scratch.volume;
  volume.resize(total);
  auto& weighted = scratch.stress_mean;
  weighted.resize(total);
  auto& plain = scratch.stress_mean_norm;
  plain.resize(n);
#pragma omp parallel for schedule(static)
  for (std::size_t j = 0; j < total; ++j) volume[j] = s.mass[j] / s.density[j];
  const double exponent = settings.artificial_stress_exponent;
  const PairKernel uniform_kernel = PairKernel::of<Kernel>(s.smoothing[0]);
  const double uniform_inv_wdp = 1.0 / Kernel::shape(s.spacing[0] * uniform_kernel.inv_h);
  const Vec3* pos = s.position.data();
  const double* hs = s.smoothing.data();
  const double* dps = s.spacing.data();
  const double* vol = volume.data();
  const Sym3* rs = s.artificial_stress.data();
  const PairCuts cuts = pair_cuts(s, scratch.cut_open_pairs);
  const std::uint32_t* index = body.index.data();
  const std::uint32_t* offset = body.offset.data();
  double* ws = weighted.data();
  double* ps = plain.data();
  std::uint8_t* support_bits = scratch.support.bits.data();
  // Whole rows, head and tail: the remote ghosts have their values already
  // (force_impl).
  const RemoteRows& remote = scratch.remote_rows;
  const std::uint32_t* stop = remote.split() ? remote.stop.data() : offset + 1;
  const std::size_t ranges = sched.ranges();
  sched.start();
#pragma omp parallel
  {
    RowPairs rp(sched, static_cast<std::size_t>(omp_get_thread_num()));
    for (std::size_t t; (t = sched.take()) != SymmetricSchedule::none;) {
      const std::size_t b = sched.begin[t], e = sched.begin[t + 1];
      const std::size_t next_end = sched.begin[std::min(t + 2, ranges)];
      if (t % 2 == 0) {
        for (std::size_t i = b; i < next_end; ++i) ws[i] = ps[i] = 0.0;
      }
      for (std::size_t i = b; i < e; ++i) {
        const bool ti = nonzero(rs[i]);
        const double vol_i = vol[i], dpi = dps[i];
        rp.template gather<Kernel, Uniform, false>(
            packing, i, row_head(packing, i, offset, stop, support_bits),
            row_tail(packing, i, offset, stop, support_bits), index, pos, hs, uniform_kernel, cuts,
            nullptr, nullptr);
        double wi = 0.0, pi = 0.0;
        for (std::size_t k = 0; k < rp.count; ++k) {
          const std::uint32_t j = rp.j[k];
          if (!ti && !nonzero(rs[j])) continue;
          const double hk = Uniform ? uniform_kernel.h : rp.h[k];
          const double inv_h = Uniform ? uniform_kernel.inv_h : 1.0 / hk;
          const double inv_wdp = Uniform
                                     ? uniform_inv_wdp
                                     : 1.0 / Kernel::shape(pair_terms::mean(dpi, dps[j]) * inv_h);
          const double w = Kernel::shape(std::sqrt(rp.r2[k]) * inv_h) * inv_wdp;
          const double fn = FourthPower ? pair_terms::artificial_stress_fourth_power(w)
                                        : pair_terms::artificial_stress_power(w, exponent, false);
          // (x_j - x_i) . (-grad_i W_ij) = -f r^2 (grad_i W_ij = f (x_i - x_j))
          const double g = -rp.f[k] * rp.r2[k];
          wi += vol[j] * (fn * g);
          pi += vol[j] * g;
          if (j >= n) continue;  // a ghost carries no sums
          ws[j] += vol_i * (fn * g);
          ps[j] += vol_i * g;
        }
        ws[i] += wi;
        ps[i] += pi;
      }
      sched.finish(t);
    }
  }
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) ws[i] = ps[i] > 0.0 ? ws[i] / ps[i] : 0.0;
  share_stress_means(s, scratch, true);  // (force_impl waited for the halo)
}

/// A particle's part of the corrected momentum's bracket: the mean-free
/// artificial stress alone, -<f^n> R (its stress is in P, FlatMat3 below),
/// formed as +0 plus the product, as the standard pass's sigma / rho^2 shift
/// is (force_impl's factors): the pass forms it from the R and the mean it
/// loads, 7 values a pair where a stored bracket part and R are 12.
inline Sym3 corrected_bracket_part(double mean, const Sym3& r) {
  const double m = -mean;
  return {0.0 + m * r.xx, 0.0 + m * r.yy, 0.0 + m * r.zz,
          0.0 + m * r.yz, 0.0 + m * r.xz, 0.0 + m * r.xy};
}

/// Particle j's Mat3 of an array of them, read as pair_terms' p(r, c) from
/// the array's values as one run of doubles, value (9 j + 3 r + c): GCC 12
/// forms no gather from std::array's element references at a stride of 72
/// bytes (the corrected momentum's force pass stayed scalar: 60 ms a step on
/// the paper case), and does from these (50 ms).
struct FlatMat3 {
  const double* p;
  std::size_t first;  ///< the index of the matrix's first value in p
  [[gnu::always_inline]] double operator()(std::size_t r, std::size_t c) const {
    return p[first + 3 * r + c];
  }
};
static_assert(sizeof(Mat3) == 9 * sizeof(double) && std::is_standard_layout_v<Mat3>,
              "a Mat3 is its nine values, row by row");

template <class Kernel, bool Uniform, bool FourthPower>
void force_impl(ParticleStore& s, const NeighbourList& body, const SphSettings& settings,
                PairScratch& scratch, Packing packing, bool means_summed) {
  const std::size_t n = s.owned(), total = s.size();
  // The mean-free artificial stress's <f^n>_i: the gradient loop's of this
  // step (`means_summed`), or summed here first.
  const bool sum_means = artificial_stress_mean_free(settings) && !means_summed;
  if (n == 0) {
    if (sum_means) share_no_stress_means(s, scratch);
    return;
  }
  require_loop_input(body, "force_loop", total);
  auto& a = scratch.stress_over_rho2;
  a.resize(total);
  auto& sched = scratch.schedule;
  sched.prepare(body, n, omp_get_max_threads());
  RemoteRows& remote = scratch.remote_rows;
  remote.prepare(body, n, s.remote_ghosts_begin(), total);
  const HaloArrival& halo = scratch.halo;
  // The mean-free pair term (R_i + R_j)(f^n - <f^n>) is Monaghan's plus
  // -(<f^n>_i R_i + <f^n>_j R_j): a shift of each particle's sigma / rho^2,
  // so the loop below is the same for both forms (and the energy rate, the
  // same bracket, stays consistent with the momentum).
  const bool mean_free = artificial_stress_mean_free(settings);
  // The means' loop reads whole rows, and their remote neighbours' means
  // are exchanged midway: it waits for the remote ghosts' values first.
  bool arrived = !remote.split();
  if (sum_means) {
    if (!arrived && halo.arrive) halo.arrive();
    arrived = true;
    artificial_stress_mean_impl<Kernel, Uniform, FourthPower>(s, body, settings, scratch, packing);
  }
  const double* mean = scratch.stress_mean.data();
  // The corrected momentum equation (sph.momentum = corrected): each
  // particle's stress as P = sigma M^-T / rho, the bracket's symmetric part
  // then the artificial terms alone.
  const bool corrected = settings.momentum == MomentumForm::corrected;
  if (corrected && s.gradient_correction.size() < total)
    throw std::logic_error("force_loop: the gradient correction is not there for every particle");
  auto& corrected_stress = scratch.corrected_stress;
  if (corrected) corrected_stress.resize(total);
  const Mat3* gcs = corrected ? s.gradient_correction.data() : nullptr;
  // sigma_j / rho_j^2 of the particles whose values are here (the remote
  // ghosts' once they have come).
  auto factors = [&](std::size_t j) {
    const double inv_rho = 1.0 / s.density[j];
    if (corrected) {
      // (Its a_j, the mean-free term alone, the pass forms: corrected_bracket_part.)
      corrected_stress[j] = pair_terms::corrected_stress(s.stress[j], gcs[j], inv_rho);
      return;
    }
    a[j] = (inv_rho * inv_rho) * s.stress[j];
    if (mean_free) a[j] += (-mean[j]) * s.artificial_stress[j];
  };
  const std::size_t local = arrived ? total : remote.first_remote;
#pragma omp parallel for schedule(static)
  for (std::size_t j = 0; j < local; ++j) factors(j);

  const double alpha = settings.viscosity_alpha, beta = settings.viscosity_beta;
  const bool use_r = settings.artificial_stress && settings.artificial_stress_epsilon != 0.0;
  const double r_on = use_r ? 1.0 : 0.0;
  const double exponent = settings.artificial_stress_exponent;
  const EnergyForm energy = settings.energy;
  const bool balsara = settings.viscosity_switch == ViscositySwitch::balsara;
  if (balsara && s.viscosity_switch.size() < total)
    throw std::logic_error("force_loop: the Balsara switch is not computed for every particle");
  // (Its pass has the pair energy form: the case reader refuses the others.)
  if (balsara && energy != EnergyForm::pair)
    throw std::logic_error("force_loop: the Balsara switch runs with the pair energy form only");
  if (corrected && energy != EnergyForm::strain_rate)
    throw std::logic_error(
        "force_loop: the corrected momentum runs with the strain_rate form only");
  const double* sws = balsara ? s.viscosity_switch.data() : nullptr;
  const PairKernel uniform_kernel = PairKernel::of<Kernel>(s.smoothing[0]);
  // f_ij = W(r) / W(dp) (Monaghan 2000; Gray, Monaghan & Swift 2001;
  // docs/physics.md 3): the norm / h^3 of both cancel, leaving
  // shape(r / h) / shape(dp / h).
  const double uniform_inv_wdp = 1.0 / Kernel::shape(s.spacing[0] * uniform_kernel.inv_h);
  const Vec3* pos = s.position.data();
  const Vec3* vel = s.velocity.data();
  const double* hs = s.smoothing.data();
  const double* dps = s.spacing.data();
  const double* mass = s.mass.data();
  const double* rho = s.density.data();
  const double* cs = s.sound_speed.data();
  const Vec3* wa = s.wave_axis.data();
  const Sym3* as = a.data();
  const Mat3* ps = corrected ? corrected_stress.data() : nullptr;
  // The corrected pass's bracket parts (corrected_bracket_part), from the
  // means: zeros without the mean-free term.
  if (corrected && !mean_free) scratch.zero_means.assign(total, 0.0);
  const double* means = !corrected ? nullptr : mean_free ? mean : scratch.zero_means.data();
  const Sym3* rs = s.artificial_stress.data();
  const PairCuts cuts = pair_cuts(s, scratch.cut_open_pairs);
  auto& cut_pairs = scratch.cut_pairs;
  const int max_threads = omp_get_max_threads();
  cut_pairs.resize(sched.ranges() + (remote.split() ? static_cast<std::size_t>(max_threads) : 0));
  for (auto& c : cut_pairs) c.clear();
  const std::uint32_t* index = body.index.data();
  const std::uint32_t* offset = body.offset.data();
  Vec3* acc = s.acceleration.data();
  double* des = s.energy_rate.data();
  std::uint8_t* support_bits = scratch.support.bits.data();
  // Where each row's head ends (RemoteRows): the row's end alone.
  const std::uint32_t* stop = remote.split() ? remote.stop.data() : offset + 1;
  const std::uint32_t* tail_rows = remote.rows.data();
  const std::size_t tails = remote.rows.size();
  const int phases = remote.split() ? 2 : 1;
  const std::size_t ranges = sched.ranges();
  sched.start();
#pragma omp parallel
  {
    const auto thread = static_cast<std::size_t>(omp_get_thread_num());
    RowPairs rp(sched, thread);
    // j's energy products: its own in the own_stress form, i's in the others.
    const double* cjs = energy == EnergyForm::own_stress ? rp.cj : rp.c;
    // Phase 0, the rows' heads: the even ranges, then the odd ones
    // (SymmetricSchedule::take). Phase 1 (a distributed run), once the
    // remote ghosts have their values: the rows' tails, an even share of
    // them a thread, each adding to its own row only (gradient_impl).
    for (int phase = 0; phase < phases; ++phase) {
      if (phase == 1) {
        await_halo(halo, !arrived);
        if (!arrived) {
#pragma omp for schedule(static)
          for (std::size_t j = remote.first_remote; j < total; ++j) factors(j);
        }
      }
      RowTask task;
      for (std::size_t taken = 0; task.take(phase, sched, tails, taken); ++taken) {
        const std::size_t t = task.range, b = task.begin, e = task.end;
        // The cut pairs' list: the range's, or the thread's for its tails.
        const std::size_t list = phase == 0 ? t : ranges + thread;
        if (phase == 0) {
          const std::size_t next_end = sched.begin[std::min(t + 2, ranges)];
          if (t % 2 == 0) {
            // This range's particles and the next one's take sums from its
            // pairs first (the next range runs after it).
            for (std::size_t i = b; i < next_end; ++i) {
              acc[i] = Vec3{};
              des[i] = 0.0;
            }
          }
          if (thread == 0 && halo.progress) halo.progress();
        }
        for (std::size_t q = b; q < e; ++q) {
          const std::size_t i = phase == 0 ? q : tail_rows[q];
          if (phase == 1 && q + tail_prefetch < e) {
            const std::size_t f = tail_rows[q + tail_prefetch];
            prefetch(f, pos, vel, dps, mass, wa, cs, as, rs, acc, des);
            __builtin_prefetch(index + stop[f]);
          }
          const Vec3 vi = vel[i];
          const double dpi = dps[i], mass_i = mass[i];
          // c_i^2 - |a_i|^2: the row's part of its directional wave speed.
          const Vec3 ai_axis = wa[i];
          const double bi = pair_terms::wave_speed_base(cs[i], ai_axis);
          const Sym3 ri = rs[i];
          const Sym3 ai = corrected ? corrected_bracket_part(means[i], ri) : as[i];
          const bool ti = nonzero(ri);
          const double sw_i = balsara ? sws[i] : 1.0;
          double ax = 0, ay = 0, az = 0, de = 0;
          const Entries piece = phase == 0 ? row_head(packing, i, offset, stop, support_bits)
                                           : row_tail(packing, i, offset, stop, support_bits);
          rp.template gather<Kernel, Uniform, true>(packing, i, piece, Entries{}, index, pos, hs,
                                                    uniform_kernel, cuts, &cut_pairs[list], rho);
          const std::size_t count = rp.count;
          if (!FourthPower && use_r) {
            // A general exponent: f_ij^n by pow(), for the pairs in tension only
            // (pow has no SIMD form here); the SIMD pass below reads it from w.
            for (std::size_t k = 0; k < count; ++k) {
              if (!ti && !nonzero(rs[rp.j[k]])) continue;
              const double inv_wdp =
                  Uniform ? uniform_inv_wdp
                          : 1.0 / Kernel::shape(pair_terms::mean(dpi, dps[rp.j[k]]) / rp.h[k]);
              rp.w[k] = pair_terms::artificial_stress_power(rp.w[k] * inv_wdp, exponent, false);
            }
          }
          // The pair products as SIMD lanes: nothing here is summed across
          // pairs. The energy form is a constant of the pass (a run-time
          // choice inside it would keep the loop scalar). Always inlined: the
          // pair terms' Vec3 and Sym3 locals are per-lane arrays under `omp
          // simd` until they are scalarised, and GCC's stack-frame limit would
          // otherwise leave the pass a function of its own.
          auto products = [&](auto energy_form, auto switched, auto corrected_form)
              __attribute__((always_inline)) {
            constexpr EnergyForm Form = decltype(energy_form)::value;
            constexpr bool Switched = decltype(switched)::value;
            constexpr bool Corrected = decltype(corrected_form)::value;
            // Row i's P_i and 1 / rho_i, for the corrected pass alone; the
            // P of all (FlatMat3).
            const auto* p_all = reinterpret_cast<const double*>(ps);
            const FlatMat3 pi{p_all, 9 * i};
            double inv_rho_i = 0.0;
            if constexpr (Corrected) inv_rho_i = 1.0 / rho[i];
#pragma omp simd simdlen(8)
            for (std::size_t k = 0; k < count; ++k) {
              // The pair terms of sph/pair_terms.hpp (docs/physics.md 3), as
              // the reference takes them, less the mass weights (below).
              const std::uint32_t j = rp.j[k];
              const Vec3 d{rp.dx[k], rp.dy[k], rp.dz[k]};
              const double f = rp.f[k];  // grad_i W = f d
              const Sym3& rj = rs[j];
              Sym3 a;
              if constexpr (Corrected) {
                // ai + corrected_bracket_part(means[j], rj), component by
                // component: no copy of an aggregate.
                const double mj = -means[j];
                a = {ai.xx + (0.0 + mj * rj.xx), ai.yy + (0.0 + mj * rj.yy),
                     ai.zz + (0.0 + mj * rj.zz), ai.yz + (0.0 + mj * rj.yz),
                     ai.xz + (0.0 + mj * rj.xz), ai.xy + (0.0 + mj * rj.xy)};
              } else {
                a = pair_terms::stress_bracket(ai, as[j]);
              }
              // R_i + R_j is zero for most pairs (both in compression): R is
              // the tensile part of the stress, zero for a particle that has
              // none, and zero everywhere with the term off. Added for every
              // lane, the term is then an exact zero for those pairs, so no
              // lane needs a test of R_j (nor a masked load of it).
              double fr;
              if constexpr (FourthPower) {
                const double inv_wdp =
                    Uniform ? uniform_inv_wdp
                            : 1.0 / Kernel::shape(pair_terms::mean(dpi, dps[j]) / rp.h[k]);
                fr = pair_terms::artificial_stress_fourth_power(rp.w[k] * inv_wdp);
              } else {
                fr = rp.w[k];
              }
              // Off, the term is zero (and R is then, but need not be relied
              // on). A product, not a select: GCC 12 has no AVX2 form of a
              // select on a loop-invariant bool and left the whole pass
              // scalar there. fr is finite and >= 0, so fr * 1 is fr and
              // fr * 0 is +0, the select's bits.
              fr *= r_on;
              pair_terms::add_artificial_stress(a, fr, ri, rj);
              const Vec3 u{vi.x - vel[j].x, vi.y - vel[j].y, vi.z - vel[j].z};  // v_ij
              const double vx = pair_terms::dot(u, d);
              // Monaghan & Gingold 1983 artificial viscosity (docs/physics.md 3), for
              // approaching pairs only: mu = 0, and so visc = 0, where vx >= 0.
              // (mu_ij in the loop's own form: pair_terms.hpp.)
              const double mu = rp.mu_factor[k] * std::min(vx, 0.0);
              // c_ij: the mean of both particles' longitudinal speeds along the
              // pair (bi is i's wave_speed_base, hoisted out of the row).
              const Vec3& aj_axis = wa[j];
              const double adi = pair_terms::dot(ai_axis, d);
              const double adj = pair_terms::dot(aj_axis, d);
              const double bj = pair_terms::wave_speed_base(cs[j], aj_axis);
              const double cij =
                  pair_terms::mean(pair_terms::directional_wave_speed(bi, adi, rp.inv_r2[k]),
                                   pair_terms::directional_wave_speed(bj, adj, rp.inv_r2[k]));
              double visc = pair_terms::monaghan_viscosity(
                  mu, cij, alpha, beta, pair_terms::Reciprocal<double>{rp.inv_rho[k]});
              if constexpr (Switched) visc *= pair_terms::mean(sw_i, sws[j]);
              pair_terms::subtract_viscosity(a, visc);
              // T = [..] . grad_i W_ij: particle i gains m_j T, particle j loses
              // m_i T (grad_j W_ji = -grad_i W_ij, and the bracket is symmetric).
              const Vec3 g{f * d.x, f * d.y, f * d.z};
              Vec3 t = pair_terms::bracket_times_gradient(a, g);
              // (With the corrected form, the bracket's artificial terms alone;
              // their work is taken before the stresses' part joins T. As a
              // scalar, not a copy of t: GCC does not vectorise a loop that
              // copies a per-lane aggregate.)
              [[maybe_unused]] const double artificial_power =
                  Corrected ? -0.5 * pair_terms::pair_power(u, t) : 0.0;
              if constexpr (Corrected) {
                const Vec3 ts = pair_terms::corrected_stress_times_gradient(
                    pi, FlatMat3{p_all, 9 * std::size_t{j}}, g, inv_rho_i, 1.0 / rho[j]);
                t.x += ts.x;
                t.y += ts.y;
                t.z += ts.z;
              }
              rp.tx[k] = t.x;
              rp.ty[k] = t.y;
              rp.tz[k] = t.z;
              // The energy products, weighted by the other's mass: in the pair
              // and strain_rate forms both take the same one (u and grad W
              // both change sign for j); in the own_stress form each its own.
              if constexpr (Corrected) {
                // The artificial terms' work shared as in the pair form; the
                // stresses' is each particle's own sigma : D / rho, which the
                // material update books (the strain_rate form).
                rp.c[k] = artificial_power;
              } else if constexpr (Form == EnergyForm::pair) {
                rp.c[k] = -0.5 * pair_terms::pair_power(u, t);
              } else if constexpr (Form == EnergyForm::own_stress) {
                // Each side's own part of the bracket (pair_terms.hpp): the
                // same u and g serve j, whose u and g both change sign.
                // (Component by component: a copy of the gathered aggregate
                // keeps GCC from vectorising the loop.)
                Sym3 own_i{ai.xx, ai.yy, ai.zz, ai.yz, ai.xz, ai.xy};
                const Sym3& aj = as[j];
                Sym3 own_j{aj.xx, aj.yy, aj.zz, aj.yz, aj.xz, aj.xy};
                pair_terms::add_own_artificial_stress(own_i, fr, ri);
                pair_terms::add_own_artificial_stress(own_j, fr, rj);
                rp.c[k] = pair_terms::own_stress_power(u, own_i, g, visc);
                rp.cj[k] = pair_terms::own_stress_power(u, own_j, g, visc);
              } else {
                rp.c[k] = 0.5 * visc * pair_terms::pair_power(u, g);
              }
            }
          };
          // (The Balsara switch is an option for studies: only the default
          // form gets a pass of its own with it.)
          // The corrected momentum equation runs with the strain_rate form
          // only (the case reader refuses the others).
          if (balsara)
            products(std::integral_constant<EnergyForm, EnergyForm::pair>{}, std::true_type{},
                     std::false_type{});
          else if (corrected)
            products(std::integral_constant<EnergyForm, EnergyForm::strain_rate>{},
                     std::false_type{}, std::true_type{});
          else if (energy == EnergyForm::pair)
            products(std::integral_constant<EnergyForm, EnergyForm::pair>{}, std::false_type{},
                     std::false_type{});
          else if (energy == EnergyForm::own_stress)
            products(std::integral_constant<EnergyForm, EnergyForm::own_stress>{},
                     std::false_type{}, std::false_type{});
          else
            products(std::integral_constant<EnergyForm, EnergyForm::strain_rate>{},
                     std::false_type{}, std::false_type{});
          // The sums, in row order: particle i's in registers, j's in place.
          for (std::size_t k = 0; k < count; ++k) {
            const std::uint32_t j = rp.j[k];
            const double tx = rp.tx[k], ty = rp.ty[k], tz = rp.tz[k], c = rp.c[k];
            const double mj = mass[j];
            ax += mj * tx;
            ay += mj * ty;
            az += mj * tz;
            de += mj * c;
            if (j >= n) continue;  // a ghost carries no sums
            acc[j].x -= mass_i * tx;
            acc[j].y -= mass_i * ty;
            acc[j].z -= mass_i * tz;
            des[j] += mass_i * cjs[k];
          }
          acc[i].x += ax;
          acc[i].y += ay;
          acc[i].z += az;
          des[i] += de;
        }
        if (phase == 0) sched.finish(t);
      }
    }
  }
}

// An odd range's share of the pairs, against an even range's (prepare).
constexpr double short_odd_ranges = 0.5;

}  // namespace

void SymmetricSchedule::prepare(const NeighbourList& l, std::size_t n, int thread_count) {
  const std::size_t threads = static_cast<std::size_t>(std::max(thread_count, 1));
  if (list == &l && generation == l.generation && owned == n && prepared_threads == threads) return;
  list = &l;
  generation = l.generation;
  owned = n;
  prepared_threads = threads;
  // One past the largest owned j of row i (i itself when the row has none).
  // (n fits 32 bits: require_loop_input.)
  row_end.resize(n);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t* r0 = l.index.data() + l.offset[i];
    const std::uint32_t* r1 = l.index.data() + l.offset[i + 1];
    const std::uint32_t* owned_end = std::lower_bound(r0, r1, static_cast<std::uint32_t>(n));
    row_end[i] = owned_end != r0 ? owned_end[-1] + 1 : static_cast<std::uint32_t>(i);
  }
  // Balance the ranges by pairs, with a few pairs' worth for each row's own
  // work (its loads and, in the gradient, the inverse of M_i).
  constexpr std::size_t row_cost = 8;
  auto cost = [&](std::size_t i) { return std::size_t{l.offset[i]} + row_cost * i; };
  // Cut into `count` ranges, each odd one with `odd` times an even one's
  // cost, and find how far each reaches; true when none reaches past the
  // next range.
  auto cut = [&](std::size_t count, double odd) {
    begin.assign(count + 1, n);
    begin[0] = 0;
    const auto weight = [odd](std::size_t t) {
      // (Whole counts: t + 1 over 2 ranges are even, t over 2 odd.)
      const std::size_t evens = (t + 1) / 2, odds = t / 2;
      return double(evens) + odd * double(odds);
    };  // ranges < t
    for (std::size_t t = 1; t < count; ++t) {
      // (Exact for equal ranges: cost(n) t / count is far below 2^53, and its
      // distance from the next integer at least 1 / count.)
      const auto goal = static_cast<std::size_t>(double(cost(n)) * weight(t) / weight(count));
      std::size_t lo = begin[t - 1], hi = n;  // the first i with cost(i) >= goal
      while (lo < hi) {
        const std::size_t mid = lo + (hi - lo) / 2;
        if (cost(mid) < goal)
          lo = mid + 1;
        else
          hi = mid;
      }
      begin[t] = lo;
    }
    reach.assign(count, 0);
    bool apart = true;
    for (std::size_t t = 0; t < count; ++t) {
      const std::size_t e = begin[t + 1];
      std::size_t last = e;
      for (std::size_t i = begin[t]; i < e; ++i) last = std::max(last, std::size_t{row_end[i]});
      reach[t] = last - e;
      if (t + 1 < count && last > begin[t + 2]) apart = false;
    }
    return apart;
  };
  // Sixteen ranges a thread where the rows allow, then fewer; at the least
  // two, which never overlap (the second runs after the first). One thread
  // takes one. More ranges balance better: the last ones taken are short.
  // The odd ranges, taken last, get half an even one's pairs where the
  // reach allows: a thread that finds none left waits for the other's last
  // range, and that wait halves (perf on the paper case, 2 threads: the
  // force loop's threads idle 1.4-1.7 % of it with equal ranges, 1.0 % so).
  auto choose = [&] {
    if (threads == 1) {
      cut(1, 1.0);
      return;
    }
    for (std::size_t k : {16, 12, 8, 6, 4, 3, 2})
      if (cut(k * threads, short_odd_ranges) || cut(k * threads, 1.0)) return;
    for (std::size_t c = threads; c > 2; --c)
      if (cut(c, 1.0)) return;
    cut(2, 1.0);
  };
  choose();
  finished.assign(ranges(), 0);
  epoch = 0;
  longest_row = 0;
  for (std::size_t i = 0; i < n; ++i)
    longest_row = std::max(longest_row, std::size_t{l.offset[i + 1] - l.offset[i]});
  row.resize(threads);
  row_index.resize(threads);
  for (std::size_t t = 0; t < threads; ++t) {
    row[t].resize(RowPairs::fields * row_stride());
    row_index[t].resize(row_stride());
  }
}

void SymmetricSchedule::start() {
  ++epoch;
  next = 0;
}

std::size_t SymmetricSchedule::take() {
  const std::size_t count = ranges(), evens = (count + 1) / 2;
  const std::size_t k = std::atomic_ref<std::size_t>(next).fetch_add(1, std::memory_order_relaxed);
  if (k >= count) return none;
  if (k < evens) return 2 * k;
  const std::size_t t = 2 * (k - evens) + 1;
  // Every even range was taken before this one, so the waits end.
  await(t - 1);
  if (t + 1 < count) await(t + 1);
  return t;
}

void SymmetricSchedule::await(std::size_t t) {
  std::atomic_ref<std::uint64_t> flag(finished[t]);
  for (unsigned spin = 0; flag.load(std::memory_order_acquire) != epoch; ++spin) {
    // Spin a while, then give the core away: the range may be on a thread
    // that shares it (more threads than cores).
    if (spin < 4096) {
#if defined(__x86_64__) || defined(__i386__)
      __builtin_ia32_pause();
#endif
    } else {
      std::this_thread::yield();
    }
  }
}

void SymmetricSchedule::finish(std::size_t t) {
  std::atomic_ref<std::uint64_t>(finished[t]).store(epoch, std::memory_order_release);
}

std::size_t SymmetricSchedule::bytes() const {
  std::size_t b = (begin.capacity() + reach.capacity()) * sizeof(std::size_t) +
                  finished.capacity() * sizeof(std::uint64_t) +
                  row_end.capacity() * sizeof(std::uint32_t);
  for (const auto& r : row) b += r.capacity() * sizeof(double);
  for (const auto& r : row_index) b += r.capacity() * sizeof(std::uint32_t);
  return b;
}

void RemoteRows::prepare(const NeighbourList& l, std::size_t n, std::size_t first_remote_ghost,
                         std::size_t total) {
  if (list_ == &l && generation_ == l.generation && owned_ == n && total_ == total &&
      first_remote == first_remote_ghost)
    return;
  list_ = &l;
  generation_ = l.generation;
  owned_ = n;
  total_ = total;
  first_remote = first_remote_ghost;
  stop.clear();
  rows.clear();
  if (!split()) return;
  stop.resize(n);
  const auto first = static_cast<std::uint32_t>(first_remote);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t* r0 = l.index.data() + l.offset[i];
    const std::uint32_t* r1 = l.index.data() + l.offset[i + 1];
    stop[i] = static_cast<std::uint32_t>(std::lower_bound(r0, r1, first) - l.index.data());
  }
  for (std::size_t i = 0; i < n; ++i)
    if (stop[i] != l.offset[i + 1]) rows.push_back(static_cast<std::uint32_t>(i));
}

bool uniform_resolution(const ParticleStore& s) {
  for (std::size_t i = 1; i < s.size(); ++i)
    if (s.smoothing[i] != s.smoothing[0] || s.spacing[i] != s.spacing[0]) return false;
  return true;
}

template <class Kernel>
std::size_t velocity_gradient_loop(ParticleStore& s, const NeighbourList& body,
                                   const SphSettings& settings, bool uniform,
                                   PairScratch& scratch) {
  if (artificial_stress_mean_free(settings))
    return uniform ? gradient_impl<Kernel, true, true>(s, body, settings, scratch)
                   : gradient_impl<Kernel, false, true>(s, body, settings, scratch);
  return uniform ? gradient_impl<Kernel, true, false>(s, body, settings, scratch)
                 : gradient_impl<Kernel, false, false>(s, body, settings, scratch);
}

template <class Kernel>
void force_loop(ParticleStore& s, const NeighbourList& body, const SphSettings& settings,
                bool uniform, PairScratch& scratch, PairSource pairs) {
  // The gradient loop's record, where it is for this list and these
  // particles, kernel and resolution path.
  const Packing packing =
      pairs == PairSource::gradient &&
              scratch.support.is_for(body, s.owned(), s.size(), Kernel::support, uniform)
          ? Packing::recorded
          : Packing::test;
  // The gradient loop's means, where it summed them (PairSource::gradient:
  // at these positions; the same on every rank of a distributed run, whose
  // exchange of the means is collective).
  const bool means = pairs == PairSource::gradient && scratch.stress_mean_ready;
  // The default n = 4 is two squares in the SIMD pass, without pow().
  const bool fourth = settings.artificial_stress_exponent == 4.0;
  if (uniform) {
    if (fourth)
      force_impl<Kernel, true, true>(s, body, settings, scratch, packing, means);
    else
      force_impl<Kernel, true, false>(s, body, settings, scratch, packing, means);
  } else {
    if (fourth)
      force_impl<Kernel, false, true>(s, body, settings, scratch, packing, means);
    else
      force_impl<Kernel, false, false>(s, body, settings, scratch, packing, means);
  }
}

template std::size_t velocity_gradient_loop<CubicSplineKernel>(ParticleStore&, const NeighbourList&,
                                                               const SphSettings&, bool,
                                                               PairScratch&);
template std::size_t velocity_gradient_loop<WendlandC2Kernel>(ParticleStore&, const NeighbourList&,
                                                              const SphSettings&, bool,
                                                              PairScratch&);
template void force_loop<CubicSplineKernel>(ParticleStore&, const NeighbourList&,
                                            const SphSettings&, bool, PairScratch&, PairSource);
template void force_loop<WendlandC2Kernel>(ParticleStore&, const NeighbourList&, const SphSettings&,
                                           bool, PairScratch&, PairSource);

}  // namespace lamina
