function(coopkin_example name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE coopkin::coopkin coopkin_warnings)
endfunction()

coopkin_example(00_getting_started 00_getting_started.cpp)
if(COOPKIN_BUILD_TESTS)
  add_test(NAME example_00_getting_started COMMAND 00_getting_started)
endif()
coopkin_example(01_slave_velocity 01_slave_velocity.cpp)
if(COOPKIN_BUILD_TESTS)
  add_test(NAME example_01_slave_velocity COMMAND 01_slave_velocity)
endif()

coopkin_example(bolt_nut bolt_nut/bolt_nut.cpp)
target_include_directories(bolt_nut PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

if(NOT COOPKIN_SANITIZE)  # the firmware has its own toolchain; a sanitized host build has nothing to add to it
  add_subdirectory(firmware)
endif()
set(COOPKIN_FIRMWARE_ELF ${COOPKIN_FIRMWARE_ELF} PARENT_SCOPE)
set(COOPKIN_QEMU_ARM ${COOPKIN_QEMU_ARM} PARENT_SCOPE)
set(COOPKIN_ARM_NM ${COOPKIN_ARM_NM} PARENT_SCOPE)
set(COOPKIN_ARM_SIZE ${COOPKIN_ARM_SIZE} PARENT_SCOPE)
