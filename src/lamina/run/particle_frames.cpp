#include "lamina/run/particle_frames.hpp"

#include <cmath>
#include <cstdint>
#include <string>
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

// The standard output fields of particle_fields (see its comment), the one
// definition that both the fields in memory and the frames written straight
// from the particles come from. The fields refer to `store`.
std::vector<LazyField> standard_fields(const ParticleStore& store) {
  const auto displacement = [&store](std::size_t i) {
    return store.position[i] - store.initial_position[i];
  };
  // VTK's symmetric tensor order, not the store's Voigt order.
  const auto stress = [&store](std::size_t first, std::size_t count, double* out) {
    for (std::size_t i = first; i < first + count; ++i) {
      const Sym3& t = store.stress[i];
      for (const double value : {t.xx, t.yy, t.zz, t.xy, t.yz, t.xz}) *out++ = value;
    }
  };
  // sigma_vm = sqrt(3 J2): the pressure part of the stress drops out.
  const auto von_mises = [&store](std::size_t i) { return std::sqrt(3.0 * j2(store.stress[i])); };

  std::vector<LazyField> fields;
  fields.push_back({.name = "id", .unit = "", .values = scalars_of(store.id)});
  fields.push_back({.name = "body", .unit = "", .values = scalars_of(store.body)});
  fields.push_back({.name = "material", .unit = "", .values = scalars_of(store.material)});
  fields.push_back({.name = "velocity",
                    .unit = "m/s",
                    .components = 3,
                    .values = vectors([&store](std::size_t i) { return store.velocity[i]; })});
  fields.push_back(
      {.name = "displacement", .unit = "m", .components = 3, .values = vectors(displacement)});
  fields.push_back({.name = "density", .unit = "kg/m3", .values = scalars_of(store.density)});
  fields.push_back({.name = "pressure", .unit = "Pa", .values = scalars_of(store.pressure)});
  fields.push_back({.name = "stress",
                    .unit = "Pa",
                    .components = 6,
                    .values = ValueSource<double>{stress},
                    .component_names = {"XX", "YY", "ZZ", "XY", "YZ", "XZ"}});
  fields.push_back({.name = "von_mises", .unit = "Pa", .values = scalars(von_mises)});
  fields.push_back({.name = "mass", .unit = "kg", .values = scalars_of(store.mass)});
  fields.push_back(
      {.name = "internal_energy", .unit = "J/kg", .values = scalars_of(store.internal_energy)});
  fields.push_back({.name = "smoothing", .unit = "m", .values = scalars_of(store.smoothing)});
  fields.push_back({.name = "held", .unit = "", .values = scalars_of(store.held)});

  // Laminate and damage (docs/physics.md 7): ply index, interlayer interface,
  // a flag per mode, the time each mode was reached (-1: not) and the shear
  // share of its criterion at that moment (the paper's Fig. 7).
  fields.push_back({.name = "ply", .unit = "", .values = scalars_of(store.ply)});
  fields.push_back({.name = "ply_angle", .unit = "deg", .values = scalars_of(store.ply_angle)});
  fields.push_back({.name = "interface", .unit = "", .values = scalars_of(store.interface)});
  fields.push_back({.name = "damage", .unit = "", .values = scalars_of(store.damage)});
  for (int mode = 0; mode < damage_mode_count; ++mode) {
    const std::string name(damage_mode_name(mode));
    const auto slot = static_cast<std::size_t>(mode);
    const auto flag = [&store, bit = damage_mode_flag(mode)](std::size_t i) {
      return static_cast<std::uint8_t>((store.damage[i] & bit) != 0);
    };
    const auto onset = [&store, slot](std::size_t i) { return store.damage_time[i][slot]; };
    const auto share = [&store, slot](std::size_t i) { return store.shear_share[i][slot]; };
    fields.push_back({.name = "damage_" + name, .unit = "", .values = scalars(flag)});
    fields.push_back({.name = "onset_" + name, .unit = "s", .values = scalars(onset)});
    fields.push_back({.name = "shear_share_" + name, .unit = "1", .values = scalars(share)});
  }
  return fields;
}

}  // namespace

AtomicFile write_particle_frame(const std::filesystem::path& path, const ParticleStore& store,
                                double time) {
  return write_vtu_lazy(path, owned_positions(store), standard_fields(store), time);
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
