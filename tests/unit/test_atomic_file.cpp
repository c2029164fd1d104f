#include "lamina/io/atomic_file.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lamina/core/error.hpp"

namespace lamina {
namespace {

namespace fs = std::filesystem;

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("lamina-atomic-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(dir_, ec);
  }

  // The names in the test folder, to see that no temporary file is left.
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename());
    std::sort(names.begin(), names.end());
    return names;
  }

  fs::path dir_;
};

// Runs `f`, expecting an IoError whose message names `path`.
template <class F>
void expect_io_error_naming(F&& f, const fs::path& path) {
  try {
    f();
    ADD_FAILURE() << "no IoError thrown for " << path;
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
}

TEST_F(AtomicFileTest, WritesAndReplacesWholeFile) {
  const fs::path p = dir_ / "out.txt";
  write_file_atomically(p, "first version, rather long");
  EXPECT_EQ(read_file(p), "first version, rather long");
  write_file_atomically(p, "second");
  EXPECT_EQ(read_file(p), "second");
  EXPECT_EQ(entries(), std::vector<std::string>{"out.txt"});
}

TEST_F(AtomicFileTest, StreamsSmallAndLargeBlocks) {
  const fs::path p = dir_ / "stream.bin";
  // Larger than the internal buffer, so both write paths are taken.
  const std::string large(3u << 20, 'x');
  std::string expected;
  {
    AtomicFile file(p);
    EXPECT_EQ(file.path(), p);
    for (int k = 0; k < 100; ++k) {
      const std::string piece = "piece " + std::to_string(k) + "\n";
      file.write(piece);
      expected += piece;
    }
    file.write(large.data(), large.size());
    expected += large;
    file.write("", 0);
    file.write("end");
    expected += "end";
    EXPECT_FALSE(fs::exists(p)) << "the target appears only on commit";
    file.commit();
  }
  EXPECT_EQ(read_file(p), expected);
  EXPECT_EQ(entries(), std::vector<std::string>{"stream.bin"});
}

TEST_F(AtomicFileTest, UncommittedFileLeavesPreviousVersionAndNoTemporary) {
  const fs::path p = dir_ / "frame.vtu";
  write_file_atomically(p, "previous");
  {
    AtomicFile file(p);
    file.write("half of a new version");
    EXPECT_TRUE(fs::exists(file.temporary_path()));
    EXPECT_EQ(file.temporary_path().parent_path(), p.parent_path());
  }
  EXPECT_EQ(read_file(p), "previous");
  EXPECT_EQ(entries(), std::vector<std::string>{"frame.vtu"});
}

TEST_F(AtomicFileTest, UncommittedNewFileLeavesNothing) {
  {
    AtomicFile file(dir_ / "never.txt");
    file.write("abc");
  }
  EXPECT_TRUE(entries().empty());
}

TEST_F(AtomicFileTest, MovedFileCommitsOnce) {
  const fs::path p = dir_ / "moved.txt";
  AtomicFile first(p);
  first.write("moved ");
  AtomicFile second(std::move(first));
  second.write("content");
  second.commit();
  EXPECT_EQ(read_file(p), "moved content");
  EXPECT_THROW(second.commit(), std::logic_error);
  EXPECT_THROW(second.write("more"), std::logic_error);
}

TEST_F(AtomicFileTest, MissingFolderThrowsIoErrorNamingPath) {
  const fs::path p = dir_ / "no-such-folder" / "out.txt";
  expect_io_error_naming([&] { write_file_atomically(p, "x"); }, p);
  expect_io_error_naming([&] { AtomicFile file(p); }, p);
  EXPECT_FALSE(fs::exists(p.parent_path()));
}

TEST_F(AtomicFileTest, FileInPlaceOfFolderThrowsIoError) {
  write_file_atomically(dir_ / "plain", "a file, not a folder");
  const fs::path p = dir_ / "plain" / "out.txt";
  expect_io_error_naming([&] { write_file_atomically(p, "x"); }, p);
}

TEST_F(AtomicFileTest, UnwritableFolderThrowsIoError) {
  // root may write anywhere, so the permission bits prove nothing for it.
  if (::geteuid() == 0) GTEST_SKIP() << "running as root";
  fs::permissions(dir_, fs::perms::owner_read | fs::perms::owner_exec);
  const fs::path p = dir_ / "out.txt";
  expect_io_error_naming([&] { write_file_atomically(p, "x"); }, p);
  expect_io_error_naming([&] { ensure_directory(dir_); }, dir_);
}

TEST_F(AtomicFileTest, EnsureDirectoryCreatesNestedFolders) {
  const fs::path p = dir_ / "a" / "b" / "c";
  ensure_directory(p);
  EXPECT_TRUE(fs::is_directory(p));
  ensure_directory(p);  // again: already there is fine
  write_file_atomically(p / "x.txt", "ok");
  EXPECT_EQ(read_file(p / "x.txt"), "ok");
}

TEST_F(AtomicFileTest, EnsureDirectoryRefusesFileAndNamesIt) {
  const fs::path file = dir_ / "taken";
  write_file_atomically(file, "x");
  expect_io_error_naming([&] { ensure_directory(file); }, file);
  expect_io_error_naming([&] { ensure_directory(file / "below"); }, file / "below");
}

TEST_F(AtomicFileTest, ReadMissingFileThrowsIoErrorNamingIt) {
  const fs::path p = dir_ / "absent.txt";
  expect_io_error_naming([&] { read_file(p); }, p);
}

}  // namespace
}  // namespace lamina
