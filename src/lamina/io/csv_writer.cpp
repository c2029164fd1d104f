#include "lamina/io/csv_writer.hpp"

#include <iterator>
#include <stdexcept>
#include <string_view>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "lamina/io/atomic_file.hpp"
#include "lamina/io/csv_reader.hpp"

namespace lamina {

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
  CsvTable table = read_csv(path, columns);
  CsvWriter writer(path, columns, std::move(table.comment));
  const std::span<const double> values(table.values);
  for (std::size_t row = 0; row < table.rows(); ++row)
    writer.add_row(values.subspan(row * columns.size(), columns.size()));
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
