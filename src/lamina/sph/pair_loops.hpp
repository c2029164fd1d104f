#pragma once
/// The optimised pair loops the solver runs: the same sums as the reference
/// operators of sph/operators.hpp (docs/physics.md 3), arranged for speed
/// (docs/performance.md):
///   - symmetric: they read a half list (NeighbourList::half), evaluate each
///     pair once and add its share to both particles (for the gradient the
///     same product scaled by V_j and by V_i, for the force equal and
///     opposite), which halves the pair work;
///   - per-particle factors (V_j = m_j / rho_j, sigma_j / rho_j^2) computed once
///     per step for owned particles and ghosts, not once per pair;
///   - listed pairs beyond the support rejected on r^2, before the square root;
///   - the kernel written in q = r / h with the powers of h hoisted, and, when
///     every particle has the same h and dp (one lattice spacing, the usual
///     case), h, 1 / h and W(dp) constant for the whole loop;
///   - the symmetric M_i accumulated as six sums, not nine;
///   - each row's pairs packed first into short arrays, and the kernel and
///     the force loop's pair products computed over them as SIMD lanes; the
///     packing goes as many list entries at a time as the target has lanes
///     of double (sph/simd.hpp: two with NEON, four with AVX2, eight with
///     AVX-512, from one source), and the gradient's sixteen products of a
///     pair are the lanes of four four-lane vectors.
/// Threads: the owned particles are cut into contiguous ranges of rows, up
/// to sixteen per thread, balanced by pairs, none reaching past the next
/// (SymmetricSchedule). The even ranges run first, taken by the threads as
/// they come free, each adding its pairs' shares to its own particles and
/// to the next range's; then the odd ones, each once the even ranges on
/// either side of it are done. No two threads write
/// one value and the sums are taken in one fixed order, so results are
/// deterministic for a fixed thread count (they differ in the last bits
/// between thread counts). In a distributed run the rows' tails of remote
/// ghosts follow once their values have come (RemoteRows), each thread
/// summing a fixed share of those rows into their own particles.
/// The reference operators stay as the readable statement of the equations;
/// both evaluate a pair's momentum, energy, viscosity and artificial-stress
/// terms with the functions of sph/pair_terms.hpp, and
/// tests/unit/test_pair_loops.cpp checks both agree to round-off.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "lamina/core/case.hpp"
#include "lamina/core/tensor.hpp"
#include "lamina/neighbours/neighbour_list.hpp"
#include "lamina/particles/store.hpp"

namespace lamina {

/// How the symmetric loops share the rows of a half list among threads:
/// range t is rows [begin[t], begin[t+1]), and its pairs reach `reach[t]`
/// owned particles past its end. The ranges are cut so that no range's pairs
/// reach past the next range (reach[t] <= rows of t + 1). Then the even
/// ranges can run at the same time, each adding its pairs' shares to its own
/// particles and to the next range's, and an odd range once the even ones
/// on either side of it are done: no two threads ever write one value, and
/// no buffer is needed between ranges.
/// Derived from the list and the thread count, and rederived when either
/// changes.
struct SymmetricSchedule {
  std::uint64_t generation = 0;
  const NeighbourList* list = nullptr;
  std::size_t owned = 0;
  std::vector<std::size_t> begin;
  std::vector<std::size_t> reach;
  std::size_t longest_row = 0;
  /// Room past a row's last pair that packing may write into (simd::width
  /// at a time, at most eight).
  static constexpr std::size_t row_slack = 8;
  /// Doubles from one row array to the next: the longest row and the slack.
  std::size_t row_stride() const { return longest_row + row_slack; }
  /// Per thread: the pairs of the row in hand that lie within the support,
  /// gathered so that their square roots and divisions run as SIMD lanes.
  std::vector<std::vector<double>> row;
  std::vector<std::vector<std::uint32_t>> row_index;

  std::size_t prepared_threads = 0;

  std::size_t ranges() const { return reach.size(); }

  /// The ranges of one loop call, as the threads take them: start() before
  /// the parallel region; then each thread calls take() until it returns
  /// `none`, and finish(t) after range t. take() hands out the even ranges,
  /// then the odd ones, each odd one only once the even ranges beside it
  /// are finished (it writes into the next one's particles, and the one
  /// before it into its own). One counter hands them out in that order, so
  /// an odd range waits only on ranges already taken, and threads that
  /// finish early go on to the odd ranges without a barrier between.
  static constexpr std::size_t none = static_cast<std::size_t>(-1);
  void start();
  std::size_t take();
  void finish(std::size_t t);
  /// Recompute for `list` (a half list over `owned` particles) and a thread
  /// count, unless it is already for them. The ranges: up to sixteen per
  /// thread, taken dynamically, so that a thread whose rows cost more
  /// (tension, contact) or whose core is slower does not hold the others
  /// up; fewer where ranges that small would reach past the next one (a
  /// list whose j lie far from i: a small or badly ordered set of
  /// particles), down to two (or one, on one thread). Each odd range (they
  /// are taken last) has half an even one's pairs where the reach allows, so
  /// that the last ranges, which a free thread waits for, are short.
  /// They, and so the order of every sum, depend on the list and the thread
  /// count only.
  void prepare(const NeighbourList& list, std::size_t owned, int threads);
  std::size_t bytes() const;

