#pragma once
/// Files that appear whole or not at all.
///
/// Every output of a run goes through AtomicFile: the bytes are written to a
/// temporary file beside the target, flushed to disk, and renamed over the
/// target. A run killed at any moment leaves either the previous version or
/// the new one, never a truncated file that ParaView or a restart would choke
/// on. Every failure throws IoError naming the file and the system's reason.
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

namespace lamina {

/// A file being written in place of `path`; it replaces `path` on commit().
///
/// The bytes go to `<path>.tmp.<pid>` in the same folder (so the rename
/// stays on one file system). Destroying the object without commit() removes
/// the temporary file and leaves `path` as it was. Two AtomicFiles for the
/// same path in one process at once are not supported.
class AtomicFile {
 public:
  /// Open the temporary file for writing; throws IoError if it can't be created.
  explicit AtomicFile(std::filesystem::path path);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  AtomicFile(AtomicFile&& other) noexcept;
  AtomicFile& operator=(AtomicFile&&) = delete;
  ~AtomicFile();

  /// Append bytes (buffered); throws IoError on a write failure (disk full).
  void write(std::string_view bytes);
  void write(const void* data, std::size_t size);

  /// Flush, fsync, close and rename over the target; throws IoError on failure
  /// (the temporary file is then removed and the target left as it was).
  void commit();

  const std::filesystem::path& path() const { return path_; }
  const std::filesystem::path& temporary_path() const { return temporary_; }

 private:
  void flush_buffer();
  void discard() noexcept;

  std::filesystem::path path_;
  std::filesystem::path temporary_;
  int fd_ = -1;
  std::string buffer_;
};

/// Replace `path` by `bytes` atomically (an AtomicFile written and committed).
void write_file_atomically(const std::filesystem::path& path, std::string_view bytes);

/// fsync the folder `dir` (the current one when empty), which makes a rename
/// into it durable; silent where the file system refuses.
void sync_directory(const std::filesystem::path& dir);

/// Create the folder `path` (and its parents) if needed; throws IoError naming
/// it if it can't be created, is not a folder, or is not writable.
void ensure_directory(const std::filesystem::path& path);

/// The whole content of a file; throws IoError naming it if it can't be read.
std::string read_file(const std::filesystem::path& path);

}  // namespace lamina
