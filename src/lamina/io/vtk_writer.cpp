#include "lamina/io/vtk_writer.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include <fmt/format.h>

#include "lamina/io/atomic_file.hpp"
#include "lamina/io/xml.hpp"

namespace lamina {
namespace {

// The files declare byte_order="LittleEndian" and copy memory as it is.
static_assert(std::endian::native == std::endian::little,
              "VTK output assumes a little-endian host");
// Points are copied straight from the store's Vec3 array.
static_assert(sizeof(Vec3) == 3 * sizeof(double) && std::is_standard_layout_v<Vec3>);

// VTK_VERTEX in VTK's cell type table (vtkCellType.h).
constexpr std::uint8_t vtk_vertex = 1;
// Connectivity and offsets are Int64 (VTK's vtkIdType) so that frames of more
// than 2^31 particles stay valid.
using VtkId = std::int64_t;
// Every appended block starts with its length in bytes as a UInt64 (header_type).
using BlockHeader = std::uint64_t;

template <class T>
constexpr std::string_view vtk_type_name() {
  if constexpr (std::is_same_v<T, double>)
    return "Float64";
  else if constexpr (std::is_same_v<T, float>)
    return "Float32";
  else if constexpr (std::is_same_v<T, std::int64_t>)
    return "Int64";
  else if constexpr (std::is_same_v<T, std::int32_t>)
    return "Int32";
  else if constexpr (std::is_same_v<T, std::uint32_t>)
    return "UInt32";
  else if constexpr (std::is_same_v<T, std::uint8_t>)
    return "UInt8";
}

// "--" may not appear inside an XML comment.
std::string comment_safe(std::string_view text) {
  std::string out(text);
  for (std::size_t i = out.find("--"); i != std::string::npos; i = out.find("--", i)) {
    out[i + 1] = ' ';
  }
  return out;
}

template <class Source>
using value_type_of = typename std::decay_t<Source>::value_type;

std::string_view type_name(const LazyField& field) {
  return std::visit([](const auto& v) { return vtk_type_name<value_type_of<decltype(v)>>(); },
                    field.values);
}

std::size_t bytes_of(const LazyField& field, std::size_t points) {
  const std::size_t element =
      std::visit([](const auto& v) { return sizeof(value_type_of<decltype(v)>); }, field.values);
  return points * static_cast<std::size_t>(field.components) * element;
}

// A field like `field` (PointField or LazyField: the same members in the
// same order) but for its values.
template <class Field, class Like, class Values>
Field with_values(const Like& field, Values values) {
  return {.name = field.name,
          .unit = field.unit,
          .components = field.components,
          .values = std::move(values),
          .component_names = field.component_names};
}

// A field held in memory as a LazyField that reads it (it refers to `field`).
LazyField lazy_view(const PointField& field) {
  const auto components = static_cast<std::size_t>(field.components);
  return with_values<LazyField>(
      field, std::visit(
                 [components](const auto& values) -> decltype(LazyField::values) {
                   using T = value_type_of<decltype(values)>;
                   return ValueSource<T>{
                       [&values, components](std::size_t first, std::size_t count, T* out) {
                         std::copy_n(values.data() + first * components, count * components, out);
                       }};
                 },
                 field.values));
}

void check_field(const PointField& field, std::size_t points) {
  if (field.name.empty()) throw std::invalid_argument("write_vtu: a point field has no name");
  if (field.components < 1) {
    throw std::invalid_argument(
        fmt::format("write_vtu: field '{}' has {} components", field.name, field.components));
  }
  const std::size_t expected = points * static_cast<std::size_t>(field.components);
  if (field.size() != expected) {
    throw std::invalid_argument(fmt::format(
        "write_vtu: field '{}' holds {} values, expected {} ({} points x {} components)",
        field.name, field.size(), expected, points, field.components));
  }
  if (!field.component_names.empty() &&
      field.component_names.size() != static_cast<std::size_t>(field.components)) {
    throw std::invalid_argument(fmt::format("write_vtu: field '{}' names {} of its {} components",
                                            field.name, field.component_names.size(),
                                            field.components));
  }
}

// Appends the <DataArray .../> element of one appended block and advances the
// running offset past the block.
class AppendedLayout {
 public:
  void array(std::string& xml, std::string_view indent, std::string_view type,
             std::string_view name, int components, std::size_t bytes,
             const std::vector<std::string>& component_names = {}) {
    xml += fmt::format("{}<DataArray type=\"{}\" Name=\"{}\"", indent, type, xml_escape(name));
    // Scalars carry no NumberOfComponents, as VTK's own writer does, so that
    // readers such as meshio give them as plain one-dimensional arrays.
    if (components > 1) xml += fmt::format(" NumberOfComponents=\"{}\"", components);
    for (std::size_t k = 0; k < component_names.size(); ++k) {
      xml += fmt::format(" ComponentName{}=\"{}\"", k, xml_escape(component_names[k]));
    }
    xml += fmt::format(" format=\"appended\" offset=\"{}\"/>\n", offset_);
    offset_ += sizeof(BlockHeader) + bytes;
  }