 private:
  /// Per range, the loop call (epoch) in which it was last finished.
  std::vector<std::uint64_t> finished;
  std::uint64_t epoch = 0;
  std::size_t next = 0;  ///< the next of the call's ranges to hand out
  /// Per owned row, one past its largest owned j (the row itself if none):
  /// kept between rebuilds so that trying several cuts allocates nothing.
  std::vector<std::uint32_t> row_end;
  void await(std::size_t t);
};

/// Which of a row's listed entries the velocity-gradient loop found within
/// the support (0 < r < 2 h_ij, before any interface cut): one bit an entry,
/// each row starting on a byte of its own, so that no two threads write
/// one byte. The force loop of the same step, at the same positions, takes
/// these entries instead of testing every listed one (PairSource::gradient):
/// the skin's entries, about a third of them, are then neither loaded nor
/// tested. Valid for the list, particle counts, kernel support and
/// resolution path it was made for only.
struct SupportBits {
  std::vector<std::uint8_t> bits;
  /// Row i's first byte. A row's entries are kept as up to two pieces, each
  /// from a byte of its own (RemoteRows: the entries of local particles,
  /// then those of remote ghosts), so a row of k entries needs at most
  /// k / 8 + 2 bytes.
  static std::size_t row_byte(const std::uint32_t* offset, std::size_t i) {
    return offset[i] / 8 + 2 * i;
  }
  /// Where the bits of row i's entries from `stop` on begin.
  static std::size_t tail_byte(const std::uint32_t* offset, std::uint32_t stop, std::size_t i) {
    return row_byte(offset, i) + (stop - offset[i] + 7) / 8;
  }
  static std::size_t bytes_for(const std::uint32_t* offset, std::size_t owned) {
    return row_byte(offset, owned) + 1;
  }
  void made_for(const NeighbourList& l, std::size_t owned_count, std::size_t total_count,
                double kernel_support, bool uniform_path) {
    list = &l;
    generation = l.generation;
    owned = owned_count;
    total = total_count;
    support = kernel_support;
    uniform = uniform_path;
  }
  bool is_for(const NeighbourList& l, std::size_t owned_count, std::size_t total_count,
              double kernel_support, bool uniform_path) const {
    return list == &l && generation == l.generation && owned == owned_count &&
           total == total_count && support == kernel_support && uniform == uniform_path;
  }
  /// Until the gradient loop has written them all: for no list.
  const NeighbourList* list = nullptr;

 private:
  std::uint64_t generation = 0;
  std::size_t owned = 0, total = 0;
  double support = 0.0;
  bool uniform = false;
};

/// Where the force loop finds a row's pairs.
enum class PairSource {
  list,      ///< every listed entry, tested against the support
  gradient,  ///< the entries the gradient loop found within it (SupportBits):
             ///< only where the particles have not moved since, as in a step
};

/// A distributed run's rows split where their remote ghosts begin
/// (docs/parallel.md, "overlap"). A row lists its j in increasing order and
/// the remote ghosts come last in the store (remote_ghosts_begin), so a
/// row's remote entries are its tail. The loops sum every row's head
/// (owned particles and mirror ghosts) while the halo messages are on their
/// way, then, once the remote ghosts have their values, the tails: the
/// tails add to their own row only (a ghost carries no sums), so they need
/// no schedule. Empty where the store has no remote ghosts.
struct RemoteRows {
  /// Per owned row: its first entry of a remote ghost (offset[i + 1] if none).
  std::vector<std::uint32_t> stop;
  /// The rows with a remote entry, in increasing order.
  std::vector<std::uint32_t> rows;
  std::size_t first_remote = 0;  ///< the store's remote_ghosts_begin()

  /// Recompute for `list` (over `owned` rows) and the store's first remote
  /// ghost, unless it is already for them.
  void prepare(const NeighbourList& list, std::size_t owned, std::size_t first_remote_ghost,
               std::size_t total);
  /// True when some particle is a remote ghost (the rows are split).
  bool split() const { return first_remote < total_; }
  std::size_t bytes() const { return (stop.capacity() + rows.capacity()) * sizeof(std::uint32_t); }

