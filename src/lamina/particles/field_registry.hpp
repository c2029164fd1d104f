#pragma once
/// The vocabulary of a particle field registry: what one entry says about a
/// per-particle array (name, unit, element type, which particles have it,
/// whether ghosts copy it, whether checkpoints keep it, how a frame shows
/// it), and the compile-time loop over a table of entries. The table of the
/// particle store is in particles/store.hpp; this header knows no field.
///
/// The table is a std::tuple of FieldInfo values, one per array, each naming
/// its array by a member pointer: the arrays themselves stay plain typed
/// vectors that the pair loops index directly, and the generic code (add,
/// ghosts, checkpoint, frames; later the halo exchange and migration) visits
/// the entries with a fold, each visit compiled for its field's type.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "lamina/core/tensor.hpp"

namespace lamina {

/// The scalar type of a field's values, as checkpoints store them.
enum class FieldScalar : std::uint8_t { float64, float32, int32, uint32, uint8 };

/// The scalar type and the number of scalars of one particle's value of type T.
template <class T>
struct FieldElement;
template <>
struct FieldElement<double> {
  static constexpr FieldScalar scalar = FieldScalar::float64;
  static constexpr std::size_t components = 1;
};
template <>
struct FieldElement<float> {
  static constexpr FieldScalar scalar = FieldScalar::float32;
  static constexpr std::size_t components = 1;
};
template <>
struct FieldElement<std::int32_t> {
  static constexpr FieldScalar scalar = FieldScalar::int32;
  static constexpr std::size_t components = 1;
};
template <>
struct FieldElement<std::uint32_t> {
  static constexpr FieldScalar scalar = FieldScalar::uint32;
  static constexpr std::size_t components = 1;
};
template <>
struct FieldElement<std::uint8_t> {
  static constexpr FieldScalar scalar = FieldScalar::uint8;
  static constexpr std::size_t components = 1;
};
template <>
struct FieldElement<Vec3> {
  static constexpr FieldScalar scalar = FieldScalar::float64;
  static constexpr std::size_t components = 3;
};
template <>
struct FieldElement<Sym3> {  // Voigt order xx, yy, zz, yz, xz, xy
  static constexpr FieldScalar scalar = FieldScalar::float64;
  static constexpr std::size_t components = 6;
};
template <>
struct FieldElement<Mat3> {  // row-major
  static constexpr FieldScalar scalar = FieldScalar::float64;
  static constexpr std::size_t components = 9;
};
template <class T, std::size_t N>
struct FieldElement<std::array<T, N>> {
  static constexpr FieldScalar scalar = FieldElement<T>::scalar;
  static constexpr std::size_t components = N * FieldElement<T>::components;
};

/// Bytes of one scalar.
constexpr std::size_t field_scalar_bytes(FieldScalar s) {
  switch (s) {
    case FieldScalar::float64:
      return 8;
    case FieldScalar::float32:
    case FieldScalar::int32:
    case FieldScalar::uint32:
      return 4;
    case FieldScalar::uint8:
      return 1;
  }
  return 0;
}

/// True when a T is nothing but its scalars, so that its array may be copied
/// as raw bytes (checkpoints, and later the message buffers of MPI).
template <class T>
constexpr bool plain_field_element() {
  return std::is_trivially_copyable_v<T> &&
         sizeof(T) == FieldElement<T>::components * field_scalar_bytes(FieldElement<T>::scalar);
}

/// Which particles a field has entries for, and so who sizes it.
enum class Extent : std::uint8_t {
  /// Owned particles and ghosts (the hot fields the pair loops read of a
  /// neighbour): add() appends to it, the ghost functions size its ghost part.
  owned_and_ghosts,
  /// Owned particles only: add() appends to it.
  owned,
  /// A working array of the solver, sized by the solver when its model needs
  /// it (empty otherwise, so that a model pays only for what it uses).
  on_demand,
};

/// How a ghost takes a field's value from its source.
enum class GhostCopy : std::uint8_t {
  none,  ///< ghosts do not carry it
  /// As the mirror maps its type: a scalar or tag as it is, a Vec3 as a
  /// direction (the normal component negated), a Sym3 as a tensor (R s R).
  value,
  point,  ///< a Vec3 position: mirrored across the plane
};

/// Whether, and under which group, a checkpoint keeps a field (dataset
/// `<group>/<name>`).
enum class Saved : std::uint8_t {
  no,         ///< recomputed (or written by every step before it is read)
  particles,  ///< "particles/<name>"
  solver,     ///< "solver/<name>": the solver's own state
};

/// The group name of a Saved value ("" for Saved::no).
constexpr std::string_view saved_group(Saved s) {
  switch (s) {
    case Saved::particles:
      return "particles";
    case Saved::solver:
      return "solver";
    case Saved::no:
      break;
  }
  return "";
}

/// Flags of a FieldInfo, apart so that a table line can name only those it sets.
struct FieldFlags {
  Extent extent = Extent::owned;
  GhostCopy ghost = GhostCopy::none;
  Saved saved = Saved::no;
  /// The field's place among the arrays of a frame (run/particle_frames.hpp),
  /// counted from 0; -1: not in frames. The places of a table run 0, 1, ...
  int frame_at = -1;
  /// In a frame, one array under the field's name (a Sym3 in VTK's tensor order).
  bool whole = true;
  /// In a frame, one scalar array per damage mode, `<frame_name>_<mode>`,
  /// after every whole array, mode by mode in the order of frame_at: of a
  /// std::array its mode's slot, of damage flags its mode's bit.
  bool per_mode = false;
  std::string_view frame_name = {};  ///< the per-mode arrays' prefix, if not the name
};

/// One entry of a field table: the array `Owner::*member` of T per particle.
template <class Owner, class T>
struct FieldInfo {
  using value_type = T;
  std::vector<T> Owner::*member;
  std::string_view name;  ///< the member's name, the checkpoint's and the frame's
  std::string_view unit;  ///< SI, as frames write it ("" for indices and flags)
  FieldFlags flags;
  T initial{};  ///< a new particle's value (add() then sets those it is given)

