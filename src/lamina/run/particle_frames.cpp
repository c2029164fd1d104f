#include "lamina/run/particle_frames.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "lamina/damage/chang_chang.hpp"
#include "lamina/particles/store.hpp"

namespace lamina {
namespace {

// A scalar field whose value at point i is value(i).
template <class F>
auto scalars(F value) {
  using T = std::remove_cvref_t<std::invoke_result_t<F&, std::size_t>>;
  return ValueSource<T>{[value](std::size_t first, std::size_t count, T* out) {
    for (std::size_t k = 0; k < count; ++k) out[k] = value(first + k);
  }};
}

// A scalar field that is `array` as it is.
template <class T>
ValueSource<T> scalars_of(const std::vector<T>& array) {
  return scalars([&array](std::size_t i) { return array[i]; });
}

// A vector field whose value at point i is vector(i), as x, y, z.
template <class F>
ValueSource<double> vectors(F vector) {
  return {[vector](std::size_t first, std::size_t count, double* out) {
    for (std::size_t k = 0; k < count; ++k, out += 3) {
      const Vec3 v = vector(first + k);
      out[0] = v.x;
      out[1] = v.y;
      out[2] = v.z;
    }
  }};
}

// The registry's fields in frames (particle_field_table, particles/store.hpp).
constexpr auto whole_in_frame = [](const auto& f) { return f.in_frame() && f.flags.whole; };
constexpr auto per_mode_in_frame = [](const auto& f) { return f.in_frame() && f.flags.per_mode; };

constexpr int frame_places() {
  int count = 0;
  for_each_particle_field([&](const auto& f) { count += f.in_frame(); });
  return count;
}

// The frame array of a whole field; it refers to `store`.
template <class Field>
LazyField whole_field(const Field& f, const ParticleStore& store) {
  using T = typename Field::value_type;
  const std::vector<T>& array = store.*f.member;
  LazyField field;
  field.name = f.name;
  field.unit = f.unit;
  if constexpr (std::is_arithmetic_v<T>) {
    field.values = scalars_of(array);
  } else if constexpr (std::is_same_v<T, Vec3>) {
    field.components = 3;
    field.values = vectors([&array](std::size_t i) { return array[i]; });
  } else if constexpr (std::is_same_v<T, Sym3>) {
    // VTK's symmetric tensor order, not the store's Voigt order.
    field.components = 6;
    field.values = ValueSource<double>{[&array](std::size_t first, std::size_t count, double* out) {
      for (std::size_t i = first; i < first + count; ++i) {
        const Sym3& t = array[i];
        for (const double value : {t.xx, t.yy, t.zz, t.xy, t.yz, t.xz}) *out++ = value;
      }
    }};
    field.component_names = {"XX", "YY", "ZZ", "XY", "YZ", "XZ"};
  } else {
    static_assert(std::is_void_v<T>, "a frame shows scalars, Vec3 and Sym3 whole");
  }
  return field;
}

// The frame array of one damage mode of a per-mode field: `<prefix>_<mode>`.
template <class Field>
LazyField mode_field(const Field& f, const ParticleStore& store, int mode) {
  using T = typename Field::value_type;
  const std::vector<T>& array = store.*f.member;
  LazyField field;
  field.name = fmt::format("{}_{}", f.frame_prefix(), damage_mode_name(mode));
  field.unit = f.unit;
  if constexpr (std::is_same_v<T, std::uint8_t>) {  // mode flags: the mode's bit
    field.values = scalars([&array, bit = damage_mode_flag(mode)](std::size_t i) {
      return static_cast<std::uint8_t>((array[i] & bit) != 0);
    });
  } else if constexpr (std::tuple_size_v<T> == damage_mode_count) {  // a value per mode
    field.values = scalars(
        [&array, slot = static_cast<std::size_t>(mode)](std::size_t i) { return array[i][slot]; });
  } else {
    static_assert(std::is_void_v<T>, "a per-mode field holds mode flags or a value per mode");
  }
  return field;
}

// Arrays computed from the fields rather than held, each right after the
// field it is computed from.
void add_derived(std::string_view after, const ParticleStore& store,
                 std::vector<LazyField>& fields) {
  if (after == "velocity") {
    const auto displacement = [&store](std::size_t i) {
      return store.position[i] - store.initial_position[i];
    };
    fields.push_back(
        {.name = "displacement", .unit = "m", .components = 3, .values = vectors(displacement)});
  } else if (after == "stress") {
    // sigma_vm = sqrt(3 J2): the pressure part of the stress drops out.
    const auto von_mises = [&store](std::size_t i) { return std::sqrt(3.0 * j2(store.stress[i])); };
    fields.push_back({.name = "von_mises", .unit = "Pa", .values = scalars(von_mises)});
  }
}

// The standard output fields of particle_fields (see its comment), the one
// definition that both the fields in memory and the frames written straight
// from the particles come from: the whole arrays by their frame places in the
// registry, each followed by those derived from it, then per damage mode
// (docs/physics.md 7) its flag, onset time and shear share (the paper's
// Fig. 7). The fields refer to `store`.
std::vector<LazyField> standard_fields(const ParticleStore& store) {
  constexpr int places = frame_places();
  std::vector<LazyField> fields;
  for (int at = 0; at < places; ++at)
    for_each_particle_field<whole_in_frame>([&](const auto& f) {
      if (f.flags.frame_at != at) return;
      // An on-demand field the solver did not size (the plastic state of a
      // case without a plastic material) is not in its frames.
      if (!f.added() && (store.*f.member).size() < store.owned()) return;
      fields.push_back(whole_field(f, store));
      add_derived(f.name, store, fields);
    });
  for (int mode = 0; mode < damage_mode_count; ++mode)
    for (int at = 0; at < places; ++at)
      for_each_particle_field<per_mode_in_frame>([&](const auto& f) {
        if (f.flags.frame_at == at) fields.push_back(mode_field(f, store, mode));
      });
  return fields;
}

}  // namespace

AtomicFile write_particle_frame(const std::filesystem::path& path, const ParticleStore& store,
                                double time) {
  return write_vtu_lazy(path, owned_positions(store), standard_fields(store), time);
}

void write_particle_pieces_file(const std::filesystem::path& path, const ParticleStore& store,
                                const std::vector<std::string>& pieces, double time) {
  write_pvtu(path, standard_fields(store), pieces, time);
}

std::span<const Vec3> owned_positions(const ParticleStore& store) {
  return {store.position.data(), store.owned()};
}

std::vector<PointField> particle_fields(const ParticleStore& store) {
  std::vector<PointField> fields;
  for (const LazyField& field : standard_fields(store)) {
    fields.push_back(materialise(field, store.owned()));
  }
  return fields;
}

}  // namespace lamina
