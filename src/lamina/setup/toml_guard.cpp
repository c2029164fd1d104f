#include "lamina/setup/toml_guard.hpp"

#include <algorithm>
#include <cctype>
#include <utility>
#include <vector>

#include <fmt/format.h>

namespace lamina::reader {

// ---------------------------------------------------------------------------
// Structure, before toml++ sees the text (both found by fuzz/).
//
// toml++ limits nested arrays and inline tables (256) but not tables nested by
// dotted keys, and it walks the finished tree recursively (update_region_ends,
// the destructors): a header such as [a.a.a....] with some 100,000 parts
// overflowed the stack. A case file nests 4 levels at most
// (materials.NAME.key, an array in it), so text nested deeper than
// max_nesting (toml_guard.hpp) is refused with its line before it is parsed.
//
// toml++ 3.3 also assumes (TOML_ASSERT_ASSUME, __builtin_assume in a release
// build) that a table header's name starts with a key character or a quote,
// and that no "}" stands where an array expects a value; "[#", "[=", "[1, }]"
// break those assumptions, so such text is refused here.

namespace {

struct StructureProblem {
  std::size_t line;
  std::size_t depth;        ///< nesting depth reached, when that is the problem
  std::string_view syntax;  ///< else the syntax error, for the message
};

/// The first place where `text` nests keys, tables, arrays or inline tables
/// more than max_nesting deep, has a table header that does not start with a
/// name, or closes an array with "}" or an inline table with "]". A small TOML scanner: it tracks
/// strings, comments, headers, keys and value brackets, and stops quietly at anything malformed
/// that toml++ reports safely.
std::optional<StructureProblem> structure_problem(std::string_view text) {
  std::size_t i = 0, line = 1;
  std::size_t table_depth = 0;  // of the table that the last header opened
  struct Open {
    char kind;          // '[' array or '{' inline table
    std::size_t depth;  // of the container itself
  };
  std::vector<Open> open;
  bool expect_key = true;     // at a line start outside values, or after '{' / ',' in one
  bool after_equals = false;  // the next value belongs to the key just read
  std::size_t value_depth = 0;
  const auto bare = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  };
  const auto skip_blank = [&] {
    while (i < text.size() && (text[i] == ' ' || text[i] == '\t')) ++i;
  };
  // A quoted string starting at i (a key or a value); false when unterminated.
  const auto skip_string = [&]() -> bool {
    const char q = text[i];
    const bool multi = text.substr(i).starts_with(q == '"' ? "\"\"\"" : "'''");
    i += multi ? 3 : 1;
    while (i < text.size()) {
      const char c = text[i];
      if (c == '\\' && q == '"') {
        if (i + 1 < text.size() && text[i + 1] == '\n') ++line;  // a line-ending backslash
        i += 2;
        continue;
      }
      if (c == '\n') {
        if (!multi) return false;
        ++line;
      }
      if (c == q && (!multi || text.substr(i).starts_with(q == '"' ? "\"\"\"" : "'''"))) {
        i += multi ? 3 : 1;
        // A closing run may be followed by up to two more quotes that belong to the string.
        while (multi && i < text.size() && text[i] == q) ++i;
        return true;
      }
      ++i;
    }
    return false;
  };
  // A dotted key starting at i: its number of parts, 0 when malformed.
  const auto key_parts = [&]() -> std::size_t {
    std::size_t parts = 0;
    for (;;) {
      skip_blank();
      if (i >= text.size()) return 0;
      if (text[i] == '"' || text[i] == '\'') {
        if (!skip_string()) return 0;
      } else if (bare(text[i])) {
        while (i < text.size() && bare(text[i])) ++i;
      } else {
        return 0;
      }
      ++parts;
      skip_blank();
      if (i < text.size() && text[i] == '.') {
        ++i;
        continue;
      }
      return parts;
    }
  };
  const auto container_depth = [&] { return open.empty() ? table_depth : open.back().depth; };