 private:
  const NeighbourList* list_ = nullptr;
  std::uint64_t generation_ = 0;
  std::size_t owned_ = 0, total_ = 0;
};

/// What a loop calls while the halo messages of a distributed run are on
/// their way (Backend::start_ghost_refresh); empty otherwise.
struct HaloArrival {
  /// Let the messages progress (MPI_Testall): the main thread calls it
  /// before each range of the rows' heads that it takes.
  std::function<void()> progress;
  /// Wait for them and give the remote ghosts their values: called once,
  /// on the main thread, after every row's head and before any tail.
  std::function<void()> arrive;
};

/// Per-particle factors and sums of the pair loops. Kept by the caller
/// between steps so that a step allocates nothing.
struct PairScratch {
  std::vector<double> volume;  ///< m_j / rho_j, owned particles and ghosts
  /// The force loop's sigma_j / rho_j^2 (owned particles and ghosts); before
  /// it, the gradient loop's M_i as it is summed (owned particles): the force
  /// loop fills it afresh, so one array serves both.
  std::vector<Sym3> stress_over_rho2;
  /// With sph.momentum = corrected: the force loop's P_j = sigma_j M_j^-T /
  /// rho_j (pair_terms::corrected_stress; owned particles and ghosts), its
  /// stress_over_rho2 then holding the mean-free shift alone.
  std::vector<Mat3> corrected_stress;
  /// Zeros for the corrected force pass's means without the mean-free term.
  std::vector<double> zero_means;
  /// The force loop's <f^n>_j of the mean-free artificial stress (owned
  /// particles and ghosts; compute_artificial_stress_mean, sph/operators.hpp),
  /// and the sum of its denominator while the force loop sums it itself
  /// (owned particles).
  std::vector<double> stress_mean, stress_mean_norm;
  /// Whether the last gradient loop summed stress_mean: a force loop with
  /// PairSource::gradient (no position moved since) then takes them and
  /// sums no means of its own.
  bool stress_mean_ready = false;
  SymmetricSchedule schedule;
  /// Leave out the pairs an opened interface cuts (laminate_pair_cut,
  /// particles/store.hpp); set by the solver once an interlayer has
  /// delaminated with DamageSettings::delamination_opens.
  bool cut_open_pairs = false;
  /// The force loop's cut pairs within the support, per range of the
  /// schedule, as (i, j) in row order, then those of the rows' remote
  /// tails (RemoteRows), one list a thread: the interface contact reads
  /// them (compute_interface_contact, sph/operators.hpp) in that order.
  std::vector<std::vector<std::uint32_t>> cut_pairs;
  /// The gradient loop's record of the pairs, for the force loop.
  SupportBits support;
  /// Set by a distributed solver (docs/parallel.md): give the remote ghosts'
  /// entries of an array of the store's layout from their owners (collective;
  /// the mean-free artificial stress's <f^n>_j). Empty alone.
  std::function<void(std::vector<double>&)> remote_values;
  /// The rows' split at the remote ghosts, and what to call while their
  /// values are on the way (set per call by the backend).
  RemoteRows remote_rows;
  HaloArrival halo;
  std::size_t bytes() const {
    std::size_t cut = 0;
    for (const auto& c : cut_pairs) cut += c.capacity() * sizeof(std::uint32_t);
    return (volume.capacity() + stress_mean.capacity() + stress_mean_norm.capacity()) *
               sizeof(double) +
           stress_over_rho2.capacity() * sizeof(Sym3) + corrected_stress.capacity() * sizeof(Mat3) +
           zero_means.capacity() * sizeof(double) + schedule.bytes() + cut +
           support.bits.capacity() + remote_rows.bytes();
  }
};

/// True when every particle (owned and ghost) has the same smoothing length
/// and the same spacing, so that the loops may treat them as constants.
bool uniform_resolution(const ParticleStore& s);

/// As compute_velocity_gradient (sph/operators.hpp), over a half list.
/// `uniform` must be uniform_resolution(s). With the mean-free artificial
/// stress (artificial_stress_mean_free) it also sums the means <f^n>_i of
/// compute_artificial_stress_mean into scratch.stress_mean, from the same
/// pairs, for the force loop of the same step (PairSource::gradient).
template <class Kernel>
std::size_t velocity_gradient_loop(ParticleStore& s, const NeighbourList& body,
                                   const SphSettings& settings, bool uniform, PairScratch& scratch);

/// As compute_forces (sph/operators.hpp), over a half list. `uniform` must be
/// uniform_resolution(s). With PairSource::gradient the caller says that no
/// position has moved since velocity_gradient_loop ran on this list and
/// scratch; its SupportBits are then used where they are for this list.
template <class Kernel>
void force_loop(ParticleStore& s, const NeighbourList& body, const SphSettings& settings,
                bool uniform, PairScratch& scratch, PairSource pairs = PairSource::list);

}  // namespace lamina
