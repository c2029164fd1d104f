# Google Benchmark micro-benchmarks of the hot loops (docs/performance.md).
# `lamina bench` (src/lamina/app/bench.cpp) times whole cases.
# lamina_host_check (host_check.cpp): whether the threads will have cores of
# their own; needs nothing but OpenMP.
add_executable(lamina_host_check host_check.cpp)
target_link_libraries(lamina_host_check PRIVATE OpenMP::OpenMP_CXX)
set_target_properties(lamina_host_check PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "Google Benchmark not found: bench/ micro-benchmarks not built")
  return()
endif()
add_executable(lamina_micro_bench micro_bench.cpp)
target_link_libraries(lamina_micro_bench PRIVATE lamina_core benchmark::benchmark)
set_target_properties(lamina_micro_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
