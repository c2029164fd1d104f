#pragma once
/// Typed access to the case's TOML values for the section and material
/// readers: where a message points (Context), the ranges a number may take
/// (Range), and one table read key by key, units converted (Section).
/// Internal to setup/case_reader.
#include <cstddef>
#include <initializer_list>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <toml++/toml.h>

#include "lamina/setup/case.hpp"
#include "lamina/setup/units.hpp"

namespace lamina::reader {

/// The unbounded end of a Range.
inline constexpr double infinity = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------
// Where a message points: the file, and --set when the key came from there.

/// The file a case is read from and the --set overrides applied to it.
class Context {
 public:
  explicit Context(std::string source) : source_(std::move(source)) {}

  /// The file name, as every message starts.
  const std::string& source() const { return source_; }
  /// Remembers that `key` was set on the command line by `text` ("k=v").
  void note_override(std::string key, std::string text) {
    overrides_.emplace_back(std::move(key), std::move(text));
  }
  /// " (from --set k=v)" when `key`, a table above it or one below it was set
  /// on the command line, so that people look there rather than in the file.
  std::string origin(std::string_view key) const;
  /// Throws the InputError "<source>: <message>".
  [[noreturn]] void fail(std::string_view message) const;
  /// Throws the InputError "<source>: <key>: <message>", with the key's origin.
  [[noreturn]] void fail_at(std::string_view key, std::string_view message) const;

 private:
  std::string source_;
  std::vector<std::pair<std::string, std::string>> overrides_;
};

/// The TOML value as a message shows it: `an integer (3)`, `a string ("abc")`.
std::string describe_value(const toml::node& n);

// ---------------------------------------------------------------------------
// Allowed ranges, written in messages as relations: "0 < cfl <= 1".

/// An interval of allowed values, each end open or closed, infinite when absent.
struct Range {
  double low = -infinity;
  double high = infinity;
  bool low_open = false;
  bool high_open = false;

  /// True when `v` lies in the range.
  bool contains(double v) const {
    return (low_open ? v > low : v >= low) && (high_open ? v < high : v <= high);
  }
  /// The range as a relation on `name`, bounds in units of `d`: "0 < cfl <= 10".
  std::string relation(std::string_view name, Dimension d) const;
};

/// Greater than zero.
inline constexpr Range positive{.low = 0.0, .low_open = true};
/// Zero or more.
inline constexpr Range non_negative{.low = 0.0};
/// From `low` to `high`, both included.
constexpr Range closed(double low, double high) { return {.low = low, .high = high}; }

// ---------------------------------------------------------------------------
// One table of the case file, read key by key.

/// One table of the case file at the dotted `path`; a missing table reads as
/// an empty one. Every reader returns nullopt for an absent key and throws an
/// InputError, naming the key, for a present one of the wrong kind or range.
class Section {
 public:
  Section(const Context& ctx, const toml::table* table, std::string path)
      : ctx_(ctx), table_(table), path_(std::move(path)) {}

  /// The dotted key of `k` in this table: "run.end_time".
  std::string key(std::string_view k) const;
  /// The value of `k`, or null when absent.
  const toml::node* node(std::string_view k) const { return table_ ? table_->get(k) : nullptr; }
  /// True when the table holds `k`.
  bool has(std::string_view k) const { return node(k) != nullptr; }

  /// Throws the InputError for the missing required key `k`; `note` follows its name.
  [[noreturn]] void missing(std::string_view k, std::string_view note) const;

  /// A quantity checked against its range; `full_key` and `name` (the name in
  /// the range's relation) are separate so that array elements read well.
  double quantity(const toml::node& n, const std::string& full_key, std::string_view name,
                  Dimension d, Range r) const;

  /// A quantity of dimension `d` in SI, checked against `r`.
  std::optional<double> number(std::string_view k, Dimension d, Range r) const;
  /// As number, for a key that must be present.
  double required_number(std::string_view k, Dimension d, Range r) const;

  /// A whole number in `r`; a float that is whole counts as one.
  std::optional<long> integer(std::string_view k, Range r) const;

  /// true or false.
  std::optional<bool> boolean(std::string_view k) const;

  /// Names must not be empty; free text such as a description may.
  std::optional<std::string> string(std::string_view k, bool may_be_empty = false) const;
  /// As string, for a key that must be present; `note` follows its name when missing.
  std::string required_string(std::string_view k, std::string_view note) const;

  /// The index of the value among `names`.
  std::optional<std::size_t> choice(std::string_view k,
                                    const std::vector<std::string>& names) const;
  /// An enum whose names are case.hpp's to_string of each value.
  template <class E>
  std::optional<E> enumeration(std::string_view k, std::initializer_list<E> values) const {
    std::vector<std::string> names;
    for (auto v : values) names.push_back(to_string(v));
    if (auto i = choice(k, names)) return *(values.begin() + *i);
    return std::nullopt;
  }

 private:
  const Context& ctx_;
  const toml::table* table_;
  std::string path_;
};

/// Sets `target` to `value` when there is one, else leaves the default.
template <class T>
void assign(T& target, const std::optional<T>& value) {
  if (value) target = *value;
}

}  // namespace lamina::reader
