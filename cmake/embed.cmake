# Write the file INPUT into the C++ header OUTPUT as
#   inline constexpr std::string_view NAME = R"...";
# so that the report's CSS and JavaScript and the ParaView script travel
# inside the lamina binary (no files to install, none to find at run time).
file(READ "${INPUT}" content)
set(delimiter "lamina_resource")
string(FIND "${content}" ")${delimiter}\"" clash)
if(NOT clash EQUAL -1)
  message(FATAL_ERROR "${INPUT} holds the raw-string delimiter )${delimiter}\"")
endif()
set(text "#pragma once\n// Generated from ${INPUT} by cmake/embed.cmake; edit that file instead.\n")
string(APPEND text "#include <string_view>\n\nnamespace lamina::resources {\n\n")
string(APPEND text "inline constexpr std::string_view ${NAME} = R\"${delimiter}(${content})${delimiter}\";\n")
string(APPEND text "\n}  // namespace lamina::resources\n")
# Rewrite only on a change, so that the sources including it are not rebuilt.
if(EXISTS "${OUTPUT}")
  file(READ "${OUTPUT}" old)
  if(old STREQUAL text)
    return()
  endif()
endif()
file(WRITE "${OUTPUT}" "${text}")
