# An ament_cmake package that uses coopkin (Eigen only) from a colcon workspace; no rclcpp, no node.
#   colcon build  (with src/coopkin and src/ros2_consumer), then install/coopkin_ros2_consumer/lib/... runs it
cmake_minimum_required(VERSION 3.20)
project(coopkin_ros2_consumer LANGUAGES CXX)

find_package(ament_cmake REQUIRED)
find_package(coopkin 0.3 CONFIG REQUIRED)

add_executable(slave_velocity src/slave_velocity.cpp)
target_link_libraries(slave_velocity PRIVATE coopkin::coopkin)
target_compile_options(slave_velocity PRIVATE -Wall -Wextra -Wpedantic -Werror)
install(TARGETS slave_velocity DESTINATION lib/${PROJECT_NAME})

ament_package()
