#pragma once
/// view.py: the ParaView script each run writes beside particles.pvd
/// (docs/outputs.md, "view.py"). It mirrors the modelled part into the whole
/// plate, colours the particles by their most severe damage mode as the PNG
/// maps do and sets the camera to the paper's views.
#include <filesystem>
#include <string>

#include "lamina/setup/case.hpp"

namespace lamina {

/// The script for a run of the resolved case `c` whose folder is `folder`:
/// the template src/lamina/run/resources/view.py with the settings it needs
/// (symmetry planes, spacing, built plate size, the modes' ranks, colours
/// and labels) filled in.
std::string view_script(const Case& c, const std::filesystem::path& folder);

/// Write view_script() as `folder`/view.py, atomically; IoError on failure.
void write_view_script(const Case& c, const std::filesystem::path& folder);

}  // namespace lamina
