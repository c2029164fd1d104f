// The progress of a run (run/progress.hpp): the plain line scripts read,
// the bar that updates in place on a terminal, a study's member and time
// left, and nothing with --quiet.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>

#include "lamina/run/progress.hpp"

namespace lamina {
namespace {

ProgressState halfway() {
  return {.time = 2e-6, .end_time = 4e-6, .step = 700, .dt = 3e-9, .elapsed = 30.0, .left = 30.0};
}

std::string read_back(std::FILE* f) {
  std::rewind(f);
  std::string text;
  for (int c; (c = std::fgetc(f)) != EOF;) text += static_cast<char>(c);
  return text;
}

TEST(Progress, ThePlainLineIsTheOneScriptsRead) {
  const std::string line = progress_text(halfway(), nullptr, false);
  EXPECT_EQ(line.back(), '\n');
  EXPECT_EQ(line.find('\r'), std::string::npos);
  EXPECT_NE(line.find("t = 2 us / 4 us  step 700  dt 3 ns  elapsed 30 s  left ~30 s"),
            std::string::npos)
      << line;
}

TEST(Progress, OnATerminalTheBarOverwritesItsLine) {
  ProgressState p = halfway();
  p.seconds_per_step = 0.0125;
  const std::string line = progress_text(p, nullptr, true);
  EXPECT_EQ(line.front(), '\r');
  EXPECT_EQ(line.find('\n'), std::string::npos);
  EXPECT_TRUE(line.ends_with("\x1b[K"));
  // Half of the 24 characters filled.
  EXPECT_NE(line.find("[############............]  50%"), std::string::npos) << line;
  EXPECT_NE(line.find("12.5 ms/step"), std::string::npos) << line;
  EXPECT_NE(line.find("left ~30 s"), std::string::npos) << line;
}

TEST(Progress, AStudyNamesItsMemberAndTheWholeTimeLeft) {
  // Two members after this one, each as long as this one will have taken
  // (60 s) when none has run before: 30 + 2 x 60 s.
  StudyProgress study{.label = "validate 2/5, 485 m/s", .members_after = 2};
  std::string line = progress_text(halfway(), &study, false);
  EXPECT_TRUE(line.starts_with("validate 2/5, 485 m/s: t = 2 us")) << line;
  EXPECT_NE(line.find("study left ~2.5 min"), std::string::npos) << line;
  // With a mean of the members run so far: 30 + 2 x 100 s.
  study.seconds_per_member = 100.0;
  line = progress_text(halfway(), &study, true);
  EXPECT_NE(line.find("validate 2/5, 485 m/s"), std::string::npos) << line;
  EXPECT_NE(line.find("study left ~3.8 min"), std::string::npos) << line;
}

TEST(Progress, QuietPrintsNothing) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    ProgressReporter r(true, 0.0, nullptr, true, f);
    EXPECT_FALSE(r.due(100.0));
    r.report(100.0, halfway());
  }
  EXPECT_EQ(read_back(f), "");
  std::fclose(f);
}

TEST(Progress, TheReporterMeasuresTheStepsAndEndsItsLine) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    ProgressReporter r(false, 1.0, nullptr, true, f);
    EXPECT_FALSE(r.due(0.1));  // a terminal updates at most every 0.2 s
    EXPECT_TRUE(r.due(0.2));
    ProgressState p = halfway();
    r.report(0.2, p);
    EXPECT_FALSE(r.due(0.3));
    p.step += 40;
    r.report(0.6, p);  // 40 steps in 0.4 s: 10 ms a step
  }
  const std::string text = read_back(f);
  EXPECT_NE(text.find("10 ms/step"), std::string::npos) << text;
  EXPECT_EQ(text.back(), '\n');  // the destructor ended the in-place line
  std::fclose(f);
}

TEST(Progress, PlainLinesComeAtTheProgressInterval) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  ProgressReporter r(false, 5.0, nullptr, false, f);
  EXPECT_FALSE(r.due(4.9));
  EXPECT_TRUE(r.due(5.0));
  r.report(5.0, halfway());
  EXPECT_FALSE(r.due(9.9));
  EXPECT_TRUE(r.due(10.0));
  r.finish();  // nothing to end: plain lines end themselves
  const std::string text = read_back(f);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1);
  std::fclose(f);
}

}  // namespace
}  // namespace lamina
