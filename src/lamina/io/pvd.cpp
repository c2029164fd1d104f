#include "lamina/io/pvd.hpp"

#include <algorithm>
#include <charconv>
#include <string_view>
#include <system_error>
#include <utility>

#include <fmt/format.h>

#include "lamina/core/error.hpp"
#include "lamina/io/atomic_file.hpp"
#include "lamina/io/vtk_writer.hpp"
#include "lamina/io/xml.hpp"

namespace lamina {
namespace {

// Parses the attributes name="value" of the element that starts at `text`
// (just after its tag name) up to its closing '>'.
std::vector<std::pair<std::string, std::string>> parse_attributes(std::string_view text) {
  std::vector<std::pair<std::string, std::string>> attributes;
  std::size_t i = 0;
  for (;;) {
    while (i < text.size() &&
           (text[i] == ' ' || text[i] == '\t' || text[i] == '\n' || text[i] == '\r')) {
      ++i;
    }
    if (i >= text.size() || text[i] == '/' || text[i] == '>') break;
    const std::size_t equals = text.find('=', i);
    if (equals == std::string_view::npos || equals + 1 >= text.size()) break;
    const char quote = text[equals + 1];
    if (quote != '"' && quote != '\'') break;
    const std::size_t end = text.find(quote, equals + 2);
    if (end == std::string_view::npos) break;
    std::string name(text.substr(i, equals - i));
    while (!name.empty() && name.back() == ' ') name.pop_back();
    attributes.emplace_back(std::move(name),
                            xml_unescape(text.substr(equals + 2, end - equals - 2)));
    i = end + 1;
  }
  return attributes;
}

}  // namespace

PvdWriter::PvdWriter(std::filesystem::path pvd_path) : path_(std::move(pvd_path)) {}

PvdWriter PvdWriter::resume(const std::filesystem::path& pvd_path) {
  const std::string text = read_file(pvd_path);
  if (text.find("<VTKFile") == std::string::npos ||
      text.find("type=\"Collection\"") == std::string::npos) {
    throw IoError(fmt::format("'{}' is not a ParaView collection (.pvd) file", pvd_path.string()));
  }
  PvdWriter writer(pvd_path);
  constexpr std::string_view tag = "<DataSet";
  for (std::size_t at = text.find(tag); at != std::string::npos; at = text.find(tag, at)) {
    at += tag.size();
    const std::size_t end = text.find('>', at);
    if (end == std::string::npos) break;
    PvdFrame frame;
    bool has_time = false;
    for (const auto& [name, value] :
         parse_attributes(std::string_view(text).substr(at, end - at))) {
      if (name == "timestep") {
        // from_chars, unlike stod, ignores the locale.
        const auto [end_of_number, error] =
            std::from_chars(value.data(), value.data() + value.size(), frame.time);
        has_time = error == std::errc() && end_of_number == value.data() + value.size();
      } else if (name == "file") {
        frame.file = value;
      }
    }
    if (!has_time || frame.file.empty()) {
      throw IoError(
          fmt::format("'{}': a DataSet entry lacks a valid timestep or file", pvd_path.string()));
    }
    writer.frames_.push_back(std::move(frame));
    at = end;
  }
  return writer;
}

std::string PvdWriter::frame_file_name(std::size_t index) const {
  return fmt::format("{}_{:06d}.vtu", path_.stem().string(), index);
}

void PvdWriter::write_frame(std::size_t index, double time, std::span<const Vec3> points,
                            const std::vector<PointField>& fields) {
  std::string file = frame_file_name(index);
  write_vtu(path_.parent_path() / file, points, fields, time);
  add(time, std::move(file));
}

void PvdWriter::add(double time, std::string file) {
  // A restart that writes a frame again replaces its entry instead of listing it twice.
  std::erase_if(frames_, [&](const PvdFrame& f) { return f.file == file; });
  frames_.push_back({time, std::move(file)});
  rewrite();
}

void PvdWriter::drop_after(double time) {
  std::erase_if(frames_, [&](const PvdFrame& f) { return f.time > time; });
  rewrite();
}

void PvdWriter::rewrite() const {
  std::string xml =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      "  <Collection>\n";
  for (const PvdFrame& frame : frames_) {
    // {} is the shortest text that reads back as the same double.
    xml += fmt::format("    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>\n",
                       frame.time, xml_escape(frame.file));
  }
  xml += "  </Collection>\n</VTKFile>\n";
  write_file_atomically(path_, xml);
}

}  // namespace lamina
