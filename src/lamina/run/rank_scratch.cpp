#include "lamina/run/rank_scratch.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/types.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <optional>
#include <string_view>
#include <system_error>

#include "lamina/io/atomic_file.hpp"

namespace lamina {

namespace fs = std::filesystem;

namespace {

/// The pid of a folder named `lamina-<pid>-rank<r>` (digits both), else none.
std::optional<long> scratch_pid(std::string_view name) {
  constexpr std::string_view prefix = "lamina-", middle = "-rank";
  if (!name.starts_with(prefix)) return std::nullopt;
  name.remove_prefix(prefix.size());
  const auto cut = name.find(middle);
  if (cut == std::string_view::npos) return std::nullopt;
  const std::string_view pid_text = name.substr(0, cut);
  const std::string_view rank_text = name.substr(cut + middle.size());
  if (rank_text.empty() || rank_text.find_first_not_of("0123456789") != std::string_view::npos)
    return std::nullopt;
  // The whole pid text a positive number (from_chars takes no '+' and stops
  // at the first non-digit; a '-' gives a value <= 0).
  long pid = 0;
  const char* end = pid_text.data() + pid_text.size();
  const auto [stop, err] = std::from_chars(pid_text.data(), end, pid);
  if (err != std::errc() || stop != end || pid <= 0) return std::nullopt;
  return pid;
}

/// Whether a folder's owner is gone, by its lock file when it has one.
/// While the answer is "gone" from the lock, `held` keeps the lock (so
/// that no owner takes it while the folder is removed); the caller closes it.
bool owner_gone(const fs::path& folder, long pid, int& held) {
  const fs::path lock = folder / rank_scratch_lock;
  const int fd = ::open(lock.c_str(), O_RDWR | O_CLOEXEC);
  if (fd >= 0) {
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
      held = fd;
      return true;
    }
    ::close(fd);
    return false;  // EWOULDBLOCK: a live rank holds it
  }
  // No lock file: gone only on ESRCH (EPERM means it lives, under another user).
  return ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH;
}

}  // namespace

std::size_t remove_stale_rank_scratch(const fs::path& dir) {
  std::size_t removed = 0;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::optional<long> pid = scratch_pid(it->path().filename().native());
    if (!pid) continue;
    std::error_code kind_ec;
    if (!it->is_directory(kind_ec)) continue;
    int held = -1;
    if (!owner_gone(it->path(), *pid, held)) continue;
    std::error_code remove_ec;
    if (fs::remove_all(it->path(), remove_ec) > 0 && !remove_ec) ++removed;
    if (held >= 0) ::close(held);
  }
  return removed;
}

RankScratch::RankScratch(const Communicator& comm) {
  if (comm.root()) return;
  const fs::path temp = fs::temp_directory_path();
  remove_stale_rank_scratch(temp);
  path_ = temp / fmt::format("lamina-{}-rank{}", static_cast<long>(::getpid()), comm.rank());
  ensure_directory(path_);
  // Held until the process ends: a sweep of another run leaves the folder.
  // Locked under a name of its own first, so that no sweep finds the lock
  // file before it is held.
  const fs::path lock = path_ / rank_scratch_lock;
  const fs::path fresh = path_ / fmt::format("{}.{}", rank_scratch_lock, ::getpid());
  lock_ = ::open(fresh.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0600);
  if (lock_ < 0 || ::flock(lock_, LOCK_EX | LOCK_NB) != 0 ||
      std::rename(fresh.c_str(), lock.c_str()) != 0) {
    const int error = errno;
    if (lock_ >= 0) ::close(lock_);
    std::error_code ec;
    fs::remove_all(path_, ec);
    throw std::system_error(error, std::generic_category(),
                            fmt::format("cannot hold the rank's scratch folder {} (its {})",
                                        path_.string(), rank_scratch_lock));
  }
}

RankScratch::~RankScratch() {
  std::error_code ec;
  if (!path_.empty()) fs::remove_all(path_, ec);
  if (lock_ >= 0) ::close(lock_);
}

}  // namespace lamina
