#include <cmath>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "lamina/core/error.hpp"
#include "lamina/setup/units.hpp"

namespace lamina {
namespace {

/// The message of the InputError that `f` throws, or "" when it throws none.
template <class F>
std::string input_error(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

double parse(std::string_view text, Dimension d) { return parse_quantity(text, d, "test.key"); }

TEST(UnitsTest, ConvertsLengths) {
  EXPECT_EQ(parse("1 m", Dimension::length), 1.0);
  EXPECT_DOUBLE_EQ(parse("3 cm", Dimension::length), 0.03);
  EXPECT_DOUBLE_EQ(parse("18 mm", Dimension::length), 0.018);
  EXPECT_DOUBLE_EQ(parse("5 um", Dimension::length), 5e-6);
  EXPECT_DOUBLE_EQ(parse("5 \u00b5m", Dimension::length), 5e-6);
  EXPECT_DOUBLE_EQ(parse("7 nm", Dimension::length), 7e-9);
}

TEST(UnitsTest, ConversionIsExactDecimalShift) {
  // "0.089 mm" must be the double nearest 8.9e-5, as if the user had typed it
  // in metres; 0.089 * 1e-3 in floating point is not.
  EXPECT_EQ(parse("0.089 mm", Dimension::length), 8.9e-5);
  EXPECT_EQ(parse("7.2 mm", Dimension::length), 7.2e-3);  // 7.2 * 1e-3 != 7.2e-3
  EXPECT_EQ(parse("2.1 mm", Dimension::length), 2.1e-3);  // nor 2.1 / 1e3
  EXPECT_EQ(parse("0.089 us", Dimension::time), 8.9e-8);
  EXPECT_EQ(parse("2.65 GPa", Dimension::pressure), 2.65e9);
  EXPECT_EQ(parse("1.5e3 mm", Dimension::length), 1.5);
  EXPECT_EQ(parse("1.5E-3 km", Dimension::length), 1.5);
  EXPECT_EQ(parse("0.5 us", Dimension::time), 5e-7);
}

TEST(UnitsTest, ConvertsTimesIncludingMicroSigns) {
  EXPECT_EQ(parse("2 s", Dimension::time), 2.0);
  EXPECT_DOUBLE_EQ(parse("3 ms", Dimension::time), 3e-3);
  EXPECT_DOUBLE_EQ(parse("4 us", Dimension::time), 4e-6);
  EXPECT_DOUBLE_EQ(parse("4 \u00b5s", Dimension::time), 4e-6);  // micro sign
  EXPECT_DOUBLE_EQ(parse("4 \u03bcs", Dimension::time), 4e-6);  // Greek mu
  EXPECT_DOUBLE_EQ(parse("9 ns", Dimension::time), 9e-9);
}

TEST(UnitsTest, ConvertsCompoundUnits) {
  EXPECT_EQ(parse("600 m/s", Dimension::velocity), 600.0);
  EXPECT_EQ(parse("5.33 km/s", Dimension::velocity), 5330.0);
  EXPECT_EQ(parse("1 mm/us", Dimension::velocity), 1000.0);
  EXPECT_EQ(parse("7810 kg/m3", Dimension::density), 7810.0);
  EXPECT_EQ(parse("7810 kg/m^3", Dimension::density), 7810.0);
  EXPECT_EQ(parse("7810 kg m^-3", Dimension::density), 7810.0);
  EXPECT_EQ(parse("1.2 g/cm3", Dimension::density), 1200.0);
  EXPECT_EQ(parse("1.2 g/cm\u00b3", Dimension::density), 1200.0);
  EXPECT_EQ(parse("10 Pa", Dimension::pressure), 10.0);
  EXPECT_EQ(parse("10 kPa", Dimension::pressure), 1e4);
  EXPECT_EQ(parse("84 MPa", Dimension::pressure), 84e6);
  EXPECT_EQ(parse("2 kJ/kg", Dimension::specific_energy), 2000.0);
  EXPECT_EQ(parse("14.2 mg", Dimension::mass), 14.2e-6);
}

TEST(UnitsTest, AcceptsSpacingSignsAndPlainNumbers) {
  EXPECT_EQ(parse("  18 mm  ", Dimension::length), 0.018);
  EXPECT_EQ(parse("18mm", Dimension::length), 0.018);
  EXPECT_EQ(parse("+3 mm", Dimension::length), 3e-3);
  EXPECT_EQ(parse("-3 mm", Dimension::length), -3e-3);  // ranges are the reader's business
  EXPECT_EQ(parse("0.3", Dimension::dimensionless), 0.3);
}

TEST(UnitsTest, WrongDimensionNamesKeyFoundAndExpected) {
  auto message = input_error(
      [] { parse_quantity("600 mm", Dimension::velocity, "case.toml: projectile.velocity"); });
  EXPECT_EQ(message,
            "case.toml: projectile.velocity: \"600 mm\" is a length; expected a velocity "
            "such as \"600 m/s\" or a number in m/s");
  EXPECT_NE(input_error([] { parse("4 us", Dimension::length); }).find("is a time"),
            std::string::npos);
  EXPECT_NE(input_error([] { parse("0.3 m", Dimension::dimensionless); }).find("a plain number"),
            std::string::npos);
  // A unit of no named dimension is still refused, saying what it is in.
  EXPECT_NE(input_error([] { parse("3 kg/m2", Dimension::density); }).find("is in kg/m2"),
            std::string::npos);
}

TEST(UnitsTest, RefusesUnparsableText) {
  EXPECT_NE(input_error([] { parse("fast", Dimension::velocity); }).find("is not a quantity"),
            std::string::npos);
  EXPECT_NE(
      input_error([] { parse("3 furlong", Dimension::length); }).find("unknown unit \"furlong\""),
      std::string::npos);
  EXPECT_NE(input_error([] { parse("600", Dimension::velocity); }).find("has no unit"),
            std::string::npos);
  for (auto bad : {"", "m", "3 m//s", "3 /s", "3 kg/m/s", "3 m^", "3 m^0", "3 mm^999999999", "1e m",
                   "3 mm mm x"})
    EXPECT_FALSE(input_error([&] { parse(bad, Dimension::velocity); }).empty()) << bad;
  EXPECT_NE(input_error([] { parse("nan m", Dimension::length); }).find("finite"),
            std::string::npos);
  EXPECT_NE(input_error([] { parse("inf m/s", Dimension::velocity); }).find("finite"),
            std::string::npos);
  EXPECT_NE(input_error([] { parse("1e999 m", Dimension::length); }).find("finite"),
            std::string::npos);
}

TEST(UnitsTest, ErrorStartsWithTheKey) {
  auto message = input_error([] { parse_quantity("x", Dimension::time, "f.toml: run.end_time"); });
  EXPECT_EQ(message.rfind("f.toml: run.end_time: ", 0), 0u) << message;
  EXPECT_NE(message.find("\"4 us\""), std::string::npos) << message;
}

TEST(UnitsTest, TomlNodesAreSiNumbersOrStrings) {
  auto table = toml::parse(R"(
    i = 600
    f = 8.9e-5
    s = "0.089 mm"
    b = true
    a = [1, 2]
    n = nan
  )");
  EXPECT_EQ(parse_quantity(*table.get("i"), Dimension::velocity, "k"), 600.0);
  EXPECT_EQ(parse_quantity(*table.get("f"), Dimension::length, "k"), 8.9e-5);
  EXPECT_EQ(parse_quantity(*table.get("s"), Dimension::length, "k"), 8.9e-5);
  EXPECT_NE(input_error([&] {
              parse_quantity(*table.get("b"), Dimension::length, "k");
            }).find("got a boolean"),
            std::string::npos);
  EXPECT_NE(input_error([&] {
              parse_quantity(*table.get("a"), Dimension::length, "k");
            }).find("got an array"),
            std::string::npos);
  EXPECT_NE(
      input_error([&] { parse_quantity(*table.get("n"), Dimension::length, "k"); }).find("finite"),
      std::string::npos);
}

TEST(UnitsTest, FormatsForPeople) {
  EXPECT_EQ(format_quantity(0.018, Dimension::length), "18 mm");
  EXPECT_EQ(format_quantity(8.9e-5, Dimension::length), "89 um");
  EXPECT_EQ(format_quantity(1.5, Dimension::length), "1.5 m");
  EXPECT_EQ(format_quantity(0.0, Dimension::length), "0 m");
  EXPECT_EQ(format_quantity(4e-6, Dimension::time), "4 us");
  EXPECT_EQ(format_quantity(3.2e-9, Dimension::time), "3.2 ns");
  EXPECT_EQ(format_quantity(600.0, Dimension::velocity), "600 m/s");
  EXPECT_EQ(format_quantity(5330.0, Dimension::velocity), "5.33 km/s");
  EXPECT_EQ(format_quantity(2.65e9, Dimension::pressure), "2.65 GPa");
  EXPECT_EQ(format_quantity(84e6, Dimension::pressure), "84 MPa");
  EXPECT_EQ(format_quantity(7810.0, Dimension::density), "7810 kg/m3");
  EXPECT_EQ(format_quantity(0.3, Dimension::dimensionless), "0.3");
}

TEST(UnitsTest, FormattedValuesParseBack) {
  const std::pair<double, Dimension> values[] = {
      {0.018, Dimension::length},    {8.9e-5, Dimension::length},
      {4e-6, Dimension::time},       {-600.0, Dimension::velocity},
      {5330.0, Dimension::velocity}, {2.65e9, Dimension::pressure},
      {1200.0, Dimension::density},  {3.5e4, Dimension::specific_energy},
      {1.38e-5, Dimension::mass},    {12.5, Dimension::energy},
  };
  for (auto [si, d] : values) {
    auto text = format_quantity(si, d);
    EXPECT_NEAR(parse(text, d), si, 1e-6 * std::abs(si)) << text;
  }
}

}  // namespace
}  // namespace lamina
