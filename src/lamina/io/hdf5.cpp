#include "lamina/io/hdf5.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>

#include "lamina/core/error.hpp"

namespace lamina {
namespace {

// About 1 MiB per chunk: large enough that the checksums cost little,
// small enough that a chunk passes through HDF5's filter without a big copy.
constexpr std::size_t chunk_bytes = std::size_t{1} << 20;

}  // namespace

std::string hdf5_error() {
  std::string text;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned n, const H5E_error2_t* e, void* data) -> herr_t {
        if (n == 0 && e->desc) *static_cast<std::string*>(data) = e->desc;
        return 0;
      },
      &text);
  H5Eclear2(H5E_DEFAULT);
  return text.empty() ? "HDF5 error" : text;
}

void silence_hdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

// Without HDF5's file locks: a checkpoint is written under a temporary name
// by one process and read only once renamed, so the locks protect nothing,
// and they fail on file systems without flock (NFS, Lustre).
hid_t hdf5_file_access(bool latest_format) {
  const hid_t access = H5Pcreate(H5P_FILE_ACCESS);
  if (access < 0) return access;
  // The newest file format: its metadata carry checksums, so damage shows.
  if (latest_format && H5Pset_libver_bounds(access, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST) < 0) {
    H5Pclose(access);
    return H5I_INVALID_HID;
  }
#if H5_VERSION_GE(1, 10, 7)
  if (H5Pset_file_locking(access, false, true) < 0) {
    H5Pclose(access);
    return H5I_INVALID_HID;
  }
#endif
  return access;
}

// ---------------------------------------------------------------------------
// Writing.

void Hdf5Writer::fail(std::string_view what) const {
  throw IoError(
      fmt::format("cannot write {} '{}': {}: {}", kind, path.string(), what, hdf5_error()));
}

void Hdf5Writer::check(herr_t status, std::string_view what) const {
  if (status < 0) fail(what);
}

void Hdf5Writer::attribute(hid_t object, const char* name, hid_t type, const void* value,
                           std::size_t count) const {
  const hsize_t dims[1] = {count};
  Hid space(count == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, dims, nullptr), H5Sclose);
  Hid attr(H5Acreate2(object, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!space.ok() || !attr.ok()) fail(fmt::format("attribute {}", name));
  check(H5Awrite(attr, type, value), fmt::format("attribute {}", name));
}

void Hdf5Writer::attribute(hid_t object, const char* name, double value) const {
  attribute(object, name, H5T_NATIVE_DOUBLE, &value);
}

void Hdf5Writer::attribute(hid_t object, const char* name, long value) const {
  const std::int64_t v = value;
  attribute(object, name, H5T_NATIVE_INT64, &v);
}

void Hdf5Writer::attribute(hid_t object, const char* name, std::size_t value) const {
  const std::uint64_t v = value;
  attribute(object, name, H5T_NATIVE_UINT64, &v);
}

void Hdf5Writer::attribute(hid_t object, const char* name, const Vec3& value) const {
  const double v[3] = {value.x, value.y, value.z};
  attribute(object, name, H5T_NATIVE_DOUBLE, v, 3);
}

void Hdf5Writer::attribute(hid_t object, const char* name, std::string_view value) const {
  // Fixed-length, so that h5py and h5dump show it as plain text.
  Hid type(H5Tcopy(H5T_C_S1), H5Tclose);
  check(H5Tset_size(type, std::max<std::size_t>(value.size(), 1)), name);
  check(H5Tset_strpad(type, H5T_STR_NULLPAD), name);
  std::string padded(value);
  padded.resize(std::max<std::size_t>(value.size(), 1), '\0');
  attribute(object, name, type, padded.data());
}

