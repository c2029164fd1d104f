#pragma once
/// The time-stepping engine: owns the particles, materials, ghosts and
/// neighbour lists, and advances them with leapfrog kick-drift-kick
/// (docs/physics.md 3, choice):
///
///   v+ = v_n + dt/2 a_n,  x_{n+1} = x_n + dt v+,
///   L from v+ at x_{n+1};  rho, S, p, sigma -> n+1 (per material group),
///   a_{n+1}, de_{n+1} from sigma_{n+1} with the velocity v+ + dt/2 a_n,
///   e_{n+1} = e_n + dt/2 (de_n + de_{n+1}),  v_{n+1} = v+ + dt/2 a_{n+1}.
///
/// The trapezoidal energy update matches the kinetic-energy change of the two
/// half kicks, so kinetic + internal + contact energy is conserved to O(dt^2)
/// with the pair form of the energy equation.
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "lamina/core/case.hpp"
#include "lamina/neighbours/neighbour_list.hpp"
#include "lamina/parallel/communicator.hpp"
#include "lamina/parallel/domain.hpp"
#include "lamina/particles/store.hpp"
#include "lamina/solver/backend.hpp"
#include "lamina/solver/material.hpp"
#include "lamina/solver/material_update.hpp"
#include "lamina/sph/operators.hpp"
#include "lamina/sph/pair_loops.hpp"

