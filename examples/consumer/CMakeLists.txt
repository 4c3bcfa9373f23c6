# A separate project that uses coopkin: the installed package (default), or the source tree through
# add_subdirectory when COOPKIN_SOURCE_DIR is given.
cmake_minimum_required(VERSION 3.20)
project(coopkin_consumer LANGUAGES CXX)
if(COOPKIN_SOURCE_DIR)
  add_subdirectory(${COOPKIN_SOURCE_DIR} coopkin)
else()
  find_package(coopkin 0.1 CONFIG REQUIRED)
endif()
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE coopkin::coopkin)
