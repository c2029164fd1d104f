#include "lamina/io/csv_reader.hpp"

#include <algorithm>
#include <charconv>
#include <system_error>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "lamina/core/error.hpp"
#include "lamina/core/text.hpp"
#include "lamina/io/atomic_file.hpp"

namespace lamina {

std::vector<std::string_view> split(std::string_view text, char separator) {
  std::vector<std::string_view> parts;
  for (;;) {
    const std::size_t at = text.find(separator);
    parts.push_back(text.substr(0, at));
    if (at == std::string_view::npos) return parts;
    text.remove_prefix(at + 1);
  }
}

std::vector<double> CsvTable::column(std::size_t column) const {
  std::vector<double> out;
  out.reserve(rows());
  for (std::size_t row = 0; row < rows(); ++row) out.push_back(value(row, column));
  return out;
}

std::optional<std::size_t> CsvTable::find(std::string_view name) const {
  for (std::size_t k = 0; k < columns.size(); ++k)
    if (columns[k] == name) return k;
  return std::nullopt;
}

CsvTable read_csv(const std::filesystem::path& path,
                  std::span<const std::string> expected_columns) {
  const std::string text = read_file(path);
  const auto fail = [&](std::size_t line, std::string_view why) {
    return IoError(fmt::format("'{}', line {}: {}", path.string(), line, why));
  };

  std::vector<std::string_view> lines = split(text, '\n');
  // A complete file ends with a newline, which leaves one empty piece.
  if (!lines.empty() && lines.back().empty()) lines.pop_back();

  CsvTable table;
  std::size_t line = 0;
  for (; line < lines.size() && lines[line].starts_with('#'); ++line) {
    std::string_view body = lines[line].substr(1);
    if (body.starts_with(' ')) body.remove_prefix(1);
    if (!table.comment.empty()) table.comment += '\n';
    table.comment += trim(body);
  }
  if (line == lines.size()) throw fail(line + 1, "no header line of column names");

  for (const std::string_view name : split(lines[line], ','))
    table.columns.emplace_back(trim(name));
  if (!expected_columns.empty() && !std::ranges::equal(table.columns, expected_columns)) {
    throw fail(line + 1,
               fmt::format("columns '{}' differ from the expected '{}'",
                           fmt::join(table.columns, ","), fmt::join(expected_columns, ",")));
  }

  const std::vector<std::string>& columns = table.columns;
  for (++line; line < lines.size(); ++line) {
    const std::vector<std::string_view> cells = split(lines[line], ',');
    if (cells.size() != columns.size()) {
      throw fail(line + 1, fmt::format("{} values for {} columns", cells.size(), columns.size()));
    }
    for (std::size_t k = 0; k < cells.size(); ++k) {
      const std::string_view cell = trim(cells[k]);
      double value = 0.0;
      // from_chars, unlike strtod, ignores the locale; it reads nan and inf too.
      const auto [end, error] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
      if (error != std::errc() || end != cell.data() + cell.size() || cell.empty()) {
        throw fail(line + 1, fmt::format("'{}' in column '{}' is not a number", cell, columns[k]));
      }
      table.values.push_back(value);
    }
  }
  return table;
}

}  // namespace lamina
