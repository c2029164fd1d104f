# libFuzzer target of the case-file reader (docs/testing.md). Two ways in:
#   - from the top level: cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++
#     -DLAMINA_FUZZ=ON -DLAMINA_TESTS=OFF -DLAMINA_BENCH=OFF (the top level
#     still needs all its dependencies, OpenMP for clang, libomp, included);
#   - on its own: cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++, which
#     needs only fmt and toml++; scripts/fuzz.sh does this, as CI has no libomp.
# The target compiles the reader's own sources, not lamina_core: they use no
# OpenMP, and the sanitizer and coverage instrumentation then reaches every
# line the reader runs, toml++ and fmt included (both header-only here).
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.25)
  project(lamina_fuzz LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  option(LAMINA_WERROR "Treat warnings as errors" OFF)
  add_compile_options(-Wall -Wextra -Wpedantic)
  if(LAMINA_WERROR)
    add_compile_options(-Werror)
  endif()
  find_package(fmt REQUIRED)
  set(lamina_root ${CMAKE_CURRENT_SOURCE_DIR}/..)
else()
  set(lamina_root ${CMAKE_SOURCE_DIR})
endif()

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "fuzz/ needs clang for libFuzzer: configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

# toml++ as headers, compiled with the instrumentation (the Debian package's
# target would link its prebuilt, uninstrumented shared library instead).
find_path(LAMINA_TOMLPP_INCLUDE toml++/toml.h REQUIRED)

set(reader_sources
    core/case.cpp
    core/tensor.cpp
    damage/chang_chang.cpp
    damage/failure.cpp
    geometry/laminate.cpp
    geometry/layup.cpp
    geometry/projectile_shape.cpp
    setup/case_checks.cpp
    setup/case_reader.cpp
    setup/case_schema.cpp
    setup/case_sections.cpp
    setup/material_reader.cpp
    setup/overrides.cpp
    setup/suggestions.cpp
    setup/toml_access.cpp
    setup/toml_guard.cpp
    setup/units.cpp
    setup/library.cpp
    materials/eos.cpp
    materials/orthotropic.cpp
    solver/material.cpp)
list(TRANSFORM reader_sources PREPEND ${lamina_root}/src/lamina/)

add_executable(fuzz_case_reader ${CMAKE_CURRENT_LIST_DIR}/fuzz_case_reader.cpp ${reader_sources})
target_include_directories(fuzz_case_reader PRIVATE ${lamina_root}/src)
target_include_directories(fuzz_case_reader SYSTEM PRIVATE ${LAMINA_TOMLPP_INCLUDE})
target_compile_definitions(fuzz_case_reader PRIVATE TOML_HEADER_ONLY=1)
target_link_libraries(fuzz_case_reader PRIVATE fmt::fmt-header-only)
# Every sanitizer report stops the run (no recovery), so libFuzzer counts it.
set(fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
    -fno-omit-frame-pointer -g)
target_compile_options(fuzz_case_reader PRIVATE ${fuzz_flags} -O1)
target_link_options(fuzz_case_reader PRIVATE ${fuzz_flags})
# The reader as a unity build in two batches of at most 12 sources (CMake's
# UNITY_BUILD; one a core on CI): with toml++ header-only, each source
# compiled toml++'s implementation again, and the build took most of
# scripts/fuzz.sh's time (the script 38 s against 81 s).
set_target_properties(fuzz_case_reader PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}
                                                  UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 12)
