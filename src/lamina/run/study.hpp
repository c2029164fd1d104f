#pragma once
/// Series of runs: `lamina sweep` (one case at several impact velocities, one
/// table and plots of the results) and `lamina validate` (the paper's series,
/// judged against its findings, docs/physics.md 8 last item).
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lamina/run/simulation.hpp"

namespace lamina {

struct SweepOptions {
  std::filesystem::path out;       ///< one folder per velocity below it, and the table
  std::vector<double> velocities;  ///< m/s
  std::vector<std::string> sets;   ///< --set overrides for every member
  RunOptions run;                  ///< threads, quiet, stop flag (out is set per member)
  std::string study = "sweep";     ///< the study's name in the progress ("sweep", "validate")
};

/// Run `case_file` at each velocity into out/v<velocity>/, skipping members
/// whose summary.json says they completed with the same resolved case
/// (resuming a sweep), then write out/sweep.csv and the plots
/// out/delamination_area.png and out/residual_velocity.png. Returns false if a
/// member did not complete.
bool run_sweep(const std::filesystem::path& case_file, const SweepOptions& options);

/// "217,344,600" -> {217, 344, 600}; throws InputError naming --velocities.
std::vector<double> parse_velocities(const std::string& text);

struct ValidateOptions {
  std::string resolution = "coarse";  ///< "coarse" (0.16 mm) or "paper" (0.089 mm)
  std::filesystem::path out;
  std::filesystem::path cases;  ///< folder with paper-coarse-<v>.toml and paper-<v>.toml
  RunOptions run;
};

/// One finding of the paper, measured.
struct Finding {
  int number =
      0;  ///< 1-10 the paper's findings in the order of docs/validation.md, 11 the extra one
  std::string name;      ///< what the paper states (no ':', the report's separator)
  std::string measured;  ///< the figures it was judged on, as text
  bool pass = false;
  nlohmann::ordered_json values;  ///< the same figures as numbers (validation.json); NaN as null
};

/// The velocities (m/s) of the paper's series that judge_findings() reads.
inline const std::vector<double> validation_velocities{344, 485, 600, 618, 885};

/// Judge the paper's findings on the summaries of a finished series (folder
/// with v<velocity>/summary.json for each of validation_velocities), each as
/// docs/validation.md, "How each finding is judged", states it. Throws
/// IoError when a summary is missing or does not parse; a summary without a
/// key a finding needs (an older run) makes that finding FAIL.
std::vector<Finding> judge_findings(const std::filesystem::path& series);

/// Run the series the findings need (a sweep), print one line per finding
/// ("PASS  <name>: <measured>" or "FAIL  ..."), write them to
/// out/validation.txt and out/validation.json, and return whether all pass.
bool run_validate(const ValidateOptions& options);

}  // namespace lamina
