function(coopkin_example name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE coopkin::coopkin coopkin_warnings)
  if(COOPKIN_BUILD_TESTS AND TARGET coopkin_instances)  # the test builds: the solves compiled once (header-only
    target_link_libraries(${name} PRIVATE coopkin_instances)  # otherwise, as a user's first build)
  endif()
endfunction()
# The examples with --html: they fill the viewer page the build made (viewer_page.hpp).
function(coopkin_viewer_page name)
  if(TARGET coopkin_viewer)
    target_compile_definitions(${name} PRIVATE COOPKIN_VIEWER_TEMPLATE="${COOPKIN_VIEWER_HTML}")
    add_dependencies(${name} coopkin_viewer)
  endif()
endfunction()

# The numbered examples: each built, and run as a test (example_NN_name).
foreach(name 00_getting_started 01_slave_velocity 02_rmrc_from_measured_pose 03_screw_feed 04_tracker_registration
             06_time_scaling)
  coopkin_example(${name} ${name}.cpp)
  if(COOPKIN_BUILD_TESTS)
    add_test(NAME example_${name} COMMAND ${name})
  endif()
endforeach()
if(TARGET coopkin::urdf)  # the URDF loader needs urdfdom (COOPKIN_HAVE_URDF)
  coopkin_example(05_pair_from_urdf 05_pair_from_urdf.cpp)
  target_link_libraries(05_pair_from_urdf PRIVATE coopkin::urdf)
  if(COOPKIN_BUILD_TESTS)
    add_test(NAME example_05_pair_from_urdf COMMAND 05_pair_from_urdf
             ${PROJECT_SOURCE_DIR}/tests/data/robots/ur5e.urdf ${PROJECT_SOURCE_DIR}/tests/data/robots/iiwa14.urdf)
  endif()
  coopkin_example(08_runtime_controller 08_runtime_controller.cpp)
  target_link_libraries(08_runtime_controller PRIVATE coopkin::urdf)
  if(COOPKIN_BUILD_TESTS AND NOT COOPKIN_SANITIZE)  # it counts mallocs itself (sanitizers replace malloc)
    add_test(NAME example_08_runtime_controller COMMAND 08_runtime_controller
             ${PROJECT_SOURCE_DIR}/tests/data/robots/abb_yumi.urdf)
  endif()
  coopkin_example(07_dual_arm_carry 07_dual_arm_carry.cpp)
  coopkin_viewer_page(07_dual_arm_carry)
  target_link_libraries(07_dual_arm_carry PRIVATE coopkin::urdf)
  if(COOPKIN_BUILD_TESTS)
    add_test(NAME example_07_dual_arm_carry COMMAND 07_dual_arm_carry
             ${PROJECT_SOURCE_DIR}/tests/data/robots/ur5e.urdf ${PROJECT_SOURCE_DIR}/tests/data/robots/iiwa14.urdf)
  endif()
endif()

coopkin_example(bolt_nut bolt_nut/main.cpp)
target_include_directories(bolt_nut PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
coopkin_viewer_page(bolt_nut)

# Every example's test is labelled example (tests/CMakeLists.txt, COOPKIN_TEST_LABELS).
get_property(_example_tests DIRECTORY PROPERTY TESTS)
if(_example_tests)
  set_tests_properties(${_example_tests} PROPERTIES LABELS example)
endif()

if(NOT COOPKIN_SANITIZE)  # the firmware has its own toolchain; a sanitized host build has nothing to add to it
  add_subdirectory(firmware)
endif()
set(COOPKIN_FIRMWARE_ELF ${COOPKIN_FIRMWARE_ELF} PARENT_SCOPE)
set(COOPKIN_QEMU_ARM ${COOPKIN_QEMU_ARM} PARENT_SCOPE)
set(COOPKIN_ARM_NM ${COOPKIN_ARM_NM} PARENT_SCOPE)
set(COOPKIN_ARM_SIZE ${COOPKIN_ARM_SIZE} PARENT_SCOPE)
