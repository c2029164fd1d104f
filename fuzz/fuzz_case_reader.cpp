// libFuzzer target: the case-file reader on arbitrary bytes (docs/testing.md).
//
// The input is the text of a case file. Leading lines "#set key=value" (TOML
// comments, so the text stays a case file for `lamina check`) are passed as
// --set overrides too, so that apply_override is fuzzed along with the file.
// An InputError is the expected answer to bad input; any other exception, a
// crash, a hang or a sanitizer report is a bug.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "lamina/core/error.hpp"
#include "lamina/setup/case_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> sets;
  for (std::string_view rest = text; rest.starts_with("#set ");) {
    const auto end = rest.find('\n');
    sets.emplace_back(rest.substr(5, end == std::string_view::npos ? end : end - 5));
    if (end == std::string_view::npos) break;
    rest.remove_prefix(end + 1);
  }
  try {
    lamina::parse_case(text, "fuzz.toml", sets);
  } catch (const lamina::InputError&) {
    // Refused with a message: what bad input should get.
  }
  return 0;
}