void Hdf5Writer::dataset(hid_t file, const std::string& name, hid_t type, std::size_t rows,
                         std::size_t components, const void* data) const {
  const int rank = components == 1 ? 1 : 2;
  const hsize_t dims[2] = {rows, components};
  Hid space(H5Screate_simple(rank, dims, nullptr), H5Sclose);
  Hid create(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  Hid links(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  if (!space.ok() || !create.ok() || !links.ok()) fail(name);
  check(H5Pset_create_intermediate_group(links, 1), name);
  if (rows > 0) {
    // Equal chunks: HDF5 stores the last chunk whole, so a chunk of a fixed
    // size would waste up to a chunk per dataset.
    const std::size_t bytes = rows * components * H5Tget_size(type);
    const std::size_t chunks = std::max<std::size_t>(1, (bytes + chunk_bytes - 1) / chunk_bytes);
    const hsize_t chunk[2] = {(rows + chunks - 1) / chunks, components};
    check(H5Pset_chunk(create, rank, chunk), name);
    check(H5Pset_fletcher32(create), name);
  }
  Hid set(H5Dcreate2(file, name.c_str(), type, space, links, create, H5P_DEFAULT), H5Dclose);
  if (!set.ok()) fail(name);
  if (rows > 0) check(H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), name);
}

void Hdf5Writer::text_dataset(hid_t file, const char* name, std::string_view text) const {
  Hid type(H5Tcopy(H5T_C_S1), H5Tclose);
  check(H5Tset_size(type, std::max<std::size_t>(text.size(), 1)), name);
  check(H5Tset_strpad(type, H5T_STR_NULLPAD), name);
  std::string padded(text);
  padded.resize(std::max<std::size_t>(text.size(), 1), '\0');
  dataset(file, name, type, 1, 1, padded.data());
}

// ---------------------------------------------------------------------------
// Reading.

void Hdf5Reader::fail(std::string_view why) const {
  throw InputError(fmt::format("{} '{}': {}", kind, path.string(), why));
}

void Hdf5Reader::damaged(std::string_view what) const {
  fail(fmt::format("cannot read {}: {} (the file is damaged or not a lamina {})", what,
                   hdf5_error(), kind));
}

Hid Hdf5Reader::open_attribute(hid_t object, const char* name) const {
  if (H5Aexists(object, name) <= 0) fail(fmt::format("the attribute \"{}\" is missing", name));
  Hid attr(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  if (!attr.ok()) damaged(fmt::format("attribute {}", name));
  return attr;
}

void Hdf5Reader::read_attribute(hid_t object, const char* name, hid_t type, void* value,
                                std::size_t count) const {
  Hid attr = open_attribute(object, name);
  Hid space(H5Aget_space(attr), H5Sclose);
  if (!space.ok()) damaged(name);
  const hssize_t points = H5Sget_simple_extent_npoints(space);
  if (points < 0 || static_cast<std::size_t>(points) != count)
    fail(fmt::format("the attribute \"{}\" holds {} values; expected {}", name, points, count));
  if (H5Aread(attr, type, value) < 0) damaged(fmt::format("attribute {}", name));
}

double Hdf5Reader::real(hid_t object, const char* name) const {
  double v = 0.0;
  read_attribute(object, name, H5T_NATIVE_DOUBLE, &v);
  return v;
}

long Hdf5Reader::integer(hid_t object, const char* name) const {
  std::int64_t v = 0;
  read_attribute(object, name, H5T_NATIVE_INT64, &v);
  return static_cast<long>(v);
}

std::size_t Hdf5Reader::count(hid_t object, const char* name) const {
  std::uint64_t v = 0;
  read_attribute(object, name, H5T_NATIVE_UINT64, &v);
  return static_cast<std::size_t>(v);
}

Vec3 Hdf5Reader::vec3(hid_t object, const char* name) const {
  double v[3] = {};
  read_attribute(object, name, H5T_NATIVE_DOUBLE, v, 3);
  return {v[0], v[1], v[2]};
}

template <class Read>
std::string Hdf5Reader::text(hid_t type_of_value, const char* name, Read&& read) const {
  if (H5Tget_class(type_of_value) != H5T_STRING || H5Tis_variable_str(type_of_value) != 0)
    fail(fmt::format("\"{}\" is not a fixed-length string", name));
  const std::size_t size = H5Tget_size(type_of_value);
  Hid memory(H5Tcopy(H5T_C_S1), H5Tclose);
  if (H5Tset_size(memory, size) < 0 || H5Tset_strpad(memory, H5T_STR_NULLPAD) < 0) damaged(name);
  std::string value(size, '\0');
  if (read(memory, value.data()) < 0) damaged(name);
  value.erase(std::find(value.begin(), value.end(), '\0'), value.end());
  return value;
}

std::string Hdf5Reader::string_attribute(hid_t object, const char* name) const {
  Hid attr = open_attribute(object, name);
  Hid type(H5Aget_type(attr), H5Tclose);
  if (!type.ok()) damaged(name);
  return text(type, name,
              [&](hid_t memory, void* buffer) { return H5Aread(attr, memory, buffer); });
}

std::string Hdf5Reader::string_dataset(hid_t file, const char* name) const {
  if (H5Lexists(file, name, H5P_DEFAULT) <= 0)
    fail(fmt::format("the dataset \"{}\" is missing", name));
  Hid set(H5Dopen2(file, name, H5P_DEFAULT), H5Dclose);
  if (!set.ok()) damaged(name);
  Hid type(H5Dget_type(set), H5Tclose);
  Hid space(H5Dget_space(set), H5Sclose);
  if (!type.ok() || !space.ok()) damaged(name);
  if (H5Sget_simple_extent_npoints(space) != 1) fail(fmt::format("\"{}\" is not one string", name));
  return text(type, name, [&](hid_t memory, void* buffer) {
    return H5Dread(set, memory, H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer);
  });
}

}  // namespace lamina
