#pragma once
/// The case file's schema (docs/case-format.md): which sections and keys it
/// may hold, and the check that refuses an unknown one, with a suggestion,
/// before any value is read. Internal to setup/case_reader.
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

/// The keys of a material that only model = "isotropic" takes.
extern const std::vector<std::string_view> isotropic_keys;
/// The keys of a material that only model = "orthotropic" takes.
extern const std::vector<std::string_view> orthotropic_keys;
/// The keys that only eos = "linear" takes.
extern const std::vector<std::string_view> linear_eos_keys;
/// The keys that only eos = "mie_gruneisen" takes.
extern const std::vector<std::string_view> mie_gruneisen_keys;

/// Refuses unknown sections and keys, and missing required sections, of the
/// parsed case; the message suggests the name meant where one is near.
void check_structure(const Context& ctx, const toml::table& root);

}  // namespace lamina::reader
