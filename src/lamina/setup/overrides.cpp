#include "lamina/setup/overrides.hpp"

#include <algorithm>
#include <cctype>
#include <cstddef>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "lamina/core/text.hpp"
#include "lamina/setup/toml_guard.hpp"

namespace lamina::reader {

namespace {

/// A TOML bare key: letters, digits, "_" and "-", at least one.
bool is_bare_key(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
}

}  // namespace

void apply_override(Context& ctx, toml::table& root, const std::string& text) {
  auto eq = text.find('=');
  auto key = trim(std::string_view(text).substr(0, eq));
  if (eq == std::string::npos || key.empty())
    ctx.fail(
        fmt::format("--set \"{}\": expected key=value, such as --set run.end_time=\"2 us\"", text));
  auto value_text = trim(std::string_view(text).substr(eq + 1));

  std::vector<std::string_view> parts;
  for (std::string_view rest = key;;) {
    auto dot = rest.find('.');
    parts.push_back(rest.substr(0, dot));
    if (dot == std::string_view::npos) break;
    rest.remove_prefix(dot + 1);
  }
  for (auto p : parts)
    if (!is_bare_key(p))
      ctx.fail(
          fmt::format("--set \"{}\": \"{}\" is not a dotted key such as run.end_time", text, key));

  if (parts.size() > max_nesting)
    ctx.fail(fmt::format("--set \"{}\": a key of {} parts; lamina reads at most {}",
                         text.substr(0, 200), parts.size(), max_nesting));

  // The value as TOML if it is one (2e-6, "2 us", true, [1, 2]), else a bare string.
  const std::string value_toml = fmt::format("value = {}", value_text);
  check_text_structure(ctx, value_toml, fmt::format("--set {}: ", key));
  toml::table parsed;
  // Text with characters beyond ASCII outside quotes is not TOML (and would
  // reach toml++'s bug, see toml_guard.cpp): a bare string such as 4 µs.
  if (AsciiToml ascii = ascii_toml(value_toml); !ascii.stray) {
    try {
      parsed = toml::parse(ascii.text);
    } catch (const toml::parse_error&) {
      parsed = toml::table{};
    }
  }
  if (parsed.size() != 1 || !parsed.contains("value"))
    parsed = toml::table{{"value", std::string(value_text)}};

  toml::table* table = &root;
  std::string path;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    if (i) path += '.';
    path += parts[i];
    auto* n = table->get(parts[i]);
    if (!n) n = table->insert(parts[i], toml::table{}).first->second.as_table();
    if (!n->is_table())
      ctx.fail(fmt::format("--set \"{}\": \"{}\" is a value, not a table", text, path));
    table = n->as_table();
  }
  parsed["value"].node()->visit([&](auto&& v) { table->insert_or_assign(parts.back(), v); });
  ctx.note_override(std::string(key), text);
}

}  // namespace lamina::reader
