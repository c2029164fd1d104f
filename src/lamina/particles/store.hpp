#pragma once
/// Structure-of-arrays particle store.
///
/// Indices [0, owned) are the particles this process integrates. Indices
/// [owned, size()) are ghosts: copies of other particles that the pair loops
/// read like any other neighbour (mirror images across symmetry planes now;
/// halo particles of neighbouring MPI domains later). Each ghost knows where
/// its values come from (GhostLink), and `refresh_ghosts` copies them with the
/// transform the link describes. The pair loops never know whether a
/// neighbour is a ghost.
///
/// Hot fields (read by the pair loops) and cold fields (history, bookkeeping)
/// live in separate arrays; every field has a name that output uses.
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "lamina/core/tensor.hpp"

namespace lamina {

/// A plane x_axis = offset across which particles are mirrored.
struct MirrorPlane {
  int axis = 0;         ///< 0: x, 1: y, 2: z
  double offset = 0.0;  ///< position of the plane along that axis, m
};

/// Where a ghost's values come from: an owned particle, mirrored across the
/// planes whose bits are set in `planes` (applied in increasing plane index).
struct GhostLink {
  std::uint32_t source = 0;
  std::uint32_t planes = 0;
};

class ParticleStore {
 public:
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

  // --- ghost bookkeeping, size() - owned entries ---
  std::vector<GhostLink> ghost_link;

  std::size_t owned() const { return owned_; }
  std::size_t size() const { return position.size(); }
  std::size_t ghosts() const { return size() - owned_; }

  /// Append one owned particle (all ghosts must have been dropped first).
  std::size_t add(const Vec3& x, const Vec3& v, double mass, double density, double h, double dp,
                  std::int32_t material, std::int32_t body);

  /// Drop every ghost.
  void clear_ghosts();
  /// Append `count` ghosts, ghost k mirroring `links[k].source` across
  /// `links[k].planes`, their fields filled by threads (refresh_ghost).
  void add_ghosts(const GhostLink* links, std::size_t count,
                  const std::vector<MirrorPlane>& planes);
  /// Copy the hot fields of ghost g from its source, with the mirror transform.
  void refresh_ghost(std::size_t g, const std::vector<MirrorPlane>& planes);
  /// Copy the hot fields of every ghost from its source, with the mirror
  /// transform: positions reflected, the normal velocity component and the
  /// shear stresses that involve the normal axis negated (docs/physics.md 6).
  void refresh_ghosts(const std::vector<MirrorPlane>& planes);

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
};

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

/// The mirror image of a point across a plane.
inline Vec3 mirror(const Vec3& x, const MirrorPlane& p) {
  Vec3 r = x;
  r[p.axis] = 2.0 * p.offset - x[p.axis];
  return r;
}

}  // namespace lamina
