# Google Benchmark micro-benchmarks of the hot loops (docs/performance.md).
# `lamina bench` (src/lamina/run/bench.cpp) times whole cases.
# lamina_host_check (host_check.cpp): whether the threads will have cores of
# their own; needs nothing but OpenMP.
add_executable(lamina_host_check host_check.cpp)
target_link_libraries(lamina_host_check PRIVATE OpenMP::OpenMP_CXX)
set_target_properties(lamina_host_check PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
option(LAMINA_HOST_TESTS "Register the test that times the host (lamina_host_check's rounds)" OFF)
if(LAMINA_TESTS AND LAMINA_HOST_TESTS)
  # Confined to one CPU, two threads get one core's worth between them in
  # every round (a check that counted less work than it ran, or ran it on
  # fewer threads, would say two). It times the machine, not lamina, and
  # fails on a loaded one, so it is not in the default tiers.
  set(one_core "(0\\.[89][0-9]|1\\.[01][0-9]) cores' worth")
  # The first CPU this process may use (a container may not have CPU 0).
  add_test(NAME HostCheck.TwoThreadsConfinedToOneCpuGetOneCoresWorth
           COMMAND sh -c "cpu=$(taskset -pc $$ | sed 's/.*: //; s/[-,].*//'); exec taskset -c \"$cpu\" \"$0\" 2"
                   $<TARGET_FILE:lamina_host_check>)
  # Alone (RUN_SERIAL): a test that ctest -j runs beside it on the same CPU
  # would slow its one-thread round and not its two-thread one.
  set_tests_properties(HostCheck.TwoThreadsConfinedToOneCpuGetOneCoresWorth PROPERTIES LABELS unit
                       RUN_SERIAL TRUE ENVIRONMENT OMP_WAIT_POLICY=passive
                       PASS_REGULAR_EXPRESSION "round 1: [^\n]*${one_core}\nround 2: [^\n]*${one_core}\nround 3: [^\n]*${one_core}")
endif()
if(LAMINA_TESTS)
  # A thread count that is not a number is refused with exit code 2.
  add_test(NAME HostCheck.RefusesAThreadCountThatIsNotANumber
           COMMAND sh -c "out=$(\"$0\" two 2>&1); rc=$?; echo \"$out\"; [ $rc -eq 2 ] && echo \"$out\" | grep -q 'threads must be a whole number from 1 to 4096, not \"two\"'"
                   $<TARGET_FILE:lamina_host_check>)
  set_tests_properties(HostCheck.RefusesAThreadCountThatIsNotANumber PROPERTIES LABELS unit)
endif()

find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "Google Benchmark not found: bench/ micro-benchmarks not built")
  return()
endif()
add_executable(lamina_micro_bench micro_bench.cpp)
target_link_libraries(lamina_micro_bench PRIVATE lamina_core benchmark::benchmark)
set_target_properties(lamina_micro_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
