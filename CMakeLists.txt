cmake_minimum_required(VERSION 3.20)

# The version lives in one place, include/coopkin/config.hpp (so a plain copy of include/ knows it too).
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/include/coopkin/config.hpp" _coopkin_ver REGEX "#define COOPKIN_VERSION_")
string(REGEX REPLACE ".*MAJOR ([0-9]+).*" "\\1" _maj "${_coopkin_ver}")
string(REGEX REPLACE ".*MINOR ([0-9]+).*" "\\1" _min "${_coopkin_ver}")
string(REGEX REPLACE ".*PATCH ([0-9]+).*" "\\1" _pat "${_coopkin_ver}")

project(coopkin VERSION ${_maj}.${_min}.${_pat}
        DESCRIPTION "Cooperative master/slave kinematics for two serial arms (header-only, Eigen 3.4)"
        LANGUAGES CXX)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(COOPKIN_TOP_LEVEL ON)
else()
  set(COOPKIN_TOP_LEVEL OFF)
endif()

# A plain configure (cmake -S . -B build, colcon build, add_subdirectory) builds and installs the library only: no
# test, example or benchmark, and no GoogleTest needed. COOPKIN_DEVELOPER=ON (scripts/test) turns all three on; each
# can be asked for on its own too.
option(COOPKIN_DEVELOPER "Build coopkin's tests, examples and benchmarks (the project's own builds)" OFF)
option(COOPKIN_BUILD_TESTS "Build coopkin's tests" OFF)
option(COOPKIN_BUILD_EXAMPLES "Build coopkin's examples" OFF)
option(COOPKIN_BUILD_BENCHMARKS "Build coopkin's benchmarks" OFF)
if(COOPKIN_DEVELOPER)  # all three, whatever an earlier configure cached for them (a subset: set those instead)
  set(COOPKIN_BUILD_TESTS ON)
  set(COOPKIN_BUILD_EXAMPLES ON)
  set(COOPKIN_BUILD_BENCHMARKS ON)
endif()
option(COOPKIN_WITH_URDF "Provide coopkin::urdf (needs urdfdom)" ON)
option(COOPKIN_BUILD_INSTANCES
       "Build and install coopkin::instances: the solves precompiled for double/float, Dynamic/6/7 joints" OFF)
