#pragma once
/// Particle frames for ParaView: VTK XML UnstructuredGrid (.vtu) files and
/// the .pvd collection that lists them with their times.
///
/// Each frame holds the particles as points, one VTK_VERTEX cell per point,
/// and one point-data array per field, all in raw binary appended data
/// (UInt64 block headers, little endian), which ParaView, VTK and meshio read.
/// The time is stored as the FieldData array "TimeValue" and every field's
/// unit is listed in a comment at the top of the file.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "lamina/core/tensor.hpp"
#include "lamina/io/atomic_file.hpp"

namespace lamina {

class ParticleStore;

/// One point-data array: `components` values per point, point after point.
///
/// The element type of `values` sets the VTK type (Float64, Float32, Int32,
/// UInt32, UInt8). Add a field with designated initialisers, e.g.
///   fields.push_back({.name = "ply", .unit = "1", .values = std::move(ply)});
struct PointField {
  using Values = std::variant<std::vector<double>, std::vector<float>,
                              std::vector<std::int32_t>, std::vector<std::uint32_t>,
                              std::vector<std::uint8_t>>;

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

/// The standard output fields of the owned particles, in this order:
/// id, body, material, velocity, displacement, density, pressure, stress,
/// von_mises, mass, internal_energy, smoothing, held, ply, ply_angle,
/// interface, damage, then damage_<mode>, onset_<mode> and shear_share_<mode>
/// for each damage mode (damage/chang_chang.hpp). The stress is given in
/// VTK's symmetric tensor order XX, YY, ZZ, XY, YZ, XZ (the store's is Voigt
/// xx, yy, zz, yz, xz, xy). Callers append their own fields to the result.
std::vector<PointField> particle_fields(const ParticleStore& store);

/// The positions of the owned particles, the points that go with particle_fields.
std::span<const Vec3> owned_positions(const ParticleStore& store);

/// Write the frame of the owned particles at `time` (points: their positions;
/// fields: particle_fields, the same bytes as write_vtu of those) straight from
/// the store, a field at a time through a small buffer, so that no copy of the
/// particles is made. Returns the file uncommitted: nothing appears at `path`
/// until the caller's commit(), which needs the store no more and may run on
/// another thread (io/background_writer.hpp). IoError if it can't be written.
AtomicFile write_particle_frame(const std::filesystem::path& path, const ParticleStore& store,
                                double time);

/// One entry of a .pvd collection.
struct PvdFrame {
  double time = 0.0;  ///< s
  std::string file;   ///< relative to the folder of the .pvd file
};

/// A ParaView collection (.pvd) of frames, rewritten atomically after every
/// frame so that an interrupted run leaves a valid collection of the frames
/// already written.
class PvdWriter {
 public:
  /// A new, empty collection at `pvd_path` (e.g. out/particles.pvd); nothing
  /// is written until the first frame.
  explicit PvdWriter(std::filesystem::path pvd_path);

  /// Continue the collection in an existing .pvd file (for a restart);
  /// IoError if it can't be read or isn't a collection.
  static PvdWriter resume(const std::filesystem::path& pvd_path);

  /// Write frame `index` of the particles beside the .pvd file as
  /// `<stem>_<index, six digits>.vtu`, then list it; the .pvd never names a
  /// file that is not complete on disk.
  void write_frame(std::size_t index, double time, std::span<const Vec3> points,
                   const std::vector<PointField>& fields);

  /// List a frame file already written (relative to the .pvd's folder) and
  /// rewrite the .pvd.
  void add(double time, std::string file);

  /// Forget the frames later than `time` (a restart from an earlier
  /// checkpoint rewrites them) and rewrite the .pvd.
  void drop_after(double time);

  /// The file name frame `index` gets, e.g. "particles_000012.vtu".
  std::string frame_file_name(std::size_t index) const;

  const std::vector<PvdFrame>& frames() const { return frames_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  void rewrite() const;

  std::filesystem::path path_;
  std::vector<PvdFrame> frames_;
};

}  // namespace lamina
