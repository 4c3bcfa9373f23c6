find_package(GTest REQUIRED)
include(GoogleTest)
# Sanitized builds run a smaller sample in the tests whose cost is their sample size (tests/support.hpp, kSanitized;
# docs/testing.md, "Sanitized builds"): the plain builds run the whole sample, and so does a sanitized build with
# COOPKIN_TEST_SANITIZED_SAMPLES=OFF.
option(COOPKIN_TEST_SANITIZED_SAMPLES "Sanitized builds: the smaller samples of docs/testing.md" ON)
if(COOPKIN_SANITIZE AND COOPKIN_TEST_SANITIZED_SAMPLES)
  add_compile_definitions(COOPKIN_SANITIZED=1)
  set(_sanitized_samples ON)
else()
  set(_sanitized_samples OFF)
endif()
# Sanitized builds run the typed tests (tests/support.hpp, Scalars) in double only, except test_no_malloc (float
# solves under Eigen's allocation guard) and test_adversarial (float solves on hostile input with the asserts on):
# every typed test runs in float in the gcc build, and fuzz_solves runs float solves under ASan + UBSan.
# COOPKIN_TEST_SANITIZED_FLOAT=ON runs the float half here too (docs/testing.md, "Sanitized builds").
option(COOPKIN_TEST_SANITIZED_FLOAT "Sanitized builds: the typed tests in float too" OFF)
if(COOPKIN_SANITIZE AND NOT COOPKIN_TEST_SANITIZED_FLOAT)
  set(_double_only ON)
else()
  set(_double_only OFF)
endif()

# The precompiled instances (coopkin::instances, include/coopkin/detail/instances.hpp): a test target compiled with
# the library's usual flags links them, and the headers declare those solves extern there, so they are compiled
# once for the whole suite. Not for targets whose flags change the solves' code: -fno-exceptions, fuzzer
# instrumentation. A build that does not install them compiles them guarded (COOPKIN_GUARDED_INSTANCES, the
# top-level CMakeLists.txt: EIGEN_RUNTIME_NO_MALLOC and -UNDEBUG, passed on to the linking targets): the quick and
# the sanitized builds. COOPKIN_TEST_SHARED_INSTANCES=OFF builds every test header-only.
option(COOPKIN_TEST_SHARED_INSTANCES "Link the test suite against coopkin::instances" ON)
function(coopkin_shared_instances name)
  if(COOPKIN_TEST_SHARED_INSTANCES)
    target_link_libraries(${name} PRIVATE coopkin::instances)
  endif()
endfunction()

# test_no_malloc: Eigen's allocation guard (EIGEN_RUNTIME_NO_MALLOC) compiled into every solve it calls. Built where
# the solves carry it at no extra cost: with the guarded instances (the quick and the sanitized builds), or
# header-only, where it compiles its own. The gcc build, whose instances are the installed ones, leaves it to those
# (a second, guarded instance library cost 169 CPU s of gcc there); its allocation counts run there in
# test_alloc_count (a counting malloc).
if(COOPKIN_INSTANCES_ARE_GUARDED OR NOT COOPKIN_TEST_SHARED_INSTANCES)
  set(_no_malloc_auto ON)
else()
  set(_no_malloc_auto OFF)
endif()
coopkin_auto_option(COOPKIN_TEST_NO_MALLOC ${_no_malloc_auto} _build_no_malloc
  "Build test_no_malloc (AUTO: with the guarded instances or header-only)")
if(_build_no_malloc AND COOPKIN_TEST_SHARED_INSTANCES AND NOT COOPKIN_INSTANCES_ARE_GUARDED)
  message(FATAL_ERROR "COOPKIN_TEST_NO_MALLOC=ON needs the guarded instances (COOPKIN_GUARDED_INSTANCES, not with "
                      "COOPKIN_BUILD_INSTANCES or COOPKIN_BUILD_PYTHON) or COOPKIN_TEST_SHARED_INSTANCES=OFF")
endif()

# COOPKIN_TEST_OPTIMIZATION (e.g. -O1): the optimisation level of the GoogleTest programs (coopkin_test), after the
# build type's flags; empty: the build type's, and to no_exceptions, the Python bindings and bench_coopkin on the
# shared instances (its checks). The libraries they test keep the build type's (the shared instances, coopkin::urdf,
# the examples, the measurement benchmarks), and so do test_property and test_alloc_count.
# scripts/test's gcc build sets -O1 (docs/testing.md, "The instances of the suite": the test files compile in two
# thirds of the time). Not with COOPKIN_SANITIZE, whose flags set -O1 after it.
set(COOPKIN_TEST_OPTIMIZATION "" CACHE STRING
    "Optimisation flag of the GoogleTest programs (-O0..-O3, -Os, -Og; empty: the build type's)")
