#pragma once
/// The scratch folder of a distributed run's ranks other than 0: where each
/// keeps its copy of the history and the frame list (its steps' decisions
/// read them; rank 0 writes the run's own).
#include <cstddef>
#include <filesystem>

#include "lamina/parallel/communicator.hpp"

namespace lamina {

/// A folder of the rank's own under the system's temporary one,
/// `lamina-<pid>-rank<r>`, removed when the run ends; nothing on rank 0,
/// which writes into the run's output folder itself. The rank holds an
/// exclusive lock on the folder's `owner.lock` while it lives (the system
/// lets go of it however the process ends). A rank ended by MPI_Abort
/// (another rank failed or was killed) never runs the destructor, so each
/// new one first sweeps away the folders nobody holds
/// (remove_stale_rank_scratch).
class RankScratch {
 public:
  explicit RankScratch(const Communicator& comm);
  ~RankScratch();
  RankScratch(const RankScratch&) = delete;
  RankScratch& operator=(const RankScratch&) = delete;
  /// The folder for `out`'s history and frame list on this rank.
  std::filesystem::path folder(const std::filesystem::path& out) const {
    return path_.empty() ? out : path_;
  }

 private:
  std::filesystem::path path_;
  int lock_ = -1;  ///< the open owner.lock, locked (-1 on rank 0)
};

/// The file in a rank's scratch folder that its rank holds locked.
inline constexpr const char* rank_scratch_lock = "owner.lock";

/// Removes the folders `lamina-<pid>-rank<r>` in `dir` that no live rank
/// holds, and returns how many it removed. A folder with an `owner.lock`
/// goes when that file can be locked (its owner is gone, whatever its pid
/// now names: a reused pid, or a process of another pid namespace that
/// shares the folder); one without it (being made, or left by a lamina
/// before the lock) when its pid names no process (kill(pid, 0) answers
/// "no such process"; "not permitted", another user's live process, keeps
/// it). Other names, files and held folders stay.
std::size_t remove_stale_rank_scratch(const std::filesystem::path& dir);

}  // namespace lamina