  while (i < text.size()) {
    const char c = text[i];
    if (c == ' ' || c == '\t' || c == '\r') {
      ++i;
    } else if (c == '\n') {
      ++i;
      ++line;
      if (open.empty()) expect_key = true;
    } else if (c == '#') {
      while (i < text.size() && text[i] != '\n') ++i;
    } else if (expect_key && open.empty() && c == '[') {
      // A table header [a.b] or an array-of-tables header [[a.b]].
      ++i;
      const bool array_of_tables = i < text.size() && text[i] == '[';
      if (array_of_tables) ++i;
      skip_blank();
      if (i < text.size() && !bare(text[i]) && text[i] != '"' && text[i] != '\'' && text[i] != ']')
        return StructureProblem{line, 0,
                                "a table header needs a name after \"[\", such as [run] or "
                                "[materials.ball]"};
      const std::size_t parts = key_parts();
      if (parts == 0) return std::nullopt;
      table_depth = parts + (array_of_tables ? 1 : 0);
      if (table_depth > max_nesting) return StructureProblem{line, table_depth, {}};
      while (i < text.size() && text[i] == ']') ++i;
    } else if (expect_key && (open.empty() || open.back().kind == '{')) {
      if (open.size() && c == '}') {  // an empty inline table
        open.pop_back();
        ++i;
        expect_key = false;
        continue;
      }
      const std::size_t parts = key_parts();
      if (parts == 0) return std::nullopt;
      value_depth = container_depth() + parts;
      if (value_depth > max_nesting) return StructureProblem{line, value_depth, {}};
      skip_blank();
      if (i >= text.size() || text[i] != '=') return std::nullopt;
      ++i;
      expect_key = false;
      after_equals = true;
    } else if (c == '"' || c == '\'') {
      if (!skip_string()) return std::nullopt;
      after_equals = false;
    } else if (c == '[' || c == '{') {
      const std::size_t depth = after_equals ? value_depth : container_depth() + 1;
      if (depth > max_nesting) return StructureProblem{line, depth, {}};
      open.push_back({c, depth});
      ++i;
      after_equals = false;
      expect_key = c == '{';
    } else if (c == ']' || c == '}') {
      if (open.empty()) return std::nullopt;
      if ((c == '}') != (open.back().kind == '{'))
        return StructureProblem{line, 0,
                                c == '}' ? "\"}\" inside an array, which \"]\" closes"
                                         : "\"]\" inside an inline table, which \"}\" closes"};
      open.pop_back();
      ++i;
    } else if (c == ',') {
      ++i;
      expect_key = !open.empty() && open.back().kind == '{';
    } else {
      // No case value is a date or a time, and toml++ 3.3 asserts on some
      // malformed ones (a "T" not followed by a digit; found by fuzzing):
      // refuse 1979-05-27 and 07:32 before toml++ sees them.
      const auto digits = [&](std::size_t at, std::size_t count) {
        if (at + count > text.size()) return false;
        for (std::size_t k = 0; k < count; ++k)
          if (!std::isdigit(static_cast<unsigned char>(text[at + k]))) return false;
        return true;
      };
      const bool starts = i == 0 || !bare(text[i - 1]);
      if (starts && std::isdigit(static_cast<unsigned char>(c)) &&
          ((digits(i, 4) && i + 4 < text.size() && text[i + 4] == '-' && digits(i + 5, 2)) ||
           (digits(i, 2) && i + 2 < text.size() && text[i + 2] == ':')))
        return StructureProblem{line, 0,
                                "a date or time, which no case key takes (write numbers with "
                                "their unit in quotes, such as \"4 us\")"};
      ++i;  // part of a number, boolean or something toml++ will refuse
      after_equals = false;
    }
  }
  return std::nullopt;
}

}  // namespace

// ---------------------------------------------------------------------------
// Characters beyond ASCII, before toml++ sees the text.
//
// toml++ 3.3's test for non-ASCII whitespace reaches __builtin_unreachable
// for most code points from U+00A1 to U+0499 (µ, ±, °, Greek and Cyrillic
// letters) and in two other ranges (found by fuzz/), and it applies that test
// wherever it looks for the end of a value or key, so even text it refuses
// can reach it. TOML 1.0 allows such characters only in strings and
// comments, so the text toml++ parses is made pure ASCII first: in a string
// each one becomes its \u escape (a literal string is rewritten as the basic
// string it stands for), in a comment a '?', and anywhere else it is refused
// with its line and column. Lines stay where they were.

