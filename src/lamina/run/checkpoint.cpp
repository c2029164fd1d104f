#include "lamina/run/checkpoint.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <span>
#include <string_view>
#include <system_error>
#include <utility>

#include "lamina/core/error.hpp"
#include "lamina/io/atomic_file.hpp"
#include "lamina/io/hdf5.hpp"

namespace lamina {
namespace {

namespace fs = std::filesystem;

// Layout version of the file; read_checkpoint refuses others.
constexpr long format_version = 1;
constexpr std::string_view format_name = "lamina checkpoint";
// What the messages of the HDF5 layer (io/hdf5.hpp) call the file.
constexpr std::string_view file_kind = "checkpoint";

hid_t native_type(StateScalar s) {
  switch (s) {
    case StateScalar::float64:
      return H5T_NATIVE_DOUBLE;
    case StateScalar::float32:
      return H5T_NATIVE_FLOAT;
    case StateScalar::int32:
      return H5T_NATIVE_INT32;
    case StateScalar::uint32:
      return H5T_NATIVE_UINT32;
    case StateScalar::uint8:
      return H5T_NATIVE_UINT8;
  }
  return H5T_NATIVE_DOUBLE;
}

std::size_t scalar_bytes(StateScalar s) { return H5Tget_size(native_type(s)); }

// ---------------------------------------------------------------------------
// Writing.

void write_contents(hid_t file, const Hdf5Writer& w, const SolverState& s, const RunProgress& r,
                    std::string_view case_toml, std::string_view version, int ranks) {
  w.attribute(file, "format", format_name);
  // A distributed run's checkpoint is in pieces (checkpoint_piece_path); the
  // main file says how many. (Left out alone: the file is what it was.)
  if (ranks > 1) w.attribute(file, "ranks", static_cast<long>(ranks));
  w.attribute(file, "format_version", format_version);
  w.attribute(file, "version", version);
  w.attribute(file, "step", s.steps);
  w.attribute(file, "time", s.time);
  w.attribute(file, "particles", s.particles);
  w.text_dataset(file, "case", case_toml);

  for (const StateArray& a : s.arrays) {
    const std::size_t row = a.components * scalar_bytes(a.scalar);
    const auto bytes = a.data();
    if (row == 0 || bytes.size() != s.particles * row)
      throw IoError(
          fmt::format("cannot write checkpoint '{}': array {} holds {} bytes for {} "
                      "particles",
                      w.path.string(), a.name, bytes.size(), s.particles));
    w.dataset(file, a.name, native_type(a.scalar), s.particles, a.components, bytes.data());
  }

  Hid solver(H5Lexists(file, "solver", H5P_DEFAULT) > 0
                 ? H5Gopen2(file, "solver", H5P_DEFAULT)
                 : H5Gcreate2(file, "solver", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
             H5Gclose);
  if (!solver.ok()) w.fail("group solver");
  w.attribute(solver, "time", s.time);
  w.attribute(solver, "steps", s.steps);
  w.attribute(solver, "first_dt", s.first_dt);
  w.attribute(solver, "damage_released", s.damage_released);
  w.attribute(solver, "rebuilds", s.rebuilds);
  w.attribute(solver, "fallbacks", s.fallbacks);
  w.attribute(solver, "contact_energy", s.contact.energy);
  w.attribute(solver, "contact_force_on_projectile", s.contact.force_on_projectile);
  w.attribute(solver, "contact_active_pairs", s.contact.active_pairs);

  Hid run(H5Gcreate2(file, "run", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (!run.ok()) w.fail("group run");
  w.attribute(run, "next_output", r.next_output);
  w.attribute(run, "frames", r.frames);
  w.attribute(run, "next_map", r.next_map);
  w.attribute(run, "last_record_time", r.last_record_time);
  w.attribute(run, "worst_energy_error", r.worst_energy_error);
  w.attribute(run, "initial_kinetic", r.initial_kinetic);
  w.attribute(run, "initial_internal", r.initial_internal);
  w.attribute(run, "initial_contact", r.initial_contact);
  w.attribute(run, "initial_total", r.initial_total);
  w.attribute(run, "initial_momentum", r.initial_momentum);
  w.attribute(run, "initial_projectile_velocity", r.initial_projectile_velocity);
  w.attribute(run, "wall_seconds", r.wall_seconds);
  w.attribute(run, "resumes", r.resumes);
  std::string maps;
  for (const auto& f : r.map_files) maps += f + "\n";
  w.attribute(run, "map_files", std::string_view(maps));
}

// ---------------------------------------------------------------------------
// Reading.

StateScalar scalar_of(const Hdf5Reader& r, hid_t type, const std::string& name) {
  const H5T_class_t cls = H5Tget_class(type);
  const std::size_t size = H5Tget_size(type);
  if (cls == H5T_FLOAT && size == 8) return StateScalar::float64;
  if (cls == H5T_FLOAT && size == 4) return StateScalar::float32;
  if (cls == H5T_INTEGER) {
    const bool sign = H5Tget_sign(type) == H5T_SGN_2;
    if (sign && size == 4) return StateScalar::int32;
    if (!sign && size == 4) return StateScalar::uint32;
    if (!sign && size == 1) return StateScalar::uint8;
  }
  r.fail(fmt::format("the dataset \"{}\" has an element type this version does not read", name));
}

// Every dataset of a group, as state arrays of `particles` rows.
void read_arrays(const Hdf5Reader& r, hid_t file, const char* group_name, std::size_t particles,
                 std::vector<StateArray>& out) {
  if (H5Lexists(file, group_name, H5P_DEFAULT) <= 0)
    r.fail(fmt::format("the group \"{}\" is missing", group_name));
  Hid group(H5Gopen2(file, group_name, H5P_DEFAULT), H5Gclose);
  if (!group.ok()) r.damaged(group_name);
  std::vector<std::string> names;
  hsize_t at = 0;
  const herr_t listed = H5Literate(
      group, H5_INDEX_NAME, H5_ITER_INC, &at,
      [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->emplace_back(name);
        return 0;
      },
      &names);
  if (listed < 0) r.damaged(fmt::format("the contents of {}", group_name));
  for (const std::string& leaf : names) {
    const std::string name = fmt::format("{}/{}", group_name, leaf);
    Hid set(H5Dopen2(group, leaf.c_str(), H5P_DEFAULT), H5Dclose);
    if (!set.ok()) r.damaged(name);
    Hid type(H5Dget_type(set), H5Tclose);
    Hid space(H5Dget_space(set), H5Sclose);
    if (!type.ok() || !space.ok()) r.damaged(name);
    StateArray a;
    a.name = name;
    a.scalar = scalar_of(r, type, name);
    const int rank = H5Sget_simple_extent_ndims(space);
    hsize_t dims[2] = {0, 1};
    if (rank < 1 || rank > 2 || H5Sget_simple_extent_dims(space, dims, nullptr) < 0)
      r.fail(fmt::format("the dataset \"{}\" is not a table of particles", name));
    if (dims[0] != particles)
      r.fail(
          fmt::format("the dataset \"{}\" has {} rows for {} particles", name, dims[0], particles));
    a.components = rank == 2 ? dims[1] : 1;
    a.bytes.resize(particles * a.components * scalar_bytes(a.scalar));
    if (particles > 0 &&
        H5Dread(set, native_type(a.scalar), H5S_ALL, H5S_ALL, H5P_DEFAULT, a.bytes.data()) < 0)
      r.damaged(name);
    out.push_back(std::move(a));
  }
}

}  // namespace

fs::path checkpoint_path(const fs::path& dir, long step) {
  return dir / fmt::format("checkpoint-{:09d}.h5", step);
}

fs::path checkpoint_piece_path(const fs::path& path, int rank) {
  return path.string() + fmt::format(".rank{}", rank);
}

void write_checkpoint(const fs::path& path, const SolverState& solver, const RunProgress& run,
                      std::string_view case_toml, std::string_view version, int ranks) {
  silence_hdf5();
  const fs::path temporary = path.string() + ".tmp." + std::to_string(::getpid());
  const Hdf5Writer w{path, std::string(file_kind)};
  try {
    Hid access(hdf5_file_access(true), H5Pclose);
    if (!access.ok()) w.fail("file access properties");
    Hid file(H5Fcreate(temporary.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access), H5Fclose);
    if (!file.ok())
      throw IoError(fmt::format("cannot write checkpoint '{}' (temporary file '{}'): {}",
                                path.string(), temporary.string(), hdf5_error()));
    write_contents(file, w, solver, run, case_toml, version, ranks);
    if (!file.close()) w.fail("closing the file");
    // fsync before rename: otherwise a crash can leave the name pointing at a
    // file whose data never reached the disk.
    const int fd = ::open(temporary.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0 || ::fsync(fd) != 0) {
      const int error = errno;
      if (fd >= 0) ::close(fd);
      throw IoError(
          fmt::format("cannot write checkpoint '{}': {}", path.string(), std::strerror(error)));
    }
    ::close(fd);
    if (::rename(temporary.c_str(), path.c_str()) != 0)
      throw IoError(
          fmt::format("cannot write checkpoint '{}': {}", path.string(), std::strerror(errno)));
  } catch (...) {
    std::error_code ec;
    fs::remove(temporary, ec);
    throw;
  }
  sync_directory(path.parent_path());
}

namespace {

/// The arrays of `state` (n particles) in the order of their ids.
void sort_by_id(SolverState& state) {
  const auto id = std::find_if(state.arrays.begin(), state.arrays.end(),
                               [](const StateArray& a) { return a.name == "particles/id"; });
  if (id == state.arrays.end()) return;
  const std::size_t n = state.particles;
  std::vector<std::uint32_t> ids(n);
  std::memcpy(ids.data(), id->bytes.data(), n * sizeof(std::uint32_t));
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return ids[a] < ids[b]; });
  for (StateArray& a : state.arrays) {
    const std::size_t per = n > 0 ? a.bytes.size() / n : 0;
    std::vector<std::byte> sorted(a.bytes.size());
    for (std::size_t k = 0; k < n; ++k)
      std::memcpy(sorted.data() + k * per, a.bytes.data() + order[k] * per, per);
    a.bytes.swap(sorted);
  }
}

}  // namespace

Checkpoint read_checkpoint(const fs::path& path) {
  Checkpoint c = read_checkpoint_file(path);
  if (c.ranks <= 1) return c;
  // The other ranks' pieces: their particles after rank 0's, then all of
  // them in id order, the whole model's state as one process saves it.
  for (int r = 1; r < c.ranks; ++r) {
    const fs::path piece = checkpoint_piece_path(path, r);
    Checkpoint p = read_checkpoint_file(piece);
    if (p.solver.steps != c.solver.steps)
      throw InputError(fmt::format("checkpoint '{}': its piece '{}' is of step {}, not {}",
                                   path.string(), piece.string(), p.solver.steps, c.solver.steps));
    if (p.solver.arrays.size() != c.solver.arrays.size())
      throw InputError(fmt::format("checkpoint '{}': its piece '{}' holds other arrays",
                                   path.string(), piece.string()));
    for (std::size_t k = 0; k < c.solver.arrays.size(); ++k) {
      if (p.solver.arrays[k].name != c.solver.arrays[k].name)
        throw InputError(fmt::format("checkpoint '{}': its piece '{}' holds other arrays",
                                     path.string(), piece.string()));
      auto& into = c.solver.arrays[k].bytes;
      const auto& more = p.solver.arrays[k].bytes;
      into.insert(into.end(), more.begin(), more.end());
    }
    c.solver.particles += p.solver.particles;
  }
  sort_by_id(c.solver);
  c.ranks = 1;
  return c;
}

Checkpoint read_checkpoint_file(const fs::path& path) {
  silence_hdf5();
  const Hdf5Reader r{path, std::string(file_kind)};
  std::error_code ec;
  if (!fs::exists(path, ec)) r.fail("no such file");
  if (!fs::is_regular_file(path, ec)) r.fail("not a file");
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    r.fail("not an HDF5 file (damaged, truncated, or not a lamina checkpoint)");
  }
  Hid access(hdf5_file_access(false), H5Pclose);
  if (!access.ok()) r.damaged("the file access properties");
  Hid file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, access), H5Fclose);
  if (!file.ok()) r.damaged("the file");

  if (r.string_attribute(file, "format") != format_name) r.fail("not a lamina checkpoint");
  const long version = r.integer(file, "format_version");
  if (version != format_version)
    r.fail(
        fmt::format("format version {}; this program reads version {}", version, format_version));

  Checkpoint c;
  if (H5Aexists(file, "ranks") > 0) {
    c.ranks = static_cast<int>(r.integer(file, "ranks"));
    if (c.ranks < 1) r.fail("a checkpoint of fewer than one rank");
  }
  c.version = r.string_attribute(file, "version");
  c.case_toml = r.string_dataset(file, "case");
  SolverState& s = c.solver;
  s.particles = r.count(file, "particles");
  read_arrays(r, file, "particles", s.particles, s.arrays);
  read_arrays(r, file, "solver", s.particles, s.arrays);
  Hid solver(H5Gopen2(file, "solver", H5P_DEFAULT), H5Gclose);
  if (!solver.ok()) r.damaged("the group solver");
  s.time = r.real(solver, "time");
  s.steps = r.integer(solver, "steps");
  s.first_dt = r.real(solver, "first_dt");
  s.damage_released = r.real(solver, "damage_released");
  s.rebuilds = r.count(solver, "rebuilds");
  s.fallbacks = r.count(solver, "fallbacks");
  s.contact.energy = r.real(solver, "contact_energy");
  s.contact.force_on_projectile = r.vec3(solver, "contact_force_on_projectile");
  s.contact.active_pairs = r.count(solver, "contact_active_pairs");
  if (r.integer(file, "step") != s.steps) r.fail("the step of the file and of the solver differ");

  if (H5Lexists(file, "run", H5P_DEFAULT) <= 0) r.fail("the group \"run\" is missing");
  Hid run(H5Gopen2(file, "run", H5P_DEFAULT), H5Gclose);
  if (!run.ok()) r.damaged("the group run");
  RunProgress& p = c.run;
  p.next_output = r.real(run, "next_output");
  p.frames = r.count(run, "frames");
  p.next_map = r.count(run, "next_map");
  p.last_record_time = r.real(run, "last_record_time");
  p.worst_energy_error = r.real(run, "worst_energy_error");
  p.initial_kinetic = r.real(run, "initial_kinetic");
  p.initial_internal = r.real(run, "initial_internal");
  p.initial_contact = r.real(run, "initial_contact");
  p.initial_total = r.real(run, "initial_total");
  p.initial_momentum = r.vec3(run, "initial_momentum");
  p.initial_projectile_velocity = r.real(run, "initial_projectile_velocity");
  p.wall_seconds = r.real(run, "wall_seconds");
  p.resumes = r.integer(run, "resumes");
  const std::string maps = r.string_attribute(run, "map_files");
  for (std::size_t at = 0; at < maps.size();) {
    const std::size_t end = maps.find('\n', at);
    p.map_files.push_back(maps.substr(at, end - at));
    at = end == std::string::npos ? maps.size() : end + 1;
  }
  return c;
}

