#pragma once
/// Checkpoints: the whole state of a run in one HDF5 file, enough to go on
/// from it bit for bit (docs/outputs.md, "Checkpoints"): the solver's state
/// (every owned-particle field and the solver's counters), the resolved case
/// as TOML, the version that wrote it and the run driver's progress.
///
/// A checkpoint is written to a temporary file beside its name, flushed to
/// disk and renamed over the name, so that a writer killed at any moment
/// leaves the previous checkpoints as they were and never a partial file
/// under a checkpoint's name. Every dataset carries a Fletcher-32 checksum
/// and the file's metadata HDF5's own checksums, so that a damaged file is
/// refused with a message instead of being read wrong.
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "lamina/core/tensor.hpp"
#include "lamina/solver/solver.hpp"

namespace lamina {

/// The run driver's state (run/simulation.cpp) at a checkpoint, so that a
/// resumed run continues its outputs and its summary describes the whole run.
struct RunProgress {
  double next_output = 0.0;  ///< s, the next output time
  std::size_t frames = 0;    ///< scheduled history rows and frames so far (the next frame's index)
  std::size_t next_map = 0;  ///< index of the next damage-map time
  double last_record_time = 0.0;    ///< s, time of the last scheduled history row and frame
  double worst_energy_error = 0.0;  ///< the largest |E - E0| / E0 so far
  /// Whole-system energies (J) and momentum (kg m/s) at t = 0, the reference
  /// of the energy balance and the momentum drift.
  double initial_kinetic = 0.0, initial_internal = 0.0, initial_contact = 0.0, initial_total = 0.0;
  Vec3 initial_momentum{};
  double initial_projectile_velocity = 0.0;  ///< m/s, z
  double wall_seconds = 0.0;           ///< wall time of the run up to the checkpoint, all sessions
  long resumes = 0;                    ///< how many times the run was resumed before
  std::vector<std::string> map_files;  ///< maps drawn so far, relative to the output folder
};

/// Everything a checkpoint file holds.
struct Checkpoint {
  std::string version;  ///< the program that wrote it (version_string())
  /// The ranks whose pieces make the checkpoint (read_checkpoint_file of a
  /// distributed run's main file); read_checkpoint joins them and gives 1.
  int ranks = 1;
  std::string case_toml;  ///< the resolved case (setup/case_writer)
  SolverState solver;
  RunProgress run;
};

/// `<dir>/checkpoint-<step, 9 digits>.h5`.
std::filesystem::path checkpoint_path(const std::filesystem::path& dir, long step);

/// Write a checkpoint of these parts to `path` atomically (temporary file
/// `<path>.tmp.<pid>`, fsync, rename); IoError naming the file on any
/// failure, with `path` left as it was. The parts are passed apart so that
/// the solver's state is written where it lies, without a copy.
/// A distributed run (docs/parallel.md) writes one piece a rank: rank r > 0
/// its owned particles to checkpoint_piece_path(path, r), and rank 0, once
/// every piece is on disk, its own to `path` with `ranks` = the rank count.
void write_checkpoint(const std::filesystem::path& path, const SolverState& solver,
                      const RunProgress& run, std::string_view case_toml, std::string_view version,
                      int ranks = 1);

/// `<path>.rank<rank>`: rank `rank`'s piece of the checkpoint at `path`.
std::filesystem::path checkpoint_piece_path(const std::filesystem::path& path, int rank);

/// Read a checkpoint back. InputError naming the file when it is missing,
/// not HDF5, truncated, damaged (a checksum fails) or not a checkpoint of
/// this format; never a crash.
/// A checkpoint in pieces is read whole: every rank's particles joined in
/// id order, the state of the whole model as one process saves it (so it
/// resumes on any rank count); InputError where a piece is missing, damaged
/// or of another step.
Checkpoint read_checkpoint(const std::filesystem::path& path);
/// One file of a checkpoint as it is (a main file, or a piece); its `ranks`
/// says how many pieces a main file has.
Checkpoint read_checkpoint_file(const std::filesystem::path& path);

/// A checkpoint file in a folder.
struct CheckpointFile {
  long step = 0;
  std::filesystem::path path;
};

/// The files named checkpoint-<step>.h5 in `dir`, newest (highest step)
/// first; temporaries and other files are skipped, a missing folder gives none.
std::vector<CheckpointFile> list_checkpoints(const std::filesystem::path& dir);

/// Remove all but the newest `keep` checkpoints of `dir`, and the temporary
/// files that killed writers left behind. Best effort: a file that cannot be
/// removed stays.
void prune_checkpoints(const std::filesystem::path& dir, long keep);

}  // namespace lamina
