#pragma once
/// Time histories as CSV (history.csv): one comment line stating the units,
/// one header line of column names that carry their unit (time_s, dt_s,
/// kinetic_energy_J, ...), then one row of numbers per record.
///
/// The rows are kept in memory and the whole file is rewritten atomically on
/// flush(), so the file on disk is always complete: a run killed mid-write
/// leaves the previous flush. That costs O(rows) per flush, which is nothing
/// for the few thousand rows of a history.
#include <cstddef>
#include <filesystem>
#include <initializer_list>
#include <span>
#include <string>
#include <vector>

namespace lamina {

class CsvWriter {
 public:
  /// A new table at `path` with these columns; nothing is written until flush().
  /// `comment` opens the file, each of its lines after "# ". Column names may
  /// not hold commas, quotes or line breaks (std::invalid_argument).
  CsvWriter(std::filesystem::path path, std::vector<std::string> columns,
            std::string comment = "lamina history; units: SI");

  /// Continue the table in an existing file (for a restart), reading its
  /// rows back. IoError if it can't be read, is malformed, or its columns
  /// differ from `columns`.
  static CsvWriter resume(const std::filesystem::path& path,
                          const std::vector<std::string>& columns);

  /// Add a row in memory; std::invalid_argument unless it has one value per column.
  void add_row(std::span<const double> values);
  void add_row(std::initializer_list<double> values) {
    add_row(std::span<const double>(values.begin(), values.size()));
  }

  /// Forget the rows from the first whose first column (the time) is later
  /// than `value` on, for a restart from an earlier checkpoint. Takes effect
  /// at the next flush().
  void drop_after(double value);

  /// Rewrite the file atomically with every row so far; IoError on failure.
  void flush() const;

  const std::filesystem::path& path() const { return path_; }
  const std::vector<std::string>& columns() const { return columns_; }
  std::size_t rows() const { return row_end_.size(); }
  /// Value of row `row`, column `column` (as read back or added).
  double value(std::size_t row, std::size_t column) const {
    return values_[row * columns_.size() + column];
  }

 private:
  void append_text(std::span<const double> values);

  std::filesystem::path path_;
  std::vector<std::string> columns_;
  std::string comment_;
  std::vector<double> values_;        ///< row after row
  std::string text_;                  ///< the rows as printed, so flush() need not format
  std::vector<std::size_t> row_end_;  ///< end of each row in text_
};

}  // namespace lamina
