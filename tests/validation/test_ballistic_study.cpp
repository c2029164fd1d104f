// `lamina ballistic` on the coarse paper case (cases/paper-coarse-600.toml)
// as a user runs it: the limit bracketed to the tolerance by members whose
// outcomes were all decided, the Lambert-Jonas fit through the perforating
// members within their spread, a second run that resumes (runs nothing),
// and the study's page. A wide tolerance keeps the study to five members:
// one bisection (400:800 to 400:600) and three curve members (700, 800 and
// 900 m/s). It leaves out the members nearest the limit (500 m/s with the
// tolerance 100: it came to rest only at 41 us, 41 of that study's 93 us
// of simulated time); one bisection tests the bisection as well.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "../unit/shell.hpp"
#include "lamina/analysis/lambert_jonas.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json read(const fs::path& file) {
  std::ifstream in(file);
  EXPECT_TRUE(in) << file;
  return in ? json::parse(in) : json();
}

TEST(BallisticStudy, CoarsePaperCaseBracketsTheLimitFitsTheCurveAndResumes) {
  const fs::path out = fs::path(LAMINA_TEST_OUTPUT) / "ballistic-study";
  fs::remove_all(out);
  const double tolerance = 200.0;
  const std::string command = std::string(LAMINA_BINARY) + " ballistic " + LAMINA_SOURCE_DIR +
                              "/cases/paper-coarse-600.toml --velocities 400:800 --tolerance 200"
                              " --curve-points 3 --quiet --set output.vtk=false"
                              " --set output.maps=false --out " +
                              out.string();
  const auto first = lamina::testing::shell(command);
  ASSERT_EQ(first.code, 0) << first.output;
  const json b = read(out / "ballistic.json");

  // Bracketed to the tolerance, by a member that does not perforate below
  // and one that does above, every member decided and complete.
  const double lo = b["bracket_m_s"][0], hi = b["bracket_m_s"][1];
  EXPECT_GT(hi, lo);
  EXPECT_LE(hi - lo, tolerance);
  EXPECT_DOUBLE_EQ(b["ballistic_limit_m_s"].get<double>(), 0.5 * (lo + hi));
  std::map<double, json> members;
  for (const auto& m : b["members"]) {
    members[m["velocity_m_s"].get<double>()] = m;
    EXPECT_EQ(m["status"], "completed") << m;
    EXPECT_NE(m["outcome"], "undecided") << m;
    // What the member's own summary says.
    const json s = read(out / m["folder"].get<std::string>() / "summary.json");
    EXPECT_EQ(s["projectile"]["outcome"], m["outcome"]);
    EXPECT_EQ(s["stopped_by"], "outcome");
  }
  ASSERT_TRUE(members.count(lo) && members.count(hi));
  EXPECT_FALSE(members[lo]["perforated"].get<bool>());
  EXPECT_TRUE(members[hi]["perforated"].get<bool>());
  // Monotone: nothing perforates below the bracket, everything above it.
  for (const auto& [v, m] : members) {
    if (v <= lo) {
      EXPECT_FALSE(m["perforated"].get<bool>()) << v;
    }
    if (v >= hi) {
      EXPECT_TRUE(m["perforated"].get<bool>()) << v;
    }
  }

  // The fit goes through the perforating members within their spread: each
  // within 5 % of its residual velocity (the outcome pins a residual velocity
  // to 2 %, analysis/outcome.hpp; measured: at most 1.9 %), and the rms a
  // small share of the residual velocities. (A bound in units of the fit's
  // own rms could not fail: with four points no residual exceeds 2 rms.)
  const json& f = b["fit"];
  ASSERT_TRUE(f.contains("a")) << f;
  const double a = f["a"], p = f["p"], v_bl = f["v_bl_m_s"], rms = f["rms_residual_m_s"];
  EXPECT_GE(v_bl, lo);
  EXPECT_LE(v_bl, hi);
  double mean = 0.0;
  int n = 0;
  for (const auto& [v, m] : members) {
    if (!m["perforated"].get<bool>()) continue;
    const double vr = m["residual_velocity_m_s"];
    EXPECT_NEAR(lamina::lambert_jonas(a, p, v_bl, v), vr, 0.05 * vr) << v;
    mean += vr;
    ++n;
  }
  ASSERT_GE(n, 3);
  EXPECT_LT(rms, 0.05 * mean / n);

  for (const char* file : {"ballistic.csv", "residual_velocity.png", "report.html"})
    EXPECT_TRUE(fs::exists(out / file)) << file;
  std::ifstream page(out / "report.html");
  const std::string html{std::istreambuf_iterator<char>(page), {}};
  EXPECT_NE(html.find("ballistic limit"), std::string::npos);
  // The page opens in a browser as a run's does (tests/unit/test_report.cpp):
  // every image decoded, no script error.
  if (lamina::testing::shell("command -v chromium >/dev/null").code == 0) {
    const std::string dom =
        lamina::testing::shell(
            "timeout -k 10 120 chromium --headless=new --no-sandbox --disable-gpu --no-first-run "
            "--user-data-dir=" +
            (out / "chromium-profile").string() + " --dump-dom 'file://" +
            fs::absolute(out / "report.html").string() + "#selftest'")
            .output;
    const std::string open = "<pre id=\"lamina-selftest\" hidden=\"\">";
    const auto begin = dom.find(open);
    ASSERT_NE(begin, std::string::npos) << dom.substr(0, 2000);
    const auto end = dom.find("</pre>", begin);
    const json check = json::parse(dom.substr(begin + open.size(), end - begin - open.size()));
    EXPECT_TRUE(check["errors"].empty()) << check["errors"].dump();
    EXPECT_GE(check["images"].get<int>(), 1);
    EXPECT_EQ(check["decoded"], check["images"]);
  }

  // The same command again resumes: every member is found done, none runs,
  // and the results are the same.
  const auto second = lamina::testing::shell(command.substr(0, command.find(" --quiet")) +
                                             command.substr(command.find(" --quiet") + 8));
  ASSERT_EQ(second.code, 0) << second.output;
  EXPECT_EQ(second.output.find("running"), std::string::npos) << second.output;
  EXPECT_NE(second.output.find("already done"), std::string::npos) << second.output;
  const json again = read(out / "ballistic.json");
  EXPECT_EQ(again["bracket_m_s"], b["bracket_m_s"]);
  EXPECT_EQ(again["fit"], b["fit"]);
}

}  // namespace
