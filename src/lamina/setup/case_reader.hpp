#pragma once
/// Reads a case file (docs/case-format.md) into the resolved Case: units
/// converted to SI, every default filled in, materials resolved.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "lamina/setup/case.hpp"

namespace lamina {

/// Reads and validates `file`. `overrides` are `--set` strings "dotted.key=value"
/// applied to the TOML table before validation; the value is read as TOML when
/// it parses (2e-6, "2 us", true, [1, 2]) and as a bare string otherwise
/// (full, 2 us). Every problem, an unreadable file included, is an InputError
/// whose message starts with the file name and names the dotted key.
///
/// The result's `materials` holds every [materials] entry and, in addition,
/// the library materials that the projectile and target use, so that the
/// case is complete on its own (setup/case_writer writes them all back).
Case read_case(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});

/// As read_case for TOML text; `source_name` stands for the file in messages
/// and in Case::source, and its stem is the default run.name.
Case parse_case(std::string_view toml_text, const std::string& source_name,
                const std::vector<std::string>& overrides = {});

}  // namespace lamina
