#pragma once
/// Structure-of-arrays particle store.
///
/// Indices [0, owned) are the particles this process integrates. Indices
/// [owned, size()) are ghosts: copies of other particles that the pair loops
/// read like any other neighbour (mirror images across symmetry planes now;
/// halo particles of neighbouring MPI domains later). Each ghost knows where
/// its values come from (a GhostLink, in a run of ghosts of one GhostSource
/// kind), and `refresh_ghosts` copies them as that kind says. The pair loops
/// never know whether a neighbour is a ghost.
///
/// Every per-particle array is a plain typed vector, indexed directly by the
/// hot loops, and has one line in `particle_field_table` below: its name,
/// unit, extent, ghost copy, checkpoint and frame. add(), the ghosts, the
/// memory figures, checkpoints (solver/solver_state.cpp) and frames
/// (run/particle_frames.cpp) follow from that table; a new field is its
/// member here and its line there (docs/architecture.md, "Adding a particle field").
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "lamina/core/tensor.hpp"
#include "lamina/particles/field_registry.hpp"

namespace lamina {

/// A plane x_axis = offset across which particles are mirrored.
struct MirrorPlane {
  int axis = 0;         ///< 0: x, 1: y, 2: z
  double offset = 0.0;  ///< position of the plane along that axis, m
};

/// The kinds of place a ghost's values come from. The store keeps its ghosts
/// in runs of one kind (GhostRun) and refreshes a run at a time, so that the
/// kind is decided once per run, never per particle.
enum class GhostSource : std::uint8_t {
  /// An owned particle of this store, mirrored across symmetry planes.
  mirror,
  /// A particle (owned or mirror ghost) of another rank of a distributed
  /// run: its values come from the halo exchange (parallel/domain.hpp,
  /// RemoteGhosts), never from this store.
  remote,
};

/// Where a ghost's values come from. For a mirror ghost: the owned particle
/// `source`, mirrored across the planes whose bits are set in `planes`
/// (applied in increasing plane index). A remote ghost has no source here
/// (remote_source).
struct GhostLink {
  std::uint32_t source = 0;
  std::uint32_t planes = 0;
};
/// The GhostLink::source of a remote ghost.
inline constexpr std::uint32_t remote_source = 0xffffffffu;

/// A run of consecutive ghosts with one kind of source: ghosts
/// [first, first + count), counted from the first ghost.
struct GhostRun {
  GhostSource kind = GhostSource::mirror;
  std::size_t first = 0;
  std::size_t count = 0;
};

/// Where the open matrix cracks beside a particle lie
/// (laminate.matrix_cracks_open; docs/laminate.md, "Matrix cracks that
/// open"): for each in-plane lattice axis a (0: x, 1: y) and side s (0: +,
/// 1: -), how many rows of the particle's lattice line along a lie between
/// it and the nearest crack plane on that side, 0 or 1, `none` otherwise
/// (crack_cut says why two rows each side of a plane are enough). A cracked ply particle's crack is
/// the plane between it and its line's neighbour on the - side of its crack normal: the particle
/// keeps the material on its + side. `now` as the last update left it; `was` one step before, so
/// that a pair's first step as a cut pair can be told (pair_was_cut), as laminate_tag's was-open
/// bits do.
struct CrackSides {
  static constexpr std::uint8_t none = 3;
  std::array<std::uint8_t, 4> now{none, none, none, none};  ///< [2 a + s]
  std::array<std::uint8_t, 4> was{none, none, none, none};  ///< [2 a + s]
  bool operator==(const CrackSides&) const = default;
  /// True when some crack plane is recorded (a pair of two particles
  /// without one is never cut by a crack): one compare of the four rows.
  bool any_now() const {
    std::uint32_t rows = 0;
    std::memcpy(&rows, now.data(), sizeof rows);
    return rows != 0x03030303u;
  }
};
template <>
struct FieldElement<CrackSides> {  // now[0..3], was[0..3]
  static constexpr FieldScalar scalar = FieldScalar::uint8;
  static constexpr std::size_t components = 8;
};

/// True when an open matrix crack lies between particles i and j (d = X_i -
/// X_j of their initial positions, `spacing` their mean lattice spacing),
/// from their CrackSides rows (`ci`, `cj`: both `now` or both `was`). Along
/// each in-plane axis the pair is delta rows apart (|d_a| / spacing to the
/// nearest row, at most 2; pairs within half a row of one another along a
/// are in one row); a crack plane is between them where fewer than delta
/// rows lie between i and the crack on its side facing j, or between j and
/// the crack on its side facing i. The same from either particle, and from
/// a mirror image of the pair (the mirror swaps a flipped axis's sides).
/// A pair across a plane that spans at most four rows (the support of the
/// largest model.smoothing_ratio, 2, is four spacings) has an end within
/// the two rows either side of it, which holds the plane's record.
inline bool crack_cut(const std::array<std::uint8_t, 4>& ci, const std::array<std::uint8_t, 4>& cj,
                      const Vec3& d, double spacing) {
  for (std::size_t a = 0; a < 2; ++a) {
    const double da = a == 0 ? d.x : d.y;
    const double rows = std::abs(da) / spacing;
    if (rows < 0.5) continue;
    const int delta = rows < 1.5 ? 1 : 2;
    const std::size_t si = da < 0.0 ? 0 : 1;  // j lies on i's + side where x_j > x_i
    if (ci[2 * a + si] < delta || cj[2 * a + 1 - si] < delta) return true;
  }
  return false;
}

/// crack_cut() of the pair (i, j) of arrays laid out as a store's (crack
/// sides, crack origins, spacings), on the rows `rows` (&CrackSides::now or
/// ::was): the one form of the test, for pair_cut() and the optimised loops.
inline bool crack_pair_cut(const CrackSides* sides, const Vec3* origin, const double* spacing,
                           std::size_t i, std::size_t j,
                           std::array<std::uint8_t, 4> CrackSides::*rows) {
  return crack_cut(sides[i].*rows, sides[j].*rows, origin[i] - origin[j],
                   0.5 * (spacing[i] + spacing[j]));
}

/// What a mirror does to a value: built once per ghost from its planes, then
/// applied to each of its fields. Reflections across planes normal to one
/// axis negate that axis's components, so a direction or tensor needs only
/// whether the axis flips an odd number of times; a point is mirrored plane
/// by plane, in increasing plane index.
class MirrorImage {
 public:
  MirrorImage(const std::vector<MirrorPlane>& planes, std::uint32_t bits)
      : planes_(&planes), bits_(bits) {
    for (std::size_t p = 0; p < planes.size(); ++p)
      if (bits & (1u << p)) flip_[static_cast<std::size_t>(planes[p].axis)] ^= true;
  }
  /// A position.
  Vec3 point(Vec3 x) const {
    for (std::size_t p = 0; p < planes_->size(); ++p) {
      if (!(bits_ & (1u << p))) continue;
      const MirrorPlane& plane = (*planes_)[p];
      x[plane.axis] = 2.0 * plane.offset - x[plane.axis];
    }
    return x;
  }
  /// A direction: its components along flipped axes negated.
  Vec3 operator()(Vec3 v) const {
    if (flip_[0]) v.x = -v.x;
    if (flip_[1]) v.y = -v.y;
    if (flip_[2]) v.z = -v.z;
    return v;
  }
  /// A symmetric tensor: R s R, the shear components with one index on a
  /// flipped axis negated.
  Sym3 operator()(Sym3 s) const {
    if (flip_[0] != flip_[1]) s.xy = -s.xy;
    if (flip_[0] != flip_[2]) s.xz = -s.xz;
    if (flip_[1] != flip_[2]) s.yz = -s.yz;
    return s;
  }
  /// A general tensor: R m R, each component with one index on a flipped
  /// axis (and not both) negated.
  Mat3 operator()(Mat3 m) const {
    for (std::size_t a = 0; a < 3; ++a)
      for (std::size_t b = 0; b < 3; ++b)
        if (flip_[a] != flip_[b]) m.m[a][b] = -m.m[a][b];
    return m;
  }
  /// Crack sides: a flipped axis's + and - sides swapped.
  CrackSides operator()(CrackSides c) const {
    for (std::size_t a = 0; a < 2; ++a)
      if (flip_[a]) {
        std::swap(c.now[2 * a], c.now[2 * a + 1]);
        std::swap(c.was[2 * a], c.was[2 * a + 1]);
      }
    return c;
  }
  /// A scalar or tag: the same on both sides.
  template <class T>
  T operator()(const T& value) const {
    static_assert(std::is_arithmetic_v<T>, "a mirror maps scalars, Vec3, Sym3 and Mat3 only");
    return value;
  }