 private:
  std::size_t offset_ = 0;
};

void write_block_header(AtomicFile& file, std::size_t bytes) {
  const BlockHeader header = bytes;
  file.write(&header, sizeof header);
}

// Points a block is written in at a time: the buffer, at most
// chunk_points x components values, stays small whatever the frame's size.
constexpr std::size_t chunk_points = 4096;

// Writes the block of `points` x `components` values that fill(first, count,
// out) computes, chunk by chunk.
template <class T, class Fill>
void write_block(AtomicFile& file, std::size_t points, int components, const Fill& fill) {
  const auto width = static_cast<std::size_t>(components);
  write_block_header(file, points * width * sizeof(T));
  std::vector<T> chunk(std::min(points, chunk_points) * width);
  for (std::size_t first = 0; first < points; first += chunk_points) {
    const std::size_t count = std::min(chunk_points, points - first);
    fill(first, count, chunk.data());
    file.write(chunk.data(), count * width * sizeof(T));
  }
}

// Writes a whole frame into `file`: the XML, whose offsets follow from the
// sizes alone, then the blocks, each field computed as it is written.
// The XML declaration, the comment that lists each field's unit, and the
// opening VTKFile element of a `type` file.
std::string file_head(std::string_view title, std::string_view type,
                      const std::vector<LazyField>& fields) {
  std::string xml = fmt::format("<?xml version=\"1.0\"?>\n<!-- {}; units: SI\n", title);
  for (const LazyField& field : fields) {
    xml += fmt::format("     {}: {}\n", comment_safe(field.name),
                       field.unit.empty() ? "-" : comment_safe(field.unit));
  }
  xml += "-->\n";
  xml += fmt::format(
      "<VTKFile type=\"{}\" version=\"1.0\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\">\n",
      type);
  return xml;
}

void write_frame(AtomicFile& file, std::span<const Vec3> points,
                 const std::vector<LazyField>& fields, double time) {
  const std::size_t n = points.size();
  std::string xml = file_head("lamina particle frame", "UnstructuredGrid", fields);
  xml += "  <UnstructuredGrid>\n";
  // ParaView takes a FieldData array named TimeValue as the frame's time;
  // {} is the shortest text that reads back as the same double.
  xml += fmt::format(
      "    <FieldData>\n"
      "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" "
      "format=\"ascii\">{}</DataArray>\n"
      "    </FieldData>\n",
      time);
  xml += fmt::format("    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n", n, n);

  // The blocks follow in the order the elements are declared here.
  AppendedLayout layout;
  constexpr std::string_view indent = "        ";
  xml += "      <Points>\n";
  layout.array(xml, indent, "Float64", "Points", 3, n * sizeof(Vec3));
  xml += "      </Points>\n      <Cells>\n";
  layout.array(xml, indent, vtk_type_name<VtkId>(), "connectivity", 1, n * sizeof(VtkId));
  layout.array(xml, indent, vtk_type_name<VtkId>(), "offsets", 1, n * sizeof(VtkId));
  layout.array(xml, indent, "UInt8", "types", 1, n * sizeof(std::uint8_t));
  xml += "      </Cells>\n      <PointData>\n";
  for (const LazyField& field : fields) {
    layout.array(xml, indent, type_name(field), field.name, field.components, bytes_of(field, n),
                 field.component_names);
  }
  xml += "      </PointData>\n    </Piece>\n  </UnstructuredGrid>\n";
  // Readers find the data after the underscore; meshio also expects the
  // newline that ends it.
  xml += "  <AppendedData encoding=\"raw\">\n   _";

  file.write(xml);
  write_block_header(file, n * sizeof(Vec3));
  file.write(points.data(), n * sizeof(Vec3));
  // Point i is cell i: connectivity i, offset i + 1, type VTK_VERTEX.
  write_block<VtkId>(file, n, 1, [](std::size_t first, std::size_t count, VtkId* out) {
    for (std::size_t k = 0; k < count; ++k) out[k] = static_cast<VtkId>(first + k);
  });
  write_block<VtkId>(file, n, 1, [](std::size_t first, std::size_t count, VtkId* out) {
    for (std::size_t k = 0; k < count; ++k) out[k] = static_cast<VtkId>(first + k + 1);
  });
  write_block<std::uint8_t>(file, n, 1, [](std::size_t, std::size_t count, std::uint8_t* out) {
    std::fill_n(out, count, vtk_vertex);
  });
  for (const LazyField& field : fields) {
    std::visit(
        [&](const auto& source) {
          write_block<value_type_of<decltype(source)>>(file, n, field.components, source.fill);
        },
        field.values);
  }
  file.write("\n  </AppendedData>\n</VTKFile>\n");
}

}  // namespace

PointField materialise(const LazyField& field, std::size_t points) {
  const std::size_t size = points * static_cast<std::size_t>(field.components);
  return with_values<PointField>(field,
                                 std::visit(
                                     [&](const auto& source) -> PointField::Values {
                                       std::vector<value_type_of<decltype(source)>> values(size);
                                       source.fill(0, points, values.data());
                                       return values;
                                     },
                                     field.values));
}

std::size_t PointField::size() const {
  return std::visit([](const auto& v) { return v.size(); }, values);
}

AtomicFile write_vtu_lazy(const std::filesystem::path& path, std::span<const Vec3> points,
                          const std::vector<LazyField>& fields, double time) {
  AtomicFile file(path);
  write_frame(file, points, fields, time);
  return file;
}

void write_pvtu(const std::filesystem::path& path, const std::vector<LazyField>& fields,
                const std::vector<std::string>& pieces, double time) {
  std::string xml = file_head("lamina particle frame in pieces", "PUnstructuredGrid", fields);
  xml += "  <PUnstructuredGrid GhostLevel=\"0\">\n";
  xml += fmt::format(
      "    <PFieldData>\n"
      "      <PDataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" "
      "format=\"ascii\">{}</PDataArray>\n"
      "    </PFieldData>\n",
      time);
  xml +=
      "    <PPoints>\n      <PDataArray type=\"Float64\" Name=\"Points\" "
      "NumberOfComponents=\"3\"/>\n    </PPoints>\n";
  xml += "    <PPointData>\n";
  for (const LazyField& field : fields) {
    xml += fmt::format("      <PDataArray type=\"{}\" Name=\"{}\"", type_name(field),
                       xml_escape(field.name));
    if (field.components > 1) xml += fmt::format(" NumberOfComponents=\"{}\"", field.components);
    for (std::size_t k = 0; k < field.component_names.size(); ++k)
      xml += fmt::format(" ComponentName{}=\"{}\"", k, xml_escape(field.component_names[k]));
    xml += "/>\n";
  }
  xml += "    </PPointData>\n";
  for (const std::string& piece : pieces)
    xml += fmt::format("    <Piece Source=\"{}\"/>\n", xml_escape(piece));
  xml += "  </PUnstructuredGrid>\n</VTKFile>\n";
  AtomicFile file(path);
  file.write(xml);
  file.commit();
}

void write_vtu(const std::filesystem::path& path, std::span<const Vec3> points,
               const std::vector<PointField>& fields, double time) {
  std::vector<LazyField> sources;
  sources.reserve(fields.size());
  for (const PointField& field : fields) {
    check_field(field, points.size());
    sources.push_back(lazy_view(field));
  }
  AtomicFile file(path);
  write_frame(file, points, sources, time);
  file.commit();
}

}  // namespace lamina
