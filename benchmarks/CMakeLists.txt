# bench_worst_case (worst_case.cpp): the search over hard inputs for the most instructions a tick of slave_rates or
# dual_task_rates takes (docs/firmware.md, "The worst-case tick"); it needs no Google Benchmark. benchmarks/worst_case
# counts bench_worst_case_count under callgrind (-O3 -march=x86-64-v3, header-only); the test run builds
# bench_worst_case on the shared instances and checks that every class still reaches its path; a sanitized build
# compiles the source -fsyntax-only (clang's warnings).
function(coopkin_worst_case name)
  add_executable(${name} worst_case.cpp)
  target_link_libraries(${name} PRIVATE coopkin::coopkin coopkin_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/examples/firmware)
  target_compile_options(${name} PRIVATE ${ARGN})
endfunction()
if(COOPKIN_SANITIZE)
  add_library(bench_worst_case_syntax OBJECT worst_case.cpp)
  target_link_libraries(bench_worst_case_syntax PRIVATE coopkin::coopkin coopkin_warnings)
  target_include_directories(bench_worst_case_syntax PRIVATE ${PROJECT_SOURCE_DIR}/tests
                                                             ${PROJECT_SOURCE_DIR}/examples/firmware)
  target_compile_definitions(bench_worst_case_syntax PRIVATE COOPKIN_EXTERN_INSTANCES)
  target_compile_options(bench_worst_case_syntax PRIVATE -fsyntax-only)
else()
  coopkin_worst_case(bench_worst_case -O2)
  if(COOPKIN_BENCH_SHARED_INSTANCES AND TARGET coopkin::instances)
    target_link_libraries(bench_worst_case PRIVATE coopkin::instances)
  endif()
  # GCC 12's false warnings in its AVX kernels at -O3 (as bench_coopkin_count's, below).
  coopkin_worst_case(bench_worst_case_count -O3 -march=x86-64-v3 -DCOOPKIN_REQUIRE_CALLGRIND
                     $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized> $<$<CXX_COMPILER_ID:GNU>:-Wno-uninitialized>
                     $<$<CXX_COMPILER_ID:GNU>:-Wno-array-bounds>)
  set_target_properties(bench_worst_case_count PROPERTIES EXCLUDE_FROM_ALL TRUE)
  if(COOPKIN_BUILD_TESTS)
    add_test(NAME bench_worst_case_paths COMMAND bench_worst_case 20)
    set_tests_properties(bench_worst_case_paths PROPERTIES LABELS property)
  endif()
endif()

find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "coopkin: Google Benchmark not found, benchmarks not built")
  return()
endif()
find_package(orocos_kdl QUIET)