AsciiToml ascii_toml(std::string_view text) {
  AsciiToml out;
  out.text.reserve(text.size());
  std::size_t line = 1, line_start = 0;
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  // The code point of the UTF-8 sequence at i and its length; length 0 when
  // malformed (overlong, a surrogate, beyond U+10FFFF, cut short).
  const auto decode = [&](std::size_t i) -> std::pair<char32_t, std::size_t> {
    const unsigned char lead = byte(i);
    const std::size_t length = lead >= 0xF0 ? 4 : lead >= 0xE0 ? 3 : lead >= 0xC2 ? 2 : 0;
    if (length == 0 || lead > 0xF4 || i + length > text.size()) return {0, 0};
    char32_t cp = lead & (0xFF >> (length + 1));
    for (std::size_t k = 1; k < length; ++k) {
      if ((byte(i + k) & 0xC0) != 0x80) return {0, 0};
      cp = (cp << 6) | (byte(i + k) & 0x3F);
    }
    const bool overlong = (length == 3 && cp < 0x800) || (length == 4 && cp < 0x10000);
    if (overlong || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return {0, 0};
    return {cp, length};
  };
  // `escaping`: it follows a backslash of a basic string.
  const auto stray_at = [&](std::size_t i, bool escaping) {
    std::size_t column = 1;
    for (std::size_t k = line_start; k < i; ++k)
      if ((byte(k) & 0xC0) != 0x80) ++column;
    const auto [cp, length] = decode(i);
    const std::string shown = fmt::format("'{}'", text.substr(i, length));
    out.stray = Stray{
        line, column,
        length == 0
            ? fmt::format("the byte 0x{:02X} is not UTF-8; a case file must be UTF-8 text", byte(i))
        : escaping ? shown + " after a backslash, which makes no escape sequence"
                   : shown +
                         " outside a quoted string; TOML allows characters beyond ASCII "
                         "only in strings and comments (write units in quotes, e.g. "
                         "\"4 µs\")"};
  };
  const auto escape = [](char32_t cp) {
    return cp <= 0xFFFF ? fmt::format("\\u{:04X}", static_cast<unsigned>(cp))
                        : fmt::format("\\U{:08X}", static_cast<unsigned>(cp));
  };

  for (std::size_t i = 0; i < text.size();) {
    const char c = text[i];
    if (c == '#') {
      for (; i < text.size() && text[i] != '\n'; ++i) {
        if (byte(i) < 0x80)
          out.text += text[i];
        else if ((byte(i) & 0xC0) != 0x80)
          out.text += '?';  // one per character; a comment's content means nothing here
      }
    } else if (c == '"' || c == '\'') {
      const std::string_view triple = c == '"' ? "\"\"\"" : "'''";
      const bool multi = text.substr(i).starts_with(triple);
      const std::size_t open = multi ? 3 : 1;
      // The end first, so that a literal string can be rewritten whole.
      std::size_t j = i + open, end = std::string_view::npos;
      while (j < text.size()) {
        if (text[j] == '\\' && c == '"') {
          j += 2;
          continue;
        }
        if (text[j] == '\n' && !multi) break;
        if (text[j] == c && (!multi || text.substr(j).starts_with(triple))) {
          end = j;
          if (multi) {
            // Up to two more quotes before the closing three belong to the string.
            std::size_t run = 0;
            while (j + run < text.size() && text[j + run] == c) ++run;
            end = j + std::min<std::size_t>(run, 5) - 3;
          }
          break;
        }
        ++j;
      }
      const bool terminated = end != std::string_view::npos;
      if (!terminated) end = std::min(j, text.size());  // toml++ reports it
      const std::string_view body = text.substr(i + open, end - (i + open));
      const bool ascii = std::all_of(body.begin(), body.end(),
                                     [](char b) { return static_cast<unsigned char>(b) < 0x80; });
      const bool rewrite = !ascii && c == '\'';
      const std::string quote =
          rewrite ? std::string(open, '"') : std::string(text.substr(i, open));
      out.text += quote;
      bool escaping = false;  // after a backslash of a basic string
      for (std::size_t k = i + open; k < end;) {
        const char b = text[k];
        if (byte(k) < 0x80) {
          if (b == '\n') {
            ++line;
            line_start = k + 1;
          }
          if (rewrite && (b == '\\' || b == '"')) out.text += '\\';
          escaping = c == '"' && b == '\\' && !escaping;
          out.text += b;
          ++k;
          continue;
        }
        const auto [cp, length] = decode(k);
        if (length == 0 || escaping) {
          stray_at(k, escaping);
          return out;
        }
        out.text += escape(cp);
        k += length;
      }
      if (terminated) out.text += quote;
      i = terminated ? end + open : end;
    } else if (c == '\n') {
      out.text += c;
      ++line;
      line_start = ++i;
    } else if (byte(i) >= 0x80) {
      stray_at(i, false);
      return out;
    } else {
      out.text += c;
      ++i;
    }
  }
  return out;
}

/// The case text as toml++ may parse it; refuses what cannot be made ASCII.
std::string checked_ascii(const Context& ctx, std::string_view text) {
  AsciiToml a = ascii_toml(text);
  if (a.stray)
    ctx.fail(fmt::format("TOML syntax error at line {}, column {}: {}", a.stray->line,
                         a.stray->column, a.stray->what));
  return std::move(a.text);
}

void check_text_structure(const Context& ctx, std::string_view text, std::string_view what) {
  const auto problem = structure_problem(text);
  if (!problem) return;
  if (!problem->syntax.empty())
    ctx.fail(
        fmt::format("{}TOML syntax error at line {}: {}", what, problem->line, problem->syntax));
  ctx.fail(
      fmt::format("{}line {}: nested {} levels deep (keys, tables, arrays and inline tables "
                  "together); a case file needs at most 4 and lamina reads at most {}",
                  what, problem->line, problem->depth, max_nesting));
}

}  // namespace lamina::reader