 private:
  const std::vector<MirrorPlane>* planes_;
  std::uint32_t bits_;
  std::array<bool, 3> flip_{};
};

class ParticleStore {
 public:
  // Each array's line in particle_field_table (below) says its unit,
  // extent, ghost copy, checkpoint and frame.

  // --- hot fields, size() entries (owned + ghosts) ---
  std::vector<Vec3> position;       ///< m
  std::vector<Vec3> velocity;       ///< m/s
  std::vector<double> mass;         ///< kg
  std::vector<double> density;      ///< kg/m3
  std::vector<double> smoothing;    ///< h, m
  std::vector<double> spacing;      ///< initial lattice spacing dp, m
  std::vector<double> sound_speed;  ///< largest longitudinal wave speed, m/s
  /// m/s: the material's fastest axis (for a ply the fibre), of length
  /// sqrt(c_max^2 - c_slow^2), zero for isotropic materials; the
  /// longitudinal speed along a unit direction n is then
  /// sqrt(sound_speed^2 - |a|^2 + (a . n)^2) (sph/operators.hpp,
  /// directional_wave_speed).
  std::vector<Vec3> wave_axis;
  std::vector<double> pressure;         ///< Pa (EOS materials; 0 otherwise)
  std::vector<Sym3> stress;             ///< Cauchy stress, global frame, tension positive, Pa
  std::vector<Sym3> artificial_stress;  ///< R_i of Monaghan 2000, Pa m6/kg2
  std::vector<std::int32_t> material;   ///< index into the solver's material table
  std::vector<std::int32_t> body;       ///< 0: projectile, 1: target, ...
  /// Where a particle lies in a laminate and whether the interfaces beside
  /// it have opened (docs/laminate.md, "Delamination that opens"): the
  /// level in the bits of laminate_level_mask (2b for a ply particle of the
  /// b-th block between interlayers, counted from the top; 2k + 1 for an
  /// interlayer particle of interface k; 0 outside a laminate), and
  /// laminate_open_below / laminate_open_above where the interlayer of its
  /// own lattice column below / above it has delaminated; the same two as
  /// they were one step before (laminate_was_open_*, so that a pair's first
  /// step as a cut pair can be told); in the bits of laminate_rest_mask, the
  /// rest distance of its interface contact springs as a share of d0 (0: d0
  /// itself; sph/operators.hpp, compute_interface_contact).
  std::vector<std::uint32_t> laminate_tag;

