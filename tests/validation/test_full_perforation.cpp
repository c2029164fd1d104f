// Perforation that keeps the books (docs/numerics.md, "Debris"): the top of
// the paper's velocity range, 1200 m/s, on the coarse case, run until the
// ball has left the plate (6.1 us), as a user runs it. Before fully failed
// plies were made compression only this run stopped as unstable at 2-3 us.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

namespace {

TEST(FullPerforationTest, CoarseCaseAt1200CompletesWithTheEnergyBalanceWithinTwoPercent) {
  const auto out =
      std::filesystem::temp_directory_path() / ("lamina_perforation_" + std::to_string(::getpid()));
  std::filesystem::remove_all(out);
  const std::string command = std::string(LAMINA_BINARY) + " run " + LAMINA_SOURCE_DIR +
                              "/cases/paper-coarse-600.toml --quiet --set projectile.velocity=1200"
                              " --set 'run.end_time=\"6.1 us\"' --set output.vtk=false"
                              " --set output.maps=false --out " +
                              out.string();
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  std::ifstream in(out / "summary.json");
  ASSERT_TRUE(in) << "no summary.json";
  const auto summary = nlohmann::json::parse(in);
  EXPECT_EQ(summary["status"], "completed");
  EXPECT_LT(summary["energy_balance_error"].get<double>(), 0.02);
  const auto& projectile = summary["projectile"];
  EXPECT_TRUE(projectile["perforated"].get<bool>());
  // Out of the plate, on its way: a residual speed well below the impact
  // speed and well above zero.
  const double residual = projectile["residual_velocity"].get<double>();
  EXPECT_GT(residual, 300.0);
  EXPECT_LT(residual, 1200.0);
  std::filesystem::remove_all(out);
}

}  // namespace