if(NOT COOPKIN_TEST_OPTIMIZATION MATCHES "^(|-O[0-3sg])$")
  message(FATAL_ERROR "COOPKIN_TEST_OPTIMIZATION is '${COOPKIN_TEST_OPTIMIZATION}': valid are empty (the build "
                      "type's), -O0, -O1, -O2, -O3, -Os, -Og")
endif()
if(COOPKIN_TEST_OPTIMIZATION AND COOPKIN_SANITIZE)
  message(FATAL_ERROR "COOPKIN_TEST_OPTIMIZATION=${COOPKIN_TEST_OPTIMIZATION} has no effect with COOPKIN_SANITIZE "
                      "(the sanitized builds compile at -O1): leave it empty there")
endif()

# The labels of the suite (docs/testing.md, "Labels"): unit (one header or concept, the inner loop: ctest -L unit),
# reference (against KDL, PyKDL or the C++ library from Python), property (randomized, adversarial, fuzzed),
# example (the examples, adapters, firmware and viewer), slow (over 5 s). Every test carries at least one: the
# configure fails on a test without.
set(COOPKIN_TEST_LABELS unit reference property example slow)
# The programs of the unit-labelled tests, and the header check: `cmake --build <dir> --target coopkin_unit_tests`
# then `ctest --test-dir <dir> -L unit` (what scripts/test --quick runs).
add_custom_target(coopkin_unit_tests)
# coopkin_test(<name> <sources>... [LABELS <label>...] [COST <seconds>]): a GoogleTest program, its tests discovered
# with the labels (default unit) and the cost (below: ctest -j starts the costly tests first).
function(coopkin_test name)
  cmake_parse_arguments(T "" "COST" "LABELS" ${ARGN})
  if(NOT T_COST)
    set(T_COST 0)
  endif()
  if(NOT T_LABELS)
    set(T_LABELS unit)
  endif()
  foreach(l ${T_LABELS})
    if(NOT l IN_LIST COOPKIN_TEST_LABELS)
      message(FATAL_ERROR "coopkin_test(${name}): label '${l}' is not one of ${COOPKIN_TEST_LABELS}")
    endif()
  endforeach()
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  set_target_properties(${name} PROPERTIES COOPKIN_TEST_PROGRAM TRUE)  # COOPKIN_SANITIZE_TEST_EXCLUDE
  if("unit" IN_LIST T_LABELS)
    add_dependencies(coopkin_unit_tests ${name})
  endif()
  target_link_libraries(${name} PRIVATE coopkin::coopkin coopkin_warnings GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  if(COOPKIN_TEST_OPTIMIZATION)
    target_compile_options(${name} PRIVATE ${COOPKIN_TEST_OPTIMIZATION})
  endif()
  if(_double_only AND NOT name MATCHES "^test_(no_malloc|adversarial)$")
    target_compile_definitions(${name} PRIVATE COOPKIN_TEST_DOUBLE_ONLY=1)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABELS}" COST ${T_COST})
  coopkin_shared_instances(${name})
  if(NOT COOPKIN_TEST_SHARED_INSTANCES AND (name STREQUAL "test_no_malloc" OR name STREQUAL "test_adversarial"))
    target_compile_options(${name} PRIVATE -UNDEBUG)  # header-only: the asserts on in its own solves
  endif()
endfunction()

coopkin_test(test_kinematics test_kinematics.cpp)
coopkin_test(test_cooperation test_cooperation.cpp)
coopkin_test(test_ik test_ik.cpp)
coopkin_test(test_time_scaling test_time_scaling.cpp COST 10)
coopkin_test(test_redundancy test_redundancy.cpp COST 10)
coopkin_test(test_saturation test_saturation.cpp COST 20)
coopkin_test(test_dual_task test_dual_task.cpp)
coopkin_test(test_closure test_closure.cpp)
coopkin_test(test_solvers test_solvers.cpp)
coopkin_test(test_replay test_replay.cpp)
if(_build_no_malloc)  # Eigen's allocation guard in every solve it calls (the guarded instances)
  coopkin_test(test_no_malloc test_no_malloc.cpp)
endif()

