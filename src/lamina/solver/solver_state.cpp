// The solver's side of checkpoints: its state as named arrays, and the way
// back that makes a resumed run take exactly the steps the saving run would.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <string_view>
#include <type_traits>

#include "lamina/core/error.hpp"
#include "lamina/solver/solver.hpp"

namespace lamina {
namespace {

// The scalar type and the number of scalars of one particle's value.
template <class T>
struct Element;
template <>
struct Element<double> {
  static constexpr StateScalar scalar = StateScalar::float64;
  static constexpr std::size_t components = 1;
};
template <>
struct Element<float> {
  static constexpr StateScalar scalar = StateScalar::float32;
  static constexpr std::size_t components = 1;
};
template <>
struct Element<std::int32_t> {
  static constexpr StateScalar scalar = StateScalar::int32;
  static constexpr std::size_t components = 1;
};
template <>
struct Element<std::uint32_t> {
  static constexpr StateScalar scalar = StateScalar::uint32;
  static constexpr std::size_t components = 1;
};
template <>
struct Element<std::uint8_t> {
  static constexpr StateScalar scalar = StateScalar::uint8;
  static constexpr std::size_t components = 1;
};
template <>
struct Element<Vec3> {
  static constexpr StateScalar scalar = StateScalar::float64;
  static constexpr std::size_t components = 3;
};
template <>
struct Element<Sym3> {  // Voigt order xx, yy, zz, yz, xz, xy
  static constexpr StateScalar scalar = StateScalar::float64;
  static constexpr std::size_t components = 6;
};
template <>
struct Element<Mat3> {  // row-major
  static constexpr StateScalar scalar = StateScalar::float64;
  static constexpr std::size_t components = 9;
};
template <class T, std::size_t N>
struct Element<std::array<T, N>> {
  static constexpr StateScalar scalar = Element<T>::scalar;
  static constexpr std::size_t components = N * Element<T>::components;
};

constexpr std::size_t scalar_size(StateScalar s) {
  switch (s) {
    case StateScalar::float64:
      return 8;
    case StateScalar::float32:
    case StateScalar::int32:
    case StateScalar::uint32:
      return 4;
    case StateScalar::uint8:
      return 1;
  }
  return 0;
}

// Copying raw bytes is only right for types that are nothing but their scalars.
template <class T>
constexpr bool plain_element() {
  return std::is_trivially_copyable_v<T> &&
         sizeof(T) == Element<T>::components * scalar_size(Element<T>::scalar);
}

// Every field of ParticleStore except the ghost links (ghosts are rebuilt),
// by the name checkpoints give it. The static_assert below fails to compile
// when the store gains a field, so that no field is silently left out.
template <class Store, class F>
void for_each_field(Store& s, F&& f) {
  f("particles/position", s.position);
  f("particles/velocity", s.velocity);
  f("particles/mass", s.mass);
  f("particles/density", s.density);
  f("particles/smoothing", s.smoothing);
  f("particles/spacing", s.spacing);
  f("particles/sound_speed", s.sound_speed);
  f("particles/wave_axis", s.wave_axis);
  f("particles/pressure", s.pressure);
  f("particles/stress", s.stress);
  f("particles/artificial_stress", s.artificial_stress);
  f("particles/material", s.material);
  f("particles/body", s.body);
  f("particles/laminate_tag", s.laminate_tag);
  f("particles/acceleration", s.acceleration);
  f("particles/internal_energy", s.internal_energy);
  f("particles/energy_rate", s.energy_rate);
  f("particles/density_rate", s.density_rate);
  f("particles/velocity_gradient", s.velocity_gradient);
  f("particles/material_stress", s.material_stress);
  f("particles/material_axes", s.material_axes);
  f("particles/held", s.held);
  f("particles/id", s.id);
  f("particles/initial_position", s.initial_position);
  f("particles/ply", s.ply);
  f("particles/interface", s.interface);
  f("particles/ply_angle", s.ply_angle);
  f("particles/damage", s.damage);
  f("particles/damage_time", s.damage_time);
  f("particles/shear_share", s.shear_share);
  f("particles/shear_strain", s.shear_strain);
}
constexpr std::size_t listed_fields = 31;
static_assert(sizeof(ParticleStore) == listed_fields * sizeof(std::vector<double>) +
                                           sizeof(std::vector<GhostLink>) + sizeof(std::size_t),
              "ParticleStore gained or lost a field: list it in for_each_field "
              "(solver/solver_state.cpp) so that checkpoints keep it");

const char* scalar_name(StateScalar s) {
  switch (s) {
    case StateScalar::float64:
      return "float64";
    case StateScalar::float32:
      return "float32";
    case StateScalar::int32:
      return "int32";
    case StateScalar::uint32:
      return "uint32";
    case StateScalar::uint8:
      return "uint8";
  }
  return "?";
}

// memcpy in 1 MB pieces shared among the threads: the run keeps a last good
// state every few steps (125 times in the paper case, 17 ms each on one
// thread), and one core does not draw the memory bandwidth two can.
void copy_in_parallel(void* to, const void* from, std::size_t bytes) {
  constexpr std::size_t piece = std::size_t{1} << 20;
  const std::size_t pieces = (bytes + piece - 1) / piece;
  auto* d = static_cast<unsigned char*>(to);
  const auto* s = static_cast<const unsigned char*>(from);
#pragma omp parallel for schedule(static) if (pieces > 1)
  for (std::size_t p = 0; p < pieces; ++p)
    std::memcpy(d + p * piece, s + p * piece, std::min(piece, bytes - p * piece));
}

}  // namespace

SolverState Solver::save_state() const {
  SolverState state;
  save_state(state);
  return state;
}

void Solver::save_state(SolverState& state) const {
  const std::size_t n = store_.owned();
  std::size_t k = 0;
  auto put = [&](std::string_view name, const auto& values) {
    using T = typename std::decay_t<decltype(values)>::value_type;
    static_assert(plain_element<T>());
    if (state.arrays.size() <= k) state.arrays.emplace_back();
    StateArray& a = state.arrays[k++];
    if (a.name != name) a.name = name;  // equal from the second save on: no allocation
    a.scalar = Element<T>::scalar;
    a.components = Element<T>::components;
    a.bytes.resize(n * sizeof(T));  // the same size again: no allocation
    copy_in_parallel(a.bytes.data(), values.data(), n * sizeof(T));
  };
  for_each_field(store_, put);
  // The solver's other per-particle arrays (half-step velocity, previous
  // energy rate, strain power) are written by every step before it reads them.
  put("solver/reference_position", reference_position_);
  state.arrays.resize(k);
  state.particles = n;
  state.time = time_;
  state.steps = steps_;
  state.first_dt = first_dt_;
  state.damage_released = damage_released_;
  state.rebuilds = rebuilds_;
  state.fallbacks = fallbacks_;
  state.contact = contact_;
}

void Solver::restore_state(const SolverState& state) {
  const std::size_t n = store_.owned();
  if (state.particles != n)
    throw InputError(fmt::format(
        "the saved state has {} particles; the model its case builds has {}", state.particles, n));
  std::vector<bool> used(state.arrays.size(), false);
  auto find = [&](std::string_view name) -> const StateArray& {
    for (std::size_t k = 0; k < state.arrays.size(); ++k)
      if (state.arrays[k].name == name) {
        used[k] = true;
        return state.arrays[k];
      }
    throw InputError(fmt::format("the saved state lacks the array \"{}\"", name));
  };
  auto check = [&](std::string_view name, const auto& values) -> const StateArray& {
    using T = typename std::decay_t<decltype(values)>::value_type;
    const StateArray& a = find(name);
    if (a.scalar != Element<T>::scalar || a.components != Element<T>::components ||
        a.bytes.size() != n * sizeof(T))
      throw InputError(fmt::format(
          "the saved array \"{}\" holds {} bytes of {} x {}; expected {} particles x {} {}", name,
          a.bytes.size(), a.components, scalar_name(a.scalar), n, Element<T>::components,
          scalar_name(Element<T>::scalar)));
    return a;
  };
  // Every array must be known and fit before anything is overwritten.
  for_each_field(store_, check);
  check("solver/reference_position", reference_position_);
  for (std::size_t k = 0; k < used.size(); ++k)
    if (!used[k])
      throw InputError(
          fmt::format("the saved state holds the array \"{}\", which this version "
                      "does not know",
                      state.arrays[k].name));
  // The material groups and the setup were made for this model: its particles
  // must be the saved ones, in the same order.
  auto same = [&](std::string_view name, const auto& values) {
    const StateArray& a = find(name);
    if (std::memcmp(values.data(), a.bytes.data(), a.bytes.size()) != 0)
      throw InputError(
          fmt::format("the saved \"{}\" differs from the model its case builds (was "
                      "it written by another version?)",
                      name));
  };
  same("particles/id", store_.id);
  same("particles/material", store_.material);
  same("particles/body", store_.body);

  store_.clear_ghosts();
  auto get = [&](std::string_view name, auto& values) {
    const StateArray& a = find(name);
    std::memcpy(values.data(), a.bytes.data(), a.bytes.size());
  };
  for_each_field(store_, get);

  // Ghosts and neighbour rows depend on where the particles were at the last
  // rebuild, so rebuild them there, then move the particles back to where
  // they are and refresh the ghosts, as the saving solver's state was.
  const StateArray& reference = find("solver/reference_position");
  const StateArray& current = find("particles/position");
  std::memcpy(store_.position.data(), reference.bytes.data(), reference.bytes.size());
  rebuild_neighbours();
  std::memcpy(store_.position.data(), current.bytes.data(), current.bytes.size());
  backend_->refresh_ghosts(store_, setup_.planes);

  time_ = state.time;
  steps_ = state.steps;
  first_dt_ = state.first_dt;
  damage_released_ = state.damage_released;
  rebuilds_ = state.rebuilds;
  fallbacks_ = state.fallbacks;
  contact_ = state.contact;
  // The tags came back with the particles: the particles whose open bits the
  // saving solver's last update set (they differ from the "was open" ones),
  // and the open interlayers.
  fresh_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t t = store_.laminate_tag[i];
    if (((t >> 2) ^ t) & (laminate_open_below | laminate_open_above))
      fresh_.push_back(static_cast<std::uint32_t>(i));
  }
  std::size_t open = 0;
  for (const std::uint32_t p : opening_interlayer_)
    open += (store_.laminate_tag[p] & laminate_open_below) != 0;
  open_interlayers_ = open;
  cut_open_pairs_ = open > 0;
}

}  // namespace lamina
