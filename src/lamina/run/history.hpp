#pragma once
/// The history of a run (history.csv): one table of the quantities recorded,
/// each with its column name, its unit and how its value follows from one
/// sample of the run, so that the header and the rows come from the same
/// line of code and cannot drift apart (docs/outputs.md lists the columns).
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "lamina/analysis/damage_metrics.hpp"
#include "lamina/setup/case.hpp"
#include "lamina/setup/model.hpp"
#include "lamina/solver/solver.hpp"

namespace lamina {

/// Whole-system values from the modelled part: energies and the momentum
/// along an axis no mirror plane cuts scale with the symmetry factor; the
/// momentum along a mirrored axis is zero by symmetry.
struct SystemState {
  double kinetic, internal, contact, total;
  Vec3 momentum;
};

/// The whole system's state from the modelled part's diagnostics.
SystemState system_state(const Diagnostics& d, const Model& model);

/// What one history row is computed from.
struct HistorySample {
  double time = 0.0;  ///< s
  double dt = 0.0;    ///< s, the last step's
  long step = 0;
  const Diagnostics& diagnostics;
  SystemState system;
  const DamageMetrics& damage;
  double symmetry_factor = 1.0;
};

/// One column: its name in history.csv (a contract: scripts read it), the
/// SI unit of its values ("1" for counts) and its value in a sample.
struct HistoryColumn {
  std::string name;
  std::string unit;
  std::function<double(const HistorySample&)> value;
};

/// The columns of a model's history, in file order: time, step, energies,
/// momentum, the projectile, damage counts per mode, the delaminated area and,
/// for a laminate, one area per interface.
std::vector<HistoryColumn> history_table(const Model& model);

/// The column names of a table, for the CSV header.
std::vector<std::string> column_names(const std::vector<HistoryColumn>& table);

/// The row of a sample, one value per column.
std::vector<double> history_row(const std::vector<HistoryColumn>& table,
                                const HistorySample& sample);

/// The comment line at the top of history.csv: the case, the program, the
/// units and which interface each area column is.
std::string history_comment(const Case& c, const Model& model, std::string_view version);

}  // namespace lamina
