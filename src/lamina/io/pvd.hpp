#pragma once
/// ParaView collections (.pvd): the XML file that lists a run's frames
/// (io/vtk_writer.hpp's .vtu files) with their times, written and read back
/// for a restart.
#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "lamina/core/tensor.hpp"

namespace lamina {

struct PointField;  // io/vtk_writer.hpp, which includes this header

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