std::vector<CheckpointFile> list_checkpoints(const fs::path& dir) {
  std::vector<CheckpointFile> files;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    constexpr std::string_view prefix = "checkpoint-", suffix = ".h5";
    if (name.size() < prefix.size() + 9 + suffix.size() || !name.starts_with(prefix) ||
        !name.ends_with(suffix))
      continue;
    const std::string_view digits =
        std::string_view(name).substr(prefix.size(), name.size() - prefix.size() - suffix.size());
    if (digits.size() > 18 ||
        !std::all_of(digits.begin(), digits.end(), [](char ch) { return ch >= '0' && ch <= '9'; }))
      continue;
    files.push_back({std::stol(std::string(digits)), it->path()});
  }
  std::sort(files.begin(), files.end(),
            [](const CheckpointFile& a, const CheckpointFile& b) { return a.step > b.step; });
  return files;
}

void prune_checkpoints(const fs::path& dir, long keep) {
  const auto files = list_checkpoints(dir);
  std::error_code ec;
  for (std::size_t k = static_cast<std::size_t>(std::max(keep, 1L)); k < files.size(); ++k)
    fs::remove(files[k].path, ec);
  // Collected first: removing entries while iterating a folder is unspecified.
  // With them go the pieces whose main file is gone (checkpoint_piece_path).
  std::vector<fs::path> temporaries;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.find(".h5.tmp.") != std::string::npos) temporaries.push_back(it->path());
    const std::size_t piece = name.find(".h5.rank");
    if (piece != std::string::npos && !fs::exists(dir / name.substr(0, piece + 3), ec))
      temporaries.push_back(it->path());
  }
  for (const auto& t : temporaries) fs::remove(t, ec);
}

}  // namespace lamina
