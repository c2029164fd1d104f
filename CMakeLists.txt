cmake_minimum_required(VERSION 3.25)
project(lamina VERSION 0.1.0 LANGUAGES C CXX)  # C: FindHDF5 probes with a C compiler

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(LAMINA_WERROR "Treat warnings as errors" OFF)
option(LAMINA_TESTS "Build the test suite" ON)
option(LAMINA_BENCH "Build the Google Benchmark micro-benchmarks (bench/)" ON)
option(LAMINA_NATIVE "Compile for this machine's CPU (-march=native): the pair loops' SIMD lanes as wide as its vectors" ON)
# Another CPU than this one: a -march= name (x86-64-v3 for any AVX2 machine,
# x86-64-v4 for AVX-512, armv8.2-a, ...). It takes the place of -march=native;
# the pair loops are one source whose lanes follow it (sph/simd.hpp).
set(LAMINA_ARCH "" CACHE STRING "Compile for this CPU (-march=LAMINA_ARCH) instead of -march=native")
option(LAMINA_FUZZ "Build the libFuzzer targets (fuzz/; needs clang)" OFF)
# A unity build of the library (CMake's UNITY_BUILD, 8 sources a batch):
# toml++, nlohmann-json, fmt and the library's own headers parsed once a batch.
# scripts/sanitize.sh uses it (its build took 424 CPU seconds for the library
# file by file, 273 in batches); the main build stays file by file. Sources
# with their own compile options (the fp-contract and trapping-math ones
# below) are never batched, so they keep them.
option(LAMINA_UNITY_BUILD "Compile the library's sources in batches (a unity build)" OFF)
set(LAMINA_UNITY_BUILD_BATCH_SIZE 8 CACHE STRING
    "Sources a batch of the unity build (0: every source in one translation unit)")
# MPI (docs/parallel.md): ON where Open MPI's C bindings are found. OFF builds
# the one-process program, with the same command line and outputs.
set(LAMINA_MPI "AUTO" CACHE STRING "Build with MPI: ON, OFF or AUTO (ON where MPI is found)")

add_compile_options(-Wall -Wextra -Wpedantic)
if(LAMINA_WERROR)
  add_compile_options(-Werror)
endif()
if(LAMINA_ARCH)
  add_compile_options(-march=${LAMINA_ARCH})
elseif(LAMINA_NATIVE)
  add_compile_options(-march=native)
endif()
# No code reads errno after a math call: without this, GCC must keep every
# sqrt a scalar call that may set errno, and the pair loops' square roots
# cannot run as SIMD lanes (results are unchanged: IEEE sqrt either way).
add_compile_options(-fno-math-errno)

find_package(OpenMP REQUIRED)
find_package(fmt REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
find_package(HDF5 REQUIRED COMPONENTS C)
if(LAMINA_MPI STREQUAL "AUTO")
  find_package(MPI COMPONENTS C QUIET)
  set(LAMINA_WITH_MPI ${MPI_C_FOUND})
elseif(LAMINA_MPI)
  find_package(MPI REQUIRED COMPONENTS C)
  set(LAMINA_WITH_MPI ON)
else()
  set(LAMINA_WITH_MPI OFF)
endif()
message(STATUS "lamina: MPI ${LAMINA_WITH_MPI}")

# version.hpp, with the tree's `git describe`, rewritten at each build when
# that changes (cmake/version.cmake).
set(LAMINA_VERSION_HEADER ${CMAKE_BINARY_DIR}/generated/lamina/core/version.hpp)
add_custom_target(lamina_version
                  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
                          -DINPUT=${CMAKE_SOURCE_DIR}/src/lamina/core/version.hpp.in
                          -DOUTPUT=${LAMINA_VERSION_HEADER} -DPROJECT_VERSION=${PROJECT_VERSION}
                          -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE} -P ${CMAKE_SOURCE_DIR}/cmake/version.cmake
                  BYPRODUCTS ${LAMINA_VERSION_HEADER}
                  COMMENT "lamina version header"
                  VERBATIM)

