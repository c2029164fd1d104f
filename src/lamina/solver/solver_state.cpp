// The solver's side of checkpoints: its state as named arrays, and the way
// back that makes a resumed run take exactly the steps the saving run would.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cassert>
#include <cstring>
#include <string_view>
#include <type_traits>

#include "lamina/core/error.hpp"
#include "lamina/solver/solver.hpp"

namespace lamina {
namespace {

// The checkpointed fields of particle_field_table (particles/store.hpp), as
// dataset "<group>/<name>".
constexpr auto saved = [](const auto& f) { return f.saved(); };

// True when `full` is "<group>/<name>", without building the string.
bool is_dataset_name(std::string_view full, std::string_view group, std::string_view name) {
  return full.size() == group.size() + 1 + name.size() && full.starts_with(group) &&
         full[group.size()] == '/' && full.ends_with(name);
}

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

SolverState Solver::state_view() const {
  // (Distributed: this rank's owned particles, with the whole run's
  // counters and sums: its piece of a checkpoint, run/checkpoint.hpp.)
  SolverState state;
  const std::size_t n = store_.owned();
  for_each_particle_field<saved>([&](const auto& f) {
    using T = typename std::decay_t<decltype(f)>::value_type;
    // The same arrays as save_state below, in the same order.
    if (!f.added() && (store_.*f.member).empty()) return;
    StateArray& a = state.arrays.emplace_back();
    a.name = fmt::format("{}/{}", saved_group(f.flags.saved), f.name);
    a.scalar = FieldElement<T>::scalar;
    a.components = FieldElement<T>::components;
    assert((store_.*f.member).size() >= n);
    a.view = std::as_bytes(std::span<const T>((store_.*f.member).data(), n));
  });
  state_scalars(state, n);
  return state;
}

void Solver::state_scalars(SolverState& state, std::size_t n) const {
  state.particles = n;
  state.time = time_;
  state.steps = steps_;
  state.first_dt = first_dt_;
  state.damage_released = damage_released_;
  state.rebuilds = rebuilds_;
  state.fallbacks = fallbacks_;
  state.contact = contact_;
  if (domain_) {
    // Every rank's share of the sums (a restore gives them to rank 0).
    double sums[] = {damage_released_, contact_.energy, contact_.force_on_projectile.x,
                     contact_.force_on_projectile.y, contact_.force_on_projectile.z};
    comm_.sum(sums);
    state.damage_released = sums[0];
    state.contact.energy = sums[1];
    state.contact.force_on_projectile = {sums[2], sums[3], sums[4]};
    state.contact.active_pairs = comm_.sum(static_cast<std::uint64_t>(contact_.active_pairs));
  }
}

void Solver::save_state(SolverState& state) const {
  // Distributed: the state of the whole model, every rank's particles in id
  // order, as one process would save it (so it resumes on any rank count).
  // (Gathered to rank 0, which writes it: the other ranks' state holds no
  // particles.)
  ParticleStore whole;
  if (domain_) whole = domain_->gather(store_, true);
  const ParticleStore& from = domain_ ? whole : store_;
  const std::size_t n = from.owned();
  std::size_t k = 0;
  for_each_particle_field<saved>([&](const auto& f) {
    using T = typename std::decay_t<decltype(f)>::value_type;
    static_assert(plain_field_element<T>());
    // A saved on-demand array the solver did not size (the plastic state of
    // a case without a plastic material) is not part of the state.
    if (!f.added() && (from.*f.member).empty()) return;
    const std::string_view group = saved_group(f.flags.saved);
    if (state.arrays.size() <= k) state.arrays.emplace_back();
    StateArray& a = state.arrays[k++];
    // Equal from the second save on: no allocation.
    if (!is_dataset_name(a.name, group, f.name)) a.name = fmt::format("{}/{}", group, f.name);
    a.scalar = FieldElement<T>::scalar;
    a.components = FieldElement<T>::components;
    a.bytes.resize(n * sizeof(T));  // the same size again: no allocation
    // A saved on-demand array the solver sized (the rebuild positions always,
    // the plastic state where a material is plastic) holds the owned
    // particles at least.
    assert((from.*f.member).size() >= n);
    copy_in_parallel(a.bytes.data(), (from.*f.member).data(), n * sizeof(T));
  });
  state.arrays.resize(k);
  state_scalars(state, n);
}

void Solver::restore_distributed(const SolverState& state) {
  // The one-process restore, on the whole model gathered from the ranks
  // (the checks of the saved ids, materials and bodies then read as they
  // do alone), then this rank's share of it: the particles its box held at
  // the saving run's last rebuild, so that a run resumed on as many ranks
  // as it was saved from owns what the saving run owned.
  std::unique_ptr<Domain> domain = std::move(domain_);
  store_ = domain->gather(store_);
  regroup();
  restore_state(state);
  domain_ = std::move(domain);
  const std::size_t whole = store_.owned();
  const std::vector<Vec3> where(store_.reference_position.begin(),
                                store_.reference_position.begin() + static_cast<long>(whole));
  domain_->keep_own(store_, where);
  regroup();
  if (!comm_.root()) {
    contact_ = {};
    damage_released_ = 0.0;
  }
  // Ghosts and lists at the rebuild positions, then the particles back.
  const std::size_t n = store_.owned();
  const std::vector<Vec3> current(store_.position.begin(),
                                  store_.position.begin() + static_cast<long>(n));
  std::copy(store_.reference_position.begin(),
            store_.reference_position.begin() + static_cast<long>(n), store_.position.begin());
  rebuild_neighbours();
  std::copy(current.begin(), current.end(), store_.position.begin());
  backend_->refresh_ghosts(store_, setup_.planes, domain_.get());
  rebuilds_ = state.rebuilds;
}

void Solver::restore_state(const SolverState& state) {
  if (domain_) {
    restore_distributed(state);
    return;
  }
  const std::size_t n = store_.owned();
  if (state.particles != n)
    throw InputError(fmt::format(
        "the saved state has {} particles; the model its case builds has {}", state.particles, n));
  std::vector<bool> used(state.arrays.size(), false);
  auto find_in = [&](std::string_view group, std::string_view name) -> const StateArray& {
    for (std::size_t k = 0; k < state.arrays.size(); ++k)
      if (is_dataset_name(state.arrays[k].name, group, name)) {
        used[k] = true;
        return state.arrays[k];
      }
    throw InputError(fmt::format("the saved state lacks the array \"{}/{}\"", group, name));
  };
  auto find = [&](const auto& f) -> const StateArray& {
    return find_in(saved_group(f.flags.saved), f.name);
  };
  // An on-demand array belongs to the state where this model's solver sized
  // it (the plastic state: a plastic material; solver/material_update.hpp).
  auto expected = [&](const auto& f) { return f.added() || !(store_.*f.member).empty(); };
  // Every array must be known and fit before anything is overwritten.
  for_each_particle_field<saved>([&](const auto& f) {
    using T = typename std::decay_t<decltype(f)>::value_type;
    if (!expected(f)) return;
    const StateArray& a = find(f);
    if (a.scalar != FieldElement<T>::scalar || a.components != FieldElement<T>::components ||
        a.bytes.size() != n * sizeof(T))
      throw InputError(fmt::format(
          "the saved array \"{}\" holds {} bytes of {} x {}; expected {} particles x {} {}", a.name,
          a.bytes.size(), a.components, scalar_name(a.scalar), n, FieldElement<T>::components,
          scalar_name(FieldElement<T>::scalar)));
  });
  for (std::size_t k = 0; k < used.size(); ++k)
    if (!used[k])
      throw InputError(
          fmt::format("the saved state holds the array \"{}\", which this version "
                      "does not know",
                      state.arrays[k].name));
  // The material groups and the setup were made for this model: its particles
  // must be the saved ones, in the same order.
  auto same = [&](std::string_view name, const auto& values) {
    const StateArray& a = find_in("particles", name);
    if (std::memcmp(values.data(), a.bytes.data(), a.bytes.size()) != 0)
      throw InputError(
          fmt::format("the saved \"particles/{}\" differs from the model its case builds (was "
                      "it written by another version?)",
                      name));
  };
  same("id", store_.id);
  same("material", store_.material);
  same("body", store_.body);

  store_.clear_ghosts();
  for_each_particle_field<saved>([&](const auto& f) {
    if (!expected(f)) return;
    const StateArray& a = find(f);
    auto& values = store_.*f.member;
    // Owned fields hold n entries already (no ghosts now); an on-demand one
    // is given room should the solver not have sized it yet.
    if (values.size() < n) values.resize(n);
    std::memcpy(values.data(), a.bytes.data(), a.bytes.size());
  });

  // Ghosts and neighbour rows depend on where the particles were at the last
  // rebuild, so rebuild them there, then move the particles back to where
  // they are and refresh the ghosts, as the saving solver's state was.
  const StateArray& reference = find_in("solver", "reference_position");
  const StateArray& current = find_in("particles", "position");
  std::memcpy(store_.position.data(), reference.bytes.data(), reference.bytes.size());
  rebuild_neighbours();
  std::memcpy(store_.position.data(), current.bytes.data(), current.bytes.size());
  backend_->refresh_ghosts(store_, setup_.planes, domain_.get());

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
  // An open crack leaves its record in its line's crack sides.
  cracks_open_ = std::any_of(store_.crack_sides.begin(), store_.crack_sides.end(),
                             [](const CrackSides& c) { return c.any_now(); });
  cut_open_pairs_ = open > 0 || cracks_open_;
}

}  // namespace lamina
