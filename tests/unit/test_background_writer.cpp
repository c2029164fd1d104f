// The frame writer's thread (io/background_writer.hpp): jobs run one at a
// time and in order, wait() sees their files, and a job's error reaches the
// caller at the next submit or wait instead of being lost.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include "lamina/core/error.hpp"
#include "lamina/io/atomic_file.hpp"
#include "lamina/io/background_writer.hpp"
#include "temp_dir.hpp"

namespace lamina {
namespace {

TEST(BackgroundWriterTest, RunsJobsOneAtATimeInOrder) {
  BackgroundWriter writer;
  std::vector<int> order;  // written by the jobs only: a second job in flight would race
  std::atomic<int> running{0}, most{0};
  for (int k = 0; k < 8; ++k) {
    writer.submit([&, k] {
      most = std::max(most.load(), ++running);
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      order.push_back(k);
      --running;
    });
  }
  writer.wait();
  EXPECT_EQ(most.load(), 1);
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7}));
}

TEST(BackgroundWriterTest, WaitSeesTheFileOnDisk) {
  const auto dir = testing::temp_dir("BackgroundWriterTest", "WaitSeesTheFileOnDisk");
  BackgroundWriter writer;
  const auto path = dir / "frame.txt";
  writer.submit([path] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    write_file_atomically(path, "frame 0\n");
  });
  writer.wait();
  EXPECT_EQ(read_file(path), "frame 0\n");
}

TEST(BackgroundWriterTest, AJobsErrorReachesTheNextSubmitAndWait) {
  BackgroundWriter writer;
  writer.submit([] { throw IoError("disk full"); });
  bool second_ran = false;
  // The first job's error, raised before the second starts (which it then does not).
  EXPECT_THROW(writer.submit([&] { second_ran = true; }), IoError);
  writer.wait();
  EXPECT_FALSE(second_ran);
  writer.submit([] { throw std::runtime_error("second"); });
  EXPECT_THROW(writer.wait(), std::runtime_error);
  EXPECT_NO_THROW(writer.wait());  // collected once
}

}  // namespace
}  // namespace lamina
