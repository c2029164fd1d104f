#pragma once
/// Reading a CSV table of numbers back: the files io/csv_writer writes
/// (history.csv), for a restart (CsvWriter::resume) and for the history plot.
/// The format as the writer makes it: comment lines starting with "#", then
/// one header line of column names, then one row of numbers per line, cells
/// separated by commas; blanks around names and numbers are ignored.
#include <cstddef>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace lamina {

/// A table read back.
struct CsvTable {
  std::string comment;               ///< the leading "#" lines without "# ", joined by '\n'
  std::vector<std::string> columns;  ///< the header's names
  std::vector<double> values;        ///< row after row

  std::size_t rows() const { return columns.empty() ? 0 : values.size() / columns.size(); }
  double value(std::size_t row, std::size_t column) const {
    return values[row * columns.size() + column];
  }
  /// The values of one column, top to bottom.
  std::vector<double> column(std::size_t column) const;
  /// The index of the column named `name`, if there is one.
  std::optional<std::size_t> find(std::string_view name) const;
};

/// Read the table in `path`. IoError naming the file and the line if it can't
/// be read, has no header, a row holds another number of cells than the
/// header or a cell that is not a number (nan and inf are numbers), or, when
/// `expected_columns` is not empty, the header names other columns.
CsvTable read_csv(const std::filesystem::path& path,
                  std::span<const std::string> expected_columns = {});

/// The pieces of `text` between the separators: n separators give n + 1
/// pieces (some of them empty).
std::vector<std::string_view> split(std::string_view text, char separator);

}  // namespace lamina