namespace lamina {

/// Damage evaluation (docs/physics.md 5).
struct DamageSettings {
  bool enabled = true;           ///< judge the criteria of every material with a damage role
  bool nonlinear_shear = false;  ///< Yashiro et al., Appendix, Eq. 7, for the plies
  /// A delaminated interlayer particle cuts the pairs that couple the plies
  /// across its column from the gradient and the momentum equation, and
  /// the cut pairs push as contact (docs/laminate.md, "Delamination that
  /// opens"; particles/store.hpp, laminate_tag).
  bool delamination_opens =
      LaminateSpec{}.delamination_opens;  ///< the case's default, in one place
  /// A matrix-cracked ply particle cuts the pairs that couple the material
  /// across its crack (its lattice line along the crack normal, material
  /// axis 2) from the gradient and the momentum equation, and the cut pairs
  /// push as contact (docs/laminate.md, "Matrix cracks that open";
  /// particles/store.hpp, CrackSides). 0 and 90 degree plies, one process.
  bool matrix_cracks_open =
      LaminateSpec{}.matrix_cracks_open;  ///< the case's default, in one place
  /// The stress the criteria are judged on: the particle's own, or the
  /// Shepard average of the trial stress over its same-material neighbours
  /// (solver/failure_stress.hpp); the degradation acts on the particle's own
  /// stress either way.
  FailureStress failure_stress =
      LaminateSpec{}.failure_stress;  ///< the case's default, in one place
};

/// A frictionless rigid plane z = z that no particle passes (docs/numerics.md,
/// "Rigid wall"): each particle closer to it than half the contact distance
/// d0 = ContactSettings::distance_ratio x dp is pushed along +z by a linear
/// spring k_w (d0/2 - (z_i - z)), k_w = 2 stiffness M_i d0: the force and
/// energy a mirror image of the particle across the plane would exert
/// through the penalty contact of sph/operators.hpp, so the contact's time
/// step holds for it. Conservative (no dashpot): its energy counts as contact
/// energy, and kinetic + internal + contact is conserved.
struct RigidWall {
  bool present = false;
  double z = 0.0;  ///< m, the plane's position
};

/// Everything the solver needs besides the particles.
struct SolverSetup {
  RunSettings run;
  ModelSettings model;
  SphSettings sph;
  ContactSettings contact;
  std::vector<Material> materials;
  std::vector<MirrorPlane> planes;
  DamageSettings damage;
  RigidWall wall;  ///< target.shape = "rigid_wall"; absent by default
  /// Where the pair sums run (solver/backend.hpp): the optimised loops by
  /// default.
  BackendKind backend = BackendKind::cpu;
  /// Run the reference path instead of the optimised one: all-pairs
  /// neighbour lists and the operators of sph/operators.hpp. For the tests
  /// that check both give the same answer (docs/performance.md); O(N^2).
  /// The older spelling of backend = BackendKind::reference: true selects
  /// it whatever `backend` says (backend_kind).
  bool reference_path = false;
};

/// The backend a setup asks for: the one place the choice is made.
constexpr BackendKind backend_kind(const SolverSetup& setup) {
  return setup.reference_path ? BackendKind::reference : setup.backend;
}

/// Global quantities of the owned particles.
struct Diagnostics {
  double kinetic = 0.0;   ///< J
  double internal = 0.0;  ///< J, sum m e (elastic strain energy and heat)
  double contact = 0.0;   ///< J, energy stored in the contact springs
  double total() const { return kinetic + internal + contact; }
  Vec3 momentum{};               ///< kg m/s
  double projectile_mass = 0.0;  ///< kg, of the modelled part of body 0
  Vec3 projectile_velocity{};    ///< m/s, mass-weighted mean of body 0
  Vec3 projectile_position{};    ///< m, centroid of body 0
  Vec3 contact_force{};          ///< N, contact force on body 0
  /// J, elastic energy released when damage zeroed stresses (Table 4). Part of
  /// `internal` already (which integrates the work done); reported apart.
  double damage_released = 0.0;
};

/// Wall seconds spent in each phase of the steps so far (docs/performance.md).
struct PhaseTimes {
  double neighbours = 0.0;   ///< rebuild test, ghosts and neighbour lists
  double gradient = 0.0;     ///< corrected velocity gradient (and density rate)
  double material = 0.0;     ///< stress update and damage, per material group
  double forces = 0.0;       ///< artificial stress, ghost refresh, SPH and contact forces
  double integration = 0.0;  ///< kicks, drift, energy update, finiteness check, time step
  double total() const { return neighbours + gradient + material + forces + integration; }
};

// --- checkpoint state (solver_state.cpp) ---
/// Element type of a StateArray: that of the registry's fields.
using StateScalar = FieldScalar;

/// One per-particle array of a SolverState: `components` values of `scalar`
/// per owned particle, particle after particle, as raw bytes (so that a
/// checkpoint writes every array the same way, whatever its C++ type).
struct StateArray {
  std::string name;  ///< "<group>/<name>" of a saved field (particles/field_registry.hpp, Saved)
  StateScalar scalar = StateScalar::float64;
  std::size_t components = 1;  ///< values per particle: Vec3 3, Sym3 6, Mat3 9, ...
  std::vector<std::byte> bytes;
  /// Where `bytes` is empty: the solver's own array, lent by
  /// Solver::state_view so that a checkpoint is written without a copy of
  /// the particles (valid until the solver steps or changes).
  std::span<const std::byte> view;
  std::span<const std::byte> data() const {
    return bytes.empty() ? view : std::span<const std::byte>(bytes);
  }
};

/// Everything Solver::step reads that it does not recompute first: every
/// owned-particle field of the store, the positions of the last neighbour
/// rebuild and the solver's counters. Ghosts and neighbour lists are not in
/// it; restore_state rebuilds them.
struct SolverState {
  std::size_t particles = 0;  ///< owned particles
  std::vector<StateArray> arrays;
  double time = 0.0;  ///< s
  long steps = 0;
  double first_dt = 0.0;         ///< s, for the time-step collapse check
  double damage_released = 0.0;  ///< J
  std::size_t rebuilds = 0;
  std::size_t fallbacks = 0;
  ContactResult contact;  ///< of the last force evaluation (diagnostics read it)
};
// --- end of checkpoint state ---

class Solver {
 public:
  /// `store`: the whole model, on every rank of `comm`. Alone (the default)
  /// the solver keeps it all; distributed (docs/parallel.md) each rank keeps
  /// the particles in its box of a recursive bisection of their positions,
  /// and every collective of a step (time step, rebuild decision,
  /// finiteness, diagnostics, openings) is taken over the ranks, so that
  /// every rank takes the same steps.
  Solver(SolverSetup setup, ParticleStore store, Communicator comm = {});

  /// One step of the stable size, or of max_dt if that is smaller (to land on
  /// an output time); returns the dt it used.
  double step(double max_dt = std::numeric_limits<double>::infinity());
  /// The step size the next step will use (CFL votes, docs/physics.md 3).
  double stable_time_step() const;
  Diagnostics diagnostics() const;

