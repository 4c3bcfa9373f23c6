# The bare-metal Cortex-M4F build, run under QEMU (mps2-an386). Built with arm-none-eabi-g++ directly (no toolchain
# file): a plain copy of include/coopkin, -I only, float, no exceptions, no RTTI, no heap (no _sbrk is linked, so
# anything that reached malloc would fail to link).
find_program(ARM_GXX arm-none-eabi-g++)
find_program(ARM_NM arm-none-eabi-nm)
find_program(ARM_SIZE arm-none-eabi-size)
find_program(QEMU_ARM qemu-system-arm)
find_path(EIGEN3_INCLUDE_FOR_FW Eigen/Core PATHS ${EIGEN3_INCLUDE_DIR} /usr/include/eigen3 NO_DEFAULT_PATH)
if(NOT (ARM_GXX AND ARM_NM AND ARM_SIZE AND QEMU_ARM AND EIGEN3_INCLUDE_FOR_FW))
  message(STATUS "coopkin: arm-none-eabi toolchain or qemu-system-arm not found, firmware example not built")
  return()
endif()

set(FW_DIR ${CMAKE_CURRENT_BINARY_DIR})
set(FW_COPY ${FW_DIR}/plain_include)
set(FW_ELF ${FW_DIR}/coopkin_fw.elf)
set(FW_FLAGS -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -std=c++17 -O2 -fno-exceptions -fno-rtti
             -fno-threadsafe-statics -fno-use-cxa-atexit -ffunction-sections -fdata-sections -DNDEBUG
             -Wall -Wextra -Wpedantic -Werror)
file(GLOB_RECURSE _fw_headers ${PROJECT_SOURCE_DIR}/include/coopkin/*.hpp)
add_custom_command(
  OUTPUT ${FW_ELF}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${FW_COPY}
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${PROJECT_SOURCE_DIR}/include/coopkin ${FW_COPY}/coopkin
  COMMAND ${ARM_GXX} ${FW_FLAGS} -I${FW_COPY} -isystem ${EIGEN3_INCLUDE_FOR_FW}
          ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp ${CMAKE_CURRENT_SOURCE_DIR}/startup.cpp
          -nostartfiles --specs=nano.specs -T ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an386.ld -Wl,--gc-sections
          -o ${FW_ELF} -lm
  DEPENDS main.cpp startup.cpp inputs.hpp mps2_an386.ld ${_fw_headers}
  COMMENT "Building the Cortex-M4F firmware (arm-none-eabi-g++, plain copy of include/coopkin)"
  VERBATIM)
add_custom_target(coopkin_firmware ALL DEPENDS ${FW_ELF})
set(COOPKIN_FIRMWARE_ELF ${FW_ELF} PARENT_SCOPE)
set(COOPKIN_QEMU_ARM ${QEMU_ARM} PARENT_SCOPE)
set(COOPKIN_ARM_NM ${ARM_NM} PARENT_SCOPE)
set(COOPKIN_ARM_SIZE ${ARM_SIZE} PARENT_SCOPE)
