# Writes version.hpp from version.hpp.in with the source tree's current
# `git describe`, at every build rather than once at configure time, so that
# the commit an output names (history.csv, summary.json) is the one it was
# built from. configure_file leaves the file untouched when nothing changed,
# so an unchanged tree recompiles nothing.
# Inputs: SOURCE_DIR, INPUT, OUTPUT, PROJECT_VERSION, CMAKE_BUILD_TYPE.
execute_process(COMMAND git describe --always --dirty --tags
                WORKING_DIRECTORY ${SOURCE_DIR}
                OUTPUT_VARIABLE LAMINA_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT LAMINA_GIT_DESCRIBE)
  set(LAMINA_GIT_DESCRIBE "unknown")
endif()
configure_file(${INPUT} ${OUTPUT} @ONLY)