  double time() const { return time_; }
  long steps() const { return steps_; }
  /// This rank's particles (all of them, alone): owned, then ghosts.
  const ParticleStore& particles() const { return store_; }
  ParticleStore& particles() { return store_; }
  /// Every rank's owned particles in one store, in id order, on every rank
  /// or with `to_root` on rank 0 only (collective); alone, a copy of the
  /// owned particles.
  ParticleStore gathered_particles(bool to_root = false) const;
  const Communicator& comm() const { return comm_; }
  /// The halo of a distributed run (null alone).
  const Domain* domain() const { return domain_.get(); }
  const SolverSetup& setup() const { return setup_; }
  const NeighbourLists& neighbours() const { return lists_; }
  /// What the lists were built for: the supports, skins and half body list.
  const NeighbourCriteria& neighbour_criteria() const { return criteria_; }
  /// Particles whose M_i fell back to the identity in the last gradient pass.
  std::size_t correction_fallbacks() const { return fallbacks_; }
  std::size_t neighbour_rebuilds() const { return rebuilds_; }
  /// The first step size, for the time-step collapse check.
  double first_time_step() const { return first_dt_; }
  /// Bytes the solver holds: particles, ghosts, neighbour lists and its own
  /// per-particle arrays (capacity), for the memory figures of lamina bench.
  std::size_t bytes() const;
  /// Time spent per phase in step() since construction.
  const PhaseTimes& phase_times() const { return phases_; }
  /// With DamageSettings::failure_stress = kernel_average: the global-frame
  /// stress the criteria were judged on in the last step (owned entries;
  /// those of materials without a damage role are zero). Empty otherwise.
  const std::vector<Sym3>& judged_stress() const { return store_.judged_stress; }

  /// Rebuild ghosts and neighbour lists now (after particles were moved by hand).
  void rebuild_neighbours();
  /// Recompute pressure, stress and forces from the current state (after the
  /// state was set by hand, e.g. an initial stress in a test).
  void refresh_state();

  // --- checkpoint state (solver_state.cpp) ---
  /// The state to go on from (checkpoints, the last-good snapshot of a run).
  /// Distributed (collective): the whole model's, every rank's particles
  /// gathered in id order, as one process would save it; restore_state then
  /// takes such a state on any number of ranks (docs/parallel.md).
  SolverState save_state() const;
  /// As save_state(), into `state`, reusing its buffers: once `state` has
  /// held a state of this solver, saving allocates nothing.
  void save_state(SolverState& state) const;
  /// The state as save_state() gives it, but with each array lent from the
  /// solver's (StateArray::view) instead of copied: for writing it out now.
  /// Distributed (collective): this rank's owned particles only, with the
  /// whole run's counters and sums, its piece of a checkpoint.
  SolverState state_view() const;
  /// Continue from `state`, saved by a solver of the same model (built from
  /// the same case); InputError when it does not fit. Ghosts and neighbour
  /// lists are rebuilt from the positions of the last rebuild, and stress,
  /// pressure and rates are taken as saved (not recomputed), so that the
  /// following steps are bit for bit those the saving solver would take.
  void restore_state(const SolverState& state);
  // --- end of checkpoint state ---

 private:
  /// restore_state of a distributed solver (docs/parallel.md).
  void restore_distributed(const SolverState& state);
  /// The state's numbers beside its arrays (time, steps, counters, contact), for n particles.
  void state_scalars(SolverState& state, std::size_t n) const;
  void step_impl(double dt);
  /// Artificial stress, ghosts, SPH and contact forces at the current
  /// state. `pairs`: PairSource::gradient in the step, where the forces
  /// follow the gradient loop at the same positions.
  void evaluate_forces(PairSource pairs);
  void update_materials(double dt);
  /// Group m's update in pass `Pass`: its three models visited once, the
  /// loop compiled for them (solver/material_update.hpp).
  template <MaterialPass Pass>
  void update_group_at(std::size_t m, double dt);
  /// What the update of group m reads and writes besides the models.
  GroupUpdate group_update(std::size_t m, double dt);
  /// The judged stress from the trial stress (solver/failure_stress.hpp).
  void average_trial_stress();
  void update_sound_speed_and_stress();
  /// For delamination_opens: link each interlayer particle to the ply
  /// particles of its lattice column within the kernel's reach (once).
  void build_opening_columns();
  /// For matrix_cracks_open: link each 0 or 90 degree ply particle to the
  /// particles of its lattice line along its crack normal within the
  /// kernel's reach (once); InputError for a ply of another angle.
  void build_crack_lines();
  /// Last step's crack sides become `was`; every newly matrix-cracked ply
  /// particle's crack is entered in its line's crack sides, and they are
  /// copied to the mirror ghosts (CrackSides).
  void update_cracks();
  /// Set the laminate_tag bits of every newly delaminated interlayer
  /// particle and of its column (particles/store.hpp), and whether the pair
  /// loops must cut pairs.
  void update_openings();
  void maybe_rebuild();
  /// The owned particles per material group (and, distributed, the local
  /// index of each id), after the owned set changed.
  void regroup();
  /// update_openings of a distributed run: the newly opened interlayers of
  /// every rank, by id.
  void update_openings_distributed();
  void check_finite() const;
  /// What check_finite says of owned particle i.
  std::string finiteness_message(std::size_t i) const;
  double contact_time_step() const;
  /// The rigid wall's push on the particles near it (RigidWall), into contact_.
  void add_wall_forces();

