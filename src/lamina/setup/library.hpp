#pragma once
/// The built-in material library: the paper's materials (Yashiro et al.,
/// Tables 1-4, each table's numbers taken from the one parameter struct that
/// holds them) and a few alternatives, each with its source. Case files may
/// override any value (setup/case_reader). (In setup/ because an entry is a
/// whole MaterialSpec, solver/material.hpp.)
#include <optional>
#include <string>
#include <vector>

#include "lamina/setup/case.hpp"

namespace lamina {

/// The library entry of that name, or nothing.
std::optional<MaterialSpec> library_material(const std::string& name);
/// Every library name, sorted.
std::vector<std::string> library_names();
/// The material a case means by `name`: its [materials] entry, else the library's.
/// Throws InputError naming `key` when neither has it.
MaterialSpec resolve_material(const Case& c, const std::string& name, const std::string& key);

}  // namespace lamina
