#include "lamina/solver/backend.hpp"

#include <omp.h>

#include <stdexcept>

#include "lamina/geometry/builders.hpp"
#include "lamina/solver/failure_stress.hpp"
#include "lamina/sph/kernel.hpp"
#include "lamina/sph/operators.hpp"
#include "lamina/sph/pair_loops.hpp"

namespace lamina {
namespace {

/// What both host backends share: the mirror ghosts and their refresh.
class HostBackend : public Backend {
 public:
  void refresh_ghosts(ParticleStore& s, const std::vector<MirrorPlane>& planes,
                      RemoteGhosts* remote) override {
    s.refresh_ghosts(planes);
    if (remote) remote->refresh(s);
  }

 protected:
  static void make_ghosts(ParticleStore& s, const std::vector<MirrorPlane>& planes,
                          double ghost_range, RemoteGhosts* remote) {
    make_mirror_ghosts(s, planes, ghost_range);
    if (remote) remote->append(s, ghost_range);
  }
};

/// All-pairs lists, full rows, the reference operators (sph/operators.hpp).
template <class Kernel>
class ReferenceBackend final : public HostBackend {
 public:
  BackendKind kind() const override { return BackendKind::reference; }
  bool half_body_list() const override { return false; }

  void start_ghost_refresh(ParticleStore& s, const std::vector<MirrorPlane>& planes,
                           RemoteGhosts* remote) override {
    refresh_ghosts(s, planes, remote);
  }

  void build_neighbours(ParticleStore& s, const std::vector<MirrorPlane>& planes,
                        double ghost_range, const NeighbourCriteria& criteria,
                        NeighbourLists& lists, RemoteGhosts* remote) override {
    make_ghosts(s, planes, ghost_range, remote);
    build_neighbour_lists_brute_force(s, criteria, lists);
  }

  std::size_t velocity_gradient(ParticleStore& s, const NeighbourList& body,
                                const SphSettings& settings, bool cut_open_pairs) override {
    // The mean-free artificial stress's means at the gradient's positions,
    // volumes and cut, for the forces of the same step, as the cpu
    // backend's gradient loop sums them.
    mean_ready_ = artificial_stress_mean_free(settings);
    if (mean_ready_)
      compute_artificial_stress_mean<Kernel>(s, body, settings, cut_open_pairs, mean_);
    return compute_velocity_gradient<Kernel>(s, body, settings, cut_open_pairs);
  }

  void forces(ParticleStore& s, const NeighbourList& body, const SphSettings& settings,
              bool cut_open_pairs, std::vector<std::uint32_t>& cut_pairs,
              PairSource pairs) override {
    const bool means = pairs == PairSource::gradient && mean_ready_;
    compute_forces<Kernel>(s, body, settings, cut_open_pairs, means ? &mean_ : nullptr);
    if (cut_open_pairs) collect_cut_pairs<Kernel>(s, body, cut_pairs);
  }

  void average_stress(const ParticleStore& s, const NeighbourList& body,
                      const std::vector<Sym3>& stress, const std::vector<double>& volume,
                      const std::vector<std::uint8_t>& averaged, bool cut_open_pairs,
                      std::vector<Sym3>& average, std::vector<double>& weight) override {
    // A full list: the rows on their own (the schedule is not used).
    kernel_average_stress<Kernel>(s, body, stress, volume, averaged, cut_open_pairs,
                                  unused_schedule_, average, weight);
  }

  std::size_t bytes() const override {
    return unused_schedule_.bytes() + mean_.capacity() * sizeof(double);
  }

  void set_remote_values(std::function<void(std::vector<double>&)> /*exchange*/) override {}

 private:
  SymmetricSchedule unused_schedule_;
  std::vector<double> mean_;  ///< the gradient's <f^n>_i (compute_artificial_stress_mean)
  bool mean_ready_ = false;
};

/// The cell list, half rows, the optimised symmetric loops (sph/pair_loops.hpp).
template <class Kernel>
class CpuBackend final : public HostBackend {
 public:
  explicit CpuBackend(bool uniform) : uniform_(uniform) {}

  BackendKind kind() const override { return BackendKind::cpu; }
  bool half_body_list() const override { return true; }

  void build_neighbours(ParticleStore& s, const std::vector<MirrorPlane>& planes,
                        double ghost_range, const NeighbourCriteria& criteria,
                        NeighbourLists& lists, RemoteGhosts* remote) override {
    settle(s);
    make_ghosts(s, planes, ghost_range, remote);
    build_neighbour_lists(s, criteria, lists);
  }