option(COOPKIN_BUILD_VIEWER "Build the viewer page and coopkin-view (Node.js and npm; docs/viewer.md)" OFF)
option(COOPKIN_BUILD_PYTHON "Build and install the Python module coopkin (pybind11, numpy; docs/python.md)" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# ---- core: coopkin::coopkin (Eigen only) -------------------------------------------------------------------------
add_library(coopkin INTERFACE)
add_library(coopkin::coopkin ALIAS coopkin)
target_include_directories(coopkin INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(coopkin INTERFACE cxx_std_17)
target_link_libraries(coopkin INTERFACE Eigen3::Eigen)

# ---- optional: coopkin::urdf (urdfdom loader) ----------------------------------------------------------------------
set(COOPKIN_HAVE_URDF OFF)
if(COOPKIN_WITH_URDF)
  find_package(urdfdom QUIET)
  if(urdfdom_FOUND)
    set(COOPKIN_HAVE_URDF ON)
    add_library(coopkin_urdf INTERFACE)
    add_library(coopkin::urdf ALIAS coopkin_urdf)
    set_target_properties(coopkin_urdf PROPERTIES EXPORT_NAME urdf)
    target_link_libraries(coopkin_urdf INTERFACE coopkin urdfdom::urdfdom_model)
  else()
    message(STATUS "coopkin: urdfdom not found, coopkin::urdf not built")
  endif()
endif()

# coopkin_auto_option(<name> <auto value> <result variable> <help>): a cache option AUTO (the default: <auto value>,
# decided on every configure, so a reused build directory follows its other options), ON or OFF; any other value is
# refused, naming the valid ones.
function(coopkin_auto_option name auto_value result help)
  set(${name} AUTO CACHE STRING "${help}: AUTO, ON, OFF")
  set_property(CACHE ${name} PROPERTY STRINGS AUTO ON OFF)
  if(${name} STREQUAL "AUTO")
    set(${result} ${auto_value} PARENT_SCOPE)
  elseif(${name} STREQUAL "ON" OR ${name} STREQUAL "OFF")
    set(${result} ${${name}} PARENT_SCOPE)
  else()
    message(FATAL_ERROR "${name} is '${${name}}' (valid: AUTO, ON, OFF)")
  endif()
endfunction()

# ---- optional: coopkin::instances (precompiled solves, include/coopkin/detail/instances.hpp) ------------------------
# Header-only stays the default. A target that links coopkin::instances gets COOPKIN_EXTERN_INSTANCES: the headers
# declare the listed instances extern and the linker takes them from this library. Build it with the flags of its
# consumers (-march, EIGEN_MAX_ALIGN_BYTES): a mismatch fails the link naming the alignment. The test suite uses it.
set(COOPKIN_INSTANCES_WITH_URDF OFF)
if(COOPKIN_BUILD_INSTANCES OR COOPKIN_BUILD_TESTS OR COOPKIN_DEVELOPER OR COOPKIN_BUILD_PYTHON)
  add_library(coopkin_instances STATIC
    src/instances_double_dynamic.cpp src/instances_double_fixed.cpp
    src/instances_float_dynamic.cpp src/instances_float_fixed.cpp)
  add_library(coopkin::instances ALIAS coopkin_instances)
  set_target_properties(coopkin_instances PROPERTIES EXPORT_NAME instances POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(coopkin_instances PUBLIC coopkin)
  target_compile_definitions(coopkin_instances INTERFACE COOPKIN_EXTERN_INSTANCES)
  if(COOPKIN_HAVE_URDF)  # the loader too (coopkin/urdf.hpp declares its entry points only for a linking target)
    target_sources(coopkin_instances PRIVATE src/instances_urdf.cpp)
    target_link_libraries(coopkin_instances PUBLIC urdfdom::urdfdom_model)
    target_compile_definitions(coopkin_instances INTERFACE COOPKIN_EXTERN_URDF)
    set(COOPKIN_INSTANCES_WITH_URDF ON)
  endif()
  if(COOPKIN_TOP_LEVEL)  # the project's warnings (and sanitizers, in its sanitized builds)
    target_link_libraries(coopkin_instances PRIVATE $<BUILD_INTERFACE:coopkin_warnings>)
  endif()
  # A test build that does not install them compiles them guarded: Eigen's allocation guard and the asserts on
  # (EIGEN_RUNTIME_NO_MALLOC, -UNDEBUG), passed on to every target that links them, so that the whole suite runs on
  # the solves test_no_malloc checks, compiled once (docs/testing.md, "The instances of the suite"). AUTO decides on
  # every configure (ON for a test build without COOPKIN_BUILD_INSTANCES and the Python module), so a reused build
  # directory follows its options.
  if(COOPKIN_BUILD_TESTS AND NOT COOPKIN_BUILD_INSTANCES AND NOT COOPKIN_BUILD_PYTHON)
    set(_guarded_auto ON)
  else()
    set(_guarded_auto OFF)
  endif()
  coopkin_auto_option(COOPKIN_GUARDED_INSTANCES ${_guarded_auto} COOPKIN_INSTANCES_ARE_GUARDED
    "Compile coopkin_instances with EIGEN_RUNTIME_NO_MALLOC and -UNDEBUG, for its linking targets too")
  if(COOPKIN_INSTANCES_ARE_GUARDED)
    if(COOPKIN_BUILD_INSTANCES OR COOPKIN_BUILD_PYTHON)
      message(FATAL_ERROR "COOPKIN_GUARDED_INSTANCES=ON is for test builds: what is installed (COOPKIN_BUILD_INSTANCES,"
                          " COOPKIN_BUILD_PYTHON) is compiled with the library's usual flags; use AUTO or OFF")
    endif()
    target_compile_definitions(coopkin_instances PUBLIC EIGEN_RUNTIME_NO_MALLOC COOPKIN_INSTANCES_GUARDED)
    target_compile_options(coopkin_instances PUBLIC -UNDEBUG)
  endif()
endif()

# ---- install / package -------------------------------------------------------------------------------------------
# Two export sets, so that the installed package loads urdfdom only for the component that needs it:
#   find_package(coopkin CONFIG REQUIRED)                   coopkinTargets.cmake: coopkin::coopkin (Eigen only)
#   find_package(coopkin CONFIG REQUIRED COMPONENTS urdf)   + urdfdom and coopkinUrdfTargets.cmake: coopkin::urdf
set(COOPKIN_CMAKE_DIR ${CMAKE_INSTALL_DATADIR}/cmake/coopkin)
install(DIRECTORY include/coopkin DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS coopkin EXPORT coopkinTargets)
install(EXPORT coopkinTargets NAMESPACE coopkin:: DESTINATION ${COOPKIN_CMAKE_DIR})
if(COOPKIN_BUILD_INSTANCES)
  install(TARGETS coopkin_instances EXPORT coopkinInstancesTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(EXPORT coopkinInstancesTargets NAMESPACE coopkin:: DESTINATION ${COOPKIN_CMAKE_DIR})
endif()
if(COOPKIN_HAVE_URDF)
  install(TARGETS coopkin_urdf EXPORT coopkinUrdfTargets)
  install(EXPORT coopkinUrdfTargets NAMESPACE coopkin:: DESTINATION ${COOPKIN_CMAKE_DIR})
endif()
set(COOPKIN_MODELS_INSTALL_DIR ${CMAKE_INSTALL_DATADIR}/coopkin/models)
configure_package_config_file(cmake/coopkinConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/coopkinConfig.cmake
  INSTALL_DESTINATION ${COOPKIN_CMAKE_DIR} PATH_VARS COOPKIN_MODELS_INSTALL_DIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/coopkinConfigVersion.cmake
  COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
configure_file(cmake/coopkin.pc.in ${CMAKE_CURRENT_BINARY_DIR}/coopkin.pc @ONLY)
if(COOPKIN_HAVE_URDF)  # pkg-config --cflags --libs coopkin-urdf: the loader's flags (urdfdom, console_bridge)
  configure_file(cmake/coopkin-urdf.pc.in ${CMAKE_CURRENT_BINARY_DIR}/coopkin-urdf.pc @ONLY)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/coopkin-urdf.pc DESTINATION ${CMAKE_INSTALL_DATADIR}/pkgconfig)
endif()
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/coopkinConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/coopkinConfigVersion.cmake
  DESTINATION ${COOPKIN_CMAKE_DIR})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/coopkin.pc DESTINATION ${CMAKE_INSTALL_DATADIR}/pkgconfig)
install(DIRECTORY models/ DESTINATION ${COOPKIN_MODELS_INSTALL_DIR})

# ---- the project's own builds: tests, examples, benchmarks --------------------------------------------------------
# COOPKIN_SANITIZE: "address,undefined" or "thread" instruments every test and example of this build
# (UBSan without recovery, so any report fails the test that triggered it). The malloc-interposing allocation
# counter, no_exceptions and the header-standalone check are left out of sanitized builds (the gcc build has them);
# of the benchmarks an address,undefined build only compiles the source -fsyntax-only (benchmarks/CMakeLists.txt).
set(COOPKIN_SANITIZE "" CACHE STRING "Sanitizers for the project's own targets: empty, address,undefined or thread")
# The checks of `undefined` left out of those targets (-fno-sanitize=; empty: the whole set). object-size costs 11-14 %
# of the sanitized build's compile (clang 14) and checks accesses against __builtin_object_size, which ASan's
# redzones check at run time and, inside an object, the asserts on Eigen's indices (on in the test builds); the fuzz
# targets keep it (docs/testing.md, "Sanitized builds").
set(COOPKIN_SANITIZE_EXCLUDE "object-size" CACHE STRING
    "UBSan checks the sanitized builds leave out, comma-separated (empty: none)")
# The checks of `undefined` the GoogleTest programs (coopkin_test) leave out besides: the pointer checks, on every
# access and reference binding, cost a quarter of a test file's sanitized compile (clang 14: test_dual_task 66 to 50
# CPU s, test_ik 38 to 30). The solves they call (the guarded instances), coopkin::urdf, the examples and
# test_property keep them, and the fuzzers keep UBSan's whole set; in the test files ASan checks every access and
# the asserts Eigen's indices and the alignment of its fixed-size objects (docs/testing.md, "Sanitized builds").
set(COOPKIN_SANITIZE_TEST_EXCLUDE "alignment,null,pointer-overflow" CACHE STRING
    "UBSan checks the sanitized test programs leave out besides COOPKIN_SANITIZE_EXCLUDE (empty: none)")
if(COOPKIN_TOP_LEVEL)
  add_library(coopkin_warnings INTERFACE)
  target_compile_options(coopkin_warnings INTERFACE -Wall -Wextra -Wpedantic -Werror)
  if(COOPKIN_SANITIZE)
    target_compile_options(coopkin_warnings INTERFACE -fsanitize=${COOPKIN_SANITIZE} -fno-sanitize-recover=all
                           -fno-omit-frame-pointer -O1 -g1)
    if(COOPKIN_SANITIZE MATCHES "undefined" AND COOPKIN_SANITIZE_EXCLUDE)
      target_compile_options(coopkin_warnings INTERFACE  # (not for a target with COOPKIN_FULL_UBSAN: the fuzzers)
                             $<$<NOT:$<BOOL:$<TARGET_PROPERTY:COOPKIN_FULL_UBSAN>>>:-fno-sanitize=${COOPKIN_SANITIZE_EXCLUDE}>)
    endif()
    if(COOPKIN_SANITIZE MATCHES "undefined" AND COOPKIN_SANITIZE_TEST_EXCLUDE)
      set(_test_program $<BOOL:$<TARGET_PROPERTY:COOPKIN_TEST_PROGRAM>>)  # coopkin_test's programs
      set(_test_exclude -fno-sanitize=${COOPKIN_SANITIZE_TEST_EXCLUDE})
      target_compile_options(coopkin_warnings INTERFACE $<${_test_program}:${_test_exclude}>)
    endif()
    # Stack use after return: clang 14 compiles its checks in and its run time leaves them off
    # (detect_stack_use_after_return=0 by default, which the test runs keep); not compiled, 5 % of the build. (Later
    # clang versions switch them on at run time: kept there.)
    if(COOPKIN_SANITIZE MATCHES "address" AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang" AND
       CMAKE_CXX_COMPILER_VERSION VERSION_LESS 15)
      target_compile_options(coopkin_warnings INTERFACE -fsanitize-address-use-after-return=never)
    endif()
    target_link_options(coopkin_warnings INTERFACE -fsanitize=${COOPKIN_SANITIZE})
    if(COOPKIN_SANITIZE MATCHES "thread")
      set(COOPKIN_BUILD_BENCHMARKS OFF)
    endif()
  endif()
endif()
if(COOPKIN_BUILD_TESTS)
  enable_testing()
endif()
if(COOPKIN_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(COOPKIN_BUILD_VIEWER)
  add_subdirectory(viewer)
endif()
if(COOPKIN_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(COOPKIN_BUILD_TESTS)
  add_subdirectory(tests)
endif()
# ---- API reference: `cmake --build <dir> --target docs` (Doxygen, every warning an error) --------------------------
if(COOPKIN_TOP_LEVEL)
  find_package(Doxygen QUIET)
  if(DOXYGEN_FOUND)
    set(COOPKIN_DOCS_OUT ${CMAKE_CURRENT_BINARY_DIR}/docs)
    configure_file(docs/Doxyfile.in ${COOPKIN_DOCS_OUT}/Doxyfile @ONLY)
    add_custom_target(docs COMMAND ${DOXYGEN_EXECUTABLE} ${COOPKIN_DOCS_OUT}/Doxyfile
                      WORKING_DIRECTORY ${COOPKIN_DOCS_OUT}
                      COMMENT "Doxygen API reference -> ${COOPKIN_DOCS_OUT}/html/index.html" VERBATIM)
  endif()
endif()
if(COOPKIN_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/benchmarks/CMakeLists.txt)
  add_subdirectory(benchmarks)
endif()