  // --- owned-only fields, owned entries ---
  std::vector<Vec3> acceleration;       ///< m/s2
  std::vector<double> internal_energy;  ///< J/kg, specific
  std::vector<double> energy_rate;      ///< J/(kg s)
  std::vector<double> density_rate;     ///< kg/(m3 s)
  std::vector<Mat3> velocity_gradient;  ///< L = grad v, 1/s
  /// The stress each material integrates, Pa: the deviator S of isotropic
  /// (EOS) materials; the whole stress in the material axes for orthotropic ones.
  std::vector<Sym3> material_stress;
  std::vector<Mat3> material_axes;  ///< Q: columns are material axes 1, 2, 3 (docs/physics.md 4.1)
  std::vector<std::uint8_t> held;   ///< 1: velocity held at zero (fixed region)
  std::vector<std::uint32_t> id;    ///< stable particle number (output, restart)
  std::vector<Vec3> initial_position;  ///< m, for displacements and bounding checks

  // --- laminate and damage history (cold), owned entries ---
  std::vector<std::int32_t> ply;        ///< ply index from the top (0), -1 outside a laminate
  std::vector<std::int32_t> interface;  ///< interface index of an interlayer particle, else -1
  std::vector<float> ply_angle;      ///< degrees, the fibre angle of the particle's ply (0 outside)
  std::vector<std::uint8_t> damage;  ///< damage mode flags (damage/chang_chang.hpp), permanent
  std::vector<std::array<float, 5>> damage_time;  ///< s, when each mode was reached; -1: not
  std::vector<std::array<float, 5>> shear_share;  ///< shear part of the criterion at onset (Fig. 7)
  /// Engineering shear strains 12 and 31 and their largest magnitudes so far,
  /// for the nonlinear in-plane shear of the Appendix (Eq. 7).
  std::vector<std::array<double, 4>> shear_strain;

