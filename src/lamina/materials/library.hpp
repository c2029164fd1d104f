#pragma once
/// The built-in material library: the paper's values (Yashiro et al., Table 2)
/// and a few alternatives, each with its source. Case files may override any
/// value (setup/case_reader).
#include <optional>
#include <string>
#include <vector>

#include "lamina/core/case.hpp"

namespace lamina {

/// The library entry of that name, or nothing.
std::optional<MaterialSpec> library_material(const std::string& name);
/// Every library name, sorted.
std::vector<std::string> library_names();
/// The material a case means by `name`: its [materials] entry, else the library's.
/// Throws InputError naming `key` when neither has it.
MaterialSpec resolve_material(const Case& c, const std::string& name, const std::string& key);

}  // namespace lamina