if(NOT COOPKIN_SANITIZE)  # compile-time properties: the unsanitized builds check them
  add_executable(no_exceptions no_exceptions.cpp)
  target_link_libraries(no_exceptions PRIVATE coopkin::coopkin coopkin_warnings)
  target_compile_options(no_exceptions PRIVATE -fno-exceptions -fno-rtti ${COOPKIN_TEST_OPTIMIZATION})
  add_test(NAME no_exceptions COMMAND no_exceptions)

  # Every public header compiles on its own (one translation unit per header).
  file(GLOB_RECURSE _coopkin_headers RELATIVE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/include/coopkin/*.hpp)
  set(_standalone_sources)
  foreach(h ${_coopkin_headers})
    if(h MATCHES "urdf" AND NOT COOPKIN_HAVE_URDF)
      continue()
    endif()
    string(MAKE_C_IDENTIFIER ${h} id)
    set(src ${CMAKE_CURRENT_BINARY_DIR}/standalone/${id}.cpp)
    file(WRITE ${src}.in "#include \"${h}\"\n#include \"${h}\"\n")
    configure_file(${src}.in ${src} COPYONLY)
    list(APPEND _standalone_sources ${src})
  endforeach()
  add_library(header_standalone OBJECT ${_standalone_sources})
  target_link_libraries(header_standalone PRIVATE coopkin::coopkin coopkin_warnings)
  if(COOPKIN_HAVE_URDF)
    target_link_libraries(header_standalone PRIVATE coopkin::urdf)
  endif()
endif()
coopkin_test(test_powercube test_powercube.cpp)
# GCC 12 at -O3 reports a false -Wmaybe-uninitialized on PowerCubeIkResult's branch table when test_powercube
# inlines powercube_ik_all into a loop (header-only builds): every element is value-initialised, then written per
# branch.
target_compile_options(test_powercube PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
if(COOPKIN_HAVE_URDF)
  coopkin_test(test_urdf test_urdf.cpp COST 10)
  target_link_libraries(test_urdf PRIVATE coopkin::urdf)
  target_compile_definitions(test_urdf PRIVATE COOPKIN_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
                                               COOPKIN_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
endif()

# libFuzzer targets (clang only), each run for a bounded time on its seed corpus (tests/fuzz/corpus_*); a crash
# leaves fuzz_<name>_crash-* in the build tree: add it to tests/fuzz/regressions_<name>/ (replayed by
# fuzz_<name>_regressions). They are built by clang builds without a sanitizer or with address,undefined (the
# full test run's clang build), not by a thread build.
set(COOPKIN_FUZZ_SECONDS 10 CACHE STRING "Seconds each fuzz target runs in the test suite")
# A fixed seed makes the suite's run reproducible (a failure in CI replays here); 0 asks libFuzzer for a random one.
set(COOPKIN_FUZZ_SEED 1 CACHE STRING "libFuzzer -seed of the suite's fuzz runs (0: random)")
function(coopkin_fuzz name source corpus max_len)
  add_executable(fuzz_${name} ${source})
  set_target_properties(fuzz_${name} PROPERTIES COOPKIN_FULL_UBSAN TRUE)  # UBSan's whole set (COOPKIN_SANITIZE_EXCLUDE)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -g -O1)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  set(_env ASAN_OPTIONS=detect_leaks=1 LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/fuzz/lsan.supp)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fuzz_${name}_corpus)
  add_test(NAME fuzz_${name}
    COMMAND ${CMAKE_COMMAND} -E env ${_env}
            $<TARGET_FILE:fuzz_${name}> -max_total_time=${COOPKIN_FUZZ_SECONDS} -seed=${COOPKIN_FUZZ_SEED}
            -max_len=${max_len} -timeout=10
            -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/fuzz_${name}_ ${CMAKE_CURRENT_BINARY_DIR}/fuzz_${name}_corpus
            ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/${corpus})
  file(GLOB _regressions ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/regressions_${name}/*)
  if(_regressions)
    add_test(NAME fuzz_${name}_regressions COMMAND ${CMAKE_COMMAND} -E env ${_env} $<TARGET_FILE:fuzz_${name}>
             ${_regressions})
  endif()
endfunction()
option(COOPKIN_BUILD_FUZZERS "Build the libFuzzer targets (clang; not in a thread-sanitized build)" ON)
if(COOPKIN_BUILD_FUZZERS AND CMAKE_CXX_COMPILER_ID MATCHES "Clang" AND NOT COOPKIN_SANITIZE MATCHES "thread")
  if(COOPKIN_HAVE_URDF)
    coopkin_fuzz(urdf fuzz/fuzz_urdf.cpp corpus_urdf 4096)
    target_link_libraries(fuzz_urdf PRIVATE coopkin::urdf coopkin_warnings)
  endif()
  coopkin_fuzz(solves fuzz/fuzz_solves.cpp corpus_solves 2048)
  target_link_libraries(fuzz_solves PRIVATE coopkin::coopkin coopkin_warnings)
  coopkin_fuzz(can fuzz/fuzz_can.cpp corpus_can 32)
  target_link_libraries(fuzz_can PRIVATE coopkin::coopkin coopkin_warnings)
  target_include_directories(fuzz_can PRIVATE ${PROJECT_SOURCE_DIR}/examples/adapters)
endif()
find_package(Threads REQUIRED)
coopkin_test(test_threads test_threads.cpp COST 10)
target_link_libraries(test_threads PRIVATE Threads::Threads)
# Deliberate defects that the sanitizers (and valgrind, below) must report: these tests pass only when it fails.
add_executable(sanitizer_selfcheck sanitizer_selfcheck.cpp)
target_link_libraries(sanitizer_selfcheck PRIVATE coopkin_warnings Threads::Threads)
if(COOPKIN_SANITIZE)
  if(COOPKIN_SANITIZE MATCHES "thread")
    set(_selfchecks race)
  else()
    set(_selfchecks overflow shift misaligned)
  endif()
  foreach(mode ${_selfchecks})
    add_test(NAME sanitizer_selfcheck_${mode} COMMAND sanitizer_selfcheck ${mode})
    set_tests_properties(sanitizer_selfcheck_${mode} PROPERTIES WILL_FAIL TRUE)
  endforeach()
endif()
# Adversarial input: statuses and finite outputs in every build; with the guarded instances (the sanitized build of
# the full run) with the asserts on too (eigen_assert, COOPKIN_ASSERT), which it must not trip either.
coopkin_test(test_adversarial test_adversarial.cpp LABELS property)
# Randomized property suite (10^6 cases by default; COOPKIN_PROPERTY_COUNT / _SEED or --count / --seed override).
if(COOPKIN_HAVE_URDF)
  set(COOPKIN_PROPERTY_COUNT 1000000 CACHE STRING "Cases of the randomized property suite")
  add_executable(test_property test_property.cpp)
  target_link_libraries(test_property PRIVATE coopkin::urdf coopkin_warnings)
  target_compile_definitions(test_property PRIVATE COOPKIN_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  add_test(NAME property COMMAND test_property --count ${COOPKIN_PROPERTY_COUNT})
  set_tests_properties(property PROPERTIES TIMEOUT 2400)
endif()
# The documentation contract of every public function (Frames/Units/Sizes/Pre/Status/Eq labels).
add_executable(doc_contracts doc_contracts.cpp)
target_link_libraries(doc_contracts PRIVATE coopkin_warnings)
target_compile_features(doc_contracts PRIVATE cxx_std_17)
add_test(NAME doc_contracts COMMAND doc_contracts ${PROJECT_SOURCE_DIR}/include/coopkin)
coopkin_test(test_workspace test_workspace.cpp)
coopkin_test(test_pose_error test_pose_error.cpp)
coopkin_test(test_rmrc test_rmrc.cpp)
coopkin_test(test_screw test_screw.cpp)
coopkin_test(test_alignment test_alignment.cpp)
coopkin_test(test_feedback test_feedback.cpp)
coopkin_test(test_adapters test_adapters.cpp LABELS example)
target_include_directories(test_adapters PRIVATE ${PROJECT_SOURCE_DIR}/examples/adapters)
if(COOPKIN_BUILD_EXAMPLES AND COOPKIN_HAVE_URDF)
  # TinyXML comes with urdfdom (Debian's liburdfdom-dev depends on libtinyxml-dev).
  find_path(TINYXML_INCLUDE_DIR tinyxml.h)
  find_library(TINYXML_LIBRARY tinyxml)
  if(TINYXML_INCLUDE_DIR AND TINYXML_LIBRARY)
    coopkin_test(test_bolt_nut test_bolt_nut.cpp LABELS example slow COST 10)
    target_include_directories(test_bolt_nut PRIVATE ${TINYXML_INCLUDE_DIR})
    target_link_libraries(test_bolt_nut PRIVATE ${TINYXML_LIBRARY})
    target_compile_definitions(test_bolt_nut PRIVATE BOLT_NUT_EXE="$<TARGET_FILE:bolt_nut>")
    if(_sanitized_samples)  # 200 sanitized runs of the trials tables take minutes: the plain builds check them
      target_compile_definitions(test_bolt_nut PRIVATE BOLT_NUT_SANITIZED=1)
    endif()
    add_dependencies(test_bolt_nut bolt_nut)
  endif()
endif()
if(COOPKIN_BUILD_EXAMPLES)  # the example's layers, its log and its allocation-free tick
  coopkin_test(test_bolt_nut_layers test_bolt_nut_layers.cpp LABELS example)
  target_include_directories(test_bolt_nut_layers PRIVATE ${PROJECT_SOURCE_DIR}/examples)
  if(COOPKIN_HAVE_URDF)  # example 07's carry: every limit held, the grasp, avoidance against minimum norm
    coopkin_test(test_dual_arm_carry test_dual_arm_carry.cpp LABELS example COST 10)
    target_include_directories(test_dual_arm_carry PRIVATE ${PROJECT_SOURCE_DIR}/examples)
    target_link_libraries(test_dual_arm_carry PRIVATE coopkin::urdf)
    target_compile_definitions(test_dual_arm_carry PRIVATE COOPKIN_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  endif()
endif()
if(NOT COOPKIN_SANITIZE)  # it interposes malloc/new, as the sanitizers' runtimes do
  add_executable(test_alloc_count test_alloc_count.cpp)
  target_link_libraries(test_alloc_count PRIVATE coopkin::coopkin coopkin_warnings)
  add_test(NAME alloc_count COMMAND test_alloc_count)
endif()
if(COOPKIN_FIRMWARE_ELF)
  coopkin_test(test_firmware test_firmware.cpp LABELS example)
  target_include_directories(test_firmware PRIVATE ${PROJECT_SOURCE_DIR}/examples/firmware)
  target_compile_definitions(test_firmware PRIVATE COOPKIN_FIRMWARE_ELF="${COOPKIN_FIRMWARE_ELF}"
    COOPKIN_QEMU_ARM="${COOPKIN_QEMU_ARM}" COOPKIN_ARM_NM="${COOPKIN_ARM_NM}" COOPKIN_ARM_SIZE="${COOPKIN_ARM_SIZE}")
  add_dependencies(test_firmware coopkin_firmware)
endif()

# Valgrind memcheck of the bolt-nut example and of one test binary: any error or definite/indirect leak fails.
find_program(VALGRIND valgrind)
if(VALGRIND AND NOT COOPKIN_SANITIZE)
  set(_memcheck ${VALGRIND} --tool=memcheck --error-exitcode=9 --leak-check=full
                --errors-for-leak-kinds=definite,indirect --track-origins=yes -q)
  if(TARGET bolt_nut)
    add_test(NAME valgrind_bolt_nut COMMAND ${_memcheck} $<TARGET_FILE:bolt_nut> --csv /dev/null)
  endif()
  # Its tests in double (the float half runs the same code at the other scalar) but the spherical-wrist inverse's
  # random matrices (12 of its 33 s under memcheck: numbers, which the gcc run checks; the paths run in the others).
  add_test(NAME valgrind_test_cooperation COMMAND ${_memcheck} $<TARGET_FILE:test_cooperation>
           --gtest_filter=-*/float.*:SphericalWrist.BlockInverseIsTheGeneralInverse)
  set_tests_properties(valgrind_test_cooperation PROPERTIES TIMEOUT 600)
  add_test(NAME valgrind_selfcheck COMMAND ${_memcheck} $<TARGET_FILE:sanitizer_selfcheck> overflow)
  set_tests_properties(valgrind_selfcheck PROPERTIES WILL_FAIL TRUE)
