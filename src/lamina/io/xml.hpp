#pragma once
/// XML text: the five predefined entities escaped and read back, for the
/// attribute values of the VTK files (io/vtk_writer.hpp, io/pvd.hpp).
#include <string>
#include <string_view>

namespace lamina {

/// `text` with & < > " ' written as their entities.
std::string xml_escape(std::string_view text);

/// `text` with those five entities read back; anything else left as it is.
std::string xml_unescape(std::string_view text);

}  // namespace lamina