  // --- plastic state (docs/materials.md), on demand: sized to the owned
  // particles by the solver only where a material is plastic
  // (prepare_plastic_fields, solver/material_update.hpp), empty otherwise ---
  std::vector<double> plastic_strain;  ///< equivalent plastic strain eps_p
  /// K: the plastic material's, from its reference temperature on; 0 for a
  /// particle whose material has none.
  std::vector<double> temperature;
  /// Johnson-Cook damage D (Johnson & Cook 1985, Eq. 1); 1: failed (no shear, no tension).
  std::vector<double> jc_damage;

  // --- the solver's working arrays (solver/solver.hpp), sized by the solver ---
  std::vector<Vec3> reference_position;  ///< m, positions at the last neighbour rebuild (owned)
  std::vector<Vec3> half_velocity;       ///< m/s, v at the half step (owned)
  /// sigma : D / rho, W/kg, strain_rate energy form only (owned).
  std::vector<double> strain_power;
  // FailureStress::kernel_average only (solver/failure_stress.hpp): the trial
  // stress (global frame) and volume m / rho_{n+1} of owned particles and
  // ghosts; rho_n of owned particles (the strain_rate energy form's
  // mid-step density); the average and its weight (owned).
  std::vector<Sym3> trial_stress;         ///< Pa
  std::vector<double> trial_volume;       ///< m3
  std::vector<double> trial_old_density;  ///< kg/m3
  std::vector<Sym3> judged_stress;        ///< Pa
  std::vector<double> judged_weight;      ///< sum_j V_j W_ij, 1
  /// sph.viscosity_switch = balsara only: each particle's Balsara factor
  /// |div v| / (|div v| + |curl v| + 1e-4 c / h), owned and ghosts
  /// (sph/operators.hpp, balsara_factor).
  std::vector<double> viscosity_switch;
  /// laminate.matrix_cracks_open only: where the open matrix cracks beside
  /// each particle lie (CrackSides), owned and ghosts.
  std::vector<CrackSides> crack_sides;
  /// laminate.matrix_cracks_open only: the initial positions, owned and
  /// ghosts (mirrored as points), from which crack_cut counts a pair's
  /// rows: material rows, so that no pair leaves or joins the cut ones as
  /// the material deforms.
  std::vector<Vec3> crack_origin;
  /// sph.momentum = corrected only: the correction each particle's velocity
  /// gradient was taken with, M_i^-1 (the identity where M_i fell back),
  /// owned and ghosts (sph/operators.hpp, finish_velocity_gradient).
  std::vector<Mat3> gradient_correction;

  // --- ghost bookkeeping, size() - owned entries ---
  std::vector<GhostLink> ghost_link;

  std::size_t owned() const { return owned_; }
  std::size_t size() const { return position.size(); }
  std::size_t ghosts() const { return size() - owned_; }
  /// The runs of ghosts by their kind of source, in ghost order.
  const std::vector<GhostRun>& ghost_runs() const { return ghost_runs_; }
  /// The index of the first remote ghost (size() where there is none). The
  /// remote ghosts come after every mirror ghost (they are appended last,
  /// Backend::build_neighbours), so a neighbour row's remote entries are
  /// its last ones; std::logic_error where a mirror ghost follows one.
  std::size_t remote_ghosts_begin() const;

  /// Append one owned particle (all ghosts must have been dropped first):
  /// every field's initial value of particle_field_table, then those given here.
  std::size_t add(const Vec3& x, const Vec3& v, double mass, double density, double h, double dp,
                  std::int32_t material, std::int32_t body);

