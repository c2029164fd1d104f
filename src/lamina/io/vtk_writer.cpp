#include "lamina/io/vtk_writer.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string_view>
#include <type_traits>
#include <utility>

#include <fmt/format.h>

#include "lamina/core/error.hpp"
#include "lamina/io/atomic_file.hpp"
#include "lamina/damage/chang_chang.hpp"
#include "lamina/particles/store.hpp"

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
  if constexpr (std::is_same_v<T, double>) return "Float64";
  else if constexpr (std::is_same_v<T, float>) return "Float32";
  else if constexpr (std::is_same_v<T, std::int64_t>) return "Int64";
  else if constexpr (std::is_same_v<T, std::int32_t>) return "Int32";
  else if constexpr (std::is_same_v<T, std::uint32_t>) return "UInt32";
  else if constexpr (std::is_same_v<T, std::uint8_t>) return "UInt8";
}

std::string xml_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string xml_unescape(std::string_view text) {
  static constexpr std::array<std::pair<std::string_view, char>, 5> entities{{
      {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}}};
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    bool replaced = false;
    if (text[i] == '&') {
      for (const auto& [entity, c] : entities) {
        if (text.substr(i, entity.size()) == entity) {
          out += c;
          i += entity.size();
          replaced = true;
          break;
        }
      }
    }
    if (!replaced) out += text[i++];
  }
  return out;
}

// "--" may not appear inside an XML comment.
std::string comment_safe(std::string_view text) {
  std::string out(text);
  for (std::size_t i = out.find("--"); i != std::string::npos; i = out.find("--", i)) {
    out[i + 1] = ' ';
  }
  return out;
}

std::size_t element_size(const PointField::Values& values) {
  return std::visit([](const auto& v) { return sizeof(v[0]); }, values);
}

std::string_view type_name(const PointField::Values& values) {
  return std::visit(
      [](const auto& v) { return vtk_type_name<typename std::decay_t<decltype(v)>::value_type>(); },
      values);
}

const void* data_of(const PointField::Values& values) {
  return std::visit([](const auto& v) -> const void* { return v.data(); }, values);
}