  void refresh_ghosts(ParticleStore& s, const std::vector<MirrorPlane>& planes,
                      RemoteGhosts* remote) override {
    settle(s);
    HostBackend::refresh_ghosts(s, planes, remote);
  }

  void start_ghost_refresh(ParticleStore& s, const std::vector<MirrorPlane>& planes,
                           RemoteGhosts* remote) override {
    settle(s);
    s.refresh_ghosts(planes);  // (a remote refresh sends mirror ghosts too)
    if (!remote) return;
    remote->start_refresh(s);
    pending_ = remote;
  }

  std::size_t velocity_gradient(ParticleStore& s, const NeighbourList& body,
                                const SphSettings& settings, bool cut_open_pairs) override {
    scratch_.cut_open_pairs = cut_open_pairs;
    arm(s);
    const std::size_t fallbacks =
        velocity_gradient_loop<Kernel>(s, body, settings, uniform_, scratch_);
    settle(s);
    return fallbacks;
  }

  void forces(ParticleStore& s, const NeighbourList& body, const SphSettings& settings,
              bool cut_open_pairs, std::vector<std::uint32_t>& cut_pairs,
              PairSource pairs) override {
    scratch_.cut_open_pairs = cut_open_pairs;
    arm(s);
    force_loop<Kernel>(s, body, settings, uniform_, scratch_, pairs);
    settle(s);
    if (cut_open_pairs) {
      // The force loop's cut pairs, range after range: row order.
      cut_pairs.clear();
      for (const auto& range : scratch_.cut_pairs)
        cut_pairs.insert(cut_pairs.end(), range.begin(), range.end());
    }
  }

  void average_stress(const ParticleStore& s, const NeighbourList& body,
                      const std::vector<Sym3>& stress, const std::vector<double>& volume,
                      const std::vector<std::uint8_t>& averaged, bool cut_open_pairs,
                      std::vector<Sym3>& average, std::vector<double>& weight) override {
    require_settled();
    // The pair loops' schedule: the same rows, so it is derived once per list.
    kernel_average_stress<Kernel>(s, body, stress, volume, averaged, cut_open_pairs,
                                  scratch_.schedule, average, weight);
  }

  std::size_t bytes() const override { return scratch_.bytes(); }

  void set_remote_values(std::function<void(std::vector<double>&)> exchange) override {
    scratch_.remote_values = std::move(exchange);
  }

 private:
  /// A started refresh's hooks for the next loop (PairScratch::halo).
  void arm(ParticleStore& s) {
    if (!pending_) return;
    scratch_.halo.progress = [remote = pending_] { remote->progress(); };
    scratch_.halo.arrive = [remote = pending_, &s] { remote->finish_refresh(s); };
  }
  /// The started refresh finished (where the loop has not, e.g. a rank that
  /// owns no particle) and forgotten.
  void settle(ParticleStore& s) {
    if (!pending_) return;
    RemoteGhosts* remote = pending_;
    pending_ = nullptr;
    scratch_.halo = {};
    remote->finish_refresh(s);
  }
  /// For a call that must find no refresh on its way.
  void require_settled() const {
    if (pending_)
      throw std::logic_error("cpu backend: a ghost refresh is on its way (start_ghost_refresh)");
  }

  bool uniform_;  ///< one h and one dp for all particles (uniform_resolution)
  PairScratch scratch_;
  RemoteGhosts* pending_ = nullptr;  ///< start_ghost_refresh's, until a loop has waited for it
};

template <class Kernel>
std::unique_ptr<Backend> make_for(BackendKind kind, bool uniform) {
  switch (kind) {
    case BackendKind::cpu:
      return std::make_unique<CpuBackend<Kernel>>(uniform);
    case BackendKind::reference:
      return std::make_unique<ReferenceBackend<Kernel>>();
  }
  throw std::logic_error("make_backend: unknown backend");
}

}  // namespace

std::unique_ptr<Backend> make_backend(BackendKind kind, KernelKind kernel, bool uniform) {
  switch (kernel) {
    case KernelKind::cubic_spline:
      return make_for<CubicSplineKernel>(kind, uniform);
    case KernelKind::wendland_c2:
      return make_for<WendlandC2Kernel>(kind, uniform);
  }
  throw std::logic_error("make_backend: unknown kernel");
}

}  // namespace lamina
