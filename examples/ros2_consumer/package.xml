<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>coopkin_ros2_consumer</name>
  <version>0.3.0</version>
  <description>
    A node-less ament_cmake package using coopkin from a colcon workspace: solves one slave velocity for the
    PowerCube cell and prints it.
  </description>
  <maintainer email="maintainers@users.noreply.coopkin.example">the coopkin developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <depend>coopkin</depend>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
