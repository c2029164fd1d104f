// The sweep of rank scratch folders left by ranks that ended without their
// destructor (MPI_Abort): only folders that no live rank holds go.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "lamina/run/rank_scratch.hpp"
#include "temp_dir.hpp"

namespace lamina {
namespace {

namespace fs = std::filesystem;

// The pid of a child that has exited and been reaped: no process has it
// (until the system hands it out again, far more pids later).
pid_t dead_pid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  int status = 0;
  ::waitpid(child, &status, 0);
  return child;
}

TEST(RankScratchTest, SweepRemovesOnlyTheFoldersOfProcessesThatAreGone) {
  const fs::path dir = testing::temp_dir("RankScratchTest", "Sweep");
  const std::string dead = std::to_string(dead_pid());
  const std::string alive = std::to_string(::getpid());
  // A dead rank's folder with its history copy in it, and a second rank's.
  fs::create_directories(dir / ("lamina-" + dead + "-rank1"));
  std::ofstream(dir / ("lamina-" + dead + "-rank1") / "history.csv") << "t\n0\n";
  fs::create_directories(dir / ("lamina-" + dead + "-rank12"));
  // What must stay: a live process's folder (this one's), names that only
  // look alike, and a plain file of the scratch name.
  fs::create_directories(dir / ("lamina-" + alive + "-rank1"));
  fs::create_directories(dir / ("lamina-" + dead + "-rankx"));
  fs::create_directories(dir / ("lamina-" + dead + "x-rank1"));
  fs::create_directories(dir / ("lamina--rank1"));
  fs::create_directories(dir / ("lamina_" + dead + "_rank1"));
  std::ofstream(dir / ("lamina-" + dead + "-rank2")) << "not a folder\n";

  EXPECT_EQ(remove_stale_rank_scratch(dir), 2u);
  EXPECT_FALSE(fs::exists(dir / ("lamina-" + dead + "-rank1")));
  EXPECT_FALSE(fs::exists(dir / ("lamina-" + dead + "-rank12")));
  EXPECT_TRUE(fs::is_directory(dir / ("lamina-" + alive + "-rank1")));
  EXPECT_TRUE(fs::is_directory(dir / ("lamina-" + dead + "-rankx")));
  EXPECT_TRUE(fs::is_directory(dir / ("lamina-" + dead + "x-rank1")));
  EXPECT_TRUE(fs::is_directory(dir / "lamina--rank1"));
  EXPECT_TRUE(fs::is_directory(dir / ("lamina_" + dead + "_rank1")));
  EXPECT_TRUE(fs::is_regular_file(dir / ("lamina-" + dead + "-rank2")));
  // Nothing left to sweep the second time.
  EXPECT_EQ(remove_stale_rank_scratch(dir), 0u);
}

// A folder's lock file decides where it has one: held, the folder is a
// live rank's whatever its pid names here (a process of another pid
// namespace sharing the folder); free, its owner is gone though the pid
// names a live process (the pid handed out again).
TEST(RankScratchTest, TheLockFileDecidesOverThePid) {
  const fs::path dir = testing::temp_dir("RankScratchTest", "Lock");
  const std::string dead = std::to_string(dead_pid());
  const std::string alive = std::to_string(::getpid());
  const fs::path held = dir / ("lamina-" + dead + "-rank1");
  const fs::path free = dir / ("lamina-" + alive + "-rank3");
  fs::create_directories(held);
  fs::create_directories(free);
  std::ofstream(free / rank_scratch_lock) << "";
  const int fd = ::open((held / rank_scratch_lock).c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0600);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);

  EXPECT_EQ(remove_stale_rank_scratch(dir), 1u);
  EXPECT_TRUE(fs::is_directory(held));
  EXPECT_FALSE(fs::exists(free));
  // Once its holder lets go, the dead pid's folder goes too.
  ::close(fd);
  EXPECT_EQ(remove_stale_rank_scratch(dir), 1u);
  EXPECT_FALSE(fs::exists(held));
}

TEST(RankScratchTest, SweepOfAFolderThatDoesNotExistRemovesNothing) {
  EXPECT_EQ(remove_stale_rank_scratch(testing::temp_dir("RankScratchTest", "Absent") / "absent"),
            0u);
}

}  // namespace
}  // namespace lamina
