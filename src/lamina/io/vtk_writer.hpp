#pragma once
/// Particle frames for ParaView: VTK XML UnstructuredGrid (.vtu) files. The
/// .pvd collection that lists them with their times is io/pvd.hpp, included
/// here.
///
/// Each frame holds the particles as points, one VTK_VERTEX cell per point,
/// and one point-data array per field, all in raw binary appended data
/// (UInt64 block headers, little endian), which ParaView, VTK and meshio read.
/// The time is stored as the FieldData array "TimeValue" and every field's
/// unit is listed in a comment at the top of the file.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "lamina/core/tensor.hpp"
#include "lamina/io/atomic_file.hpp"
#include "lamina/io/pvd.hpp"

namespace lamina {

/// One point-data array: `components` values per point, point after point.
///
/// The element type of `values` sets the VTK type (Float64, Float32, Int32,
/// UInt32, UInt8). Add a field with designated initialisers, e.g.
///   fields.push_back({.name = "ply", .unit = "1", .values = std::move(ply)});
struct PointField {
  using Values = std::variant<std::vector<double>, std::vector<float>, std::vector<std::int32_t>,
                              std::vector<std::uint32_t>, std::vector<std::uint8_t>>;

  std::string name;
  std::string unit;    ///< SI unit, "1" for dimensionless, "" for labels and flags
  int components = 1;  ///< 1 scalar, 3 vector, 6 symmetric tensor (XX YY ZZ XY YZ XZ)
  Values values;
  /// Optional, one per component: written as VTK's ComponentName attributes
  /// so that the order is stated in the file and ParaView labels them.
  std::vector<std::string> component_names = {};

  /// Number of values held (points x components).
  std::size_t size() const;
};

/// Write one frame to `path` atomically. Every field must hold
/// points.size() * components values (std::invalid_argument otherwise);
/// IoError if the file can't be written.
void write_vtu(const std::filesystem::path& path, std::span<const Vec3> points,
               const std::vector<PointField>& fields, double time);

/// The values of points [first, first + count), `components` per point, written
/// to `out`: a field computed a piece at a time, so that a frame can be written
/// from the particles through a small buffer instead of a copy of them all.
template <class T>
struct ValueSource {
  using value_type = T;
  std::function<void(std::size_t first, std::size_t count, T* out)> fill;
};

/// A point-data array as the recipe for its values (PointField holds them).
struct LazyField {
  std::string name;
  std::string unit;
  int components = 1;
  std::variant<ValueSource<double>, ValueSource<float>, ValueSource<std::int32_t>,
               ValueSource<std::uint32_t>, ValueSource<std::uint8_t>>
      values;
  std::vector<std::string> component_names = {};
};

/// The values of `field` at all of its `points`, held in memory.
PointField materialise(const LazyField& field, std::size_t points);

/// Write a frame whose fields are computed as they are written (a field at a
/// time through a small buffer, so that no copy of the data is made); the
/// same bytes as write_vtu of the materialised fields. Returns the file
/// uncommitted: nothing appears at `path` until the caller's commit(), which
/// may run on another thread (io/background_writer.hpp). The sources must
/// stay valid until this returns. IoError if it can't be written.
AtomicFile write_vtu_lazy(const std::filesystem::path& path, std::span<const Vec3> points,
                          const std::vector<LazyField>& fields, double time);

/// Write the .pvtu file of a frame written in pieces (one .vtu a rank of a
/// distributed run, each as write_vtu_lazy writes one), atomically: the
/// fields' names, types and components, which every piece has, the time,
/// and the pieces' file names relative to `path`'s folder. ParaView and VTK's
/// vtkXMLPUnstructuredGridReader read it as one data set. IoError if it
/// can't be written.
void write_pvtu(const std::filesystem::path& path, const std::vector<LazyField>& fields,
                const std::vector<std::string>& pieces, double time);

}  // namespace lamina
