#include "lamina/io/csv_writer.hpp"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lamina/core/error.hpp"
#include "lamina/io/atomic_file.hpp"
#include "lamina/io/csv_reader.hpp"

namespace lamina {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> history_columns{"time_s", "dt_s", "kinetic_energy_J"};

class CsvWriterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("lamina-csv-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    path_ = dir_ / "history.csv";
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  fs::path dir_;
  fs::path path_;
};

TEST_F(CsvWriterTest, WritesUnitsHeaderAndFullPrecisionRows) {
  CsvWriter csv(path_, history_columns);
  EXPECT_FALSE(fs::exists(path_)) << "nothing is written before flush";
  csv.add_row({0.0, 1e-9, 0.1});
  csv.add_row({1.0 / 3.0, 2.5e-9, 12345.0});
  csv.flush();
  EXPECT_EQ(read_file(path_),
            "# lamina history; units: SI\n"
            "time_s,dt_s,kinetic_energy_J\n"
            "0,1.0000000000000001e-09,0.10000000000000001\n"
            "0.33333333333333331,2.5000000000000001e-09,12345\n");
}

TEST_F(CsvWriterTest, ResumeReadsRowsBackExactlyAndAppends) {
  const double third = 1.0 / 3.0;
  {
    CsvWriter csv(path_, history_columns);
    csv.add_row({0.0, 1e-9, 0.1});
    csv.add_row({third, std::numeric_limits<double>::denorm_min(), -7.25e300});
    csv.flush();
  }
  CsvWriter csv = CsvWriter::resume(path_, history_columns);
  ASSERT_EQ(csv.rows(), 2u);
  EXPECT_EQ(csv.value(0, 1), 1e-9);
  EXPECT_EQ(csv.value(0, 2), 0.1);
  EXPECT_EQ(csv.value(1, 0), third);
  EXPECT_EQ(csv.value(1, 1), std::numeric_limits<double>::denorm_min());
  EXPECT_EQ(csv.value(1, 2), -7.25e300);

  const std::string before = read_file(path_);
  csv.add_row({1.0, 1e-9, 2.0});
  csv.flush();
  EXPECT_EQ(read_file(path_), before + "1,1.0000000000000001e-09,2\n")
      << "resuming keeps the header once and the old rows as they were";
}

TEST_F(CsvWriterTest, NonFiniteValuesRoundTrip) {
  const double inf = std::numeric_limits<double>::infinity();
  {
    CsvWriter csv(path_, history_columns);
    csv.add_row({std::nan(""), inf, -inf});
    csv.flush();
  }
  const CsvWriter csv = CsvWriter::resume(path_, history_columns);
  ASSERT_EQ(csv.rows(), 1u);
  EXPECT_TRUE(std::isnan(csv.value(0, 0)));
  EXPECT_EQ(csv.value(0, 1), inf);
  EXPECT_EQ(csv.value(0, 2), -inf);
}

TEST_F(CsvWriterTest, DropAfterForgetsTheTail) {
  CsvWriter csv(path_, {"time_s", "energy_J"}, "restart test");
  for (int k = 0; k < 5; ++k) csv.add_row({0.5 * k, 10.0 * k});
  csv.drop_after(1.0);
  EXPECT_EQ(csv.rows(), 3u);
  csv.add_row({1.25, 99.0});
  csv.flush();
  EXPECT_EQ(read_file(path_), "# restart test\ntime_s,energy_J\n0,0\n0.5,10\n1,20\n1.25,99\n");
  csv.drop_after(-1.0);
  EXPECT_EQ(csv.rows(), 0u);
  csv.flush();
  EXPECT_EQ(read_file(path_), "# restart test\ntime_s,energy_J\n");
}

TEST_F(CsvWriterTest, RowWidthAndColumnNamesAreChecked) {
  CsvWriter csv(path_, history_columns);
  EXPECT_THROW(csv.add_row({1.0, 2.0}), std::invalid_argument);
  EXPECT_EQ(csv.rows(), 0u);
  EXPECT_THROW(CsvWriter(path_, {}), std::invalid_argument);
  EXPECT_THROW(CsvWriter(path_, {"time_s", "a,b"}), std::invalid_argument);
}

TEST_F(CsvWriterTest, ResumeRejectsOtherColumns) {
  CsvWriter csv(path_, history_columns);
  csv.flush();
  EXPECT_THROW(CsvWriter::resume(path_, {"time_s", "dt_s"}), IoError);
}

TEST_F(CsvWriterTest, ResumeRejectsMalformedRowsNamingFileAndLine) {
  write_file_atomically(path_, "# units: SI\ntime_s,dt_s,kinetic_energy_J\n0,1,2\n0,x,2\n");
  try {
    CsvWriter::resume(path_, history_columns);
    ADD_FAILURE() << "no IoError";
  } catch (const IoError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path_.string()), std::string::npos) << message;
    EXPECT_NE(message.find("line 4"), std::string::npos) << message;
  }
  write_file_atomically(path_, "time_s,dt_s,kinetic_energy_J\n0,1\n");
  EXPECT_THROW(CsvWriter::resume(path_, history_columns), IoError);
  write_file_atomically(path_, "# only a comment\n");
  EXPECT_THROW(CsvWriter::resume(path_, history_columns), IoError);
}

TEST_F(CsvWriterTest, ReadCsvGivesBackWhatTheWriterWrote) {
  {
    CsvWriter csv(path_, history_columns, "first line\nsecond line");
    csv.add_row({0.0, 1e-9, 0.1});
    csv.add_row({1.0 / 3.0, 2e-9, -4.0});
    csv.flush();
  }
  const CsvTable table = read_csv(path_);
  EXPECT_EQ(table.comment, "first line\nsecond line");
  EXPECT_EQ(table.columns, history_columns);
  ASSERT_EQ(table.rows(), 2u);
  EXPECT_EQ(table.value(1, 0), 1.0 / 3.0);
  ASSERT_TRUE(table.find("kinetic_energy_J"));
  EXPECT_EQ(table.column(*table.find("kinetic_energy_J")), (std::vector<double>{0.1, -4.0}));
  EXPECT_FALSE(table.find("time"));
  EXPECT_EQ(read_csv(path_, history_columns).rows(), 2u);
  const std::vector<std::string> other{"time_s"};
  EXPECT_THROW(read_csv(path_, other), IoError);
}

TEST_F(CsvWriterTest, ResumeMissingFileThrowsIoError) {
  EXPECT_THROW(CsvWriter::resume(dir_ / "absent.csv", history_columns), IoError);
}

TEST_F(CsvWriterTest, FlushIntoMissingFolderThrowsIoError) {
  const CsvWriter csv(dir_ / "gone" / "history.csv", history_columns);
  EXPECT_THROW(csv.flush(), IoError);
}

}  // namespace
}  // namespace lamina
