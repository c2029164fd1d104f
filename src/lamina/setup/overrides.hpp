#pragma once
/// The --set overrides of the command line: "dotted.key=value" applied to the
/// parsed case before it is checked (read_case in case_reader.hpp). Internal
/// to setup/case_reader.
#include <string>

#include <toml++/toml.h>

#include "lamina/setup/toml_access.hpp"

namespace lamina::reader {

/// Sets the key of `text` ("key=value") in `root`, making the tables above it
/// as needed; the value is read as TOML when it parses and as a bare string
/// otherwise. Notes the key in `ctx`, so that messages about it name --set.
void apply_override(Context& ctx, toml::table& root, const std::string& text);

}  // namespace lamina::reader
