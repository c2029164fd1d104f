#pragma once
/// The case file's schema (docs/case-format.md): which sections and keys it
/// may hold, and the check that refuses an unknown one, with a suggestion,
/// before any value is read. Internal to setup/case_reader.
#include <cstddef>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "lamina/setup/toml_access.hpp"

namespace lamina::reader {

/// A section of the case file and the keys it may hold.
struct SectionSchema {
  std::string_view name;
  bool required;
  std::vector<std::string_view> keys;
  std::vector<std::string_view> required_keys;  ///< named when the section is missing
};

/// Every section of the case file.
const std::vector<SectionSchema>& schema();

/// The keys of a material that only the strength model of StrengthSpec
/// alternative `index` takes: its parameter struct's `keys`, then with an
/// EOS `eos` and every EOS's keys, with material axes `damage` and the keys
/// of the criteria's strengths and of Table 4 (each list from the struct it
/// fills, so that a new model's keys need no entry here).
const std::vector<std::string_view>& strength_model_keys(std::size_t index);
/// The keys that other strength models take and model `index` does not.
std::vector<std::string_view> foreign_strength_keys(std::size_t index);
/// The keys that only the EOS of EosSpec alternative `index` takes.
const std::vector<std::string_view>& eos_keys(std::size_t index);

/// Refuses unknown sections and keys, and missing required sections, of the
/// parsed case; the message suggests the name meant where one is near.
void check_structure(const Context& ctx, const toml::table& root);

}  // namespace lamina::reader