endif()

# ---- Robot corpus against Orocos KDL + kdl_parser ---------------------------------------------
# Test-only dependencies (Debian liborocos-kdl-dev, libkdl-parser-dev). kdl_parser is found by find_path /
# find_library: its CMake config pulls in ROS packages. The sanitized builds do not build it (147 CPU s of clang with
# ASan, the suite's largest file there): it compares numbers, which the optimised build checks; the memory of the
# solves it calls is checked under ASan by their unit tests (docs/testing.md, "Sanitized builds").
if(COOPKIN_SANITIZE)
  set(_reference_default OFF)
else()
  set(_reference_default ON)
endif()
option(COOPKIN_TEST_REFERENCE_KDL "Build test_reference_kdl (default: in the unsanitized builds)" ${_reference_default})
if(COOPKIN_HAVE_URDF AND COOPKIN_TEST_REFERENCE_KDL)
  find_package(orocos_kdl QUIET)
  find_path(KDL_PARSER_INCLUDE_DIR kdl_parser/kdl_parser.hpp)
  find_library(KDL_PARSER_LIBRARY kdl_parser)
  if(orocos_kdl_FOUND AND KDL_PARSER_INCLUDE_DIR AND KDL_PARSER_LIBRARY)
    coopkin_test(test_reference_kdl test_reference_kdl.cpp LABELS reference)
    target_include_directories(test_reference_kdl SYSTEM PRIVATE ${KDL_PARSER_INCLUDE_DIR} ${orocos_kdl_INCLUDE_DIRS})
    target_link_libraries(test_reference_kdl PRIVATE coopkin::urdf ${KDL_PARSER_LIBRARY} ${orocos_kdl_LIBRARIES})
    target_compile_definitions(test_reference_kdl PRIVATE COOPKIN_ROBOTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data/robots"
                                                           COOPKIN_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
    # The (4, 6) SCARA -> UR5e pair at fixed size, double and float (38 CPU s of gcc: not in the default run; the
    # SCARA's pairs run through load_urdf there, docs/testing.md).
    option(COOPKIN_TEST_REFERENCE_SCARA_PAIR "test_reference_kdl: the 4-joint SCARA master's fixed-size pair too" OFF)
    if(COOPKIN_TEST_REFERENCE_SCARA_PAIR)
      target_compile_definitions(test_reference_kdl PRIVATE COOPKIN_REFERENCE_SCARA_PAIR=1)
    endif()
  else()
    message(STATUS "coopkin: orocos_kdl or kdl_parser not found, test_reference_kdl not built")
  endif()
endif()


# The other programs compiled with the library's usual flags take the shared instances too (coopkin_test's do;
# no_exceptions and the fuzzers do not, their flags change the solves' code).
foreach(_t test_property test_alloc_count)
  if(TARGET ${_t})
    coopkin_shared_instances(${_t})
  endif()
endforeach()

# Every ```cpp block of README.md and docs/ compiles as printed; one with a main() also links and runs.
# (Not in sanitized builds: the snippets are compiled uninstrumented there too.)
get_target_property(_eigen_include Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
if(NOT COOPKIN_SANITIZE)
  add_test(NAME doc_snippets
    COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT_DIR=${CMAKE_CURRENT_BINARY_DIR}/doc_snippets
            -DCXX=${CMAKE_CXX_COMPILER} "-DEIGEN_INCLUDE=${_eigen_include}"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/doc_snippets.cmake)
  set_tests_properties(doc_snippets PROPERTIES TIMEOUT 600)
endif()

# The Python module (COOPKIN_BUILD_PYTHON): pytest from Debian (python3-pytest) on tests/python, with the package
# from the build tree and the C++ reference program of the bit-for-bit test; the examples of examples/python run
# headless (matplotlib's Agg backend) and write their plots.
if(TARGET coopkin_python)
  add_executable(python_cpp_reference python/cpp_reference.cpp)
  target_link_libraries(python_cpp_reference PRIVATE coopkin_instances coopkin_urdf coopkin_warnings)
  set(_py_env "PYTHONPATH=${CMAKE_BINARY_DIR}/python" "COOPKIN_PY_REFERENCE=$<TARGET_FILE:python_cpp_reference>"
      "MPLBACKEND=Agg" "PYTHONDONTWRITEBYTECODE=1")
  add_test(NAME python_tests
    COMMAND ${CMAKE_COMMAND} -E env ${_py_env} ${COOPKIN_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
            ${CMAKE_CURRENT_SOURCE_DIR}/python)
  add_test(NAME python_examples
    COMMAND ${CMAKE_COMMAND} -E env ${_py_env} ${COOPKIN_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
            ${PROJECT_SOURCE_DIR}/examples/python/test_examples.py)
  set_tests_properties(python_tests python_examples PROPERTIES TIMEOUT 600)
endif()

# The viewer (COOPKIN_BUILD_VIEWER) in Debian's Chromium, headless (viewer/tests, node --test with playwright-core):
# the fixtures are pages written through coopkin::replay, coopkin-view and bolt_nut --html, with the joint frames
# the library's forward kinematics gives (viewer/fixture). Skipped, saying so, only where no Chromium is installed.
if(TARGET coopkin_viewer AND TARGET coopkin-view AND NOT COOPKIN_SANITIZE)
  add_executable(viewer_fixture viewer/viewer_fixture.cpp)
  target_link_libraries(viewer_fixture PRIVATE coopkin_urdf coopkin_warnings)
  coopkin_shared_instances(viewer_fixture)
  set(_vdir ${CMAKE_CURRENT_BINARY_DIR}/viewer_fixtures)
  set(_robots ${PROJECT_SOURCE_DIR}/tests/data/robots)
  set(_cell_links --master-base left_base_link --master-tip left_flange --slave-base right_link_0
      --slave-tip right_flange)
  add_test(NAME viewer_fixture_dir COMMAND ${CMAKE_COMMAND} -E make_directory ${_vdir})
  add_test(NAME viewer_fixture_cell COMMAND viewer_fixture cell ${_vdir} ${COOPKIN_VIEWER_HTML})
  add_test(NAME viewer_fixture_pose_hostile7
    COMMAND ${CMAKE_COMMAND} -E chdir ${_vdir} $<TARGET_FILE:coopkin-view> ${_robots}/hostile7.urdf --base base
            --tip tool -o pose_hostile7.html)
  add_test(NAME viewer_fixture_pose_hostile7_expected
    COMMAND viewer_fixture pose ${_robots}/hostile7.urdf base tool ${_vdir}/pose_hostile7.json)
  add_test(NAME viewer_fixture_pose_cell
    COMMAND coopkin-view ${_robots}/two_arm_cell.urdf ${_cell_links} -o ${_vdir}/pose_cell.html)
  add_test(NAME viewer_fixture_pose_cell_expected
    COMMAND viewer_fixture pose-cell ${_robots}/two_arm_cell.urdf left_base_link left_flange right_link_0
            right_flange ${_vdir}/pose_cell.json)
  add_test(NAME viewer_fixture_bolt_nut
    COMMAND bolt_nut --html ${_vdir}/bolt_nut.html --replay ${_vdir}/bolt_nut.json)
  add_test(NAME viewer_fixture_carry
    COMMAND 07_dual_arm_carry ${_robots}/ur5e.urdf ${_robots}/iiwa14.urdf --replay
            ${_vdir}/carry.json --html ${_vdir}/carry.html)
  add_test(NAME viewer_fixture_bolt_nut_expected
    COMMAND viewer_fixture replay ${_vdir}/bolt_nut.json ${_vdir}/bolt_nut_expected.json)
  set_tests_properties(viewer_fixture_dir PROPERTIES FIXTURES_SETUP viewer_dir)
  set_tests_properties(viewer_fixture_cell viewer_fixture_pose_hostile7 viewer_fixture_pose_hostile7_expected
    viewer_fixture_pose_cell viewer_fixture_pose_cell_expected viewer_fixture_bolt_nut viewer_fixture_carry
    PROPERTIES FIXTURES_SETUP viewer FIXTURES_REQUIRED viewer_dir)
  set_tests_properties(viewer_fixture_bolt_nut PROPERTIES FIXTURES_SETUP "viewer;viewer_bolt_nut")
  set_tests_properties(viewer_fixture_bolt_nut_expected PROPERTIES FIXTURES_SETUP viewer
    FIXTURES_REQUIRED viewer_bolt_nut)
  # coopkin-view's refusals name the element, the flag or the file.
  add_test(NAME coopkin_view_unknown_tip COMMAND coopkin-view ${_robots}/hostile7.urdf --base base --tip nope)
  add_test(NAME coopkin_view_half_a_cell COMMAND coopkin-view ${_robots}/two_arm_cell.urdf --master-base
           left_base_link --master-tip left_flange --slave-base right_link_0)
  add_test(NAME coopkin_view_unwritable COMMAND coopkin-view ${_robots}/hostile7.urdf --base base --tip tool -o
           ${_vdir}/no_such_dir/x.html)
  set_tests_properties(coopkin_view_unknown_tip PROPERTIES
    PASS_REGULAR_EXPRESSION "coopkin-view: '[^']*hostile7.urdf': tip link 'nope' not found in robot 'hostile7'")
  set_tests_properties(coopkin_view_half_a_cell PROPERTIES
    PASS_REGULAR_EXPRESSION "a cell needs all four of --master-base, --master-tip, --slave-base, --slave-tip")
  set_tests_properties(coopkin_view_unwritable PROPERTIES
    PASS_REGULAR_EXPRESSION "no_such_dir/x.html: No such file or directory" FIXTURES_REQUIRED viewer_dir)
  add_test(NAME viewer_browser
    COMMAND ${CMAKE_COMMAND} -E env COOPKIN_VIEWER_FIXTURES=${_vdir} COOPKIN_VIEWER_HTML=${COOPKIN_VIEWER_HTML}
            COOPKIN_BOLT_NUT_HTML=${_vdir}/bolt_nut.html COOPKIN_CARRY_HTML=${_vdir}/carry.html
            COOPKIN_SCREENSHOT_OUT=${_vdir}/bolt_nut_replay.png
            ${COOPKIN_NODE} tests/run.mjs
    WORKING_DIRECTORY ${COOPKIN_VIEWER_NPM_DIR})
  set_tests_properties(viewer_browser PROPERTIES FIXTURES_REQUIRED viewer SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
# coopkin.replay writes the C++ Recorder's text: python_tests compares it with the viewer fixture's recording.
if(TARGET coopkin_python AND TARGET viewer_fixture)
  set_tests_properties(python_tests PROPERTIES FIXTURES_REQUIRED viewer
    ENVIRONMENT "COOPKIN_VIEWER_FIXTURES=${CMAKE_CURRENT_BINARY_DIR}/viewer_fixtures")
endif()

# One precompiled header (GoogleTest, Eigen, coopkin.hpp, the test support) for the test programs whose compile
# flags are the same (the shared instances, no definitions or options of their own): each would parse it again.
if(TARGET test_kinematics AND COOPKIN_TEST_SHARED_INSTANCES)
  target_precompile_headers(test_kinematics PRIVATE <gtest/gtest.h> <Eigen/Dense> <coopkin/coopkin.hpp>
                            "${CMAKE_CURRENT_SOURCE_DIR}/support.hpp" "${CMAKE_CURRENT_SOURCE_DIR}/robots.hpp")
  get_directory_property(_all_targets BUILDSYSTEM_TARGETS)
  foreach(_t ${_all_targets})
    get_target_property(_type ${_t} TYPE)
    get_target_property(_libs ${_t} LINK_LIBRARIES)
    if(NOT _t STREQUAL test_kinematics AND _type STREQUAL EXECUTABLE AND _t MATCHES "^test_" AND
       "GTest::gtest_main" IN_LIST _libs AND "coopkin::instances" IN_LIST _libs)
      get_target_property(_defs ${_t} COMPILE_DEFINITIONS)
      get_target_property(_opts ${_t} COMPILE_OPTIONS)
      if(_opts AND COOPKIN_TEST_OPTIMIZATION)
        list(REMOVE_ITEM _opts ${COOPKIN_TEST_OPTIMIZATION})  # every coopkin_test program has it, the PCH's too
      endif()
      if(NOT _defs AND NOT _opts)
        target_precompile_headers(${_t} REUSE_FROM test_kinematics)
      endif()
    endif()
  endforeach()
endif()

# The order of a parallel run: ctest -j starts the tests in decreasing COST when it has no timings of its own (a fresh
# build directory, as in CI), and the long ones started last left a core idle for 15-25 s at the end of each run.
# Seconds measured in the full run (property: 18-25 s in gcc, 15 s at 10^5 cases under ASan); coopkin_test's COST
# is each discovered test's, the longest of its program's (test_saturation's plans 21 s under ASan).
foreach(_c "property 50" "doc_snippets 40" "viewer_browser 25" "valgrind_test_cooperation 10" "fuzz_solves 11"
           "fuzz_urdf 11" "fuzz_can 11" "valgrind_bolt_nut 6")
  string(REPLACE " " ";" _c "${_c}")
  list(GET _c 0 _t)
  list(GET _c 1 _cost)
  if(TEST ${_t})
    set_tests_properties(${_t} PROPERTIES COST ${_cost})
  endif()
endforeach()

# The labels of the tests added here with add_test (the GoogleTest programs label theirs above).
foreach(_t no_exceptions header_standalone doc_contracts test_alloc_count sanitizer_selfcheck)
  if(TARGET ${_t})
    add_dependencies(coopkin_unit_tests ${_t})
  endif()
endforeach()
get_property(_plain_tests DIRECTORY PROPERTY TESTS)
foreach(_t ${_plain_tests})
  if(_t MATCHES "^(no_exceptions|doc_contracts|alloc_count|sanitizer_selfcheck_.*|valgrind_selfcheck)$")
    set(_l unit)
  elseif(_t MATCHES "^fuzz_.*_regressions$")
    set(_l property)
  elseif(_t MATCHES "^(property|fuzz_.*)$")
    set(_l property slow)
  elseif(_t MATCHES "^valgrind_")
    set(_l example slow)
  elseif(_t STREQUAL "doc_snippets" OR _t STREQUAL "viewer_browser")
    set(_l example slow)
  elseif(_t STREQUAL "python_tests")
    set(_l reference)
  elseif(_t MATCHES "^(python_examples|viewer_fixture.*|coopkin_view_.*)$")
    set(_l example)
  else()
    message(FATAL_ERROR "tests/CMakeLists.txt: test '${_t}' has no label (one of ${COOPKIN_TEST_LABELS})")
  endif()
  set_tests_properties(${_t} PROPERTIES LABELS "${_l}")
endforeach()
