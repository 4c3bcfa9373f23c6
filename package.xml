<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<!-- coopkin as a ROS 2 / colcon package (plain CMake build type). <version> must equal include/coopkin/config.hpp's
     COOPKIN_VERSION_* (scripts/test checks it). Dependencies are rosdep keys. -->
<package format="3">
  <name>coopkin</name>
  <version>0.3.0</version>
  <description>
    Header-only C++17 kinematics (Eigen 3.4) for two robot arms cooperating in master/slave mode: pose, velocity
    and acceleration constraints of the closed chain, the PowerCube 6-DOF arm with closed-form IK, and an optional
    URDF loader (CMake component urdf, target coopkin::urdf, needs urdfdom).
  </description>
  <maintainer email="maintainers@users.noreply.coopkin.example">the coopkin developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>cmake</buildtool_depend>

  <!-- header-only: Eigen is needed to build and by every consumer, not at run time -->
  <build_depend>eigen</build_depend>
  <build_export_depend>eigen</build_export_depend>
  <!-- the urdf component (coopkin::urdf) links urdfdom's shared library: build, export and run time -->
  <depend>urdfdom</depend>

  <test_depend>gtest</test_depend>

  <export>
    <build_type>cmake</build_type>
  </export>
</package>
