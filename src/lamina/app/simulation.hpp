#pragma once
/// A run as the `lamina run` command performs it: the solver driven to the
/// end time, with VTK frames, history rows, progress lines and the summary.
#include <atomic>
#include <filesystem>
#include <string>
#include <vector>

#include "lamina/core/case.hpp"
#include "lamina/solver/model.hpp"

namespace lamina {

struct RunOptions {
  std::filesystem::path out;  ///< output folder
  int threads = 0;            ///< 0: OpenMP's default
  bool quiet = false;         ///< no progress lines
  /// Set from a signal handler: stop after the current step and write what
  /// there is (status "interrupted").
  const std::atomic<bool>* stop_requested = nullptr;
};

/// How a run ended.
enum class RunStatus { completed, unstable, interrupted };

struct RunResult {
  RunStatus status = RunStatus::completed;
  std::string message;  ///< the diagnosis for unstable runs
};

/// Run the case and write particles.pvd, history.csv, summary.json and
/// case.resolved.toml into options.out. Throws InputError / IoError.
RunResult run_simulation(const Case& c, const RunOptions& options);

/// What `lamina check` prints: the resolved model without running it.
std::string describe_model(const Case& c, int threads);

/// "lamina 0.1.0 (git describe, build type)".
std::string version_string();

}  // namespace lamina