  /// Drop every ghost.
  void clear_ghosts();
  /// Append `count` mirror ghosts, ghost k mirroring `links[k].source` across
  /// `links[k].planes`, their fields filled by threads (refresh_ghost).
  void add_ghosts(const GhostLink* links, std::size_t count,
                  const std::vector<MirrorPlane>& planes);
  /// Append `count` remote ghosts (GhostSource::remote), their fields sized
  /// and left for the halo exchange to fill (parallel/domain.hpp).
  void add_remote_ghosts(std::size_t count);
  /// The owned count after a migration (parallel/domain.hpp) has resized
  /// every sized field to `count` entries; there must be no ghosts.
  void set_owned_after_migration(std::size_t count);
  /// Copy the ghost-copied hot fields (GhostCopy, particle_field_table) of
  /// mirror ghost g from its source, with the mirror transform.
  void refresh_ghost(std::size_t g, const std::vector<MirrorPlane>& planes);
  /// Copy the ghost-copied hot fields of every mirror ghost from its source,
  /// run by run: positions reflected, the normal velocity component and the
  /// shear stresses that involve the normal axis negated (docs/physics.md
  /// 6). Remote ghosts are left to the halo exchange.
  void refresh_ghosts(const std::vector<MirrorPlane>& planes);
  /// Give the ghosts of `values` (an array of this store's layout, sized to
  /// size() here) their sources' values as the mirror maps a T (MirrorImage):
  /// for an array that is not a hot field, filled on the owned particles
  /// after the last ghost refresh (the trial stress of the kernel average).
  /// Remote ghosts are left as they are (a distributed run exchanges them).
  template <class T>
  void copy_to_ghosts(std::vector<T>& values, const std::vector<MirrorPlane>& planes) const;
  /// copy_to_ghosts for an array of positions: each ghost's its source's
  /// mirrored as a point (MirrorImage::point).
  void copy_points_to_ghosts(std::vector<Vec3>& points,
                             const std::vector<MirrorPlane>& planes) const;

  /// Release spare capacity left by add(), so that a built model holds only
  /// what it uses.
  void shrink_to_fit();
  /// Make room for `count` owned particles, so that add() does not grow the
  /// arrays by doubling (which would double the peak memory of a build).
  void reserve(std::size_t count);
  /// Make room for `count` ghosts, so that adding them allocates each array once.
  void reserve_ghosts(std::size_t count);

  /// Bytes held by all arrays (capacity), for memory reports.
  std::size_t bytes() const;

