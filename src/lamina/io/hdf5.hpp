#pragma once
/// HDF5 files, the general layer under the checkpoints (run/checkpoint.cpp):
/// an identifier closed when it goes out of scope, HDF5's error text, file
/// access without file locks, and a writer and a reader of attributes and
/// datasets whose errors name the file. The writer stores every dataset
/// chunked with a Fletcher-32 checksum, and with the newest file format the
/// metadata carry HDF5's own checksums, so that a damaged file is refused with
/// a message instead of being read wrong. Knows nothing of what a file holds.
#include <hdf5.h>

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>

#include "lamina/core/tensor.hpp"

namespace lamina {

/// An HDF5 identifier closed when it goes out of scope.
class Hid {
 public:
  Hid(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Hid(Hid&& other) noexcept
      : id_(std::exchange(other.id_, H5I_INVALID_HID)), close_(other.close_) {}
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  Hid& operator=(Hid&&) = delete;
  ~Hid() {
    if (id_ >= 0) close_(id_);
  }
  operator hid_t() const { return id_; }
  bool ok() const { return id_ >= 0; }
  /// Close now and say whether that worked (for the file: that is when the
  /// last bytes are written).
  bool close() { return close_(std::exchange(id_, H5I_INVALID_HID)) >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

/// The most specific message on HDF5's error stack, which is then cleared.
std::string hdf5_error();

/// HDF5 prints its error stack to stderr by default; we report errors
/// ourselves, with the file's name.
void silence_hdf5();

/// File access properties without HDF5's file locks; with `latest_format`
/// also the newest file format (its metadata carry checksums). A negative
/// identifier on failure.
hid_t hdf5_file_access(bool latest_format);

/// Writes attributes and datasets into an open file; IoError "cannot write
/// <kind> '<path>': <what>: <HDF5's message>" on any failure.
struct Hdf5Writer {
  std::filesystem::path path;  ///< the file's name, for messages
  std::string kind;            ///< what the file is, for messages, e.g. "checkpoint"

  [[noreturn]] void fail(std::string_view what) const;
  void check(herr_t status, std::string_view what) const;

  /// An attribute of `count` values of `type` (a scalar when count is 1).
  void attribute(hid_t object, const char* name, hid_t type, const void* value,
                 std::size_t count = 1) const;
  void attribute(hid_t object, const char* name, double value) const;
  void attribute(hid_t object, const char* name, long value) const;         ///< as int64
  void attribute(hid_t object, const char* name, std::size_t value) const;  ///< as uint64
  void attribute(hid_t object, const char* name, const Vec3& value) const;  ///< 3 doubles
  /// A fixed-length string, so that h5py and h5dump show it as plain text.
  void attribute(hid_t object, const char* name, std::string_view value) const;

  /// A dataset of `rows` x `components` values (rank 1 when components is 1),
  /// chunked with a checksum; intermediate groups of `name` are created.
  void dataset(hid_t file, const std::string& name, hid_t type, std::size_t rows,
               std::size_t components, const void* data) const;
  /// A dataset of one fixed-length string.
  void text_dataset(hid_t file, const char* name, std::string_view text) const;
};

/// Reads attributes and datasets back; InputError "<kind> '<path>': <why>"
/// when one is missing or of another shape, and "cannot read ...: <HDF5's
/// message> (the file is damaged or not a lamina <kind>)" when HDF5 fails.
struct Hdf5Reader {
  std::filesystem::path path;  ///< the file's name, for messages
  std::string kind;            ///< what the file is, for messages, e.g. "checkpoint"

  [[noreturn]] void fail(std::string_view why) const;
  [[noreturn]] void damaged(std::string_view what) const;

  Hid open_attribute(hid_t object, const char* name) const;
  /// An attribute of exactly `count` values, converted to `type`.
  void read_attribute(hid_t object, const char* name, hid_t type, void* value,
                      std::size_t count = 1) const;
  double real(hid_t object, const char* name) const;
  long integer(hid_t object, const char* name) const;
  std::size_t count(hid_t object, const char* name) const;
  Vec3 vec3(hid_t object, const char* name) const;
  std::string string_attribute(hid_t object, const char* name) const;
  std::string string_dataset(hid_t file, const char* name) const;

 private:
  // A string stored in a fixed-length string type (attribute or dataset).
  template <class Read>
  std::string text(hid_t type_of_value, const char* name, Read&& read) const;
};

}  // namespace lamina