file(GLOB_RECURSE LAMINA_SOURCES CONFIGURE_DEPENDS src/lamina/*.cpp)
list(FILTER LAMINA_SOURCES EXCLUDE REGEX ".*/app/main\\.cpp$")

# The report's CSS and JavaScript and the ParaView script (view.py), compiled
# into the library as string constants (cmake/embed.cmake):
# generated/lamina/run/resource_<name>.hpp.
set(LAMINA_RESOURCE_HEADERS)
foreach(resource report.css report.js view.py)
  string(MAKE_C_IDENTIFIER ${resource} resource_id)
  set(input ${CMAKE_SOURCE_DIR}/src/lamina/run/resources/${resource})
  set(output ${CMAKE_BINARY_DIR}/generated/lamina/run/resource_${resource_id}.hpp)
  add_custom_command(OUTPUT ${output}
                     COMMAND ${CMAKE_COMMAND} -DINPUT=${input} -DOUTPUT=${output} -DNAME=${resource_id}
                             -P ${CMAKE_SOURCE_DIR}/cmake/embed.cmake
                     DEPENDS ${input} ${CMAKE_SOURCE_DIR}/cmake/embed.cmake
                     COMMENT "lamina resource ${resource}"
                     VERBATIM)
  list(APPEND LAMINA_RESOURCE_HEADERS ${output})
endforeach()

add_library(lamina_core STATIC ${LAMINA_SOURCES} ${LAMINA_RESOURCE_HEADERS})
# The material update's arithmetic is written out as it is meant, with no
# fused multiply-add contracted by the compiler: which products GCC fuses
# depends on the shape of the code around them, so a restructuring of the
# update loops (the material contracts, docs/architecture.md) changed results
# in the last bits while -ffp-contract=off builds of both were bit-identical.
# Uncontracted, scripts/same_results.py can hold such a change to identical
# results. The pair loops, where FMA pays, keep it.
set_source_files_properties(src/lamina/solver/solver.cpp PROPERTIES COMPILE_OPTIONS
                            "-ffp-contract=off")
# The same for the end of the velocity gradient, L = G M^-1: inlined into the
# pair loops, its contraction followed the loops' code and the target's SIMD
# width (sph/finish_velocity_gradient.cpp).
set_source_files_properties(src/lamina/sph/finish_velocity_gradient.cpp PROPERTIES COMPILE_OPTIONS
                            "-ffp-contract=off")
# The artificial stress's loop over particles (compute_artificial_stress)
# selects its answer among branch-free cases; GCC specialises the scaling's
# division and products per case, and an operation that may trap needs a
# mask to run as SIMD lanes there, which AVX2 lacks: the loop stayed scalar
# with -march=x86-64-v3 (4.5 times as slow as with AVX-512's masks). Nothing
# in lamina enables floating-point traps or reads the exception flags, so
# this file is compiled without them; the results are unchanged (the same
# IEEE operations). Not for every file: in the pair loops it changed the
# native build's code for the worse (the force loop 30 to 39 ms a step on
# the paper case).
set_source_files_properties(src/lamina/sph/operators.cpp PROPERTIES COMPILE_OPTIONS
                            "-fno-trapping-math")
# The pair loops likewise, on targets without AVX-512's masks (AVX2, NEON,
# SSE2) only: there it lets GCC run more of the gradient and force loops as
# lanes (paper case, -march=x86-64-v3 on the Zen 5 of docs/performance.md:
# gradient 25.5 to 20.5 ms a step, forces 52.8 to 44.4 with the line
# above), where with AVX-512 it made the force loop slower. On those targets
# the results move by round-off, as they do between any two targets (the
# loops GCC now runs as lanes do not round exactly as the scalar code did):
# the coarse case's damage counts are the same mode by mode and ply by ply,
# its residual velocity the same to 1e-9. The native AVX-512 build is byte
# for byte the same with or without these lines.
include(CheckCXXSourceCompiles)
set(lamina_target_flags "")
if(LAMINA_ARCH)
  set(lamina_target_flags "-march=${LAMINA_ARCH}")
elseif(LAMINA_NATIVE)
  set(lamina_target_flags "-march=native")
endif()
set(CMAKE_REQUIRED_FLAGS "${lamina_target_flags}")
check_cxx_source_compiles("#ifndef __AVX512F__
#error no AVX-512
#endif
int main() { return 0; }" LAMINA_TARGET_HAS_AVX512)
unset(CMAKE_REQUIRED_FLAGS)
if(NOT LAMINA_TARGET_HAS_AVX512)
  set_source_files_properties(src/lamina/sph/pair_loops.cpp PROPERTIES COMPILE_OPTIONS
                              "-fno-trapping-math")
endif()
if(LAMINA_UNITY_BUILD)
  set_target_properties(lamina_core PROPERTIES UNITY_BUILD ON
                                               UNITY_BUILD_BATCH_SIZE ${LAMINA_UNITY_BUILD_BATCH_SIZE})
endif()
add_dependencies(lamina_core lamina_version)
target_include_directories(lamina_core PUBLIC src ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(lamina_core PUBLIC OpenMP::OpenMP_CXX fmt::fmt tomlplusplus::tomlplusplus
                      nlohmann_json::nlohmann_json PkgConfig::CAIRO HDF5::HDF5)
target_compile_definitions(lamina_core PUBLIC LAMINA_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
if(LAMINA_WITH_MPI)
  # Only parallel/communicator.cpp includes <mpi.h>; the definition tells it.
  target_link_libraries(lamina_core PUBLIC MPI::MPI_C)
  target_compile_definitions(lamina_core PUBLIC LAMINA_HAVE_MPI=1)
endif()

add_executable(lamina src/lamina/app/main.cpp)
target_link_libraries(lamina PRIVATE lamina_core CLI11::CLI11)
set_target_properties(lamina PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# cmake --install build --prefix P: the program, the cases it runs by name
# (lamina bench, lamina validate) and the docs. The program finds the cases at
# ../share/lamina/cases from itself (run/install_paths.cpp), so that path is
# fixed here rather than taken from CMAKE_INSTALL_DATADIR.
include(GNUInstallDirs)
install(TARGETS lamina RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY cases/ DESTINATION share/lamina/cases)
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})

if(LAMINA_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LAMINA_BENCH AND EXISTS ${CMAKE_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
if(LAMINA_FUZZ AND EXISTS ${CMAKE_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()