 private:
  std::size_t owned_ = 0;
  std::vector<GhostRun> ghost_runs_;
};

/// The ghosts of a distributed run whose values other ranks hold
/// (GhostSource::remote; parallel/domain.hpp implements it). A backend makes
/// them after the mirror ghosts at each neighbour build and refreshes them
/// after the mirror ghosts at each ghost refresh.
class RemoteGhosts {
 public:
  virtual ~RemoteGhosts() = default;
  /// Append as remote ghosts every particle of the other ranks (owned or
  /// mirror ghost there) within `range` of this rank's box.
  virtual void append(ParticleStore& s, double range) = 0;
  /// Give the remote ghosts their owners' current ghost-copied fields.
  virtual void refresh(ParticleStore& s) = 0;
  /// The same in two halves, so that the messages travel while the caller
  /// works on the particles it has (the pair loops' heads, RemoteRows in
  /// sph/pair_loops.hpp): start_refresh() sends this rank's values;
  /// finish_refresh() waits for the others' and gives them to the remote
  /// ghosts (a no-op when none is on its way). Nothing may read a remote
  /// ghost in between; progress() lets the messages move meanwhile.
  virtual void start_refresh(ParticleStore& s) = 0;
  virtual void progress() = 0;
  virtual void finish_refresh(ParticleStore& s) = 0;
};

/// The registry of the particle fields: every array of ParticleStore, once,
/// in the order checkpoints save them. The flags: extent, ghost copy,
/// checkpoint group, place in a frame (FieldFlags); the last argument, where
/// given, is a new particle's value. The static_asserts below it fail to
/// compile when a member has no line here or a line is wrong.
inline constexpr auto particle_field_table = [] {
  using P = ParticleStore;
  return std::tuple{
      // clang-format off
    // Hot: owned and ghosts.
    field(&P::position, "position", "m", {Extent::owned_and_ghosts, GhostCopy::point, Saved::particles}),
    field(&P::velocity, "velocity", "m/s", {Extent::owned_and_ghosts, GhostCopy::value, Saved::particles, 3}),
    field(&P::mass, "mass", "kg", {Extent::owned_and_ghosts, GhostCopy::value, Saved::particles, 7}),
    field(&P::density, "density", "kg/m3", {Extent::owned_and_ghosts, GhostCopy::value, Saved::particles, 4}),
    field(&P::smoothing, "smoothing", "m", {Extent::owned_and_ghosts, GhostCopy::value, Saved::particles, 9}),
    field(&P::spacing, "spacing", "m", {Extent::owned_and_ghosts, GhostCopy::value, Saved::particles}),
    field(&P::sound_speed, "sound_speed", "m/s", {Extent::owned_and_ghosts, GhostCopy::value, Saved::particles}),
    field(&P::wave_axis, "wave_axis", "m/s", {Extent::owned_and_ghosts, GhostCopy::value, Saved::particles}),
    field(&P::pressure, "pressure", "Pa", {Extent::owned_and_ghosts, GhostCopy::value, Saved::particles, 5}),
    field(&P::stress, "stress", "Pa", {Extent::owned_and_ghosts, GhostCopy::value, Saved::particles, 6}),
    field(&P::artificial_stress, "artificial_stress", "Pa m6/kg2", {Extent::owned_and_ghosts, GhostCopy::value, Saved::particles}),
    field(&P::material, "material", "", {Extent::owned_and_ghosts, GhostCopy::value, Saved::particles, 2}),
    field(&P::body, "body", "", {Extent::owned_and_ghosts, GhostCopy::value, Saved::particles, 1}),
    field(&P::laminate_tag, "laminate_tag", "", {Extent::owned_and_ghosts, GhostCopy::value, Saved::particles}),
    // Owned only.
    field(&P::acceleration, "acceleration", "m/s2", {.saved = Saved::particles}),
    field(&P::internal_energy, "internal_energy", "J/kg", {.saved = Saved::particles, .frame_at = 8}),
    field(&P::energy_rate, "energy_rate", "J/(kg s)", {.saved = Saved::particles}),
    field(&P::density_rate, "density_rate", "kg/(m3 s)", {.saved = Saved::particles}),
    field(&P::velocity_gradient, "velocity_gradient", "1/s", {.saved = Saved::particles}),
    field(&P::material_stress, "material_stress", "Pa", {.saved = Saved::particles}),
    field(&P::material_axes, "material_axes", "", {.saved = Saved::particles}, Mat3::identity()),
    field(&P::held, "held", "", {.saved = Saved::particles, .frame_at = 10}),
    field(&P::id, "id", "", {.saved = Saved::particles, .frame_at = 0}),  // add() numbers them
    field(&P::initial_position, "initial_position", "m", {.saved = Saved::particles}),
    field(&P::ply, "ply", "", {.saved = Saved::particles, .frame_at = 11}, -1),
    field(&P::interface, "interface", "", {.saved = Saved::particles, .frame_at = 13}, -1),
    field(&P::ply_angle, "ply_angle", "deg", {.saved = Saved::particles, .frame_at = 12}),
    field(&P::damage, "damage", "", {.saved = Saved::particles, .frame_at = 14, .per_mode = true}),
    field(&P::damage_time, "damage_time", "s", {.saved = Saved::particles, .frame_at = 15, .whole = false, .per_mode = true, .frame_name = "onset"}, {-1.0f, -1.0f, -1.0f, -1.0f, -1.0f}),
    field(&P::shear_share, "shear_share", "1", {.saved = Saved::particles, .frame_at = 16, .whole = false, .per_mode = true}),
    field(&P::shear_strain, "shear_strain", "", {.saved = Saved::particles}),
    // The plastic state: on demand, saved and in frames only where sized
    // (solver/solver_state.cpp, run/particle_frames.cpp), so that a case
    // without a plastic material keeps its memory, checkpoints and frames.
    field(&P::plastic_strain, "plastic_strain", "1", {.extent = Extent::on_demand, .saved = Saved::particles, .frame_at = 17}),
    field(&P::temperature, "temperature", "K", {.extent = Extent::on_demand, .saved = Saved::particles, .frame_at = 18}),
    field(&P::jc_damage, "jc_damage", "1", {.extent = Extent::on_demand, .saved = Saved::particles, .frame_at = 19}),
    // The solver's working arrays. Only the rebuild positions are state; the
    // others are written by every step before it reads them.
    field(&P::reference_position, "reference_position", "m", {.extent = Extent::on_demand, .saved = Saved::solver}),
    field(&P::half_velocity, "half_velocity", "m/s", {.extent = Extent::on_demand}),
    field(&P::strain_power, "strain_power", "W/kg", {.extent = Extent::on_demand}),
    field(&P::trial_stress, "trial_stress", "Pa", {.extent = Extent::on_demand, .ghost = GhostCopy::value}),
    field(&P::trial_volume, "trial_volume", "m3", {.extent = Extent::on_demand, .ghost = GhostCopy::value}),
    field(&P::trial_old_density, "trial_old_density", "kg/m3", {.extent = Extent::on_demand}),
    field(&P::judged_stress, "judged_stress", "Pa", {.extent = Extent::on_demand}),
    field(&P::judged_weight, "judged_weight", "1", {.extent = Extent::on_demand}),
    field(&P::viscosity_switch, "viscosity_switch", "1", {.extent = Extent::on_demand, .ghost = GhostCopy::value}),
    field(&P::gradient_correction, "gradient_correction", "1", {.extent = Extent::on_demand, .ghost = GhostCopy::value}),
    field(&P::crack_sides, "crack_sides", "rows", {.extent = Extent::on_demand, .ghost = GhostCopy::value, .saved = Saved::particles}),
    field(&P::crack_origin, "crack_origin", "m", {.extent = Extent::on_demand, .ghost = GhostCopy::point}),
      // clang-format on
  };
}();

/// Call f(entry) for each entry of particle_field_table that Keep(entry)
/// selects (decided at compile time), in table order; f reaches the array as
/// `store.*entry.member`.
template <auto Keep = every_field, class F>
constexpr void for_each_particle_field(F&& f) {
  for_each_entry<particle_field_table, Keep>(static_cast<F&&>(f));
}

/// Every member of ParticleStore but its ghost bookkeeping is in the table:
/// a member added without its line fails here.
static_assert(sizeof(ParticleStore) ==
                  std::tuple_size_v<decltype(particle_field_table)> * sizeof(std::vector<double>) +
                      sizeof(std::vector<GhostLink>) + sizeof(std::vector<GhostRun>) +
                      sizeof(std::size_t),
              "ParticleStore gained or lost an array: give it its line in particle_field_table");

namespace detail {
// True when no two entries of the table name one member or share a name.
constexpr bool particle_fields_distinct() {
  bool distinct = true;
  for_each_particle_field([&](const auto& a) {
    for_each_particle_field([&](const auto& b) {
      if (static_cast<const void*>(&a) == static_cast<const void*>(&b)) return;
      if (a.name == b.name) distinct = false;
      if constexpr (std::is_same_v<decltype(a), decltype(b)>)
        if (a.member == b.member) distinct = false;
    });
  });
  return distinct;
}
// True when the frame places of the table are 0, 1, ..., each once.
constexpr bool frame_places_run_on() {
  int count = 0;
  for_each_particle_field([&](const auto& f) { count += f.in_frame(); });
  for (int at = 0; at < count; ++at) {
    int found = 0;
    for_each_particle_field([&](const auto& f) { found += f.flags.frame_at == at; });
    if (found != 1) return false;
  }
  return true;
}
// True when only Vec3 fields are mirrored as points, and only fields that
// ghosts have (now or on demand) are copied to them.
constexpr bool ghost_copies_fit() {
  bool fit = true;
  for_each_particle_field([&](const auto& f) {
    using T = typename std::decay_t<decltype(f)>::value_type;
    if (f.flags.ghost == GhostCopy::point && !std::is_same_v<T, Vec3>) fit = false;
    if (f.flags.ghost != GhostCopy::none && f.flags.extent == Extent::owned) fit = false;
  });
  return fit;
}
}  // namespace detail
static_assert(detail::particle_fields_distinct(),
              "particle_field_table lists a member or a name twice");
static_assert(detail::frame_places_run_on(),
              "the frame places (frame_at) of particle_field_table must be 0, 1, ..., each once");
static_assert(detail::ghost_copies_fit(),
              "particle_field_table: a ghost copy of a field that ghosts do not carry, or a "
              "non-Vec3 mirrored as a point");

/// The bits of ParticleStore::laminate_tag.
inline constexpr std::uint32_t laminate_level_mask = 0xFFu;
inline constexpr std::uint32_t laminate_open_below = 0x100u;
inline constexpr std::uint32_t laminate_open_above = 0x200u;
inline constexpr std::uint32_t laminate_was_open_below = 0x400u;
inline constexpr std::uint32_t laminate_was_open_above = 0x800u;
inline constexpr std::uint32_t laminate_rest_mask = 0xFFFF0000u;
inline constexpr int laminate_rest_shift = 16;
inline constexpr double laminate_rest_unit = 65535.0;  ///< laminate_rest_mask >> shift

/// The rest share (0, 1] a tag holds (1 where unset).
inline double laminate_rest_share(std::uint32_t tag) {
  const std::uint32_t q = tag >> laminate_rest_shift;
  return q == 0 ? 1.0 : q / laminate_rest_unit;
}

/// True when the pair of particles with laminate tags ti and tj couples two
/// sides of an opened interface (docs/laminate.md): their levels differ and
/// the upper one's column is open below it or the lower one's open above
/// it. An interlayer particle that has delaminated carries both bits, so it
/// is cut from both sides. Particles of one level are never cut.
inline bool laminate_pair_cut(std::uint32_t ti, std::uint32_t tj) {
  const std::uint32_t li = ti & laminate_level_mask, lj = tj & laminate_level_mask;
  if (li == lj) return false;
  const std::uint32_t upper = li < lj ? ti : tj, lower = li < lj ? tj : ti;
  return ((upper & laminate_open_below) | (lower & laminate_open_above)) != 0;
}

/// laminate_pair_cut() as the tags stood one step before.
inline bool laminate_pair_was_cut(std::uint32_t ti, std::uint32_t tj) {
  const std::uint32_t keep = laminate_level_mask;
  return laminate_pair_cut((ti & keep) | ((ti >> 2) & (laminate_open_below | laminate_open_above)),
                           (tj & keep) | ((tj >> 2) & (laminate_open_below | laminate_open_above)));
}

/// True when the pair (i, j) of `s` is cut: by an opened interface
/// (laminate_pair_cut) or, where the store has crack sides, by an open
/// matrix crack (crack_cut, on the crack origins). What the reference
/// operators and the optimised loops leave out where pairs are cut.
inline bool pair_cut(const ParticleStore& s, std::size_t i, std::size_t j) {
  if (laminate_pair_cut(s.laminate_tag[i], s.laminate_tag[j])) return true;
  return !s.crack_sides.empty() && crack_pair_cut(s.crack_sides.data(), s.crack_origin.data(),
                                                  s.spacing.data(), i, j, &CrackSides::now);
}

/// pair_cut() as the tags and crack sides stood one step before.
inline bool pair_was_cut(const ParticleStore& s, std::size_t i, std::size_t j) {
  if (laminate_pair_was_cut(s.laminate_tag[i], s.laminate_tag[j])) return true;
  return !s.crack_sides.empty() && crack_pair_cut(s.crack_sides.data(), s.crack_origin.data(),
                                                  s.spacing.data(), i, j, &CrackSides::was);
}

/// The mirror image of a point across a plane.
inline Vec3 mirror(const Vec3& x, const MirrorPlane& p) {
  Vec3 r = x;
  r[p.axis] = 2.0 * p.offset - x[p.axis];
  return r;
}

}  // namespace lamina
