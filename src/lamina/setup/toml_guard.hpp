#pragma once
/// The guard in front of toml++: the case text (and each --set value) is
/// checked for nesting and for syntax that toml++ 3.3 mishandles, and made
/// pure ASCII, before toml++ parses it (toml_guard.cpp says why, with the
/// inputs fuzz/ found). Internal to setup/case_reader.
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "lamina/setup/toml_access.hpp"

namespace lamina::reader {

/// The deepest nesting of keys, tables, arrays and inline tables read; a
/// case file needs 4.
inline constexpr std::size_t max_nesting = 64;

/// A character beyond ASCII that cannot be kept, and where it stands.
struct Stray {
  std::size_t line, column;
  std::string what;  ///< the character as written and why it cannot stay
};

/// The text made pure ASCII, or where that failed.
struct AsciiToml {
  std::string text;            ///< what toml++ parses
  std::optional<Stray> stray;  ///< set when the text cannot be made ASCII
};

/// `text` with each character beyond ASCII escaped in a string, replaced by
/// '?' in a comment and refused anywhere else; lines stay where they were.
AsciiToml ascii_toml(std::string_view text);

/// The case text as toml++ may parse it; refuses what cannot be made ASCII.
std::string checked_ascii(const Context& ctx, std::string_view text);

/// Refuses text nested deeper than max_nesting or holding syntax that toml++
/// 3.3 assumes away; `what` starts the message ("" or "--set key: ").
void check_text_structure(const Context& ctx, std::string_view text, std::string_view what);

}  // namespace lamina::reader
