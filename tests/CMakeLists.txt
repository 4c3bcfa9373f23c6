find_package(GTest REQUIRED)
include(GoogleTest)

function(coopkin_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE coopkin::coopkin coopkin_warnings GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

coopkin_test(test_kinematics test_kinematics.cpp)
coopkin_test(test_cooperation test_cooperation.cpp)
coopkin_test(test_ik test_ik.cpp)
coopkin_test(test_no_malloc test_no_malloc.cpp)
# The allocation guard only asserts when asserts are on: keep them on for this binary in every build type.
target_compile_options(test_no_malloc PRIVATE -UNDEBUG)

add_executable(no_exceptions no_exceptions.cpp)
target_link_libraries(no_exceptions PRIVATE coopkin::coopkin coopkin_warnings)
target_compile_options(no_exceptions PRIVATE -fno-exceptions -fno-rtti)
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
coopkin_test(test_powercube test_powercube.cpp)
if(COOPKIN_HAVE_URDF)
  coopkin_test(test_urdf test_urdf.cpp)
  target_link_libraries(test_urdf PRIVATE coopkin::urdf)
  target_compile_definitions(test_urdf PRIVATE COOPKIN_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
                                               COOPKIN_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
endif()

# libFuzzer target for the URDF loader (clang only), run for a bounded time on the seed corpus.
set(COOPKIN_FUZZ_SECONDS 30 CACHE STRING "Seconds each fuzz target runs in the test suite")
if(COOPKIN_HAVE_URDF AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_executable(fuzz_urdf fuzz/fuzz_urdf.cpp)
  target_link_libraries(fuzz_urdf PRIVATE coopkin::urdf coopkin_warnings)
  target_compile_options(fuzz_urdf PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -g -O1)
  target_link_options(fuzz_urdf PRIVATE -fsanitize=fuzzer,address,undefined)
  add_test(NAME fuzz_urdf
    COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1
            LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/fuzz/lsan.supp
            $<TARGET_FILE:fuzz_urdf> -max_total_time=${COOPKIN_FUZZ_SECONDS} -max_len=4096 -timeout=10
            -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/fuzz_urdf_ ${CMAKE_CURRENT_BINARY_DIR}/fuzz_urdf_corpus
            ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus_urdf)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fuzz_urdf_corpus)
endif()
coopkin_test(test_workspace test_workspace.cpp)
coopkin_test(test_adjustment test_adjustment.cpp)
coopkin_test(test_adapters test_adapters.cpp)
target_include_directories(test_adapters PRIVATE ${PROJECT_SOURCE_DIR}/examples/adapters)
if(COOPKIN_BUILD_EXAMPLES AND COOPKIN_HAVE_URDF)
  # TinyXML comes with urdfdom (Debian's liburdfdom-dev depends on libtinyxml-dev).
  find_path(TINYXML_INCLUDE_DIR tinyxml.h)
  find_library(TINYXML_LIBRARY tinyxml)
  if(TINYXML_INCLUDE_DIR AND TINYXML_LIBRARY)
    coopkin_test(test_bolt_nut test_bolt_nut.cpp)
    target_include_directories(test_bolt_nut PRIVATE ${TINYXML_INCLUDE_DIR})
    target_link_libraries(test_bolt_nut PRIVATE ${TINYXML_LIBRARY})
    target_compile_definitions(test_bolt_nut PRIVATE BOLT_NUT_EXE="$<TARGET_FILE:bolt_nut>")
    add_dependencies(test_bolt_nut bolt_nut)
  endif()
endif()