  SolverSetup setup_;
  ParticleStore store_;
  Communicator comm_;
  /// The decomposition and the halo (parallel/domain.hpp), where distributed.
  std::unique_ptr<Domain> domain_;
  /// Distributed: the local index of each id (npos where another rank owns it).
  std::vector<std::uint32_t> local_of_id_;
  /// Distributed: the k of opening_interlayer_ for each id (-1: none).
  std::vector<std::int32_t> opening_of_id_;
  NeighbourLists lists_;
  NeighbourCriteria criteria_;
  std::vector<std::vector<std::uint32_t>> groups_;  ///< owned particles per material
  std::vector<double> plane_wave_modulus_;          ///< per material, for contact
  std::vector<double> through_thickness_modulus_;   ///< per material, for interface contact
  // The per-particle arrays of the solver (the rebuild positions, the
  // half-step velocity, the strain power, the kernel average's trial and
  // judged stress) are fields of store_ (particles/store.hpp).
  /// The models each group runs: its material's, with Eq. 7 swapped in for
  /// the plies under DamageSettings::nonlinear_shear and no criterion at all
  /// with damage off (the degradation tables still apply to the flags a
  /// particle has).
  struct GroupModels {
    StrengthVariant strength;
    EosModel eos;
    FailureModel failure;
  };
  std::vector<GroupModels> models_;
  /// The material-axes update's released energy, one sum per chunk of
  /// material_chunk particles (solver/material_update.hpp).
  std::vector<double> chunk_released_;
  // FailureStress::kernel_average: per material, whether its criteria are
  // judged on the average (the trial and judged arrays are store_'s).
  std::vector<std::uint8_t> averaged_material_;
  bool average_failure_stress_ = false;
  double ghost_range_ = 0.0;
  int body_count_ = 0;
  /// The pair sums: neighbour build, ghost refresh, gradient, forces and
  /// the failure-stress average (solver/backend.hpp), chosen once from the
  /// setup (backend_kind).
  std::unique_ptr<Backend> backend_;
  /// Leave out the pairs an opened interface cuts (laminate_pair_cut,
  /// particles/store.hpp): once an interlayer has delaminated with
  /// DamageSettings::delamination_opens.
  bool cut_open_pairs_ = false;
  std::array<bool, 3> mirrored_axis_{};  ///< axes normal to a mirror plane
  double time_ = 0.0;
  long steps_ = 0;
  double first_dt_ = 0.0;
  double contact_dt_ = 0.0;
  std::size_t fallbacks_ = 0;
  std::size_t rebuilds_ = 0;
  ContactResult contact_;
  // Delamination that opens (docs/laminate.md): the interlayer particles,
  // each one's column members (CSR, offsets per interlayer particle) and the
  // tag bit each member takes when it opens; the cut pairs of the last force
  // evaluation in order. (Built on the whole model, where an index is the
  // particle's id; a distributed run reads them as ids.)
  std::vector<std::uint32_t> opening_interlayer_;
  std::vector<std::uint32_t> opening_offset_;
  std::vector<std::uint32_t> opening_member_;
  std::vector<std::uint32_t> opening_bit_;
  std::size_t open_interlayers_ = 0;
  std::vector<std::uint32_t> fresh_;  ///< particles whose open bits the last update set
  std::vector<std::uint32_t> cut_pairs_;
  // Matrix cracks that open (docs/laminate.md): the ply particles that may
  // crack, each one's line members (CSR, offsets per particle; the first
  // entry is the particle itself), the CrackSides slot (2 a + side) and rows
  // each member takes when it cracks; whether any crack is open.
  std::vector<std::uint32_t> crack_particle_;
  std::vector<std::uint32_t> crack_offset_;
  std::vector<std::uint32_t> crack_member_;
  std::vector<std::uint8_t> crack_slot_;
  std::vector<std::uint8_t> crack_rows_;
  bool cracks_open_ = false;
  double damage_released_ = 0.0;  ///< J, complementary energy removed by stress zeroing
  PhaseTimes phases_;
};

}  // namespace lamina
