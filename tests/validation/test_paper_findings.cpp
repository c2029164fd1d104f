// The paper's findings (physics.md 8, last item) at the coarse resolution, as
// `lamina validate` judges them. docs/validation.md explains every verdict:
// the findings asserted here are those that hold at 0.16 mm; the others FAIL
// there, for reasons given in that file, and are checked to be reported.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

namespace {

TEST(PaperFindingsTest, CoarseSeriesReportsEveryFindingAndTheOnesThatHold) {
  const auto out = std::filesystem::temp_directory_path() / ("lamina_validate_" + std::to_string(::getpid()));
  std::filesystem::remove_all(out);
  const std::string command = std::string(LAMINA_BINARY) + " validate --resolution coarse --quiet --out " +
                              out.string() + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe)) output += buffer.data();
  const int status = pclose(pipe);
  std::printf("%s", output.c_str());
  std::map<std::string, bool> verdict;  // finding -> PASS
  std::size_t start = 0;
  int lines = 0;
  while (start < output.size()) {
    const std::size_t end = output.find('\n', start);
    const std::string line = output.substr(start, end - start);
    start = end == std::string::npos ? output.size() : end + 1;
    if (line.rfind("PASS  ", 0) != 0 && line.rfind("FAIL  ", 0) != 0) continue;
    ++lines;
    verdict[line.substr(6, line.find(':') - 6)] = line[0] == 'P';
  }
  EXPECT_EQ(lines, 8);
  bool all = lines == 8;
  for (const auto& [_, pass] : verdict) all = all && pass;
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), all ? 0 : 1);  // exit 0 only if all pass
  for (const char* finding :
       {"upper (0/90) delamination longer along y than along x at 600 m/s",
        "lower (90/0) delamination longer along x than along y at 600 m/s",
        "delamination at both interfaces at 600 m/s",
        "delamination larger in the P-section (y = 0) than in the N-section (x = 0) at 600 m/s",
        "back-face fibre breaks at 618 m/s and above",
        "delaminated area growing with velocity (344 < 600 < 885 m/s)"}) {
    ASSERT_TRUE(verdict.count(finding)) << finding;
    EXPECT_TRUE(verdict[finding]) << finding;
  }
  EXPECT_TRUE(std::filesystem::exists(out / "validation.txt"));
  EXPECT_TRUE(std::filesystem::exists(out / "sweep.csv"));
  EXPECT_TRUE(std::filesystem::exists(out / "v600" / "maps" / "front_t4.00us.png"));
  std::filesystem::remove_all(out);
}

}  // namespace
