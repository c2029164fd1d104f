#pragma once
/// Checks of a whole case, beyond the type and range of each key that the
/// reader checks (docs/case-format.md, "Checks of the whole case"): the
/// projectile's start against the contact distance, the laminate against the
/// symmetry and the spacing, and the model's size against the neighbour
/// lists' 32-bit indices and the machine's memory.
///
/// setup/case_reader runs them at the end of every parse, so `lamina check`,
/// `run`, `sweep` and `validate` refuse the same cases before anything is
/// allocated or written; setup/model runs them again for cases built in code.
/// None of them builds a lattice: sizes come from the lattice rules of
/// geometry/builders, counted arithmetically.
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include "lamina/setup/case.hpp"

namespace lamina {

/// The model a case describes, counted without building it.
struct ModelSizeEstimate {
  double projectile = 0.0;  ///< owned particles of the ball (exact up to 2048 layers across)
  double target = 0.0;      ///< owned particles of the plate (exact)
  /// Neighbour-list entries per particle inside a body: the lattice points
  /// within the listing distance 2h (1 + skin_ratio) of a particle.
  double neighbours = 0.0;
  double bytes_per_particle = 0.0;  ///< peak memory of a run per owned particle
  double total() const { return projectile + target; }
  /// Peak memory of a run: the program's own (fixed_run_bytes) plus the particles'.
  double bytes() const;
};

/// Peak memory of a run, bytes, in two parts measured as peak RSS of `lamina
/// run` (3 steps, with its VTK frames and end checkpoint): a fixed part for
/// the program, its libraries and buffers, and per owned particle the store,
/// the solver's arrays and scratch, the lattices, the copy of the state kept
/// as the last good one (checkpoints are written from it), and 2.5 bytes per
/// neighbour (the half list holds 2, its room to grow and the contact list
/// the rest; a rebuild writes into the list's own storage). cases/paper-600.toml
/// (184,246 particles, 75 neighbours) peaked at 293 MB on 2 threads (297 MB
/// over the whole run); paper-coarse-600 (31,468) at 72 MB, and 92 MB with
/// model.smoothing_ratio = 2 (349 neighbours listed, 295 estimated); the
/// formula gives 306, 79 and 96 MB. `lamina check` reports less (about
/// 900 bytes per particle): it counts the store and the lists only.
inline constexpr double fixed_run_bytes = 32e6;
double bytes_per_particle(double neighbours);

ModelSizeEstimate estimate_model_size(const Case& c);

/// Memory this process may still use, bytes, and where that figure comes
/// from: MemAvailable of /proc/meminfo, or less when a cgroup (v2) limit
/// leaves less. Nothing where neither can be read (then memory is not checked).
struct AvailableMemory {
  double bytes = 0.0;
  std::string source;  ///< "MemAvailable in /proc/meminfo" or the cgroup file
};
std::optional<AvailableMemory> available_memory();

struct CaseCheckOptions {
  /// Memory to compare the model with; nothing: available_memory().
  std::optional<AvailableMemory> memory;
  /// " (from --set ...)" for a key that came from the command line; the reader
  /// passes its own so that messages point there.
  std::function<std::string(std::string_view key)> origin;
};

/// Throws InputError, starting with c.source and naming the key to change,
/// for the first problem found.
void check_case(const Case& c, const CaseCheckOptions& options = {});

}  // namespace lamina