void check_field(const PointField& field, std::size_t points) {
  if (field.name.empty()) throw std::invalid_argument("write_vtu: a point field has no name");
  if (field.components < 1) {
    throw std::invalid_argument(fmt::format("write_vtu: field '{}' has {} components",
                                            field.name, field.components));
  }
  const std::size_t expected = points * static_cast<std::size_t>(field.components);
  if (field.size() != expected) {
    throw std::invalid_argument(fmt::format(
        "write_vtu: field '{}' holds {} values, expected {} ({} points x {} components)",
        field.name, field.size(), expected, points, field.components));
  }
  if (!field.component_names.empty() &&
      field.component_names.size() != static_cast<std::size_t>(field.components)) {
    throw std::invalid_argument(
        fmt::format("write_vtu: field '{}' names {} of its {} components", field.name,
                    field.component_names.size(), field.components));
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

// Writes the values first, first + 1, ... (n of them) as one block, through
// a small buffer instead of a whole array of n values.
template <class T, class F>
void write_generated_block(AtomicFile& file, std::size_t n, F value) {
  write_block_header(file, n * sizeof(T));
  std::array<T, 4096> chunk;
  for (std::size_t start = 0; start < n; start += chunk.size()) {
    const std::size_t count = std::min(chunk.size(), n - start);
    for (std::size_t k = 0; k < count; ++k) chunk[k] = value(start + k);
    file.write(chunk.data(), count * sizeof(T));
  }
}

template <class T>
std::vector<T> owned_copy(const std::vector<T>& values, std::size_t owned) {
  return {values.begin(), values.begin() + static_cast<std::ptrdiff_t>(owned)};
}

std::vector<double> flatten(std::span<const Vec3> vectors) {
  std::vector<double> out;
  out.reserve(3 * vectors.size());
  for (const Vec3& v : vectors) out.insert(out.end(), {v.x, v.y, v.z});
  return out;
}

// Parses the attributes name="value" of the element that starts at `text`
// (just after its tag name) up to its closing '>'.
std::vector<std::pair<std::string, std::string>> parse_attributes(std::string_view text) {
  std::vector<std::pair<std::string, std::string>> attributes;
  std::size_t i = 0;
  for (;;) {
    while (i < text.size() && (text[i] == ' ' || text[i] == '\t' || text[i] == '\n' ||
                               text[i] == '\r')) {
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

std::size_t PointField::size() const {
  return std::visit([](const auto& v) { return v.size(); }, values);
}

void write_vtu(const std::filesystem::path& path, std::span<const Vec3> points,
               const std::vector<PointField>& fields, double time) {
  const std::size_t n = points.size();
  for (const PointField& field : fields) check_field(field, n);

  std::string xml = "<?xml version=\"1.0\"?>\n<!-- lamina particle frame; units: SI\n";
  for (const PointField& field : fields) {
    xml += fmt::format("     {}: {}\n", comment_safe(field.name),
                       field.unit.empty() ? "-" : comment_safe(field.unit));
  }
  xml += "-->\n";
  xml += "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
         "header_type=\"UInt64\">\n";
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
  for (const PointField& field : fields) {
    layout.array(xml, indent, type_name(field.values), field.name, field.components,
                 field.size() * element_size(field.values), field.component_names);
  }
  xml += "      </PointData>\n    </Piece>\n  </UnstructuredGrid>\n";
  // Readers find the data after the underscore; meshio also expects the
  // newline that ends it.
  xml += "  <AppendedData encoding=\"raw\">\n   _";

  AtomicFile file(path);
  file.write(xml);
  write_block_header(file, n * sizeof(Vec3));
  file.write(points.data(), n * sizeof(Vec3));
  write_generated_block<VtkId>(file, n, [](std::size_t i) { return static_cast<VtkId>(i); });
  write_generated_block<VtkId>(file, n, [](std::size_t i) { return static_cast<VtkId>(i + 1); });
  write_generated_block<std::uint8_t>(file, n, [](std::size_t) { return vtk_vertex; });
  for (const PointField& field : fields) {
    const std::size_t bytes = field.size() * element_size(field.values);
    write_block_header(file, bytes);
    file.write(data_of(field.values), bytes);
  }
  file.write("\n  </AppendedData>\n</VTKFile>\n");
  file.commit();
}

std::span<const Vec3> owned_positions(const ParticleStore& store) {
  return {store.position.data(), store.owned()};
}

FrameSnapshot snapshot_frame(const ParticleStore& store, double time) {
  const auto points = owned_positions(store);
  return {time, {points.begin(), points.end()}, particle_fields(store)};
}

std::vector<PointField> particle_fields(const ParticleStore& store) {
  const std::size_t n = store.owned();
  std::vector<PointField> fields;
  fields.reserve(16);

  fields.push_back({.name = "id", .unit = "", .values = owned_copy(store.id, n)});
  fields.push_back({.name = "body", .unit = "", .values = owned_copy(store.body, n)});
  fields.push_back({.name = "material", .unit = "", .values = owned_copy(store.material, n)});
  fields.push_back({.name = "velocity",
                    .unit = "m/s",
                    .components = 3,
                    .values = flatten({store.velocity.data(), n})});

  std::vector<double> displacement;
  displacement.reserve(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 u = store.position[i] - store.initial_position[i];
    displacement.insert(displacement.end(), {u.x, u.y, u.z});
  }
  fields.push_back(
      {.name = "displacement", .unit = "m", .components = 3, .values = std::move(displacement)});

  fields.push_back({.name = "density", .unit = "kg/m3", .values = owned_copy(store.density, n)});
  fields.push_back({.name = "pressure", .unit = "Pa", .values = owned_copy(store.pressure, n)});

  std::vector<double> stress;
  std::vector<double> von_mises;
  stress.reserve(6 * n);
  von_mises.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Sym3& s = store.stress[i];
    // VTK's symmetric tensor order, not the store's Voigt order.
    stress.insert(stress.end(), {s.xx, s.yy, s.zz, s.xy, s.yz, s.xz});
    // sigma_vm = sqrt(3 J2): the pressure part of the stress drops out.
    von_mises.push_back(std::sqrt(3.0 * j2(s)));
  }
  fields.push_back({.name = "stress",
                    .unit = "Pa",
                    .components = 6,
                    .values = std::move(stress),
                    .component_names = {"XX", "YY", "ZZ", "XY", "YZ", "XZ"}});
  fields.push_back({.name = "von_mises", .unit = "Pa", .values = std::move(von_mises)});

  fields.push_back({.name = "mass", .unit = "kg", .values = owned_copy(store.mass, n)});
  fields.push_back({.name = "internal_energy",
                    .unit = "J/kg",
                    .values = owned_copy(store.internal_energy, n)});
  fields.push_back({.name = "smoothing", .unit = "m", .values = owned_copy(store.smoothing, n)});
  fields.push_back({.name = "held", .unit = "", .values = owned_copy(store.held, n)});

  // Laminate and damage (physics.md 7): ply index, interlayer interface,
  // a flag per mode, the time each mode was reached (-1: not) and the shear
  // share of its criterion at that moment (the paper's Fig. 7).
  fields.push_back({.name = "ply", .unit = "", .values = owned_copy(store.ply, n)});
  fields.push_back({.name = "ply_angle", .unit = "deg", .values = owned_copy(store.ply_angle, n)});
  fields.push_back({.name = "interface", .unit = "", .values = owned_copy(store.interface, n)});
  fields.push_back({.name = "damage", .unit = "", .values = owned_copy(store.damage, n)});
  for (int mode = 0; mode < damage_mode_count; ++mode) {
    const std::string name(damage_mode_name(mode));
    std::vector<std::uint8_t> flag(n);
    std::vector<float> onset(n), share(n);
    for (std::size_t i = 0; i < n; ++i) {
      flag[i] = (store.damage[i] & damage_mode_flag(mode)) ? 1 : 0;
      onset[i] = store.damage_time[i][static_cast<std::size_t>(mode)];
      share[i] = store.shear_share[i][static_cast<std::size_t>(mode)];
    }
    fields.push_back({.name = "damage_" + name, .unit = "", .values = std::move(flag)});
    fields.push_back({.name = "onset_" + name, .unit = "s", .values = std::move(onset)});
    fields.push_back({.name = "shear_share_" + name, .unit = "1", .values = std::move(share)});
  }
  return fields;
}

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
      throw IoError(fmt::format("'{}': a DataSet entry lacks a valid timestep or file",
                                pvd_path.string()));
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
