#include "lamina/setup/toml_access.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "lamina/core/error.hpp"
#include "lamina/setup/suggestions.hpp"

namespace lamina::reader {

// ---------------------------------------------------------------------------
// Where a message points: the file, and --set when the key came from there.

std::string Context::origin(std::string_view key) const {
  for (const auto& [k, text] : overrides_) {
    std::string_view set = k;
    bool related = key == set || (key.starts_with(set) && key[set.size()] == '.') ||
                   (set.starts_with(key) && set[key.size()] == '.');
    if (related) return fmt::format(" (from --set {})", text);
  }
  return "";
}

void Context::fail(std::string_view message) const {
  throw InputError(fmt::format("{}: {}", source_, message));
}

void Context::fail_at(std::string_view key, std::string_view message) const {
  throw InputError(fmt::format("{}: {}: {}{}", source_, key, message, origin(key)));
}

std::string describe_value(const toml::node& n) {
  if (auto s = n.as_string()) return fmt::format("a string (\"{}\")", s->get());
  if (auto i = n.as_integer()) return fmt::format("an integer ({})", i->get());
  if (auto f = n.as_floating_point()) return fmt::format("a number ({})", f->get());
  if (auto b = n.as_boolean()) return fmt::format("a boolean ({})", b->get());
  if (auto a = n.as_array())
    return fmt::format("an array of {} value{}", a->size(), a->size() == 1 ? "" : "s");
  if (n.is_table()) return "a table";
  return "a date or time";
}

// ---------------------------------------------------------------------------
// Allowed ranges, written in messages as relations: "0 < cfl <= 1".

std::string Range::relation(std::string_view name, Dimension d) const {
  auto bound = [d](double b) {
    return b == 0.0 || d == Dimension::dimensionless ? fmt::format("{}", b) : format_quantity(b, d);
  };
  const bool has_low = std::isfinite(low), has_high = std::isfinite(high);
  if (has_low && has_high)
    return fmt::format("{} {} {} {} {}", bound(low), low_open ? "<" : "<=", name,
                       high_open ? "<" : "<=", bound(high));
  if (has_low) return fmt::format("{} {} {}", name, low_open ? ">" : ">=", bound(low));
  if (has_high) return fmt::format("{} {} {}", name, high_open ? "<" : "<=", bound(high));
  return std::string(name);
}

// ---------------------------------------------------------------------------
// One table of the case file, read key by key.

std::string Section::key(std::string_view k) const { return fmt::format("{}.{}", path_, k); }

void Section::missing(std::string_view k, std::string_view note) const {
  ctx_.fail(fmt::format("missing required key \"{}\"{}", key(k), note));
}

double Section::quantity(const toml::node& n, const std::string& full_key, std::string_view name,
                         Dimension d, Range r) const {
  double v = 0.0;
  try {
    v = parse_quantity(n, d, fmt::format("{}: {}", ctx_.source(), full_key));
  } catch (const InputError& e) {
    auto origin = ctx_.origin(full_key);
    if (origin.empty()) throw;
    throw InputError(e.what() + origin);
  }
  if (!r.contains(v)) {
    auto shown = n.is_string() ? fmt::format("\"{}\"", n.as_string()->get()) : fmt::format("{}", v);
    ctx_.fail_at(full_key,
                 fmt::format("{} is out of range; expected {}", shown, r.relation(name, d)));
  }
  return v;
}

std::optional<double> Section::number(std::string_view k, Dimension d, Range r) const {
  auto* n = node(k);
  if (!n) return std::nullopt;
  return quantity(*n, key(k), k, d, r);
}

double Section::required_number(std::string_view k, Dimension d, Range r) const {
  if (auto v = number(k, d, r)) return *v;
  missing(k, fmt::format(" ({})", expected_form(d)));
}

std::optional<long> Section::integer(std::string_view k, Range r) const {
  auto* n = node(k);
  if (!n) return std::nullopt;
  double v = 0.0;
  if (auto i = n->as_integer()) {
    v = static_cast<double>(i->get());
  } else if (auto f = n->as_floating_point();
             f && std::isfinite(f->get()) && std::floor(f->get()) == f->get()) {
    // --set run.max_steps=1e6 arrives as a float; a whole one is meant as an integer.
    v = f->get();
  } else {
    ctx_.fail_at(key(k), fmt::format("expected a whole number, got {}", describe_value(*n)));
  }
  if (!r.contains(v) || std::abs(v) > 9.0e18)
    ctx_.fail_at(key(k), fmt::format("{} is out of range; expected {}", v,
                                     r.relation(k, Dimension::dimensionless)));
  return static_cast<long>(v);
}

std::optional<bool> Section::boolean(std::string_view k) const {
  auto* n = node(k);
  if (!n) return std::nullopt;
  if (auto b = n->as_boolean()) return b->get();
  ctx_.fail_at(key(k), fmt::format("expected true or false, got {}", describe_value(*n)));
}

std::optional<std::string> Section::string(std::string_view k, bool may_be_empty) const {
  auto* n = node(k);
  if (!n) return std::nullopt;
  auto s = n->as_string();
  if (!s) ctx_.fail_at(key(k), fmt::format("expected a string, got {}", describe_value(*n)));
  if (s->get().empty() && !may_be_empty) ctx_.fail_at(key(k), "expected a non-empty string");
  return s->get();
}

std::string Section::required_string(std::string_view k, std::string_view note) const {
  if (auto s = string(k)) return *s;
  missing(k, note);
}

std::optional<std::size_t> Section::choice(std::string_view k,
                                           const std::vector<std::string>& names) const {
  auto s = string(k);
  if (!s) return std::nullopt;
  auto it = std::find(names.begin(), names.end(), *s);
  if (it != names.end()) return static_cast<std::size_t>(it - names.begin());
  std::string hint;
  if (auto near = closest(*s, names)) hint = fmt::format(" (did you mean \"{}\"?)", *near);
  ctx_.fail_at(key(k), fmt::format("\"{}\" is not {}{}", *s,
                                   names.size() == 1 ? "allowed; expected \"" + names[0] + "\""
                                                     : "one of " + quoted_list(names),
                                   hint));
}

}  // namespace lamina::reader