  constexpr bool has_ghosts() const { return flags.extent == Extent::owned_and_ghosts; }
  constexpr bool added() const { return flags.extent != Extent::on_demand; }
  constexpr bool refreshed() const { return has_ghosts() && flags.ghost != GhostCopy::none; }
  constexpr bool saved() const { return flags.saved != Saved::no; }
  constexpr bool in_frame() const { return flags.frame_at >= 0; }
  constexpr std::string_view frame_prefix() const {
    return flags.frame_name.empty() ? name : flags.frame_name;
  }
};

/// A table entry for `member` (T deduced from it).
template <class Owner, class T>
constexpr FieldInfo<Owner, T> field(std::vector<T> Owner::*member, std::string_view name,
                                    std::string_view unit, FieldFlags flags, T initial = T{}) {
  return {member, name, unit, flags, initial};
}

/// Call f(entry) for each entry of the constant `Table` that Keep(entry)
/// selects, in table order. Keep is evaluated at compile time, so that a hot
/// loop (the ghost refresh) holds only the code of the fields it touches.
template <const auto& Table, auto Keep, class F>
constexpr void for_each_entry(F&& f) {
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    (
        [&] {
          if constexpr (Keep(std::get<I>(Table))) f(std::get<I>(Table));
        }(),
        ...);
  }
  (std::make_index_sequence<std::tuple_size_v<std::remove_cvref_t<decltype(Table)>>>{});
}

/// The Keep of for_each_entry that takes every entry.
inline constexpr auto every_field = [](const auto&) { return true; };

/// Keeps by a field's extent and ghost copy (FieldEntry::added, has_ghosts,
/// refreshed): the fields add() grows, those that hold ghosts, and those a
/// ghost refresh copies.
inline constexpr auto added_fields = [](const auto& f) { return f.added(); };
inline constexpr auto ghost_fields = [](const auto& f) { return f.has_ghosts(); };
inline constexpr auto refreshed_fields = [](const auto& f) { return f.refreshed(); };

}  // namespace lamina
