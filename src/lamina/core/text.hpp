#pragma once
/// Text helpers shared by every reader of text (the case file and its --set
/// overrides, units, the lay-up notation, CSV): one definition of each.
#include <string_view>

namespace lamina {

/// True for the blanks that trim() removes: space, tab, carriage return, line feed.
constexpr bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

/// `s` without its leading and trailing blanks.
constexpr std::string_view trim(std::string_view s) {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

}  // namespace lamina
