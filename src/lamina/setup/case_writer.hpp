#pragma once
/// Writes the resolved case back as TOML, beside a run's results, so that the
/// output folder says exactly what produced it (style.md: the resolved case is
/// written back).
#include <string>
#include <string_view>

#include "lamina/setup/case.hpp"

namespace lamina {

/// The case as TOML text: every setting with its default filled in, numbers in
/// SI with the unit in a comment, and every material the case uses (library
/// ones included) written out in full. `header_comment` (e.g. the program
/// version; may span lines) opens the file as comments. parse_case of the text
/// yields the same Case, except for Case::source.
/// Throws InputError when the projectile's or the target's material is unknown.
std::string write_case_toml(const Case& c, std::string_view header_comment);

}  // namespace lamina
