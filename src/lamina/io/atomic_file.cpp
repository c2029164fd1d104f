#include "lamina/io/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <system_error>
#include <utility>

#include <fmt/format.h>

#include "lamina/core/error.hpp"

namespace lamina {
namespace {

// Large enough that a multi-gigabyte frame costs few system calls, small
// enough not to matter beside the particle arrays.
constexpr std::size_t buffer_size = std::size_t{1} << 20;

[[noreturn]] void throw_io(std::string_view what, const std::filesystem::path& path, int error) {
  throw IoError(fmt::format("{} '{}': {}", what, path.string(), std::strerror(error)));
}

// Write all of `size` bytes, resuming after signals and short writes.
void write_all(int fd, const char* data, std::size_t size, const std::filesystem::path& path) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw_io("cannot write", path, errno);
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
}

}  // namespace

// Best effort: some file systems refuse fsync on a folder, and the data are
// already safe in the file by then.
void sync_directory(const std::filesystem::path& dir) {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

AtomicFile::AtomicFile(std::filesystem::path path)
    : path_(std::move(path)), temporary_(path_.string() + ".tmp." + std::to_string(::getpid())) {
  fd_ = ::open(temporary_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd_ < 0) {
    const int error = errno;
    throw IoError(fmt::format("cannot write '{}' (temporary file '{}'): {}", path_.string(),
                              temporary_.string(), std::strerror(error)));
  }
  buffer_.reserve(buffer_size);
}

AtomicFile::AtomicFile(AtomicFile&& other) noexcept
    : path_(std::move(other.path_)),
      temporary_(std::move(other.temporary_)),
      fd_(std::exchange(other.fd_, -1)),
      buffer_(std::move(other.buffer_)) {}

AtomicFile::~AtomicFile() { discard(); }

void AtomicFile::write(std::string_view bytes) { write(bytes.data(), bytes.size()); }

void AtomicFile::write(const void* data, std::size_t size) {
  if (fd_ < 0) throw std::logic_error("AtomicFile::write after commit or failure");
  if (size == 0) return;
  const char* bytes = static_cast<const char*>(data);
  if (buffer_.size() + size > buffer_size) {
    flush_buffer();
    // Large blocks skip the buffer: copying them would only cost time.
    if (size >= buffer_size) {
      try {
        write_all(fd_, bytes, size, path_);
      } catch (...) {
        discard();
        throw;
      }
      return;
    }
  }
  buffer_.append(bytes, size);
}

void AtomicFile::flush_buffer() {
  try {
    write_all(fd_, buffer_.data(), buffer_.size(), path_);
  } catch (...) {
    discard();
    throw;
  }
  buffer_.clear();
}

void AtomicFile::commit() {
  if (fd_ < 0) throw std::logic_error("AtomicFile::commit twice or after failure");
  flush_buffer();
  // fsync before rename: otherwise a crash can leave the new name pointing
  // at a file whose data never reached the disk.
  if (::fsync(fd_) != 0) {
    const int error = errno;
    discard();
    throw_io("cannot write", path_, error);
  }
  const int fd = std::exchange(fd_, -1);
  if (::close(fd) != 0) {
    const int error = errno;
    ::unlink(temporary_.c_str());
    throw_io("cannot write", path_, error);
  }
  if (::rename(temporary_.c_str(), path_.c_str()) != 0) {
    const int error = errno;
    ::unlink(temporary_.c_str());
    throw_io("cannot replace", path_, error);
  }
  sync_directory(path_.parent_path());
}

void AtomicFile::discard() noexcept {
  if (fd_ < 0) return;
  ::close(std::exchange(fd_, -1));
  ::unlink(temporary_.c_str());
}

void write_file_atomically(const std::filesystem::path& path, std::string_view bytes) {
  AtomicFile file(path);
  file.write(bytes);
  file.commit();
}

void ensure_directory(const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) {
    throw IoError(fmt::format("cannot create output folder '{}': {}", path.string(), ec.message()));
  }
  if (!std::filesystem::is_directory(path, ec)) {
    throw IoError(fmt::format("output folder '{}' exists but is not a folder", path.string()));
  }
  // access() tells the truth for this process's user, including read-only mounts.
  if (::access(path.c_str(), W_OK | X_OK) != 0) {
    throw_io("cannot write into output folder", path, errno);
  }
}

std::string read_file(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw_io("cannot read", path, errno);
  std::string bytes;
  char chunk[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, chunk, sizeof chunk);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int error = errno;
      ::close(fd);
      throw_io("cannot read", path, error);
    }
    if (n == 0) break;
    bytes.append(chunk, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return bytes;
}

}  // namespace lamina
