#include "lamina/io/csv_writer.hpp"

#include <charconv>
#include <iterator>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "lamina/core/error.hpp"
#include "lamina/core/text.hpp"
#include "lamina/io/atomic_file.hpp"

namespace lamina {
namespace {

std::vector<std::string_view> split(std::string_view text, char separator) {
  std::vector<std::string_view> parts;
  for (;;) {
    const std::size_t at = text.find(separator);
    parts.push_back(text.substr(0, at));
    if (at == std::string_view::npos) return parts;
    text.remove_prefix(at + 1);
  }
}


}  // namespace

CsvWriter::CsvWriter(std::filesystem::path path, std::vector<std::string> columns,
                     std::string comment)
    : path_(std::move(path)), columns_(std::move(columns)), comment_(std::move(comment)) {
  if (columns_.empty()) throw std::invalid_argument("CsvWriter: a table needs columns");
  for (const std::string& name : columns_) {
    if (name.empty() || name.find_first_of(",\"\r\n") != std::string::npos) {
      throw std::invalid_argument(fmt::format("CsvWriter: bad column name '{}'", name));
    }
  }
}

CsvWriter CsvWriter::resume(const std::filesystem::path& path,
                            const std::vector<std::string>& columns) {
  const std::string text = read_file(path);
  const auto fail = [&](std::size_t line, std::string_view why) {
    return IoError(fmt::format("'{}', line {}: {}", path.string(), line, why));
  };

  std::vector<std::string_view> lines = split(text, '\n');
  // A complete file ends with a newline, which leaves one empty piece.
  if (!lines.empty() && lines.back().empty()) lines.pop_back();

  std::string comment;
  std::size_t line = 0;
  for (; line < lines.size() && lines[line].starts_with('#'); ++line) {
    std::string_view body = lines[line].substr(1);
    if (body.starts_with(' ')) body.remove_prefix(1);
    if (!comment.empty()) comment += '\n';
    comment += trim(body);
  }
  if (line == lines.size()) throw fail(line + 1, "no header line of column names");

  std::vector<std::string> found;
  for (const std::string_view name : split(lines[line], ',')) found.emplace_back(trim(name));
  if (found != columns) {
    throw fail(line + 1, fmt::format("columns '{}' differ from the expected '{}'",
                                     fmt::join(found, ","), fmt::join(columns, ",")));
  }

  CsvWriter writer(path, columns, std::move(comment));
  std::vector<double> row(columns.size());
  for (++line; line < lines.size(); ++line) {
    const std::vector<std::string_view> cells = split(lines[line], ',');
    if (cells.size() != columns.size()) {
      throw fail(line + 1, fmt::format("{} values for {} columns", cells.size(), columns.size()));
    }
    for (std::size_t k = 0; k < cells.size(); ++k) {
      const std::string_view cell = trim(cells[k]);
      // from_chars, unlike strtod, ignores the locale; it reads nan and inf too.
      const auto [end, error] = std::from_chars(cell.data(), cell.data() + cell.size(), row[k]);
      if (error != std::errc() || end != cell.data() + cell.size() || cell.empty()) {
        throw fail(line + 1, fmt::format("'{}' in column '{}' is not a number", cell,
                                         columns[k]));
      }
    }
    writer.add_row(row);
  }
  return writer;
}

void CsvWriter::add_row(std::span<const double> values) {
  if (values.size() != columns_.size()) {
    throw std::invalid_argument(fmt::format("CsvWriter: a row of {} values for {} columns",
                                            values.size(), columns_.size()));
  }
  values_.insert(values_.end(), values.begin(), values.end());
  append_text(values);
}

void CsvWriter::append_text(std::span<const double> values) {
  for (std::size_t k = 0; k < values.size(); ++k) {
    if (k > 0) text_ += ',';
    // 17 significant digits give every double back exactly when read.
    fmt::format_to(std::back_inserter(text_), "{:.17g}", values[k]);
  }
  text_ += '\n';
  row_end_.push_back(text_.size());
}

void CsvWriter::drop_after(double value) {
  const std::size_t width = columns_.size();
  std::size_t keep = 0;
  // Histories grow in time, so the rows to drop are the tail.
  while (keep < rows() && !(values_[keep * width] > value)) ++keep;
  values_.resize(keep * width);
  row_end_.resize(keep);
  text_.resize(keep == 0 ? 0 : row_end_.back());
}

void CsvWriter::flush() const {
  std::string header;
  if (!comment_.empty()) {
    for (const std::string_view line : split(comment_, '\n')) header += fmt::format("# {}\n", line);
  }
  header += fmt::format("{}\n", fmt::join(columns_, ","));
  AtomicFile file(path_);
  file.write(header);
  file.write(text_);
  file.commit();
}

}  // namespace lamina