# bench_coopkin:        -O2, with KDL side by side (when found)
# bench_coopkin_native: -O3 -march=native with KDL; EIGEN_MAX_ALIGN_BYTES=16 because Debian's KDL is built for
#                       baseline x86-64 and shares Eigen objects with this binary (their layout), and
#                       -fvisibility=hidden: Eigen 3.4 allocates 64-byte aligned on the heap at -march=native even
#                       then (EIGEN_DEFAULT_ALIGN_BYTES is the larger of the ideal and the maximum alignment), and the
#                       binary exported its Eigen::internal::aligned_malloc, which KDL's LMA solver called and freed
#                       with std::free ("double free or corruption" in --check); hidden, KDL keeps its own
# bench_coopkin_native_only: -O3 -march=native, coopkin alone, no alignment define (coopkin's own best case)
function(coopkin_bench name with_kdl)
  add_executable(${name} bench_coopkin.cpp)
  target_link_libraries(${name} PRIVATE coopkin::coopkin coopkin_warnings benchmark::benchmark)
  target_compile_options(${name} PRIVATE ${ARGN})
  if(with_kdl AND orocos_kdl_FOUND)
    target_compile_definitions(${name} PRIVATE COOPKIN_BENCH_WITH_KDL)
    target_include_directories(${name} SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
    target_link_libraries(${name} PRIVATE ${orocos_kdl_LIBRARIES})
  endif()
endfunction()
if(COOPKIN_SANITIZE)
  # A sanitized build only checks that the benchmark source compiles with this compiler's warnings as errors (the
  # full test run's clang build), in the configuration without KDL (bench_coopkin_native_only's, which the default
  # build does not compile); -fsyntax-only: no object file (so it runs again on every build), nothing instrumented
  # (107 CPU s of clang saved against building bench_coopkin here).
  # The shared instances' extern declarations spare the instantiation of the solves they hold (nothing is linked).
  add_library(bench_coopkin_syntax OBJECT bench_coopkin.cpp)
  target_link_libraries(bench_coopkin_syntax PRIVATE coopkin::coopkin coopkin_warnings benchmark::benchmark)
  target_compile_definitions(bench_coopkin_syntax PRIVATE COOPKIN_EXTERN_INSTANCES)
  target_compile_options(bench_coopkin_syntax PRIVATE -fsyntax-only)
  return()
endif()
coopkin_bench(bench_coopkin ON -O2)
# The test runs (scripts/test) link bench_coopkin against the shared instances: its checks against KDL and the smoke
# run measure nothing, and header-only it was the largest file of the gcc build (394 CPU s against about 60).
# Measurements (benchmarks/compare, benchmarks/count) keep it header-only, the solves inlined as a user's build does.
option(COOPKIN_BENCH_SHARED_INSTANCES "bench_coopkin links coopkin::instances (test runs; not for measurements)" OFF)
if(COOPKIN_BENCH_SHARED_INSTANCES AND TARGET coopkin::instances)
  target_link_libraries(bench_coopkin PRIVATE coopkin::instances)
  # Its checks against KDL and the smoke run measure nothing: the test build's optimisation (scripts/test: -O1).
  if(COOPKIN_TEST_OPTIMIZATION)
    target_compile_options(bench_coopkin PRIVATE ${COOPKIN_TEST_OPTIMIZATION})
  endif()
endif()
# GCC 12 reports false -Wmaybe-uninitialized and -Wuninitialized inside its own avx512fintrin.h when Eigen's AVX-512
# kernels are inlined at -march=native (the undefined pass-through vector of _mm512_extractf64x4_pd, GCC PR 105593),
# and a false -Warray-bounds on an unaligned 512-bit load of a 3-vector there:
# silenced for these binaries only.
set(_gcc_only $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized> $<$<CXX_COMPILER_ID:GNU>:-Wno-uninitialized>
              $<$<CXX_COMPILER_ID:GNU>:-Wno-array-bounds>)
coopkin_bench(bench_coopkin_native ON -O3 -march=native -DEIGEN_MAX_ALIGN_BYTES=16 -fvisibility=hidden ${_gcc_only})
coopkin_bench(bench_coopkin_native_only OFF -O3 -march=native ${_gcc_only})
# bench_coopkin_count: -O3 -march=x86-64-v3 (AVX2, which valgrind can run; it cannot run AVX-512), for the
#                      instruction counts of benchmarks/count (callgrind), with KDL
coopkin_bench(bench_coopkin_count ON -O3 -march=x86-64-v3 -DEIGEN_MAX_ALIGN_BYTES=16 -fvisibility=hidden ${_gcc_only})
# The three measurement builds are not part of `all` (together 371 CPU s of gcc, a quarter of the full test run's gcc
# build): benchmarks/compare and benchmarks/count build the ones they run. The default build compiles bench_coopkin
# (the same source, -O2) and runs its checks against KDL.
set_target_properties(bench_coopkin_native bench_coopkin_native_only bench_coopkin_count PROPERTIES
                      EXCLUDE_FROM_ALL TRUE)

if(COOPKIN_BUILD_TESTS AND orocos_kdl_FOUND)
  add_test(NAME bench_check_vs_kdl COMMAND bench_coopkin --check)
  add_test(NAME bench_smoke COMMAND bench_coopkin --benchmark_min_time=0.001 --benchmark_filter=double)
  set_tests_properties(bench_check_vs_kdl bench_smoke PROPERTIES LABELS reference)  # against KDL, same binary
endif()

# The C++ side of benchmarks/python/bench_python.py (the same slave_rates job as the Python module's, same flags).
if(TARGET coopkin_python)
  add_executable(bench_python_cpp python/cpp_loop.cpp)
  target_link_libraries(bench_python_cpp PRIVATE coopkin_instances coopkin_urdf coopkin_warnings)
endif()
