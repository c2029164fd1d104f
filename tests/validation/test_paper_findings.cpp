// The paper's findings (docs/physics.md 8, last item) at the coarse resolution, as
// `lamina validate` judges them (docs/validation.md, "How each finding is
// judged"): every finding is reported, on stdout and in validation.json, and
// those that hold at 0.16 mm are asserted to PASS; the others FAIL there, for
// reasons given in docs/validation.md, and are only checked to be reported.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

namespace {

// The findings, by number (validation.json), that hold at 0.16 mm with the
// code of this revision, measured: 1, crater and top-ply fibre breaks at all
// five velocities; 6, largest patches 784 and 976 cells at 600 m/s, onsets
// 0.156 and 0.703 us after contact; 9, median shear shares at onset 0.41
// (fibre tension), 0.33 (fibre compression), 0.03 (matrix), 0.97
// (delamination); 10, the three back-face cracks at 885 m/s along x; 11,
// 35.0 < 41.4 < 45.1 < 49.4 mm2. Failing there: 2 (one front-face patch,
// 3.84 x 4.48 mm, axis 90 degrees), 3 (3 back-face cracks and 24 fibre
// breaks at 344 m/s), 4 (one back-face crack at 600 and 618 m/s), 5 (24 at
// 344 m/s; 2.66 mm2 at 618 m/s), 7 (P 10.24 against N 10.88 mm), 8 (the
// upper patch reaches 5.44 mm in y, as far as the lower one: one cell; it
// held by one cell with Monaghan's artificial-stress term, docs/validation.md).
const std::set<int> holding_at_coarse = {1, 6, 9, 10, 11};

TEST(PaperFindingsTest, CoarseSeriesReportsEveryFindingAndTheOnesThatHold) {
  const auto out =
      std::filesystem::temp_directory_path() / ("lamina_validate_" + std::to_string(::getpid()));
  std::filesystem::remove_all(out);
  const std::string command = std::string(LAMINA_BINARY) +
                              " validate --resolution coarse --quiet --out " + out.string() +
                              " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe)) output += buffer.data();
  const int status = pclose(pipe);
  std::printf("%s", output.c_str());
  std::map<std::string, bool> verdict;  // finding -> PASS, from the printed lines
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
  EXPECT_EQ(lines, 11);
  EXPECT_EQ(verdict.size(), 11u);  // eleven different findings
  bool all = lines == 11;
  for (const auto& [_, pass] : verdict) all = all && pass;
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), all ? 0 : 1);  // exit 0 only if all pass

  // validation.json: the same verdicts, numbered 1 to 11, with the figures.
  std::ifstream in(out / "validation.json");
  ASSERT_TRUE(in) << "no validation.json";
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["resolution"], "coarse");
  EXPECT_EQ(j["all_pass"].get<bool>(), all);
  ASSERT_EQ(j["findings"].size(), 11u);
  for (std::size_t k = 0; k < j["findings"].size(); ++k) {
    const auto& f = j["findings"][k];
    const int number = f["number"].get<int>();
    const std::string name = f["name"].get<std::string>();
    EXPECT_EQ(number, static_cast<int>(k) + 1);
    ASSERT_TRUE(verdict.count(name)) << name;
    EXPECT_EQ(f["pass"].get<bool>(), verdict[name]) << name;
    EXPECT_FALSE(f["measured"].empty()) << name;
    if (holding_at_coarse.count(number)) {
      EXPECT_TRUE(f["pass"].get<bool>()) << number << " " << name << ": " << f["text"];
    }
  }
  EXPECT_TRUE(std::filesystem::exists(out / "validation.txt"));
  EXPECT_TRUE(std::filesystem::exists(out / "sweep.csv"));
  EXPECT_TRUE(std::filesystem::exists(out / "v485" / "summary.json"));
  EXPECT_TRUE(std::filesystem::exists(out / "v600" / "maps" / "front_t4.00us.png"));
  std::filesystem::remove_all(out);
}

}  // namespace
