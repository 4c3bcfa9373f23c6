# A separate project that uses the installed coopkin package.
cmake_minimum_required(VERSION 3.20)
project(coopkin_consumer LANGUAGES CXX)
find_package(coopkin 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE coopkin::coopkin)
