#pragma once
/// The reader of one [materials.NAME] table (docs/physics.md 4.3): a library
/// material as its base or every value given, isotropic or orthotropic.
/// Internal to setup/case_reader.
#include <string>

#include <toml++/toml.h>

#include "lamina/setup/case.hpp"
#include "lamina/setup/toml_access.hpp"

namespace lamina::reader {

/// The material `name` as `table` describes it, SI units, a base's values
/// filled in; an InputError names the key at fault.
MaterialSpec read_material(const Context& ctx, const std::string& name, const toml::table& table);

}  // namespace lamina::reader
